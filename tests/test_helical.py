"""The helical joint, end to end: the proof that a joint kind is one module (``symne.joints``) plus its tests.

A helical joint of pitch ``h`` turns by ``q`` and slides ``h q`` along its axis.  Checked here:

* numbers against two oracles that share no code with symne, both built in this file from the raw
  robot data (``tests/reference_models.py``): Pinocchio's ``JointModelHelicalUnaligned`` in a model
  assembled from ``SE3``/``Inertia`` objects, and the Lagrangian by textbook 4x4 transforms: ``M``,
  ``C qd``, ``C^T qd``, ``g``, inverse dynamics, ``Mdot`` and ``Mdot - C* - C*^T``, on random robots
  mixing R, P and H joints (DH, modified DH and origin placements); ``to_pinocchio`` too;
* the symbolic proofs with an ``H`` letter (``verify --joints``): 0001, 1110 and the Christoffel
  variant are skew-consistent, the other fourteen are refused, for general chains in the world and DH
  formulations and by the exact engine; ``verify --robot`` on a TOML robot with helical joints;
* the TOML format (``type = "helical"``, ``pitch``): its errors name the field, the writer is exact;
  URDF has no helical joint and says so in one line;
* code generation, ``symne.compile`` and forward kinematics on that TOML robot.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import random_robot, rel_err
from reference_models import lagrangian_terms, pinocchio_reference, pinocchio_reference_terms, raw_from_robot

import symne
from symne.cli import main
from symne.codegen import generate_package, import_package
from symne.forward_kinematics import link_poses, point_jacobian, point_position
from symne.interop.pinocchio import dynamics_errors, to_pinocchio
from symne.joints import HELICAL, KINDS, LETTERS
from symne.loaders import dump_robot, loads_robot
from symne.model import RobotModelError
from symne.verify import verify_variants

ROOT = Path(__file__).resolve().parent.parent
ARM = ROOT / "tests" / "data" / "helical_arm.toml"
TOL = 1e-12
PAPER = ["0001", "1110"]
PASSING = [*PAPER, "christoffel"]


def helical_robot(seed: int, dof: int = 5, **kw):
    """A random spatial robot with at least one helical joint (and R, P where the draw gives them)."""
    rng = np.random.default_rng(seed)
    robot = random_robot(rng, dof, helical=True, **kw)
    while "H" not in robot.joint_types:
        robot = random_robot(rng, dof, helical=True, **kw)
    return robot, rng


def _state(rng, robot):
    n = robot.dof
    q = np.array(
        [rng.uniform(-np.pi, np.pi) if j.kind.turns else rng.uniform(-0.3, 0.3) for j in robot.joints]
    )
    return q, rng.uniform(-2, 2, n), rng.uniform(-5, 5, n)


# --- the kind itself ------------------------------------------------------------------------------


def test_every_kind_has_its_own_letter_and_name():
    assert list(KINDS) == ["revolute", "prismatic", "helical"]
    assert "".join(LETTERS) == "RPH"
    assert HELICAL.subspace(0.02) == (1, 0.02) and HELICAL.weights(0.02) == (1, 0.02)
    assert KINDS["revolute"].weights() == (1, None) and KINDS["prismatic"].weights() == (None, 1)


def test_helical_motion_is_a_turn_and_a_slide_along_the_axis():
    rotation, translation = HELICAL.motion((0.0, 0.0, 2.0), 0.5, pitch=0.1)
    np.testing.assert_allclose(translation, [0.0, 0.0, 0.05], atol=1e-15)
    np.testing.assert_allclose(rotation @ [1.0, 0.0, 0.0], [np.cos(0.5), np.sin(0.5), 0.0], atol=1e-15)


# --- numbers against Pinocchio and the Lagrangian ---------------------------------------------------


@pytest.mark.parametrize("seed", range(6))
def test_helical_robots_match_pinocchio_built_from_raw_data(seed):
    """Pinocchio's JointModelHelicalUnaligned, in a model assembled here from SE3/Inertia objects."""
    robot, rng = helical_robot(seed, 6)
    model = pinocchio_reference(raw_from_robot(robot))
    assert any(j.shortname() == "JointModelHelicalUnaligned" for j in model.joints)
    for _ in range(3):
        q, qd, qdd = _state(rng, robot)
        ref = pinocchio_reference_terms(model, q, qd, qdd)
        mdot = symne.mass_matrix_derivative(robot, q, qd)
        assert rel_err(symne.mass_matrix(robot, q), ref["M"]) < TOL
        assert rel_err(symne.gravity_torques(robot, q), ref["g"]) < TOL
        assert rel_err(symne.coriolis_vector(robot, q, qd), ref["c"]) < TOL
        assert rel_err(symne.coriolis_transpose_qd(robot, q, qd), ref["C^T qd"]) < TOL
        assert rel_err(symne.rnea(robot, q, qd, qdd), ref["tau"]) < TOL
        assert rel_err(mdot, ref["Mdot"]) < TOL
        for variant in PASSING:
            c = symne.coriolis_matrix(robot, q, qd, variant)
            assert np.abs(mdot - c - c.T).max() < TOL * np.abs(mdot).max(), variant
            assert rel_err(c @ qd, ref["c"]) < TOL, variant


