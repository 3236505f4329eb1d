"""URDF files: the kinematic and inertial subset that makes a serial chain.

Read with the standard library's ElementTree: symne needs links, joints,
origins, axes and inertials, and wants its own exact error messages, not a
mesh-loading stack.

What the loader does
--------------------
* The chain runs from the base link (the tree's root, or ``base``) to a tip
  link (``tip``, or the end of the only branch that has moving joints).
* ``revolute`` and ``continuous`` joints become revolute joints (limits are
  irrelevant to dynamics), ``prismatic`` stays prismatic.
* ``fixed`` joints are merged.  A link hung on a fixed joint moves with its
  parent: its mass, centre of mass and inertia join the parent's (inertia
  rotated into the parent's axes, parallel-axis theorem), and the fixed
  transform is composed into the next moving joint's origin.  Fixed links
  before the first moving joint belong to the fixed base and are ignored.
* Side branches that hang on the chain by fixed joints only are merged the
  same way.  Below an explicit ``tip``, fixed links merge into the tip and
  moving joints are left out with everything they carry (listed in the
  robot's description); anywhere else a moving joint off the chain is an
  error naming it.
* Errors, one line each: ``floating`` and ``planar`` joints, ``mimic``
  joints on the chain, a moving link without ``<inertial>`` (no silent zero
  mass), several chain ends without ``tip``, bad numbers, broken trees,
  malformed XML (with file and line).

Gravity is the default ``(0, 0, -9.81)`` in the base link's frame.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..model import DEFAULT_GRAVITY, Inertia, Joint, Link, Origin, Robot, RobotModelError, validate_link
from ..transforms import matrix_rpy, rpy_matrix
from .rigid_bodies import Body, lump

__all__ = ["load_urdf"]

MOVING = {"revolute": "revolute", "continuous": "revolute", "prismatic": "prismatic"}
UNSUPPORTED = {
    "floating": "a floating joint (symne models fixed-base chains; pass base=<link> to start below it)",
    "planar": "a planar joint (symne models one-degree-of-freedom revolute and prismatic joints)",
}
URDF_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")


@dataclass
class _Inertial:
    mass: float
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    inertia: Inertia


@dataclass
class _Joint:
    name: str
    type: str
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis: tuple[float, float, float]
    mimic: str | None


class _Frame:
    """A rigid transform (rotation, translation); ``exact`` while it is still the identity."""

    def __init__(self, rotation=None, translation=None):
        self.exact = rotation is None
        self.rotation = np.eye(3) if rotation is None else rotation
        self.translation = np.zeros(3) if translation is None else translation

    def then(self, xyz, rpy) -> _Frame:
        r = rpy_matrix(rpy)
        return _Frame(self.rotation @ r, self.translation + self.rotation @ np.asarray(xyz, dtype=float))


class _Reader:
    def __init__(self, source: str):
        self.source = source

    def fail(self, *parts: str) -> RobotModelError:
        return RobotModelError(": ".join((self.source,) + tuple(p for p in parts if p)))

    def floats(self, text: str | None, n: int, what: str, default=None) -> tuple[float, ...]:
        if text is None:
            if default is None:
                raise self.fail(what, "missing")
            return default
        parts = text.split()
        try:
            values = tuple(float(p) for p in parts)
        except ValueError:
            values = ()
        if len(values) != n or len(parts) != n:
            raise self.fail(what, f"expected {n} number{'s' if n > 1 else ''}, got {text!r}")
        if not all(math.isfinite(v) for v in values):
            raise self.fail(what, f"expected finite numbers, got {text!r}")
        return values

    def origin(self, element, what: str):
        origin = element.find("origin")
        if origin is None:
            return (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
        return (
            self.floats(origin.get("xyz"), 3, f"{what}: origin xyz", default=(0.0, 0.0, 0.0)),
            self.floats(origin.get("rpy"), 3, f"{what}: origin rpy", default=(0.0, 0.0, 0.0)),
        )

    def inertial(self, link, name: str) -> _Inertial | None:
        found = link.findall("inertial")
        if not found:
            return None
        if len(found) > 1:
            raise self.fail(f"link {name!r}", "expected at most one <inertial>")
        element = found[0]
        where = f"link {name!r}: inertial"
        mass = element.find("mass")
        if mass is None:
            raise self.fail(where, "mass: missing <mass value=...>")
        (m,) = self.floats(mass.get("value"), 1, f"{where}: mass")
        if m < 0:
            raise self.fail(where, f"mass: expected >= 0, got {m}")
        tensor = element.find("inertia")
        if tensor is None:
            raise self.fail(
                where, "inertia: missing <inertia ixx=... ixy=... ixz=... iyy=... iyz=... izz=...>"
            )
        moments = {}
        for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
            (moments[key],) = self.floats(tensor.get(key), 1, f"{where}: inertia {key}")
        xyz, rpy = self.origin(element, where)
        return _Inertial(mass=m, xyz=xyz, rpy=rpy, inertia=Inertia(**moments))

    def joint(self, element) -> _Joint:
        name = element.get("name")
        if not name:
            raise self.fail("<joint>", "name: missing")
        where = f"joint {name!r}"
        kind = element.get("type")
        if kind not in URDF_TYPES:
            raise self.fail(where, f"type: expected one of {', '.join(URDF_TYPES)}, got {kind!r}")
        ends = {}
        for tag in ("parent", "child"):
            end = element.find(tag)
            if end is None or not end.get("link"):
                raise self.fail(where, f"{tag}: missing <{tag} link=...>")
            ends[tag] = end.get("link")
        xyz, rpy = self.origin(element, where)
        axis_element = element.find("axis")
        # URDF's default axis is x (1, 0, 0).
        axis = self.floats(
            None if axis_element is None else axis_element.get("xyz"),
            3,
            f"{where}: axis xyz",
            default=(1.0, 0.0, 0.0),
        )
        mimic = element.find("mimic")
        return _Joint(
            name=name,
            type=kind,
            parent=ends["parent"],
            child=ends["child"],
            xyz=xyz,
            rpy=rpy,
            axis=axis,
            mimic=None if mimic is None else (mimic.get("joint") or "?"),
        )


def _check_link(link: Link, source: str) -> None:
    """The model's own checks (PSD, triangle inequality, ...) on one URDF link, named as the file names it."""
    validate_link(link, source, f"link {link.name!r}", prefix="")


