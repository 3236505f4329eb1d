"""symne.compile's batch kernels (symne/compiled/vector.py): four states per vector, batches over threads.

Every batch of every method must give, state for state, the bits of the single-state call (the
kernel runs the same printed statements on vectors, and sin/cos lane by lane), whatever the batch
size (whole vectors and a remainder) and the thread count.  That the numbers equal the numeric API
is tests/test_compiled.py's job; here the single-state C call is the reference.
"""

from __future__ import annotations

import platform
import subprocess
from pathlib import Path

import numpy as np
import pytest

import symne
from symne.compiled import vector
from symne.compiled.dynamics import default_threads
from symne.errors import ArgumentError

ROOT = Path(__file__).resolve().parent.parent
ROBOTS = ["lwr3", "puma560", "stanford", str(ROOT / "tests" / "data" / "arm_fixed_offsets.urdf")]
#: method name -> number of state arguments
METHODS = {
    "mass_matrix": 1,
    "gravity_torques": 1,
    "coriolis_vector": 2,
    "coriolis_transpose_qd": 2,
    "momentum": 2,
    "observer_terms": 2,
    "inverse_dynamics": 3,
    "passivity_torque": 4,
    "coriolis_matrix": 2,
}


@pytest.fixture(scope="module", params=ROBOTS, ids=["lwr3", "puma560", "stanford", "urdf-arm"])
def compiled(request):
    dyn = symne.compile(request.param, fallback=False)
    assert dyn.backend == "c"
    yield dyn
    dyn.threads = default_threads()


def _one_by_one(fn, arrays):
    return np.array([fn(*(a[k] for a in arrays)) for k in range(arrays[0].shape[0])])


@pytest.mark.parametrize("count", [1, 3, 4, 5, 9])
def test_every_batch_has_the_bits_of_single_calls(compiled, count):
    rng = np.random.default_rng(count)
    for name, arity in METHODS.items():
        arrays = rng.uniform(-2.0, 2.0, size=(arity, count, compiled.DOF))
        fn = getattr(compiled, name)
        assert np.array_equal(fn(*arrays), _one_by_one(fn, arrays)), name


def test_threads_change_no_bit(compiled):
    """Large enough a batch to be split (2048 states a thread at least), in uneven slices."""
    rng = np.random.default_rng(0)
    q, qd = rng.uniform(-3.0, 3.0, size=(2, 3 * 2048 + 7, compiled.DOF))
    compiled.threads = 1
    alone = compiled.coriolis_transpose_qd(q, qd)
    torque = compiled.passivity_torque(q, qd, qd, q)
    rows = slice(0, None, 509)
    assert np.array_equal(alone[rows], _one_by_one(compiled.coriolis_transpose_qd, (q[rows], qd[rows])))
    for threads in (2, 3, 5):
        compiled.threads = threads
        assert np.array_equal(compiled.coriolis_transpose_qd(q, qd), alone), threads
        assert np.array_equal(compiled.passivity_torque(q, qd, qd, q), torque), threads


def test_the_straight_line_routines_are_vectorised():
    dyn = symne.compile("lwr3", fallback=False)
    source = next(Path(dyn.path).glob("*_dynamics.c")).read_text()
    for name in ("coriolis_transpose_qd", "mass_matrix", "inverse_dynamics", "passivity_torque"):
        assert f"void lwr3_{name}_x4(const symne_v4 *q" in source, name
    assert "SYMNE_SINCOS((q[1])[j]" in source


def test_a_nan_in_a_large_threaded_batch_is_refused_by_name():
    dyn = symne.compile("lwr3", fallback=False)
    q = np.zeros((5000, 7))
    qd = np.zeros((5000, 7))
    qd[4321, 2] = np.nan
    dyn.threads = 2
    try:
        with pytest.raises(ValueError, match="qd"):
            dyn.coriolis_transpose_qd(q, qd)
    finally:
        dyn.threads = default_threads()


@pytest.mark.parametrize("value", [0, -1, 1.5, "2", True])
def test_threads_must_be_a_whole_number(value):
    dyn = symne.compile("lwr3", fallback=False)
    with pytest.raises(ArgumentError, match=r"^threads: expected a whole number >= 1, got "):
        dyn.threads = value


