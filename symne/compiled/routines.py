"""The routines of a compiled robot: every NE*-based function of the numeric API, and nothing else.

No closed form (Christoffel symbols), so that generating a 7-joint arm takes seconds.  The routines
of the codegen catalogue keep their names; what the numeric API has beyond them is computed from
these (``Mdot = C* + C*^T``, NE* without gravity as NE* minus ``g``): each printed routine costs
about a second of a cold compile.  ``coriolis_matrix`` is one routine per variant,
``coriolis_matrix_ne_<variant>``, for every variant :func:`matrix_variants` names but the one
:func:`derived_matrix` forms from two others (``C*_1110 = 2 C_chr - C*_0001``), so a variant symne
learns is compiled without a change here.
"""

from __future__ import annotations

from ..codegen.looped import composite_names
from ..codegen.routines import CATALOGUE, COMPOSITE, NE_STAR, RoutineSpec, build_routine, build_routines
from ..codegen.terms import SymbolicDynamics
from ..variants import CHRISTOFFEL, Variant
from .names import OBSERVER_TERMS, derived_matrix, matrix_routine, matrix_variants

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


def _matrix_spec(variant, composite: bool = False) -> RoutineSpec:
    how = "by composite bodies (symne.composite)" if composite else "column j is ``NE*_0(q, qd, e_j, 0)``"
    return RoutineSpec(
        matrix_routine(variant),
        f"Coriolis matrix ``C*(q, qd)`` of NE* variant {variant}: {how}.",
        "",
        ("q", "qd"),
        "matrix",
        "C*(q, qd)",
        COMPOSITE if composite else NE_STAR,
    )


def _unit(n, j):
    return [1 if k == j else None for k in range(n)]


def derive(robot, variant: Variant, progress=None) -> list:
    """Every routine of the compiled robot, derived from the recursion on symbolic scalars."""
    dyn = SymbolicDynamics(robot, variant)
    n = dyn.n
    # M and the Christoffel C by composite bodies where code generation's "auto" takes them.
    composite = composite_names("auto", robot)
    routines = build_routines(
        dyn, names=FROM_CATALOGUE, progress=progress, composite=composite & {"mass_matrix"}
    )
    by_name = {spec.name: spec for spec in CATALOGUE}
    p, beta = dyn.observer_terms()
    # CSE of p and beta apart: together it can take minutes on a dense arm (see build_routine).
    routines.append(build_routine(by_name[OBSERVER_TERMS], p + beta, n, True, groups=(n, n)))
    s = dyn.symbols
    derived = derived_matrix(variant)
    for v in matrix_variants(variant):
        if derived is not None and v == derived[0]:
            continue  # 2 C_chr - C*_base, formed by CompiledDynamics: N sweeps less to generate and build
        if progress is not None:
            progress(matrix_routine(v))
        if v == CHRISTOFFEL and "coriolis_matrix_christoffel" in composite:
            entries = [x for row in dyn.composite_matrices()[0] for x in row]
            routines.append(build_routine(_matrix_spec(v, composite=True), entries, n, True))
            continue
        columns = [dyn.sweep(s["qd"], _unit(n, j), None, variant=v) for j in range(n)]
        entries = [x for row in zip(*columns, strict=True) for x in row]
        routines.append(build_routine(_matrix_spec(v), entries, n, True))
    return routines
