"""Generated code against the numeric API: lwr3 (the committed package), puma560 and a URDF arm.

Every generated function, in both backends, is compared with an independent
numeric path on 1000 random states, to 1e-12 relative to the largest entry of
the reference: ``symne``'s numeric API (the recursion on floats) for the NE*
terms, and for the Christoffel matrix its definition evaluated with exact
derivatives of ``M`` (dual numbers, ``symne.mass_matrix_derivative`` along each
unit vector).  Both generated Coriolis matrices must satisfy ``Mdot = C + C^T``.

The C backends are built once per session into a temporary build directory;
the packages of puma560 and the URDF arm are generated once per session.
"""

from __future__ import annotations

import importlib
import importlib.util
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import random_robot, random_state, rel_err

import symne
from symne.codegen import CATALOGUE, ROUTINE_NAMES, generate_package, import_package

ROOT = Path(__file__).resolve().parent.parent
URDF = ROOT / "tests" / "data" / "arm_fixed_offsets.urdf"
STATES = 1000
TOLERANCE = 1e-12

#: The function names both backends promise (the benchmark helper relies on them).
CONTRACT = (
    "mass_matrix",
    "gravity_torques",
    "coriolis_vector",
    "coriolis_matrix_christoffel",
    "coriolis_matrix_ne",
    "coriolis_transpose_qd",
    "momentum",
    "inverse_dynamics",
    "passivity_torque",
)


@pytest.fixture(scope="session", autouse=True)
def build_dir(tmp_path_factory):
    """Build C backends in a directory of this session, not the user's cache."""
    path = tmp_path_factory.mktemp("symne-build")
    mp = pytest.MonkeyPatch()
    mp.setenv("SYMNE_BUILD_DIR", str(path))
    yield path
    mp.undo()


@pytest.fixture(scope="session")
def lwr3():
    """The committed package, imported the way users do: ``import generated.lwr3``."""
    sys.path.insert(0, str(ROOT))
    try:
        return importlib.import_module("generated.lwr3"), symne.load_robot("lwr3")
    finally:
        sys.path.remove(str(ROOT))


@pytest.fixture(scope="session")
def puma560(tmp_path_factory):
    out = generate_package("puma560", tmp_path_factory.mktemp("gen") / "puma560")
    return import_package(out, "_codegen_test_puma560"), symne.load_robot("puma560")


@pytest.fixture(scope="session")
def urdf_arm(tmp_path_factory):
    out = generate_package(str(URDF), tmp_path_factory.mktemp("gen") / "urdf_arm")
    return import_package(out, "_codegen_test_urdf_arm"), symne.load_robot(str(URDF))


def christoffel_reference(robot, q, qd):
    """``C_ij = sum_k 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) qd_k`` with exact dM/dq_k."""
    n = robot.dof
    # d[..., i, j, k] = dM_ij / dq_k: Mdot along the unit velocity e_k.
    d = np.stack(
        [symne.mass_matrix_derivative(robot, q, np.broadcast_to(np.eye(n)[k], q.shape)) for k in range(n)], -1
    )
    gamma = 0.5 * (d + np.swapaxes(d, -1, -2) - np.moveaxis(d, -1, -3))
    return np.einsum("...ijk,...k->...ij", gamma, qd)


_REFERENCES: dict = {}


def references(robot, seed=2009):
    """Arguments and independent numeric results for every routine, on STATES random states.

    Computed once per robot and seed (both backends, several packages of one robot share them);
    callers must not write into the arrays.
    """
    key = (robot.fingerprint(), robot.name, seed)
    if key not in _REFERENCES:
        _REFERENCES[key] = _references(robot, seed)
    return _REFERENCES[key]


