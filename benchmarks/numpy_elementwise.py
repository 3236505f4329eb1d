"""What one NumPy elementwise operation costs here: the figures of docs/benchmarks-core.md, "What it took".

Run from the project root::

    .venv/bin/python benchmarks/numpy_elementwise.py [--out benchmarks/results/numpy-elementwise.txt]

On float64 arrays of 8192 elements (the chunk size of symne's batched
functions): nanoseconds per element of ``cos``, ``sin``, ``tan``, a multiply
and an add, and the microseconds of one call on a 1-element array (the fixed
cost a chunk spreads over its states).  CPU time of this process, best of 7
repetitions (the machine may be shared).
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np
from cpu_line import cpu_line  # benchmarks/cpu_line.py

CHUNK = 8192


def best_cpu(fn, calls: int, repeat: int = 7) -> float:
    """Best CPU seconds per call of ``fn`` over ``repeat`` runs of ``calls`` calls."""
    times = []
    for _ in range(repeat):
        start = time.process_time()
        for _ in range(calls):
            fn()
        times.append((time.process_time() - start) / calls)
    return min(times)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, help="Also write the results to this file.")
    args = parser.parse_args(argv)
    load = os.getloadavg()
    rng = np.random.default_rng(0)
    x = rng.uniform(-np.pi, np.pi, CHUNK)
    y = rng.uniform(-np.pi, np.pi, CHUNK)
    out = np.empty(CHUNK)
    one = x[:1].copy()
    cases = {
        "cos": lambda: np.cos(x, out=out),
        "sin": lambda: np.sin(x, out=out),
        "tan": lambda: np.tan(x, out=out),
        "multiply": lambda: np.multiply(x, y, out=out),
        "add": lambda: np.add(x, y, out=out),
    }
    lines = [
        f"benchmarks/numpy_elementwise.py on {cpu_line()}, "
        f"Python {platform.python_version()}, NumPy {np.__version__}; "
        f"load average {load[0]:.2f} / {load[1]:.2f} / {load[2]:.2f} at the start; "
        f"float64 arrays of {CHUNK} elements, best CPU time of 7 repetitions"
    ]
    for name, fn in cases.items():
        lines.append(f"  {name:<9} {1e9 * best_cpu(fn, 2000) / CHUNK:.2g} ns per element")
    overhead = best_cpu(lambda: one * one, 200_000)  # as a sweep writes it: a new array
    lines.append(f"  one multiply (a * b, a new array) on 1 element: {1e6 * overhead:.2g} us")
    text = "\n".join(lines)
    print(text)
    if args.out:
        args.out.write_text(text + "\n")
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
