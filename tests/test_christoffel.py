"""The Christoffel C by the recursion: ``Variant("christoffel")``, every bit weighted 1/2.

Independent references: Pinocchio's ``computeCoriolisMatrix`` (the Christoffel C,
computed by Pinocchio's own algorithm; the URDF arm through Pinocchio's own
parser), the Christoffel symbols of ``M`` (verify's ``equals_christoffel``:
``C = 1/2 (Mdot + A - A^T)`` from dual-number derivatives of ``M qd``, no
velocity term of the recursion involved), and the symengine closed form of
:mod:`symne.codegen.christoffel`.
"""

from __future__ import annotations

import itertools
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from conftest import random_robot

import symne
from symne.recursion import ne_star_sweep
from symne.variants import CHRISTOFFEL, FACTORIZATIONS, SKEW_CONSISTENT, Variant
from symne.verify import verify_variants
from symne.verify.algebras import RationalAlgebra
from symne.verify.certificates import _assignment, random_rational_robot, random_state
from symne.verify.robot_chain import RobotChain, exact_constants

URDF = Path(__file__).parent / "data" / "arm_fixed_offsets.urdf"
BUILT_INS = ["lwr3", "puma560", "stanford"]


# --- the variant -------------------------------------------------------------------------


def test_the_variant_is_named_christoffel_and_the_paper_keeps_its_sixteen():
    v = Variant("christoffel")
    assert str(v) == "christoffel" and v == "christoffel" and v == CHRISTOFFEL and v.dual() == v
    assert v.weights == (Fraction(1, 2),) * 4 and not v.is_paper
    assert len(Variant.all()) == 16 and CHRISTOFFEL not in Variant.all()
    assert Variant("0001").bits == (0, 0, 0, 1) and Variant("0001").dual() == "1110"
    assert FACTORIZATIONS == (*SKEW_CONSISTENT, CHRISTOFFEL)
    assert Variant.weighted(Fraction(1, 2)) == v and str(Variant("w:1/3")) == "w:1/3"
    assert str(Variant.weighted(0, Fraction(1, 2), 1, 1)) == "w:0;1/2;1;1"
    with pytest.raises(ValueError, match="bits"):
        _ = v.bits
    for bad in ("0002", "chris", "w:4/3", "w:1;2", 7):
        with pytest.raises(ValueError, match="variant"):
            Variant(bad)


def test_one_weighted_sweep_is_the_average_of_0001_and_1110():
    rng = np.random.default_rng(10)
    robot = random_robot(rng, 6)
    q, qd, qd_a, qdd = rng.uniform(-2, 2, (4, 3, 6))  # a batch of three states
    avg = (
        symne.ne_star(robot, q, qd, qd_a, qdd, "0001") + symne.ne_star(robot, q, qd, qd_a, qdd, "1110")
    ) / 2
    np.testing.assert_allclose(
        symne.ne_star(robot, q, qd, qd_a, qdd, "christoffel"), avg, rtol=1e-12, atol=1e-12
    )
    # NE*(q, qd, qd, qdd) = NE, as for every variant.
    np.testing.assert_allclose(
        symne.ne_star(robot, q, qd, qd, qdd, "christoffel"),
        symne.rnea(robot, q, qd, qdd),
        rtol=1e-12,
        atol=1e-12,
    )


# --- against Pinocchio's Christoffel C -------------------------------------------------------


def _pinocchio_christoffel(model, q, qd, order):
    """Pinocchio's ``computeCoriolisMatrix`` in symne's joint order (``order[k]``: Pinocchio's index)."""
    from symne.interop.pinocchio import pinocchio_configuration

    pin = pytest.importorskip("pinocchio")
    n = model.nv
    to_pin = np.empty(n, dtype=int)
    to_pin[order] = np.arange(n)
    q_pin = np.empty(n)
    q_pin[order] = q
    c = pin.computeCoriolisMatrix(
        model, model.createData(), pinocchio_configuration(model, q_pin), qd[to_pin]
    )
    return c[np.ix_(order, order)]


