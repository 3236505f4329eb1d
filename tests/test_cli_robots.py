"""``symne robots`` and ``symne info``: output, JSON, exit codes and one-line errors."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

import symne
from symne.cli import main

ROOT = Path(__file__).resolve().parent.parent
ARM_URDF = Path(__file__).parent / "data" / "arm_fixed_offsets.urdf"


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_robots_lists_every_builtin(capsys):
    code, out, err = run(capsys, "robots")
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert lines[0].split() == ["name", "dof", "joints", "mass", "description"]
    rows = {line.split()[0]: line.split() for line in lines[1:5]}
    assert rows["lwr3"][1:3] == ["7", "RRRRRRR"]
    assert rows["puma560"][1:3] == ["6", "RRRRRR"]
    assert rows["stanford"][1:3] == ["6", "RRPRRR"]
    assert rows["planar2r"][1:3] == ["2", "RR"]
    assert "DLR LWR-III of De Luca & Ferrajoli (ICRA 2009), Table I" in out


def test_robots_json(capsys):
    code, out, _ = run(capsys, "robots", "--json")
    assert code == 0
    listed = json.loads(out)
    assert [r["name"] for r in listed] == symne.robots.available()
    for entry in listed:
        robot = symne.load_robot(entry["name"])
        assert entry["dof"] == robot.dof and entry["joint_types"] == robot.joint_types
        assert entry["fingerprint"] == robot.fingerprint()
        assert entry["total_mass"] == robot.total_mass


def test_info_builtin_shows_the_dh_table_and_masses(capsys):
    code, out, err = run(capsys, "info", "lwr3")
    assert code == 0 and err == ""
    robot = symne.load_robot("lwr3")
    assert out.startswith("lwr3: 7 joints (RRRRRRR), total mass 17.5 kg\n")
    assert f"fingerprint: {robot.fingerprint()}" in out
    assert "gravity:     [0, 0, -9.81] m/s^2" in out
    assert "Joints (standard DH;" in out
    table = out.split("Joints (standard DH;", 1)[1].splitlines()
    assert table[2].split() == ["1", "a1", "revolute", "pi/2", "0", "0.2", "0"]
    assert table[6].split() == ["5", "a5", "revolute", "-pi/2", "0", "0.4", "0"]
    assert table[8].split() == ["7", "a7", "revolute", "0", "0.078", "0", "0"]
    assert "  7  link7  0.3   [-0.039, 0, 0]" in out


def test_info_urdf_shows_origins_and_rotor_column(capsys):
    code, out, _ = run(capsys, "info", str(ARM_URDF))
    assert code == 0
    assert out.startswith("arm_fixed_offsets: 5 joints (RRPRR), total mass 10.65 kg\n")
    assert "Joints (origin:" in out
    assert "[1.2, 0.1, -0.3]" in out and "[pi/2, 0, 0.3]" in out  # rpy, shown in multiples of pi
    assert "rotor" in out


def test_info_json_with_tip(capsys):
    code, out, _ = run(capsys, "info", str(ARM_URDF), "--tip", "link4", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["dof"] == 4 and data["joint_types"] == "RRPR"
    assert "left out below the tip: joints j5" in data["description"]
    assert [j["name"] for j in data["joints"]] == ["j1", "j2", "j3", "j4"]
    assert data["joints"][0]["placement"]["kind"] == "Origin"
    assert data["fingerprint"] == symne.load_robot(ARM_URDF, tip="link4").fingerprint()


def test_info_json_puma_has_reflected_inertia(capsys):
    code, out, _ = run(capsys, "info", "puma560", "--json")
    data = json.loads(out)
    assert code == 0 and data["gravity"] == [0.0, 0.0, -9.81]
    assert data["joints"][0]["reflected_inertia"] == pytest.approx(62.6111**2 * 200e-6)


@pytest.mark.parametrize(
    "argv, message",
    [
        (["info", "kuka"], "Error: unknown robot 'kuka': expected a built-in robot (lwr3, planar2r"),
        (["info", "missing.toml"], "Error: missing.toml: no such file"),
        (["info", "arm.sdf"], "Error: arm.sdf: unknown robot file extension '.sdf': expected .toml or .urdf"),
        (
            ["info", "bad/"],
            "Error: bad/: expected a robot file ending in .toml or .urdf, or a built-in robot name",
        ),
        (["info", "lwr3", "--tip", "link4"], "Error: lwr3: tip and base apply to URDF files only"),
        (["info", str(ARM_URDF), "--tip", "hand"], f"Error: {ARM_URDF}: tip: unknown link 'hand'"),
    ],
)
def test_info_errors_are_one_line_with_exit_code_2(capsys, argv, message):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert err.startswith(message), err
    assert err.count("\n") == 1


def test_info_bad_file_names_file_joint_and_field(capsys, tmp_path):
    path = tmp_path / "bad.toml"
    text = (symne.robots.path("planar2r")).read_text().replace("mass = 1.0", "mass = -1.0")
    path.write_text(text)
    code, _, err = run(capsys, "info", str(path))
    assert code == 2
    assert err == f"Error: {path}: joint 2 ('j2'): link.mass: expected >= 0, got -1.0\n"


def test_console_entry_point_prints_no_traceback(tmp_path):
    path = tmp_path / "broken.urdf"
    path.write_text("<robot name='x'><link name='a'></robot>")
    result = subprocess.run(
        [sys.executable, str(ROOT / "cli.py"), "info", str(path)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert result.returncode == 2
    assert result.stdout == ""
    assert result.stderr == f"Error: {path}: malformed XML at line 1, column 34: mismatched tag\n"


def test_info_base_option(capsys):
    code, out, _ = run(capsys, "info", str(ARM_URDF), "--base", "mount_plate", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["dof"] == 5
    assert "chain 'mount_plate' -> 'link5'" in data["description"]
    assert data["joints"][0]["placement"]["xyz"] == [0.0, 0.0, 0.15]  # j1's own origin, nothing composed


def test_info_mixed_placements(capsys, tmp_path):
    text = symne.robots.path("planar2r").read_text()
    text = text.replace(
        "dh = { alpha = 0.0, a = 0.5, d = 0.0, theta = 0.0 }",
        'origin = { xyz = [1.0, 0.0, 0.0], rpy = [0.0, 0.0, "pi/4"] }\naxis = [0, 0, 1]',
    )
    path = tmp_path / "mixed.toml"
    path.write_text(text)
    code, out, _ = run(capsys, "info", str(path))
    assert code == 0
    rows = out.split("Joints (origin:", 1)[1].splitlines()
    assert rows[2].split()[:4] == ["1", "j1", "revolute", "dh:"]
    assert "alpha=0 a=1 d=0 theta=0" in rows[2]
    assert rows[3].split() == [
        "2",
        "j2",
        "revolute",
        "origin",
        "[1,",
        "0,",
        "0]",
        "[0,",
        "0,",
        "pi/4]",
        "[0,",
        "0,",
        "1]",
    ]
