"""From a kinematic tree (URDF links and joints, MJCF bodies) to one serial chain.

The file readers (:mod:`.urdf_loader`, :mod:`.mjcf_loader`) build a :class:`Tree`;
:func:`serial_chain` picks the chain and reduces everything else to it, exactly
as Pinocchio's ``buildReducedModel`` does with the other joints locked:

* The chain is the path from the base link (the tree's root, or ``base``) to
  the tip link (``tip``, or the end of the only branch with moving joints);
  its moving joints are the robot's joints.
* Every other link is rigidly attached to the chain link it hangs on, through
  its joints at their lock positions (``lock``; 0, the file's reference, by
  default): fixed joints, side branches of chain links and everything below
  the tip.  Their masses, centres of mass and inertias join that link's.
  A locked joint on the path is fixed as well.
* Whatever hangs on the fixed base (fixed links, and moving branches, which
  cannot affect the chain) is not modelled and not validated; it is listed.
* Gravity is given in the tree's root frame (the world); it is turned into the
  base link's frame through the path from the root to the base, so an arm
  mounted on a tilted base feels it right.

Rotations are composed as matrices and stay matrices (``Origin.rotation``,
``Link.inertia_rotation``) unless the angles round-trip exactly: turning a
composed rotation back into roll-pitch-yaw loses precision near pitch = +-pi/2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..joints import KINDS
from ..model import (
    DEFAULT_GRAVITY,
    Inertia,
    Joint,
    Link,
    Origin,
    Robot,
    RobotModelError,
    as_rotation,
    validate_link,
)
from ..transforms import matmul, matrix_rpy, rpy_matrix
from .rigid_bodies import Body, lump

__all__ = ["Inertial", "TreeJoint", "Tree", "serial_chain", "MOVING"]

#: Joint types a tree can hold that move (symne's kinds; the readers map their formats' types to them).
MOVING = tuple(KINDS)


@dataclass
class Inertial:
    """A link's inertial: mass, centre of mass and inertia in a frame rotated by ``rotation``.

    ``rpy`` is the rotation as the file wrote it (None when the file gave a quaternion).
    """

    mass: float
    com: tuple[float, float, float]
    inertia: Inertia
    rotation: np.ndarray
    rpy: tuple[float, float, float] | None = None


@dataclass
class TreeJoint:
    """A joint of the tree: parent link frame to joint frame, then a motion along ``axis``.

    ``type`` is a symne joint kind's name (:data:`symne.joints.KINDS`),
    ``"fixed"`` or a kind symne does not model (the message for it is in
    :attr:`Tree.unsupported`).
    ``rpy`` is the rotation as the file wrote it, when it did.
    """

    name: str
    type: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rotation: np.ndarray
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    rpy: tuple[float, float, float] | None = None
    mimic: str | None = None
    armature: float = 0.0


@dataclass
class Tree:
    """Links (name to inertial or None) and joints (by name, file order) of one description."""

    source: str
    name: str
    kind: str  # "URDF" or "MJCF", for messages
    links: dict[str, Inertial | None]
    joints: dict[str, TreeJoint]
    gravity: tuple[float, float, float] = DEFAULT_GRAVITY
    unsupported: dict[str, str] = field(default_factory=dict)
    filename: str = ""  # for the description

    def fail(self, *parts: str) -> RobotModelError:
        return RobotModelError(": ".join((self.source,) + tuple(p for p in parts if p)))


class _Frame:
    """A rigid transform (rotation, translation); ``exact`` while it is still the identity."""

    def __init__(self, rotation=None, translation=None):
        self.exact = rotation is None
        self.rotation = np.eye(3) if rotation is None else rotation
        self.translation = np.zeros(3) if translation is None else translation

    def then(self, rotation, translation) -> _Frame:
        return _Frame(matmul(self.rotation, rotation), self.translation + matmul(self.rotation, translation))


def _motion(joint: TreeJoint, value: float):
    """The joint's own motion at position ``value``: (rotation, translation) in the joint frame."""
    if joint.type not in MOVING:  # fixed, or a floating/planar joint at its neutral position
        return np.eye(3), np.zeros(3)
    return KINDS[joint.type].motion(joint.axis, value)


