"""The routines of a compiled robot: every NE*-based function of the numeric API, and nothing else.

No closed form (Christoffel symbols), so that generating a 7-joint arm takes seconds.  The routines
of the codegen catalogue keep their names; what the numeric API has beyond them is computed from
these (``Mdot = C* + C*^T``, NE* without gravity as NE* minus ``g``): each printed routine costs
about a second of a cold compile.  ``coriolis_matrix`` is one routine per variant,
``coriolis_matrix_ne_<variant>``, for every variant :func:`matrix_variants` names, so a variant symne
learns is compiled without a change here.
"""

from __future__ import annotations

from ..codegen.routines import CATALOGUE, NE_STAR, RoutineSpec, build_routine, build_routines
from ..codegen.terms import SymbolicDynamics
from ..variants import Variant
from .names import OBSERVER_TERMS, matrix_routine, matrix_variants

#: Catalogue routines compiled as they are (``observer_terms`` too, derived below).
FROM_CATALOGUE = (
    "mass_matrix",
    "gravity_torques",
    "coriolis_vector",
    "coriolis_transpose_qd",
    "momentum",
    "inverse_dynamics",
    "passivity_torque",
)


def _matrix_spec(variant) -> RoutineSpec:
    return RoutineSpec(
        matrix_routine(variant),
        f"Coriolis matrix ``C*(q, qd)`` of NE* variant {variant}: column j is ``NE*_0(q, qd, e_j, 0)``.",
        "",
        ("q", "qd"),
        "matrix",
        "C*(q, qd)",
        NE_STAR,
    )


def _unit(n, j):
    return [1 if k == j else None for k in range(n)]


def derive(robot, variant: Variant, progress=None) -> list:
    """Every routine of the compiled robot, derived from the recursion on symbolic scalars."""
    dyn = SymbolicDynamics(robot, variant)
    n = dyn.n
    routines = build_routines(dyn, names=FROM_CATALOGUE, progress=progress)
    by_name = {spec.name: spec for spec in CATALOGUE}
    p, beta = dyn.observer_terms()
    # CSE of p and beta apart: together it can take minutes on a dense arm (see build_routine).
    routines.append(build_routine(by_name[OBSERVER_TERMS], p + beta, n, True, groups=(n, n)))
    s = dyn.symbols
    for v in matrix_variants(variant):
        if progress is not None:
            progress(matrix_routine(v))
        columns = [dyn.sweep(s["qd"], _unit(n, j), None, variant=v) for j in range(n)]
        entries = [x for row in zip(*columns, strict=True) for x in row]
        routines.append(build_routine(_matrix_spec(v), entries, n, True))
    return routines
