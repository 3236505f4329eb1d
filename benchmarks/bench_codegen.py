"""Benchmark symne's code generation and the generated code, for one robot (default lwr3).

Measures

* how long ``symne codegen`` takes (with CSE; ``--raw`` also without);
* every generated C function in symne.bench's C loop (``run_harness``: the
  harness compiled with the generated source, separate translation units,
  ``symne.cbuild.TIMING_HARNESS``, so nothing is inlined into the loop)
  cycling through 64 random states, best of several repeats, after a check
  of its results against the NumPy backend;
* calls from Python (symne.bench's timer): the C backend through cffi, the
  NumPy backend, symne's numeric API and Pinocchio (``computeCoriolisMatrix``
  then ``C^T qd``), one state per call, best of several repeats;

and prints them beside each function's operation count after CSE.

``python benchmarks/bench_codegen.py [--robot lwr3] [--raw] [--christoffel closed-form] [--out FILE]
[--write-docs]``; ``--christoffel`` is passed to ``symne codegen`` (the
``*_christoffel`` routines by the recursion, the default, or in closed form,
the paper's comparison that docs/codegen.md quotes);
``--out`` also writes the report to FILE with the CPU and the load average
(``benchmarks/results/codegen-lwr3-raw.txt`` is the ``--raw`` run
docs/codegen.md quotes); ``--write-docs`` replaces the results section of
``docs/codegen.md``, each block under a marker naming FILE (docs/testing.md,
"Figures").
Timing numbers depend on the machine and its load; run on a quiet machine.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import symne
from symne.bench.c_loop import CFLAGS, OVERHEAD, CLoopCase, CLoopUnavailableError, run_harness
from symne.bench.timing import TimingOptions, measure
from symne.codegen import CATALOGUE, generate_package, import_package
from symne.codegen.render import identifier
from symne.codegen.routines import OUTPUT_SHAPES, catalogue

sys.path.insert(0, str(Path(__file__).resolve().parent))
from cpu_line import cpu_line  # noqa: E402  (benchmarks/cpu_line.py)

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs" / "codegen.md"
BEGIN, END = "<!-- bench_codegen:begin -->", "<!-- bench_codegen:end -->"
STATES = 64

TARGETS_NS = {"passivity_torque": 500, "coriolis_transpose_qd": 700, "coriolis_matrix_ne": 3000}


def time_c_loop(package, package_dir: Path, prefix: str, n: int, workdir: Path, args) -> dict:
    """ns per call of every generated C function in symne.bench's C loop, best of ``args.repeats``.

    Each function is checked at two states against the package's NumPy backend first.
    """
    rng = np.random.default_rng(12345)
    inputs = ("q", "qd", "qdd", "qd_r", "qdd_r")
    timing = {a: rng.uniform(-3, 3, (STATES, n)) for a in inputs}
    check = {a: rng.uniform(-3, 3, (2, n)) for a in inputs}
    cases = [
        CLoopCase(
            spec.name, f"{prefix}_{spec.name}", spec.arguments, math.prod(OUTPUT_SHAPES[spec.output](n))
        )
        for spec in CATALOGUE
    ]
    start = time.perf_counter()
    try:
        measured = run_harness(
            cases,
            [package_dir / f"{prefix}_dynamics.c"],
            [f"{prefix}_dynamics.h"],
            workdir / "c_loop",
            timing,
            check,
            TimingOptions(repeat=args.repeats),
            include_dirs=[package_dir],
            loops=args.iterations,
        )
    except CLoopUnavailableError as e:
        raise SystemExit(f"bench_codegen: {e}") from None
    seconds = time.perf_counter() - start
    for spec in CATALOGUE:
        for k, got in enumerate(measured[spec.name].outputs):
            want = getattr(package.numpy_backend, spec.name)(*(check[a][k] for a in spec.arguments))
            assert np.allclose(got, np.ravel(want), rtol=1e-9, atol=1e-9), spec.name
    return {
        "seconds": seconds,
        "ns": {s.name: measured[s.name].timing.best * 1e9 for s in CATALOGUE},
        "overhead_ns": measured[OVERHEAD].timing.best * 1e9,
    }


def best_us(fn, *args, min_time: float = 0.02, repeats: int = 7) -> float:
    """Best of ``repeats`` timings of ``fn(*args)``, microseconds per call (symne.bench's timer)."""
    return measure(fn, *args, options=TimingOptions(repeat=repeats, min_time=min_time)).best * 1e6


def python_calls(package, robot) -> dict:
    rng = np.random.default_rng(1)
    q, qd = rng.uniform(-2, 2, robot.dof), rng.uniform(-2, 2, robot.dof)
    c, nb = package.c_backend, package.numpy_backend
    rows = {
        "C target (`c_backend`, cffi)": best_us(c.coriolis_transpose_qd, q, qd),
        "NumPy target (`numpy_backend`)": best_us(nb.coriolis_transpose_qd, q, qd),
        "symne numeric API (dual)": best_us(symne.coriolis_transpose_qd, robot, q, qd),
    }
    try:
        import pinocchio as pin

        from symne.interop.pinocchio import to_pinocchio

        model = to_pinocchio(robot)
        data = model.createData()

        def pinocchio_ct_qd():
            return pin.computeCoriolisMatrix(model, data, q, qd).T @ qd

        got = pinocchio_ct_qd()
        assert np.allclose(got, c.coriolis_transpose_qd(q, qd), rtol=1e-9, atol=1e-9)
        rows["Pinocchio (computeCoriolisMatrix, C^T qd)"] = best_us(pinocchio_ct_qd)
    except ImportError as e:
        rows[f"Pinocchio: not available ({e.name})"] = float("nan")
    return rows


def interpreted(package, raw_package, robot, christoffel: str) -> dict:
    """The paper's MATLAB setting, in an interpreted language: raw closed form vs NE*, one state, NumPy."""
    rng = np.random.default_rng(2)
    q, qd = rng.uniform(-2, 2, robot.dof), rng.uniform(-2, 2, robot.dof)
    raw_c = raw_package.numpy_backend.coriolis_matrix_christoffel
    assert np.allclose(
        raw_c(q, qd), package.numpy_backend.coriolis_matrix_christoffel(q, qd), rtol=1e-9, atol=1e-9
    )
    route = "closed-form C" if christoffel == "closed-form" else "Christoffel C by the recursion"
    return {
        f"{route}, raw (no CSE)": best_us(raw_c, q, qd, repeats=3),
        f"{route}, CSE": best_us(package.numpy_backend.coriolis_matrix_christoffel, q, qd),
        "NE* C*, unrolled N sweeps": best_us(package.numpy_backend.coriolis_matrix_ne, q, qd),
    }


def report(args, codegen_s, raw_s, loop, calls, package, raw_rows=None) -> str:
    counts = package.OPERATION_COUNTS
    routes = {spec.name: spec.route for spec in catalogue(args.christoffel)}
    options = "" if args.christoffel == "recursion" else f" --christoffel {args.christoffel}"
    out = [
        f"Robot `{args.robot}` ({package.DOF} joints), symne {symne.__version__}, "
        f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
        f"C loop compiled with `{' '.join(CFLAGS)}` ({loop['seconds']:.1f} s to compile and run; "
        f"an empty function called the same way takes {loop['overhead_ns']:.1f} ns, included below).",
        "",
        f"* `symne codegen {args.robot}{options}`: {codegen_s:.1f} s (target: under 30 s)"
        + (f"; with `--no-cse --target numpy`: {raw_s:.1f} s" if raw_s is not None else ""),
        "",
        "| function | route | operations after CSE | written out in full | C loop (ns/call) | target |",
        "|---|---|---:|---:|---:|---|",
    ]
    for spec in CATALOGUE:
        c = counts[spec.name]
        target = TARGETS_NS.get(spec.name)
        ns = loop["ns"][spec.name]
        verdict = "" if target is None else f"< {target} ns: {'met' if ns < target else 'MISSED'}"
        out.append(
            f"| `{spec.name}` | {routes[spec.name]} | {c['after_cse']} | {c['before_cse']} | {ns:.0f} "
            f"| {verdict} |"
        )
    out += ["", "`C^T qd` called from Python, one state per call:", "", "| caller | us/call |", "|---|---:|"]
    out += [f"| {k} | {v:.2f} |" for k, v in calls.items()]
    if raw_rows:
        out += [
            "",
            "Coriolis matrix from the NumPy target, one state per call (interpreted, as in the paper):",
            "",
            "| function | us/call |",
            "|---|---:|",
        ]
        out += [f"| {k} | {v:.0f} |" for k, v in raw_rows.items()]
    return "\n".join(out)


def write_docs(text: str, source: str | None = None) -> None:
    if source:
        text = "\n\n".join(f"<!-- figures: {source} -->\n{block}" for block in text.split("\n\n"))
    doc = DOCS.read_text()
    if BEGIN not in doc or END not in doc:
        raise SystemExit(f"bench_codegen: {DOCS} has no {BEGIN} ... {END} section to replace")
    head, rest = doc.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    DOCS.write_text(f"{head}{BEGIN}\n{text}\n{END}{tail}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--robot", default="lwr3")
    parser.add_argument("--raw", action="store_true", help="also time symne codegen --no-cse")
    parser.add_argument("--christoffel", choices=("recursion", "closed-form"), default="recursion")
    parser.add_argument("--iterations", type=int, default=20000)
    parser.add_argument("--repeats", type=int, default=9)
    parser.add_argument("--out", type=Path, help="also write the report, CPU and load average to this file")
    parser.add_argument("--write-docs", action="store_true", help=f"replace the results section of {DOCS}")
    args = parser.parse_args(argv)
    load_start = os.getloadavg()
    robot = symne.load_robot(args.robot)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        os.environ.setdefault("SYMNE_BUILD_DIR", str(tmp / "build"))
        start = time.perf_counter()
        path = generate_package(args.robot, tmp / "pkg", christoffel=args.christoffel)
        codegen_s = time.perf_counter() - start
        raw_s = raw_rows = None
        package = import_package(path, "_bench_codegen_pkg")
        if args.raw:
            start = time.perf_counter()
            raw_path = generate_package(
                args.robot, tmp / "raw", targets=("numpy",), cse=False, christoffel=args.christoffel
            )
            raw_s = time.perf_counter() - start
            raw_rows = interpreted(
                package, import_package(raw_path, "_bench_codegen_raw"), robot, args.christoffel
            )
        loop = time_c_loop(package, path, identifier(robot.name), robot.dof, tmp, args)
        calls = python_calls(package, robot)
        text = report(args, codegen_s, raw_s, loop, calls, package, raw_rows)
    print(text)
    source = None
    if args.out:
        load = [" / ".join(f"{x:.2f}" for x in a) for a in (load_start, os.getloadavg())]
        args.out.write_text(
            f"benchmarks/bench_codegen.py on {cpu_line()}\n\n{text}\n\n"
            f"load average {load[0]} at the start, {load[1]} at the end\n"
        )
        source = args.out.resolve().relative_to(ROOT).as_posix()
    if args.write_docs:
        write_docs(text, source)
    return 0


if __name__ == "__main__":
    sys.exit(main())