def _placement(joint: TreeJoint, value: float):
    """Parent link frame to child link frame with the joint at ``value``."""
    r, p = _motion(joint, value)
    return matmul(joint.rotation, r), np.asarray(joint.xyz, dtype=float) + matmul(joint.rotation, p)


def _tree_structure(tree: Tree):
    parent_joint: dict[str, TreeJoint] = {}
    children: dict[str, list[TreeJoint]] = {name: [] for name in tree.links}
    for joint in tree.joints.values():
        if joint.child in parent_joint:
            other = parent_joint[joint.child].name
            raise tree.fail(
                f"link {joint.child!r}",
                f"is the child of two joints ({other!r} and {joint.name!r}); a {tree.kind} must be a tree",
            )
        parent_joint[joint.child] = joint
        children[joint.parent].append(joint)
    return parent_joint, children


def _choose_base(tree: Tree, parent_joint, base) -> tuple[str, str]:
    """The base link and the tree's root."""
    if not tree.links:
        raise tree.fail("has no links or joints: nothing to model")
    roots = [name for name in tree.links if name not in parent_joint]
    if base is not None:
        if base not in tree.links:
            raise tree.fail("base", f"unknown link {base!r}")
    if not roots:
        raise tree.fail("no root link: the joints form a loop")
    if len(roots) > 1 and base is None:
        raise tree.fail(
            f"several root links ({', '.join(map(repr, roots))}); a {tree.kind} is one tree "
            "(or pass base=<link>)"
        )
    if base is None:
        return roots[0], roots[0]
    root = base
    while root in parent_joint:
        root = parent_joint[root].parent
    return base, root


def _check_lock(tree: Tree, lock) -> dict[str, float]:
    out = {}
    for name, value in (lock or {}).items():
        if name not in tree.joints:
            close = [j for j in tree.joints if name.lower() in j.lower()][:3]
            hint = f" (did you mean {', '.join(map(repr, close))}?)" if close else ""
            raise tree.fail("lock", f"unknown joint {name!r}{hint}")
        joint = tree.joints[name]
        if joint.type not in MOVING:
            raise tree.fail(
                "lock", f"joint {name!r} is {joint.type}: only moving joints ({', '.join(MOVING)}) lock"
            )
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise tree.fail("lock", f"joint {name!r}: expected a finite position, got {value!r}")
        out[name] = float(value)
    return out


def _moving(joint: TreeJoint, locked) -> bool:
    """Moves (or would, for a kind symne does not model) unless fixed or locked."""
    return joint.type != "fixed" and joint.name not in locked


def _moving_ends(base: str, children, locked) -> list[str]:
    """Chain ends: child links of moving joints that have no moving joint below them."""
    ends = []

    def walk(link: str) -> bool:
        any_moving = False
        for joint in children[link]:
            below = walk(joint.child)
            if _moving(joint, locked):
                if not below:
                    ends.append(joint.child)
                any_moving = True
            any_moving = any_moving or below
        return any_moving

    walk(base)
    return ends


def _path(start: str, end: str, parent_joint) -> list[TreeJoint] | None:
    """Joints from ``start`` down to ``end``, or None if ``end`` is not below ``start``."""
    path, link = [], end
    while link != start:
        joint = parent_joint.get(link)
        if joint is None:
            return None
        path.append(joint)
        link = joint.parent
    return path[::-1]


def _number(x: float) -> str:
    return f"{x:.6g}"


