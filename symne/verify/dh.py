"""The paper's own formulation: standard DH frames with symbolic parameters.

Each link works in its own DH frame (the paper's moving frames).  Link ``i``
has symbols for ``cos alpha_i`` and ``sin alpha_i``, ``a_i``, and either
``cos q_i``, ``sin q_i`` (a joint that turns, :mod:`symne.joints`; a
``theta`` offset is absorbed in ``q_i``) or ``cos theta_i``, ``sin theta_i``
(one that does not), and ``d_i`` (for a joint that slides, ``d_i`` is the
offset at this instant), a helical joint's pitch ``h_i``, plus its centre of
mass in its frame, inertia tensor and mass.  Every ``(cos, sin)`` pair
satisfies ``cos^2 + sin^2 = 1``, so results are compared modulo those
relations.  Time derivatives follow from ``d/dt cos q_i = -sin q_i qd_i``,
``d/dt sin q_i = cos q_i qd_i`` and ``d/dt d_i = b qd_i`` (``b`` the kind's
linear part: 1, or the pitch), by building the same link terms from dual
numbers.

:func:`dh_link_terms` mirrors :mod:`symne.link_terms` for one standard DH row
(tests hold the two equal on floats).  Polynomials grow much faster here than
in the world-frame formulation (:mod:`symne.verify.world`): this one is for
small ``N``.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..algebra import mul, neg, vadd
from ..dual import lift_joint
from ..joints import kind_of_letter
from ..recursion import LinkTerms
from .algebras import Var
from .problem import INERTIA_FIELDS, ZERO_MATRIX, Problem, check_joints, check_part, symmetric


def dh_link_terms(cos_alpha, sin_alpha, a, d, cos_theta, sin_theta, weights, com, mass, inertia) -> LinkTerms:
    """The recursion's terms of one standard DH link, in any scalar type.

    The link frame is the parent frame moved by ``Rz(theta) Tz(d) Tx(a)
    Rx(alpha)``; the recursion wants the inverse rotation, the joint axis
    ``z_{i-1}`` and ``r_{i-1,i}`` in the link frame.  ``weights`` is the
    joint kind's ``(spin, slide)`` (:meth:`symne.joints.JointKind.weights`).
    """
    ca, sa, c, s = cos_alpha, sin_alpha, cos_theta, sin_theta
    rotation = (
        (c, s, None),
        (neg(mul(s, ca)), mul(c, ca), sa),
        (mul(s, sa), neg(mul(c, sa)), ca),
    )
    to_next = (a, mul(d, sa), mul(d, ca))
    return LinkTerms(
        rotation=rotation,
        axis=(None, sa, ca),
        spin=weights[0],
        slide=weights[1],
        to_next=to_next,
        next_to_com=com,
        to_com=vadd(to_next, com),
        mass=mass,
        inertia=inertia,
    )


@dataclass(frozen=True)
class DHChain:
    """A general serial chain as standard DH rows with symbolic parameters.

    Parameters are those of :class:`~symne.verify.world.WorldChain` (no
    planar case here).
    """

    joints: str
    massive: int | None = None
    part: str = "all"

    name = "dh"

    def __post_init__(self):
        check_joints(self.joints)
        check_part(self.massive, self.part, len(self.joints))

    def _carries_inertia(self, k: int) -> bool:
        return self.massive is None or k == self.massive

    def variables(self) -> list[Var]:
        out = []
        for k, joint in enumerate(self.joints):
            i = k + 1
            out += [
                Var(f"sa{i}", "sin", f"alpha{i}"),
                Var(f"ca{i}", "cos", f"alpha{i}"),
                Var(f"a{i}"),
                Var(f"d{i}"),
            ]
            kind = kind_of_letter(joint)
            if kind.turns:
                out += [Var(f"s{i}", "sin", f"q{i}"), Var(f"c{i}", "cos", f"q{i}")]
            else:
                out += [Var(f"st{i}", "sin", f"theta{i}"), Var(f"ct{i}", "cos", f"theta{i}")]
            if kind.pitched:
                out.append(Var(f"h{i}"))
            if self._carries_inertia(k):
                out += [Var(f"g{i}{c}") for c in "xyz"]
                if self.part in ("all", "inertia"):
                    out += [Var(f"I{i}{f}") for f in INERTIA_FIELDS]
                if self.part == "all":
                    out.append(Var(f"m{i}"))
        out += [Var(f"qd{k + 1}") for k in range(len(self.joints))]
        out += [Var(f"qdd{k + 1}") for k in range(len(self.joints))]
        return out

    def build(self, alg) -> Problem:
        values = alg.values(self.variables())
        rows = []
        for k, joint in enumerate(self.joints):
            i = k + 1
            kind = kind_of_letter(joint)
            if kind.turns:
                angle = (values[f"c{i}"], values[f"s{i}"])
            else:
                angle = (values[f"ct{i}"], values[f"st{i}"])
            com, mass, inertia = None, None, ZERO_MATRIX
            if self._carries_inertia(k):
                com = tuple(values[f"g{i}{c}"] for c in "xyz")
                if self.part in ("all", "inertia"):
                    inertia = symmetric(*(values[f"I{i}{f}"] for f in INERTIA_FIELDS))
                mass = values[f"m{i}"] if self.part == "all" else (1 if self.part == "mass" else None)
            rows.append(
                (
                    values[f"ca{i}"],
                    values[f"sa{i}"],
                    values[f"a{i}"],
                    values[f"d{i}"],
                    angle,
                    kind.weights(values.get(f"h{i}")),
                    com,
                    mass,
                    inertia,
                )
            )
        joints = self.joints
        links = [
            dh_link_terms(ca, sa, a, d, c, s, weights, com, mass, inertia)
            for (ca, sa, a, d, (c, s), weights, com, mass, inertia) in rows
        ]

        def dual_terms(velocity):
            z = alg.zero
            out = []
            for v, (ca, sa, a, d, (c, s), weights, com, mass, inertia) in zip(velocity, rows, strict=True):
                spin, slide = weights
                if spin is not None:  # the joint angle turns
                    _, c, s = lift_joint(None, c, s, v, z)
                if slide is not None:  # the joint offset slides: d' = slide v
                    d, _, _ = lift_joint(d, None, None, mul(slide, v), z)
                out.append(dh_link_terms(ca, sa, a, d, c, s, weights, com, mass, inertia))
            return out

        n = len(joints)
        return Problem(
            joints=joints,
            terms=links,
            qd=[values[f"qd{k + 1}"] for k in range(n)],
            qdd=[values[f"qdd{k + 1}"] for k in range(n)],
            dual_terms=dual_terms,
        )

    def prefix(self, dof: int, part: str) -> DHChain:
        """The first ``dof`` joints, with inertia (``part``) on the last link only."""
        return DHChain(self.joints[:dof], dof - 1, part)
