"""A concrete robot with exact rational constants: symbolic ``q``, ``qd`` on fixed geometry.

:func:`exact_constants` reads a :class:`~symne.model.Robot` into exact
rationals through the same :func:`symne.link_terms.joint_constants` as the
float constants, with an exact reading (:class:`_Reader`) of its numbers:
decimals as written (``0.4`` is ``2/5``), angles that
are multiples of ``pi/2`` or have rational half-angle tangents (``2 atan(1/2)``
has ``cos = 3/5``, ``sin = 4/5``) exactly, axes whose squared norm is a
rational square exactly.  Anything else is replaced by a rational point of the
rotation group or the sphere within about ``1e-12``, and the result says so:
the identities need exact orthogonality, which a rounded ``cos 0.3`` lacks.

:class:`RobotChain` is then the robot as a formulation: per joint that turns
a ``(cos q, sin q)`` pair, per joint that slides its position ``q`` (a
helical joint has both: ``q``, ``cos q`` and ``sin q`` are algebraically
independent functions, bound only by ``cos^2 + sin^2 = 1``, so an identity
in them is an identity in ``q``), and the joint velocities and accelerations,
in the robot's own moving frames.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

from ..dual import lift_joints
from ..link_terms import JointConstants, joint_constants, link_terms
from ..model import Robot
from ..recursion import LinkTerms
from .algebras import Var
from .problem import Problem

# An angle within this of a recognised exact angle is read as that angle: a
# few units in the last place, so only floats that round such an angle count.
_EXACT_TOL = 1e-15
# Denominators tried when recognising an angle's half-angle tangent.
_RECOGNISE_DENOMINATOR = 10**6
_APPROX_DENOMINATOR = 10**12

Vec = tuple
Mat = tuple


@dataclass(frozen=True)
class ExactRobot:
    """A robot read into exact rationals.

    ``exact`` is False when some value had to be approximated;
    ``max_deviation`` is then the largest change, and ``notes`` say where.
    """

    name: str
    joints: tuple[JointConstants, ...]
    exact: bool
    max_deviation: float
    notes: tuple[str, ...]

    @property
    def joint_types(self) -> str:
        return "".join(j.kind.letter for j in self.joints)


# --- exact readings of floats -------------------------------------------------------


class _Reader:
    """Reads floats into rationals and remembers what had to be approximated."""

    def __init__(self):
        self.notes: list[str] = []
        self.deviation = 0.0

    def number(self, x: float) -> Fraction:
        """The decimal as written: the shortest repr that round-trips."""
        return Fraction(repr(float(x)))

    def angle(self, x: float, where: str) -> tuple[Fraction, Fraction]:
        """``(cos x, sin x)`` as an exact rational point on the unit circle."""
        x = math.remainder(float(x), 2 * math.pi)  # in [-pi, pi]
        quarter = round(x / (math.pi / 2))
        if abs(x - quarter * math.pi / 2) < _EXACT_TOL:
            return [
                (Fraction(1), Fraction(0)),
                (Fraction(0), Fraction(1)),
                (Fraction(-1), Fraction(0)),
                (Fraction(0), Fraction(-1)),
            ][quarter % 4]
        # Half-angle tangent, away from its pole at x = pi: flip by pi first.
        flip = math.cos(x) < 0
        y = (x - math.pi if x > 0 else x + math.pi) if flip else x  # in [-pi/2, pi/2]
        t = math.tan(y / 2)
        rational = Fraction(t).limit_denominator(_RECOGNISE_DENOMINATOR)
        error = abs(2 * math.atan(float(rational)) - y)
        if error > _EXACT_TOL:
            rational = Fraction(t).limit_denominator(_APPROX_DENOMINATOR)
            error = abs(2 * math.atan(float(rational)) - y)
            self._approximated(where, error)
        c = (1 - rational**2) / (1 + rational**2)
        s = 2 * rational / (1 + rational**2)
        return (-c, -s) if flip else (c, s)

    def unit(self, v, where: str) -> Vec:
        """``v / |v|`` exactly when ``|v|^2`` is a rational square, else a nearby rational unit vector."""
        r = tuple(self.number(x) for x in v)
        n2 = sum(x * x for x in r)
        root = _rational_sqrt(n2)
        if root is not None:
            return tuple(x / root for x in r)
        f = [float(x) for x in r]
        norm = math.sqrt(sum(x * x for x in f))
        u = [x / norm for x in f]
        # Inverse stereographic projection from the pole farthest from u.
        k = max(range(3), key=lambda i: abs(u[i]))
        sign = 1.0 if u[k] < 0 else -1.0  # project from sign * e_k, the far side
        others = [i for i in range(3) if i != k]
        p = [Fraction(u[i] / (1 - sign * u[k])).limit_denominator(_APPROX_DENOMINATOR) for i in others]
        d = 1 + p[0] ** 2 + p[1] ** 2
        out = [Fraction(0)] * 3
        out[others[0]], out[others[1]] = 2 * p[0] / d, 2 * p[1] / d
        out[k] = Fraction(int(sign)) * (p[0] ** 2 + p[1] ** 2 - 1) / d
        self._approximated(where, max(abs(float(a) - b) for a, b in zip(out, u, strict=True)))
        return tuple(out)

    def rotation(self, matrix, where: str) -> Mat:
        """A rotation matrix as an exact rational rotation: from a rational quaternion.

        ``R(w, x, y, z) / (w^2 + x^2 + y^2 + z^2)`` is exactly orthogonal for
        any rational quaternion.  Scaled so its largest component is 1, the
        quaternion of a quarter turn is exact (``(1, 0, 0, 1)``); others are
        rationalised within about 1e-12, and the result says so.
        """
        m = [[float(x) for x in row] for row in matrix]
        quat = _quaternion(m)
        top = max(quat, key=abs)
        parts = [Fraction(c / top).limit_denominator(_RECOGNISE_DENOMINATOR) for c in quat]
        exact = _quaternion_matrix(parts)
        error = max(abs(float(exact[i][j]) - m[i][j]) for i in range(3) for j in range(3))
        if error > _EXACT_TOL:
            parts = [Fraction(c / top).limit_denominator(_APPROX_DENOMINATOR) for c in quat]
            exact = _quaternion_matrix(parts)
            error = max(abs(float(exact[i][j]) - m[i][j]) for i in range(3) for j in range(3))
            self._approximated(where, error)
        return exact

    # --- the reading interface of symne.link_terms.joint_constants ---

    def vector(self, v) -> Vec:
        return tuple(self.number(x) for x in v)

    def rot_x(self, angle, where: str) -> Mat:
        return _rot_x(self.angle(angle, where))

    def rot_z(self, angle, where: str) -> Mat:
        return _rot_z(self.angle(angle, where))

    def placement_rotation(self, placement, where: str) -> Mat:
        if placement.rotation is None:
            return _rpy(self, placement.rpy, f"{where}: origin.rpy")
        return self.rotation(placement.rotation, f"{where}: origin.rotation")

    def inertia(self, link) -> Mat:
        i = link.inertia
        tensor = tuple(
            tuple(self.number(x) for x in row)
            for row in ((i.ixx, i.ixy, i.ixz), (i.ixy, i.iyy, i.iyz), (i.ixz, i.iyz, i.izz))
        )
        r_in = (
            _rpy(self, link.inertia_rpy, f"link {link.name!r}: inertia_rpy")
            if link.inertia_rotation is None
            else self.rotation(link.inertia_rotation, f"link {link.name!r}: inertia_rotation")
        )
        return _mm(_mm(r_in, tensor), _t(r_in))

    def rotor(self, joint) -> Fraction:
        return self.number(joint.gear_ratio) ** 2 * self.number(joint.rotor_inertia)

    def finish(self, a):
        return a

    def eye(self) -> Mat:
        return _I3

    def zeros(self) -> Vec:
        return (Fraction(0),) * 3

    def zero_matrix(self) -> Mat:
        return (self.zeros(),) * 3

    def skew(self, v) -> Mat:
        return _skew(v)

    def t(self, a) -> Mat:
        return _t(a)

    def mm(self, a, b):
        """Matrix times matrix, or matrix times vector."""
        return _mv(a, b) if not isinstance(b[0], tuple) else _mm(a, b)

    def add(self, a, b):
        return _map2(a, b, lambda x, y: x + y)

    def sub(self, a, b):
        return _map2(a, b, lambda x, y: x - y)

    def neg(self, a):
        return tuple(tuple(-x for x in row) for row in a) if isinstance(a[0], tuple) else tuple(-x for x in a)

    def _approximated(self, where: str, error: float):
        self.notes.append(f"{where}: rationalised within {error:.1e}")
        self.deviation = max(self.deviation, error)


def _quaternion(m) -> tuple[float, float, float, float]:
    """``(w, x, y, z)`` of a rotation matrix (Shepperd: from its largest diagonal combination)."""
    t = m[0][0] + m[1][1] + m[2][2]
    options = [t, m[0][0], m[1][1], m[2][2]]
    k = max(range(4), key=lambda i: options[i])
    if k == 0:
        s = 2.0 * math.sqrt(1.0 + t)
        return (s / 4, (m[2][1] - m[1][2]) / s, (m[0][2] - m[2][0]) / s, (m[1][0] - m[0][1]) / s)
    if k == 1:
        s = 2.0 * math.sqrt(1.0 + m[0][0] - m[1][1] - m[2][2])
        return ((m[2][1] - m[1][2]) / s, s / 4, (m[0][1] + m[1][0]) / s, (m[0][2] + m[2][0]) / s)
    if k == 2:
        s = 2.0 * math.sqrt(1.0 + m[1][1] - m[0][0] - m[2][2])
        return ((m[0][2] - m[2][0]) / s, (m[0][1] + m[1][0]) / s, s / 4, (m[1][2] + m[2][1]) / s)
    s = 2.0 * math.sqrt(1.0 + m[2][2] - m[0][0] - m[1][1])
    return ((m[1][0] - m[0][1]) / s, (m[0][2] + m[2][0]) / s, (m[1][2] + m[2][1]) / s, s / 4)


def _quaternion_matrix(q) -> Mat:
    w, x, y, z = q
    n = w * w + x * x + y * y + z * z
    return (
        ((w * w + x * x - y * y - z * z) / n, 2 * (x * y - w * z) / n, 2 * (x * z + w * y) / n),
        (2 * (x * y + w * z) / n, (w * w - x * x + y * y - z * z) / n, 2 * (y * z - w * x) / n),
        (2 * (x * z - w * y) / n, 2 * (y * z + w * x) / n, (w * w - x * x - y * y + z * z) / n),
    )


def _rational_sqrt(x: Fraction) -> Fraction | None:
    if x <= 0:
        return None
    n, d = math.isqrt(x.numerator), math.isqrt(x.denominator)
    return Fraction(n, d) if n * n == x.numerator and d * d == x.denominator else None


# --- small exact linear algebra -------------------------------------------------------

_I3 = (
    (Fraction(1), Fraction(0), Fraction(0)),
    (Fraction(0), Fraction(1), Fraction(0)),
    (Fraction(0), Fraction(0), Fraction(1)),
)


def _mm(a: Mat, b: Mat) -> Mat:
    return tuple(tuple(sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)) for i in range(3))


def _mv(a: Mat, v: Vec) -> Vec:
    return tuple(sum(a[i][k] * v[k] for k in range(3)) for i in range(3))


def _t(a: Mat) -> Mat:
    return tuple(tuple(a[j][i] for j in range(3)) for i in range(3))


def _map2(a, b, op):
    """``op`` entry by entry on two vectors or two matrices."""
    if isinstance(a[0], tuple):
        return tuple(
            tuple(op(x, y) for x, y in zip(ra, rb, strict=True)) for ra, rb in zip(a, b, strict=True)
        )
    return tuple(op(x, y) for x, y in zip(a, b, strict=True))


def _skew(v: Vec) -> Mat:
    x, y, z = v
    zero = Fraction(0)
    return ((zero, -z, y), (z, zero, -x), (-y, x, zero))


def _rot_x(cs) -> Mat:
    c, s = cs
    return ((Fraction(1), Fraction(0), Fraction(0)), (Fraction(0), c, -s), (Fraction(0), s, c))


def _rot_y(cs) -> Mat:
    c, s = cs
    return ((c, Fraction(0), s), (Fraction(0), Fraction(1), Fraction(0)), (-s, Fraction(0), c))


def _rot_z(cs) -> Mat:
    c, s = cs
    return ((c, -s, Fraction(0)), (s, c, Fraction(0)), (Fraction(0), Fraction(0), Fraction(1)))


def _rpy(reader: _Reader, rpy, where: str) -> Mat:
    roll, pitch, yaw = (reader.angle(a, f"{where}[{k}]") for k, a in enumerate(rpy))
    return _mm(_rot_z(yaw), _mm(_rot_y(pitch), _rot_x(roll)))


def exact_constants(robot: Robot) -> ExactRobot:
    """The robot's per-joint constants as exact rationals (see the module notes)."""
    reader = _Reader()
    joints = joint_constants(robot, reader)
    return ExactRobot(robot.name, joints, not reader.notes, reader.deviation, tuple(reader.notes))


