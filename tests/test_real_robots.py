"""Real robot descriptions end to end: example-robot-data's URDF arms against Pinocchio's own parser."""

from __future__ import annotations

import math

import numpy as np
import pytest

import symne
from symne.interop.example_robots import ARMS, arm_path, robots_dir

pin = pytest.importorskip("pinocchio")
from symne.interop.pinocchio import dynamics_errors, reduced_urdf_model  # noqa: E402

needs_corpus = pytest.mark.skipif(robots_dir() is None, reason="example-robot-data is not installed")
TOL = 1e-12


@needs_corpus
def test_the_corpus_has_at_least_ten_arms_including_branched_and_mounted_ones():
    assert len(ARMS) >= 10
    assert all(arm_path(a).is_file() for a in ARMS)
    robots = {a.name: symne.load_robot(arm_path(a), **a.options()) for a in ARMS}
    merged = [n for n, r in robots.items() if "merged through locked joints" in r.description]
    ignored = [n for n, r in robots.items() if "ignored (moving, on the fixed base)" in r.description]
    assert {"panda", "tiago", "talos_left", "icub_right"} <= set(merged)
    assert {"baxter_right", "icub_right", "b1_z1", "anymal_kinova"} <= set(ignored)


@needs_corpus
@pytest.mark.parametrize("arm", ARMS, ids=[a.name for a in ARMS])
def test_each_arm_matches_pinocchios_reduced_model(arm):
    path = arm_path(arm)
    robot = symne.load_robot(path, **arm.options())
    model = reduced_urdf_model(path, robot, arm.lock)
    errors = dynamics_errors(robot, model, samples=4, seed=7)
    assert max(errors.values()) < TOL, errors


@needs_corpus
def test_locking_fingers_open_matches_pinocchio_at_that_configuration():
    arm = next(a for a in ARMS if a.name == "panda")
    lock = {"panda_finger_joint1": 0.03, "panda_finger_joint2": 0.01}
    robot = symne.load_robot(arm_path(arm), tip=arm.tip, lock=lock)
    closed = symne.load_robot(arm_path(arm), tip=arm.tip)
    assert robot.fingerprint() != closed.fingerprint()
    errors = dynamics_errors(robot, reduced_urdf_model(arm_path(arm), robot, lock), samples=3)
    assert max(errors.values()) < TOL, errors


# --- composed rotations near gimbal lock ------------------------------------------------------

_LINK = '<link name="{0}"><inertial><origin xyz="0.01 0.02 0.1" rpy="{1}"/><mass value="1.3"/>' + (
    '<inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.03" iyz="0.0015" izz="0.025"/></inertial></link>'
)


def _gimbal_urdf(eps: float) -> str:
    """Rotations that compose to pitch pi/2 - eps: fixed joints into moving joints' origins, into inertials.

    ``rpy(r, p, y) = rpy(0, p/2, y) rpy(r, p/2, 0)``: each half is harmless, the product is near gimbal lock.
    """
    half = repr((math.pi / 2 - eps) / 2)
    parts = [
        '<link name="base"/>',
        f'<joint name="mount" type="fixed"><parent link="base"/><child link="plate"/>'
        f'<origin xyz="0.1 0 0.2" rpy="0 {half} -0.2"/></joint>',
        '<link name="plate"/>',
    ]
    parent = "plate"
    for k in range(1, 4):
        parts += [
            f'<joint name="j{k}" type="revolute"><parent link="{parent}"/><child link="l{k}"/>'
            f'<origin xyz="0 0.05 0.3" rpy="0.3 {half} 0"/><axis xyz="0 0 1"/>'
            '<limit lower="-3" upper="3" effort="1" velocity="1"/></joint>',
            # l2 has no inertial of its own: s2's, composed, is its only one.
            _LINK.format(f"l{k}", f"0.2 {half} 0.1") if k != 2 else '<link name="l2"/>',
            f'<joint name="f{k}" type="fixed"><parent link="l{k}"/><child link="s{k}"/>'
            f'<origin xyz="0.02 0 0.1" rpy="0 {half} 1.1"/></joint>',
            _LINK.format(f"s{k}", f"-0.5 {half} 0"),
            f'<joint name="g{k}" type="fixed"><parent link="s{k}"/><child link="t{k}"/>'
            f'<origin xyz="0 0 0.05" rpy="0 0 0"/></joint>',
            f'<link name="t{k}"/>',
        ]
        parent = f"t{k}"
    return '<?xml version="1.0"?>\n<robot name="gimbal">\n' + "\n".join(parts) + "\n</robot>\n"


