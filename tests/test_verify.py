"""symne verify: the proofs themselves, their formulations, engines and the checks' power to fail."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from conftest import random_robot

import symne
from symne.algebra import cross, mul, vadd, vscale
from symne.forward_kinematics import link_poses
from symne.link_terms import chain_constants, link_terms
from symne.recursion import ne_star_sweep
from symne.variants import Variant
from symne.verify import verify_variants
from symne.verify.algebras import PolyAlgebra
from symne.verify.checks import analyse, eps, real
from symne.verify.degrees import DegreeAlgebra
from symne.verify.dh import DHChain, dh_link_terms
from symne.verify.prime_field import PrimeFieldAlgebra
from symne.verify.problem import dual_mat, dual_vec
from symne.verify.robot_chain import exact_constants
from symne.verify.world import WorldChain, rigid_body_rule

PAPER = ["0001", "1110"]
# What passes by default: the paper's two, and the Christoffel variant (every weight 1/2).
PASSING = [*PAPER, "christoffel"]
ALL = [str(v) for v in Variant.all()] + ["christoffel"]
# Variants whose two bits i1, i2 agree: what a chain with parallel angular
# velocities but a prismatic joint across them still tells apart.
I1_EQUALS_I2 = [v for v in ALL[:16] if v[0] == v[1]] + ["christoffel"]


# --- the proofs ----------------------------------------------------------------------------


@pytest.mark.parametrize("joints", ["RR", "RRR", "RRRR", "RRPR", "PRRP", "RPRP"])
def test_symbolic_proof_only_0001_1110_and_christoffel(joints):
    report = verify_variants(joints=joints)
    assert report.passing == PASSING
    assert report.consistent  # symmetric M and Mdot, C* qd = c and NE* = NE, against Lagrange
    assert not report.planar
    for r in report.variants:
        assert r.c_matches_lagrange and r.ne_matches_lagrange
        if not r.skew_consistent:
            assert r.witness["entry"][0] <= r.witness["entry"][1]  # upper triangle, 1-based
            assert r.witness["terms"] > 0 and r.witness["value"]


def test_symbolic_proof_seven_joints_like_the_paper():
    report = verify_variants(dof=7)
    assert report.passing == PASSING
    assert report.tasks == 14 and report.consistent
    # Neither of the paper's C* is the Christoffel matrix for 7 revolute joints; the
    # weighted variant is (both by torsion and by direct comparison).
    assert [report.result(v).equals_christoffel for v in PASSING] == [False, False, True]
    assert [report.result(v).christoffel for v in PASSING] == [False, False, True]


def test_two_joints_passing_c_star_is_christoffel():
    """At N = 2 every skew-consistent C with C qd = c is the Christoffel one."""
    report = verify_variants(dof=2)
    assert [report.result(v).equals_christoffel for v in PAPER] == [True, True]


@pytest.mark.parametrize("joints", ["RRR", "RPR", "PRR"])
def test_superposition_over_links_agrees_with_the_monolithic_problem(joints):
    split = verify_variants(joints=joints)
    whole = verify_variants(joints=joints, split=False)
    assert whole.tasks == 1 and split.tasks == 2 * len(joints)
    assert [r.skew_consistent for r in split.variants] == [r.skew_consistent for r in whole.variants]
    assert [r.equals_christoffel for r in split.variants] == [r.equals_christoffel for r in whole.variants]
    assert whole.consistent


def test_sympy_polynomials_agree_with_flint():
    flint_report = verify_variants(joints="RPR")
    sympy_report = verify_variants(joints="RPR", polynomials="sympy")
    assert sympy_report.polynomials == "sympy" and flint_report.polynomials == "flint"
    assert sympy_report.passing == flint_report.passing == PASSING
    assert [r.witness["entry"] if r.witness else None for r in sympy_report.variants] == [
        r.witness["entry"] if r.witness else None for r in flint_report.variants
    ]


@pytest.mark.parametrize("joints", ["RR", "RRR", "RP", "RPR"])
def test_dh_formulation_agrees_with_world_formulation(joints):
    dh = verify_variants(joints=joints, formulation="dh")
    world = verify_variants(joints=joints)
    assert dh.formulation == "dh" and dh.consistent
    assert dh.passing == world.passing
    assert [r.equals_christoffel for r in dh.variants] == [r.equals_christoffel for r in world.variants]


@pytest.mark.slow
def test_dh_formulation_four_joints_symbolic():
    assert verify_variants(dof=4, formulation="dh").passing == PASSING


def test_symbolic_proof_twelve_joints():
    report = verify_variants(dof=12)
    assert report.passing == PASSING and report.consistent


@pytest.mark.parametrize("dof", [8, 20, 60])
def test_exact_engine_larger_chains(dof):
    report = verify_variants(dof=dof, engine="exact")
    assert report.passing == PASSING and report.consistent
    assert report.exact["degree_bound"] == 8  # world formulation: degree 8 whatever N
    assert report.exact["false_pass_bound"] < 1e-15
    assert all(report.result(v).false_pass_bound < 1e-15 for v in PAPER)
    assert all(r.witness["prime"] in report.exact["primes"] for r in report.variants if r.witness)


def test_exact_engine_mixed_chain_and_dh():
    assert verify_variants(joints="RRPRPRR", engine="exact").passing == PASSING
    dh = verify_variants(joints="RRPRR", engine="exact", formulation="dh")
    assert dh.passing == PASSING
    # Circle pairs count twice (t -> ((1 - t^2), 2t) / (1 + t^2)) in the DH bound.
    assert dh.exact["degree_bound"] > 8


def test_quick_mode_and_jobs_give_the_same_verdicts():
    full = verify_variants(dof=4)
    quick = verify_variants(dof=4, exhaustive=False)
    parallel = verify_variants(dof=4, jobs=2)
    assert quick.passing == parallel.passing == full.passing == PASSING
    assert all(r.c_matches_lagrange and r.ne_matches_lagrange for r in quick.variants)
    assert [r.equals_christoffel for r in parallel.variants] == [r.equals_christoffel for r in full.variants]
    assert not quick.exhaustive and parallel.exhaustive


# --- degenerate chains ---------------------------------------------------------------------


def test_planar_chain_is_the_degenerate_case_where_all_pass():
    report = verify_variants(dof=3, planar=True)
    assert report.planar and report.passing == ALL
    assert "degenerate" in report.summary()
    # The same chain in space is not degenerate.
    assert verify_variants(dof=3).passing == PASSING


def test_planar_chain_with_a_sliding_joint_in_the_plane():
    """Parallel angular velocities, but a prismatic axis across them: bits i1 and i2 must agree."""
    assert verify_variants(joints="RPR", planar=True).passing == I1_EQUALS_I2
    # One revolute joint only: every angular velocity is parallel too.
    report = verify_variants(joints="RP")
    assert report.planar and report.passing == I1_EQUALS_I2


def test_planar_robot_is_detected():
    report = verify_variants(robot=symne.load_robot("planar2r"))
    assert report.planar and report.passing == ALL
    assert all(r.equals_christoffel for r in report.variants)


# --- the check can fail --------------------------------------------------------------------


def frozen_axes_rule(links, velocity, zero):
    """The rigid-body rule, except that joint axes do not turn with the parent link."""
    out = rigid_body_rule(links, velocity, zero)
    return [replace(t, axis=dual_vec(link.axis, None, zero)) for t, link in zip(out, links, strict=True)]


def parent_points_rule(links, velocity, zero):
    """The rigid-body rule, except that ``r_k`` turns with the parent link, not with link ``k``."""
    out = rigid_body_rule(links, velocity, zero)
    fixed, w = [], None
    for t, link, v in zip(out, links, velocity, strict=True):
        w_parent = w
        w = vadd(w, vscale(mul(link.spin, v), link.axis))
        slide = vscale(mul(link.slide, v), link.axis)
        to_next = dual_vec(link.to_next, vadd(cross(w_parent, link.to_next), slide), zero)
        fixed.append(replace(t, to_next=to_next, to_com=vadd(to_next, t.next_to_com)))
    return fixed


def frozen_inertia_rule(links, velocity, zero):
    """The rigid-body rule, except that inertia tensors do not turn with their links."""
    out = rigid_body_rule(links, velocity, zero)
    return [
        replace(t, inertia=dual_mat(link.inertia, None, zero)) for t, link in zip(out, links, strict=True)
    ]


@pytest.mark.parametrize("rule", [frozen_axes_rule, parent_points_rule])
@pytest.mark.parametrize("joints", ["RRR", "RPR", "PRP", "RHR", "HPH"])
def test_a_broken_derivative_rule_makes_every_variant_fail(rule, joints):
    assert verify_variants(joints=joints).passing  # the sound rule passes some variants
    broken = verify_variants(joints=joints, derivative_rule=rule)
    assert broken.passing == []
    assert all(r.witness is not None for r in broken.variants)
    assert verify_variants(joints=joints, engine="exact", derivative_rule=rule).passing == []


def test_frozen_inertia_rule_is_matched_by_exactly_one_variant():
    """With inertia tensors that do not turn, only ``1111`` passes.

    Its gyroscopic factor ``w_a x (I w) = -[I w]x w_a`` is antisymmetric, so it
    adds nothing to ``C* + C*^T``: just what an Mdot without the inertia rate
    asks for.  ``0001``'s factor ``w x (I w_a)`` gives ``[w]x I - I [w]x``,
    the inertia rate itself.  The check tells the two rules apart exactly.
    """
    assert verify_variants(dof=3, derivative_rule=frozen_inertia_rule).passing == ["1111"]


# --- the formulations against the numeric code ------------------------------------------------


class _Given:
    """The world formulation's variables set to given floats (so the numeric API can judge it)."""

    zero = 0.0

    def __init__(self, values):
        self._values = values

    def values(self, variables):
        return {v.name: self._values[v.name] for v in variables}