@pytest.mark.parametrize("seed", range(3))
def test_helical_robots_match_the_lagrangian(seed):
    robot, rng = helical_robot(10 + seed, 4)
    raw = raw_from_robot(robot)
    q, qd, _ = _state(rng, robot)
    ref = lagrangian_terms(raw, q, qd)
    assert rel_err(symne.mass_matrix(robot, q), ref["M"]) < 1e-11
    assert rel_err(symne.gravity_torques(robot, q), ref["g"]) < 1e-11
    assert rel_err(symne.coriolis_vector(robot, q, qd), ref["c"]) < 1e-11
    assert rel_err(symne.mass_matrix_derivative(robot, q, qd), ref["Mdot"]) < 1e-11
    assert rel_err(symne.coriolis_transpose_qd(robot, q, qd), ref["C^T qd"]) < 1e-11


def test_christoffel_variant_is_the_christoffel_matrix_of_the_lagrangian():
    """``C_ij = sum_k Gamma_ijk qd_k`` with ``dM/dq_k`` from the Lagrangian oracle (its Mdot along e_k)."""
    robot, rng = helical_robot(21, 4)
    raw = raw_from_robot(robot)
    q, qd, _ = _state(rng, robot)
    d = np.stack([lagrangian_terms(raw, q, e)["Mdot"] for e in np.eye(robot.dof)], -1)  # d[i, j, k]
    gamma = 0.5 * (d + np.swapaxes(d, -1, -2) - np.moveaxis(d, -1, -3))
    assert rel_err(symne.coriolis_matrix(robot, q, qd, "christoffel"), gamma @ qd) < 1e-11


def test_a_wrong_pitch_is_seen_by_pinocchio():
    """The comparison can fail: the same robot with another pitch disagrees with Pinocchio."""
    robot, rng = helical_robot(3, 4)
    k = robot.joint_types.index("H")
    joints = list(robot.joints)
    joints[k] = type(joints[k])(**{**joints[k].__dict__, "pitch": joints[k].pitch + 0.01})
    wrong = symne.Robot(robot.name, joints, gravity=robot.gravity)
    model = pinocchio_reference(raw_from_robot(robot))
    q, qd, qdd = _state(rng, robot)
    ref = pinocchio_reference_terms(model, q, qd, qdd)
    assert rel_err(symne.rnea(wrong, q, qd, qdd), ref["tau"]) > 1e-6


def test_to_pinocchio_maps_helical_joints():
    robot = symne.load_robot(ARM)
    model = to_pinocchio(robot)
    assert [j.shortname() for j in model.joints[1:]].count("JointModelHelicalUnaligned") == 2
    errors = dynamics_errors(robot, model, samples=5)
    assert max(errors.values()) < TOL, errors


# --- the symbolic proofs ----------------------------------------------------------------------------


