"""The core identities of NE* on random spatial robots, and the same recursion on other scalar types.

Most identities here run ``ne_star_sweep`` on both sides (``C* qd`` against
the standard NE, ``rnea = M qdd + c + g``, the skew-consistency of ``C*``
against the dual-number ``Mdot``), so they prove the identities between
symne's routes, not that the recursion is right: a wrong moment equation or a
dropped rotor term moves both sides together.  The oracles that share no code
with symne are in tests/test_lagrangian.py (the Lagrangian), test_pinocchio.py
and test_toolbox.py.  Other independent routes here: ``Mdot`` against finite
differences and SymPy's derivative, batches against single states.  Planar robots make every variant look
skew-consistent, so the variant tests use spatial geometry and the planar case
is tested as the degenerate case it is.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from conftest import planar_robot, random_robot, random_state, rel_err, seeds, spatial_robots
from hypothesis import given
from hypothesis import strategies as st

import symne
from symne import DH, Inertia, Joint, Link, Robot, Variant
from symne.dual import Dual, eps_part, real_part
from symne.link_terms import chain_constants, link_terms
from symne.recursion import ne_star_sweep

ALL_VARIANTS = Variant.all()
SKEW = [Variant("0001"), Variant("1110")]
NOT_SKEW = [v for v in ALL_VARIANTS if v not in SKEW]

# Round-off of the identities on O(1) robots is ~1e-14; the other 14 variants
# miss by 1e-3 or more on spatial chains of four or more revolute joints.
EXACT = 1e-12
VIOLATION = 1e-6


def _base_acceleration(robot):
    return tuple(-g for g in robot.gravity)


# --- identities that hold for every variant ------------------------------------------


@given(spatial_robots())
def test_ne_star_with_qd_a_equal_qd_is_the_standard_ne(case):
    """NE*(qd, qd) = NE: both sides are ne_star_sweep (the oracle is tests/test_lagrangian.py)."""
    robot, rng = case
    s = random_state(rng, robot)
    reference = symne.rnea(robot, s["q"], s["qd"], s["qdd"])
    assert np.linalg.norm(reference) > 0
    for v in ALL_VARIANTS:
        u = symne.ne_star(robot, s["q"], s["qd"], s["qd"], s["qdd"], variant=v)
        assert rel_err(u, reference) < EXACT, v


@given(spatial_robots())
def test_inverse_dynamics_is_m_qdd_plus_c_plus_g(case):
    """rnea = M qdd + c + g: every term is ne_star_sweep, so this checks the routes agree, not the physics."""
    robot, rng = case
    s = random_state(rng, robot)
    q, qd, qdd = s["q"], s["qd"], s["qdd"]
    m = symne.mass_matrix(robot, q)
    c = symne.coriolis_vector(robot, q, qd)
    g = symne.gravity_torques(robot, q)
    assert rel_err(symne.rnea(robot, q, qd, qdd), m @ qdd + c + g) < EXACT
    assert rel_err(symne.rnea(robot, q, qd, qdd, gravity=False), m @ qdd + c) < EXACT
    assert rel_err(symne.momentum(robot, q, qd), m @ qd) < EXACT
    assert rel_err(symne.ne_star(robot, q, 0 * qd, 0 * qd, 0 * qdd), g) < EXACT


@given(spatial_robots())
def test_coriolis_matrix_times_qd_is_c_for_every_variant(case):
    """C* qd = c: columns of C* and c both come from ne_star_sweep."""
    robot, rng = case
    s = random_state(rng, robot)
    c = symne.coriolis_vector(robot, s["q"], s["qd"])
    assert np.linalg.norm(c) > 0
    for v in ALL_VARIANTS:
        cmat = symne.coriolis_matrix(robot, s["q"], s["qd"], variant=v)
        assert rel_err(cmat @ s["qd"], c) < EXACT, v


@given(spatial_robots())
def test_passivity_torque_is_m_qdd_r_plus_c_star_qd_r_plus_g(case):
    """The passivity torque against M, C* and g: ne_star_sweep on both sides."""
    robot, rng = case
    s = random_state(rng, robot)
    q, qd, qd_r, qdd_r = s["q"], s["qd"], s["qd_a"], s["qdd"]
    m = symne.mass_matrix(robot, q)
    g = symne.gravity_torques(robot, q)
    for v in ALL_VARIANTS:
        cmat = symne.coriolis_matrix(robot, q, qd, variant=v)
        expected = m @ qdd_r + cmat @ qd_r + g
        assert rel_err(symne.passivity_torque(robot, q, qd, qd_r, qdd_r, variant=v), expected) < EXACT, v


@given(spatial_robots())
def test_swapping_the_two_velocities_maps_a_variant_to_its_dual(case):
    # C_v(q, qd) qd_a = C_dual(v)(q, qd_a) qd; for the pair that matters,
    # C_1110(qd) qd_a = C_0001(qd_a) qd.
    robot, rng = case
    s = random_state(rng, robot)
    q, qd, qd_a = s["q"], s["qd"], s["qd_a"]
    for v in ALL_VARIANTS:
        left = symne.coriolis_matrix(robot, q, qd, variant=v) @ qd_a
        right = symne.coriolis_matrix(robot, q, qd_a, variant=v.dual()) @ qd
        assert rel_err(left, right) < EXACT, v
    assert Variant("1110").dual() == Variant("0001")


# --- the inertia matrix ------------------------------------------------------------------


@given(spatial_robots())
def test_mass_matrix_is_symmetric_positive_definite(case):
    robot, rng = case
    m = symne.mass_matrix(robot, random_state(rng, robot)["q"])
    assert rel_err(m, m.T) < EXACT
    assert np.linalg.eigvalsh(m)[0] > 0


@given(spatial_robots())
def test_rotor_inertia_adds_to_the_diagonal_and_changes_no_coriolis_term(case):
    robot, rng = case
    s = random_state(rng, robot)
    bare = Robot(
        robot.name,
        [Joint(j.name, j.type, j.placement, j.link) for j in robot.joints],
        gravity=robot.gravity,
    )
    reflected = np.array([j.gear_ratio**2 * j.rotor_inertia for j in robot.joints])
    assert np.all(reflected > 0)
    delta = symne.mass_matrix(robot, s["q"]) - symne.mass_matrix(bare, s["q"])
    assert rel_err(delta, np.diag(reflected)) < 1e-10
    for name in ("coriolis_vector", "coriolis_transpose_qd", "mass_matrix_derivative"):
        f = getattr(symne, name)
        assert rel_err(f(robot, s["q"], s["qd"]), f(bare, s["q"], s["qd"])) < EXACT, name


@given(spatial_robots())
def test_mass_matrix_derivative_matches_central_differences(case):
    robot, rng = case
    s = random_state(rng, robot)
    q, qd = s["q"], s["qd"]
    h = 1e-6
    fd = (symne.mass_matrix(robot, q + h * qd) - symne.mass_matrix(robot, q - h * qd)) / (2 * h)
    mdot = symne.mass_matrix_derivative(robot, q, qd)
    assert rel_err(mdot, fd) < 1e-7
    assert np.linalg.norm(mdot) > 0


# --- skew-consistency: exactly two variants ------------------------------------------


@given(spatial_robots())
def test_mdot_is_c_star_plus_transpose_for_0001_and_1110(case):
    """Mdot = C* + C*^T: the dual-number Mdot and C* are both ne_star_sweep (the Lagrangian's Mdot in
    tests/test_lagrangian.py is the independent side)."""
    # Prismatic joints, general origins and rotors included.
    robot, rng = case
    s = random_state(rng, robot)
    mdot = symne.mass_matrix_derivative(robot, s["q"], s["qd"])
    for v in SKEW:
        cmat = symne.coriolis_matrix(robot, s["q"], s["qd"], variant=v)
        assert rel_err(cmat + cmat.T, mdot) < EXACT, v


@given(spatial_robots(min_dof=4, prismatic=False))
def test_the_other_14_variants_clearly_violate_skew_consistency(case):
    # Four or more revolute joints: with fewer, a chain's first link (whose
    # two velocities are parallel) and an on-axis next joint can hide a bit.
    robot, rng = case
    s = random_state(rng, robot)
    mdot = symne.mass_matrix_derivative(robot, s["q"], s["qd"])
    for v in NOT_SKEW:
        cmat = symne.coriolis_matrix(robot, s["q"], s["qd"], variant=v)
        assert rel_err(cmat + cmat.T, mdot) > VIOLATION, v


@given(st.integers(2, 6), seeds)
def test_planar_robots_make_every_variant_pass(dof, seed):
    # The degenerate case: all axes parallel, so w and w_a are parallel too
    # and every choice of factors gives the same C*.
    rng = np.random.default_rng(seed)
    robot = planar_robot(rng, dof)
    s = random_state(rng, robot)
    mdot = symne.mass_matrix_derivative(robot, s["q"], s["qd"])
    assert np.linalg.norm(mdot) > 0
    reference = symne.coriolis_matrix(robot, s["q"], s["qd"])
    for v in ALL_VARIANTS:
        cmat = symne.coriolis_matrix(robot, s["q"], s["qd"], variant=v)
        assert rel_err(cmat + cmat.T, mdot) < EXACT, v
        assert rel_err(cmat, reference) < EXACT, v


# --- C^T qd ------------------------------------------------------------------------


@given(spatial_robots())
def test_coriolis_transpose_qd_methods_agree_with_the_matrices(case):
    """The O(N) and the paper's C^T qd against C*^T qd: three routes, all through ne_star_sweep."""
    robot, rng = case
    s = random_state(rng, robot)
    q, qd = s["q"], s["qd"]
    dual = symne.coriolis_transpose_qd(robot, q, qd, method="dual")
    assert np.linalg.norm(dual) > 0
    for v in SKEW:
        sweeps = symne.coriolis_transpose_qd(robot, q, qd, method="sweeps", variant=v)
        assert rel_err(sweeps, dual) < EXACT, v
        assert rel_err(symne.coriolis_matrix(robot, q, qd, variant=v).T @ qd, dual) < EXACT, v
    mdot_qd = symne.mass_matrix_derivative(robot, q, qd) @ qd
    assert rel_err(dual, mdot_qd - symne.coriolis_vector(robot, q, qd)) < EXACT