def _world_values(robot, q, qd):
    """World-frame axes, points, centres of mass and inertias of ``robot`` at ``q``."""
    poses = link_poses(robot, q)
    constants = chain_constants(robot)
    values = {}
    for k, jc in enumerate(constants):
        i, w = k + 1, poses.rotations[k]
        slide = jc.slide * q[k] * jc.axis
        if jc.kind.pitched:
            values[f"h{i}"] = float(jc.slide)
        tip = (
            poses.joint_points[k + 1]
            if k + 1 < robot.dof
            else poses.joint_points[k] + w @ (jc.to_next + slide)
        )
        r, b = tip - poses.joint_points[k], w @ jc.next_to_com
        inertia = w @ jc.inertia @ w.T
        for c, x, y, z in zip("xyz", poses.axes[k], r, b, strict=True):
            values[f"z{i}{c}"], values[f"r{i}{c}"], values[f"b{i}{c}"] = float(x), float(y), float(z)
        for f, (a, bb) in zip(
            ("xx", "yy", "zz", "xy", "xz", "yz"),
            ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)),
            strict=True,
        ):
            values[f"I{i}{f}"] = float(inertia[a, bb])
        values[f"m{i}"] = jc.mass
        values[f"qd{i}"], values[f"qdd{i}"] = float(qd[k]), 0.0
    return values


