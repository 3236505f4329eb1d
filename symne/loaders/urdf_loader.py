"""URDF files: the kinematic and inertial subset that makes a serial chain.

Read with the standard library's ElementTree: symne needs links, joints,
origins, axes and inertials, and wants its own exact error messages, not a
mesh-loading stack.

What the loader does
--------------------
* ``revolute`` and ``continuous`` joints become revolute joints (limits are
  irrelevant to dynamics), ``prismatic`` stays prismatic, ``fixed`` joints
  are merged; the chain, merging of locked bodies, ignored branches and
  gravity follow :mod:`symne.loaders.tree`.
* Errors, one line each: ``floating`` and ``planar`` joints on the chain,
  ``mimic`` joints on the chain, a moving link without ``<inertial>`` (no
  silent zero mass), several chain ends without ``tip``, bad numbers, broken
  trees, malformed XML (with file and line).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

from ..joints import KINDS
from ..model import DEFAULT_GRAVITY, Inertia, Robot, RobotModelError
from ..transforms import rpy_matrix
from .tree import Inertial, Tree, TreeJoint, serial_chain

__all__ = ["load_urdf"]

#: URDF's moving joint types and the symne kinds they become (a kind names its URDF types; helical has none).
MOVING = {urdf: kind.name for kind in KINDS.values() for urdf in kind.urdf}
# The message for each kind symne does not model, when it is on the chain.
UNSUPPORTED = {
    "floating": "a floating joint (symne models fixed-base chains; pass base=<link> to start below it)",
    "planar": "a planar joint (symne models one-degree-of-freedom joints)",
}
URDF_TYPES = (*MOVING, "fixed", "floating", "planar")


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

    def inertial(self, link, name: str) -> Inertial | None:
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
        return Inertial(mass=m, com=xyz, inertia=Inertia(**moments), rotation=rpy_matrix(rpy), rpy=rpy)

    def joint(self, element) -> TreeJoint:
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
        return TreeJoint(
            name=name,
            type=MOVING.get(kind, kind),
            parent=ends["parent"],
            child=ends["child"],
            xyz=xyz,
            rotation=rpy_matrix(rpy),
            rpy=rpy,
            axis=axis,
            mimic=None if mimic is None else (mimic.get("joint") or "?"),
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
    links: dict[str, Inertial | None] = {}
    for element in root.findall("link"):
        name = element.get("name")
        if not name:
            raise reader.fail("<link>", "name: missing")
        if name in links:
            raise reader.fail(f"link {name!r}", "defined twice")
        links[name] = reader.inertial(element, name)
    joints: dict[str, TreeJoint] = {}
    for element in root.findall("joint"):
        joint = reader.joint(element)
        if joint.name in joints:
            raise reader.fail(f"joint {joint.name!r}", "defined twice")
        for end in (joint.parent, joint.child):
            if end not in links:
                raise reader.fail(f"joint {joint.name!r}", f"unknown link {end!r}")
        joints[joint.name] = joint
    return root.get("name") or path.stem, links, joints, reader


def load_urdf(path, tip: str | None = None, base: str | None = None, lock=None, gravity=None) -> Robot:
    """A serial robot from a URDF file (see :func:`symne.loaders.tree.serial_chain` for the rules).

    Parameters
    ----------
    path : str or path-like
    tip : str, optional
        The link the chain ends at.  Without it, the moving joints must form
        one branch and the chain ends at its last moving link.
    base : str, optional
        The link taken as the fixed base (default: the tree's root).  Links
        outside its subtree are ignored.
    lock : dict, optional
        Joint name to position for joints off the chain (default 0), or on it
        to make them rigid.
    gravity : 3 numbers, optional
        In the root link's (the world's) frame; default ``(0, 0, -9.81)``.

    Raises
    ------
    RobotModelError
        One line naming the file, the joint or link and the problem.
    """
    path = Path(path)
    source = str(path)
    robot_name, links, joints, _ = _parse(path, source)
    tree = Tree(
        source=source,
        name=robot_name,
        kind="URDF",
        links=links,
        joints=joints,
        gravity=DEFAULT_GRAVITY,
        unsupported=UNSUPPORTED,
        filename=path.name,
    )
    return serial_chain(tree, tip=tip, base=base, lock=lock, gravity=gravity)
