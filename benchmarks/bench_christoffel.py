"""Benchmark issue 10's targets: the Christoffel C by the recursion (variant ``christoffel``).

One run measures, on this machine:

* ``symne verify`` with the 17th row: ``--dof 7``, ``--dof 12``, ``--engine exact --dof 200`` (each in a
  fresh process; the reported time is the run's own ``seconds``);
* ``symne codegen`` of a dense random 7R chain (every routine; the Christoffel ones by the recursion), the
  size of its C source and the first build of its C backend; the same for ``--dofs`` larger chains;
* the Christoffel C of those chains: the numeric API, the generated NumPy and C from Python, the generated C
  in a C loop, and Pinocchio's ``computeCoriolisMatrix`` from Python (Pinocchio's C++ cannot be timed from
  here without a C++ harness).

Code generation as N grows (every Coriolis term against Pinocchio at N = 7 to 30, the unrolled and looped
representations, codegen time and C size) has its own home: ``benchmarks/bench_scaling_codegen.py``.

``python benchmarks/bench_christoffel.py [--dofs 7,12] [--out benchmarks/results/christoffel]`` writes
``<out>.json`` and ``<out>.txt`` (the table, naming the machine).  Ratios are from one run on a shared
machine: quote them as such.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from symne import coriolis_matrix  # noqa: E402
from symne.bench.c_loop import CLoopCase, CLoopUnavailableError, run_c_loop  # noqa: E402
from symne.bench.cases import State  # noqa: E402
from symne.bench.chains import random_dh_robot  # noqa: E402
from symne.bench.runner import machine_info  # noqa: E402
from symne.bench.timing import TimingOptions, measure  # noqa: E402
from symne.codegen import generate_package, import_package  # noqa: E402

OPTIONS = TimingOptions(repeat=5, min_time=0.05)


def _verify(args: list[str]) -> dict:
    proc = subprocess.run(
        [sys.executable, "-m", "symne", "verify", *args, "--json"],
        capture_output=True,
        text=True,
        check=True,
        cwd=ROOT,
    )
    data = json.loads(proc.stdout)
    return {
        "command": "symne verify " + " ".join(args),
        "seconds": data["seconds"],
        "rows": len(data["variants"]),
        "passing": data["passing"],
        "christoffel": [v["variant"] for v in data["variants"] if v["christoffel"]],
    }


def _chain(dof: int, folder: Path, say) -> dict:
    robot = random_dh_robot(dof, seed=0)
    out = folder / f"chain{dof}"
    say(f"N = {dof}: symne codegen (all routines)")
    t = time.perf_counter()
    generate_package(robot, out)
    record = {"dof": dof, "robot": robot.name, "codegen_seconds": time.perf_counter() - t}
    source = next(out.glob("*_dynamics.c"))
    prefix = source.stem[: -len("_dynamics")]
    record["c_source_bytes"] = source.stat().st_size
    package = import_package(out, f"_bench_christoffel_{dof}")
    record["ops_coriolis_matrix_christoffel"] = package.OPERATION_COUNTS["coriolis_matrix_christoffel"][
        "after_cse"
    ]
    say(f"N = {dof}: first build of the C backend")
    os.environ["SYMNE_BUILD_DIR"] = str(folder / f"build{dof}")
    t = time.perf_counter()
    c_backend = import_package(out, f"_bench_christoffel_c_{dof}").c_backend
    record["c_first_build_seconds"] = time.perf_counter() - t
    s = State.random(dof, seed=1)
    say(f"N = {dof}: timing the Christoffel C")
    times = {
        "numeric API (NE* christoffel, N sweeps)": measure(
            coriolis_matrix, robot, s.q, s.qd, "christoffel", options=OPTIONS
        ),
        "generated NumPy": measure(
            package.numpy_backend.coriolis_matrix_christoffel, s.q, s.qd, options=OPTIONS
        ),
        "generated C from Python": measure(c_backend.coriolis_matrix_christoffel, s.q, s.qd, options=OPTIONS),
    }
    try:
        import pinocchio as pin

        from symne.interop.pinocchio import to_pinocchio

        model = to_pinocchio(robot)
        data = model.createData()
        reference = pin.computeCoriolisMatrix(model, data, s.q, s.qd).copy()
        assert np.abs(c_backend.coriolis_matrix_christoffel(s.q, s.qd) - reference).max() < 1e-10
        times["Pinocchio computeCoriolisMatrix from Python"] = measure(
            pin.computeCoriolisMatrix, model, data, s.q, s.qd, options=OPTIONS
        )
    except ImportError:
        record["note"] = "pinocchio not installed"
    try:
        loop = run_c_loop(
            [CLoopCase("chr", f"{prefix}_coriolis_matrix_christoffel", ("q", "qd"), dof * dof)],
            source,
            next(out.glob("*_dynamics.h")),
            folder / f"loop{dof}",
            s,
            [s],
            OPTIONS,
            dof,
        )
        times["generated C, C loop"] = loop["chr"].timing
    except CLoopUnavailableError as exc:
        record["c_loop_note"] = str(exc)
    record["per_call_best_seconds"] = {k: v.best for k, v in times.items()}
    record["per_call_median_seconds"] = {k: v.per_call for k, v in times.items()}
    return record


def _table(result: dict) -> str:
    m = result["machine"]
    lines = [
        f"issue 10 targets, one run on {m['cpu']} ({m['cores']} cores, shared), {result['date']}",
        "",
        "symne verify (17 rows: the paper's 16 and christoffel)",
    ]
    for v in result["verify"]:
        lines.append(
            f"  {v['command']:<42} {v['seconds']:7.2f} s  rows {v['rows']}  "
            f"christoffel: {', '.join(v['christoffel'])}"
        )
    for c in result["chains"]:
        lines += [
            "",
            f"dense random {c['dof']}R chain ({c['robot']})",
            f"  symne codegen, all routines          {c['codegen_seconds']:7.1f} s",
            f"  C source                             {c['c_source_bytes'] / 1000:7.0f} kB",
            f"  first build of the C backend         {c['c_first_build_seconds']:7.1f} s",
            f"  coriolis_matrix_christoffel          {c['ops_coriolis_matrix_christoffel']:7d} operations",
            "  Christoffel C per call (best of 5 repeats; median)",
        ]
        best, median = c["per_call_best_seconds"], c["per_call_median_seconds"]
        pin = best.get("Pinocchio computeCoriolisMatrix from Python")
        for name, t in best.items():
            ratio = f"  {pin / t:5.2f}x Pinocchio's speed" if pin and "Pinocchio" not in name else ""
            lines.append(f"    {name:<44} {t * 1e6:9.2f} us  ({median[name] * 1e6:.2f}){ratio}")
    return "\n".join(lines) + "\n"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dofs", default="7,12", help="chain sizes to generate and time (default 7,12)")
    parser.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "christoffel"))
    args = parser.parse_args()

    def say(text):
        print(f"[{time.strftime('%H:%M:%S')}] {text}", file=sys.stderr, flush=True)

    result = {"machine": machine_info(), "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}
    say("symne verify")
    result["verify"] = [
        _verify(a) for a in (["--dof", "7"], ["--dof", "12"], ["--engine", "exact", "--dof", "200"])
    ]
    with tempfile.TemporaryDirectory() as tmp:
        result["chains"] = [_chain(int(d), Path(tmp), say) for d in args.dofs.split(",")]
    out = Path(args.out)
    out.with_suffix(".json").write_text(json.dumps(result, indent=2) + "\n")
    text = _table(result)
    out.with_suffix(".txt").write_text(text)
    print(text, end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