def test_symne_threads_sets_the_default(monkeypatch):
    monkeypatch.setenv("SYMNE_THREADS", "3")
    assert default_threads() == 3
    monkeypatch.setenv("SYMNE_THREADS", "many")
    with pytest.raises(ArgumentError, match="^SYMNE_THREADS: expected a whole number >= 1, got 'many'$"):
        default_threads()
    monkeypatch.delenv("SYMNE_THREADS")
    assert default_threads() >= 1


def test_vector_body_keeps_the_statements_and_refuses_what_is_not_straight_line():
    lines = [
        "    (void)qd;",
        "    const double x0 = sin(q[1]);",
        "    const double x1 = 0.5*x0 + cos(q[1])*sin(q[2] + 0.25);",
        "    const double x2 = 2.0*0.25;",
        "    out[0] = x1*x2;",
        "    out[1] = 0.0;",
    ]
    body = vector.vector_body(lines, ["q", "qd"])
    text = "\n".join(body)
    assert "const symne_v4 x0 = vs0;" in text
    assert "const symne_v4 x1 = 0.5*x0 + vc0*vs1;" in text
    assert "SYMNE_SINCOS((q[2] + 0.25)[j], vs1[j], vc1[j]);" in text
    assert "const symne_v4 x2 = symne_splat4(2.0*0.25);" in text
    assert "out[1] = symne_splat4(0.0);" in text
    assert vector.vector_body(["    const double x0 = pow(q[1], 5);"], ["q"]) is None
    assert vector.vector_body(["    for (i = 0; i < 7; ++i) {"], ["q"]) is None
    assert vector.vector_body(["    lwr3_mass_matrix_part0(q, scratch, out);"], ["q"]) is None
    assert vector.vector_body(["    const double x0 = sin(x9);"], ["q"]) is None


SHAPES = [(2, 3), (1,), (0,), (2, 0)]


@pytest.mark.parametrize("batch", SHAPES, ids=[str(s) for s in SHAPES])
def test_batch_shapes_follow_the_numeric_api_with_the_bits_of_single_calls(batch):
    """``(..., N)`` batches of any rank, a 1-state batch and empty ones; the shapes are the library's."""
    dyn = symne.compile("lwr3", fallback=False)
    rng = np.random.default_rng(len(batch))
    for name, arity in METHODS.items():
        arrays = rng.uniform(-2.0, 2.0, size=(arity, *batch, dyn.DOF))
        got = getattr(dyn, name)(*arrays)
        library = getattr(symne, name, None)
        if library is not None and name != "passivity_torque":
            assert got.shape == np.shape(library(dyn.robot, *arrays)), name
        flat = arrays.reshape(arity, -1, dyn.DOF)
        want = (
            _one_by_one(getattr(dyn, name), flat)
            if flat.shape[1]
            else np.empty((0, *got.shape[len(batch) :]))
        )
        assert got.shape[: len(batch)] == batch, name
        assert np.array_equal(got.reshape(want.shape), want), name


def test_a_batch_broadcasts_one_state_against_many():
    dyn = symne.compile("lwr3", fallback=False)
    rng = np.random.default_rng(3)
    q = rng.uniform(-2.0, 2.0, size=7)
    qd = rng.uniform(-2.0, 2.0, size=(5, 7))
    got = dyn.coriolis_transpose_qd(q, qd)
    assert got.shape == (5, 7)
    assert np.array_equal(got, _one_by_one(dyn.coriolis_transpose_qd, (np.tile(q, (5, 1)), qd)))


def test_the_vector_path_runs_where_the_cpu_has_it():
    dyn = symne.compile("lwr3", fallback=False)
    flags = Path("/proc/cpuinfo").read_text() if Path("/proc/cpuinfo").exists() else ""
    if platform.machine() in ("x86_64", "AMD64") and " avx2" in flags and "gcc" in _compiler(dyn):
        assert dyn.batch_lanes == 4
    else:
        assert dyn.batch_lanes in (1, 4)


def _compiler(dyn) -> str:
    command, path = dyn._engine.package.build.compiler()
    try:
        return subprocess.run([path, "--version"], capture_output=True, text=True).stdout.lower()
    except OSError:
        return ""