def _link_of(inertial: _Inertial, name: str) -> Link:
    return Link(
        name=name,
        mass=inertial.mass,
        com=inertial.xyz,
        inertia=inertial.inertia,
        inertia_rpy=inertial.rpy,
    )


def _parse(path: Path, source: str):
    reader = _Reader(source)
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        line, column = exc.position  # expat counts columns from 0, editors from 1
        column += 1
        reason = str(exc).split(": line ")[0]
        raise RobotModelError(f"{source}: malformed XML at line {line}, column {column}: {reason}") from None
    except OSError as exc:
        raise RobotModelError(f"{source}: cannot read: {exc.strerror or exc}") from None
    if root.tag != "robot":
        raise reader.fail(f"root element is <{root.tag}>, expected <robot>")
    links: dict[str, _Inertial | None] = {}
    for element in root.findall("link"):
        name = element.get("name")
        if not name:
            raise reader.fail("<link>", "name: missing")
        if name in links:
            raise reader.fail(f"link {name!r}", "defined twice")
        links[name] = reader.inertial(element, name)
    joints: dict[str, _Joint] = {}
    for element in root.findall("joint"):
        joint = reader.joint(element)
        if joint.name in joints:
            raise reader.fail(f"joint {joint.name!r}", "defined twice")
        for end in (joint.parent, joint.child):
            if end not in links:
                raise reader.fail(f"joint {joint.name!r}", f"unknown link {end!r}")
        joints[joint.name] = joint
    return root.get("name") or path.stem, links, joints, reader


def _tree(links, joints, reader):
    """Parent joint of each link and child joints of each link (document order)."""
    parent_joint: dict[str, _Joint] = {}
    children: dict[str, list[_Joint]] = {name: [] for name in links}
    for joint in joints.values():
        if joint.child in parent_joint:
            other = parent_joint[joint.child].name
            raise reader.fail(
                f"link {joint.child!r}",
                f"is the child of two joints ({other!r} and {joint.name!r}); a URDF must be a tree",
            )
        parent_joint[joint.child] = joint
        children[joint.parent].append(joint)
    return parent_joint, children


