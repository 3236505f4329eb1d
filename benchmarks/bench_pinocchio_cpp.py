"""Pinocchio's C++ against symne's generated C, both in one compiled C++ program (issue 10's C-loop target).

For each robot (the dense random 7R chain of ``bench_christoffel.py``, lwr3, the dense 7-joint URDF arm
``benchmarks/data/dense7.urdf`` and the Franka panda of example-robot-data) one program, built by
:mod:`symne.bench.pinocchio_cpp`, times in one run, interleaved (every repeat times every case once):

* Pinocchio: ``computeCoriolisMatrix``, ``C^T qd`` from it, ``crba``, ``rnea``,
  ``computeGeneralizedGravity``, header-only and compiled here with ``-O3 -march=native``;
* symne's generated C of the same quantities (``coriolis_matrix_christoffel`` by the route ``symne codegen``
  takes by default, the recursion; on the 7R chain also the closed form, the paper's comparison route),
  compiled with the same flags as separate objects; and the recursion's ``C`` once more compiled with the
  C loop's own flags (``-O2``, :mod:`symne.bench.c_loop`).

Every call runs on precomputed random states (16, cycled), none built inside the loop.  Before timing the
program prints each case's output at three check states: the script requires Pinocchio's C++ and symne's
C to agree (C matrices to 1e-10; Pinocchio's ``C`` is the Christoffel one), and Pinocchio's C++ to agree
with Python's Pinocchio and symne's numeric API; it exits 1 if any pair differs.  A second program per
robot (unless ``--no-library``) calls the wheel's precompiled ``libpinocchio_default`` (what the Python
bindings call) instead, again beside symne's C.  Ratios compare cases of one program only.

    python benchmarks/bench_pinocchio_cpp.py [--robots random7r,lwr3,dense7,panda] [--no-library]
        [--out benchmarks/results/pinocchio-cpp]

writes ``<out>.txt`` (the table, naming the machine) and ``<out>.json``.  If the C++ part cannot be
built here (no compiler, no Pinocchio or Eigen headers) it says so in one line and exits 1.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import symne  # noqa: E402
from symne.bench import pinocchio_cpp as pc  # noqa: E402
from symne.bench.c_loop import CFLAGS as C_LOOP_CFLAGS  # noqa: E402
from symne.bench.chains import random_dh_robot  # noqa: E402
from symne.bench.runner import machine_info  # noqa: E402
from symne.codegen import generate_package  # noqa: E402

TIMING_STATES, CHECK_STATES = 16, 3
TOLERANCE = 1e-10
# (quantity, Pinocchio case, symne key, generated function suffix, inputs, square output)
QUANTITIES = (
    ("C (Christoffel)", "pinocchio computeCoriolisMatrix", "chr", "coriolis_matrix_christoffel", "q qd", 1),
    (
        "C^T qd",
        "pinocchio C^T qd (computeCoriolisMatrix, then C^T qd)",
        "ctqd",
        "coriolis_transpose_qd",
        "q qd",
        0,
    ),
    ("M", "pinocchio crba", "M", "mass_matrix", "q", 1),
    ("rnea", "pinocchio rnea", "rnea", "inverse_dynamics", "q qd qdd", 0),
    ("g", "pinocchio computeGeneralizedGravity", "g", "gravity_torques", "q", 0),
)
CLOSED_FORM = "chr closed form"
O2 = "chr -O2"


def say(text):
    print(f"[{time.strftime('%H:%M:%S')}] {text}", file=sys.stderr, flush=True)


def load(name: str):
    if name.startswith("random") and name.endswith("r"):
        return random_dh_robot(int(name[len("random") : -1]), seed=0)
    if name == "dense7":
        return symne.load_robot(str(ROOT / "benchmarks" / "data" / "dense7.urdf"))
    if name == "panda":
        from symne.interop.example_robots import ARMS, arm_path

        arm = next(a for a in ARMS if a.name == "panda")
        return symne.load_robot(arm_path(arm), **arm.options())
    return symne.load_robot(name)


def generate(robot, folder: Path, christoffel: str) -> tuple[Path, Path, str, float]:
    """Generate the C target; return (source, header, function prefix, seconds)."""
    t = time.perf_counter()
    out = generate_package(robot, folder, targets="c", christoffel=christoffel)
    seconds = time.perf_counter() - t
    source = next(out.glob("*_dynamics.c"))
    return source, next(out.glob("*_dynamics.h")), source.stem[: -len("_dynamics")], seconds


def christoffel_route(robot) -> str:
    """How the default route derives the Christoffel C of ``robot`` (codegen's ``auto``)."""
    from symne.codegen.looped import composite_names

    composite = "coriolis_matrix_christoffel" in composite_names("auto", robot)
    # In C, composite bodies are loops over per-link tables (symne/codegen/composite_loops.py).
    return "composite bodies (C: loops across links)" if composite else "N sweeps"


def states(robot, seed: int):
    rng = np.random.default_rng(seed)
    n = robot.dof

    def one():
        q = rng.uniform(-np.pi, np.pi, n)
        for k, j in enumerate(robot.joints):
            if j.type == "prismatic":
                q[k] = rng.uniform(-0.2, 0.2)
        return q, rng.standard_normal(n), rng.standard_normal(n)

    return [one() for _ in range(TIMING_STATES)], [one() for _ in range(CHECK_STATES)]


def err(a, b) -> float:
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


def check(robot, model, results: dict, check_states, keys) -> dict:
    """Largest relative differences, per quantity, between the harness's outputs and the references."""
    import pinocchio as pin

    data = model.createData()
    n = robot.dof
    worst: dict[str, float] = {}

    def note(label, value):
        worst[label] = max(worst.get(label, 0.0), value)

    for s, (q, qd, qdd) in enumerate(check_states):
        C_pin = results["pinocchio computeCoriolisMatrix"].outputs[s].reshape(n, n)
        # The rebuilt model is the one Python's Pinocchio has: every quantity agrees with it.
        M = pin.crba(model, data, q)
        python = {
            "pinocchio computeCoriolisMatrix": pin.computeCoriolisMatrix(model, data, q, qd).ravel(),
            "pinocchio C^T qd (computeCoriolisMatrix, then C^T qd)": data.C.T @ qd,
            "pinocchio crba": (np.triu(M) + np.triu(M, 1).T).ravel(),
            "pinocchio rnea": pin.rnea(model, data, q, qd, qdd),
            "pinocchio computeGeneralizedGravity": pin.computeGeneralizedGravity(model, data, q),
        }
        for case, value in python.items():
            note(f"{case}: C++ vs Python", err(results[case].outputs[s], value))
        note(
            "pinocchio C++ C vs symne numeric C (christoffel)",
            err(C_pin, symne.coriolis_matrix(robot, q, qd, "christoffel")),
        )
        for quantity, pin_case, key, _, _, _ in QUANTITIES:
            note(
                f"{quantity}: symne C vs pinocchio C++",
                err(results[key].outputs[s], results[pin_case].outputs[s]),
            )
        note("C -O2: symne C vs pinocchio C++", err(results[O2].outputs[s], C_pin.ravel()))
        if CLOSED_FORM in keys:
            note(
                "C closed form: symne C vs pinocchio C++", err(results[CLOSED_FORM].outputs[s], C_pin.ravel())
            )
    return worst


def run_robot(name: str, work: Path, modes, repeat: int, min_time: float, closed_form: bool) -> dict:
    from symne.interop.pinocchio import to_pinocchio

    robot = load(name)
    n = robot.dof
    say(f"{name}: symne codegen (C, Christoffel by the recursion)")
    source, header, prefix, gen_seconds = generate(robot, work / f"{name}_pkg", "recursion")
    record = {
        "robot": name,
        "dof": n,
        "codegen_seconds": gen_seconds,
        "c_source_bytes": source.stat().st_size,
        "christoffel_route": christoffel_route(robot),
    }
    sources, headers, cases = [source], [header], []
    for _, _, key, fn, inputs, square in QUANTITIES:
        cases.append(pc.SymneCase(key, f"{prefix}_{fn}", tuple(inputs.split()), n * n if square else n))
    if closed_form:
        say(f"{name}: symne codegen --christoffel closed-form (the paper's route; slow)")
        cf_robot = dataclasses.replace(robot, name=f"{robot.name}_cf")
        cf_source, cf_header, cf_prefix, cf_seconds = generate(
            cf_robot, work / f"{name}_cf_pkg", "closed-form"
        )
        record["closed_form_codegen_seconds"] = cf_seconds
        record["closed_form_c_source_bytes"] = cf_source.stat().st_size
        sources.append(cf_source)
        headers.append(cf_header)
        cases.append(
            pc.SymneCase(CLOSED_FORM, f"{cf_prefix}_coriolis_matrix_christoffel", ("q", "qd"), n * n)
        )
    # The same recursion route once more under another name, compiled with the C loop's flags
    # (symne.bench.c_loop: -O2, no -march=native), to show what the flags are worth.
    o2_source, o2_header, o2_prefix, _ = generate(
        dataclasses.replace(robot, name=f"{robot.name}_o2"), work / f"{name}_o2_pkg", "recursion"
    )
    sources.append(o2_source)
    headers.append(o2_header)
    cases.append(pc.SymneCase(O2, f"{o2_prefix}_coriolis_matrix_christoffel", ("q", "qd"), n * n))
    model = to_pinocchio(robot)
    pc.write_model(model, work / f"{name}_model.txt")
    timing_states, check_states = states(robot, seed=1)
    pc.write_states(work / f"{name}_states.txt", timing_states, check_states)
    record["runs"] = {}
    for mode in modes:
        say(f"{name}: building the harness (Pinocchio {mode})")
        t = time.perf_counter()
        exe = pc.build_harness(
            work,
            f"{name}_{mode}",
            cases,
            tuple(sources),
            tuple(headers),
            mode=mode,
            source_cflags={o2_source: C_LOOP_CFLAGS},
        )
        build_seconds = time.perf_counter() - t
        say(f"{name}: timing (Pinocchio {mode}, {repeat} interleaved repeats)")
        results = pc.run_harness(
            exe, work / f"{name}_model.txt", work / f"{name}_states.txt", repeat, min_time
        )
        errors = check(robot, model, results, check_states, {c.key for c in cases})
        record["runs"][mode] = {
            "build_seconds": build_seconds,
            "best_ns": {k: r.timing.best * 1e9 for k, r in results.items()},
            "median_ns": {k: r.timing.per_call * 1e9 for k, r in results.items()},
            "errors": errors,
            "agree": all(v <= TOLERANCE for v in errors.values()),
        }
    return record


MODE_LABEL = {
    "headers": "Pinocchio header-only, -O3 -march=native",
    "library": "Pinocchio's precompiled libpinocchio_default (as called from Python)",
}


def table(result: dict) -> str:
    m = result["machine"]
    lines = [
        f"Pinocchio C++ against symne's generated C, one program per robot and Pinocchio build, cases "
        f"interleaved; one run on {m['cpu']} ({m['cores']} cores, shared), {result['date']}",
        f"Pinocchio {result['pinocchio']}, {result['compiler']}; both sides {' '.join(pc.CXXFLAGS[:3])} "
        f"(the library build: the wheel's own code); ns per call, best of {result['repeat']} repeats "
        "(median); ratio = Pinocchio / symne (> 1: symne faster)",
        "symne's coriolis_matrix_christoffel: the route symne codegen takes by default (NE* with every bit "
        "1/2: its N columns by composite bodies, in C loops vectorized across links, in a dense chain; as "
        "N sweeps in a sparse DH table; the route is named per robot); 'closed form' = --christoffel "
        "closed-form; 'symne at -O2' = the same "
        f"C compiled with the C loop's flags ({' '.join(C_LOOP_CFLAGS)}, symne.bench.c_loop)",
    ]
    for r in result["robots"]:
        route = f"; Christoffel C by {r['christoffel_route']}" if "christoffel_route" in r else ""
        size = f"C source {r['c_source_bytes'] / 1000:.0f} kB"
        lines += ["", f"{r['robot']} ({r['dof']} joints): {size}{route}"]
        for mode, run in r["runs"].items():
            best, median = run["best_ns"], run["median_ns"]
            lines.append(f"  {MODE_LABEL[mode]} (loop overhead {best[pc.OVERHEAD]:.0f} ns)")
            lines.append(f"    {'quantity':<18} {'symne C':>18} {'Pinocchio C++':>18} {'ratio':>7}")
            rows = [(q, pin_case, key) for q, pin_case, key, *_ in QUANTITIES]
            rows.insert(1, ("C, symne at -O2", "pinocchio computeCoriolisMatrix", O2))
            if CLOSED_FORM in best:
                rows.insert(2, ("C, closed form", "pinocchio computeCoriolisMatrix", CLOSED_FORM))
            for quantity, pin_case, key in rows:
                s = f"{best[key]:8.0f} ({median[key]:.0f})"
                p = f"{best[pin_case]:8.0f} ({median[pin_case]:.0f})"
                lines.append(f"    {quantity:<18} {s:>18} {p:>18} {best[pin_case] / best[key]:6.2f}x")
            worst = max(run["errors"].values())
            lines.append(
                f"    check, {CHECK_STATES} states: largest relative difference {worst:.1e} "
                f"({'all agree' if run['agree'] else 'DISAGREE'} to {TOLERANCE:g})"
            )
    return "\n".join(lines) + "\n"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", default="random7r,lwr3,dense7,panda")
    parser.add_argument("--closed-form", default="random7r", help="robots that also get the closed-form C")
    parser.add_argument("--no-library", action="store_true", help="skip the libpinocchio_default build")
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--min-time", type=float, default=0.05)
    parser.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "pinocchio-cpp"))
    args = parser.parse_args()
    try:
        pc.find_prefix()
        if pc.cxx() is None:
            raise pc.HarnessUnavailableError("no C++ compiler found (set CXX, or install g++)")
    except pc.HarnessUnavailableError as exc:
        print(f"bench_pinocchio_cpp: cannot build the Pinocchio C++ harness here: {exc}")
        return 1
    import subprocess

    import pinocchio

    modes = ("headers",) if args.no_library else ("headers", "library")
    result = {
        "machine": machine_info(),
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "pinocchio": pinocchio.__version__,
        "compiler": subprocess.run([pc.cxx(), "--version"], capture_output=True, text=True).stdout.split(
            "\n"
        )[0],
        "repeat": args.repeat,
        "robots": [],
    }
    closed = set(args.closed_form.split(",")) if args.closed_form else set()
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.robots.split(","):
            try:
                record = run_robot(name, Path(tmp), modes, args.repeat, args.min_time, name in closed)
            except pc.HarnessUnavailableError as exc:
                print(f"bench_pinocchio_cpp: cannot build the Pinocchio C++ harness here: {exc}")
                return 1
            result["robots"].append(record)
    out = Path(args.out)
    out.with_suffix(".json").write_text(json.dumps(result, indent=2) + "\n")
    text = table(result)
    out.with_suffix(".txt").write_text(text)
    print(text, end="")
    agree = all(run["agree"] for r in result["robots"] for run in r["runs"].values())
    return 0 if agree else 1


if __name__ == "__main__":
    raise SystemExit(main())