@pytest.mark.parametrize("joints", ["H", "RH", "HR", "HH", "RHR", "HPH", "PHRH"])
def test_verify_proves_0001_1110_and_christoffel_with_helical_joints(joints):
    report = verify_variants(joints=joints)
    turning = sum(LETTERS[c].turns for c in joints)
    if turning < 2:  # one turning axis: every angular velocity parallel, the degenerate case
        assert report.planar and len(report.passing) == 17
        return
    assert report.passing == PASSING
    refused = [r for r in report.variants if not r.skew_consistent]
    assert len(refused) == 14 and all(r.witness is not None for r in refused)
    # The paper's variants are the Christoffel C exactly when at most two joints turn (as for R).
    for v in PAPER:
        assert report.result(v).equals_christoffel is (turning <= 2), v
    assert report.result("christoffel").equals_christoffel is True


def test_verify_with_helical_joints_in_the_dh_formulation_and_the_exact_engine():
    assert verify_variants(joints="RHR", formulation="dh").passing == PASSING
    exact = verify_variants(joints="RHPRH", engine="exact")
    assert exact.passing == PASSING
    assert all(exact.result(v).false_pass_bound < 1e-15 for v in PASSING)


def test_verify_cli_takes_the_h_letter(capsys):
    code = main(["verify", "--no-progress", "--joints", "rhr", "--json"])
    out = capsys.readouterr()
    assert code == 0 and out.err == ""
    import json

    data = json.loads(out.out)
    assert data["joints"] == "RHR" and data["passing"] == PASSING


def test_verify_robot_with_helical_joints():
    report = verify_variants(robot=symne.load_robot(ARM))
    assert report.joints == "RHPRH" and report.passing == PASSING
    assert all(report.result(v).proof == "theorem" for v in PASSING)
    assert all(r.proof == "robot (exact witness)" for r in report.variants if not r.skew_consistent)


def test_certificate_for_a_helical_chain_holds():
    from symne.verify.certificates import check_certificate, make_certificate

    cert = make_certificate("0100", "RHR", seed=1)
    assert cert is not None and "H" in cert["joints"]
    assert check_certificate(cert).holds


# --- the TOML format -------------------------------------------------------------------------------

JOINT = """
[robot]
name = "screw"

[[joint]]
name = "j1"
type = "{type}"
{extra}
dh = {{ alpha = 0.0, a = 0.1, d = 0.0, theta = 0.0 }}
[joint.link]
mass = 1.0
com = [0.0, 0.0, 0.0]
inertia = {{ ixx = 0.1, iyy = 0.1, izz = 0.1 }}
"""


@pytest.mark.parametrize(
    ("kind", "extra", "message"),
    [
        (
            "helical",
            "",
            "arm.toml: joint 1 ('j1'): pitch: missing (required for a helical joint: metres per radian)",
        ),
        ("helical", 'pitch = "fast"', "arm.toml: joint 1 ('j1'): pitch: expected a number, got 'fast'"),
        ("helical", "pitch = nan", "arm.toml: joint 1 ('j1'): pitch: expected a finite number, got nan"),
        (
            "revolute",
            "pitch = 0.1",
            "arm.toml: joint 1 ('j1'): pitch: only a helical joint has one (this joint is revolute)",
        ),
        (
            "helix",
            "pitch = 0.1",
            "arm.toml: joint 1 ('j1'): type: expected one of revolute, prismatic, helical, got 'helix'",
        ),
    ],
)
def test_toml_pitch_mistakes_name_the_field(kind, extra, message):
    with pytest.raises(RobotModelError) as info:
        loads_robot(JOINT.format(type=kind, extra=extra), "arm.toml")
    assert str(info.value) == message


def test_toml_writer_is_exact_for_helical_joints():
    robot = symne.load_robot(ARM)
    again = loads_robot(dump_robot(robot))
    assert again.fingerprint() == robot.fingerprint() and again.joint_types == "RHPRH"
    assert [j.pitch for j in again.joints] == [None, 0.02, None, None, -0.05]


