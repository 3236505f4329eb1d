"""How closely symne agrees with its independent oracles: the figures the README quotes.

Run from the project root::

    .venv/bin/python benchmarks/oracle_agreement.py > benchmarks/results/oracle-agreement.txt

For random spatial robots (seeded; 2 to 7 joints, standard and modified DH,
general origins, prismatic joints, rotors, tilted gravity) and the built-in
robots, the largest relative difference (max |a - b| / max |b|) of M, g, c,
C^T qd, Mdot and the inverse dynamics between symne and: Pinocchio on a
model assembled from the raw robot data (tests/reference_models.py), and the
Lagrangian of the same raw data.  The tests hold these below 1e-10.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

import pinocchio  # noqa: E402
from conftest import random_robot, random_state, rel_err  # noqa: E402
from reference_models import (  # noqa: E402
    lagrangian_terms,
    pinocchio_reference,
    pinocchio_reference_terms,
    raw_from_robot,
)

import symne  # noqa: E402

QUANTITIES = ("M", "g", "c", "C^T qd", "Mdot", "tau")


def symne_terms(robot, s):
    q, qd, qdd = s["q"], s["qd"], s["qdd"]
    return {
        "M": symne.mass_matrix(robot, q),
        "g": symne.gravity_torques(robot, q),
        "c": symne.coriolis_vector(robot, q, qd),
        "C^T qd": symne.coriolis_transpose_qd(robot, q, qd),
        "Mdot": symne.mass_matrix_derivative(robot, q, qd),
        "tau": symne.rnea(robot, q, qd, qdd),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, default=200, help="random robots (default 200)")
    args = parser.parse_args()
    worst = {"Pinocchio": dict.fromkeys(QUANTITIES, 0.0), "Lagrangian": dict.fromkeys(QUANTITIES, 0.0)}
    cases = []
    for seed in range(args.robots):
        rng = np.random.default_rng(seed)
        robot = random_robot(rng, 2 + seed % 6)
        cases.append((f"random seed {seed}", robot, random_state(rng, robot)))
    for name in ("lwr3", "puma560", "stanford"):
        robot = symne.load_robot(name)
        cases.append((name, robot, random_state(np.random.default_rng(len(name)), robot)))
    where = {}
    for label, robot, s in cases:
        ours = symne_terms(robot, s)
        raw = raw_from_robot(robot)
        pin = pinocchio_reference_terms(pinocchio_reference(raw), s["q"], s["qd"], s["qdd"])
        lag = lagrangian_terms(raw, s["q"], s["qd"])
        lag["tau"] = lag["M"] @ s["qdd"] + lag["c"] + lag["g"]
        for oracle, ref in (("Pinocchio", pin), ("Lagrangian", lag)):
            for k in QUANTITIES:
                e = rel_err(ours[k], ref[k])
                if e > worst[oracle][k]:
                    worst[oracle][k], where[oracle, k] = e, label
    print(
        f"symne against independent oracles on {platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, numpy {np.__version__}, pinocchio {pinocchio.__version__}"
    )
    print(f"{args.robots} random spatial robots (2-7 joints) and lwr3, puma560, stanford; one state each")
    print("largest relative difference max|symne - oracle| / max|oracle|, and where")
    for oracle, errors in worst.items():
        print(f"  {oracle}:")
        for k, e in errors.items():
            print(f"    {k:7s} {e:.1e}  ({where.get((oracle, k), '-')})")
    overall = max(max(e.values()) for e in worst.values())
    print(f"overall largest: {overall:.1e}")


if __name__ == "__main__":
    main()