def _references(robot, seed):
    rng = np.random.default_rng(seed)
    s = random_state(rng, robot, batch=(STATES,))
    q, qd, qdd = s["q"], s["qd"], s["qdd"]
    qd_r, qdd_r = s["qd_a"], rng.uniform(-5.0, 5.0, q.shape)
    m, g = symne.mass_matrix(robot, q), symne.gravity_torques(robot, q)
    c_christoffel = christoffel_reference(robot, q, qd)
    c_vector = symne.coriolis_vector(robot, q, qd)
    ct_qd = symne.coriolis_transpose_qd(robot, q, qd)
    return {
        "mass_matrix": ((q,), m),
        "gravity_torques": ((q,), g),
        "coriolis_vector": ((q, qd), c_vector),
        "coriolis_vector_christoffel": ((q, qd), c_vector),
        "coriolis_matrix_christoffel": ((q, qd), c_christoffel),
        "coriolis_matrix_ne": ((q, qd), symne.coriolis_matrix(robot, q, qd)),
        "coriolis_transpose_qd": ((q, qd), ct_qd),
        "coriolis_transpose_qd_sweeps": ((q, qd), symne.coriolis_transpose_qd(robot, q, qd, method="sweeps")),
        "coriolis_transpose_qd_christoffel": ((q, qd), ct_qd),
        "momentum": ((q, qd), symne.momentum(robot, q, qd)),
        "inverse_dynamics": ((q, qd, qdd), symne.rnea(robot, q, qd, qdd)),
        "passivity_torque": ((q, qd, qd_r, qdd_r), symne.passivity_torque(robot, q, qd, qd_r, qdd_r)),
        "passivity_torque_christoffel": (
            (q, qd, qd_r, qdd_r),
            np.einsum("...ij,...j->...i", m, qdd_r) + np.einsum("...ij,...j->...i", c_christoffel, qd_r) + g,
        ),
        "observer_terms": ((q, qd), np.stack([symne.momentum(robot, q, qd), ct_qd - g], axis=-2)),
    }


def check_backend(backend, robot):
    assert set(CONTRACT) <= set(ROUTINE_NAMES)
    refs = references(robot)
    assert sorted(refs) == sorted(ROUTINE_NAMES)
    for name, (args, want) in refs.items():
        got = getattr(backend, name)(*args)
        assert got.shape == want.shape, name
        assert rel_err(got, want) < TOLERANCE, (name, rel_err(got, want))
        # One state gives the batch's first row exactly: the same code.
        single = getattr(backend, name)(*(a[0] for a in args))
        np.testing.assert_array_equal(single, got[0], err_msg=name)
    # p and beta have different scales: each row to 1e-12 of its own size.
    (q, qd), want = refs["observer_terms"]
    got = backend.observer_terms(q, qd)
    for row in (0, 1):
        assert rel_err(got[..., row, :], want[..., row, :]) < TOLERANCE, ("observer_terms", row)
    q, qd = refs["coriolis_matrix_ne"][0]
    mdot = symne.mass_matrix_derivative(robot, q, qd)
    for name in ("coriolis_matrix_christoffel", "coriolis_matrix_ne"):
        c = getattr(backend, name)(q, qd)
        assert rel_err(c + np.swapaxes(c, -1, -2), mdot) < TOLERANCE, name


ROBOTS = ("lwr3", "puma560", "urdf_arm")


@pytest.mark.parametrize("which", ROBOTS)
def test_numpy_backend_agrees_with_numeric_api(which, request):
    package, robot = request.getfixturevalue(which)
    check_backend(package.numpy_backend, robot)


@pytest.mark.parametrize(
    "which",
    [
        "lwr3",
        pytest.param("puma560", marks=pytest.mark.slow),
        pytest.param("urdf_arm", marks=pytest.mark.slow),
    ],
)
def test_c_backend_agrees_with_numeric_api(which, request):
    package, robot = request.getfixturevalue(which)
    check_backend(package.c_backend, robot)


