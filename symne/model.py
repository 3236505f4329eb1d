"""Robot model: a serial chain of one-degree-of-freedom joints (see :mod:`symne.joints`) with rigid links.

The model is plain, immutable data validated on construction. It knows nothing
of the recursion, code generation or file formats; loaders build it, the
link_terms module turns it into per-link constants for the recursion.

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

Composed placements (a URDF joint below fixed ones, a merged inertial frame, an
MJCF quaternion) carry their rotation matrix as well: ``Origin.rotation`` and
``Link.inertia_rotation``.  When given, the matrix is the rotation and the
roll-pitch-yaw angles beside it are only for display: turning a matrix back
into angles loses up to 1e-5 of the rotation near pitch = +-pi/2.  Robots
without them keep the fingerprint they always had.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass, field

import numpy as np

from .errors import SymneError
from .joints import KINDS, JointKind

#: The joint kinds' names (``Joint.type``); the kinds themselves are in :mod:`symne.joints`.
JOINT_TYPES = tuple(KINDS)
_PITCHED = " or ".join(k.name for k in KINDS.values() if k.pitched)
DEFAULT_GRAVITY = (0.0, 0.0, -9.81)

# Tolerance of the inertia checks, relative to the tensor's own size (its
# largest entry): data files round to a few digits, so a tensor that is PSD up
# to round-off must still load.  The absolute floor (kg m^2) is far below any
# physical body (a 1 g bead of 1 mm radius has 4e-10) and lets a tensor that is
# zero up to rounding load (iCub writes ixz = 1.36e-20 beside zeros).
_INERTIA_RTOL = 1e-9
_INERTIA_ATOL = 1e-15
# A given rotation matrix must be orthonormal to this.
_ROTATION_TOL = 1e-9

Rotation = tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]


def as_rotation(matrix) -> Rotation:
    """A 3x3 matrix as the nested tuple the model stores (hashable, exact floats)."""
    m = np.asarray(matrix, dtype=float)
    return tuple(tuple(float(x) for x in row) for row in m)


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
    inertia_rotation: Rotation | None = None

    def inertial_frame(self) -> np.ndarray:
        """Rotation from the inertial frame to the link frame."""
        from .transforms import rotation_or_rpy

        return rotation_or_rpy(self.inertia_rotation, self.inertia_rpy)

    def inertia_in_link_frame(self) -> np.ndarray:
        """Inertia about the centre of mass, with axes of the link frame."""
        from .transforms import matmul  # the same bits on every CPU (see transforms)

        r = self.inertial_frame()
        return matmul(matmul(r, self.inertia.matrix()), r.T)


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
    rotation: Rotation | None = None

    def rotation_matrix(self) -> np.ndarray:
        """Rotation from the parent link frame to the joint frame (``rotation`` if given, else ``rpy``)."""
        from .transforms import rotation_or_rpy

        return rotation_or_rpy(self.rotation, self.rpy)


@dataclass(frozen=True)
class Joint:
    """A one-degree-of-freedom joint and the link it moves.

    ``type`` names its kind (:data:`symne.joints.KINDS`: ``"revolute"``,
    ``"prismatic"``, ``"helical"``).  ``rotor_inertia`` is the motor rotor
    inertia on the motor side and ``gear_ratio`` the reduction; their
    reflected inertia ``gear_ratio**2 * rotor_inertia`` adds to the diagonal
    of M.  ``pitch`` (metres of travel per radian) is given for a helical
    joint only, and ``None`` otherwise.
    """

    name: str
    type: str
    placement: DH | Origin
    link: Link
    rotor_inertia: float = 0.0
    gear_ratio: float = 1.0
    pitch: float | None = None

    @property
    def kind(self) -> JointKind:
        """The joint's kind (:mod:`symne.joints`): its motion subspace and everything that follows."""
        return KINDS[self.type]

    @property
    def subspace(self) -> tuple[float, float]:
        """``(a, b)``: angular and linear velocity along the axis per unit ``qd`` (:mod:`symne.joints`)."""
        return self.kind.subspace(self.pitch)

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
    notes : tuple of str
        What a loader did beyond reading numbers: links merged (and at which
        joint positions), branches ignored.  Not part of the fingerprint.
    """

    name: str
    joints: tuple[Joint, ...]
    gravity: tuple[float, float, float] = DEFAULT_GRAVITY
    description: str = ""
    source: str = ""
    notes: tuple[str, ...] = ()

    def __post_init__(self):
        object.__setattr__(self, "joints", tuple(self.joints))
        object.__setattr__(self, "notes", tuple(self.notes))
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
        return "".join(j.kind.letter for j in self.joints)

    @property
    def total_mass(self) -> float:
        return sum(j.link.mass for j in self.joints)

    def to_dict(self) -> dict:
        """A plain, JSON-serialisable description (placements tagged)."""
        joints = []
        for j in self.joints:
            d = asdict(j)
            d["placement"] = {"kind": type(j.placement).__name__, **asdict(j.placement)}
            # Absent exact rotations leave the dictionary (and the fingerprint) as before they existed.
            if d["placement"].get("rotation", 0) is None:
                del d["placement"]["rotation"]
            if d["link"]["inertia_rotation"] is None:
                del d["link"]["inertia_rotation"]
            if d["pitch"] is None:  # kinds without a pitch keep the fingerprint they always had
                del d["pitch"]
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
    if joint.kind.pitched:
        if joint.pitch is None:
            raise RobotModelError(
                _where(ctx, label, f"pitch: missing (required for a {joint.type} joint: metres per radian)")
            )
        _finite_number(joint.pitch, _where(ctx, label, "pitch"))
    elif joint.pitch is not None:
        raise RobotModelError(
            _where(ctx, label, f"pitch: only a {_PITCHED} joint has one (this joint is {joint.type})")
        )
    p = joint.placement
    if isinstance(p, DH):
        for f in ("alpha", "a", "d", "theta"):
            _finite_number(getattr(p, f), _where(ctx, label, f"dh.{f}"))
    elif isinstance(p, Origin):
        _finite_vector(p.xyz, 3, _where(ctx, label, "origin.xyz"))
        _finite_vector(p.rpy, 3, _where(ctx, label, "origin.rpy"))
        if p.rotation is not None:
            _check_rotation(p.rotation, _where(ctx, label, "origin.rotation"))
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
    if link.inertia_rotation is not None:
        _check_rotation(link.inertia_rotation, _where(ctx, label, f"{prefix}inertia_rotation"))
    if not isinstance(link.inertia, Inertia):
        raise RobotModelError(_where(ctx, label, f"{prefix}inertia: expected ixx, iyy, izz, ixy, ixz, iyz"))
    for f in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz"):
        _finite_number(getattr(link.inertia, f), _where(ctx, label, f"{prefix}inertia.{f}"))
    tensor = link.inertia.matrix()
    moments = np.linalg.eigvalsh(tensor)
    tol = _INERTIA_RTOL * float(np.max(np.abs(tensor))) + _INERTIA_ATOL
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


def _check_rotation(value, what: str) -> None:
    try:
        m = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise RobotModelError(f"{what}: expected a 3x3 rotation matrix, got {value!r}") from None
    if m.shape != (3, 3) or not np.all(np.isfinite(m)):
        raise RobotModelError(f"{what}: expected a 3x3 rotation matrix of finite numbers, got {value!r}")
    if np.max(np.abs(m @ m.T - np.eye(3))) > _ROTATION_TOL or np.linalg.det(m) < 0:
        raise RobotModelError(f"{what}: expected a rotation matrix (orthonormal, determinant +1)")
