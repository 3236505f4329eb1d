"""``verify --robot`` that is sound and bounded: the general theorem, then the robot's own numbers.

A concrete robot's constants are numbers, so its monolithic symbolic problem
cannot be split over links and grows fast with N (panda: about a minute and
hundreds of MB; xArm7 and Baxter: many GB).  Two cheaper facts decide it:

1. **The general theorem** for the robot's joint string.  The symbolic proof
   in free world-frame variables (split over links, seconds at N = 12) shows
   ``Mdot = C* + C*^T`` as a polynomial identity for *every* serial chain with
   these joint types.  A robot is one point of that family, so each variant it
   proves is skew-consistent on this robot, exactly.
2. **The robot's own numbers**, in prime fields (the exact engine): a variant
   that fails there has an exact non-zero residue, a proof that it fails on
   this robot.  A variant that fails in general but passes here is a property
   of the robot's degenerate geometry (all axes parallel, say); that pass is
   probabilistic, with the Schwartz-Zippel bound stated.

A variant passing in general can never fail on the robot; if it did, the
report says so rather than choose.
"""

from __future__ import annotations

import time

from ..model import Robot

STATEMENT = (
    "theorem: a variant proved for the general chain with these joint types (exact polynomial identities "
    "in free world-frame axes, points, inertias and masses) holds for this robot, which is one such chain; "
    "robot: a variant failing on the robot's own numbers fails exactly (a non-zero residue), one passing "
    "there but not in general passes with the false-pass bound stated (degenerate geometry)"
)


def verify_robot(robot: Robot, *, variants, trials, seed, jobs, exhaustive, polynomials, progress=None):
    """The report for ``robot`` from the general theorem and exact evaluation (see the module notes)."""
    from .engines import verify_variants

    started = time.perf_counter()
    general = verify_variants(
        joints=robot.joint_types,
        engine="symbolic",
        polynomials=polynomials,
        variants=variants,
        jobs=jobs,
        exhaustive=False,  # verdicts only: a failed variant needs no further C*
    )
    own = verify_variants(
        robot=robot,
        engine="exact",
        variants=variants,
        trials=trials,
        seed=seed,
        jobs=jobs,
        exhaustive=exhaustive,
        progress=progress,
    )
    contradictions = []
    for mine, theorem in zip(own.variants, general.variants, strict=True):
        if theorem.skew_consistent:
            if not mine.skew_consistent:
                contradictions.append(mine.variant)
                mine.proof = "contradiction"
                continue
            mine.proof = "theorem"
            mine.false_pass_bound = None
        elif mine.skew_consistent:
            mine.proof = "robot (random points)"
        else:
            mine.proof = "robot (exact witness)"
    own.engine = "auto"
    own.polynomials = polynomials
    own.seconds = time.perf_counter() - started
    own.method = f"{general.method}; then {own.method}"
    own.strategy = {
        "theorem": {
            "joints": general.joints,
            "passing": general.passing,
            "seconds": round(general.seconds, 6),
            "polynomials": polynomials,
            "backend": polynomials,  # the old key
        },
        "robot": {
            "engine": "exact",
            "passing": [r.variant for r in own.variants if r.proof != "theorem" and r.skew_consistent],
            "trials": trials,
            "seconds": round(own.seconds - general.seconds, 6),
        },
        "contradictions": contradictions,
        "statement": STATEMENT,
    }
    return own
