"""Batched ``C^T qd`` on lwr3 by chunk size: the chunking figures of docs/benchmarks-core.md.

Run from the project root::

    .venv/bin/python benchmarks/chunk_sizes.py [--out benchmarks/results/chunk-sizes-lwr3.txt]

symne's batched functions evaluate a batch in chunks of
``symne.dynamics._CHUNK`` states (8192) so that the recursion's
intermediates stay in cache.  This sets that constant for the duration of
each timing (the library is not edited) and times
``symne.coriolis_transpose_qd`` on 100 000 random lwr3 states for each size,
the whole batch at once included: CPU time of this process, in interleaved
rounds after one warm-up round, median of 7 (the machine may be shared).
The results are checked equal, bit for bit, across sizes.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from cpu_line import cpu_line  # benchmarks/cpu_line.py

import symne
import symne.dynamics

STATES = 100_000
SIZES = (2048, 4096, 8192, 16384, 32768, STATES)


def timed(robot, q, qd, size: int) -> tuple[float, np.ndarray]:
    saved = symne.dynamics._CHUNK
    symne.dynamics._CHUNK = size
    try:
        start = time.process_time()
        out = symne.coriolis_transpose_qd(robot, q, qd)
        return time.process_time() - start, out
    finally:
        symne.dynamics._CHUNK = saved


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, help="Also write the results to this file.")
    parser.add_argument("--rounds", type=int, default=7)
    args = parser.parse_args(argv)
    load = os.getloadavg()
    robot = symne.load_robot("lwr3")
    rng = np.random.default_rng(0)
    q = rng.uniform(-np.pi, np.pi, (STATES, robot.dof))
    qd = rng.uniform(-2.0, 2.0, (STATES, robot.dof))
    times = {size: [] for size in SIZES}
    reference = None
    for round_ in range(args.rounds + 1):  # round 0 warms up
        for size in SIZES:
            seconds, out = timed(robot, q, qd, size)
            if reference is None:
                reference = out
            elif not np.array_equal(out, reference):
                raise SystemExit(f"chunk size {size} changed the result")
            if round_:
                times[size].append(seconds)
    end = os.getloadavg()
    lines = [
        f"benchmarks/chunk_sizes.py on {cpu_line()}, Python {platform.python_version()}, "
        f"NumPy {np.__version__}; load average {load[0]:.2f} / {load[1]:.2f} / {load[2]:.2f} at the start, "
        f"{end[0]:.2f} / {end[1]:.2f} / {end[2]:.2f} at the end",
        f"symne.coriolis_transpose_qd (method 'dual'), lwr3, {STATES} random states (seed 0), "
        f"CPU time, median of {args.rounds} interleaved rounds; results bit-identical across sizes",
    ]
    for size in SIZES:
        label = "whole batch" if size == STATES else f"chunks of {size}"
        per_state = 1e6 * statistics.median(times[size]) / STATES
        lines.append(f"  {label:<16} {per_state:.3f} us/state")
    text = "\n".join(lines)
    print(text)
    if args.out:
        args.out.write_text(text + "\n")
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
