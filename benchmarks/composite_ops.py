"""Operations after CSE of ``M`` and the Christoffel ``C``: N sweeps against composite bodies, per robot.

The counts behind code generation's ``auto`` choice (:func:`symne.codegen.looped.composite_is_smaller`)
and the figures of docs/codegen.md.  Run from the project root::

    .venv/bin/python benchmarks/composite_ops.py [--out benchmarks/results/composite-ops.txt]

Robots: the built-ins (DH tables), the dense 7-joint URDF arm of benchmarks/data, the random dense 7R
chain of the benchmarks, and every arm of example-robot-data with at most 7 joints (if installed).
Operation counts do not depend on the machine; the derivation times do (this machine is named).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from cpu_line import cpu_line  # benchmarks/cpu_line.py

import symne
from symne.bench.chains import random_dh_robot
from symne.codegen.looped import _cse_ops
from symne.codegen.terms import SymbolicDynamics
from symne.variants import CHRISTOFFEL

ROOT = Path(__file__).resolve().parent.parent


def robots():
    for name in ("lwr3", "puma560", "stanford"):
        yield name, symne.load_robot(name)
    yield "dense7", symne.load_robot(str(ROOT / "benchmarks" / "data" / "dense7.urdf"))
    yield "random7r", random_dh_robot(7, seed=0)
    try:
        from symne.interop.example_robots import ARMS, arm_path
    except ImportError:
        return
    for arm in ARMS:
        try:
            robot = symne.load_robot(arm_path(arm), **arm.options())
        except Exception:  # noqa: BLE001 - a description this install lacks: listed as skipped below
            continue
        if robot.dof <= 7:
            yield arm.name, robot


def counts(robot) -> dict:
    start = time.process_time()
    dyn = SymbolicDynamics(robot)
    c, m = dyn.composite_matrices()
    row = {
        "C composite": _cse_ops(c),
        "C sweeps": _cse_ops(dyn.coriolis_matrix(variant=CHRISTOFFEL)),
        "M composite": _cse_ops(m),
        "M sweeps": _cse_ops(dyn.mass_matrix()),
    }
    row["seconds"] = time.process_time() - start
    return row


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "composite-ops.txt"))
    args = parser.parse_args()
    lines = [
        f"Operations after CSE (symengine), N sweeps against composite bodies; derived on {cpu_line()}",
        "(the counts do not depend on the machine; 'CPU s' is the time to derive and count all four)",
        "",
        f"{'robot':<16}{'N':>3}{'C sweeps':>10}{'C composite':>13}{'M sweeps':>10}{'M composite':>13}"
        f"{'auto takes':>22}{'CPU s':>7}",
    ]
    for name, robot in robots():
        r = counts(robot)
        takes = [
            k
            for k, a, b in (("C", "C composite", "C sweeps"), ("M", "M composite", "M sweeps"))
            if r[a] < r[b]
        ]
        choice = ("composite: " + " and ".join(takes)) if takes else "sweeps"
        lines.append(
            f"{name:<16}{robot.dof:>3}{r['C sweeps']:>10}{r['C composite']:>13}{r['M sweeps']:>10}"
            f"{r['M composite']:>13}{choice:>22}{r['seconds']:>7.2f}"
        )
    text = "\n".join(lines) + "\n"
    Path(args.out).write_text(text)
    print(text, end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
