"""Robot files in TOML: strict loading and an exact writer.

The format is documented in ``docs/robot-format.md``.  Loading checks the
*shape* of the file here (known keys only, every required key present, the
right kinds of values) and leaves the *values* (finite, mass >= 0, inertia
positive semi-definite and meeting the triangle inequality, known joint type)
to :func:`symne.model.validate`, which names the file because the robot is
built with ``source=<path>``.  Every mistake is one line that names the file,
the joint (index and name), the field and what was expected, e.g.::

    arm.toml: joint 3 ('a3'): link.inertia.ixy: expected a number, got 'zero'

:func:`dump_robot` writes a robot back as TOML with every float in its exact
shortest ``repr``, so loading the text gives a robot with the same fingerprint.
"""

from __future__ import annotations

import difflib
import math
import re
import tomllib
from pathlib import Path
from typing import Any, NoReturn

from ..joints import KINDS
from ..model import DEFAULT_GRAVITY, DH, Inertia, Joint, Link, Origin, Robot, RobotModelError

__all__ = ["load_toml", "loads_robot", "dump_robot"]

TOP_KEYS = ("robot", "joint")
ROBOT_KEYS = ("name", "description", "gravity")
JOINT_KEYS = ("name", "type", "pitch", "dh", "mdh", "origin", "axis", "rotor_inertia", "gear_ratio", "link")
PLACEMENT_KEYS = ("dh", "mdh", "origin")
DH_KEYS = ("alpha", "a", "d", "theta")
ORIGIN_KEYS = ("xyz", "rpy", "rotation")
LINK_KEYS = ("name", "mass", "com", "inertia", "inertia_rpy", "inertia_rotation")
INERTIA_KEYS = ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")
INERTIA_REQUIRED = ("ixx", "iyy", "izz")

# An angle may be written as a multiple of pi: "pi", "-pi/2", "3*pi/4", "0.5*pi".
_PI_MULTIPLE = re.compile(
    r"^\s*(?P<sign>[+-])?\s*(?:(?P<k>\d+(?:\.\d+)?)\s*\*\s*)?pi\s*(?:/\s*(?P<n>\d+(?:\.\d+)?))?\s*$"
)


class _Where:
    """Where in the file a value sits, for the one-line error message."""

    def __init__(self, source: str, item: str = ""):
        self.source = source
        self.item = item

    def fail(self, field: str, message: str) -> NoReturn:
        raise RobotModelError(": ".join(p for p in (self.source, self.item, field, message) if p))


# --- value readers ----------------------------------------------------------------


def _table(value: Any, where: _Where, field: str, allowed, required=()) -> dict:
    """A TOML table with only ``allowed`` keys and every ``required`` one."""
    if not isinstance(value, dict):
        where.fail(field, f"expected a table with keys {', '.join(allowed)}, got {value!r}")
    prefix = f"{field}." if field else ""
    for key in value:
        if key not in allowed:
            close = difflib.get_close_matches(key, allowed, n=1)
            hint = f"did you mean {close[0]!r}? " if close else ""
            where.fail(f"{prefix}{key}", f"unknown key ({hint}expected one of: {', '.join(allowed)})")
    for key in required:
        if key not in value:
            where.fail(f"{prefix}{key}", "missing (required)")
    return value


def _number(value: Any, where: _Where, field: str) -> float:
    # bool is an int in Python; `mass = true` must not load as 1.0.
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        where.fail(field, f"expected a number, got {value!r}")
    return float(value)


def _angle(value: Any, where: _Where, field: str) -> float:
    """Radians: a number, or a multiple of pi written as a string ("pi/2", "-3*pi/4")."""
    if isinstance(value, str):
        m = _PI_MULTIPLE.match(value)
        if m is None:
            where.fail(field, f'expected an angle in radians or a multiple of pi like "pi/2", got {value!r}')
        k = float(m["k"]) if m["k"] else 1.0
        n = float(m["n"]) if m["n"] else 1.0
        if n == 0.0:
            where.fail(field, f"division by zero in {value!r}")
        angle = k * math.pi / n
        return -angle if m["sign"] == "-" else angle
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        where.fail(field, f'expected an angle in radians or a multiple of pi like "pi/2", got {value!r}')
    return float(value)


def _vector(value: Any, where: _Where, field: str, angles: bool = False) -> tuple[float, float, float]:
    kind = "3 angles" if angles else "3 numbers"
    if not isinstance(value, list) or len(value) != 3:
        where.fail(field, f"expected a list of {kind}, got {value!r}")
    read = _angle if angles else _number
    return tuple(read(v, where, f"{field}[{i}]") for i, v in enumerate(value))


