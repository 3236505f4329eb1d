"""symne.compile: the compiled methods against the numeric API, the on-disk cache, and the fallbacks.

The robots are compiled once per session into the test cache (``SYMNE_CACHE_DIR``, see conftest);
the cache and fallback tests run fresh processes on their own cache directories, since what they
check (a second process, two at once, no compiler, no cffi) is about processes.
"""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
import textwrap
import warnings
from pathlib import Path

import numpy as np
import pytest

import symne
from symne.compiled import CompileError, CompileWarning
from symne.compiled import cache as store

ROOT = Path(__file__).resolve().parent.parent
ARM = ROOT / "tests" / "data" / "arm_fixed_offsets.urdf"
ROBOTS = ["lwr3", "puma560", "stanford", str(ARM)]


def close(a, b, tol=1e-12):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape
    return float(np.max(np.abs(a - b) / (1.0 + np.abs(b)))) <= tol


@pytest.fixture(scope="module", params=ROBOTS, ids=["lwr3", "puma560", "stanford", "urdf-arm"])
def compiled(request):
    dyn = symne.compile(request.param, fallback=False)
    assert dyn.target == dyn.backend == "c"  # backend: the old name
    return dyn


def _states(robot, shape, seed):
    rng = np.random.default_rng(seed)
    return rng.uniform(-1.5, 1.5, size=(4,) + shape + (robot.dof,))


@pytest.mark.parametrize("shape", [(), (5,), (2, 3)], ids=["single", "batch", "batch2d"])
def test_every_method_equals_the_numeric_api(compiled, shape):
    r = compiled.robot
    q, qd, a, b = _states(r, shape, seed=len(shape))
    pairs = [
        (compiled.mass_matrix(q), symne.mass_matrix(r, q)),
        (compiled.gravity_torques(q), symne.gravity_torques(r, q)),
        (compiled.coriolis_vector(q, qd), symne.coriolis_vector(r, q, qd)),
        (compiled.mass_matrix_derivative(q, qd), symne.mass_matrix_derivative(r, q, qd)),
        (compiled.coriolis_transpose_qd(q, qd), symne.coriolis_transpose_qd(r, q, qd)),
        (
            compiled.coriolis_transpose_qd(q, qd, method="sweeps"),
            symne.coriolis_transpose_qd(r, q, qd, method="sweeps"),
        ),
        (compiled.momentum(q, qd), symne.momentum(r, q, qd)),
        (compiled.rnea(q, qd, a), symne.rnea(r, q, qd, a)),
        (compiled.rnea(q, qd, a, gravity=False), symne.rnea(r, q, qd, a, gravity=False)),
        (compiled.ne_star(q, qd, a, b), symne.ne_star(r, q, qd, a, b)),
        (compiled.ne_star(q, qd, a, b, gravity=False), symne.ne_star(r, q, qd, a, b, gravity=False)),
        (compiled.passivity_torque(q, qd, a, b), symne.passivity_torque(r, q, qd, a, b)),
    ]
    for variant in compiled.coriolis_variants:
        pairs.append(
            (
                compiled.coriolis_matrix(q, qd, variant=variant),
                symne.coriolis_matrix(r, q, qd, variant=variant),
            )
        )
    for k, (got, want) in enumerate(pairs):
        assert close(got, want), k


def test_coriolis_variants_are_the_skew_consistent_ones(compiled):
    assert {"0001", "1110"} <= set(compiled.coriolis_variants)
    assert compiled.coriolis_variants[0] == "0001"


def test_batches_broadcast_and_lists_are_accepted(compiled):
    r = compiled.robot
    q = _states(r, (6,), seed=3)[0]
    qd = list(np.linspace(-1, 1, r.dof))  # one velocity for every position, as the library allows
    assert close(compiled.coriolis_transpose_qd(q, qd), symne.coriolis_transpose_qd(r, q, qd))
    assert compiled.mass_matrix(q[:0]).shape == (0, r.dof, r.dof)
    strided = np.repeat(q[0], 2)[::2]  # a non-contiguous view takes the general path
    assert close(compiled.gravity_torques(strided), symne.gravity_torques(r, strided))


def _error(fn, *args, **kwargs):
    with pytest.raises((ValueError, TypeError)) as info:
        fn(*args, **kwargs)
    return type(info.value), str(info.value)


