"""Benchmark issue 10's *Scale* targets: ``symne codegen`` and its Coriolis terms as N grows.

The home of the code-generation-at-scale measures (``bench_christoffel.py`` keeps the verify rows and
the Christoffel routes side by side; ``bench_codegen.py`` one robot's functions in a C loop).  One run
measures, on this machine, for the dense 7-joint URDF arm ``benchmarks/data/dense7.urdf`` and random
dense chains (:func:`symne.bench.chains.random_dh_robot`) of ``--dofs`` joints (default 12, 20, 30):

* ``symne codegen ROBOT`` (every routine, ``--representation auto``) in a fresh process: wall time, the
  size of the C source, and which routines ``auto`` wrote as loops;
* the first build of the C backend (cffi, ``-O2``, a fresh build directory);
* every generated Coriolis term called from Python, one state per call, against Pinocchio called from
  Python for the same quantity, *interleaved*: each round times every case once, and a case's time is
  its best round.  Each result is checked against Pinocchio first (1e-9).

``--representations auto,looped,unrolled`` also generates and times the other representations (the
measurement behind ``auto``'s thresholds; unrolled only where it is feasible, N <= 12).

``python benchmarks/bench_scaling_codegen.py [--dofs 12,20,30] [--out benchmarks/results/scaling-codegen]``
writes ``<out>.json`` and ``<out>.txt`` (the tables, naming the machine).  Ratios are from one run on a
shared 2-core machine: quote them as such.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
import timeit
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from cpu_line import cpu_line  # noqa: E402  (benchmarks/cpu_line.py)

import symne  # noqa: E402
from symne import cbuild  # noqa: E402
from symne.bench.chains import random_dh_robot  # noqa: E402
from symne.bench.runner import machine_info  # noqa: E402
from symne.codegen import import_package  # noqa: E402
from symne.codegen.looped import looped_names  # noqa: E402
from symne.loaders import dump_robot  # noqa: E402

DENSE7 = ROOT / "benchmarks" / "data" / "dense7.urdf"
#: Unrolled code is generated only up to this size (beyond it takes minutes and megabytes).
UNROLLED_MAX_DOF = 12

TARGETS = {
    "codegen_seconds": {7: 5.0, 20: 30.0, 30: 90.0},
    "c_source_bytes": {7: 500_000},
    "c_first_build_seconds": {7: 10.0},
}

#: Generated term -> (label, arguments).
TERMS = {
    "coriolis_matrix_christoffel": ("C, Christoffel", ("q", "qd")),
    "coriolis_matrix_ne": ("C* (0001)", ("q", "qd")),
    "coriolis_transpose_qd": ("C^T qd", ("q", "qd")),
    "passivity_torque": ("passivity torque, C*", ("q", "qd", "qd_r", "qdd_r")),
    "passivity_torque_christoffel": ("passivity torque, Christoffel", ("q", "qd", "qd_r", "qdd_r")),
    "coriolis_vector": ("C qd", ("q", "qd")),
}


def say(text: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {text}", file=sys.stderr, flush=True)


def _child_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def codegen(robot_arg: str, out: Path, representation: str) -> tuple[float, float]:
    """``symne codegen`` in a fresh process (imports included, as a user runs it): wall and CPU seconds.

    The CPU time is the process's own: on a shared machine the wall time also counts the other jobs.
    """
    cmd = [sys.executable, "-m", "symne", "codegen", robot_arg, "--out", str(out), "-q"]
    cmd += ["--representation", representation]
    cpu, start = _child_cpu(), time.perf_counter()
    subprocess.run(cmd, check=True, cwd=ROOT, capture_output=True, text=True)
    return time.perf_counter() - start, _child_cpu() - cpu


def c_loop(out: Path, n: int, work: Path) -> dict:
    """Each term in a C loop (``symne.bench.c_loop``: ``-O2``, separate translation units), ns per call."""
    from symne.bench.c_loop import CLoopCase, CLoopUnavailableError, run_c_loop
    from symne.bench.cases import State
    from symne.bench.timing import TimingOptions

    source, header = next(out.glob("*_dynamics.c")), next(out.glob("*_dynamics.h"))
    prefix = source.stem[: -len("_dynamics")]
    size = {"coriolis_matrix_christoffel": n * n, "coriolis_matrix_ne": n * n}
    cases = [CLoopCase(t, f"{prefix}_{t}", args, size.get(t, n)) for t, (_, args) in TERMS.items()]
    state = State.random(n, seed=1)
    try:
        got = run_c_loop(
            cases, source, header, work, state, [state], TimingOptions(repeat=5, min_time=0.05), n
        )
    except CLoopUnavailableError as exc:
        return {"note": str(exc)}
    return {t: got[t].timing.best * 1e9 for t in TERMS}


def pinocchio_routes(robot):
    """Pinocchio from Python, for the same quantities (``None`` if Pinocchio is missing)."""
    try:
        import pinocchio as pin

        from symne.interop.pinocchio import to_pinocchio
    except ImportError:
        return None
    model = to_pinocchio(robot)
    data = model.createData()
    free = to_pinocchio(robot)
    free.gravity.linear[:] = 0.0  # c = RNEA(q, qd, 0) without gravity: one call
    free_data = free.createData()
    zero = np.zeros(robot.dof)

    def coriolis(q, qd):
        return pin.computeCoriolisMatrix(model, data, q, qd)

    def ct_qd(q, qd):
        return pin.computeCoriolisMatrix(model, data, q, qd).T @ qd

    def passivity(q, qd, qd_r, qdd_r):
        # Pinocchio has no one-call M qdd_r + C qd_r + g: its matrices and gravity, combined.
        m = pin.crba(model, data, q)
        m = np.triu(m) + np.triu(m, 1).T
        c = pin.computeCoriolisMatrix(model, data, q, qd)
        return m @ qdd_r + c @ qd_r + pin.computeGeneralizedGravity(model, data, q)

    def c_qd(q, qd):
        return pin.rnea(free, free_data, q, qd, zero)

    return {
        "coriolis_matrix_christoffel": ("computeCoriolisMatrix", coriolis),
        "coriolis_matrix_ne": ("computeCoriolisMatrix", coriolis),
        "coriolis_transpose_qd": ("computeCoriolisMatrix(...).T @ qd", ct_qd),
        "passivity_torque": ("crba + computeCoriolisMatrix + computeGeneralizedGravity", passivity),
        "passivity_torque_christoffel": (
            "crba + computeCoriolisMatrix + computeGeneralizedGravity",
            passivity,
        ),
        "coriolis_vector": ("rnea(q, qd, 0), gravity off", c_qd),
    }


def interleaved(cases: dict, rounds: int, min_time: float) -> dict:
    """Best seconds per call of each ``(fn, args)``; every round times every case once, in turn."""
    timers, numbers = {}, {}
    for key, (fn, args) in cases.items():
        t = timeit.Timer("fn(*args)", globals={"fn": fn, "args": args})
        number = 1
        while t.timeit(number) < min_time:
            number *= 2
        timers[key], numbers[key] = t, number
    best = {key: float("inf") for key in cases}
    for _ in range(rounds):
        for key, t in timers.items():
            best[key] = min(best[key], t.timeit(numbers[key]) / numbers[key])
    return best


def measure_robot(label, robot, robot_arg, folder: Path, representations, rounds, min_time) -> dict:
    n = robot.dof
    record = {"robot": label, "dof": n, "representations": {}}
    rng = np.random.default_rng(1)
    state = {
        "q": rng.uniform(-np.pi, np.pi, n),
        "qd": rng.uniform(-2, 2, n),
        "qd_r": rng.uniform(-2, 2, n),
        "qdd_r": rng.uniform(-5, 5, n),
    }
    pin_routes = pinocchio_routes(robot)
    cases = {}
    for rep in representations:
        if rep == "unrolled" and n > UNROLLED_MAX_DOF:
            continue
        out = folder / f"{label}_{rep}"
        say(f"{label} (N = {n}): symne codegen --representation {rep}")
        seconds, cpu = codegen(robot_arg, out, rep)
        source = next(out.glob("*_dynamics.c"))
        os.environ["SYMNE_BUILD_DIR"] = str(folder / f"build_{label}_{rep}")
        say(f"{label}: first build of the C backend ({source.stat().st_size / 1000:.0f} kB)")
        start = time.perf_counter()
        backend = import_package(out, f"_bench_scaling_{label}_{rep}").c_backend
        build = time.perf_counter() - start
        package = sys.modules[f"_bench_scaling_{label}_{rep}"]
        record["representations"][rep] = {
            "codegen_seconds": seconds,
            "codegen_cpu_seconds": cpu,
            "c_source_bytes": source.stat().st_size,
            "c_first_build_seconds": build,
            "looped": sorted(looped_names(rep, robot)),
            "ops_after_cse": {t: package.OPERATION_COUNTS[t]["after_cse"] for t in TERMS},
        }
        for term, (_, args) in TERMS.items():
            fn = getattr(backend, term)
            a = tuple(state[x] for x in args)
            if pin_routes is not None:
                want = pin_routes[term][1](*a)
                if term == "coriolis_matrix_ne":  # another factorization: compare C* qd = c
                    got, want = fn(*a) @ state["qd"], want @ state["qd"]
                elif term == "passivity_torque":  # C* qd_r differs from C qd_r; sum with qd_r = qd agrees
                    got = fn(state["q"], state["qd"], state["qd"], state["qdd_r"])
                    want = pin_routes[term][1](state["q"], state["qd"], state["qd"], state["qdd_r"])
                else:
                    got = fn(*a)
                scale = max(1.0, float(np.abs(want).max()))
                assert float(np.abs(got - want).max()) < 1e-9 * scale, (label, rep, term)
            cases[(rep, term)] = (fn, a)
        say(f"{label}: C loop")
        record["representations"][rep]["c_loop_ns"] = c_loop(out, n, folder / f"loop_{label}_{rep}")
    if pin_routes is not None:
        for term, (_, args) in TERMS.items():
            name, fn = pin_routes[term]
            cases[("pinocchio", term)] = (fn, tuple(state[x] for x in args))
        record["pinocchio_calls"] = {term: pin_routes[term][0] for term in TERMS}
    say(f"{label}: timing {len(cases)} calls from Python, {rounds} interleaved rounds")
    best = interleaved(cases, rounds, min_time)
    record["per_call_best_seconds"] = {f"{rep}/{term}": t for (rep, term), t in best.items()}
    return record


def _verdict(key, n, value):
    target = TARGETS[key].get(n)
    if target is None:
        return ""
    return f"  (target < {target:g}: {'met' if value < target else 'MISSED'})"


def table(result: dict) -> str:
    m = result["machine"]
    lines = [
        f"issue 10, Scale: one run on {result.get('cpu_line') or m['cpu']}, {result['date']}; "
        f"load average {result['load_average']:.1f} at the start (the machine is shared)",
        f"Python {m['versions'].get('python')}, NumPy {m['versions'].get('numpy')}, "
        f"Pinocchio {m['versions'].get('pinocchio', 'absent')}; C backend built by cffi with "
        f"`{' '.join(result['package_build'])}`, C loop with `{' '.join(result['timing_harness'])}`.",
        "Calls from Python, one state per call: best of the interleaved rounds; "
        "ratio = Pinocchio's time / symne's (above 1: symne faster).",
    ]
    for r in result["robots"]:
        n = r["dof"]
        lines += ["", f"{r['robot']} (N = {n})"]
        for rep, d in r["representations"].items():
            looped = "all" if len(d["looped"]) >= 12 else (", ".join(d["looped"]) or "none")
            lines += [
                f"  --representation {rep} (routines in loops: {looped})",
                f"    symne codegen              {d['codegen_seconds']:7.1f} s wall"
                + _verdict("codegen_seconds", n, d["codegen_seconds"])
                + f"; {d['codegen_cpu_seconds']:.1f} s CPU"
                + _verdict("codegen_seconds", n, d["codegen_cpu_seconds"]),
                f"    C source                   {d['c_source_bytes'] / 1000:7.0f} kB"
                + _verdict("c_source_bytes", n, d["c_source_bytes"]),
                f"    first build of C backend   {d['c_first_build_seconds']:7.1f} s"
                + _verdict("c_first_build_seconds", n, d["c_first_build_seconds"]),
            ]
        best = r["per_call_best_seconds"]
        reps = list(r["representations"])
        head = f"  {'term':<32}" + "".join(f"{rep:>10}" for rep in reps) + f"{'Pinocchio':>11}"
        head += "".join(f"{'x ' + rep:>11}" for rep in reps)
        lines += ["", "  per call from Python (us)", head]
        for term, (label, _) in TERMS.items():
            pin = best.get(f"pinocchio/{term}")
            row = f"  {label:<32}" + "".join(f"{best[f'{rep}/{term}'] * 1e6:10.2f}" for rep in reps)
            row += f"{pin * 1e6:11.2f}" if pin else f"{'-':>11}"
            if pin:
                row += "".join(f"{pin / best[f'{rep}/{term}']:10.2f}x" for rep in reps)
            lines.append(row)
        lines += [
            "",
            "  C loop (ns per call; no Python)",
            f"  {'term':<32}" + "".join(f"{rep:>10}" for rep in reps),
        ]
        for term, (label, _) in TERMS.items():
            cells = [r["representations"][rep]["c_loop_ns"].get(term) for rep in reps]
            lines.append(f"  {label:<32}" + "".join(f"{c:10.0f}" if c else f"{'-':>10}" for c in cells))
        if "pinocchio_calls" in r:
            lines.append(
                "  Pinocchio calls: "
                + "; ".join(f"{TERMS[t][0]}: {c}" for t, c in r["pinocchio_calls"].items())
            )
    return "\n".join(lines) + "\n"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dofs", default="12,20,30", help="random dense chain sizes (default 12,20,30)")
    parser.add_argument("--representations", default="auto", help="comma-separated: auto, looped, unrolled")
    parser.add_argument("--rounds", type=int, default=15, help="interleaved timing rounds (default 15)")
    parser.add_argument("--min-time", type=float, default=0.02, help="seconds per case per round")
    parser.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "scaling-codegen"))
    parser.add_argument("--table", action="store_true", help="only rewrite <out>.txt from <out>.json")
    args = parser.parse_args()
    out = Path(args.out)
    if args.table:
        out.with_suffix(".txt").write_text(table(json.loads(out.with_suffix(".json").read_text())))
        return 0
    reps = [r.strip() for r in args.representations.split(",") if r.strip()]
    result = {
        "machine": machine_info(),
        "cpu_line": cpu_line(),
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "symne": symne.__version__,
        "representations": reps,
        "load_average": os.getloadavg()[0],
        "package_build": list(cbuild.PACKAGE_BUILD),
        "timing_harness": list(cbuild.TIMING_HARNESS),
        "robots": [],
    }
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        robots = [("dense7", symne.load_robot(str(DENSE7)), str(DENSE7))]
        for d in [int(x) for x in args.dofs.split(",") if x.strip()]:
            robot = random_dh_robot(d, seed=0)
            path = tmp / f"random{d}.toml"
            path.write_text(dump_robot(robot))
            robots.append((f"random{d}", symne.load_robot(str(path)), str(path)))
        for label, robot, arg in robots:
            result["robots"].append(measure_robot(label, robot, arg, tmp, reps, args.rounds, args.min_time))
    out.with_suffix(".json").write_text(json.dumps(result, indent=2) + "\n")
    text = table(result)
    out.with_suffix(".txt").write_text(text)
    print(text, end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