def serial_chain(
    tree: Tree,
    tip: str | None = None,
    base: str | None = None,
    lock=None,
    gravity=None,
) -> Robot:
    """The serial chain from ``base`` to ``tip``, everything else reduced onto it (see the module notes).

    Parameters
    ----------
    tree : Tree
    tip, base : str, optional
        Link names; defaults: the only chain end, the tree's root.
    lock : dict, optional
        Joint name to position (rad or m) for joints off the chain, or on it to
        make them rigid; others off the chain are locked at 0.
    gravity : 3 numbers, optional
        In the root (world) frame; default: the tree's own.
    """
    parent_joint, children = _tree_structure(tree)
    base, root = _choose_base(tree, parent_joint, base)
    locked = _check_lock(tree, lock)

    if tip is None:
        ends = _moving_ends(base, children, locked)
        if not ends:
            raise tree.fail(f"no moving joints below base link {base!r}")
        if len(ends) > 1:
            raise tree.fail(
                f"the tree branches into several chains, ending at links {', '.join(map(repr, ends))}; "
                "symne models one serial chain: choose its end with tip=<link> (--tip on the command line)"
            )
        tip = ends[0]
    elif tip not in tree.links:
        raise tree.fail("tip", f"unknown link {tip!r}")
    path_joints = _path(base, tip, parent_joint)
    if path_joints is None:
        raise tree.fail("tip", f"link {tip!r} is not below base link {base!r}")
    chain = [j for j in path_joints if _moving(j, locked)]
    for joint in chain:
        if joint.type not in MOVING:
            raise tree.fail(f"joint {joint.name!r}", f"type {joint.type!r}: {tree.unsupported[joint.type]}")
        if joint.mimic is not None:
            raise tree.fail(
                f"joint {joint.name!r}",
                f"mimics joint {joint.mimic!r}: mimic joints are not supported on the chain "
                "(symne needs independent joint coordinates; lock it with lock={name: value})",
            )
    if not chain:
        raise tree.fail(f"no moving joints between base link {base!r} and tip link {tip!r}")
    chain_index = {j.name: k for k, j in enumerate(chain, start=1)}

    # Every link in the base's subtree joins a rigid body: 0 the fixed base, k the link moved by joint k.
    body_of: dict[str, int] = {base: 0}
    frame_of: dict[str, _Frame] = {base: _Frame()}
    notes, on_base, ignored, fixed_merged, lock_merged = [], [], [], [], []
    stack = [base]
    while stack:  # depth first, in file order
        link = stack.pop()
        below = []
        for joint in children[link]:
            child, k = joint.child, body_of[link]
            if joint.name in chain_index:
                body_of[child], frame_of[child] = chain_index[joint.name], _Frame()
            elif k == 0 and _moving(joint, locked):
                ignored.append(joint.name)  # cannot move the chain: not modelled
                notes.append(f"joint {joint.name!r} and all it carries: ignored (moving, on the fixed base)")
                continue
            elif joint.type not in MOVING and joint.type != "fixed":
                raise tree.fail(
                    f"joint {joint.name!r}", f"type {joint.type!r}: {tree.unsupported[joint.type]}"
                )
            else:
                value = locked.get(joint.name, 0.0)
                body_of[child] = k
                frame_of[child] = frame_of[link].then(*_placement(joint, value))
                if k == 0:
                    on_base.append(child)
                elif joint.type != "fixed":
                    lock_merged.append((joint.name, value))
                    notes.append(
                        f"link {child!r} merged into {chain[k - 1].child!r}: joint {joint.name!r} "
                        f"locked at {_number(value)}"
                    )
                else:
                    fixed_merged.append(child)
                    notes.append(f"link {child!r} merged into {chain[k - 1].child!r}: fixed joint")
            below.append(child)
        stack.extend(reversed(below))

    parts: dict[int, list[tuple[str, Inertial, _Frame]]] = {k: [] for k in range(1, len(chain) + 1)}
    for link, k in body_of.items():
        inertial = tree.links[link]
        if k and inertial is not None:  # links on the fixed base are not modelled, so not checked
            _check_link(_own_link(inertial, link), tree.source)
            parts[k].append((link, inertial, frame_of[link]))

    robot_joints = []
    for k, joint in enumerate(chain, start=1):
        robot_joints.append(
            Joint(
                name=joint.name,
                type=joint.type,
                placement=_origin(joint, frame_of[joint.parent]),
                link=_body_link(tree, joint, parts[k]),
                rotor_inertia=joint.armature,
            )
        )
    locked_on_path = [j.name for j in path_joints if j.name in locked]
    description = f"From {tree.kind} {tree.filename}: chain {base!r} -> {tip!r}"
    if on_base:
        description += f"; fixed to the base (not modelled): {', '.join(on_base)}"
    if fixed_merged:
        description += f"; fixed links merged: {', '.join(fixed_merged)}"
    if lock_merged:
        description += "; merged through locked joints: " + ", ".join(
            f"{name} at {_number(value)}" for name, value in lock_merged
        )
    if locked_on_path:
        description += "; locked on the chain: " + ", ".join(
            f"{name} at {_number(locked[name])}" for name in locked_on_path
        )
    if ignored:
        description += f"; ignored (moving, on the fixed base): joints {', '.join(ignored)}"
    return Robot(
        name=tree.name,
        joints=robot_joints,
        gravity=_base_gravity(tree, root, base, parent_joint, locked, gravity),
        description=description,
        source=tree.source,
        notes=tuple(notes),
    )