def test_errors_are_the_numeric_apis():
    dyn = symne.compile("lwr3")
    r = dyn.robot
    q = np.zeros(7)
    bad = np.zeros(7)
    bad[3] = np.nan
    batch = np.zeros((4, 7))
    batch[2, 5] = np.inf
    cases = [
        ("momentum", (q, bad)),
        ("momentum", (bad, q)),
        ("coriolis_transpose_qd", (q, batch)),
        ("passivity_torque", (q, q, q, batch)),
        ("ne_star", (q, q, bad, q)),
        ("mass_matrix", (np.zeros(6),)),
        ("coriolis_vector", (np.zeros((3, 7)), np.zeros((2, 7)))),
        ("rnea", ("abc", q, q)),
    ]
    for name, args in cases:
        assert _error(getattr(dyn, name), *args) == _error(getattr(symne, name), r, *args), name
    assert _error(dyn.coriolis_matrix, q, q, variant="01") == _error(
        symne.coriolis_matrix, r, q, q, variant="01"
    )
    assert _error(dyn.coriolis_transpose_qd, q, q, method="x") == _error(
        symne.coriolis_transpose_qd, r, q, q, method="x"
    )
    kind, message = _error(dyn.ne_star, q, q, q, q, variant="0100")
    assert issubclass(kind, ValueError)
    assert "compiled for NE* variant 0001" in message and "variant='0100'" in message


def test_the_compiled_momentum_observer_and_controller_are_used_by_default():
    robot = symne.load_robot("lwr3")
    obs = symne.MomentumObserver(robot, gains=50.0, dt=1e-3)
    assert isinstance(obs.backend, symne.CompiledDynamics) and obs._compiled is not None
    lib = symne.MomentumObserver(robot, gains=50.0, dt=1e-3, backend=None)
    rng = np.random.default_rng(4)
    Q, QD, U = rng.uniform(-1, 1, size=(3, 200, 7))
    assert close(obs.run(Q, QD, U).residual, lib.run(Q, QD, U).residual, 1e-10)
    ctrl = symne.PassivityController(robot, kp=100.0, kd=20.0, lam=5.0)
    assert isinstance(ctrl.backend, symne.CompiledDynamics)


# --- the cache, in fresh processes -------------------------------------------------------------

PROBE = textwrap.dedent(
    """
    import json, sys, warnings
    import numpy as np
    warnings.simplefilter("always")
    with warnings.catch_warnings(record=True) as caught:
        import symne
        dyn = symne.compile(sys.argv[1])
    q = np.linspace(-1, 1, dyn.DOF)
    print(json.dumps({
        "backend": dyn.backend,
        "path": str(dyn.path),
        "derived": "symengine" in sys.modules,
        "warnings": [str(w.message) for w in caught],
        "M": dyn.mass_matrix(q).tolist(),
    }))
    """
)