def test_backends_share_names_and_docstrings(lwr3):
    package, robot = lwr3
    assert package.FUNCTIONS == ROUTINE_NAMES
    assert package.DOF == robot.dof and package.FINGERPRINT == robot.fingerprint()
    for name in ROUTINE_NAMES:
        doc = getattr(package.numpy_backend, name).__doc__
        assert doc and doc == getattr(package.c_backend, name).__doc__, name
        counts = package.OPERATION_COUNTS[name]
        assert 0 < counts["after_cse"] <= counts["before_cse"], name
    assert package.numpy_backend.OPERATION_COUNTS == package.c_backend.OPERATION_COUNTS


def test_batches_broadcast_and_bad_shapes_are_one_line(lwr3):
    package, robot = lwr3
    rng = np.random.default_rng(4)
    q = rng.uniform(-1, 1, (3, 4, robot.dof))
    qd = rng.uniform(-1, 1, robot.dof)  # one velocity for the whole batch
    want = symne.coriolis_transpose_qd(robot, q, np.broadcast_to(qd, q.shape))
    for backend in (package.numpy_backend, package.c_backend):
        got = backend.coriolis_transpose_qd(q, qd)
        assert got.shape == (3, 4, robot.dof)
        assert rel_err(got, want) < TOLERANCE
        assert backend.mass_matrix(np.zeros((0, robot.dof))).shape == (0, robot.dof, robot.dof)
        with pytest.raises(ValueError, match=r"qd: expected shape \(7,\) or \(\.\.\., 7\), got \(3,\)"):
            backend.coriolis_vector(q, [1.0, 2.0, 3.0])


def test_raw_closed_form_agrees_and_imports(tmp_path):
    """``--no-cse``: expanded closed forms, still correct, still importable (long sums are split)."""
    robot = random_robot(np.random.default_rng(11), 3)
    out = generate_package(robot, tmp_path / "raw", targets=("numpy",), cse=False, christoffel="closed-form")
    package = import_package(out, "_codegen_test_raw3")
    assert not package.GENERATED_WITH["cse"] and package.GENERATED_WITH["christoffel"] == "closed-form"
    refs = references(robot)
    for name, spec in ((s.name, s) for s in CATALOGUE):
        counts = package.OPERATION_COUNTS[name]
        if name == "mass_matrix":  # symmetric entries are computed once, nothing else is shared
            assert counts["after_cse"] < counts["before_cse"]
        elif spec.route == "closed form":
            assert counts["before_cse"] == counts["after_cse"], name
        args, want = refs[name]
        # Expanded sums cancel more: a looser, still tight, tolerance.
        assert rel_err(getattr(package.numpy_backend, name)(*args), want) < 1e-11, name


@pytest.mark.parametrize(
    "christoffel, representation, route",
    [
        ("recursion", "unrolled", "NE*"),  # N sweeps with every weight 1/2
        ("recursion", "auto", "composite bodies"),  # the same columns at once (a dense chain)
        ("closed-form", "auto", "closed form"),
    ],
)
def test_every_christoffel_derivation_agrees_with_the_numeric_api(
    christoffel, representation, route, tmp_path
):
    """The ``*_christoffel`` routines by the recursion (every weight 1/2: N sweeps, or composite bodies)
    and by the closed form: NumPy and C against the numeric API and the independent Christoffel
    reference, 1000 states."""
    robot = random_robot(np.random.default_rng(23), 4)
    key = f"{christoffel}_{representation}".replace("-", "_")
    out = generate_package(robot, tmp_path / key, christoffel=christoffel, representation=representation)
    package = import_package(out, f"_codegen_test_chr_{key}")
    routes = {name: package.OPERATION_COUNTS[name]["route"] for name in package.FUNCTIONS}
    assert routes["coriolis_matrix_christoffel"] == route
    check_backend(package.numpy_backend, robot)
    if CC is None:
        pytest.skip("no C compiler")
    check_backend(package.c_backend, robot)
    q, qd = references(robot)["coriolis_matrix_christoffel"][0]
    np.testing.assert_allclose(
        package.c_backend.coriolis_matrix_christoffel(q, qd),
        symne.coriolis_matrix(robot, q, qd, variant="christoffel"),
        rtol=1e-12,
        atol=1e-12,
    )