def test_symne_batch_kernels_portable_builds_without_vectors_and_changes_no_bit(tmp_path, monkeypatch):
    """The portable path (no vector code: a compiler other than GCC, a CPU without AVX2) on request."""
    robot = symne.load_robot(ROBOTS[3])
    vectorised = symne.compile(robot, fallback=False)
    monkeypatch.setenv("SYMNE_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("SYMNE_BUILD_DIR", raising=False)
    monkeypatch.setenv("SYMNE_BATCH_KERNELS", "portable")
    portable = symne.compile(robot, fallback=False)
    assert portable.batch_lanes == 1 and portable.path != vectorised.path
    source = next(Path(portable.path).glob("*_dynamics.c")).read_text()
    assert "#define SYMNE_NO_VECTOR 1" in source
    rng = np.random.default_rng(8)
    q, qd, a, b = rng.uniform(-3.0, 3.0, size=(4, 2 * 2048 + 5, robot.dof))
    portable.threads = vectorised.threads = 2
    try:
        assert np.array_equal(portable.coriolis_transpose_qd(q, qd), vectorised.coriolis_transpose_qd(q, qd))
        assert np.array_equal(
            portable.passivity_torque(q, qd, a, b), vectorised.passivity_torque(q, qd, a, b)
        )
        assert np.array_equal(portable.mass_matrix(q[:9]), _one_by_one(vectorised.mass_matrix, (q[:9],)))
    finally:
        vectorised.threads = default_threads()


def test_symne_batch_kernels_must_be_a_known_mode(monkeypatch):
    monkeypatch.setenv("SYMNE_BATCH_KERNELS", "avx512")
    with pytest.raises(
        ArgumentError, match=r"^SYMNE_BATCH_KERNELS: expected 'vector' or 'portable', got 'avx512'$"
    ):
        symne.compile("lwr3")
    monkeypatch.setenv("SYMNE_BATCH_KERNELS", " vector ")
    assert vector.kernel_mode() == "vector"


@pytest.mark.parametrize("torque_input", ["held", "sampled"])
def test_the_observer_log_run_on_the_kernels_has_the_bits_of_the_scalar_run(torque_input):
    """symne/compiled/observer.py: the terms of each block by the batch kernel, then the generated step."""
    dyn = symne.compile("lwr3", fallback=False)
    fast = dyn.MomentumObserver
    scalar = fast.__mro__[1]  # the generated class, whose run steps sample by sample
    assert fast is not scalar and fast.run is not scalar.run
    rng = np.random.default_rng(21)
    count = 5 * 1024 + 3  # whole blocks of 1024 samples and a remainder
    Q, QD, U = rng.uniform(-2.0, 2.0, size=(3, count, 7))
    options = {"thresholds": 0.5, "torque_input": torque_input}
    want = scalar(30.0, 1e-3, **options).run(Q, QD, U)
    obs = fast(30.0, 1e-3, **options)
    assert np.array_equal(obs.run(Q, QD, U), want)
    assert obs.samples_seen == count
    assert obs.above == int(np.count_nonzero(np.abs(want[-1]) > 0.5))
    obs = fast(30.0, 1e-3, **options)  # a log in pieces continues where it stopped
    pieces = [obs.run(Q[a:b], QD[a:b], U[a:b]) for a, b in ((0, 1500), (1500, 1501), (1501, count))]
    assert np.array_equal(np.vstack(pieces), want)
    assert obs.run(Q[:0], QD[:0], U[:0]).shape == (0, 7)


def test_the_observer_log_run_refuses_a_nan_and_keeps_its_state():
    dyn = symne.compile("lwr3", fallback=False)
    rng = np.random.default_rng(2)
    Q, QD, U = rng.uniform(-1.0, 1.0, size=(3, 3000, 7))
    obs = dyn.MomentumObserver(10.0, 1e-3)
    first = obs.run(Q[:10], QD[:10], U[:10])
    QD[2500, 3] = np.nan  # in the third block of the run
    with pytest.raises(ValueError, match=r"^sample 2490: the residual or the torque is not finite"):
        obs.run(Q[10:], QD[10:], U[10:])
    assert obs.samples_seen == 10 and np.array_equal(obs.residual, first[-1])
    with pytest.raises(ValueError, match=r"^Q, QD, U: expected the same number of samples"):
        obs.run(Q[:3], QD[:2], U[:3])