def _base_gravity(tree, root, base, parent_joint, locked, gravity):
    """Gravity in the base link's frame: the world's (root frame), turned through the root -> base path."""
    g = np.asarray(tree.gravity if gravity is None else gravity, dtype=float)
    rotation = np.eye(3)
    for joint in _path(root, base, parent_joint):
        rotation = matmul(rotation, _placement(joint, locked.get(joint.name, 0.0))[0])
    if np.array_equal(rotation, np.eye(3)):
        return tuple(float(x) for x in g)
    return tuple(float(x) for x in matmul(rotation.T, g))


def _exact_rpy(rotation: np.ndarray):
    """``(rpy, None)`` when the angles give back exactly this matrix, else ``(display rpy, matrix)``."""
    rpy = matrix_rpy(rotation)
    if np.array_equal(rpy_matrix(rpy), rotation):
        return rpy, None
    return rpy, as_rotation(rotation)


def _origin(joint: TreeJoint, parent: _Frame) -> Origin:
    if parent.exact and joint.rpy is not None:  # as the file wrote it
        return Origin(xyz=tuple(joint.xyz), rpy=tuple(joint.rpy), axis=tuple(joint.axis))
    frame = parent.then(joint.rotation, joint.xyz)
    rpy, rotation = _exact_rpy(frame.rotation)
    return Origin(
        xyz=tuple(float(x) for x in frame.translation), rpy=rpy, axis=tuple(joint.axis), rotation=rotation
    )


def _own_link(inertial: Inertial, name: str) -> Link:
    if inertial.rpy is not None:
        return Link(name, inertial.mass, tuple(inertial.com), inertial.inertia, tuple(inertial.rpy))
    rpy, rotation = _exact_rpy(inertial.rotation)
    return Link(name, inertial.mass, tuple(inertial.com), inertial.inertia, rpy, rotation)


def _check_link(link: Link, source: str) -> None:
    """The model's own checks (PSD, triangle inequality, ...) on one link, named as the file names it."""
    validate_link(link, source, f"link {link.name!r}", prefix="")


def _body_link(tree: Tree, joint: TreeJoint, parts) -> Link:
    name = joint.child
    if not parts:
        raise tree.fail(
            f"link {name!r}",
            f"moved by joint {joint.name!r} but has no <inertial> (nor has any link fixed to it): "
            "symne will not assume a massless link; give it an <inertial> (mass 0 if you mean it)",
        )
    if len(parts) == 1:
        link, inertial, frame = parts[0]
        if frame.exact:  # the chain link itself: keep the file's numbers as written
            return _own_link(inertial, name)
        rpy, rotation = _exact_rpy(matmul(frame.rotation, inertial.rotation))
        return Link(
            name=name,
            mass=inertial.mass,
            com=tuple(float(x) for x in matmul(frame.rotation, inertial.com) + frame.translation),
            inertia=inertial.inertia,
            inertia_rpy=rpy,
            inertia_rotation=rotation,
        )
    bodies = []
    for _, inertial, frame in parts:
        own = Body(
            mass=inertial.mass,
            com=np.asarray(inertial.com, dtype=float),
            inertia=matmul(matmul(inertial.rotation, inertial.inertia.matrix()), inertial.rotation.T),
        )
        bodies.append(own.moved(frame.rotation, frame.translation))
    total = lump(bodies)
    return Link(
        name=name,
        mass=total.mass,
        com=tuple(float(x) for x in total.com),
        inertia=Inertia.from_matrix(total.inertia),
    )