def test_christoffel_routines_that_are_the_same_function_are_generated_once(lwr3):
    """``C^T qd`` and ``c`` are the same for every factorization: their Christoffel names call them."""
    package, _ = lwr3
    text = Path(package.__file__).with_name("numpy_backend.py").read_text()
    assert "return coriolis_transpose_qd(q, qd)" in text and "return coriolis_vector(q, qd)" in text
    c_source = next(Path(package.__file__).parent.glob("*_dynamics.c")).read_text()
    assert "lwr3_coriolis_transpose_qd(q, qd, out);" in c_source


def test_closed_form_is_capped_at_the_papers_size():
    from symne.codegen import CodegenError

    with pytest.raises(CodegenError, match="closed form.*N = 7"):
        generate_package(random_robot(np.random.default_rng(1), 8), "/nonexistent", christoffel="closed-form")
    with pytest.raises(CodegenError, match="christoffel: expected"):
        generate_package("lwr3", "/nonexistent", christoffel="lagrange")


# --- the C code on its own -----------------------------------------------------------

CC = shutil.which("gcc") or shutil.which("cc")
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"]

DEMO = r"""
#include <stdio.h>
#include "lwr3_dynamics.h"

int main(void)
{
    const double q[LWR3_DOF] = {0.1, -0.4, 0.7, 1.1, -0.3, 0.5, -0.9};
    const double qd[LWR3_DOF] = {0.3, -1.2, 0.8, 0.25, -0.6, 1.5, -0.1};
    double m[LWR3_DOF * LWR3_DOF], r[LWR3_DOF], states[2 * LWR3_DOF], rates[2 * LWR3_DOF], out[2 * LWR3_DOF];
    int i;
    lwr3_mass_matrix(q, m);
    for (i = 0; i < LWR3_DOF * LWR3_DOF; ++i) printf("M %.17g\n", m[i]);
    lwr3_coriolis_transpose_qd(q, qd, r);
    for (i = 0; i < LWR3_DOF; ++i) printf("CTqd %.17g\n", r[i]);
    for (i = 0; i < 2 * LWR3_DOF; ++i) {
        states[i] = q[i % LWR3_DOF];
        rates[i] = (i < LWR3_DOF ? 1.0 : 2.0) * qd[i % LWR3_DOF];
    }
    lwr3_coriolis_vector_batch(2, states, rates, out);
    for (i = 0; i < 2 * LWR3_DOF; ++i) printf("c %.17g\n", out[i]);
    return 0;
}
"""


@pytest.mark.skipif(CC is None, reason="no C compiler")
def test_c_compiles_strictly_and_a_c_program_prints_correct_numbers(tmp_path):
    source = ROOT / "generated" / "lwr3"
    (tmp_path / "demo.c").write_text(DEMO)
    exe = tmp_path / "demo"
    subprocess.run(
        [
            CC,
            *STRICT,
            "-O1",
            f"-I{source}",
            str(tmp_path / "demo.c"),
            str(source / "lwr3_dynamics.c"),
            "-lm",
            "-o",
            str(exe),
        ],
        check=True,
        capture_output=True,
        text=True,
    )
    lines = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout.split()
    values = {}
    for key, value in zip(lines[::2], lines[1::2], strict=True):
        values.setdefault(key, []).append(float(value))
    robot = symne.load_robot("lwr3")
    q = np.array([0.1, -0.4, 0.7, 1.1, -0.3, 0.5, -0.9])
    qd = np.array([0.3, -1.2, 0.8, 0.25, -0.6, 1.5, -0.1])
    assert rel_err(np.reshape(values["M"], (7, 7)), symne.mass_matrix(robot, q)) < TOLERANCE
    assert rel_err(values["CTqd"], symne.coriolis_transpose_qd(robot, q, qd)) < TOLERANCE
    c = symne.coriolis_vector(robot, q, qd)
    assert rel_err(values["c"], np.concatenate([c, 4.0 * c])) < TOLERANCE  # c is quadratic in qd