def test_coriolis_transpose_qd_rejects_an_unknown_method():
    robot = random_robot(np.random.default_rng(0), 3)
    with pytest.raises(ValueError, match="method: expected 'dual' or 'sweeps'"):
        symne.coriolis_transpose_qd(robot, np.zeros(3), np.zeros(3), method="fast")


# --- batches -----------------------------------------------------------------------

BATCH_FUNCTIONS = {
    "ne_star": ("q", "qd", "qd_a", "qdd"),
    "rnea": ("q", "qd", "qdd"),
    "mass_matrix": ("q",),
    "mass_matrix_derivative": ("q", "qd"),
    "gravity_torques": ("q",),
    "coriolis_vector": ("q", "qd"),
    "coriolis_matrix": ("q", "qd"),
    "momentum": ("q", "qd"),
    "coriolis_transpose_qd": ("q", "qd"),
    "passivity_torque": ("q", "qd", "qd_a", "qdd"),
}


@pytest.mark.parametrize("name", sorted(BATCH_FUNCTIONS))
@given(spatial_robots(max_dof=5))
def test_batch_results_equal_per_state_results(name, case):
    robot, rng = case
    f = getattr(symne, name)
    args = BATCH_FUNCTIONS[name]
    s = random_state(rng, robot, batch=(2, 3))
    batched = f(robot, *(s[a] for a in args))
    assert batched.shape[:2] == (2, 3)
    for i in range(2):
        for j in range(3):
            single = f(robot, *(s[a][i, j] for a in args))
            assert rel_err(batched[i, j], single) < EXACT
    # A single configuration broadcasts against a batch of velocities.
    if len(args) > 1:
        mixed = f(robot, s["q"][0, 0], *(s[a][0] for a in args[1:]))
        for j in range(3):
            assert rel_err(mixed[j], f(robot, s["q"][0, 0], *(s[a][0, j] for a in args[1:]))) < EXACT


