"""The trig-free world-frame formulation of a general serial chain.

At one instant every link is written in one common (world) frame, so the
recursion needs no rotations (``rotation=None``).  Each link ``k`` has free
variables for its joint axis ``z_k``, ``to_next`` ``r_k`` (joint point
``P_k`` to ``P_{k+1}``), ``next_to_com`` ``b_k`` (``P_{k+1}`` to the centre of
mass; ``to_com = r_k + b_k``), its inertia about the centre of mass (6
entries), its mass, and the joint velocity and acceleration.  Every
joint-space quantity is then a polynomial in these variables, with no sines,
no cosines and no unit-norm conditions: an identity proved here holds for
every serial chain with these joint types, DH or not.

A joint kind (:mod:`symne.joints`) enters through its motion subspace
``(a, b)``: ``a`` is 1 or 0, ``b`` is 0, 1 or, for a helical joint, a free
pitch ``h_k``.  Time derivatives follow the rigid-body rule
(:func:`rigid_body_rule`): a vector fixed in link ``k`` changes as
``w_k x v``, with ``w_k`` the sum of ``a_j qd_j z_j`` over the joints
``j <= k``.

The chain can carry inertia on every link (``massive=None``) or on one link
only, and that link's mass terms, inertia terms or both (``part``): every
joint-space quantity is linear in each link's mass and inertia, and the terms
of link ``k`` involve joints ``1..k`` only, so an identity holds for the whole
chain exactly when it holds for each link's mass and inertia part on its own
prefix chain.  :mod:`symne.verify.engines` proves it that way, one small
polynomial problem at a time.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from ..algebra import add, cross, mul, vadd, vneg, vscale
from ..joints import kind_of_letter
from ..recursion import LinkTerms
from .algebras import Var
from .problem import (
    INERTIA_FIELDS,
    ZERO_MATRIX,
    Problem,
    check_joints,
    check_part,
    dual_mat,
    dual_vec,
    symmetric,
)


def vsub(a, b):
    return vadd(a, vneg(b))


def inertia_rate(w, inertia):
    """``[w]x I - I [w]x``: the rate of an inertia tensor fixed in a body turning at ``w``.

    Column ``c`` of ``[w]x I`` is ``w x I[:, c]``; since ``I`` is symmetric and
    ``[w]x`` antisymmetric, ``I [w]x = -([w]x I)^T``.
    """
    if w is None:
        return None
    columns = [cross(w, tuple(inertia[r][c] for r in range(3))) for c in range(3)]
    wi = [[None if columns[c] is None else columns[c][r] for c in range(3)] for r in range(3)]
    return tuple(tuple(add(wi[r][c], wi[c][r]) for c in range(3)) for r in range(3))


def rigid_body_rule(links, velocity, zero):
    """The link terms as dual numbers: ``eps`` is the derivative along ``velocity``.

    ``z_k`` is fixed in link ``k - 1`` (and in link ``k`` too, the same rate
    since ``w_k - w_{k-1}`` is parallel to it); ``P_{k+1}`` and the centre of
    mass are fixed in link ``k``, while ``P_k`` is fixed in link ``k - 1``, so
    ``r_k`` grows by ``slide qd_k z_k`` when joint ``k`` slides; the inertia
    tensor turns with link ``k``.
    """
    out = []
    w = None
    for link, v in zip(links, velocity, strict=True):
        w_prev = w
        w = vadd(w, vscale(mul(link.spin, v), link.axis))
        d_axis = cross(w_prev, link.axis)
        d_next = vadd(cross(w, link.to_next), vscale(mul(link.slide, v), link.axis))
        d_com = cross(w, link.next_to_com)
        d_inertia = inertia_rate(w, link.inertia)
        to_next = dual_vec(link.to_next, d_next, zero)
        next_to_com = dual_vec(link.next_to_com, d_com, zero)
        out.append(
            LinkTerms(
                rotation=None,
                axis=dual_vec(link.axis, d_axis, zero),
                spin=link.spin,
                slide=link.slide,
                to_next=to_next,
                next_to_com=next_to_com,
                to_com=vadd(to_next, next_to_com),
                mass=link.mass,
                inertia=dual_mat(link.inertia, d_inertia, zero),
            )
        )
    return out


@dataclass(frozen=True)
class WorldChain:
    """A general serial chain in the world frame, with free variables.

    Parameters
    ----------
    joints : str
        A letter per joint (:data:`symne.joints.LETTERS`: ``R``, ``P``,
        ``H``), base to tip.  A helical joint's pitch is a free variable ``h_k``.
    planar : bool
        The degenerate planar case: the axis of every joint that turns is the
        world ``z`` axis, and every other axis lies in the ``xy`` plane.
    massive : int or None
        Only this link (0-based) has mass and inertia; ``None``: every link.
    part : {"all", "mass", "inertia"}
        Which inertial terms the massive link(s) carry: a free mass and a
        free inertia tensor, a unit mass alone, or a free inertia tensor alone.
    rule : callable
        The derivative rule; :func:`rigid_body_rule` unless a test breaks it.
    """

    joints: str
    planar: bool = False
    massive: int | None = None
    part: str = "all"
    rule: Callable = rigid_body_rule

    name = "world"

    def __post_init__(self):
        check_joints(self.joints)
        check_part(self.massive, self.part, len(self.joints))

    def _carries_inertia(self, k: int) -> bool:
        return self.massive is None or k == self.massive

    @property
    def _com_coordinates(self) -> bool:
        """One massive point at the tip: positions measured from its centre of mass."""
        return self.massive == len(self.joints) - 1 and self.part == "mass"

    @property
    def _no_positions(self) -> bool:
        """Inertia tensor alone, no mass: no position enters any force."""
        return self.massive is not None and self.part == "inertia"

    def variables(self) -> list[Var]:
        names = []
        for k, joint in enumerate(self.joints):
            i = k + 1
            kind = kind_of_letter(joint)
            if not self.planar:
                names += [f"z{i}{c}" for c in "xyz"]
            elif not kind.turns:
                names += [f"z{i}x", f"z{i}y"]
            if kind.pitched:
                names.append(f"h{i}")
            if self._com_coordinates:
                names += [f"s{i}{c}" for c in "xyz"]
                if k == self.massive:
                    names += [f"b{i}{c}" for c in "xyz"]
            elif not self._no_positions:
                names += [f"r{i}{c}" for c in "xyz"] + [f"b{i}{c}" for c in "xyz"]
            if self._carries_inertia(k):
                if self.part in ("all", "inertia"):
                    names += [f"I{i}{f}" for f in INERTIA_FIELDS]
                if self.part == "all":
                    names.append(f"m{i}")
        names += [f"qd{k + 1}" for k in range(len(self.joints))]
        names += [f"qdd{k + 1}" for k in range(len(self.joints))]
        return [Var(n) for n in names]

    def build(self, alg) -> Problem:
        """The chain's :class:`~symne.verify.problem.Problem` with the variables' values from ``alg``."""
        values = alg.values(self.variables())
        links = []
        for k, joint in enumerate(self.joints):
            i = k + 1
            kind = kind_of_letter(joint)
            if not self.planar:
                axis = tuple(values[f"z{i}{c}"] for c in "xyz")
            elif not kind.turns:
                axis = (values[f"z{i}x"], values[f"z{i}y"], None)
            else:
                axis = (None, None, 1)
            spin, slide = kind.weights(values.get(f"h{i}"))
            to_next, next_to_com, to_com = self._positions(values, k)
            mass, inertia = None, ZERO_MATRIX
            if self._carries_inertia(k):
                if self.part in ("all", "inertia"):
                    inertia = symmetric(*(values[f"I{i}{f}"] for f in INERTIA_FIELDS))
                mass = values[f"m{i}"] if self.part == "all" else (1 if self.part == "mass" else None)
            links.append(
                LinkTerms(
                    rotation=None,
                    axis=axis,
                    spin=spin,
                    slide=slide,
                    to_next=to_next,
                    next_to_com=next_to_com,
                    to_com=to_com,
                    mass=mass,
                    inertia=inertia,
                )
            )
        n = len(self.joints)
        return Problem(
            joints=self.joints,
            terms=links,
            qd=[values[f"qd{k + 1}"] for k in range(n)],
            qdd=[values[f"qdd{k + 1}"] for k in range(n)],
            dual_terms=lambda velocity: self.rule(links, velocity, alg.zero),
        )

    def _positions(self, values, k):
        """``(to_next, next_to_com, to_com)`` of link ``k``.

        In general, free ``r_k`` and ``b_k``.  With one massive point at the
        tip the free vectors are ``s_i`` (joint point ``P_i`` to that centre of
        mass) and ``b`` (``P_{K+1}`` to it), so ``r_i = s_i - s_{i+1}`` and
        ``r_K = s_K - b``: an invertible linear change of variables, under
        which the sums along the chain telescope and the polynomials stay
        small.  Massless links need no centre of mass (it cancels in the
        torque balance).
        """
        i = k + 1

        def vec(prefix, index):
            return tuple(values[f"{prefix}{index}{c}"] for c in "xyz")

        if self._no_positions:
            return None, None, None
        if not self._com_coordinates:
            to_next, next_to_com = vec("r", i), vec("b", i)
            return to_next, next_to_com, vadd(to_next, next_to_com)
        s_here = vec("s", i)
        if k == self.massive:
            b = vec("b", i)
            return vsub(s_here, b), b, s_here
        to_next = vsub(s_here, vec("s", i + 1))
        return to_next, None, to_next

    def prefix(self, dof: int, part: str) -> WorldChain:
        """The first ``dof`` joints, with inertia (``part``) on the last link only."""
        return WorldChain(self.joints[:dof], self.planar, dof - 1, part, self.rule)