@pytest.mark.skipif(CC is None, reason="no C compiler")
def test_header_compiles_on_its_own(tmp_path):
    (tmp_path / "use.c").write_text('#include "lwr3_dynamics.h"\nint main(void) { return LWR3_DOF - 7; }\n')
    subprocess.run(
        [
            CC,
            *STRICT,
            f"-I{ROOT / 'generated' / 'lwr3'}",
            str(tmp_path / "use.c"),
            "-o",
            str(tmp_path / "use"),
        ],
        check=True,
    )
    assert subprocess.run([str(tmp_path / "use")]).returncode == 0


OBSERVER_DEMO = r"""
#include <math.h>
#include <stdio.h>
#include "lwr3_dynamics.h"

#define SAMPLES %(samples)d
%(arrays)s

int main(void)
{
    const double bad_gains[LWR3_DOF] = {50.0, 50.0, -1.0, 50.0, 50.0, 50.0, 50.0};
    lwr3_momentum_observer obs;
    double r[SAMPLES * LWR3_DOF], batch[SAMPLES * LWR3_DOF], u_bad[LWR3_DOF], out[LWR3_DOF];
    size_t i;
    int k;
    printf("init_bad_dt %%d\n", lwr3_momentum_observer_init(&obs, gains, 0.0, NULL, 0));
    printf("init_bad_gain %%d\n", lwr3_momentum_observer_init(&obs, bad_gains, 1e-3, NULL, 0));
    printf("init %%d\n", lwr3_momentum_observer_init(&obs, gains, 1e-3, thresholds, 0));
    for (k = 0; k < SAMPLES; ++k) {
        i = (size_t)k * LWR3_DOF;
        printf("above %%d\n", lwr3_momentum_observer_step(&obs, Q + i, QD + i, U + i, r + i));
    }
    for (i = 0; i < SAMPLES * LWR3_DOF; ++i) printf("r %%.17g\n", r[i]);
    lwr3_momentum_observer_reset(&obs);
    printf("run %%lu\n", (unsigned long)lwr3_momentum_observer_run(&obs, SAMPLES, Q, QD, U, batch));
    for (i = 0; i < SAMPLES * LWR3_DOF; ++i) printf("batch %%.17g\n", batch[i]);
    /* An infinite torque is refused and the state kept: the next good sample continues as before. */
    for (i = 0; i < LWR3_DOF; ++i) u_bad[i] = U[i];
    u_bad[3] = HUGE_VAL;
    printf("refused %%d\n", lwr3_momentum_observer_step(&obs, Q, QD, u_bad, out));
    printf("samples %%lu\n", (unsigned long)obs.samples);
    return 0;
}
"""


def _c_array(name, values) -> str:
    flat = np.ravel(values)
    return f"static const double {name}[{flat.size}] = {{{', '.join(repr(float(x)) for x in flat)}}};"