def test_large_batch_equals_per_state_results():
    # Large enough for any chunking of the batch to split it unevenly.
    rng = np.random.default_rng(7)
    robot = random_robot(rng, 6)
    s = random_state(rng, robot, batch=(20001,))
    for name in ("coriolis_transpose_qd", "rnea", "coriolis_vector"):
        f = getattr(symne, name)
        args = BATCH_FUNCTIONS[name]
        batched = f(robot, *(s[a] for a in args))
        for k in (0, 8191, 8192, 16384, 20000):
            assert rel_err(batched[k], f(robot, *(s[a][k] for a in args))) < EXACT, (name, k)


def test_a_state_gives_the_same_bits_alone_and_in_a_batch():
    # Streaming and batched momentum observers rely on this: chunking and the
    # trig of a batch must not change a single bit of any state's result.
    rng = np.random.default_rng(23)
    robot = random_robot(rng, 6)
    s = random_state(rng, robot, batch=(9000,))
    for name in ("coriolis_transpose_qd", "rnea", "momentum", "gravity_torques", "mass_matrix_derivative"):
        f = getattr(symne, name)
        args = BATCH_FUNCTIONS[name]
        batched = f(robot, *(s[a] for a in args))
        for k in (0, 4321, 8191, 8192, 8999):
            np.testing.assert_array_equal(batched[k], f(robot, *(s[a][k] for a in args)), err_msg=name)


