"""The checks: every quantity from :func:`~symne.recursion.ne_star_sweep`, every residual judged.

For a :class:`~symne.verify.problem.Problem` in some algebra:

* ``M`` and ``Mdot``: column ``j`` is ``NE_0(q, 0, e_j)`` on dual link terms
  along ``qd`` (real part ``M``, ``eps`` part ``Mdot``, exactly);
* ``A = d(M qd)/dq`` (``qd`` held fixed): column ``j`` is the ``eps`` part of
  ``NE_0(q, 0, qd)`` on dual link terms along ``e_j``.  From it, independently
  of the recursion's velocity terms, Lagrange's equations give
  ``c = Mdot qd - 1/2 A^T qd`` and the Christoffel-symbol factorization
  ``C = 1/2 (Mdot + A - A^T)``;
* for each variant, ``C*`` (column ``j`` is ``NE*_0(q, qd, e_j, 0)``) and the
  residuals ``Mdot - C* - C*^T`` (upper triangle), ``C* qd - c``,
  ``NE*(q, qd, qd, qdd) - (M qdd + c)`` and ``C* - C``;
* for each skew-consistent variant, the torsion residual ``C*(qd) v - C*(v) qd`` with a
  second free velocity ``v`` (the problem's ``qdd`` variables serve): two
  sweeps, ``NE*_0(q, qd, v, 0) - NE*_0(q, v, qd, 0)``.  A skew-consistent,
  torsion-free ``C*`` is the Christoffel one (unique; see docs/verify.md), so
  this decides ``christoffel`` without the Christoffel matrix, which
  ``equals_christoffel`` compares with directly.

Weighted variants (``christoffel``) take their exact weights from the
algebra's :meth:`const`: the symbolic engine then works over the rationals.

Residuals are kept free of the 1/2 (everything doubled), so integer
polynomials stay integer.  The algebra judges each one: a witness (or
``None``) for exact algebras, a degree bound for
:class:`~symne.verify.algebras.DegreeAlgebra`.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

from ..dual import Dual
from ..recursion import ne_star_sweep
from ..variants import Variant
from .algebras import Algebra
from .problem import Problem

#: The residuals judged for each variant, in report order.
VARIANT_CHECKS = ("skew", "c_matches_lagrange", "ne_matches_lagrange", "equals_christoffel", "torsion_free")
#: The variant-independent residuals.
COMMON_CHECKS = ("mass_matrix_symmetric", "mass_matrix_derivative_symmetric")


def real(x):
    return x.re if isinstance(x, Dual) else x


def eps(x):
    return x.eps if isinstance(x, Dual) else None


@dataclass
class Findings:
    """What one problem showed: per check, a judgement (``None`` = holds)."""

    common: dict = field(default_factory=dict)
    variants: dict = field(default_factory=dict)  # variant string -> {check: judgement}
    seconds: dict = field(default_factory=dict)  # variant string -> seconds
    common_seconds: float = 0.0


def analyse(
    problem: Problem,
    alg: Algebra,
    variants: Iterable[str | Variant] | None = None,
    form: Iterable[str | Variant] | None = None,
    lagrange: bool = True,
    progress: Callable[[], None] | None = None,
) -> Findings:
    """Run the checks of ``problem`` in ``alg``.

    Parameters
    ----------
    variants : list of str or Variant, optional
        The variants to check (default: all 16).
    form : collection of str, optional
        The variants whose matrix ``C*`` is formed (default: all of
        ``variants``): only they get the ``skew`` and ``equals_christoffel``
        judgements.  Every variant gets ``ne_matches_lagrange`` and
        ``c_matches_lagrange`` (``C* qd`` is ``NE*_0(q, qd, qd, 0)`` by
        linearity in ``qd_a``; where ``C*`` is formed, the product ``C* qd``
        is compared too).
    lagrange : bool
        Also form ``A`` and judge the Lagrange and Christoffel residuals;
        without it only ``skew`` is judged.
    progress : callable, optional
        Called with no argument after the common part and after each variant.
    """
    variants = [Variant(v) for v in (variants or Variant.all())]
    form = {str(v) for v in variants} if form is None else {str(Variant(v)) for v in form}
    out = Findings()
    t0 = time.perf_counter()
    n, qd = problem.dof, problem.qd
    units = alg.units(n)

    along_qd = problem.dual_terms(qd)
    columns = [ne_star_sweep(along_qd, None, None, e) for e in units]
    M = alg.matrix([[real(x) for x in col] for col in columns])
    Mdot = alg.matrix([[eps(x) for x in col] for col in columns])
    del columns, along_qd
    out.common["mass_matrix_symmetric"] = alg.judge_matrix([(1, M, False), (-1, M, True)], upper=True)
    out.common["mass_matrix_derivative_symmetric"] = alg.judge_matrix(
        [(1, Mdot, False), (-1, Mdot, True)], upper=True
    )
    if lagrange:
        A = alg.matrix(
            [[eps(x) for x in ne_star_sweep(problem.dual_terms(e), None, None, qd)] for e in units]
        )
        # 2c = 2 Mdot qd - A^T qd, and 2C = Mdot + A - A^T (Christoffel symbols).
        two_c = alg.vcombine([(2, alg.matvec(Mdot, qd)), (-1, alg.matvec(A, qd, transposed=True))])
        two_christoffel = alg.combine([(1, Mdot, False), (1, A, False), (-1, A, True)])
        two_m_qdd = alg.vcombine([(2, alg.matvec(M, problem.qdd))])
        del A
    del M
    out.common_seconds = time.perf_counter() - t0
    if progress:
        progress()

    for v in variants:
        t1 = time.perf_counter()
        found = {}

        def sweep(qd_, qd_a, qdd, v=v):
            return ne_star_sweep(problem.terms, qd_, qd_a, qdd, v, constant=alg.const)

        if lagrange:
            ne = alg.vector(sweep(qd, qd, problem.qdd))
            found["ne_matches_lagrange"] = alg.judge_vector([(2, ne), (-1, two_m_qdd), (-1, two_c)])
            del ne
            # NE* is linear in qdd and in qd_a, so its qdd-free part is
            # NE*(q, qd, qd, 0) = C* qd: a zero NE residual settles C* qd = c;
            # otherwise one more sweep tells the two apart.
            found["c_matches_lagrange"] = None
            if found["ne_matches_lagrange"] is not None and alg.kind != "degree":
                c_star_qd = alg.vector(sweep(qd, qd, None))
                found["c_matches_lagrange"] = alg.judge_vector([(2, c_star_qd), (-1, two_c)])
        if str(v) in form:
            C = alg.matrix([sweep(qd, e, None) for e in units])
            found["skew"] = alg.judge_matrix([(1, Mdot, False), (-1, C, False), (-1, C, True)], upper=True)
            if lagrange:
                found["c_matches_lagrange"] = found["c_matches_lagrange"] or alg.judge_vector(
                    [(2, alg.matvec(C, qd)), (-1, two_c)]
                )
                found["equals_christoffel"] = alg.judge_matrix(
                    [(2, C, False), (-1, two_christoffel, False)], describe=False
                )
            del C
            # Torsion, C*(qd) v = C*(v) qd with v the free qdd variables: only
            # where it can make C* the Christoffel C (skew-consistent).
            if found["skew"] is None or alg.kind == "degree":
                found["torsion_free"] = alg.judge_vector(
                    [
                        (1, alg.vector(sweep(qd, problem.qdd, None))),
                        (-1, alg.vector(sweep(problem.qdd, qd, None))),
                    ]
                )
        out.variants[str(v)] = found
        out.seconds[str(v)] = time.perf_counter() - t1
        if progress:
            progress()
    return out