@pytest.mark.parametrize("eps", [1e-12, 1e-9, 1e-6, 1e-3])
def test_composed_rotations_near_pitch_pi_2_keep_full_precision(tmp_path, eps):
    path = tmp_path / "gimbal.urdf"
    path.write_text(_gimbal_urdf(eps))
    robot = symne.load_robot(path)
    assert all(j.placement.rotation is not None for j in robot.joints)
    assert robot.joints[1].link.inertia_rotation is not None
    model = reduced_urdf_model(path, robot)
    errors = dynamics_errors(robot, model, samples=4, seed=3)
    assert max(errors.values()) < TOL, errors


def test_unchanged_robots_keep_their_fingerprints():
    # Nothing composed: the placement carries no matrix, the dictionary is as it was.
    from pathlib import Path

    robot = symne.load_robot(Path(__file__).parent / "data" / "arm_fixed_offsets.urdf")
    assert robot.joints[3].link.inertia_rotation is None
    assert "rotation" not in robot.to_dict()["joints"][3]["placement"]


# --- gravity and tilted bases -------------------------------------------------------------------


def test_a_tilted_mount_turns_gravity_into_the_base_frame(tmp_path):
    text = _gimbal_urdf(0.3).replace('<link name="base"/>', '<link name="world"/><link name="base"/>', 1)
    text = text.replace(
        '<joint name="mount"',
        '<joint name="tilt" type="fixed"><parent link="world"/><child link="base"/>'
        '<origin xyz="0 0 1" rpy="0.4 -0.6 0.2"/></joint>\n<joint name="mount"',
        1,
    )
    path = tmp_path / "tilted.urdf"
    path.write_text(text)
    for gravity in (None, (0.5, -1.0, -9.0)):
        tilted = symne.load_robot(path, base="base", gravity=gravity)
        from_world = symne.load_robot(path, gravity=gravity)
        assert not np.allclose(tilted.gravity, (0, 0, -9.81))
        model = reduced_urdf_model(path, tilted)
        if gravity is not None:
            model.gravity = pin.Motion(np.array(gravity), np.zeros(3))
        for robot in (tilted, from_world):
            errors = dynamics_errors(robot, model, samples=3)
            assert max(errors.values()) < TOL, errors


def test_gravity_option_for_toml_robots_is_in_the_base_frame():
    robot = symne.load_robot("lwr3", gravity=(0.0, 9.81, 0.0))
    assert robot.gravity == (0.0, 9.81, 0.0)
    with pytest.raises(symne.RobotModelError, match="gravity: expected 3 finite numbers"):
        symne.load_robot("lwr3", gravity=(0.0, 1.0))


# --- relaxed refusals ------------------------------------------------------------------------------


def test_an_inertia_zero_up_to_rounding_loads_and_a_wrong_one_still_fails(tmp_path):
    def robot(tensor):
        return (
            '<?xml version="1.0"?><robot name="r"><link name="base"/>'
            '<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>'
            '<axis xyz="0 0 1"/></joint>'
            f'<link name="l1"><inertial><mass value="1"/><inertia {tensor}/></inertial></link></robot>'
        )

    ok = tmp_path / "ok.urdf"
    ok.write_text(robot('ixx="0" ixy="0" ixz="1.36e-20" iyy="0" iyz="0" izz="0"'))  # iCub's
    assert symne.load_robot(ok).dof == 1
    bad = tmp_path / "bad.urdf"
    bad.write_text(robot('ixx="1e-6" ixy="0" ixz="5e-6" iyy="1e-6" iyz="0" izz="1e-6"'))
    with pytest.raises(symne.RobotModelError, match="positive semi-definite"):
        symne.load_robot(bad)


# --- verify --robot: the general theorem plus the robot's own numbers -------------------------------


def test_verify_auto_on_a_robot_proves_the_theorem_and_refutes_exactly():
    from symne.verify import verify_variants

    report = verify_variants(robot=symne.load_robot("lwr3"))
    assert report.engine == "auto" and report.passing == ["0001", "1110", "christoffel"]
    assert {r.proof for r in report.variants if r.skew_consistent} == {"theorem"}
    assert {r.proof for r in report.variants if not r.skew_consistent} == {"robot (exact witness)"}
    assert report.strategy["theorem"]["joints"] == "RRRRRRR" and not report.strategy["contradictions"]
    # Degenerate geometry: the planar arm passes more variants, on its own numbers only.
    planar = verify_variants(robot=symne.load_robot("planar2r"))
    assert len(planar.passing) == 17 and planar.strategy["theorem"]["passing"] == [
        "0001",
        "1110",
        "christoffel",
    ]
    assert planar.result("0100").proof == "robot (random points)"


