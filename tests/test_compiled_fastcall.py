"""Single-state fast calls (symne/codegen/fastcall.c) against the Python paths they wrap.

symne.compile's methods and a generated package's c_backend functions both go through the package's
fast-call extension (its build.fastcall()).

The extension only shortens the way into C for a float64 state of shape ``(N,)``; every other call,
and every error, must go to the Python function behind it, with the same numbers and messages.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import symne
import symne.compiled.names
from symne.cbuild import compiler
from symne.codegen import generate_package, import_package
from symne.errors import ArgumentError

ROOT = Path(__file__).resolve().parent.parent
ARM = ROOT / "tests" / "data" / "arm_fixed_offsets.urdf"

pytestmark = pytest.mark.skipif(compiler() is None, reason="no C compiler: no compiled calls")


@pytest.fixture(scope="module", params=["lwr3", str(ARM)], ids=["lwr3", "urdf-arm"])
def dyn(request):
    d = symne.compile(request.param, fallback=False)
    if d._engine.fastcall is None:
        pytest.fail("the fast-call extension did not build, though a C compiler is here")
    return d


def _calls(d):
    """Each single-state method with its arguments, by name."""
    n = d.DOF
    rng = np.random.default_rng(3)
    q, qd, a, b = rng.uniform(-1.5, 1.5, size=(4, n))
    return {
        "mass_matrix": (q,),
        "gravity_torques": (q,),
        "coriolis_vector": (q, qd),
        "momentum": (q, qd),
        "observer_terms": (q, qd),
        "inverse_dynamics": (q, qd, a),
        "coriolis_transpose_qd": (q, qd),
        "passivity_torque": (q, qd, a, b),
        "coriolis_matrix": (q, qd),
    }


def test_methods_are_fast_calls_with_their_own_names_and_docs(dyn):
    for name in ("mass_matrix", "coriolis_vector", "inverse_dynamics", "observer_terms"):
        method = getattr(dyn, name)
        assert type(method).__name__ == "FastCall"
        assert method.__name__ in (name, "observer_terms")
        assert method.__doc__ == getattr(type(dyn), name).__doc__
    derived = symne.compiled.names.matrix_routine(symne.compiled.names.derived_matrix(dyn.variant)[0])
    for routine, call in dyn._calls.items():
        # The one C* formed as 2 C_chr - C*_base is a Python function of two fast calls.
        assert type(call).__name__ == ("function" if routine == derived else "FastCall"), routine


def test_fast_and_python_paths_give_the_same_bits(dyn):
    for name, args in _calls(dyn).items():
        got = getattr(dyn, name)(*args)
        routine = {"coriolis_matrix": None}.get(name, name)
        if routine is None:
            python = dyn._matrix_calls[None].fallback(*args)
        else:
            python = dyn._calls[routine].fallback(*args)
        assert got.dtype == np.float64 and got.flags.c_contiguous and got.flags.owndata, name
        np.testing.assert_array_equal(got, python, err_msg=name)
        # ... and the numeric API, to round-off.
    r = dyn.robot
    q, qd = _calls(dyn)["coriolis_vector"]
    assert np.allclose(
        dyn.coriolis_matrix(q, qd, variant="christoffel"),
        symne.coriolis_matrix(r, q, qd, variant="christoffel"),
        atol=1e-12,
    )
    assert np.allclose(dyn.mass_matrix(q), symne.mass_matrix(r, q), atol=1e-12)


def test_every_other_call_goes_to_the_python_path(dyn):
    n = dyn.DOF
    q = np.linspace(-1, 1, n)
    want = dyn.mass_matrix(q)
    assert np.array_equal(dyn.mass_matrix(list(q)), want)  # a list
    assert np.array_equal(
        dyn.mass_matrix(q.astype(np.float32)), dyn.mass_matrix(q.astype(np.float32).astype(float))
    )
    assert np.array_equal(dyn.mass_matrix(np.repeat(q, 2)[::2]), want)  # not contiguous
    assert np.array_equal(dyn.mass_matrix(q=q), want)  # a keyword
    assert dyn.mass_matrix(np.stack([q, q])).shape == (2, n, n)  # a batch
    big_endian = q.astype(">f8")
    assert np.array_equal(dyn.mass_matrix(big_endian), want)


def test_errors_are_the_python_paths_one_liners(dyn):
    n = dyn.DOF
    q = np.zeros(n)
    bad = q.copy()
    bad[1] = np.nan
    with pytest.raises(ArgumentError, match="qd") as fast:
        dyn.coriolis_vector(q, bad)
    with pytest.raises(ArgumentError) as slow:
        dyn._calls["coriolis_vector"].fallback(q, bad)
    assert str(fast.value) == str(slow.value)
    with pytest.raises(ArgumentError, match=rf"q: expected shape .* N = {n} joints"):
        dyn.mass_matrix(np.zeros(n + 1))
    with pytest.raises(TypeError):
        dyn.mass_matrix(q, q)


def test_disabled_or_without_a_compiler_the_python_functions_run(tmp_path):
    """``SYMNE_FASTCALL=0``: plain Python functions, the same numbers (a new process, its own cache)."""
    code = textwrap.dedent(
        """
        import numpy as np, symne
        d = symne.compile("lwr3", fallback=False)
        q = np.linspace(-1, 1, 7)
        print(type(d.mass_matrix).__name__, repr(d.mass_matrix(q).sum()))
        """
    )
    out = {}
    for flag in ("0", "1"):
        env = {**os.environ, "SYMNE_FASTCALL": flag}
        proc = subprocess.run(
            [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
        )
        out[flag] = proc.stdout.split()
    assert out["0"][0] == "function" and out["1"][0] == "FastCall"
    assert out["0"][1] == out["1"][1]


def test_the_extension_is_built_once_and_atomically(dyn, tmp_path, monkeypatch):
    """A build into a fresh folder leaves one finished file, which the next call reuses."""
    build = dyn._engine.package.build
    monkeypatch.setenv("SYMNE_BUILD_DIR", str(tmp_path))
    first = build.fastcall()
    (path,) = [p for p in tmp_path.iterdir()]  # no temporary folder left behind
    assert path.name.startswith("_symne_fastcall_") and first is not None
    stamp = path.stat().st_mtime_ns
    assert build.fastcall() is not None and path.stat().st_mtime_ns == stamp
    # Another robot's package (its fastcall.c differs in the banner line only) shares the build.
    other = symne.compile("puma560", fallback=False)._engine.package.build
    assert other.ROBOT != build.ROBOT and other.fastcall() is not None
    assert [p.name for p in tmp_path.glob("_symne_fastcall_*")] == [path.name]
    monkeypatch.setenv("SYMNE_FASTCALL", "0")
    assert build.fastcall() is None


def test_generated_package_functions_are_fast_calls(tmp_path, monkeypatch):
    """A package's c_backend: FastCall objects with the cffi functions' numbers, names and docstrings;
    a NaN still passes through, as the generated functions document."""
    monkeypatch.setenv("SYMNE_BUILD_DIR", str(tmp_path / "build"))
    out = generate_package("puma560", tmp_path / "puma560", targets="c")
    package = import_package(out, "_fastcall_test_puma560")
    c = package.c_backend
    rng = np.random.default_rng(4)
    q, qd, a, b = rng.uniform(-1, 1, size=(4, 6))
    args = {"q": q, "qd": qd, "qdd": a, "qd_r": a, "qdd_r": b}
    for name in package.FUNCTIONS:
        function = getattr(c, name)
        assert type(function).__name__ == "FastCall" and function.__name__ == name, name
        assert function.__doc__ == function.fallback.__doc__
        inputs = [
            args[x] for x in function.fallback.__code__.co_varnames[: function.fallback.__code__.co_argcount]
        ]
        np.testing.assert_array_equal(function(*inputs), function.fallback(*inputs), err_msg=name)
    bad = qd.copy()
    bad[2] = np.nan
    assert np.isnan(c.coriolis_vector(q, bad)).all()
    assert c.mass_matrix(np.stack([q, q])).shape == (2, 6, 6)