@pytest.mark.parametrize("helical", [False, True])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_world_formulation_and_rigid_body_rule_match_the_numeric_api(seed, helical):
    """M, Mdot (rigid-body rule) and C* of world-frame terms equal the moving-frame numeric code."""
    rng = np.random.default_rng(seed)
    robot = random_robot(rng, 4, rotors=False, helical=helical)
    while helical and "H" not in robot.joint_types:
        robot = random_robot(rng, 4, rotors=False, helical=helical)
    q, qd = rng.uniform(-np.pi, np.pi, 4), rng.uniform(-2, 2, 4)
    problem = WorldChain(robot.joint_types).build(_Given(_world_values(robot, q, qd)))
    units = [[1.0 if k == j else None for k in range(4)] for j in range(4)]
    dual_terms = problem.dual_terms(problem.qd)
    cols = [ne_star_sweep(dual_terms, None, None, e) for e in units]
    m = np.array([[real(x) or 0.0 for x in col] for col in cols]).T
    mdot = np.array([[eps(x) or 0.0 for x in col] for col in cols]).T
    scale = np.abs(symne.mass_matrix_derivative(robot, q, qd)).max()
    np.testing.assert_allclose(m, symne.mass_matrix(robot, q), atol=1e-12)
    np.testing.assert_allclose(mdot, symne.mass_matrix_derivative(robot, q, qd), atol=1e-12 * scale)
    for v in ("0001", "0110"):
        columns = [ne_star_sweep(problem.terms, problem.qd, e, None, v) for e in units]
        c = np.array([[0.0 if x is None else x for x in col] for col in columns]).T
        np.testing.assert_allclose(c, symne.coriolis_matrix(robot, q, qd, v), atol=1e-12 * scale)


