"""How closely symne agrees with its independent oracles: the figures the README quotes.

Run from the project root::

    .venv/bin/python benchmarks/oracle_agreement.py > benchmarks/results/oracle-agreement.txt

For random spatial robots (seeded; 2 to 7 joints, standard and modified DH,
general origins, prismatic joints, rotors, tilted gravity) and the built-in
robots, the largest relative difference (max |a - b| / max |b|) of M, g, c,
C^T qd, Mdot and the inverse dynamics between symne and: Pinocchio on a
model assembled from the raw robot data (tests/reference_models.py), and the
Lagrangian of the same raw data.  The tests hold these below 1e-10.
Then the URDF arm of the tests (tests/data/arm_fixed_offsets.urdf) against
Pinocchio's own URDF parser, at the ten states of
tests/test_loaders.py::test_arm_with_fixed_offsets_matches_pinocchio.
"""

from __future__ import annotations

import argparse
import math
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

sys.path.insert(0, str(ROOT / "benchmarks"))
from cpu_line import cpu_line  # noqa: E402  (benchmarks/cpu_line.py)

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
        f"symne against independent oracles on {cpu_line()}, "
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
    urdf_arm()


def urdf_arm() -> None:
    """symne's URDF reader against ``pinocchio.buildModelFromUrdf`` on the tests' arm."""
    path = ROOT / "tests" / "data" / "arm_fixed_offsets.urdf"
    robot = symne.load_robot(str(path))
    model = pinocchio.buildModelFromUrdf(str(path))
    data = model.createData()
    rng = np.random.default_rng(20240613)
    worst = {"M": 0.0, "tau": 0.0, "g": 0.0}
    for _ in range(10):
        q = rng.uniform(-math.pi, math.pi, 5)
        q[2] = rng.uniform(-0.2, 0.3)  # the prismatic joint
        qd, qdd = rng.uniform(-2, 2, (2, 5))
        # Pinocchio stores a continuous joint as (cos q, sin q).
        qp = []
        for joint, qi in zip(model.joints[1:], q, strict=True):
            qp += [math.cos(qi), math.sin(qi)] if joint.nq == 2 else [qi]
        qp = np.array(qp)
        m_pin = pinocchio.crba(model, data, qp)
        m_pin = np.triu(m_pin) + np.triu(m_pin, 1).T
        errors = {
            "M": rel_err(symne.mass_matrix(robot, q), m_pin),
            "tau": rel_err(symne.rnea(robot, q, qd, qdd), pinocchio.rnea(model, data, qp, qd, qdd)),
            "g": rel_err(
                symne.gravity_torques(robot, q), pinocchio.computeGeneralizedGravity(model, data, qp)
            ),
        }
        worst = {k: max(worst[k], e) for k, e in errors.items()}
    print(
        f"{path.relative_to(ROOT)} against pinocchio.buildModelFromUrdf, 10 states, "
        "largest relative difference:"
    )
    print("  " + ", ".join(f"{k} {e:.1e}" for k, e in worst.items()))


if __name__ == "__main__":
    main()