def test_batches_are_accurate_at_special_and_large_angles():
    # Batches and single states take cos and sin by different routes.
    rng = np.random.default_rng(17)
    robot = random_robot(rng, 4, prismatic=False)
    angles = [0.0, np.pi, -np.pi, np.pi / 2, -np.pi / 2, np.nextafter(np.pi, 0), 3 * np.pi, 1e-300, 1234.5]
    q = np.array([[a, -a, 0.5 * a, a + 0.1] for a in angles])
    qd = rng.uniform(-2, 2, q.shape)
    for name in ("mass_matrix", "gravity_torques", "coriolis_transpose_qd", "mass_matrix_derivative"):
        f = getattr(symne, name)
        args = (q,) if name in ("mass_matrix", "gravity_torques") else (q, qd)
        batched = f(robot, *args)
        assert np.all(np.isfinite(batched)), name
        for k in range(len(angles)):
            assert rel_err(batched[k], f(robot, *(a[k] for a in args))) < EXACT, (name, angles[k])


# --- bad arrays --------------------------------------------------------------------


@pytest.fixture(scope="module")
def robot3():
    return random_robot(np.random.default_rng(3), 3)


@pytest.mark.parametrize(
    "value, message",
    [
        (np.zeros(4), r"q: expected shape \(N,\) or \(\.\.\., N\) with N = 3 joints .*got shape \(4,\)"),
        (np.zeros((2, 2)), r"q: expected shape .*N = 3.*got shape \(2, 2\)"),
        (1.0, r"q: expected shape .*got shape \(\)"),
        (np.array([0.0, np.nan, 0.0]), r"q: expected finite values"),
        (np.array([[0.0, 0.0, np.inf]]), r"q: expected finite values"),
        (["a", "b", "c"], r"q: expected an array of numbers"),
        (object(), r"q: expected an array of numbers"),
        ([1.0, [2.0], 3.0], r"q: expected an array of numbers"),
    ],
)
def test_bad_arrays_give_a_clear_value_error(robot3, value, message):
    with pytest.raises(ValueError, match=message):
        symne.mass_matrix(robot3, value)
    with pytest.raises(ValueError, match=message):
        symne.rnea(robot3, value, np.zeros(3), np.zeros(3))


def test_the_error_names_the_bad_argument(robot3):
    good = np.zeros(3)
    with pytest.raises(ValueError, match=r"^qd_a: expected finite values"):
        symne.ne_star(robot3, good, good, [0.0, float("nan"), 0.0], good)
    with pytest.raises(ValueError, match=r"^qdd: expected shape"):
        symne.passivity_torque(robot3, good, good, good, np.zeros(5))


def test_batches_that_do_not_broadcast_are_rejected(robot3):
    with pytest.raises(ValueError, match=r"do not broadcast together: q \(4, 3\), qd \(5, 3\)"):
        symne.coriolis_vector(robot3, np.zeros((4, 3)), np.zeros((5, 3)))


def test_bad_variant_and_robot_are_rejected(robot3):
    z = np.zeros(3)
    with pytest.raises(ValueError, match="variant: expected four bits"):
        symne.coriolis_matrix(robot3, z, z, variant="012")
    with pytest.raises(TypeError, match="robot: expected a symne Robot"):
        symne.mass_matrix("lwr3", z)


# --- other scalar types, same recursion --------------------------------------------


def _small_spatial_robot(rng, dof):
    return random_robot(rng, dof, placements=("dh", "origin"), prismatic=True)


