"""Batched ``C(q, qd)^T qd`` on lwr3: symne against a Python loop over Pinocchio, same machine, same run.

Run from the project root::

    .venv/bin/python benchmarks/bench_coriolis_transpose.py [--states 100000] [--repeat 7] [--json]
        [--out FILE]

``--out`` also writes what is printed to FILE (``benchmarks/results/coriolis-transpose-lwr3.txt``
is the run docs/benchmarks-core.md quotes).

symne evaluates all states in one batched call of
``symne.coriolis_transpose_qd`` (both methods: ``"dual"``, the O(N) default,
and ``"sweeps"``, the paper's N sweeps).  Pinocchio has no batched API, so a
Python loop calls ``pinocchio.computeCoriolisMatrix(model, data, q, qd).T @ qd``
state by state, on the model :func:`symne.interop.pinocchio.to_pinocchio`
builds from the same robot.  Each timing is the median of ``--repeat`` runs
after one warm-up run; the results are checked against each other before any
number is printed, so a fast wrong answer cannot pass.  Target (issue 2):
symne's states per second at least 3 times Pinocchio's.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import platform
import statistics
import sys
import time

import numpy as np

import symne

TARGET_RATIO = 3.0
CHECK_TOLERANCE = 1e-10  # relative, against Pinocchio on every state


def interleaved_times(cases: dict, repeat: int) -> tuple[dict, dict]:
    """Wall and CPU times of each case over ``repeat`` rounds, after one warm-up round.

    The cases take turns within each round, so on a shared machine a burst of
    load from elsewhere slows all of them rather than only the one running.
    CPU time (this process only) is reported next to wall time because it is
    far less sensitive to other jobs on the machine.
    """
    wall = {name: [] for name in cases}
    cpu = {name: [] for name in cases}
    for round_ in range(repeat + 1):
        for name, fn in cases.items():
            start, start_cpu = time.perf_counter(), time.process_time()
            fn()
            if round_:  # round 0 warms caches, lazy imports and first allocations
                wall[name].append(time.perf_counter() - start)
                cpu[name].append(time.process_time() - start_cpu)
    return wall, cpu


def random_states(robot, count: int, seed: int):
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (count, robot.dof))
    qd = rng.uniform(-2.0, 2.0, (count, robot.dof))
    return q, qd


def pinocchio_loop(pin, model, data, q, qd):
    out = np.empty_like(qd)
    for k in range(q.shape[0]):
        out[k] = pin.computeCoriolisMatrix(model, data, q[k], qd[k]).T @ qd[k]
    return out


def relative_error(a, b) -> float:
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def machine() -> dict:
    return {
        "machine": platform.machine(),
        "processor": cpu_model(),
        "cpus": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "OPENBLAS_CORETYPE": os.environ.get("OPENBLAS_CORETYPE", ""),
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="lwr3", help="built-in name or robot file (default lwr3)")
    parser.add_argument("--states", type=int, default=100_000, help="number of random states (100000)")
    parser.add_argument("--repeat", type=int, default=7, help="timed runs per case; the median is kept (7)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true", help="print the results as JSON")
    parser.add_argument("--out", help="also write the output to this file")
    args = parser.parse_args(argv)
    if args.states < 1 or args.repeat < 1:
        parser.error("--states and --repeat must be positive")

    try:
        import pinocchio as pin

        from symne.interop.pinocchio import to_pinocchio
    except ImportError:
        print("error: this benchmark needs Pinocchio: pip install pin", file=sys.stderr)
        return 2

    load_start = list(os.getloadavg())
    robot = symne.load_robot(args.robot)
    q, qd = random_states(robot, args.states, args.seed)
    model = to_pinocchio(robot)
    data = model.createData()

    reference = pinocchio_loop(pin, model, data, q, qd)
    results = {}
    for method in ("dual", "sweeps"):
        out = symne.coriolis_transpose_qd(robot, q, qd, method=method)
        err = relative_error(out, reference)
        if not err < CHECK_TOLERANCE:
            print(f"error: symne {method} differs from Pinocchio by {err:.3g} (relative)", file=sys.stderr)
            return 1
        results[method] = err

    cases = {
        "pinocchio loop": (
            "computeCoriolisMatrix(q, qd).T @ qd",
            lambda: pinocchio_loop(pin, model, data, q, qd),
            None,
        ),
        "symne dual": (
            "coriolis_transpose_qd(method='dual')",
            lambda: symne.coriolis_transpose_qd(robot, q, qd, method="dual"),
            results["dual"],
        ),
        "symne sweeps": (
            "coriolis_transpose_qd(method='sweeps')",
            lambda: symne.coriolis_transpose_qd(robot, q, qd, method="sweeps"),
            results["sweeps"],
        ),
    }
    times, cpu_times = interleaved_times({name: fn for name, (_, fn, _) in cases.items()}, args.repeat)
    pin_seconds = statistics.median(times["pinocchio loop"])
    pin_cpu = statistics.median(cpu_times["pinocchio loop"])
    rows = []
    for name, (call, _, err) in cases.items():
        seconds = statistics.median(times[name])
        cpu = statistics.median(cpu_times[name])
        rows.append(
            {
                "case": name,
                "call": call,
                "seconds": seconds,
                "best_seconds": min(times[name]),
                "cpu_seconds": cpu,
                "us_per_state": 1e6 * seconds / args.states,
                "cpu_us_per_state": 1e6 * cpu / args.states,
                "states_per_second": args.states / seconds,
                "ratio_vs_pinocchio": pin_seconds / seconds,
                "cpu_ratio_vs_pinocchio": pin_cpu / cpu,
                "max_relative_error_vs_pinocchio": err,
            }
        )
    ratio = rows[1]["ratio_vs_pinocchio"]
    load = os.getloadavg()
    report = {
        "robot": robot.name,
        "dof": robot.dof,
        "states": args.states,
        "repeat": args.repeat,
        "statistic": "median of interleaved runs after one warm-up round",
        "pinocchio": pin.__version__,
        "machine": machine(),
        "load_average_start": load_start,
        "load_average_end": list(load),
        "cases": rows,
        "ratio": ratio,
        "cpu_ratio": rows[1]["cpu_ratio_vs_pinocchio"],
        "target_ratio": TARGET_RATIO,
        "target_met": ratio >= TARGET_RATIO,
    }
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        if args.json:
            print(json.dumps(report, indent=2))
        else:
            print_table(report)
    print(out.getvalue(), end="")
    if args.out:
        with open(args.out, "w") as f:
            f.write(out.getvalue())
    return 0


def print_table(report: dict) -> None:
    m = report["machine"]
    print(
        f"C^T qd on {report['robot']} ({report['dof']} DOF), {report['states']} random states, "
        f"median of {report['repeat']} interleaved runs after a warm-up round"
    )
    print(
        f"machine: {m['machine']} {m['processor']}, {m['cpus']} CPUs; Python {m['python']}, "
        f"NumPy {m['numpy']}, Pinocchio {report['pinocchio']}"
    )
    start, end = report["load_average_start"], report["load_average_end"]
    print(
        "load average (1, 5, 15 min): "
        + " / ".join(f"{x:.2f}" for x in start)
        + " at the start, "
        + " / ".join(f"{x:.2f}" for x in end)
        + " at the end"
    )
    print()
    header = (
        "case",
        "seconds",
        "us/state",
        "states/s",
        "x pinocchio",
        "CPU us/state",
        "x (CPU)",
        "rel. error",
    )
    widths = (16, 9, 9, 11, 12, 13, 8, 11)
    print(
        " ".join(
            f"{h:<{w}}" if i == 0 else f"{h:>{w}}"
            for i, (h, w) in enumerate(zip(header, widths, strict=True))
        )
    )
    for c in report["cases"]:
        err = c["max_relative_error_vs_pinocchio"]
        err = "-" if err is None else f"{err:.1e}"
        print(
            f"{c['case']:<16} {c['seconds']:>9.4f} {c['us_per_state']:>9.3f} "
            f"{c['states_per_second']:>11,.0f} {c['ratio_vs_pinocchio']:>12.2f} "
            f"{c['cpu_us_per_state']:>13.3f} {c['cpu_ratio_vs_pinocchio']:>8.2f} {err:>11}"
        )
    print()
    verdict = "met" if report["target_met"] else "NOT met"
    print(f"ratio, symne dual / pinocchio (states per second): {report['ratio']:.2f} (CPU time: ", end="")
    print(f"{report['cpu_ratio']:.2f})")
    print(f"target >= {report['target_ratio']:g}: {verdict}")


if __name__ == "__main__":
    sys.exit(main())