def test_memory_guard_stops_a_growing_computation_with_a_clear_message():
    from symne.memory import MemoryGuard, MemoryLimitError, resident_bytes

    start = resident_bytes()
    assert start > 0
    import time

    # Grow to 300 MiB, 100 past the bound, then wait: on a loaded machine the watcher thread may
    # be scheduled late, and the test is of whether it stops us, not of how soon.
    with pytest.raises(MemoryLimitError, match="past the memory bound"):
        with MemoryGuard("growing", limit=start + 200 * 2**20, interval=0.01):
            hoard = []
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline:
                if len(hoard) < 150:
                    hoard.append(np.ones(2**18))  # 2 MiB each
                time.sleep(0.005)
    del hoard


@needs_corpus
@pytest.mark.parametrize("name", ["panda", "tiago"])
def test_cli_commands_take_the_robot_options(name, tmp_path, capsys):
    from symne.cli import main

    arm = next(a for a in ARMS if a.name == name)
    options = [str(arm_path(arm))]
    for flag, value in (("--tip", arm.tip), ("--base", arm.base)):
        if value:
            options += [flag, value]
    assert (
        main(
            ["info", *options, "--lock", "arm_1_joint=0.1" if name == "tiago" else "panda_finger_joint1=0.02"]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "Reduced to the chain:" in out and "locked at" in out
    assert main(["verify", "--robot", *options, "--json", "--no-progress"]) == 0
    import json

    data = json.loads(capsys.readouterr().out)
    assert data["passing"] == ["0001", "1110", "christoffel"] and data["engine"] == "auto"
    assert main(["info", *options, "--gravity", "0,0"]) == 2
    assert "--gravity 0,0: expected three numbers" in capsys.readouterr().err
    assert main(["info", *options, "--lock", "nonsense"]) == 2
    assert "--lock nonsense: expected JOINT=VALUE" in capsys.readouterr().err


@pytest.mark.slow
@needs_corpus
@pytest.mark.parametrize("arm", ARMS, ids=[a.name for a in ARMS])
def test_each_arm_verifies_with_the_bounded_strategy(arm):
    from symne.verify import verify_variants

    report = verify_variants(robot=symne.load_robot(arm_path(arm), **arm.options()))
    assert report.passing == ["0001", "1110", "christoffel"] and report.consistent
    assert not report.strategy["contradictions"]
    assert {r.proof for r in report.variants} == {"theorem", "robot (exact witness)"}


@pytest.mark.slow
@needs_corpus
@pytest.mark.parametrize("name", ["ur5", "so101", "b1_z1"])
def test_codegen_from_the_cli_imports_and_matches_the_library(name, tmp_path):
    from symne.cli import main
    from symne.codegen.package import import_package

    arm = next(a for a in ARMS if a.name == name)
    argv = ["codegen", str(arm_path(arm)), "--target", "numpy", "--out", str(tmp_path / name), "-q"]
    if arm.tip:
        argv += ["--tip", arm.tip]
    assert main(argv) == 0
    robot = symne.load_robot(arm_path(arm), **arm.options())
    generated = import_package(tmp_path / name, f"corpus_{name}").numpy_backend
    rng = np.random.default_rng(4)
    q, qd = rng.uniform(-1, 1, (2, robot.dof))
    np.testing.assert_allclose(generated.mass_matrix(q), symne.mass_matrix(robot, q), atol=1e-12)
    np.testing.assert_allclose(
        generated.coriolis_transpose_qd(q, qd), symne.coriolis_transpose_qd(robot, q, qd), atol=1e-12
    )


@pytest.mark.parametrize("command", ["info", "verify", "codegen", "simulate", "bench"])
def test_every_robot_command_takes_the_shared_robot_options(command, capsys):
    from symne.cli import main

    assert main([command, "--help"]) == 0
    text = capsys.readouterr().out
    for option in ("--base LINK", "--tip LINK", "--gravity GX,GY,GZ", "--lock JOINT=VALUE"):
        assert option in text, (command, option)


def test_simulate_and_bench_pass_the_options_to_the_loader(capsys):
    from symne.cli import main

    # A TOML robot refuses a tip with the loader's own line: the options reach load_robot.
    for argv in (["simulate", "lwr3", "--tip", "a3"], ["bench", "lwr3", "--tip", "a3"]):
        assert main(argv) == 2
        assert "lwr3: tip applies to URDF and MJCF files only" in capsys.readouterr().err


def test_the_cli_stops_past_its_memory_bound_with_one_line():
    import os
    import subprocess
    import sys

    if not os.path.exists("/proc/self/statm"):
        pytest.skip("the memory guard reads /proc")
    env = dict(os.environ, SYMNE_MAX_MEMORY="0.03")  # below the interpreter's own start-up size
    done = subprocess.run(
        # --dof 12 takes long enough (seconds) that a watcher scheduled late on a loaded machine
        # still stops it; the bound lies below the interpreter's own size, so it stops at once.
        [sys.executable, "-m", "symne", "verify", "--dof", "12", "--no-progress"],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert done.returncode == 3, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "past the memory bound of 0.03 GiB" in lines[0]