# --- the formulation -----------------------------------------------------------------------


def robot_link_terms(robot: ExactRobot, alg, cos, sin, q) -> list[LinkTerms]:
    """Link terms of ``robot`` at ``(cos q_i, sin q_i)`` (joints that turn) and ``q_i`` (that slide)."""
    return link_terms(robot.joints, q, cos, sin, convert=alg.const)


@dataclass(frozen=True)
class RobotChain:
    """A concrete robot as a formulation: its constants fixed, ``q``, ``qd``, ``qdd`` free."""

    robot: ExactRobot

    name = "robot"

    @property
    def joints(self) -> str:
        return self.robot.joint_types

    def variables(self) -> list[Var]:
        out = []
        for k, jc in enumerate(self.robot.joints):
            i = k + 1
            if jc.kind.slides:
                out.append(Var(f"q{i}"))
            if jc.kind.turns:
                out += [Var(f"s{i}", "sin", f"q{i}"), Var(f"c{i}", "cos", f"q{i}")]
        n = len(self.robot.joints)
        return out + [Var(f"qd{k + 1}") for k in range(n)] + [Var(f"qdd{k + 1}") for k in range(n)]

    def build(self, alg) -> Problem:
        values = alg.values(self.variables())
        n = len(self.robot.joints)
        cos, sin, q = [], [], []
        for k, jc in enumerate(self.robot.joints):
            i = k + 1
            q.append(values[f"q{i}"] if jc.kind.slides else None)
            cos.append(values[f"c{i}"] if jc.kind.turns else None)
            sin.append(values[f"s{i}"] if jc.kind.turns else None)
        robot = self.robot

        def dual_terms(velocity):
            dq, dc, ds = lift_joints(q, cos, sin, velocity, alg.zero)
            return robot_link_terms(robot, alg, dc, ds, dq)

        return Problem(
            joints=robot.joint_types,
            terms=robot_link_terms(robot, alg, cos, sin, q),
            qd=[values[f"qd{k + 1}"] for k in range(n)],
            qdd=[values[f"qdd{k + 1}"] for k in range(n)],
            dual_terms=dual_terms,
        )