@pytest.mark.skipif(CC is None, reason="no C compiler")
def test_c_observer_step_in_a_c_program_matches_the_python_observer(tmp_path):
    """The observer step compiled strictly into a plain C program: its residuals agree with symne's
    MomentumObserver on the library's dynamics (an independent route to p and beta) to 1e-12 of the
    largest residual; its threshold counts, batch form, argument checks and refusal of a
    non-finite torque behave as the header says."""
    robot = symne.load_robot("lwr3")
    rng = np.random.default_rng(6)
    samples = 40
    q = rng.uniform(-2.0, 2.0, (samples, 7))
    qd = rng.uniform(-1.5, 1.5, (samples, 7))
    u = rng.uniform(-20.0, 20.0, (samples, 7))  # not the motion's torque: a large residual to compare
    gains = np.array([20.0, 30.0, 40.0, 50.0, 60.0, 80.0, 100.0])
    thresholds = np.full(7, 4.0)
    arrays = "\n".join(
        _c_array(n, v)
        for n, v in (("Q", q), ("QD", qd), ("U", u), ("gains", gains), ("thresholds", thresholds))
    )
    (tmp_path / "observer.c").write_text(OBSERVER_DEMO % {"samples": samples, "arrays": arrays})
    source = ROOT / "generated" / "lwr3"
    exe = tmp_path / "observer"
    subprocess.run(
        [CC, *STRICT, "-O2", f"-I{source}", str(tmp_path / "observer.c"), str(source / "lwr3_dynamics.c")]
        + ["-lm", "-o", str(exe)],
        check=True,
        capture_output=True,
        text=True,
    )
    lines = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout.split()
    values = {}
    for key, value in zip(lines[::2], lines[1::2], strict=True):
        values.setdefault(key, []).append(float(value))
    assert values["init_bad_dt"] == [-1] and values["init_bad_gain"] == [-1] and values["init"] == [0]
    want = symne.MomentumObserver(robot, gains, 1e-3).run(q, qd, u).residual
    got = np.reshape(values["r"], (samples, 7))
    assert np.abs(want).max() > 10.0
    assert rel_err(got, want) < TOLERANCE
    np.testing.assert_array_equal(values["above"], (np.abs(got) > thresholds).sum(axis=1))
    assert 0 < sum(values["above"]) < 7 * samples  # the thresholds sit inside the range of |r|
    assert values["run"] == [samples]
    np.testing.assert_array_equal(np.reshape(values["batch"], (samples, 7)), got)
    assert values["refused"] == [-1] and values["samples"] == [samples]


@pytest.mark.parametrize("backend", ["numpy_backend", "c_backend"])
def test_generated_code_agrees_with_the_lagrangian(backend, puma560, tmp_path):
    """Generated fresh (not the committed files), against an oracle sharing no code with symne.

    puma560 (its TOML read by ``tomllib``) and the spatial chain of tests/golden/spatial3.toml (standard
    and modified DH, a general origin, a prismatic joint, tilted gravity).
    """
    from reference_models import lagrangian_terms, raw_from_toml

    spatial_file = ROOT / "tests" / "golden" / "spatial3.toml"
    targets = "numpy" if backend == "numpy_backend" else "numpy,c"
    out = generate_package(str(spatial_file), tmp_path / "spatial3", targets=targets)
    spatial = import_package(out, "_s3")
    cases = [
        (getattr(puma560[0], backend), raw_from_toml(ROOT / "symne" / "robots" / "puma560.toml"), puma560[1]),
        (getattr(spatial, backend), raw_from_toml(spatial_file), symne.load_robot(str(spatial_file))),
    ]
    rng = np.random.default_rng(77)
    for code, raw, robot in cases:
        for _ in range(3):
            s = random_state(rng, robot)
            oracle = lagrangian_terms(raw, s["q"], s["qd"])
            assert rel_err(code.mass_matrix(s["q"]), oracle["M"]) < 1e-10
            assert rel_err(code.gravity_torques(s["q"]), oracle["g"]) < 1e-10
            assert rel_err(code.coriolis_vector(s["q"], s["qd"]), oracle["c"]) < 1e-10
            assert rel_err(code.coriolis_transpose_qd(s["q"], s["qd"]), oracle["C^T qd"]) < 1e-10
            tau = oracle["M"] @ s["qdd"] + oracle["c"] + oracle["g"]
            assert rel_err(code.inverse_dynamics(s["q"], s["qd"], s["qdd"]), tau) < 1e-10
