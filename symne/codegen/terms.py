"""Symbolic dynamics of one concrete robot, by running the NE* recursion on symengine scalars.

The robot's constants stay numbers; the joint state is symbolic.  Every term
here is one or more sweeps of :func:`symne.recursion.ne_star_sweep` (the only
recursion in symne) on link terms built by :func:`symne.link_terms.link_terms`
with ``cos(q_i)`` and ``sin(q_i)`` as symbols: the unrolled sweep *is* the
customised Newton-Euler code that the printers write out.  ``C^T qd`` by the
O(N) route runs the same sweep on :class:`symne.dual.Dual` numbers with
symbolic parts.

Why symengine and not SymPy: building, differentiating and CSE-ing these
expressions for a 7-DOF arm takes well under a second in symengine and tens of
seconds in SymPy.  SymPy still prints the code (:mod:`symne.codegen.printers`).
"""

from __future__ import annotations

from collections.abc import Sequence

import symengine as se

from ..composite import christoffel_and_mass
from ..dual import eps_part, lift_joints, real_part
from ..link_terms import chain_constants, link_terms
from ..model import Robot
from ..recursion import ne_star_sweep
from ..variants import Variant

ZERO = se.Integer(0)


def exact_constant(x) -> se.Basic:
    """An exact :class:`~fractions.Fraction` (a variant's weight, such as 1/2) as a symengine number."""
    return se.Rational(x.numerator, x.denominator)


#: The joint-space vectors a generated routine can take, and what they mean.
ARGUMENTS = {
    "q": "joint positions",
    "qd": "joint velocities",
    "qdd": "joint accelerations",
    "qd_r": "reference velocity of the passivity law",
    "qdd_r": "reference acceleration of the passivity law",
}


def expr(x) -> se.Basic:
    """A recursion result as a symengine expression (``None``, the recursion's exact zero, is 0)."""
    return ZERO if x is None else se.sympify(x)