def test_dh_link_terms_mirror_kinematics():
    rng = np.random.default_rng(7)
    robot = random_robot(rng, 6, placements=("dh",), rotors=False, helical=True)
    assert set(robot.joint_types) == {"R", "P", "H"}
    q = rng.uniform(-np.pi, np.pi, 6)
    expected = link_terms(chain_constants(robot), q, np.cos(q), np.sin(q))
    for joint, qi, want in zip(robot.joints, q, expected, strict=True):
        p, (spin, slide) = joint.placement, joint.subspace
        theta = p.theta + spin * qi
        d = p.d + slide * qi
        com = tuple(float(x) for x in joint.link.com)
        weights = joint.kind.weights(joint.pitch)
        got = dh_link_terms(
            np.cos(p.alpha), np.sin(p.alpha), p.a, d, np.cos(theta), np.sin(theta), weights, com, 1, None
        )
        zero = lambda x: 0.0 if x is None else x  # noqa: E731
        np.testing.assert_allclose(
            [[zero(x) for x in row] for row in got.rotation],
            [[zero(x) for x in row] for row in want.rotation],
            atol=1e-12,
        )
        for f in ("axis", "to_next", "next_to_com", "to_com"):
            np.testing.assert_allclose(
                [zero(x) for x in getattr(got, f)], [zero(x) for x in getattr(want, f)], atol=1e-12
            )


@pytest.mark.parametrize("seed", [0, 3])
def test_exact_reading_of_constants_matches_float_reading(seed):
    robot = random_robot(np.random.default_rng(seed), 4)
    exact = exact_constants(robot)
    for got, want in zip(exact.joints, chain_constants(robot), strict=True):
        for mine, theirs in (("r_const", "r_const"), ("r_cos", "r_cos"), ("r_sin", "r_sin")):
            np.testing.assert_allclose(
                np.array(getattr(got, mine), dtype=float), getattr(want, theirs), atol=1e-12
            )
        for f in ("axis", "to_next", "next_to_com", "to_com", "inertia"):
            np.testing.assert_allclose(np.array(getattr(got, f), dtype=float), getattr(want, f), atol=1e-12)
        assert float(got.mass) == want.mass and abs(float(got.rotor) - want.rotor) < 1e-12
    # Random angles cannot be read exactly: the reading says so, within float precision.
    assert not exact.exact and exact.max_deviation < 1e-12 and exact.notes


def test_exact_robot_reading_is_exact_for_right_angles_and_decimals():
    exact = exact_constants(symne.load_robot("lwr3"))
    assert exact.exact and exact.notes == ()
    from fractions import Fraction

    assert exact.joints[0].to_next == (Fraction(0), Fraction(1, 5), Fraction(0))  # d1 = L = 0.2 along z0 = y1


# --- concrete robots --------------------------------------------------------------------------


def test_robot_lwr3_exact_and_symbolic():
    lwr3 = symne.load_robot("lwr3")
    exact = verify_variants(robot=lwr3, engine="exact")
    symbolic = verify_variants(robot=lwr3)
    for report in (exact, symbolic):
        assert report.passing == PASSING and report.consistent and not report.planar
        assert report.robot["name"] == "lwr3" and report.robot["exact"]
        assert [report.result(v).equals_christoffel for v in PAPER] == [False, False]


# --- degree bounds and arguments --------------------------------------------------------------


def test_degree_bound_bounds_the_true_degree():
    chain = WorldChain("RRR")
    bound_alg = DegreeAlgebra(chain.variables())
    bounds = analyse(chain.build(bound_alg), bound_alg, variants=["0000"])
    poly = PolyAlgebra(chain.variables())
    problem = chain.build(poly)
    units = poly.units(3)
    cols = [ne_star_sweep(problem.dual_terms(problem.qd), None, None, e) for e in units]
    c = [ne_star_sweep(problem.terms, problem.qd, e, None, "0000") for e in units]
    residual = [eps(cols[j][i]) - c[j][i] - c[i][j] for i in range(3) for j in range(3)]
    true_degree = max(x.total_degree() for x in residual)
    assert 0 < true_degree <= bounds.variants["0000"]["skew"].bounds[0] == 7


