"""Robot files: every validation rule gives its one-line error; round trips are exact."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from conftest import random_robot, rel_err

import symne
from symne import RobotModelError
from symne.loaders import dump_robot, load_robot, loads_robot
from symne.model import DH, Origin

DATA = Path(__file__).parent / "data"

# A small valid robot file; each error case below edits one line of it.
ARM = """\
[robot]
name = "arm"
description = "two joints"

[[joint]]
name = "j1"
type = "revolute"
dh = { alpha = "pi/2", a = 0.1, d = 0.3, theta = 0.0 }
rotor_inertia = 1e-4
gear_ratio = 100.0
[joint.link]
name = "l1"
mass = 2.0
com = [0.0, -0.05, 0.0]
inertia = { ixx = 0.02, iyy = 0.01, izz = 0.02 }

[[joint]]
name = "j2"
type = "revolute"
dh = { alpha = 0.0, a = 0.4, d = 0.0, theta = 0.0 }
[joint.link]
name = "l2"
mass = 1.5
com = [-0.2, 0.0, 0.0]
inertia = { ixx = 0.001, iyy = 0.02, izz = 0.02, ixy = 0.0001 }
"""


def _edit(old: str, new: str, text: str = ARM) -> str:
    assert text.count(old) == 1, old
    return text.replace(old, new)


def _error(text: str, source: str = "arm.toml") -> str:
    with pytest.raises(RobotModelError) as err:
        loads_robot(text, source)
    message = str(err.value)
    assert "\n" not in message, message
    assert message.startswith(f"{source}: "), message
    return message


def test_the_template_is_valid():
    robot = loads_robot(ARM, "arm.toml")
    assert robot.dof == 2 and robot.source == "arm.toml"
    assert robot.joints[0].placement == DH(alpha=math.pi / 2, a=0.1, d=0.3, theta=0.0)
    assert robot.joints[0].reflected_inertia == pytest.approx(1.0)
    assert robot.joints[1].link.inertia.ixy == 0.0001
    assert robot.gravity == (0.0, 0.0, -9.81)


MASS2 = "mass = 1.5"
INERTIA2 = "inertia = { ixx = 0.001, iyy = 0.02, izz = 0.02, ixy = 0.0001 }"
TYPE2 = 'name = "j2"\ntype = "revolute"'
DH2 = "dh = { alpha = 0.0, a = 0.4, d = 0.0, theta = 0.0 }"

ERROR_CASES = {
    # values: the model's checks, located like the loader's: joint, then link.field
    "nan mass": (
        MASS2,
        "mass = nan",
        "arm.toml: joint 2 ('j2'): link.mass: expected a finite number, got nan",
    ),
    "negative mass": (MASS2, "mass = -1", "arm.toml: joint 2 ('j2'): link.mass: expected >= 0, got -1.0"),
    "infinite com": (
        "com = [-0.2, 0.0, 0.0]",
        "com = [inf, 0.0, 0.0]",
        "joint 2 ('j2'): link.com: expected finite",
    ),
    "inertia not PSD": (
        INERTIA2,
        "inertia = { ixx = 0.02, iyy = 0.02, izz = 0.02, ixy = 0.03 }",
        "joint 2 ('j2'): link.inertia: expected a positive semi-definite tensor, principal moments are -0.01",
    ),
    "triangle inequality": (
        INERTIA2,
        "inertia = { ixx = 0.01, iyy = 0.01, izz = 0.03 }",
        "joint 2 ('j2'): link.inertia: principal moments 0.01, 0.01, 0.03 break the triangle inequality",
    ),
    "unknown joint type": (
        TYPE2,
        'name = "j2"\ntype = "revolut"',
        "arm.toml: joint 2 ('j2'): type: expected one of revolute, prismatic, helical, got 'revolut'",
    ),
    "negative rotor inertia": (
        "rotor_inertia = 1e-4",
        "rotor_inertia = -1e-4",
        "joint 1 ('j1'): rotor_inertia: expected >= 0",
    ),
    "zero gear ratio": (
        "gear_ratio = 100.0",
        "gear_ratio = 0",
        "joint 1 ('j1'): gear_ratio: expected a non-zero",
    ),
    "duplicate joint name": (
        'name = "j2"',
        'name = "j1"',
        "arm.toml: joint 2 ('j1'): name: duplicate joint name",
    ),
    "nan in dh": (DH2, "dh = { alpha = nan, a = 0.4, d = 0.0, theta = 0.0 }", "dh.alpha: expected a finite"),
    "infinite gravity": (
        'description = "two joints"',
        'description = "two joints"\ngravity = [0.0, 0.0, -inf]',
        "arm.toml: robot: gravity: expected finite numbers",
    ),
    # shape of the file: checked by the loader, naming file, joint (index and name) and field
    "missing mass": (MASS2 + "\n", "", "arm.toml: joint 2 ('j2'): link.mass: missing (required)"),
    "missing link": (
        '[joint.link]\nname = "l2"\nmass = 1.5\ncom = [-0.2, 0.0, 0.0]\n' + INERTIA2 + "\n",
        "",
        "arm.toml: joint 2 ('j2'): link: missing (required: a [joint.link] table)",
    ),
    "missing type": (
        'type = "revolute"\ndh = { alpha = 0.0',
        "dh = { alpha = 0.0",
        "joint 2 ('j2'): type: missing",
    ),
    "missing joint name": ('name = "j2"\n', "", "arm.toml: joint 2: name: missing (required)"),
    "missing dh field": (
        DH2,
        "dh = { alpha = 0.0, a = 0.4, d = 0.0 }",
        "joint 2 ('j2'): dh.theta: missing (required)",
    ),
    "missing inertia moment": (
        INERTIA2,
        "inertia = { ixx = 0.001, iyy = 0.02 }",
        "link.inertia.izz: missing",
    ),
    "unknown key, with a suggestion": (
        MASS2,
        "masss = 1.5",
        "arm.toml: joint 2 ('j2'): link.masss: unknown key (did you mean 'mass'? expected one of: name, mass",
    ),
    "unknown joint key": (
        "gear_ratio = 100.0",
        "gear_ration = 100.0",
        "joint 1 ('j1'): gear_ration: unknown key",
    ),
    "unknown dh key": (
        DH2,
        "dh = { alpha = 0.0, a = 0.4, d = 0.0, theta = 0.0, offset = 1 }",
        "dh.offset: unknown",
    ),
    "unknown inertia key": (
        INERTIA2,
        "inertia = { ixx = 0.001, iyy = 0.02, izz = 0.02, iyx = 0.0 }",
        "iyx: unknown",
    ),
    "unknown robot key": (
        'name = "arm"',
        'name = "arm"\nversion = 2',
        "arm.toml: robot.version: unknown key",
    ),
    "unknown top-level table": (
        "[robot]",
        "[robots]",
        "arm.toml: robots: unknown key (did you mean 'robot'?",
    ),
    "two placements": (
        DH2,
        DH2 + "\norigin = { xyz = [0.0, 0.0, 0.0] }",
        "arm.toml: joint 2 ('j2'): expected exactly one placement (dh, mdh or origin), got dh and origin",
    ),
    "no placement": (
        DH2 + "\n",
        "",
        "joint 2 ('j2'): expected exactly one placement (dh, mdh or origin), got none",
    ),
    "axis with dh": (DH2, DH2 + "\naxis = [0, 0, 1]", "joint 2 ('j2'): axis: only allowed with origin"),
    "origin without axis": (
        DH2,
        "origin = { xyz = [0.4, 0.0, 0.0] }",
        "joint 2 ('j2'): axis: missing (required",
    ),
    "zero axis": (
        DH2,
        "origin = { xyz = [0.4, 0.0, 0.0] }\naxis = [0, 0, 0]",
        "joint 2 ('j2'): axis: expected a non-zero vector",
    ),
    "mass as a string": (MASS2, 'mass = "1.5"', "joint 2 ('j2'): link.mass: expected a number, got '1.5'"),
    "mass as a bool": (MASS2, "mass = true", "joint 2 ('j2'): link.mass: expected a number, got True"),
    "short com": (
        "com = [-0.2, 0.0, 0.0]",
        "com = [-0.2, 0.0]",
        "link.com: expected a list of 3 numbers, got [-0.2",
    ),
    "com entry mistyped": (
        "com = [-0.2, 0.0, 0.0]",
        'com = [-0.2, "x", 0.0]',
        "link.com[1]: expected a number",
    ),
    "bad angle string": (
        DH2,
        'dh = { alpha = "pi/x", a = 0.4, d = 0.0, theta = 0.0 }',
        "dh.alpha: expected an angle",
    ),
    "angle string for a length": (
        DH2,
        'dh = { alpha = 0.0, a = "pi", d = 0.0, theta = 0.0 }',
        "dh.a: expected a number",
    ),
    "divide by zero": (
        DH2,
        'dh = { alpha = "pi/0", a = 0.4, d = 0.0, theta = 0.0 }',
        "dh.alpha: division by zero",
    ),
    "link is not a table": (
        '[joint.link]\nname = "l2"\nmass = 1.5\ncom = [-0.2, 0.0, 0.0]\n' + INERTIA2 + "\n",
        "link = 3\n",
        "joint 2 ('j2'): link: expected a table with keys name, mass, com, inertia, inertia_rpy, "
        "inertia_rotation, got 3",
    ),
    "bad gravity": (
        'description = "two joints"',
        "gravity = [0, -9.81]",
        "arm.toml: robot.gravity: expected a list of 3",
    ),
    "empty robot name": ('name = "arm"', 'name = ""', "arm.toml: robot.name: expected a non-empty string"),
    "description not a string": (
        'description = "two joints"',
        "description = 3",
        "robot.description: expected a string",
    ),
}


@pytest.mark.parametrize("case", sorted(ERROR_CASES))
def test_each_mistake_gets_its_one_line_error(case):
    old, new, expected = ERROR_CASES[case]
    message = _error(_edit(old, new))
    assert expected in message, message


def test_toml_syntax_error_names_file_and_line():
    message = _error(_edit("mass = 1.5", "mass = = 1.5"))
    assert message.startswith("arm.toml: invalid TOML: ")
    line = ARM.splitlines().index("mass = 1.5") + 1
    assert message.endswith(f"(at line {line}, column 8)")


def test_missing_robot_table():
    message = _error(ARM.split("[[joint]]", 1)[1].join(["[[joint]]", ""]))
    assert message == "arm.toml: robot: missing (required)"


def test_single_joint_table_instead_of_an_array():
    message = _error('[robot]\nname = "x"\n[joint]\nname = "j"\n')
    assert "expected [[joint]] entries (an array of tables), got a single [joint] table" in message


def test_no_joints():
    assert (
        _error('[robot]\nname = "x"\n') == "arm.toml: joint: missing: expected [[joint]] entries, base to tip"
    )


@pytest.mark.parametrize(
    "text, value",
    [
        ('"pi"', math.pi),
        ('"pi/2"', math.pi / 2),
        ('"-pi/2"', -math.pi / 2),
        ('" - 3 * pi / 4 "', -3 * math.pi / 4),
        ('"0.5*pi"', 0.5 * math.pi),
        ('"+2*pi/3"', 2 * math.pi / 3),
        ("1.25", 1.25),
        ("-1", -1.0),
    ],
)
def test_angles_are_radians_or_multiples_of_pi(text, value):
    robot = loads_robot(_edit(DH2, f"dh = {{ alpha = {text}, a = 0.4, d = 0.0, theta = {text} }}"))
    placement = robot.joints[1].placement
    assert placement.alpha == value and placement.theta == value


def test_origin_placement_and_rotated_inertial_frame():
    text = _edit(DH2, 'origin = { xyz = [0.4, 0.0, 0.1], rpy = ["pi/2", 0, 0.3] }\naxis = [0, 1, 0]')
    text = _edit(INERTIA2, INERTIA2 + '\ninertia_rpy = [0.1, "-pi/4", 0]', text)
    robot = loads_robot(text)
    assert robot.joints[1].placement == Origin(
        xyz=(0.4, 0.0, 0.1), rpy=(math.pi / 2, 0.0, 0.3), axis=(0.0, 1.0, 0.0)
    )
    assert robot.joints[1].link.inertia_rpy == (0.1, -math.pi / 4, 0.0)


def test_origin_defaults_to_the_identity_and_mdh_is_modified():
    text = _edit(DH2, "origin = {}\naxis = [1, 0, 0]")
    assert loads_robot(text).joints[1].placement == Origin(
        xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0), axis=(1.0, 0.0, 0.0)
    )
    text = _edit(DH2, DH2.replace("dh =", "mdh ="))
    assert loads_robot(text).joints[1].placement.modified is True


def test_integers_load_as_floats_so_fingerprints_do_not_depend_on_spelling():
    a = loads_robot(_edit(MASS2, "mass = 2"))
    b = loads_robot(_edit(MASS2, "mass = 2.0"))
    assert type(a.joints[1].link.mass) is float
    assert a.fingerprint() == b.fingerprint()


def test_link_name_defaults_to_its_index():
    robot = loads_robot(_edit('name = "l2"\n', ""))
    assert robot.joints[1].link.name == "link2"


# --- load_robot: names, paths, extensions ----------------------------------------------


def test_load_robot_by_name_and_by_path(tmp_path):
    path = tmp_path / "arm.toml"
    path.write_text(ARM)
    for arg in (path, str(path)):
        robot = load_robot(arg)
        assert robot.name == "arm" and robot.source == str(path)
    assert symne.load_robot("lwr3").dof == 7
    assert load_robot(robot) is robot  # a Robot passes through


def test_file_errors_name_the_file(tmp_path):
    path = tmp_path / "arm.toml"
    path.write_text(_edit(MASS2, "mass = -2"))
    with pytest.raises(
        RobotModelError, match=rf"^{path}: joint 2 \('j2'\): link.mass: expected >= 0, got -2.0$"
    ):
        load_robot(path)


@pytest.mark.parametrize(
    "make, expected",
    [
        (lambda d: d / "nope.toml", "{d}/nope.toml: no such file"),
        (lambda d: d / "nope.urdf", "{d}/nope.urdf: no such file"),
        (
            lambda d: d / "arm.xacro",
            "{d}/arm.xacro: unknown robot file extension '.xacro': expected .toml, .urdf or .xml",
        ),
        (
            lambda d: d / "sub" / "arm",
            "{d}/sub/arm: expected a robot file ending in .toml, .urdf or .xml, or a built-in robot name",
        ),
        (
            lambda d: d / "dir.toml",
            "{d}/dir.toml: is a directory, expected a robot file (.toml, .urdf or .xml)",
        ),
        (lambda d: d, "{d}: is a directory, expected a robot file (.toml, .urdf or .xml)"),
        (lambda d: f"{d}/", "{d}/: is a directory, expected a robot file (.toml, .urdf or .xml)"),
    ],
)
def test_bad_paths(tmp_path, make, expected):
    (tmp_path / "dir.toml").mkdir()
    with pytest.raises(RobotModelError) as err:
        load_robot(make(tmp_path))
    assert str(err.value) == expected.format(d=tmp_path)


def test_unknown_name_lists_the_builtins():
    with pytest.raises(RobotModelError) as err:
        load_robot("kuka")
    assert str(err.value).startswith(
        "unknown robot 'kuka': expected a built-in robot (lwr3, planar2r, puma560"
    )


def test_not_a_name_or_path():
    with pytest.raises(
        RobotModelError, match="expected a built-in robot name or a path to a robot file, got int"
    ):
        load_robot(3)


def test_tip_and_base_are_for_urdf_only(tmp_path):
    path = tmp_path / "arm.toml"
    path.write_text(ARM)
    with pytest.raises(RobotModelError, match="tip applies to URDF and MJCF files only"):
        load_robot(path, tip="l2")
    with pytest.raises(RobotModelError, match="base and lock apply to URDF and MJCF files only"):
        load_robot("lwr3", base="link0", lock={"j1": 0.0})


def test_unreadable_bytes(tmp_path):
    path = tmp_path / "bin.toml"
    path.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(RobotModelError, match=rf"^{path}: not UTF-8 text$"):
        load_robot(path)


# --- the writer: exact round trips ------------------------------------------------------


@pytest.mark.parametrize("name", ["lwr3", "puma560", "stanford", "planar2r"])
def test_builtin_round_trip_keeps_the_fingerprint(name):
    robot = symne.load_robot(name)
    again = loads_robot(dump_robot(robot), "dumped.toml")
    assert again.fingerprint() == robot.fingerprint()
    assert again.to_dict() == robot.to_dict()
    assert (again.name, again.description) == (robot.name, robot.description)


@pytest.mark.parametrize("seed", range(6))
def test_random_robot_round_trip_is_bit_exact(seed):
    robot = random_robot(np.random.default_rng(seed), dof=5)
    again = loads_robot(dump_robot(robot))
    assert again.to_dict() == robot.to_dict()
    assert again.fingerprint() == robot.fingerprint()
    q = np.random.default_rng(seed + 100).uniform(-1, 1, 5)
    assert np.array_equal(symne.mass_matrix(again, q), symne.mass_matrix(robot, q))


def test_writer_escapes_strings_and_keeps_awkward_floats():
    robot = loads_robot(ARM)
    import dataclasses

    odd = dataclasses.replace(
        robot,
        name='arm "2"',
        description='line one\nline two\ttab \\ back "quote" \x01 \x7f é',
        gravity=(5e-324, -0.0, -9.81e16),
    )
    again = loads_robot(dump_robot(odd))
    assert again.name == odd.name and again.description == odd.description
    assert again.gravity == odd.gravity and math.copysign(1.0, again.gravity[1]) == -1.0


# --- URDF -----------------------------------------------------------------------------

ARM_URDF = DATA / "arm_fixed_offsets.urdf"


def _inertial(
    mass="1.0", xyz="0 0 0.1", rpy="0 0 0", tensor='ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"'
):
    return f'<inertial><origin xyz="{xyz}" rpy="{rpy}"/><mass value="{mass}"/><inertia {tensor}/></inertial>'


def _link(name, inertial=True, **options):
    return f'<link name="{name}">{_inertial(**options) if inertial else ""}</link>'


def _joint(name, kind, parent, child, xyz="0 0 0.2", rpy="0 0 0", axis="0 0 1", extra=""):
    axis_element = f'<axis xyz="{axis}"/>' if axis is not None else ""
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{xyz}" rpy="{rpy}"/>{axis_element}{extra}</joint>'
    )


def _urdf(*parts, name="toy"):
    return f'<?xml version="1.0"?>\n<robot name="{name}">\n' + "\n".join(parts) + "\n</robot>\n"


# base -> j1 (revolute) -> l1 -> j2 (revolute) -> l2
TOY = [
    _link("base", inertial=False),
    _joint("j1", "revolute", "base", "l1"),
    _link("l1"),
    _joint("j2", "revolute", "l1", "l2", axis="0 1 0"),
    _link("l2"),
]


def _write(tmp_path, text, name="toy.urdf"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _urdf_error(tmp_path, text, **options):
    path = _write(tmp_path, text)
    with pytest.raises(RobotModelError) as err:
        load_robot(path, **options)
    message = str(err.value)
    assert "\n" not in message, message
    assert message.startswith(f"{path}: "), message
    return message[len(f"{path}: ") :]


def test_urdf_toy_chain(tmp_path):
    robot = load_robot(_write(tmp_path, _urdf(*TOY)))
    assert robot.name == "toy" and robot.dof == 2 and robot.joint_types == "RR"
    assert [j.name for j in robot.joints] == ["j1", "j2"]
    assert robot.joints[1].placement == Origin(xyz=(0.0, 0.0, 0.2), rpy=(0.0, 0.0, 0.0), axis=(0.0, 1.0, 0.0))
    assert robot.joints[1].link.com == (0.0, 0.0, 0.1)
    assert robot.gravity == (0.0, 0.0, -9.81)


def test_urdf_defaults_continuous_and_prismatic(tmp_path):
    text = _urdf(
        _link("base", inertial=False),
        _joint("j1", "continuous", "base", "l1", axis=None),
        _link("l1"),
        _joint("j2", "prismatic", "l1", "l2", extra='<limit lower="0" upper="1" effort="1" velocity="1"/>'),
        _link("l2"),
    )
    robot = load_robot(_write(tmp_path, text))
    assert robot.joint_types == "RP"
    assert robot.joints[0].placement.axis == (1.0, 0.0, 0.0)  # URDF's default axis


URDF_ERRORS = {
    "floating joint": (
        lambda: _urdf(*TOY[:1], _joint("j1", "floating", "base", "l1"), *TOY[2:]),
        {},
        "joint 'j1': type 'floating': a floating joint (symne models fixed-base chains",
    ),
    "planar joint": (
        lambda: _urdf(*TOY[:3], _joint("j2", "planar", "l1", "l2"), TOY[4]),
        {},
        "joint 'j2': type 'planar': a planar joint",
    ),
    "unknown joint type": (
        lambda: _urdf(*TOY[:3], _joint("j2", "ball", "l1", "l2"), TOY[4]),
        {},
        "joint 'j2': type: expected one of revolute, continuous, prismatic, fixed, floating, planar, "
        "got 'ball'",
    ),
    "branched without tip": (
        lambda: _urdf(*TOY, _joint("j3", "revolute", "l1", "side"), _link("side")),
        {},
        "the tree branches into several chains, ending at links 'l2', 'side'; symne models one serial chain: "
        "choose its end with tip=<link>",
    ),
    "floating side branch on a chain link": (
        lambda: _urdf(*TOY, _joint("j3", "floating", "l1", "side"), _link("side")),
        {"tip": "l2"},
        "joint 'j3': type 'floating': a floating joint",
    ),
    "lock an unknown joint": (lambda: _urdf(*TOY), {"lock": {"j9": 0.1}}, "lock: unknown joint 'j9'"),
    "empty robot": (lambda: _urdf(), {}, "has no links or joints"),
    "moving link without inertial": (
        lambda: _urdf(*TOY[:4], _link("l2", inertial=False)),
        {},
        "link 'l2': moved by joint 'j2' but has no <inertial> (nor has any link fixed to it): "
        "symne will not assume a massless link",
    ),
    "mimic joint": (
        lambda: _urdf(*TOY[:3], _joint("j2", "revolute", "l1", "l2", extra='<mimic joint="j1"/>'), TOY[4]),
        {},
        "joint 'j2': mimics joint 'j1': mimic joints are not supported",
    ),
    "malformed xml": (
        lambda: _urdf(*TOY).replace("</joint>", "</joint", 1),
        {},
        "malformed XML at line 5, column 1: not well-formed (invalid token)",
    ),
    "short origin": (
        lambda: _urdf(*TOY[:1], _joint("j1", "revolute", "base", "l1", xyz="0 0"), *TOY[2:]),
        {},
        "joint 'j1': origin xyz: expected 3 numbers, got '0 0'",
    ),
    "nan in axis": (
        lambda: _urdf(*TOY[:3], _joint("j2", "revolute", "l1", "l2", axis="0 nan 1"), TOY[4]),
        {},
        "joint 'j2': axis xyz: expected finite numbers, got '0 nan 1'",
    ),
    "zero axis": (
        lambda: _urdf(*TOY[:3], _joint("j2", "revolute", "l1", "l2", axis="0 0 0"), TOY[4]),
        {},
        "joint 2 ('j2'): axis: expected a non-zero vector",
    ),
    "negative mass": (
        lambda: _urdf(*TOY[:4], _link("l2", mass="-2")),
        {},
        "link 'l2': inertial: mass: expected >= 0, got -2.0",
    ),
    "mass not a number": (
        lambda: _urdf(*TOY[:4], _link("l2", mass="heavy")),
        {},
        "link 'l2': inertial: mass: expected 1 number, got 'heavy'",
    ),
    "missing mass": (
        lambda: _urdf(
            *TOY[:4],
            '<link name="l2"><inertial>'
            '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>',
        ),
        {},
        "link 'l2': inertial: mass: missing <mass value=...>",
    ),
    "missing inertia moment": (
        lambda: _urdf(*TOY[:4], _link("l2", tensor='ixx="1" ixy="0" ixz="0" iyy="1" iyz="0"')),
        {},
        "link 'l2': inertial: inertia izz: missing",
    ),
    "inertia not PSD": (
        lambda: _urdf(
            *TOY[:4],
            _link("l2", tensor='ixx="1" ixy="2" ixz="0" iyy="1" iyz="0" izz="1"'),
        ),
        {},
        "link 'l2': inertia: expected a positive semi-definite tensor",
    ),
    "triangle inequality": (
        lambda: _urdf(
            *TOY[:4],
            _link("l2", tensor='ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="3"'),
        ),
        {},
        "link 'l2': inertia: principal moments 1, 1, 3 break the triangle inequality",
    ),
    "bad inertia on a merged fixed link": (
        lambda: _urdf(
            *TOY,
            _joint("cam_joint", "fixed", "l2", "cam"),
            _link("cam", tensor='ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="3"'),
        ),
        {},
        "link 'cam': inertia: principal moments 1, 1, 3 break the triangle inequality",
    ),
    "unknown link": (
        lambda: _urdf(*TOY[:3], _joint("j2", "revolute", "l1", "nowhere"), TOY[4]),
        {},
        "joint 'j2': unknown link 'nowhere'",
    ),
    "two parents": (
        lambda: _urdf(*TOY, _joint("j3", "fixed", "base", "l2")),
        {},
        "link 'l2': is the child of two joints ('j2' and 'j3'); a URDF must be a tree",
    ),
    "several roots": (
        lambda: _urdf(*TOY, _link("stray")),
        {},
        "several root links ('base', 'stray'); a URDF is one tree (or pass base=<link>)",
    ),
    "loop": (
        lambda: _urdf(*TOY, _joint("j3", "fixed", "l2", "base")),
        {},
        "no root link: the joints form a loop",
    ),
    "defined twice": (lambda: _urdf(*TOY, _link("l1")), {}, "link 'l1': defined twice"),
    "unknown tip": (lambda: _urdf(*TOY), {"tip": "hand"}, "tip: unknown link 'hand'"),
    "unknown base": (lambda: _urdf(*TOY), {"base": "world"}, "base: unknown link 'world'"),
    "tip above base": (
        lambda: _urdf(*TOY),
        {"tip": "base", "base": "l1"},
        "tip: link 'base' is not below base link 'l1'",
    ),
    "no moving joints": (
        lambda: _urdf(_link("base", inertial=False), _joint("f", "fixed", "base", "l1"), _link("l1")),
        {},
        "no moving joints below base link 'base'",
    ),
    "no moving joints to the tip": (
        lambda: _urdf(*TOY),
        {"tip": "base"},
        "no moving joints between base link 'base'",
    ),
    "not a robot": (
        lambda: '<?xml version="1.0"?>\n<sdf version="1.6"></sdf>\n',
        {},
        "root element is <sdf>, expected <robot>",
    ),
    "joint without parent": (
        lambda: _urdf(*TOY[:1], '<joint name="j1" type="revolute"><child link="l1"/></joint>', *TOY[2:]),
        {},
        "joint 'j1': parent: missing <parent link=...>",
    ),
}


@pytest.mark.parametrize("case", sorted(URDF_ERRORS))
def test_each_urdf_mistake_gets_its_one_line_error(tmp_path, case):
    build, options, expected = URDF_ERRORS[case]
    message = _urdf_error(tmp_path, build(), **options)
    assert message.startswith(expected) or expected in message, message


def test_side_branch_on_fixed_joints_merges_and_moving_link_may_get_mass_from_a_fixed_child(tmp_path):
    text = _urdf(
        *TOY[:4],
        _link("l2", inertial=False),  # no inertial of its own ...
        _joint("weight_joint", "fixed", "l2", "weight", xyz="0.1 0 0"),
        _link("weight"),  # ... but a fixed child with mass: not a silent zero
        _joint("frame_joint", "fixed", "l1", "frame"),
        _link("frame", inertial=False),  # massless side branch
    )
    robot = load_robot(_write(tmp_path, text))
    assert robot.dof == 2
    assert robot.joints[1].link.mass == 1.0
    assert robot.joints[1].link.com == pytest.approx((0.1, 0.0, 0.1))
    assert robot.description.endswith("fixed links merged: frame, weight")


def test_tip_merges_moving_joints_below_it_at_their_lock_positions_and_says_so(tmp_path):
    fingers = [
        _joint("finger_a", "prismatic", "l2", "fa", axis="1 0 0"),
        _link("fa"),
        _joint("finger_b", "prismatic", "l2", "fb", axis="-1 0 0", extra='<mimic joint="finger_a"/>'),
        _link("fb"),
        _joint("flange", "fixed", "l2", "flange_link", xyz="0 0 0.05"),
        _link("flange_link"),
    ]
    path = _write(tmp_path, _urdf(*TOY, *fingers))
    with pytest.raises(RobotModelError, match="ending at links 'fa', 'fb'"):
        load_robot(path)
    robot = load_robot(path, tip="l2")
    assert robot.dof == 2
    assert "merged through locked joints: finger_a at 0, finger_b at 0" in robot.description
    assert "link 'fa' merged into 'l2': joint 'finger_a' locked at 0" in robot.notes
    # Fixed flange and both fingers join l2.
    assert robot.joints[1].link.mass == 4.0
    # Locked at 0.03, finger a moves its centre of mass 0.03 along x.
    opened = load_robot(path, tip="l2", lock={"finger_a": 0.03})
    assert opened.joints[1].link.com[0] == pytest.approx(0.03 / 4, abs=1e-15)
    # Locking both fingers makes the chain unique: no tip needed.
    assert load_robot(path, lock={"finger_a": 0.0, "finger_b": 0.0}).fingerprint() == robot.fingerprint()


def test_moving_side_branch_of_a_chain_link_is_merged_and_one_on_the_base_is_ignored(tmp_path):
    text = _urdf(
        *TOY,
        _joint("j3", "prismatic", "l1", "side", xyz="0.1 0 0"),
        _link("side"),
        _joint("head", "revolute", "base", "head_link"),
        _link("head_link", tensor='ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="3"'),  # not validated
        _joint("plate_joint", "fixed", "base", "plate"),
        _link("plate", tensor='ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="3"'),  # fixed to the world
    )
    robot = load_robot(_write(tmp_path, text), tip="l2")
    assert robot.dof == 2 and robot.joints[0].link.mass == 2.0
    assert "ignored (moving, on the fixed base): joints head" in robot.description


def test_base_skips_a_floating_joint_above_it(tmp_path):
    text = _urdf(_link("world", inertial=False), _joint("free", "floating", "world", "base"), *TOY)
    path = _write(tmp_path, text)
    with pytest.raises(RobotModelError, match="joint 'free': type 'floating'"):
        load_robot(path)
    assert (
        load_robot(path, base="base").fingerprint()
        == load_robot(_write(tmp_path, _urdf(*TOY), "t.urdf")).fingerprint()
    )


def test_fixed_joints_before_the_first_moving_joint_compose_into_its_origin(tmp_path):
    mount = [
        _link("base", inertial=True),  # fixed-base mass: ignored
        _joint("mount", "fixed", "base", "plate", xyz="0.1 0.2 0.3", rpy="0.3 0 0"),
        _link("plate"),
        _joint("j1", "revolute", "plate", "l1", xyz="0 0 0.1", rpy="0 0 0.5"),
    ]
    robot = load_robot(_write(tmp_path, _urdf(*mount, *TOY[2:])))
    from symne.transforms import rpy_matrix

    placement = robot.joints[0].placement
    expected_r = rpy_matrix((0.3, 0, 0)) @ rpy_matrix((0, 0, 0.5))
    expected_p = np.array([0.1, 0.2, 0.3]) + rpy_matrix((0.3, 0, 0)) @ np.array([0, 0, 0.1])
    assert np.allclose(rpy_matrix(placement.rpy), expected_r, atol=1e-15)
    assert np.allclose(placement.xyz, expected_p, atol=1e-15)
    assert robot.total_mass == 2.0  # l1 and l2 only


def test_arm_with_fixed_offsets_structure():
    robot = load_robot(ARM_URDF)
    assert robot.name == "arm_fixed_offsets"
    assert [j.name for j in robot.joints] == ["j1", "j2", "j3", "j4", "j5"]
    assert robot.joint_types == "RRPRR"
    masses = [j.link.mass for j in robot.joints]
    assert masses == pytest.approx([3.2, 2.5 + 0.4, 1.8 + 0.25, 1.2, 0.8 + 0.5], rel=1e-15)
    # A chain link without fixed children keeps the file's numbers verbatim.
    link4 = robot.joints[3].link
    assert link4.com == (0.0, 0.07, 0.03) and link4.inertia_rpy == (0.0, 0.0, 0.6)
    assert link4.inertia.ixy == 0.001939
    assert robot.joints[4].placement.axis == (1.0, 0.0, 0.0)
    assert robot.description == (
        "From URDF arm_fixed_offsets.urdf: chain 'base_link' -> 'link5'; fixed to the base (not modelled): "
        "mount_plate; fixed links merged: sensor_frame, elbow_spacer, camera_link, tool, tool_tip"
    )


def test_arm_with_fixed_offsets_matches_pinocchio():
    pin = pytest.importorskip("pinocchio")
    robot = load_robot(ARM_URDF)
    model = pin.buildModelFromUrdf(str(ARM_URDF))
    data = model.createData()
    assert [model.names[i] for i in range(1, model.njoints)] == [j.name for j in robot.joints]
    assert model.nv == robot.dof

    def pin_q(q):
        # Pinocchio stores a continuous joint as (cos q, sin q).
        out = []
        for joint, qi in zip(model.joints[1:], q, strict=True):
            out += [math.cos(qi), math.sin(qi)] if joint.nq == 2 else [qi]
        return np.array(out)

    rng = np.random.default_rng(20240613)
    for _ in range(10):
        q = rng.uniform(-math.pi, math.pi, 5)
        q[2] = rng.uniform(-0.2, 0.3)  # the prismatic joint
        qd, qdd = rng.uniform(-2, 2, (2, 5))
        qp = pin_q(q)
        m_pin = pin.crba(model, data, qp)
        m_pin = np.triu(m_pin) + np.triu(m_pin, 1).T
        assert rel_err(symne.mass_matrix(robot, q), m_pin) < 1e-10
        assert rel_err(symne.rnea(robot, q, qd, qdd), pin.rnea(model, data, qp, qd, qdd)) < 1e-10
        assert (
            rel_err(symne.gravity_torques(robot, q), pin.computeGeneralizedGravity(model, data, qp)) < 1e-10
        )


def test_urdf_round_trips_through_toml():
    robot = load_robot(ARM_URDF)
    again = loads_robot(dump_robot(robot))
    assert again.fingerprint() == robot.fingerprint()


# --- lumping rigid bodies -----------------------------------------------------------------


def test_lump_two_point_masses():
    from symne.loaders.rigid_bodies import Body, lump

    total = lump(
        [
            Body(1.0, np.array([1.0, 0, 0]), np.zeros((3, 3))),
            Body(3.0, np.array([-1.0, 0, 0]), np.zeros((3, 3))),
        ]
    )
    assert total.mass == 4.0
    assert np.allclose(total.com, [-0.5, 0, 0])
    # m1 d1^2 + m2 d2^2 about y and z: 1 * 1.5^2 + 3 * 0.5^2 = 3
    assert np.allclose(total.inertia, np.diag([0.0, 3.0, 3.0]), atol=1e-15)


def test_lump_matches_a_direct_sum_of_point_masses():
    # A cloud of point masses split into two groups: lumping the groups equals the cloud's inertia.
    from symne.loaders.rigid_bodies import Body, lump
    from symne.transforms import rpy_matrix

    rng = np.random.default_rng(1)
    points, masses = rng.normal(size=(12, 3)), rng.uniform(0.1, 1.0, 12)

    def body_of(idx):
        m = masses[idx].sum()
        c = (masses[idx, None] * points[idx]).sum(0) / m
        d = points[idx] - c
        inertia = sum(
            mi * (di @ di * np.eye(3) - np.outer(di, di)) for mi, di in zip(masses[idx], d, strict=True)
        )
        return Body(m, c, inertia)

    whole = body_of(np.arange(12))
    # express group B in a rotated, shifted frame and move it back, as the URDF loader does
    r, t = rpy_matrix((0.3, -0.7, 1.1)), np.array([0.2, -0.1, 0.5])
    b = body_of(np.arange(6, 12))
    b_local = Body(b.mass, r.T @ (b.com - t), r.T @ b.inertia @ r)
    total = lump([body_of(np.arange(6)), b_local.moved(r, t)])
    assert total.mass == pytest.approx(whole.mass)
    assert np.allclose(total.com, whole.com, atol=1e-14)
    assert np.allclose(total.inertia, whole.inertia, atol=1e-13)


def test_the_documented_example_loads():
    doc = (Path(__file__).parent.parent / "docs" / "robot-format.md").read_text()
    example = doc.split("```toml\n", 1)[1].split("```", 1)[0]
    robot = loads_robot(example, "robot-format.md")
    assert robot.name == "arm" and robot.dof == 1
    assert robot.joints[0].placement.alpha == math.pi / 2
    assert robot.joints[0].reflected_inertia == pytest.approx(2.0)


def test_the_readme_error_examples_are_what_the_loader_says():
    # One style for located errors (issue 13, item 10): the loader's shape errors and the model's value
    # errors both say "joint 2 ('j2'): link.<field>", as the README shows.
    from pathlib import Path

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    shown = [line for line in readme.splitlines() if line.startswith("Error: arm.toml: ")]
    typo = _error(_edit(MASS2, "masss = 1.5"))
    triangle = _error(_edit(INERTIA2, "inertia = { ixx = 0.01, iyy = 0.01, izz = 0.03 }"))
    assert len(shown) == 2
    for line, message in zip(shown, (typo, triangle), strict=True):
        assert f"Error: {message}".startswith(line.removesuffix(" (...)").removesuffix("...)"))
