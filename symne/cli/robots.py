"""``symne robots`` (the built-in robots) and ``symne info ROBOT`` (one robot in detail)."""

from __future__ import annotations

import json
import math

import click

from .. import robots as builtin
from ..loaders import load_robot
from ..model import DH, Robot
from ._common import load_cli_robot, robot_options

_PI_FRACTIONS = (1, 2, 3, 4, 6, 8, 12)


def _number(x: float) -> str:
    """Short and exact enough to read; 0 without sign noise."""
    if x == 0:
        return "0"
    return f"{x:.6g}"


def _angle(x: float) -> str:
    """Radians, shown as a multiple of pi when it is one (``pi/2``, ``-3pi/4``)."""
    for n in _PI_FRACTIONS:
        k = x * n / math.pi
        if abs(k) >= 0.5 and abs(k - round(k)) < 1e-12:
            k = round(k)
            sign = "-" if k < 0 else ""
            k = abs(k)
            head = "pi" if k == 1 else f"{k}pi"
            return f"{sign}{head}" if n == 1 else f"{sign}{head}/{n}"
    return _number(x)


def _vector(v, fmt=_number) -> str:
    return "[" + ", ".join(fmt(float(x)) for x in v) + "]"


def _table(headers, rows) -> list[str]:
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(headers)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(headers, widths, strict=True)).rstrip()]
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in rows]
    return ["  " + line for line in lines]


def _headline(text: str, width: int = 100) -> str:
    """The description's first clause, for a one-line listing."""
    text = " ".join(text.split())
    for stop in ("; ", ". "):
        text = text.split(stop, 1)[0]
    return text if len(text) <= width else text[: width - 3].rstrip() + "..."


def _summary(robot: Robot) -> dict:
    return {
        "name": robot.name,
        "dof": robot.dof,
        "joint_types": robot.joint_types,
        "total_mass": robot.total_mass,
        "fingerprint": robot.fingerprint(),
        "description": robot.description,
    }


@click.command()
@click.option("--json", "as_json", is_flag=True, help="Print a JSON list instead of a table.")
def robots(as_json):
    """List the built-in robots: name, joints, total mass and what each one is."""
    loaded = [load_robot(name) for name in builtin.available()]
    if as_json:
        click.echo(json.dumps([_summary(r) for r in loaded], indent=2))
        return
    rows = [
        [r.name, str(r.dof), r.joint_types, f"{r.total_mass:.4g} kg", _headline(r.description)]
        for r in loaded
    ]
    click.echo("\n".join(_table(["name", "dof", "joints", "mass", "description"], rows)))
    click.echo("\nDetails: symne info NAME.  Files: symne/robots/NAME.toml (format: docs/robot-format.md).")


def _placement_section(robot: Robot) -> list[str]:
    joints = robot.joints
    if all(isinstance(j.placement, DH) for j in joints):
        conventions = {j.placement.modified for j in joints}
        title = {frozenset({False}): "standard DH", frozenset({True}): "modified (Craig) DH"}.get(
            frozenset(conventions), "DH (* = modified)"
        )
        rows = [
            [
                str(i),
                j.name + ("*" if j.placement.modified and len(conventions) > 1 else ""),
                _type(j),
                _angle(j.placement.alpha),
                _number(j.placement.a),
                _number(j.placement.d),
                _angle(j.placement.theta),
            ]
            for i, j in enumerate(joints, start=1)
        ]
        heading = f"Joints ({title}; theta and d are the offsets the joint variable adds to):"
        return [heading, *_table(["#", "name", "type", "alpha", "a", "d", "theta"], rows)]
    rows = []
    for i, j in enumerate(joints, start=1):
        p = j.placement
        if isinstance(p, DH):
            kind = "mdh" if p.modified else "dh"
            text = (
                f"{kind}: alpha={_angle(p.alpha)} a={_number(p.a)} d={_number(p.d)} theta={_angle(p.theta)}"
            )
            rows.append([str(i), j.name, _type(j), text, "", "", ""])
        else:
            rows.append(
                [str(i), j.name, _type(j), "origin", _vector(p.xyz), _vector(p.rpy, _angle), _vector(p.axis)]
            )
    heading = "Joints (origin: parent link frame to joint frame, roll-pitch-yaw; axis in the joint frame):"
    return [heading, *_table(["#", "name", "type", "placement", "xyz", "rpy", "axis"], rows)]


def _type(joint) -> str:
    """The joint's kind, with its pitch when it has one: ``helical(h=0.02)``."""
    return joint.type if joint.pitch is None else f"{joint.type}(h={_number(joint.pitch)})"


def _link_section(robot: Robot) -> list[str]:
    rows = []
    for i, j in enumerate(robot.joints, start=1):
        link = j.link
        inertia = link.inertia
        rows.append(
            [
                str(i),
                link.name,
                _number(link.mass),
                _vector(link.com),
                _vector((inertia.ixx, inertia.iyy, inertia.izz)),
                _vector((inertia.ixy, inertia.ixz, inertia.iyz)),
                _vector(link.inertia_rpy, _angle),
                _number(j.reflected_inertia),
            ]
        )
    headers = ["#", "link", "mass", "com", "ixx iyy izz", "ixy ixz iyz", "inertia_rpy", "rotor"]
    heading = "Links (SI units, link frame; inertia about the COM; rotor = gear_ratio^2 * rotor_inertia):"
    return [heading, *_table(headers, rows)]


def _info_dict(robot: Robot) -> dict:
    data = _summary(robot)
    data["source"] = robot.source
    data["gravity"] = list(robot.gravity)
    data["notes"] = list(robot.notes)
    joints = robot.to_dict()["joints"]
    for entry, joint in zip(joints, robot.joints, strict=True):
        entry["reflected_inertia"] = joint.reflected_inertia
    data["joints"] = joints
    return data


@click.command()
@click.argument("robot")
@robot_options
@click.option("--json", "as_json", is_flag=True, help="Print everything as JSON.")
def info(robot, as_json, **robot_choice):
    """Show a robot: joints and placements, link inertial data, total mass, gravity, fingerprint.

    ROBOT is a built-in name (see `symne robots`) or a .toml, .urdf or MJCF .xml file.
    """
    model = load_cli_robot(robot, **robot_choice)
    if as_json:
        click.echo(json.dumps(_info_dict(model), indent=2))
        return
    lines = [
        f"{model.name}: {model.dof} joint{'s' if model.dof != 1 else ''} ({model.joint_types}), "
        f"total mass {model.total_mass:.6g} kg",
    ]
    if model.description:
        lines.append(model.description)
    if model.notes:
        lines += ["Reduced to the chain:", *(f"  {note}" for note in model.notes)]
    lines += [
        f"source:      {model.source}",
        f"gravity:     {_vector(model.gravity)} m/s^2 (base frame)",
        f"fingerprint: {model.fingerprint()}",
        "",
        *_placement_section(model),
        "",
        *_link_section(model),
    ]
    click.echo("\n".join(lines))