def _matrix(value: Any, where: _Where, field: str):
    """An optional 3x3 rotation matrix, rows as lists (the model checks it is a rotation)."""
    if value is None:
        return None
    if not isinstance(value, list) or len(value) != 3:
        where.fail(field, f"expected 3 rows of 3 numbers, got {value!r}")
    return tuple(_vector(row, where, f"{field}[{i}]") for i, row in enumerate(value))


def _string(value: Any, where: _Where, field: str) -> str:
    if not isinstance(value, str):
        where.fail(field, f"expected a string, got {value!r}")
    return value


# --- the file ---------------------------------------------------------------------


def _placement(entry: dict, where: _Where):
    given = [k for k in PLACEMENT_KEYS if k in entry]
    if len(given) != 1:
        found = f"got {' and '.join(given)}" if given else "got none"
        where.fail("", f"expected exactly one placement (dh, mdh or origin), {found}")
    kind = given[0]
    if kind == "origin":
        table = _table(entry["origin"], where, "origin", ORIGIN_KEYS)
        if "axis" not in entry:
            where.fail("axis", "missing (required with origin: the joint axis in the joint frame)")
        return Origin(
            xyz=_vector(table.get("xyz", [0.0, 0.0, 0.0]), where, "origin.xyz"),
            rpy=_vector(table.get("rpy", [0.0, 0.0, 0.0]), where, "origin.rpy", angles=True),
            axis=_vector(entry["axis"], where, "axis"),
            rotation=_matrix(table.get("rotation"), where, "origin.rotation"),
        )
    if "axis" in entry:
        where.fail("axis", f"only allowed with origin (a {kind} joint moves about or along z)")
    table = _table(entry[kind], where, kind, DH_KEYS, required=DH_KEYS)
    return DH(
        alpha=_angle(table["alpha"], where, f"{kind}.alpha"),
        a=_number(table["a"], where, f"{kind}.a"),
        d=_number(table["d"], where, f"{kind}.d"),
        theta=_angle(table["theta"], where, f"{kind}.theta"),
        modified=kind == "mdh",
    )


def _link(value: Any, where: _Where, index: int) -> Link:
    table = _table(value, where, "link", LINK_KEYS, required=("mass", "com", "inertia"))
    inertia = _table(table["inertia"], where, "link.inertia", INERTIA_KEYS, required=INERTIA_REQUIRED)
    return Link(
        name=_string(table.get("name", f"link{index}"), where, "link.name"),
        mass=_number(table["mass"], where, "link.mass"),
        com=_vector(table["com"], where, "link.com"),
        inertia=Inertia(
            **{k: _number(inertia.get(k, 0.0), where, f"link.inertia.{k}") for k in INERTIA_KEYS}
        ),
        inertia_rpy=_vector(
            table.get("inertia_rpy", [0.0, 0.0, 0.0]), where, "link.inertia_rpy", angles=True
        ),
        inertia_rotation=_matrix(table.get("inertia_rotation"), where, "link.inertia_rotation"),
    )


def _joint(entry: Any, source: str, index: int) -> Joint:
    where = _Where(source, f"joint {index}")
    if not isinstance(entry, dict):
        where.fail("", f"expected a [[joint]] table, got {entry!r}")
    name = entry.get("name")
    if isinstance(name, str) and name:
        where.item = f"joint {index} ({name!r})"
    _table(entry, where, "", JOINT_KEYS)
    if "name" not in entry:
        where.fail("name", "missing (required)")
    if not isinstance(name, str) or not name:
        where.fail("name", f"expected a non-empty string, got {name!r}")
    if "type" not in entry:
        where.fail("type", f"missing (required: {' or '.join(KINDS)})")
    placement = _placement(entry, where)
    if "link" not in entry:
        where.fail("link", "missing (required: a [joint.link] table)")
    return Joint(
        name=name,
        type=entry["type"],
        placement=placement,
        link=_link(entry["link"], where, index),
        rotor_inertia=_number(entry.get("rotor_inertia", 0.0), where, "rotor_inertia"),
        gear_ratio=_number(entry.get("gear_ratio", 1.0), where, "gear_ratio"),
        # Required for a helical joint, refused for the others: the model says which (and names the field).
        pitch=_number(entry["pitch"], where, "pitch") if "pitch" in entry else None,
    )