def test_pitch_is_in_the_fingerprint_and_other_kinds_keep_theirs():
    robot = symne.load_robot(ARM)
    joints = list(robot.joints)
    joints[1] = type(joints[1])(**{**joints[1].__dict__, "pitch": 0.03})
    assert symne.Robot(robot.name, joints, gravity=robot.gravity).fingerprint() != robot.fingerprint()
    assert "pitch" not in symne.load_robot("stanford").to_dict()["joints"][2]


def test_urdf_has_no_helical_joint_and_says_so(tmp_path):
    path = tmp_path / "screw.urdf"
    path.write_text(
        '<robot name="s"><link name="base"/><link name="l1"><inertial><mass value="1"/>'
        '<inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>'
        '<joint name="j1" type="helical"><parent link="base"/><child link="l1"/></joint></robot>'
    )
    with pytest.raises(RobotModelError) as info:
        symne.load_robot(path)
    message = str(info.value)
    assert "\n" not in message and "j1" in message and "type: expected one of revolute, continuous" in message
    assert "got 'helical'" in message


# --- codegen, compile, kinematics on the TOML robot --------------------------------------------------


def test_generated_package_of_a_helical_robot_matches_the_numeric_api(tmp_path):
    from test_codegen_numeric import check_backend

    robot = symne.load_robot(ARM)
    out = generate_package(str(ARM), tmp_path / "helical_arm", targets=("numpy",))
    package = import_package(out, "_test_helical_arm")
    assert package.FINGERPRINT == robot.fingerprint()
    check_backend(package.numpy_backend, robot)


def test_compile_a_helical_robot(tmp_path, monkeypatch):
    monkeypatch.setenv("SYMNE_BUILD_DIR", str(tmp_path))
    robot = symne.load_robot(ARM)
    dyn = symne.compile(robot, fallback=False)
    assert dyn.backend == "c"
    rng = np.random.default_rng(5)
    q, qd, qdd = _state(rng, robot)
    assert rel_err(dyn.mass_matrix(q), symne.mass_matrix(robot, q)) < TOL
    assert rel_err(dyn.rnea(q, qd, qdd), symne.rnea(robot, q, qd, qdd)) < TOL
    assert rel_err(dyn.coriolis_transpose_qd(q, qd), symne.coriolis_transpose_qd(robot, q, qd)) < TOL
    for variant in dyn.coriolis_variants:
        want = symne.coriolis_matrix(robot, q, qd, variant=variant)
        assert rel_err(dyn.coriolis_matrix(q, qd, variant=variant), want) < TOL


def test_point_jacobian_of_a_helical_robot_is_the_derivative_of_the_point():
    robot = symne.load_robot(ARM)
    rng = np.random.default_rng(6)
    q, _, _ = _state(rng, robot)
    point, h = (0.03, -0.02, 0.05), 1e-6
    for link in (2, 5):
        jac = point_jacobian(robot, q, link, point, angular=True)
        for j in range(robot.dof):
            dq = np.eye(robot.dof)[j] * h
            plus, minus = (
                point_position(robot, q + dq, link, point),
                point_position(robot, q - dq, link, point),
            )
            np.testing.assert_allclose(jac[:3, j], (plus - minus) / (2 * h), atol=1e-8)
        # Angular rows: the screw's spin z (and none from the slide).
        poses = link_poses(robot, q)
        for j in range(link):
            want = poses.axes[j] if robot.joints[j].kind.turns else np.zeros(3)
            np.testing.assert_allclose(jac[3:, j], want, atol=1e-15)


def test_link_poses_of_a_helical_robot_match_pinocchio_frames():
    import pinocchio as pin

    robot = symne.load_robot(ARM)
    model = to_pinocchio(robot)
    data = model.createData()
    q = np.array([0.3, -1.2, 0.1, 0.7, 2.0])
    pin.framesForwardKinematics(model, data, q)
    poses = link_poses(robot, q)
    for k, link in enumerate(robot.links):
        frame = data.oMf[model.getFrameId(link.name)]
        np.testing.assert_allclose(poses.origins[k], frame.translation, atol=1e-12)
        np.testing.assert_allclose(poses.rotations[k], frame.rotation, atol=1e-12)