def test_prime_field_residues_of_rationals():
    from fractions import Fraction

    alg = PrimeFieldAlgebra(trials=3, seed=1)
    third = alg.const(Fraction(1, 3))
    assert ((third * 3).v == 1).all()
    assert len(set(alg.primes)) == 3 and all(p % 4 == 3 and p < 2**31 for p in alg.primes)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"dof": 0}, "dof"),
        ({"joints": "RXR"}, "joints"),
        ({"dof": 3, "joints": "RR"}, "does not match"),
        ({"dof": 3, "engine": "numeric"}, "engine"),
        ({"dof": 3, "formulation": "urdf"}, "formulation"),
        ({"dof": 3, "formulation": "dh", "planar": True}, "planar"),
        ({"dof": 3, "jobs": 0}, "jobs"),
        ({"dof": 3, "engine": "exact", "trials": 0}, "trials"),
        ({}, "dof"),
    ],
)
def test_bad_arguments_are_one_line_value_errors(kwargs, message):
    with pytest.raises(ValueError, match=message) as info:
        verify_variants(**kwargs)
    assert "\n" not in str(info.value)


def test_robot_excludes_chain_arguments():
    with pytest.raises(ValueError, match="not both"):
        verify_variants(3, robot=symne.load_robot("puma560"))
    with pytest.raises(ValueError, match="formulation"):
        verify_variants(robot=symne.load_robot("puma560"), formulation="dh")


def test_dh_chain_prefix_and_variables():
    chain = DHChain("RPR")
    names = [v.name for v in chain.prefix(2, "mass").variables()]
    assert "m2" not in names and "g2x" in names and "st2" in names and "I1xx" not in names


def test_progress_is_reported_for_every_problem_and_variant():
    calls = []
    report = verify_variants(joints="RPR", variants=["0001", "0100"], progress=lambda *a: calls.append(a))
    from symne.verify.engines import cost

    total = calls[0][0]
    problems = [(k, part) for k in (1, 2, 3) for part in ("mass", "inertia")]
    assert report.tasks == 6 and total == sum(cost(key) for key in problems) * (1 + 2)  # units of time
    assert len(calls) == 1 + report.tasks * (1 + 2)  # a step for each problem's common part and variant
    assert sum(step for _, step in calls[1:]) == total
    assert [r.variant for r in report.variants] == ["0001", "0100"] and report.passing == ["0001"]


def test_sympy_polynomials_reduce_circle_relations_like_flint():
    """DH rows and a concrete robot: flint and SymPy reduce modulo cos^2 + sin^2 = 1 to the same verdicts."""
    for kwargs in ({"joints": "RP", "formulation": "dh"}, {"robot": symne.load_robot("stanford")}):
        flint_report = verify_variants(**kwargs)
        sympy_report = verify_variants(polynomials="sympy", **kwargs)
        assert sympy_report.passing == flint_report.passing and sympy_report.consistent
        assert [r.equals_christoffel for r in sympy_report.variants] == [
            r.equals_christoffel for r in flint_report.variants
        ]


def test_backend_is_the_old_name_of_polynomials_and_still_works():
    """Scripts written against ``backend=`` keep running: same choice, same report field."""
    old = verify_variants(joints="RR", backend="sympy", variants=["0001"])
    assert old.polynomials == old.backend == "sympy" and old.to_dict()["backend"] == "sympy"
    assert verify_variants(joints="RR", backend="sympy", polynomials="sympy", variants=["0001"]).passing == [
        "0001"
    ]
    with pytest.raises(
        symne.ArgumentError, match="polynomials: 'flint' and its old name backend='sympy' disagree"
    ):
        verify_variants(joints="RR", polynomials="flint", backend="sympy")
    with pytest.raises(symne.ArgumentError, match="backend: expected one of flint, sympy, got 'maple'"):
        verify_variants(joints="RR", backend="maple")
    with pytest.raises(symne.ArgumentError, match="polynomials: expected one of flint, sympy, got 'maple'"):
        verify_variants(joints="RR", polynomials="maple")
