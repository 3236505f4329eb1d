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


def derived_matrix(variant: Variant) -> tuple[Variant, Variant, Variant] | None:
    """``(derived, christoffel, base)``: the ``C*`` a compiled robot forms as ``2 C_chr - C*_base``.

    ``C_chr = (C*_0001 + C*_1110) / 2`` (docs/verify.md), so of the two skew-consistent variants only
    one needs a routine of its own: the robot's, or ``0001`` when the robot's is the Christoffel one.
    None when this symne has no Christoffel variant.
    """
    variants = matrix_variants(variant)
    christoffel = next((v for v in variants if str(v) == "christoffel"), None)
    if christoffel is None:
        return None
    base = variant if variant in SKEW_CONSISTENT else SKEW_CONSISTENT[0]
    (derived,) = (v for v in SKEW_CONSISTENT if v != base)
    return derived, christoffel, base


def matrix_routine(variant) -> str:
    # "_ne_": never the name of the catalogue's closed-form coriolis_matrix_christoffel.
    return f"coriolis_matrix_ne_{variant}"
