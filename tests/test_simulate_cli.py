"""``symne simulate``: reports, JSON, plots, and one-line errors for a user's mistakes."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

from symne.cli import main

SHORT = ["--duration", "0.2", "--at", "0.08", "--fault-duration", "0.08", "--backend", "library"]


def _run(capsys, *args):
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_collision_report_in_json(capsys):
    code, out, err = _run(capsys, "simulate", "lwr3", "--link", "4", "--json", *SHORT)
    assert code == 0, err
    s = json.loads(out)
    assert s["scenario"] == "collision" and s["fault"]["link"] == 4
    assert s["detected"] is True
    assert 0.0 < s["detection_delay"] < 0.02
    assert s["flagged_joints"] and max(s["flagged_joints"]) <= 4
    assert s["joints_beyond_link"] == [5, 6, 7]
    assert s["false_alarms"] == []
    assert s["peak_residual_fault_free"] < 1e-4
    assert s["backend"] == "library"
    assert s["peak_tracking_error"] > s["peak_tracking_error_before_fault"]


def test_text_report_names_the_detection_and_the_quiet_joints(capsys):
    code, out, _ = _run(capsys, "simulate", "lwr3", "--link", "3", *SHORT)
    assert code == 0
    assert "collision on link 3" in out
    assert "ms after onset" in out
    assert "joints beyond link 3 (cannot feel it): 4, 5, 6, 7, quiet: 4, 5, 6, 7" in out
    assert "false alarms: none" in out


def test_actuator_fault_and_no_fault(capsys):
    code, out, _ = _run(
        capsys, "simulate", "lwr3", "--scenario", "actuator", "--joint", "2", "--json", *SHORT
    )
    assert code == 0
    s = json.loads(out)
    assert s["fault"]["kind"] == "actuator" and s["flagged_joints"] == [2]
    code, out, _ = _run(capsys, "simulate", "planar2r", "--scenario", "none", "--duration", "0.5", "--json")
    assert code == 0
    s = json.loads(out)
    assert s["fault"] is None and s["false_alarms"] == [] and "detected" not in s
    assert s["peak_residual_fault_free"] < 1e-4


def test_plot_is_written_as_a_png(capsys, tmp_path):
    pytest.importorskip("matplotlib")
    target = tmp_path / "run.png"
    code, out, _ = _run(capsys, "simulate", "lwr3", "--link", "5", "--plot", str(target), *SHORT)
    assert code == 0
    assert target.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert f"plot: {target}" in out
    assert [p.name for p in tmp_path.iterdir()] == ["run.png"]  # no temporary file left behind


def test_missing_matplotlib_gets_one_line_saying_how_to_install(capsys, tmp_path, monkeypatch):
    import symne.control.plots as plots

    def missing():
        raise ImportError("no matplotlib")

    monkeypatch.setattr(plots, "require_matplotlib", missing)
    code, out, err = _run(capsys, "simulate", "lwr3", "--plot", str(tmp_path / "x.png"), *SHORT)
    assert code == 2
    # The install command names this interpreter: a clone has no 'symne[plot]' on an index.
    assert err.strip() == f"Error: --plot needs matplotlib: {sys.executable} -m pip install matplotlib"
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--link", "9"], "link: expected a link number from 1 to 7, got 9"),
        (["--scenario", "actuator", "--joint", "0"], "joint: expected a joint number from 1 to 7, got 0"),
        (["--kp", "1,2"], "kp: expected a positive number or 7 positive numbers"),
        (["--threshold", "abc"], "--threshold: expected a number or comma-separated numbers"),
        (["--force", "1,2"], "--force: expected 3 comma-separated numbers"),
        (["--at", "5"], "at: expected a fault time inside (0, 2.0) s"),
        (["--dt", "0"], "dt: expected a positive number"),
        (["--plot", "/no/such/folder/x.png"], "folder /no/such/folder does not exist"),
        (["--plot", "out.jpg"], "expected a .png file name"),
    ],
)
def test_user_mistakes_are_one_line_errors(capsys, args, message):
    code, out, err = _run(capsys, "simulate", "lwr3", *args)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("Error:") and message in lines[0], err
    assert "Traceback" not in err


def test_backend_c_needs_no_generated_code(capsys):
    # --backend c is symne.compile's C, in any folder: no `symne codegen planar2r` needed first.
    code, out, err = _run(capsys, "simulate", "planar2r", "--backend", "c", "--duration", "0.1")
    assert code == 0, err
    assert "dynamics: compiled C (symne.compile)" in out


def test_unknown_robot_is_one_line(capsys):
    code, _, err = _run(capsys, "simulate", "no-such-robot")
    assert code == 2
    assert err.strip().startswith("Error:") and "no-such-robot" in err and len(err.strip().splitlines()) == 1


def test_cli_numbers_match_the_library(capsys):
    """The command line is a thin layer: its JSON equals run_scenario's summary."""
    import symne
    from symne.control.scenarios import Scenario, run_scenario

    code, out, _ = _run(capsys, "simulate", "lwr3", "--link", "6", "--json", *SHORT)
    assert code == 0
    s = json.loads(out)
    lib = run_scenario(
        symne.load_robot("lwr3"),
        Scenario(kind="collision", link=6, duration=0.2, at=0.08, fault_duration=0.08),
        backend=None,
    ).summary
    assert s["detection_time"] == lib["detection_time"]
    np.testing.assert_array_equal(s["peak_residual_per_joint"], lib["peak_residual_per_joint"])


def test_prismatic_joints_are_reported_in_mm_and_newtons(capsys):
    # stanford's joint 3 slides: its error is in mm and its residual and threshold in N, the others in
    # mrad and N m (issue 13, item 10).
    code, out, _ = _run(capsys, "simulate", "stanford", *SHORT)
    assert code == 0
    assert "thresholds 1 N m (revolute), 1 N (prismatic)" in out
    assert "peak tracking error, revolute joints: " in out and " mrad, before the fault " in out
    assert "peak tracking error, prismatic joint: " in out and " mm, before the fault " in out
    assert "mrad or mm" not in out
    residual = next(line for line in out.splitlines() if "peak residual while fault-free" in line)
    assert residual.endswith(" N (prismatic)") and " N m (revolute), " in residual
    code, out, _ = _run(capsys, "simulate", "stanford", "--scenario", "actuator", "--joint", "3", *SHORT)
    assert code == 0 and "fault: joint 3 loses its force" in out
    code, out, _ = _run(capsys, "simulate", "lwr3", *SHORT)
    assert "peak tracking error " in out and " mrad, before the fault " in out and "(revolute)" not in out


def test_the_per_joint_summary_fields_match_the_maxima(capsys):
    code, out, _ = _run(capsys, "simulate", "stanford", "--json", *SHORT)
    s = json.loads(out)
    assert code == 0 and s["joint_types"] == "RRPRRR"
    assert max(s["final_tracking_error_per_joint"]) == s["final_tracking_error"]
    assert max(s["peak_tracking_error_before_fault_per_joint"]) == s["peak_tracking_error_before_fault"]
    assert max(s["peak_residual_fault_free_per_joint"]) == s["peak_residual_fault_free"]


def test_every_option_of_every_command_has_help_text():
    import click

    from symne.cli import cli

    missing = [
        f"{name} --{p.name}"
        for name, command in cli.commands.items()
        for p in command.params
        if isinstance(p, click.Option) and not p.help
    ]
    assert "simulate" in cli.commands and missing == []