@pytest.mark.parametrize("dof, seed", [(2, 1), (3, 2)])
def test_sympy_symbols_through_the_recursion_equal_the_float_result(dof, seed):
    # Symbolic q (numeric velocities keep the expressions small): the sweep
    # builds SymPy expressions in cos q_i, sin q_i; substituted, they are the
    # float result.
    sp = pytest.importorskip("sympy")
    rng = np.random.default_rng(seed)
    robot = _small_spatial_robot(rng, dof)
    q = sp.symbols(f"q1:{dof + 1}")
    terms = link_terms(
        chain_constants(robot), q, [sp.cos(x) for x in q], [sp.sin(x) for x in q], convert=sp.Float
    )
    s = random_state(rng, robot)
    at = {x: sp.Float(v) for x, v in zip(q, s["q"], strict=True)}
    qd, qd_a, qdd = (list(map(sp.Float, s[k])) for k in ("qd", "qd_a", "qdd"))
    for v in ("0001", "1110", "0110"):
        symbolic = ne_star_sweep(terms, qd, qd_a, qdd, v, _base_acceleration(robot))
        assert all(isinstance(u, sp.Expr) and u.free_symbols for u in symbolic)
        numeric = np.array([float(u.xreplace(at)) for u in symbolic])
        expected = symne.ne_star(robot, s["q"], s["qd"], s["qd_a"], s["qdd"], variant=v)
        assert rel_err(numeric, expected) < 1e-12, v


def test_dual_mdot_equals_the_symbolic_derivative_of_m():
    # Two routes to Mdot: symne's dual numbers, and SymPy's d/dq of the
    # symbolic M (itself from the recursion on SymPy scalars) times qd.
    sp = pytest.importorskip("sympy")
    rng = np.random.default_rng(5)
    robot = _small_spatial_robot(rng, 3)
    n = robot.dof
    q = sp.symbols(f"q1:{n + 1}")
    terms = link_terms(
        chain_constants(robot), q, [sp.cos(x) for x in q], [sp.sin(x) for x in q], convert=sp.Float
    )
    m_sym = sp.Matrix(
        n, n, lambda i, j: ne_star_sweep(terms, None, None, [1 if k == j else None for k in range(n)])[i] or 0
    )
    s = random_state(rng, robot)
    # d/dt M(q0 + t qd) at t = 0: one derivative per entry instead of N.
    t = sp.Symbol("t")
    path = {x: sp.Float(x0) + sp.Float(v) * t for x, x0, v in zip(q, s["q"], s["qd"], strict=True)}
    m_path = m_sym.xreplace(path)
    expected = np.array(m_path.diff(t).xreplace({t: 0}).tolist(), dtype=float)
    assert np.linalg.norm(expected) > 0
    assert rel_err(symne.mass_matrix_derivative(robot, s["q"], s["qd"]), expected) < 1e-12
    m_value = np.array(m_path.xreplace({t: 0}).tolist(), dtype=float)
    assert rel_err(symne.mass_matrix(robot, s["q"]), m_value) < 1e-12


def test_dual_numbers_carry_the_value_and_the_exact_derivative():
    # The recursion on Dual scalars: real parts are the plain sweep, eps parts
    # the derivative along qd (compared with central differences of p = M v).
    rng = np.random.default_rng(11)
    robot = random_robot(rng, 5)
    s = random_state(rng, robot)
    q, qd, v = s["q"], s["qd"], s["qd_a"]
    consts = chain_constants(robot)
    terms = link_terms(
        consts,
        [Dual(x, w) for x, w in zip(q, qd, strict=True)],
        [Dual(math.cos(x), -math.sin(x) * w) for x, w in zip(q, qd, strict=True)],
        [Dual(math.sin(x), math.cos(x) * w) for x, w in zip(q, qd, strict=True)],
    )
    out = ne_star_sweep(terms, None, None, list(v))
    value = np.array([real_part(u) for u in out])
    derivative = np.array([eps_part(u) for u in out])
    assert rel_err(value, symne.momentum(robot, q, v)) < EXACT
    h = 1e-6
    fd = (symne.momentum(robot, q + h * qd, v) - symne.momentum(robot, q - h * qd, v)) / (2 * h)
    assert rel_err(derivative, fd) < 1e-7
    assert rel_err(derivative, symne.mass_matrix_derivative(robot, q, qd) @ v) < EXACT


# Pythagorean triples: cos q and sin q both rational, with cos^2 + sin^2 = 1 exactly.
_TRIPLES = [(3, 4, 5), (5, 12, 13), (8, 15, 17), (7, 24, 25), (20, 21, 29), (12, 35, 37)]


