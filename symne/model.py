"""Robot model: a serial chain of revolute and prismatic joints with rigid links.

The model is plain, immutable data validated on construction. It knows nothing
of the recursion, code generation or file formats; loaders build it, the
kinematics module turns it into per-link constants for the recursion.

Conventions
-----------
Each joint ``i`` moves link ``i`` relative to link ``i - 1`` (link 0 is the
fixed base).  Its placement is one of

* :class:`DH` -- a standard (distal) Denavit-Hartenberg row, link frame ``i``
  on the axis of joint ``i + 1``, joint about/along ``z_{i-1}``;
* :class:`DH` with ``modified=True`` -- Craig's proximal convention;
* :class:`Origin` -- a general fixed transform (translation plus roll-pitch-yaw,
  as URDF writes it) from the parent link frame to the joint frame, and a joint
  axis in that joint frame; the link frame is the joint frame after the motion.

Link inertial data are expressed in the link frame: centre of mass ``com`` and
the inertia tensor about the centre of mass with named fields, optionally in
its own inertial frame rotated by ``inertia_rpy`` relative to the link frame.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass, field

import numpy as np

from .errors import SymneError

JOINT_TYPES = ("revolute", "prismatic")
DEFAULT_GRAVITY = (0.0, 0.0, -9.81)

# Relative tolerance of the inertia checks: data files round to a few digits,
# so a tensor that is PSD up to round-off must still load.
_INERTIA_RTOL = 1e-9


class RobotModelError(SymneError, ValueError):
    """A robot description that cannot describe a physical serial chain.

    The message names the file (when there is one), the joint or link, the
    field and what was expected, on one line.
    """


def _where(context: str, item: str, message: str) -> str:
    """``file: joint 2 ('j2'): field: problem``, skipping what is unknown."""
    return ": ".join(p for p in (context, item, message) if p)


def _finite_vector(value, n: int, what: str) -> tuple[float, ...]:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise RobotModelError(f"{what}: expected {n} numbers, got {value!r}") from None
    if arr.shape != (n,):
        raise RobotModelError(f"{what}: expected {n} numbers, got {value!r}")
    if not np.all(np.isfinite(arr)):
        raise RobotModelError(f"{what}: expected finite numbers, got {value!r}")
    return tuple(float(x) for x in arr)


def _finite_number(value, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise RobotModelError(f"{what}: expected a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise RobotModelError(f"{what}: expected a finite number, got {value!r}")
    return value


@dataclass(frozen=True)
class Inertia:
    """Inertia tensor about the centre of mass, by named fields (kg m^2)."""

    ixx: float
    iyy: float
    izz: float
    ixy: float = 0.0
    ixz: float = 0.0
    iyz: float = 0.0

    def matrix(self) -> np.ndarray:
        """The symmetric 3x3 tensor."""
        return np.array(
            [
                [self.ixx, self.ixy, self.ixz],
                [self.ixy, self.iyy, self.iyz],
                [self.ixz, self.iyz, self.izz],
            ]
        )

    @classmethod
    def from_matrix(cls, m) -> Inertia:
        m = np.asarray(m, dtype=float)
        m = 0.5 * (m + m.T)
        return cls(m[0, 0], m[1, 1], m[2, 2], m[0, 1], m[0, 2], m[1, 2])


@dataclass(frozen=True)
class Link:
    """A rigid link: mass, centre of mass and inertia, in the link frame."""

    name: str
    mass: float
    com: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inertia: Inertia = field(default_factory=lambda: Inertia(0.0, 0.0, 0.0))
    inertia_rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def inertia_in_link_frame(self) -> np.ndarray:
        """Inertia about the centre of mass, with axes of the link frame."""
        from .transforms import rpy_matrix

        r = rpy_matrix(self.inertia_rpy)
        return r @ self.inertia.matrix() @ r.T


@dataclass(frozen=True)
class DH:
    """A Denavit-Hartenberg row; ``theta`` and ``d`` are the joint offsets."""

    alpha: float
    a: float
    d: float
    theta: float = 0.0
    modified: bool = False


@dataclass(frozen=True)
class Origin:
    """A general joint placement: parent link frame to joint frame, plus axis."""

    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)


@dataclass(frozen=True)
class Joint:
    """A one-degree-of-freedom joint and the link it moves.

    ``rotor_inertia`` is the motor rotor inertia on the motor side and
    ``gear_ratio`` the reduction; their reflected inertia
    ``gear_ratio**2 * rotor_inertia`` adds to the diagonal of M.
    """

    name: str
    type: str
    placement: DH | Origin
    link: Link
    rotor_inertia: float = 0.0
    gear_ratio: float = 1.0

    @property
    def reflected_inertia(self) -> float:
        return self.gear_ratio**2 * self.rotor_inertia


@dataclass(frozen=True)
class Robot:
    """A validated serial robot.

    Parameters
    ----------
    name : str
        Short name, used for generated code and reports.
    joints : sequence of Joint
        From the base to the tip.
    gravity : 3 numbers
        Gravity acceleration in the base frame (m/s^2).
    description : str
        Free text: where the numbers come from.
    source : str
        The file the robot was loaded from, for error messages.
    """

    name: str
    joints: tuple[Joint, ...]
    gravity: tuple[float, float, float] = DEFAULT_GRAVITY
    description: str = ""
    source: str = ""

    def __post_init__(self):
        object.__setattr__(self, "joints", tuple(self.joints))
        validate(self)

    @property
    def dof(self) -> int:
        """Number of joints N."""
        return len(self.joints)

    @property
    def links(self) -> tuple[Link, ...]:
        return tuple(j.link for j in self.joints)

    @property
    def joint_types(self) -> str:
        """The chain as letters, e.g. ``"RRPR"``."""
        return "".join("R" if j.type == "revolute" else "P" for j in self.joints)

    @property
    def total_mass(self) -> float:
        return sum(j.link.mass for j in self.joints)

    def to_dict(self) -> dict:
        """A plain, JSON-serialisable description (placements tagged)."""
        joints = []
        for j in self.joints:
            d = asdict(j)
            d["placement"] = {"kind": type(j.placement).__name__, **asdict(j.placement)}
            joints.append(d)
        return _floats({"name": self.name, "gravity": list(self.gravity), "joints": joints})

    def fingerprint(self) -> str:
        """A short hash of everything that changes the dynamics (not the name or text)."""
        data = self.to_dict()
        data.pop("name")
        text = json.dumps(data, sort_keys=True, separators=(",", ":"), default=float)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def _floats(data):
    """Every int (not bool) as float, so ``mass=4`` and ``mass=4.0`` describe the same robot."""
    if isinstance(data, dict):
        return {k: _floats(v) for k, v in data.items()}
    if isinstance(data, (list, tuple)):
        return [_floats(v) for v in data]
    if isinstance(data, int) and not isinstance(data, bool):
        return float(data)
    return data


def validate(robot: Robot) -> None:
    """Check every field of a robot; raise :class:`RobotModelError` on the first bad one."""
    ctx = robot.source
    if not isinstance(robot.name, str) or not robot.name:
        raise RobotModelError(_where(ctx, "robot", "name: expected a non-empty string"))
    if len(robot.joints) == 0:
        raise RobotModelError(_where(ctx, "robot", "joints: expected at least one joint"))
    object.__setattr__(robot, "gravity", _finite_vector(robot.gravity, 3, _where(ctx, "robot", "gravity")))
    names = set()
    for index, joint in enumerate(robot.joints, start=1):
        if not isinstance(joint, Joint):
            raise RobotModelError(_where(ctx, f"joint {index}", "expected a Joint"))
        label = f"joint {index} ({joint.name!r})"
        if joint.name in names:
            raise RobotModelError(_where(ctx, label, "name: duplicate joint name"))
        names.add(joint.name)
        _validate_joint(joint, ctx, label)


def _validate_joint(joint: Joint, ctx: str, label: str) -> None:
    if joint.type not in JOINT_TYPES:
        raise RobotModelError(
            _where(ctx, label, f"type: expected one of {', '.join(JOINT_TYPES)}, got {joint.type!r}")
        )
    p = joint.placement
    if isinstance(p, DH):
        for f in ("alpha", "a", "d", "theta"):
            _finite_number(getattr(p, f), _where(ctx, label, f"dh.{f}"))
    elif isinstance(p, Origin):
        _finite_vector(p.xyz, 3, _where(ctx, label, "origin.xyz"))
        _finite_vector(p.rpy, 3, _where(ctx, label, "origin.rpy"))
        axis = np.asarray(_finite_vector(p.axis, 3, _where(ctx, label, "axis")))
        if np.linalg.norm(axis) < 1e-12:
            raise RobotModelError(_where(ctx, label, "axis: expected a non-zero vector"))
    else:
        raise RobotModelError(_where(ctx, label, "placement: expected a DH row or an origin"))
    r = _finite_number(joint.rotor_inertia, _where(ctx, label, "rotor_inertia"))
    if r < 0:
        raise RobotModelError(_where(ctx, label, f"rotor_inertia: expected >= 0, got {r}"))
    g = _finite_number(joint.gear_ratio, _where(ctx, label, "gear_ratio"))
    if g == 0:
        raise RobotModelError(_where(ctx, label, "gear_ratio: expected a non-zero number"))
    validate_link(joint.link, ctx, label)


def validate_link(link: Link, source: str = "", where: str = "", prefix: str = "link.") -> None:
    """Check a link's fields; raise :class:`RobotModelError` on the first bad one.

    The message reads ``source: where: <prefix><field>: problem``.  A robot's
    links are located as their fields sit in a robot file, under the joint
    that moves them: ``arm.toml: joint 2 ('j2'): link.mass: ...``; a loader
    checking a file's own link element passes that element as ``where`` and
    no prefix (``arm.urdf: link 'l2': inertia: ...``).
    """
    ctx, label = source, where
    if not isinstance(link, Link):
        raise RobotModelError(
            _where(ctx, label, f"{prefix or 'link: '}expected a Link".replace(".", ": ", 1))
        )
    mass = _finite_number(link.mass, _where(ctx, label, f"{prefix}mass"))
    if mass < 0:
        raise RobotModelError(_where(ctx, label, f"{prefix}mass: expected >= 0, got {mass}"))
    _finite_vector(link.com, 3, _where(ctx, label, f"{prefix}com"))
    _finite_vector(link.inertia_rpy, 3, _where(ctx, label, f"{prefix}inertia_rpy"))
    if not isinstance(link.inertia, Inertia):
        raise RobotModelError(_where(ctx, label, f"{prefix}inertia: expected ixx, iyy, izz, ixy, ixz, iyz"))
    for f in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz"):
        _finite_number(getattr(link.inertia, f), _where(ctx, label, f"{prefix}inertia.{f}"))
    moments = np.linalg.eigvalsh(link.inertia.matrix())
    scale = max(float(np.max(np.abs(moments))), 1e-300)
    tol = _INERTIA_RTOL * scale
    if moments[0] < -tol:
        raise RobotModelError(
            _where(
                ctx,
                label,
                f"{prefix}inertia: expected a positive semi-definite tensor, "
                f"principal moments are {', '.join(f'{m:.6g}' for m in moments)}",
            )
        )
    a, b, c = moments
    if c > a + b + tol:
        raise RobotModelError(
            _where(
                ctx,
                label,
                f"{prefix}inertia: principal moments {a:.6g}, {b:.6g}, {c:.6g} break the triangle "
                "inequality (each must be at most the sum of the other two)",
            )
        )
