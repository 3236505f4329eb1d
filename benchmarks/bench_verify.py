"""Benchmark ``symne verify``: time and peak memory against the number of joints.

Every case runs in a fresh Python process, so its peak resident memory
(``ru_maxrss``) is its own; the process reports wall time, CPU time (user +
system: the machine may be shared), the peak memory and what it proved.
Series:

* symbolic engine, world formulation (the default: superposition over links),
  ``N = 2 ..`` until a case takes longer than ``--budget`` seconds;
* the same with ``--quick`` (a refuted variant's ``C*`` is no longer formed);
* symbolic, one monolithic polynomial problem (``--no-split``): why the split;
* symbolic, the paper's DH formulation;
* symbolic, SymPy's sparse polynomial rings instead of python-flint;
* exact engine (prime fields), ``N`` up to 200 and beyond;
* concrete robots (lwr3, puma560), both engines.

``python benchmarks/bench_verify.py [--budget 60] [--out FILE] [--write-docs]``;
``--out`` writes the table, with the machine and its load average at the start
and the end of the run, to FILE (``benchmarks/results/verify.txt`` is the
committed run the docs quote); ``--write-docs`` replaces the results section of
``docs/verify.md`` with the same table (with ``--from FILE``: the table of an
earlier ``--out`` file, without running anything).
``--case JSON`` runs one case (used by the driver).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs" / "verify.md"
BEGIN, END = "<!-- bench_verify:begin -->", "<!-- bench_verify:end -->"

SERIES = [
    ("symbolic, world (default)", {}, [2, 3, 4, 5, 6, 7, 8, 10, 12, 14, 16, 20, 24]),
    ("symbolic, world, --quick", {"exhaustive": False}, [7, 12, 16, 20, 24, 30]),
    ("symbolic, world, --no-split", {"split": False}, [2, 3, 4, 5, 6, 7, 8]),
    ("symbolic, DH", {"formulation": "dh"}, [2, 3, 4, 5]),
    ("symbolic, world, SymPy rings", {"backend": "sympy"}, [2, 3, 4, 5, 6, 7]),
    ("exact, world", {"engine": "exact"}, [7, 12, 50, 100, 200, 300]),
    ("exact, DH", {"engine": "exact", "formulation": "dh"}, [7, 12, 50]),
]
ROBOTS = [("lwr3", "symbolic"), ("lwr3", "exact"), ("puma560", "symbolic"), ("puma560", "exact")]


def run_case(case: dict) -> dict:
    """One verification in this process; returns its measurements."""
    import symne
    from symne.verify import verify_variants

    options = dict(case)
    if "robot" in options:
        options["robot"] = symne.load_robot(options["robot"])
    baseline = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    cpu0, wall0 = time.process_time(), time.perf_counter()
    report = verify_variants(**options)
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return {
        "wall": wall,
        "cpu": cpu,
        "peak_mib": peak,
        "baseline_mib": baseline,
        "passing": report.passing,
        "consistent": report.consistent,
        "tasks": report.tasks,
    }


def measure(case: dict, timeout: float) -> dict:
    """``run_case`` in a fresh process; ``{"timeout": True}`` past ``timeout`` seconds."""
    cmd = [sys.executable, __file__, "--case", json.dumps(case)]
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False)
    except subprocess.TimeoutExpired:
        return {"timeout": True}
    if done.returncode != 0:
        return {"error": (done.stderr.strip().splitlines() or ["failed"])[-1]}
    return json.loads(done.stdout)


def _row(label: str, n, result: dict) -> str:
    if result.get("timeout"):
        return f"| {label} | {n} | > budget | | | |"
    if "error" in result:
        return f"| {label} | {n} | error: {result['error']} | | | |"
    ok = ", ".join(result["passing"]) if len(result["passing"]) < 16 else "all 16"
    if not result["consistent"]:
        ok += " (SANITY CHECK FAILED)"
    return f"| {label} | {n} | {result['wall']:.2f} | {result['cpu']:.2f} | {result['peak_mib']:.0f} | {ok} |"


def write_docs(text: str) -> None:
    """Replace the results section of docs/verify.md, marked with its source (docs/testing.md, "Figures")."""
    doc = DOCS.read_text()
    start, end = doc.index(BEGIN) + len(BEGIN), doc.index(END)
    marker = "<!-- figures: benchmarks/results/verify.txt -->"
    DOCS.write_text(doc[:start] + "\n" + marker + "\n" + text + "\n" + doc[end:])
    print(f"wrote {DOCS}")


def cpu_model() -> str:
    from symne.bench.runner import machine_info

    return machine_info()["cpu"]


def _load(averages: tuple[float, float, float]) -> str:
    return " / ".join(f"{a:.2f}" for a in averages)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", help=argparse.SUPPRESS)
    parser.add_argument("--budget", type=float, default=60.0, help="Seconds per case before a series stops.")
    parser.add_argument("--out", type=Path, help="Also write the table, machine and load to this file.")
    parser.add_argument("--write-docs", action="store_true", help="Write the table into docs/verify.md.")
    parser.add_argument("--from", dest="source", type=Path, help="With --write-docs: the table of this file.")
    args = parser.parse_args(argv)
    if args.case:
        print(json.dumps(run_case(json.loads(args.case))))
        return 0
    if args.source:
        if not args.write_docs:
            parser.error("--from goes with --write-docs")
        write_docs(args.source.read_text().split("\n", 1)[1].rstrip("\n"))
        return 0

    load_start = os.getloadavg()
    rows, baselines = [], []

    def record(label: str, n, result: dict) -> None:
        rows.append(_row(label, n, result))
        if "baseline_mib" in result:
            baselines.append(result["baseline_mib"])
        print(rows[-1], flush=True)

    for label, options, sizes in SERIES:
        for n in sizes:
            result = measure({"dof": n, **options}, timeout=args.budget * 3)
            record(label, n, result)
            if result.get("timeout") or result.get("wall", 0) > args.budget:
                break
    for name, engine in ROBOTS:
        result = measure({"robot": name, "engine": engine}, timeout=args.budget * 3)
        record(f"{engine}, robot {name}", "", result)
    load_end = os.getloadavg()
    base = f"{min(baselines):.0f}-{max(baselines):.0f} MiB" if baselines else "unknown"
    cpu = cpu_model()
    lines = [
        f"Measured {time.strftime('%Y-%m-%d')} on {cpu}, {platform.machine()}, {os.cpu_count()} cores "
        f"(shared with other work: CPU time is the steadier number), Python {platform.python_version()}; "
        f"load average (1, 5, 15 min) {_load(load_start)} at the start, {_load(load_end)} at the end; "
        "each case in a fresh process, one job.  Peak = peak resident memory of that process "
        f"({base} of it is there before the case starts: Python, NumPy and symne, before SymPy and "
        "python-flint are imported).  "
        f"A series stops after the first case over {args.budget:.0f} s; "
        f"`> budget` is a case stopped at {3 * args.budget:.0f} s.",
        "",
        "| engine, formulation | N | wall s | CPU s | peak MiB | skew-consistent |",
        "|---|---|---|---|---|---|",
        *rows,
    ]
    text = "\n".join(lines)
    if args.out:
        args.out.write_text(f"python benchmarks/bench_verify.py --budget {args.budget:g}\n{text}\n")
        print(f"wrote {args.out}")
    if args.write_docs:
        write_docs(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
