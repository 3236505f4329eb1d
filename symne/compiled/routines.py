"""The routines of a compiled robot: every NE*-based function of the numeric API, and nothing else.

No closed form (Christoffel symbols), so that generating a 7-joint arm takes seconds.  The routines
of the codegen catalogue keep their names; the numeric API's other functions get their own specs
here.  ``coriolis_matrix`` is one routine per variant, ``coriolis_matrix_<variant>``, for every
variant :func:`matrix_variants` names, so a variant symne learns is compiled without a change here.
"""

from __future__ import annotations

from ..codegen.routines import CATALOGUE, NE_STAR, RoutineSpec, build_routine, build_routines
from ..codegen.terms import SymbolicDynamics
from ..variants import SKEW_CONSISTENT, Variant

#: Catalogue routines compiled as they are (``observer_terms`` too, derived below).
FROM_CATALOGUE = (
    "mass_matrix",
    "gravity_torques",
    "coriolis_vector",
    "coriolis_transpose_qd",
    "coriolis_transpose_qd_sweeps",
    "momentum",
    "inverse_dynamics",
    "passivity_torque",
)
OBSERVER_TERMS = "observer_terms"
MASS_MATRIX_DERIVATIVE = "mass_matrix_derivative"
NE_STAR_NO_GRAVITY = "ne_star_no_gravity"


def matrix_variants(variant: Variant) -> tuple[Variant, ...]:
    """The variants whose ``C*`` a compiled robot carries: its own, the skew-consistent ones, and
    ``christoffel`` when this symne knows that variant."""
    chosen = [variant] + [v for v in SKEW_CONSISTENT if v != variant]
    try:
        extra = Variant("christoffel")
    except ValueError:
        extra = None
    if extra is not None and extra not in chosen:
        chosen.append(extra)
    return tuple(chosen)


def matrix_routine(variant) -> str:
    return f"coriolis_matrix_{variant}"


def _spec(name, summary, description, arguments, output, output_description):
    return RoutineSpec(name, summary, description, tuple(arguments), output, output_description, NE_STAR)


def _extra_specs(variants) -> list[RoutineSpec]:
    specs = [
        _spec(
            MASS_MATRIX_DERIVATIVE,
            "``Mdot = dM/dt`` along ``qd``: column j is ``NE_0(q, 0, e_j)`` on dual numbers.",
            "",
            ["q", "qd"],
            "matrix",
            "Mdot(q, qd)",
        ),
        _spec(
            NE_STAR_NO_GRAVITY,
            "``NE*_0(q, qd, qd_a, qdd) = M qdd + C*(q, qd) qd_a``, NE* without gravity.",
            "``qd_r`` holds ``qd_a`` and ``qdd_r`` holds ``qdd``.",
            ["q", "qd", "qd_r", "qdd_r"],
            "vector",
            "joint torques",
        ),
    ]
    for v in variants:
        specs.append(
            _spec(
                matrix_routine(v),
                f"Coriolis matrix ``C*(q, qd)`` of NE* variant {v}: column j is ``NE*_0(q, qd, e_j, 0)``.",
                "",
                ["q", "qd"],
                "matrix",
                "C*(q, qd)",
            )
        )
    return specs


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
    variants = matrix_variants(variant)
    outputs = {
        MASS_MATRIX_DERIVATIVE: lambda: [x for row in dyn.mass_matrix_derivative() for x in row],
        NE_STAR_NO_GRAVITY: lambda: dyn.sweep(s["qd"], s["qd_r"], s["qdd_r"]),
    }
    for v in variants:
        outputs[matrix_routine(v)] = lambda v=v: [
            x
            for row in zip(*(dyn.sweep(s["qd"], _unit(n, j), None, variant=v) for j in range(n)), strict=True)
            for x in row
        ]
    for spec in _extra_specs(variants):
        if progress is not None:
            progress(spec.name)
        routines.append(build_routine(spec, outputs[spec.name](), n, True))
    return routines
