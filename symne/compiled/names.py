"""Names the compiled robot's routines go by; light, so that loading a cached build imports no codegen."""

from __future__ import annotations

from ..variants import SKEW_CONSISTENT, Variant

OBSERVER_TERMS = "observer_terms"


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
    # "_ne_": never the name of the catalogue's closed-form coriolis_matrix_christoffel.
    return f"coriolis_matrix_ne_{variant}"
