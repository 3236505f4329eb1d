"""symne against Pinocchio on the same robots: an independent implementation, in C++, of other algorithms.

Pinocchio computes M by the composite-rigid-body algorithm, g, c and the
inverse dynamics by its RNEA, and its own Coriolis matrix C (Christoffel-like
and skew-consistent: ``Mdot = C + C^T``).  symne's C* is a different
factorization, so only factorization-independent quantities are compared:
M, g, c, ``C^T qd`` (any skew-consistent C gives ``Mdot qd - c``), ``p = M qd``,
``Mdot``, ``C* qd = c`` and the inverse dynamics, never C* entry by entry.

Robots: random spatial ones drawn by hypothesis (standard and modified DH,
general origins, prismatic joints, rotor inertias, tilted gravity), the
built-ins, and a URDF file with fixed joints, offsets and rotated inertial
frames loaded by each library's own parser.

The reference models share no code with symne: ``reference_models.pinocchio_reference``
assembles them in the test from ``pin.SE3`` and ``pin.Inertia`` objects, one
per raw DH row or origin (the built-ins from their TOML file read by
``tomllib``), and the URDF through Pinocchio's own parser.  symne's
``to_pinocchio`` (which reads symne's own placement frames) is the user's
converter and is checked against those references, never used as one.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import random_state, rel_err, spatial_robots
from hypothesis import given, settings
from reference_models import pinocchio_reference, raw_from_robot, raw_from_toml

import symne
import symne.robots
from symne.forward_kinematics import link_poses

pin = pytest.importorskip("pinocchio")

from symne.interop.pinocchio import pinocchio_configuration, to_pinocchio  # noqa: E402

TOL = 1e-10
URDF = Path(__file__).parent / "data" / "arm_fixed_offsets.urdf"
BUILT_INS = ["lwr3", "puma560", "stanford"]
ROBOT_FILES = Path(symne.robots.__file__).parent


def reference(robot):
    """The independent Pinocchio model of a symne robot, from its raw fields."""
    return pinocchio_reference(raw_from_robot(robot))


def pinocchio_terms(model, data, q, qd, qdd, order=None):
    """Pinocchio's dynamic terms at one state, in symne's joint order.

    ``order[k]`` is Pinocchio's velocity index of symne joint ``k`` (identity
    for models from :func:`to_pinocchio`).
    """
    n = model.nv
    order = np.arange(n) if order is None else np.asarray(order)
    # Scatter symne-ordered vectors into Pinocchio's order, and gather back.
    to_pin = np.empty(n, dtype=int)
    to_pin[order] = np.arange(n)

    def pv(x):
        return np.asarray(x, dtype=float)[to_pin]

    q_sym = np.empty(n)
    q_sym[order] = q
    qp = pinocchio_configuration(model, q_sym)
    vp, ap = pv(qd), pv(qdd)
    m = pin.crba(model, data, qp).copy()
    m = np.triu(m) + np.triu(m, 1).T  # crba fills the upper triangle only
    g = pin.computeGeneralizedGravity(model, data, qp).copy()
    c = pin.nonLinearEffects(model, data, qp, vp).copy() - g
    cmat = pin.computeCoriolisMatrix(model, data, qp, vp).copy()
    tau = pin.rnea(model, data, qp, vp, ap).copy()
    ix = np.ix_(order, order)
    return {
        "M": m[ix],
        "g": g[order],
        "c": c[order],
        "C qd": (cmat @ vp)[order],
        "C^T qd": (cmat.T @ vp)[order],
        "p": (m @ vp)[order],
        "Mdot": (cmat + cmat.T)[ix],
        "tau": tau[order],
    }


def symne_terms(robot, q, qd, qdd):
    """The same quantities from symne, by every route it has to each."""
    out = {
        "M": symne.mass_matrix(robot, q),
        "g": symne.gravity_torques(robot, q),
        "c": symne.coriolis_vector(robot, q, qd),
        "C^T qd": symne.coriolis_transpose_qd(robot, q, qd, method="dual"),
        "C^T qd (sweeps 0001)": symne.coriolis_transpose_qd(robot, q, qd, method="sweeps", variant="0001"),
        "C^T qd (sweeps 1110)": symne.coriolis_transpose_qd(robot, q, qd, method="sweeps", variant="1110"),
        "p": symne.momentum(robot, q, qd),
        "Mdot": symne.mass_matrix_derivative(robot, q, qd),
        "tau": symne.rnea(robot, q, qd, qdd),
        "tau (passivity, qd_r = qd)": symne.passivity_torque(robot, q, qd, qd, qdd),
    }
    for v in ("0001", "1110"):
        cmat = symne.coriolis_matrix(robot, q, qd, variant=v)
        out[f"C*_{v} qd"] = np.einsum("...ij,...j->...i", cmat, qd)
        out[f"C*_{v}^T qd"] = np.einsum("...ji,...j->...i", cmat, qd)
        out[f"C*_{v} + C*_{v}^T"] = cmat + np.swapaxes(cmat, -1, -2)
    return out


# Which Pinocchio quantity each symne route must equal.
COUNTERPART = {
    "M": "M",
    "g": "g",
    "c": "c",
    "C^T qd": "C^T qd",
    "C^T qd (sweeps 0001)": "C^T qd",
    "C^T qd (sweeps 1110)": "C^T qd",
    "p": "p",
    "Mdot": "Mdot",
    "tau": "tau",
    "tau (passivity, qd_r = qd)": "tau",
    "C*_0001 qd": "c",
    "C*_1110 qd": "c",
    "C*_0001^T qd": "C^T qd",
    "C*_1110^T qd": "C^T qd",
    "C*_0001 + C*_0001^T": "Mdot",
    "C*_1110 + C*_1110^T": "Mdot",
}


def assert_agree(robot, model, state, order=None):
    """Every symne route equals Pinocchio, for each state of a batch and for the batch at once."""
    q, qd, qdd = state["q"], state["qd"], state["qdd"]
    data = model.createData()
    batch = q.shape[:-1]
    states = list(np.ndindex(batch))
    reference = [pinocchio_terms(model, data, q[k], qd[k], qdd[k], order) for k in states]
    # Pinocchio's own C qd is c: its C is a factorization, as ours are.
    for ref in reference:
        assert rel_err(ref["C qd"], ref["c"]) < TOL
        assert np.linalg.norm(ref["C^T qd"]) > 0
    single = [symne_terms(robot, q[k], qd[k], qdd[k]) for k in np.ndindex(batch)]
    batched = symne_terms(robot, q, qd, qdd)
    for name, pin_name in COUNTERPART.items():
        for i, k in enumerate(np.ndindex(batch)):
            expected = reference[i][pin_name]
            assert rel_err(single[i][name], expected) < TOL, (name, k)
            assert rel_err(batched[name][k], expected) < TOL, (name, k, "batch")


# --- random spatial robots ---------------------------------------------------------


@given(spatial_robots(max_dof=7))
def test_random_spatial_robots_agree_with_pinocchio(case):
    robot, rng = case
    assert_agree(robot, reference(robot), random_state(rng, robot, batch=(3,)))


@pytest.mark.slow
@settings(max_examples=150)
@given(spatial_robots(max_dof=7))
def test_many_random_spatial_robots_agree_with_pinocchio(case):
    robot, rng = case
    assert_agree(robot, reference(robot), random_state(rng, robot))


@given(spatial_robots(min_dof=3, max_dof=5))
def test_symne_link_frames_are_the_reference_models_frames(case):
    # The dynamics would not notice a wrong frame that carries its inertia
    # along; the frame poses do.
    robot, rng = case
    model = reference(robot)
    data = model.createData()
    q = random_state(rng, robot)["q"]
    pin.framesForwardKinematics(model, data, q)
    poses = link_poses(robot, q)
    for k in range(robot.dof):
        frame = data.oMf[model.getFrameId(f"link{k + 1}")]
        assert np.allclose(frame.rotation, poses.rotations[k], rtol=0, atol=1e-12)
        assert np.allclose(frame.translation, poses.origins[k], rtol=0, atol=1e-12)


@given(spatial_robots(max_dof=6))
def test_to_pinocchio_builds_the_reference_model(case):
    # symne's converter (for users) against the model assembled in the test:
    # the same dynamics and the same link frames.
    robot, rng = case
    ours, ref = to_pinocchio(robot), reference(robot)
    s = random_state(rng, robot)
    a = pinocchio_terms(ours, ours.createData(), s["q"], s["qd"], s["qdd"])
    b = pinocchio_terms(ref, ref.createData(), s["q"], s["qd"], s["qdd"])
    for key in ("M", "g", "c", "C^T qd", "Mdot", "tau"):
        assert rel_err(a[key], b[key]) < TOL, key
    da, db = ours.createData(), ref.createData()
    pin.framesForwardKinematics(ours, da, s["q"])
    pin.framesForwardKinematics(ref, db, s["q"])
    for k, joint in enumerate(robot.joints):
        fa, fb = da.oMf[ours.getFrameId(joint.link.name)], db.oMf[ref.getFrameId(f"link{k + 1}")]
        assert np.allclose(fa.homogeneous, fb.homogeneous, rtol=0, atol=1e-12)


def test_model_carries_rotors_gravity_and_one_dof_joints():
    robot = symne.load_robot("puma560")
    model = to_pinocchio(robot)
    assert model.nq == model.nv == robot.dof
    assert np.allclose(model.armature, [j.gear_ratio**2 * j.rotor_inertia for j in robot.joints])
    assert np.allclose(model.gravity.linear, robot.gravity) and np.allclose(model.gravity.angular, 0)
    assert [model.names[i] for i in range(1, model.njoints)] == [j.name for j in robot.joints]
    assert sum(model.inertias[i].mass for i in range(1, model.njoints)) == pytest.approx(robot.total_mass)


def test_to_pinocchio_rejects_what_is_not_a_robot():
    with pytest.raises(TypeError, match="robot: expected a symne Robot"):
        to_pinocchio("lwr3")


def test_pinocchio_configuration_checks_the_length():
    model = to_pinocchio(symne.load_robot("lwr3"))
    with pytest.raises(ValueError, match=r"q: expected shape \(7,\)"):
        pinocchio_configuration(model, np.zeros(6))


# --- built-in robots ---------------------------------------------------------------


@pytest.mark.parametrize("name", BUILT_INS)
def test_built_in_robots_agree_with_pinocchio(name):
    # The reference reads the robot file with tomllib, not with symne's loader.
    robot = symne.load_robot(name)
    model = pinocchio_reference(raw_from_toml(ROBOT_FILES / f"{name}.toml"))
    rng = np.random.default_rng(sum(map(ord, name)))
    assert_agree(robot, model, random_state(rng, robot, batch=(4,)))


@pytest.mark.parametrize("name", BUILT_INS)
def test_to_pinocchio_of_a_built_in_is_the_reference_model(name):
    robot = symne.load_robot(name)
    ours = to_pinocchio(robot)
    ref = pinocchio_reference(raw_from_toml(ROBOT_FILES / f"{name}.toml"))
    s = random_state(np.random.default_rng(len(name)), robot)
    a = pinocchio_terms(ours, ours.createData(), s["q"], s["qd"], s["qdd"])
    b = pinocchio_terms(ref, ref.createData(), s["q"], s["qd"], s["qdd"])
    for key in ("M", "g", "c", "C^T qd", "tau"):
        assert rel_err(a[key], b[key]) < TOL, key


def test_built_ins_cover_rotors_and_a_prismatic_joint():
    # So the cases above exercise model.armature and PZ joints.
    robots = [symne.load_robot(name) for name in BUILT_INS]
    assert any(j.reflected_inertia > 0 for r in robots for j in r.joints)
    assert any("P" in r.joint_types for r in robots)


# --- a URDF file, through each library's own parser --------------------------------


@pytest.fixture(scope="module")
def urdf_models():
    robot = symne.load_robot(str(URDF))
    model = pin.buildModelFromUrdf(str(URDF))
    # URDF carries no gravity: both libraries default to -9.81 m/s^2 along z.
    assert np.allclose(model.gravity.linear, robot.gravity)
    order = [model.joints[model.getJointId(j.name)].idx_v for j in robot.joints]
    return robot, model, order


def test_urdf_robot_is_the_chain_pinocchio_reads(urdf_models):
    robot, model, order = urdf_models
    assert model.nv == robot.dof == 5
    assert sorted(order) == list(range(robot.dof))
    # The file has a continuous joint (two configuration numbers in Pinocchio),
    # a prismatic one, and fixed joints Pinocchio keeps as frames only.
    assert model.nq == robot.dof + 1
    assert "P" in robot.joint_types
    assert any(f.type == pin.FrameType.FIXED_JOINT for f in model.frames)


def test_urdf_robot_agrees_with_pinocchios_urdf_parser(urdf_models):
    robot, model, order = urdf_models
    rng = np.random.default_rng(2009)
    assert_agree(robot, model, random_state(rng, robot, batch=(4,)), order=order)


def test_compiled_and_generated_composite_bodies_agree_with_pinocchios_urdf_parser(urdf_models, tmp_path):
    """The Christoffel C and M by composite bodies (symne.composite, in generated C), against
    Pinocchio's computeCoriolisMatrix and crba on the file as Pinocchio reads it: entry by entry,
    since Pinocchio's C is the Christoffel one.  Through symne.compile's methods (and the C* it forms
    as 2 C_chr - C*, compared through C* qd) and a generated package's C functions."""
    from symne.codegen import generate_package, import_package
    from symne.compiled import names

    robot, model, order = urdf_models
    data = model.createData()
    dyn = symne.compile(str(URDF), fallback=False)
    package = import_package(
        generate_package(str(URDF), tmp_path / "arm", targets="c", representation="composite"), "_pin_arm"
    )
    assert package.OPERATION_COUNTS["coriolis_matrix_christoffel"]["route"] == "composite bodies"
    derived = str(names.derived_matrix(dyn.variant)[0])
    rng = np.random.default_rng(7)
    ix = np.ix_(order, order)
    for _ in range(5):
        s = random_state(rng, robot)
        q, qd = s["q"], s["qd"]
        q_pin = np.empty(robot.dof)
        q_pin[order] = q
        qd_pin = np.empty(robot.dof)
        qd_pin[order] = qd
        qp = pinocchio_configuration(model, q_pin)
        c = pin.computeCoriolisMatrix(model, data, qp, qd_pin).copy()[ix]
        m = pin.crba(model, data, qp).copy()
        m = (np.triu(m) + np.triu(m, 1).T)[ix]
        for got, want in (
            (dyn.coriolis_matrix(q, qd, variant="christoffel"), c),
            (package.c_backend.coriolis_matrix_christoffel(q, qd), c),
            (dyn.mass_matrix(q), m),
            (package.c_backend.mass_matrix(q), m),
            (dyn.coriolis_matrix(q, qd, variant=derived) @ qd, c @ qd),
        ):
            assert rel_err(got, want) < TOL


def test_urdf_robot_through_to_pinocchio_agrees_too(urdf_models):
    # Three-way: symne's URDF loader + to_pinocchio against the same file read by Pinocchio.
    robot, model, order = urdf_models
    ours = to_pinocchio(robot)
    rng = np.random.default_rng(11)
    s = random_state(rng, robot)
    a = pinocchio_terms(ours, ours.createData(), s["q"], s["qd"], s["qdd"])
    b = pinocchio_terms(model, model.createData(), s["q"], s["qd"], s["qdd"], order)
    for key in ("M", "g", "c", "C^T qd", "tau"):
        assert rel_err(a[key], b[key]) < TOL, key
