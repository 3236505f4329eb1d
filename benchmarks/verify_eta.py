"""Is the ETA of ``symne verify`` honest?  Progress weighted by problem cost against counted problems.

    .venv/bin/python benchmarks/verify_eta.py 16

Runs the symbolic proof for a general N-joint chain twice: once with the
progress units symne uses (each split problem weighted by its estimated cost,
``symne.verify.engines.cost``), once counting problems as equal, and prints
at 10, 25, 50 and 75 % of the run the fraction reported done, the ETA a
progress bar would show (elapsed / done * remaining) and the time actually
left.  Output of one run: ``benchmarks/results/verify-eta.txt``.
"""

from __future__ import annotations

import sys
import time

import symne.verify.engines as engines
from symne.verify import verify_variants


def run(n: int) -> list[str]:
    start = time.perf_counter()
    log, state = [], {"total": 0, "done": 0}

    def progress(total, step=None):
        if total is not None:
            state["total"] = total
            return
        state["done"] += step
        log.append((time.perf_counter() - start, state["done"] / state["total"]))

    seconds = verify_variants(n, progress=progress).seconds
    lines = []
    for share in (0.1, 0.25, 0.5, 0.75):
        t, done = next((t, f) for t, f in log if t >= share * seconds)
        lines.append(
            f"  at {t:6.1f} s ({share:.0%} of {seconds:.1f} s): {done:4.0%} reported done, "
            f"ETA {t / done - t:6.1f} s, actually left {seconds - t:6.1f} s"
        )
    return lines


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 16
    from symne.bench.runner import machine_info

    m = machine_info()
    print(
        f"symne verify --dof {n} (symbolic, world formulation, split); {m['cpu']}, {m['cores']} cores, "
        f"Python {m['versions']['python']}, one run on a shared machine"
    )
    print("progress weighted by problem cost (what symne verify shows):")
    print("\n".join(run(n)))
    weighted = engines.cost
    engines.cost = lambda key: 1
    try:
        print("every problem counted alike (before):")
        print("\n".join(run(n)))
    finally:
        engines.cost = weighted


if __name__ == "__main__":
    main()
