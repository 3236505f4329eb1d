"""MJCF through MuJoCo's compiler, checked against MuJoCo's own M (mj_fullM) and qfrc_bias (C qd + g)."""

from __future__ import annotations

import numpy as np
import pytest

import symne

mujoco = pytest.importorskip("mujoco")

ARM = """
<mujoco model="toy_mjcf">
  <compiler angle="degree" eulerseq="zyx"/>
  <option gravity="0.3 -0.2 -9.7"/>
  <worldbody>
    <body name="loose" pos="2 0 0"><freejoint/><geom size="0.05" mass="0.1"/></body>
    <body name="mount" pos="0.1 0 0.2" euler="20 -30 40">
      <body name="l1" pos="0 0 0.1" quat="0.9 0.1 -0.3 0.2">
        <joint name="j1" type="hinge" axis="0 0.6 0.8" pos="0.01 0.02 0" armature="0.05" ref="10"/>
        <inertial pos="0.02 0 0.1" mass="1.3" fullinertia="0.02 0.03 0.025 0.001 -0.002 0.0015"/>
        <body name="l2" pos="0.05 0.1 0.3" euler="89.99 45 -10">
          <joint name="j2" type="slide" axis="1 0 0" ref="0.02"/>
          <inertial pos="0 0.03 0.05" quat="0.8 0.2 0.1 -0.4" mass="0.8" diaginertia="0.01 0.012 0.015"/>
          <body name="l3" pos="0 0 0.2">
            <joint name="j3a" type="hinge" axis="1 0 0" pos="0 0 0.05"/>
            <joint name="j3b" type="hinge" axis="0 1 0" pos="0.02 0 0" armature="0.01"/>
            <inertial pos="0.01 0.01 0.1" mass="0.6" diaginertia="0.004 0.005 0.006"/>
            <body name="finger_a" pos="0 0.02 0.2">
              <joint name="fa" type="slide" axis="0 1 0"/>
              <geom type="box" size="0.01 0.01 0.03" mass="0.05"/>
            </body>
            <body name="finger_b" pos="0 -0.02 0.2">
              <joint name="fb" type="slide" axis="0 -1 0"/>
              <geom type="box" size="0.01 0.01 0.03" mass="0.05"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def _mujoco_terms(m, q_full, qd_full):
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:] = q_full, qd_full
    mujoco.mj_forward(m, d)
    full = np.zeros((m.nv, m.nv))
    try:  # MuJoCo >= 3.5 takes (m, d, dst); older ones (m, dst, qM)
        mujoco.mj_fullM(m, d, full)
    except TypeError:
        mujoco.mj_fullM(m, full, d.qM)
    return full, d.qfrc_bias.copy()


def _check(path, robot, lock=None, samples=4):
    m = mujoco.MjModel.from_xml_path(str(path))
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt)]
    rng = np.random.default_rng(11)
    chain = [names.index(j.name) for j in robot.joints]
    qadr = [int(m.jnt_qposadr[j]) for j in chain]
    vadr = [int(m.jnt_dofadr[j]) for j in chain]
    worst = 0.0
    for _ in range(samples):
        q = rng.uniform(-1.5, 1.5, robot.dof)
        qd = rng.uniform(-2, 2, robot.dof)
        q_full, qd_full = m.qpos0.copy(), np.zeros(m.nv)
        for j, value in (lock or {}).items():
            q_full[m.jnt_qposadr[names.index(j)]] = value
        q_full[qadr], qd_full[vadr] = q, qd
        full, bias = _mujoco_terms(m, q_full, qd_full)
        mass = symne.mass_matrix(robot, q)
        rhs = symne.coriolis_vector(robot, q, qd) + symne.gravity_torques(robot, q)
        worst = max(
            worst,
            np.max(np.abs(mass - full[np.ix_(vadr, vadr)])) / max(1.0, np.max(np.abs(full))),
            np.max(np.abs(rhs - bias[vadr])) / max(1.0, np.max(np.abs(bias))),
        )
    return worst


def test_a_small_mjcf_arm_matches_mujoco(tmp_path):
    path = tmp_path / "toy.xml"
    path.write_text(ARM)
    robot = symne.load_robot(path, tip="l3")
    assert [j.name for j in robot.joints] == ["j1", "j2", "j3a", "j3b"] and robot.joint_types == "RPRR"
    assert robot.joints[0].reflected_inertia == pytest.approx(0.05)
    assert robot.gravity == (0.3, -0.2, -9.7)
    assert "ignored (moving, on the fixed base): joints" in robot.description  # the loose free body
    assert _check(path, robot) < 1e-10
    opened = symne.load_robot(path, tip="l3", lock={"fa": 0.01, "fb": 0.015})
    assert _check(path, opened, lock={"fa": 0.01, "fb": 0.015}) < 1e-10
    assert _check(path, robot, lock={"fa": 0.01, "fb": 0.015}) > 1e-6  # the check sees the fingers move


def test_mjcf_refusals_are_one_line(tmp_path):
    ball = ARM.replace('type="slide" axis="1 0 0" ref="0.02"', 'type="ball"')
    path = tmp_path / "ball.xml"
    path.write_text(ball)
    with pytest.raises(symne.RobotModelError, match=r"joint 'j2': type 'ball': a ball joint"):
        symne.load_robot(path, tip="l3")
    coupled = '</worldbody><equality><joint joint1="fa" joint2="fb"/></equality>'
    equality = ARM.replace("</worldbody>", coupled)
    path = tmp_path / "eq.xml"
    path.write_text(equality)
    with pytest.raises(symne.RobotModelError, match="equality constraints are not supported"):
        symne.load_robot(path, tip="l3")
    broken = tmp_path / "broken.xml"
    broken.write_text("<mujoco><worldbody><body></worldbody></mujoco>")
    with pytest.raises(symne.RobotModelError, match="MuJoCo cannot compile it") as err:
        symne.load_robot(broken)
    assert "\n" not in str(err.value)


# Arms of the URDF corpus that MuJoCo converts to MJCF as they are (the others have mimic joints, which
# MuJoCo turns into equality constraints, or inertias its compiler rejects, or meshes it must open).
CONVERTIBLE = ("ur3", "ur5", "ur10", "ur5_gripper", "kinova", "z1", "xarm7", "so100", "so101")


@pytest.mark.parametrize("name", CONVERTIBLE)
def test_urdf_arms_converted_by_mujoco_match_mujoco_and_the_urdf(tmp_path, name):
    import re

    from symne.interop.example_robots import ARMS, arm_path, robots_dir

    if robots_dir() is None:
        pytest.skip("example-robot-data is not installed")
    arm = next(a for a in ARMS if a.name == name)
    text = re.sub(r"<(visual|collision)>.*?</\1>", "", arm_path(arm).read_text(), flags=re.S)  # no meshes
    urdf = tmp_path / f"{name}.urdf"
    urdf.write_text(text)
    xml = tmp_path / f"{name}.xml"
    mujoco.mj_saveLastXML(str(xml), mujoco.MjModel.from_xml_path(str(urdf)))
    robot = symne.load_robot(xml, tip=arm.tip, base=arm.base)
    assert _check(xml, robot) < 1e-10
    # MuJoCo writes the converted file with fewer digits than the URDF has: agreement to that print precision.
    reference = symne.load_robot(arm_path(arm), **arm.options())
    assert [j.name for j in robot.joints] == [j.name for j in reference.joints]
    q = np.random.default_rng(2).uniform(-1, 1, robot.dof)
    m_ref = symne.mass_matrix(reference, q)
    assert np.max(np.abs(symne.mass_matrix(robot, q) - m_ref)) < 1e-5 * np.max(np.abs(m_ref))


def test_mjcf_from_the_cli_and_the_install_hint(tmp_path, capsys, monkeypatch):
    from symne.cli import main

    path = tmp_path / "toy.xml"
    path.write_text(ARM)
    assert main(["info", str(path), "--tip", "l3", "--lock", "fa=0.01", "--json"]) == 0
    import json

    data = json.loads(capsys.readouterr().out)
    assert data["dof"] == 4 and data["gravity"] == [0.3, -0.2, -9.7]
    assert any("'fa' locked at 0.01" in note for note in data["notes"])
    monkeypatch.setitem(__import__("sys").modules, "mujoco", None)  # as if not installed
    assert main(["info", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert (
        err == f"Error: {path}: reading MJCF needs MuJoCo: pip install 'symne[mjcf]' (or pip install mujoco)"
    )