def _robot_from_data(data: dict, source: str) -> Robot:
    top = _Where(source)
    _table(data, top, "", TOP_KEYS, required=("robot",))
    robot = _table(data["robot"], top, "robot", ROBOT_KEYS, required=("name",))
    name = robot["name"]
    if not isinstance(name, str) or not name:
        top.fail("robot.name", f"expected a non-empty string, got {name!r}")
    description = _string(robot.get("description", ""), top, "robot.description")
    gravity = _vector(robot.get("gravity", list(DEFAULT_GRAVITY)), top, "robot.gravity")
    entries = data.get("joint")
    if entries is None:
        top.fail("joint", "missing: expected [[joint]] entries, base to tip")
    if isinstance(entries, dict):
        top.fail("joint", "expected [[joint]] entries (an array of tables), got a single [joint] table")
    if not isinstance(entries, list) or not entries:
        top.fail("joint", f"expected at least one [[joint]] entry, got {entries!r}")
    joints = [_joint(entry, source, i) for i, entry in enumerate(entries, start=1)]
    return Robot(name=name, joints=joints, gravity=gravity, description=description.strip(), source=source)


def loads_robot(text: str, source: str = "<string>") -> Robot:
    """A robot from TOML text; ``source`` names it in error messages."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise RobotModelError(f"{source}: invalid TOML: {exc}") from None
    return _robot_from_data(data, source)


def load_toml(path) -> Robot:
    """A robot from a TOML file (see ``docs/robot-format.md``).

    Raises
    ------
    RobotModelError
        On any mistake in the file, with a one-line message naming the file,
        the joint, the field and what was expected.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise RobotModelError(f"{path}: not UTF-8 text") from None
    except OSError as exc:
        raise RobotModelError(f"{path}: cannot read: {exc.strerror or exc}") from None
    return loads_robot(text, str(path))


# --- writer -----------------------------------------------------------------------


def _toml_string(text: str) -> str:
    out = ['"']
    for ch in text:
        code = ord(ch)
        if ch == '"':
            out.append('\\"')
        elif ch == "\\":
            out.append("\\\\")
        elif ch == "\n":
            out.append("\\n")
        elif ch == "\t":
            out.append("\\t")
        elif code < 0x20 or code == 0x7F:
            out.append(f"\\u{code:04x}")
        else:
            out.append(ch)
    out.append('"')
    return "".join(out)


def _toml_float(x) -> str:
    # repr is the shortest string that reads back as the same double.
    return repr(float(x))


def _toml_vector(v) -> str:
    return "[" + ", ".join(_toml_float(x) for x in v) + "]"


def _toml_matrix(m) -> str:
    return "[" + ", ".join(_toml_vector(row) for row in m) + "]"


def dump_robot(robot: Robot) -> str:
    """The robot as TOML text that :func:`loads_robot` reads back exactly.

    Every float is written in full (``repr``), so the reloaded robot has the
    same :meth:`~symne.model.Robot.fingerprint`.
    """
    lines = [
        "# Written by symne.loaders.toml_loader.dump_robot; format: docs/robot-format.md",
        "",
        "[robot]",
        f"name = {_toml_string(robot.name)}",
    ]
    if robot.description:
        lines.append(f"description = {_toml_string(robot.description)}")
    lines.append(f"gravity = {_toml_vector(robot.gravity)}")
    for joint in robot.joints:
        lines += ["", "[[joint]]", f"name = {_toml_string(joint.name)}", f"type = {_toml_string(joint.type)}"]
        if joint.pitch is not None:
            lines.append(f"pitch = {_toml_float(joint.pitch)}")
        p = joint.placement
        if isinstance(p, DH):
            fields = ", ".join(f"{k} = {_toml_float(getattr(p, k))}" for k in DH_KEYS)
            lines.append(f"{'mdh' if p.modified else 'dh'} = {{ {fields} }}")
        else:
            rotation = "" if p.rotation is None else f", rotation = {_toml_matrix(p.rotation)}"
            lines.append(f"origin = {{ xyz = {_toml_vector(p.xyz)}, rpy = {_toml_vector(p.rpy)}{rotation} }}")
            lines.append(f"axis = {_toml_vector(p.axis)}")
        lines.append(f"rotor_inertia = {_toml_float(joint.rotor_inertia)}")
        lines.append(f"gear_ratio = {_toml_float(joint.gear_ratio)}")
        link = joint.link
        inertia = ", ".join(f"{k} = {_toml_float(getattr(link.inertia, k))}" for k in INERTIA_KEYS)
        lines += [
            "[joint.link]",
            f"name = {_toml_string(link.name)}",
            f"mass = {_toml_float(link.mass)}",
            f"com = {_toml_vector(link.com)}",
            f"inertia = {{ {inertia} }}",
            f"inertia_rpy = {_toml_vector(link.inertia_rpy)}",
        ]
        if link.inertia_rotation is not None:
            lines.append(f"inertia_rotation = {_toml_matrix(link.inertia_rotation)}")
    return "\n".join(lines) + "\n"