def _assert_christoffel_matches(robot, model, order, seed):
    rng = np.random.default_rng(seed)
    for _ in range(4):
        q, qd = rng.uniform(-2.0, 2.0, (2, robot.dof))
        expected = _pinocchio_christoffel(model, q, qd, order)
        ours = symne.coriolis_matrix(robot, q, qd, variant="christoffel")
        assert np.abs(ours - expected).max() <= 1e-12 * max(1.0, np.abs(expected).max())
        # The paper's variants are other factorizations on these spatial arms.
        assert np.abs(symne.coriolis_matrix(robot, q, qd, variant="0001") - expected).max() > 1e-6


@pytest.mark.parametrize("name", BUILT_INS)
def test_christoffel_is_pinocchios_coriolis_matrix_on_the_built_ins(name):
    pytest.importorskip("pinocchio")
    from symne.interop.pinocchio import to_pinocchio

    robot = symne.load_robot(name)
    _assert_christoffel_matches(robot, to_pinocchio(robot), np.arange(robot.dof), seed=len(name))


def test_christoffel_is_pinocchios_coriolis_matrix_on_the_urdf_arm():
    """Offsets, fixed joints, a prismatic and a continuous joint; Pinocchio reads the file itself."""
    pin = pytest.importorskip("pinocchio")
    robot = symne.load_robot(str(URDF))
    model = pin.buildModelFromUrdf(str(URDF))
    order = np.array([model.joints[model.getJointId(j.name)].idx_v for j in robot.joints])
    assert "P" in robot.joint_types and model.nq == robot.dof + 1  # continuous joint: cos/sin pair
    _assert_christoffel_matches(robot, model, order, seed=5)


def test_controller_variant_christoffel_is_the_law_with_pinocchios_c():
    pytest.importorskip("pinocchio")
    from symne.interop.pinocchio import to_pinocchio

    robot = symne.load_robot("puma560")
    rng = np.random.default_rng(3)
    q, qd, q_d, qd_d, qdd_d = rng.uniform(-1.5, 1.5, (5, robot.dof))
    ctrl = symne.PassivityController(robot, kp=100.0, kd=20.0, lam=5.0, variant="christoffel")
    e, e_dot = q_d - q, qd_d - qd
    qd_r, qdd_r = qd_d + 5.0 * e, qdd_d + 5.0 * e_dot
    c = _pinocchio_christoffel(to_pinocchio(robot), q, qd, np.arange(robot.dof))
    expected = symne.mass_matrix(robot, q) @ qdd_r + c @ qd_r + symne.gravity_torques(robot, q)
    expected += 100.0 * e + 20.0 * e_dot
    np.testing.assert_allclose(ctrl.torque(q, qd, q_d, qd_d, qdd_d), expected, rtol=1e-11, atol=1e-10)


# --- exact: torsion with rationals --------------------------------------------------------------


def _exact_sweeps(joints, seed):
    """A random rational robot at a random rational state, as exact link terms, and a second velocity."""
    rng = np.random.default_rng(seed)
    exact = exact_constants(random_rational_robot(joints, rng))
    alg = RationalAlgebra(_assignment(exact, random_state(exact, rng)))
    problem = RobotChain(exact).build(alg)
    v = [alg.const_value(Fraction(int(k), 7)) for k in rng.integers(-20, 20, len(joints))]

    def c_times(variant, qd, qd_a):
        return [
            Fraction(0) if x is None else Fraction(int(x.p), int(x.q))
            for x in ne_star_sweep(problem.terms, qd, qd_a, None, variant, constant=alg.const)
        ]

    return problem.qd, v, c_times


@pytest.mark.parametrize("joints", ["RRR", "RRPR", "RPRRR"])
def test_torsion_free_exactly_for_christoffel_only(joints):
    """``C(qd) v = C(v) qd`` in exact rationals for the Christoffel variant; not for 0001, 1110."""
    qd, v, c_times = _exact_sweeps(joints, seed=len(joints))
    assert c_times("christoffel", qd, v) == c_times("christoffel", v, qd)
    for variant in ("0001", "1110"):
        assert c_times(variant, qd, v) != c_times(variant, v, qd)
    # The duality behind it: C_0001(qd) v = C_1110(v) qd, exactly.
    assert c_times("0001", qd, v) == c_times("1110", v, qd)
    # And the average, exactly: 2 C_chr = C_0001 + C_1110.
    average = [(a + b) / 2 for a, b in zip(c_times("0001", qd, v), c_times("1110", qd, v), strict=True)]
    assert c_times("christoffel", qd, v) == average