def probe(cache_dir, robot="planar2r", env=None, wait=True, extra=""):
    full = {**os.environ, "SYMNE_CACHE_DIR": str(cache_dir), **(env or {})}
    full.pop("SYMNE_BUILD_DIR", None)
    args = [sys.executable, "-c", extra + PROBE, robot]
    if not wait:
        return subprocess.Popen(args, env=full, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    result = subprocess.run(args, env=full, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


def test_second_compile_in_a_new_process_is_a_cache_hit(tmp_path):
    first = probe(tmp_path)
    second = probe(tmp_path)
    assert first["backend"] == second["backend"] == "c"
    assert first["derived"] and not second["derived"]  # no code generation the second time
    assert first["path"] == second["path"] and first["warnings"] == second["warnings"] == []
    assert second["M"] == first["M"]


def test_a_model_edit_changes_the_cache_key():
    robot = symne.load_robot("planar2r")
    heavier = dataclasses.replace(
        robot, joints=(robot.joints[0], dataclasses.replace(robot.joints[1], rotor_inertia=1e-3))
    )
    assert store.entry_dir(store.entry_key(robot, "0001")) != store.entry_dir(
        store.entry_key(heavier, "0001")
    )
    assert store.entry_dir(store.entry_key(robot, "0001")) != store.entry_dir(store.entry_key(robot, "1110"))
    q = np.array([0.3, -0.4])
    got = symne.compile(heavier).mass_matrix(q)
    assert close(got, symne.mass_matrix(heavier, q)) and not close(got, symne.mass_matrix(robot, q))


def test_two_processes_building_at_once_both_succeed(tmp_path):
    runs = [probe(tmp_path, wait=False) for _ in range(2)]
    outputs = []
    for run in runs:
        out, err = run.communicate(timeout=600)
        assert run.returncode == 0, err
        outputs.append(json.loads(out))
    assert outputs[0]["M"] == outputs[1]["M"] and outputs[0]["backend"] == "c"
    entries = [p for p in (tmp_path / "compiled").iterdir() if p.is_dir()]  # and each entry's .lock file
    assert len(entries) == 1 and sorted(p.name for p in entries[0].iterdir()) == ["c"]
    assert store.lock_path(entries[0]).is_file()
    assert not list(tmp_path.rglob(".tmp-*")) and not list(tmp_path.rglob(".build-*"))
    assert probe(tmp_path)["warnings"] == []


def test_a_damaged_cache_entry_is_rebuilt_with_one_warning(tmp_path):
    first = probe(tmp_path)
    source = next(Path(first["path"]).glob("*_dynamics.c"))
    source.write_text(source.read_text()[:-200])
    second = probe(tmp_path)
    assert len(second["warnings"]) == 1 and "damaged cache entry rebuilt" in second["warnings"][0]
    assert second["M"] == first["M"] and "\n" not in second["warnings"][0]
    for so in tmp_path.glob("*.so"):
        so.write_bytes(b"not an extension")
    third = probe(tmp_path)
    assert len(third["warnings"]) == 1 and "damaged C build rebuilt" in third["warnings"][0]
    assert third["M"] == first["M"] and probe(tmp_path)["warnings"] == []


def test_without_a_compiler_the_numpy_code_runs_with_one_warning(tmp_path):
    out = probe(tmp_path, env={"CC": str(tmp_path / "nowhere" / "cc")})
    assert out["backend"] == "numpy"
    assert len(out["warnings"]) == 1
    assert "using the generated NumPy code, not C: no C compiler" in out["warnings"][0]
    robot = symne.load_robot("planar2r")
    assert close(out["M"], symne.mass_matrix(robot, np.linspace(-1, 1, 2)))


def test_without_a_compiler_fallback_false_raises_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setenv("SYMNE_CACHE_DIR", str(tmp_path))
    monkeypatch.setenv("CC", str(tmp_path / "nowhere" / "cc"))
    with pytest.raises(CompileError, match=r"^symne.compile\(planar2r\): no C compiler: .*nowhere/cc"):
        symne.compile("planar2r", fallback=False)
    with pytest.warns(CompileWarning, match="not C: no C compiler"):
        dyn = symne.compile("planar2r")
    bad = np.array([0.0, np.nan])
    with pytest.raises(ValueError, match="q: expected finite values"):
        dyn.mass_matrix(bad)  # the NumPy engine refuses NaN as the library does


NO_CFFI = "import sys; sys.modules['cffi'] = None  # import cffi now raises ImportError\n"


def test_without_cffi_compile_falls_back_and_names_cffi(tmp_path):
    out = probe(tmp_path, extra=NO_CFFI)
    assert out["backend"] == "numpy" and len(out["warnings"]) == 1
    assert "cffi is not installed" in out["warnings"][0]


def _simulate(cwd, cache_dir, *args, env=None, extra=""):
    full = {**os.environ, "SYMNE_CACHE_DIR": str(cache_dir), **(env or {})}
    full.pop("SYMNE_BUILD_DIR", None)
    code = extra + "import sys; from symne.cli import main; sys.exit(main())"
    cmd = [sys.executable, "-c", code, "simulate", "lwr3", "--duration", "0.5", *args]
    return subprocess.run(cmd, env=full, capture_output=True, text=True, cwd=cwd)


def test_simulate_without_cffi_falls_back_in_one_line(tmp_path):
    result = _simulate(tmp_path, tmp_path / "cache", extra=NO_CFFI)
    assert result.returncode == 0, result.stderr
    assert result.stderr.strip().count("\n") == 0 and "cffi is not installed" in result.stderr
    assert "dynamics: generated NumPy (symne.compile)" in result.stdout
    explicit = _simulate(tmp_path, tmp_path / "cache", "--backend", "c", extra=NO_CFFI)
    assert explicit.returncode == 2 and explicit.stdout == ""
    assert explicit.stderr.startswith("Error: --backend c: ") and explicit.stderr.count("\n") == 1


def test_simulate_without_a_compiler_falls_back_in_one_line(tmp_path):
    env = {"CC": "/nonexistent/cc"}
    result = _simulate(tmp_path, tmp_path / "cache", env=env)
    assert result.returncode == 0, result.stderr
    assert "no C compiler: '/nonexistent/cc'" in result.stderr and "Traceback" not in result.stderr
    explicit = _simulate(tmp_path, tmp_path / "cache", "--backend", "c", env=env)
    assert (
        explicit.returncode == 2 and "no C compiler" in explicit.stderr and "Traceback" not in explicit.stderr
    )


def test_simulate_beside_a_stale_generated_package_uses_the_compiled_route_and_says_why(tmp_path):
    stale = tmp_path / "generated" / "lwr3"
    stale.mkdir(parents=True)
    (tmp_path / "generated" / "__init__.py").write_text("")
    (stale / "__init__.py").write_text('FINGERPRINT = "0123456789abcdef"\nraise ImportError("stale")\n')
    result = _simulate(tmp_path, os.environ["SYMNE_CACHE_DIR"], "--json")
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary["backend"] == "compiled C (symne.compile)"
    (note,) = summary["backend_notes"]
    assert note.startswith("generated/lwr3 in this folder not used: it is stale (model 0123456789abcdef")
    plain = _simulate(tmp_path, os.environ["SYMNE_CACHE_DIR"])
    assert "dynamics: compiled C (symne.compile)" in plain.stdout
    assert "note: generated/lwr3 in this folder not used: it is stale" in plain.stderr


def test_generated_build_key_covers_cffi_and_the_compiler(monkeypatch):
    from symne.codegen.package import forget_package, import_package

    package = import_package(ROOT / "tests" / "golden" / "generated" / "planar2r", "_golden_planar2r_key")
    try:
        import importlib.util

        build = importlib.import_module("_golden_planar2r_key.build")
        key = build._key()
        monkeypatch.setattr(build, "cffi_version", lambda: None)
        assert build._key() != key
        monkeypatch.undo()
        monkeypatch.setenv("CC", "/nonexistent/cc")
        assert build._key() != key
        assert "no C compiler" in build._missing()
        monkeypatch.undo()
        # Python >= 3.12 without setuptools: cffi cannot compile, and the error says what to install.
        find_spec = importlib.util.find_spec
        monkeypatch.setattr(sys, "version_info", (3, 12, 0, "final", 0))
        monkeypatch.setattr(
            importlib.util, "find_spec", lambda n, *a: None if n == "setuptools" else find_spec(n, *a)
        )
        assert build._missing().startswith("setuptools is not installed")
    finally:
        forget_package(package.__name__)


def test_compile_without_cache_builds_in_a_temporary_directory():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        dyn = symne.compile("planar2r", cache=False)
    assert not str(dyn.path).startswith(str(store.cache_root()))
    q = np.array([0.1, 0.2])
    assert close(dyn.gravity_torques(q), symne.gravity_torques(dyn.robot, q))


def test_auto_leaves_robots_beyond_twelve_joints_to_the_library():
    from symne.bench.chains import random_dh_robot
    from symne.control.backends import LibraryDynamics

    robot = random_dh_robot(13)
    with pytest.warns(CompileWarning, match="13 joints: not compiled automatically beyond 12"):
        obs = symne.MomentumObserver(robot, gains=1.0, dt=1e-3)
    assert isinstance(obs.backend, LibraryDynamics)


def test_routines_split_into_parts_give_the_same_numbers(monkeypatch):
    """Large routines are chains of C functions (symne/codegen/c_parts.py); force it on every routine."""
    from symne.codegen import c_parts

    monkeypatch.setattr(c_parts, "SPLIT_ABOVE", 5)
    monkeypatch.setattr(c_parts, "PART_SIZE", 4)
    dyn = symne.compile("lwr3", cache=False, fallback=False)
    source = next(Path(dyn.path).glob("*_dynamics.c")).read_text()
    assert "lwr3_mass_matrix_part1(" in source and "scratch[" in source
    r = dyn.robot
    for shape in [(), (3,)]:
        q, qd, a, b = _states(r, shape, seed=7)
        assert close(dyn.mass_matrix(q), symne.mass_matrix(r, q))
        assert close(dyn.coriolis_transpose_qd(q, qd), symne.coriolis_transpose_qd(r, q, qd))
        assert close(dyn.coriolis_matrix(q, qd), symne.coriolis_matrix(r, q, qd))
        assert close(dyn.rnea(q, qd, a), symne.rnea(r, q, qd, a))
        assert close(dyn.passivity_torque(q, qd, a, b), symne.passivity_torque(r, q, qd, a, b))


@pytest.mark.parametrize("variant", ["1110", "christoffel"])
def test_each_variant_compiles_and_forms_the_other_matrices(variant):
    """Of 0001 and 1110 one C* has a routine, the other is 2 C_chr - C*; both equal the numeric API."""
    from symne.compiled import names

    dyn = symne.compile("puma560", variant=variant, fallback=False)
    derived, _, base = names.derived_matrix(dyn.variant)
    assert str(base) == ("1110" if variant == "1110" else "0001") and str(derived) != str(base)
    assert names.matrix_routine(derived) not in dyn._engine.package.FUNCTIONS
    r = dyn.robot
    q, qd, a, b = _states(r, (3,), seed=9)
    for v in dyn.coriolis_variants:
        assert close(dyn.coriolis_matrix(q, qd, variant=v), symne.coriolis_matrix(r, q, qd, variant=v)), v
    assert close(dyn.passivity_torque(q, qd, a, b), symne.passivity_torque(r, q, qd, a, b, variant=variant))