class SymbolicDynamics:
    """The NE* terms of ``robot`` with symbolic joint state.

    Parameters
    ----------
    robot : Robot
    variant : str or Variant
        The NE* variant behind ``C*`` and the passivity torque.

    Attributes
    ----------
    symbols : dict of str to tuple of symengine.Symbol
        ``symbols["qd"][i]`` is the symbol of ``qd[i]``; the keys are
        :data:`ARGUMENTS`.  Symbol names are ``<argument>_<index>``.
    """

    def __init__(self, robot: Robot, variant: Variant | str = "0001"):
        self.robot = robot
        self.n = robot.dof
        self.variant = Variant(variant)
        self.symbols = {name: tuple(se.Symbol(f"{name}_{i}") for i in range(self.n)) for name in ARGUMENTS}
        q = self.symbols["q"]
        constants = chain_constants(robot)
        self._links = link_terms(constants, q, [se.cos(x) for x in q], [se.sin(x) for x in q])
        # Time derivatives along qd by the chain rule on cos and sin: the link
        # terms on dual numbers whose eps parts are d/dt of the real parts.
        qd = self.symbols["qd"]
        self._dual_links = link_terms(
            constants, *lift_joints(q, [se.cos(x) for x in q], [se.sin(x) for x in q], qd)
        )
        self._gravity = tuple(None if g == 0 else -g for g in robot.gravity)
        self._composite = None

    # --- sweeps ---------------------------------------------------------------------

    def _unit(self, j: int) -> list:
        return [1 if k == j else None for k in range(self.n)]

    def sweep(self, qd, qd_a, qdd, gravity: bool = False, variant: Variant | str | None = None) -> list:
        """One sweep ``NE*(q, qd, qd_a, qdd)`` (``None`` inputs are zero), as expressions."""
        u = ne_star_sweep(
            self._links,
            qd,
            qd_a,
            qdd,
            self.variant if variant is None else variant,
            self._gravity if gravity else None,
            constant=exact_constant,
        )
        return [expr(x) for x in u]

    # --- the terms ------------------------------------------------------------------

    def mass_matrix(self) -> list[list[se.Basic]]:
        """``M(q)``, symmetric by construction.

        Entry ``(i, j)`` with ``i >= j`` comes from column ``j``,
        ``NE_0(q, 0, e_j)``: below the diagonal a column needs only the links
        from ``j`` on, so those rows are the cheap half of the sweep.
        """
        n = self.n
        columns = [self.sweep(None, None, self._unit(j)) for j in range(n)]
        return [[columns[min(i, j)][max(i, j)] for j in range(n)] for i in range(n)]

    def composite_matrices(self) -> tuple[list[list[se.Basic]], list[list[se.Basic]]]:
        """The Christoffel ``C(q, qd)`` and ``M(q)`` by composite bodies (:mod:`symne.composite`).

        The same functions as :meth:`coriolis_matrix` with ``variant="christoffel"`` and
        :meth:`mass_matrix`: O(N) 6x6 work plus a dot product or two per entry, in the first
        link's frame, where those take N sweeps.
        """
        if self._composite is None:
            c, m = christoffel_and_mass(self._links, self.symbols["qd"], constant=exact_constant)
            self._composite = tuple([[expr(x) for x in row] for row in a] for a in (c, m))
        return self._composite

    def gravity_torques(self) -> list[se.Basic]:
        """``g(q) = NE_g(q, 0, 0)``."""
        return self.sweep(None, None, None, gravity=True)

    def coriolis_vector(self) -> list[se.Basic]:
        """``c(q, qd) = NE_0(q, qd, 0)``, one sweep."""
        qd = self.symbols["qd"]
        return self.sweep(qd, qd, None)

    def coriolis_matrix(self, variant: Variant | str | None = None) -> list[list[se.Basic]]:
        """``C*(q, qd)``, column ``j`` = ``NE*_0(q, qd, e_j, 0)``: N sweeps (paper, eq. 18).

        ``variant`` overrides the package's (``"christoffel"``: the Christoffel ``C``).
        """
        qd = self.symbols["qd"]
        columns = [self.sweep(qd, self._unit(j), None, variant=variant) for j in range(self.n)]
        return [[columns[j][i] for j in range(self.n)] for i in range(self.n)]

    def momentum(self) -> list[se.Basic]:
        """``p = M(q) qd = NE_0(q, 0, qd)`` (paper, eq. 26)."""
        return self.sweep(None, None, self.symbols["qd"])

    def inverse_dynamics(self) -> list[se.Basic]:
        """``M qdd + c + g = NE_g(q, qd, qdd)``, the standard RNEA."""
        qd = self.symbols["qd"]
        return self.sweep(qd, qd, self.symbols["qdd"], gravity=True)

    def passivity_torque(self, variant: Variant | str | None = None) -> list[se.Basic]:
        """``M qdd_r + C*(q, qd) qd_r + g = NE*_g(q, qd, qd_r, qdd_r)``, one sweep (paper, eq. 25)."""
        s = self.symbols
        return self.sweep(s["qd"], s["qd_r"], s["qdd_r"], gravity=True, variant=variant)

    def coriolis_transpose_qd_dual(self) -> list[se.Basic]:
        """``C^T qd = Mdot qd - c``, the O(N) route: two sweeps, one of them on dual numbers.

        ``Mdot qd`` is the time derivative of ``NE_0(q, 0, v)`` with ``v = qd``
        held fixed.  It holds for every factorization with ``Mdot = C + C^T``.
        """
        return self._coriolis_transpose_qd(self._momentum_on_duals())

    def _momentum_on_duals(self) -> list:
        """``NE_0(q, 0, qd)`` on the dual link terms: real parts ``p = M qd``, ``eps`` parts ``Mdot qd``."""
        return ne_star_sweep(self._dual_links, None, None, self.symbols["qd"])

    def _coriolis_transpose_qd(self, momentum_on_duals) -> list[se.Basic]:
        c = self.coriolis_vector()
        return [
            expr(None if m is None else eps_part(m)) - ci for m, ci in zip(momentum_on_duals, c, strict=True)
        ]

    def coriolis_transpose_qd_sweeps(self) -> list[se.Basic]:
        """``C*^T qd`` by the paper's route (eq. 28): ``qd^T C*_i``, one sweep per column."""
        qd = self.symbols["qd"]
        out = []
        for i in range(self.n):
            column = self.sweep(qd, self._unit(i), None)
            out.append(se.Add(*[c * v for c, v in zip(column, qd, strict=True)]))
        return out

    def observer_terms(self) -> tuple[list[se.Basic], list[se.Basic]]:
        """``p = M qd`` and ``beta = C^T qd - g``: what the momentum observer needs at each sample (eq. 6).

        The expressions of :meth:`momentum`, :meth:`coriolis_transpose_qd_dual`
        and :meth:`gravity_torques`; CSE over both outputs together then
        computes what those sweeps share once (the dual sweep's real part is
        the momentum sweep again).
        """
        # p from the real parts of the dual sweep behind C^T qd: the same expression objects, so
        # symengine's CSE (and the operation count) find the sharing by identity; equal but separately
        # built trees are compared node by node, which took over a minute on a dense 7R chain.
        duals = self._momentum_on_duals()
        g = self.gravity_torques()
        beta = [ct - gi for ct, gi in zip(self._coriolis_transpose_qd(duals), g, strict=True)]
        return [expr(None if m is None else real_part(m)) for m in duals], beta


def matvec(matrix: Sequence[Sequence[se.Basic]], vector: Sequence[se.Basic]) -> list[se.Basic]:
    """``A v`` for nested lists of expressions."""
    return [se.Add(*[a * v for a, v in zip(row, vector, strict=True)]) for row in matrix]


def transpose(matrix: Sequence[Sequence[se.Basic]]) -> list[list[se.Basic]]:
    return [list(col) for col in zip(*matrix, strict=True)]