# --- the proof, and weights that must fail it ----------------------------------------------------


@pytest.mark.parametrize("engine", ["symbolic", "exact"])
def test_broken_weights_fail_the_proof(engine):
    """Every weight 1/3: not skew-consistent.  Weights (1/3, 1/3, 1/3, 2/3) lie on the line from
    0001 to 1110, so they are skew-consistent, but not torsion-free, hence not the Christoffel C."""
    variants = ["christoffel", "w:1/3", "w:1/3;1/3;1/3;2/3"]
    report = verify_variants(joints="RRPR", engine=engine, variants=variants)
    chr_, third, on_line = (report.result(v) for v in variants)
    assert chr_.skew_consistent and chr_.torsion_free and chr_.christoffel
    assert not third.skew_consistent and not third.christoffel and third.witness is not None
    assert on_line.skew_consistent and on_line.torsion_free is False and not on_line.christoffel
    assert report.consistent  # c and NE* = NE hold for any weights; the two Christoffel checks agree
    if engine == "symbolic":
        assert [r.equals_christoffel for r in (chr_, third, on_line)] == [True, False, False]


@pytest.mark.parametrize("joints", ["RRRRR", "RPRPR", "PRRRP"])
def test_christoffel_equals_the_christoffel_symbols_symbolically(joints):
    """General chains, N = 5: ``C_chr - 1/2 (Mdot + A - A^T)`` is the zero polynomial, unsplit."""
    report = verify_variants(joints=joints, variants=["christoffel"], split=False)
    r = report.result("christoffel")
    assert report.tasks == 1 and r.skew_consistent and r.equals_christoffel is True and r.christoffel


def test_christoffel_on_a_rational_robot_symbolically():
    """A concrete robot (exact constants, symbolic q and qd): the difference is the zero polynomial."""
    robot = random_rational_robot("RRPR", np.random.default_rng(4), name="rational-rrpr")
    report = verify_variants(robot=robot, variants=["christoffel", "0001"])
    assert (
        report.result("christoffel").equals_christoffel is True and report.result("christoffel").christoffel
    )
    assert report.result("0001").equals_christoffel is False and report.consistent


@pytest.mark.slow
def test_christoffel_at_large_n_by_the_exact_engine():
    report = verify_variants(dof=100, engine="exact", variants=["christoffel", "0001"])
    assert report.result("christoffel").christoffel and not report.result("0001").christoffel
    assert report.result("christoffel").false_pass_bound < 1e-15


# --- the README's claim about the paper's variants, over the joint strings it names --------------


def _strings(n):
    return ["".join(s) for s in itertools.product("RP", repeat=n)]


@pytest.mark.parametrize("joints", [j for n in range(1, 6) for j in _strings(n)])
def test_paper_variants_are_christoffel_exactly_with_at_most_two_revolute_joints(joints):
    """README and docs/verify.md: on general chains 0001 and 1110 give the Christoffel C exactly when
    the chain has at most two revolute joints (every joint string up to N = 5, e.g. RRP, PRR, RPR,
    RRPP, RPRP); with three or more neither does (RRR, RRRP, ...)."""
    report = verify_variants(joints=joints, variants=["0001", "1110", "christoffel"])
    expected = joints.count("R") <= 2
    for v in ("0001", "1110"):
        r = report.result(v)
        assert r.skew_consistent and r.christoffel is expected and r.equals_christoffel is expected
    assert report.result("christoffel").christoffel


@pytest.mark.slow
@pytest.mark.parametrize("joints", _strings(6))
def test_paper_variants_christoffel_claim_at_six_joints(joints):
    report = verify_variants(joints=joints, variants=["0001", "1110"])
    assert [report.result(v).christoffel for v in ("0001", "1110")] == [joints.count("R") <= 2] * 2