def _choose_base(links, parent_joint, base, reader) -> str:
    if base is not None:
        if base not in links:
            raise reader.fail("base", f"unknown link {base!r}")
        return base
    roots = [name for name in links if name not in parent_joint]
    if not roots:
        raise reader.fail("no root link: the joints form a loop")
    if len(roots) > 1:
        raise reader.fail(
            f"several root links ({', '.join(map(repr, roots))}); a URDF is one tree (or pass base=<link>)"
        )
    return roots[0]


def _subtree(start: str, children) -> list[str]:
    out, stack = [], [start]
    while stack:
        name = stack.pop()
        out.append(name)
        stack.extend(j.child for j in reversed(children[name]))
    return out


def _path_to(base: str, tip: str, parent_joint) -> list[_Joint] | None:
    """Joints from ``base`` down to ``tip``, or None if ``tip`` is not below ``base``."""
    path, link = [], tip
    while link != base:
        joint = parent_joint.get(link)
        if joint is None:
            return None
        path.append(joint)
        link = joint.parent
    return path[::-1]


def _moving_ends(base: str, children) -> list[str]:
    """Chain ends: child links of moving joints that have no moving joint below them.

    Floating and planar joints count as moving here, so that they are reported, not cut off.
    """
    ends = []

    def walk(link: str) -> bool:
        any_moving = False
        for joint in children[link]:
            below = walk(joint.child)
            if joint.type in MOVING or joint.type in UNSUPPORTED:
                if not below:
                    ends.append(joint.child)
                any_moving = True
            any_moving = any_moving or below
        return any_moving

    walk(base)
    return ends