def _rational_dh_robot(rng, dof):
    """Spatial DH robot whose joint frames are exactly orthogonal in rationals.

    alpha in {+-pi/2} and theta = 0 snap to exact 0 and +-1 entries; lengths,
    masses and inertias are arbitrary floats (taken as exact binary rationals),
    and the rotated inertial frames need only a symmetric tensor, not an
    orthogonal rotation.
    """
    joints = []
    for i in range(dof):
        mass = float(rng.uniform(0.5, 5.0))
        x, y, z = mass * rng.uniform(0.002, 0.05, 3)
        joints.append(
            Joint(
                f"j{i + 1}",
                "revolute",
                DH(
                    alpha=float(rng.choice([-np.pi / 2, np.pi / 2])),
                    a=float(rng.uniform(-0.3, 0.3)),
                    d=float(rng.uniform(-0.3, 0.3)),
                ),
                Link(
                    f"link{i + 1}",
                    mass,
                    com=tuple(float(c) for c in rng.uniform(-0.15, 0.15, 3)),
                    inertia=Inertia(y + z, x + z, x + y, *(0.1 * rng.uniform(-1, 1, 3) * min(x, y, z))),
                    inertia_rpy=tuple(float(a) for a in rng.uniform(-np.pi, np.pi, 3)),
                ),
                rotor_inertia=1e-4,
                gear_ratio=100.0,
            )
        )
    return Robot(f"rational{dof}", joints)


def _rational_state(rng, dof):
    cos, sin = [], []
    for _ in range(dof):
        a, b, c = _TRIPLES[int(rng.integers(len(_TRIPLES)))]
        sa, sb = rng.choice([-1, 1], 2)
        if rng.uniform() < 0.5:
            a, b = b, a
        cos.append(Fraction(int(sa) * a, c))
        sin.append(Fraction(int(sb) * b, c))
    qd = [Fraction(int(k), 7) for k in rng.integers(-20, 21, dof)]
    return cos, sin, qd


def test_exact_rationals_give_exact_skew_consistency_for_exactly_two_variants():
    # Exact arithmetic: Mdot (dual numbers over Fractions) equals C* + C*^T
    # with ==, no tolerance, for 0001 and 1110; every other variant misses.
    rng = np.random.default_rng(2009)
    dof = 4
    robot = _rational_dh_robot(rng, dof)
    cos, sin, qd = _rational_state(rng, dof)
    assert all(c * c + s * s == 1 for c, s in zip(cos, sin, strict=True))
    consts = chain_constants(robot)
    terms = link_terms(consts, [None] * dof, cos, sin, convert=Fraction)
    dual_terms = link_terms(
        consts,
        [None] * dof,
        [Dual(c, -s * w) for c, s, w in zip(cos, sin, qd, strict=True)],
        [Dual(s, c * w) for c, s, w in zip(cos, sin, qd, strict=True)],
        convert=Fraction,
    )

    def unit(j):
        return [1 if k == j else None for k in range(dof)]

    def matrix(columns):
        return [[(col[i] if col[i] is not None else 0) for col in columns] for i in range(dof)]

    def derivative(u):  # entries that do not depend on q come out as plain Fractions
        return u.eps if isinstance(u, Dual) else 0

    mdot = matrix(
        [[derivative(u) for u in ne_star_sweep(dual_terms, None, None, unit(j))] for j in range(dof)]
    )
    assert all(isinstance(x, (Fraction, int)) for row in mdot for x in row)
    assert any(x != 0 for row in mdot for x in row)
    c_vec = ne_star_sweep(terms, qd, qd, None)
    for v in ALL_VARIANTS:
        cmat = matrix([ne_star_sweep(terms, qd, unit(j), None, v) for j in range(dof)])
        # C* qd = c exactly, for every variant.
        assert [sum(cmat[i][j] * qd[j] for j in range(dof)) for i in range(dof)] == c_vec, v
        residual = [[mdot[i][j] - cmat[i][j] - cmat[j][i] for j in range(dof)] for i in range(dof)]
        exact_zero = all(x == 0 for row in residual for x in row)
        assert exact_zero == (v in SKEW), v


def test_exact_rationals_agree_with_the_float_recursion():
    rng = np.random.default_rng(31)
    dof = 4
    robot = _rational_dh_robot(rng, dof)
    cos, sin, qd = _rational_state(rng, dof)
    q = np.array([math.atan2(float(s), float(c)) for c, s in zip(cos, sin, strict=True)])
    qdd = [Fraction(int(k), 3) for k in rng.integers(-9, 10, dof)]
    terms = link_terms(chain_constants(robot), [None] * dof, cos, sin, convert=Fraction)
    base = tuple(Fraction(-g) for g in robot.gravity)
    exact = ne_star_sweep(terms, qd, qd, qdd, "0001", base)
    assert all(isinstance(u, Fraction) for u in exact)
    floats = symne.rnea(robot, q, np.array(qd, dtype=float), np.array(qdd, dtype=float))
    assert rel_err(np.array(exact, dtype=float), floats) < 1e-13