def load_urdf(path, tip: str | None = None, base: str | None = None) -> Robot:
    """A serial robot from a URDF file.

    Parameters
    ----------
    path : str or path-like
    tip : str, optional
        The link the chain ends at.  Without it, the moving joints must form
        one branch and the chain ends at its last moving link.
    base : str, optional
        The link taken as the fixed base (default: the tree's root).  Links
        outside its subtree are ignored; gravity is in its frame.

    Raises
    ------
    RobotModelError
        One line naming the file, the joint or link and the problem.
    """
    path = Path(path)
    source = str(path)
    robot_name, links, joints, reader = _parse(path, source)
    parent_joint, children = _tree(links, joints, reader)
    base = _choose_base(links, parent_joint, base, reader)

    if tip is None:
        ends = _moving_ends(base, children)
        if not ends:
            raise reader.fail(f"no moving joints below base link {base!r}")
        if len(ends) > 1:
            raise reader.fail(
                f"the tree branches into several chains, ending at links {', '.join(map(repr, ends))}; "
                "symne models one serial chain: choose its end with tip=<link>"
            )
        tip = ends[0]
    elif tip not in links:
        raise reader.fail("tip", f"unknown link {tip!r}")
    path_joints = _path_to(base, tip, parent_joint)
    if path_joints is None:
        raise reader.fail("tip", f"link {tip!r} is not below base link {base!r}")
    chain = [j for j in path_joints if j.type in MOVING or j.type in UNSUPPORTED]
    for joint in chain:
        if joint.type in UNSUPPORTED:
            raise reader.fail(f"joint {joint.name!r}", f"type {joint.type!r}: {UNSUPPORTED[joint.type]}")
        if joint.mimic is not None:
            raise reader.fail(
                f"joint {joint.name!r}",
                f"mimics joint {joint.mimic!r}: mimic joints are not supported "
                "(symne needs independent joint coordinates)",
            )
    if not chain:
        raise reader.fail(f"no moving joints between base link {base!r} and tip link {tip!r}")
    chain_index = {j.name: k for k, j in enumerate(chain, start=1)}
    below_tip = set(_subtree(tip, children))

    # Assign every link to a rigid body: 0 is the fixed base, k the link moved by chain joint k.
    body_of: dict[str, int] = {base: 0}
    frame_of: dict[str, _Frame] = {base: _Frame()}
    merged, on_base, left_out = [], [], []
    stack = [base]
    while stack:  # depth first, in document order
        link = stack.pop()
        below = []
        for joint in children[link]:
            child = joint.child
            if joint.name in chain_index:
                body_of[child], frame_of[child] = chain_index[joint.name], _Frame()
            elif joint.type == "fixed":
                body_of[child] = body_of[link]
                frame_of[child] = frame_of[link].then(joint.xyz, joint.rpy)
                (merged if body_of[link] else on_base).append(child)
            elif child in below_tip:
                left_out.append(joint.name)
                continue
            elif joint.type in UNSUPPORTED:
                raise reader.fail(f"joint {joint.name!r}", f"type {joint.type!r}: {UNSUPPORTED[joint.type]}")
            else:
                raise reader.fail(
                    f"joint {joint.name!r}",
                    f"{joint.type} joint on a side branch (to link {child!r}) off the chain "
                    f"from {base!r} to {tip!r}; symne models one serial chain: make it fixed, "
                    "or choose another tip",
                )
            below.append(child)
        stack.extend(reversed(below))

    # Lump each body's inertials in the frame of its chain link.
    parts: dict[int, list[tuple[str, _Inertial, _Frame]]] = {k: [] for k in range(len(chain) + 1)}
    for link, k in body_of.items():
        inertial = links[link]
        if inertial is not None:
            _check_link(_link_of(inertial, link), source)
            parts[k].append((link, inertial, frame_of[link]))

    robot_joints = []
    for k, joint in enumerate(chain, start=1):
        frame = frame_of[joint.parent].then(joint.xyz, joint.rpy)
        if frame_of[joint.parent].exact:
            origin = Origin(xyz=joint.xyz, rpy=joint.rpy, axis=joint.axis)
        else:
            origin = Origin(
                xyz=tuple(float(x) for x in frame.translation),
                rpy=matrix_rpy(frame.rotation),
                axis=joint.axis,
            )
        robot_joints.append(
            Joint(
                name=joint.name,
                type=MOVING[joint.type],
                placement=origin,
                link=_body_link(joint, parts[k], reader),
            )
        )

    description = f"From URDF {path.name}: chain {base!r} -> {tip!r}"
    if on_base:
        description += f"; fixed to the base (not modelled): {', '.join(on_base)}"
    if merged:
        description += f"; fixed links merged: {', '.join(merged)}"
    if left_out:
        description += f"; left out below the tip: joints {', '.join(left_out)}"
    return Robot(
        name=robot_name,
        joints=robot_joints,
        gravity=DEFAULT_GRAVITY,
        description=description,
        source=source,
    )


def _body_link(joint: _Joint, parts, reader) -> Link:
    name = joint.child
    if not parts:
        raise reader.fail(
            f"link {name!r}",
            f"moved by joint {joint.name!r} but has no <inertial> (nor has any link fixed to it): "
            "symne will not assume a massless link; give it an <inertial> (mass 0 if you mean it)",
        )
    if len(parts) == 1:
        link, inertial, frame = parts[0]
        if frame.exact:  # the chain link itself: keep the file's numbers as written
            return _link_of(inertial, name)
        rotation = frame.rotation @ rpy_matrix(inertial.rpy)
        return Link(
            name=name,
            mass=inertial.mass,
            com=tuple(float(x) for x in frame.rotation @ np.asarray(inertial.xyz) + frame.translation),
            inertia=inertial.inertia,
            inertia_rpy=matrix_rpy(rotation),
        )
    bodies = []
    for _, inertial, frame in parts:
        own = Body(
            mass=inertial.mass,
            com=np.asarray(inertial.xyz, dtype=float),
            inertia=rpy_matrix(inertial.rpy) @ inertial.inertia.matrix() @ rpy_matrix(inertial.rpy).T,
        )
        bodies.append(own.moved(frame.rotation, frame.translation))
    total = lump(bodies)
    return Link(
        name=name,
        mass=total.mass,
        com=tuple(float(x) for x in total.com),
        inertia=Inertia.from_matrix(total.inertia),
    )
