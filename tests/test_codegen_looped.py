"""The looped representation (symne/codegen/looped.py) against the numeric API and against unrolled code.

Every generated routine, in both backends, on 1000 random states (the checks of
``test_codegen_numeric.check_backend``: symne's numeric API for the NE* terms, the Christoffel
matrix from exact derivatives of ``M``, ``Mdot = C + C^T``, one state equal to the batch's first row):

* N = 7: a dense random 7R chain and lwr3, looped and unrolled, which must also agree with each
  other; the Christoffel routines by the recursion and, for lwr3 (and, slow, the dense chain), by
  the closed form;
* N = 20: a random dense chain with prismatic joints and rotors (two joint kinds, so the loop
  bodies branch on the per-link kind table), where ``auto`` writes everything as loops.

Plus: looped packages are the same bytes whatever the hash seed, and ``auto`` chooses as
documented.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import random_robot, rel_err
from test_codegen_numeric import CC, TOLERANCE, check_backend, references

import symne
from symne.codegen import ROUTINE_NAMES, generate_package, import_package
from symne.codegen import looped as looped_module
from symne.codegen.routines import catalogue
from symne.loaders import dump_robot

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module", autouse=True)
def build_dir(tmp_path_factory):
    """Build C backends in a directory of this module, not the user's cache."""
    path = tmp_path_factory.mktemp("symne-build-looped")
    mp = pytest.MonkeyPatch()
    mp.setenv("SYMNE_BUILD_DIR", str(path))
    yield path
    mp.undo()


def dense_7r():
    """A random 7R chain with dense geometry (origin/DH/MDH placements, rotors): every constant counts."""
    return random_robot(np.random.default_rng(7), 7, prismatic=False)


def dense_20():
    """A random 20-joint chain, revolute and prismatic, with rotors."""
    robot = random_robot(np.random.default_rng(20), 20)
    assert {"R", "P"} <= set(robot.joint_types)
    return robot


_PACKAGES: dict = {}


def package(tmp_path_factory, key, robot, **options):
    """Generate once per module: ``key`` names the package."""
    if key not in _PACKAGES:
        out = generate_package(robot, tmp_path_factory.mktemp("gen") / key, **options)
        _PACKAGES[key] = import_package(out, f"_codegen_looped_{key}")
    return _PACKAGES[key]


@pytest.fixture(scope="module")
def chain7():
    return dense_7r()


@pytest.fixture(scope="module")
def chain20():
    return dense_20()


#: Routines that call another (``*_christoffel`` names of factorization-independent terms).
ALIASES = frozenset(s.name for s in catalogue("recursion") if s.alias)


def _looped_count(pkg) -> int:
    """How many of the package's own (non-alias) routines are loops."""
    own = [n for n in ROUTINE_NAMES if n not in ALIASES]
    docs = [" ".join(getattr(pkg.numpy_backend, n).__doc__.split()) for n in own]
    return sum("Written as loops over per-link constant tables" in d for d in docs)


def _check(pkg, robot, backend):
    if backend == "c" and CC is None:
        pytest.skip("no C compiler")
    b = pkg.numpy_backend if backend == "numpy" else pkg.c_backend
    check_backend(b, robot)
    # The Christoffel routines against the numeric API's christoffel variant too.
    (q, qd, qd_r, qdd_r), _ = references(robot)["passivity_torque_christoffel"]
    want = symne.coriolis_matrix(robot, q, qd, variant="christoffel")
    assert rel_err(b.coriolis_matrix_christoffel(q, qd), want) < TOLERANCE
    want = symne.passivity_torque(robot, q, qd, qd_r, qdd_r, variant="christoffel")
    assert rel_err(b.passivity_torque_christoffel(q, qd, qd_r, qdd_r), want) < TOLERANCE


@pytest.mark.parametrize("backend", ["numpy", "c"])
@pytest.mark.parametrize("representation", ["looped", "unrolled", "auto", "composite"])
def test_dense_7r_agrees_with_the_numeric_api(representation, backend, chain7, tmp_path_factory):
    pkg = package(tmp_path_factory, f"dense7_{representation}", chain7, representation=representation)
    composite = {"mass_matrix", "coriolis_matrix_christoffel"}
    expected = {
        "looped": len(ROUTINE_NAMES) - len(ALIASES),
        "unrolled": 0,
        "auto": len(looped_module.MATRICES - composite),  # M and the Christoffel C by composite bodies
        "composite": 0,
    }
    assert _looped_count(pkg) == expected[representation]
    routes = {name: pkg.OPERATION_COUNTS[name]["route"] for name in composite}
    by_composite = representation in ("auto", "composite")
    assert (
        set(routes.values()) == {"composite bodies"}
        if by_composite
        else "composite bodies" not in routes.values()
    )
    _check(pkg, chain7, backend)


@pytest.mark.parametrize("backend", ["numpy", "c"])
@pytest.mark.parametrize("christoffel", ["recursion", "closed-form"])
def test_lwr3_looped_agrees_with_the_numeric_api(christoffel, backend, tmp_path_factory):
    """lwr3 in loops (the closed-form Christoffel routines stay expressions, the rest loops)."""
    robot = symne.load_robot("lwr3")
    key = f"lwr3_looped_{christoffel.replace('-', '_')}"
    pkg = package(tmp_path_factory, key, robot, representation="looped", christoffel=christoffel)
    routes = pkg.OPERATION_COUNTS["coriolis_matrix_christoffel"]["route"]
    assert routes == ("NE*" if christoffel == "recursion" else "closed form")
    _check(pkg, robot, backend)


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["numpy", "c"])
def test_dense_7r_closed_form_christoffel_agrees(backend, chain7, tmp_path_factory):
    """The closed form of a dense 7R chain (minutes of code generation: the reason for the recursion)."""
    pkg = package(tmp_path_factory, "dense7_closed_form", chain7, christoffel="closed-form")
    assert pkg.OPERATION_COUNTS["coriolis_matrix_christoffel"]["route"] == "closed form"
    _check(pkg, chain7, backend)


@pytest.mark.parametrize("backend", ["numpy", "c"])
def test_dense_20_agrees_with_the_numeric_api(backend, chain20, tmp_path_factory):
    pkg = package(tmp_path_factory, "dense20", chain20)  # auto: loops, M and the Christoffel C composite
    assert _looped_count(pkg) == len(ROUTINE_NAMES) - len(ALIASES) - 2
    assert pkg.OPERATION_COUNTS["coriolis_matrix_christoffel"]["route"] == "composite bodies"
    c_source = next(Path(pkg.__file__).parent.glob("*_dynamics.c")).read_text()
    assert "_KIND[20]" in c_source  # two joint kinds: one body each, chosen per link
    _check(pkg, chain20, backend)


def _outputs(backend, robot):
    refs = references(robot, seed=5)
    return {name: getattr(backend, name)(*args) for name, (args, _) in refs.items()}


@pytest.mark.parametrize("which", ["dense7", "lwr3"])
def test_looped_and_unrolled_agree(which, chain7, tmp_path_factory):
    """The same routines, two representations: equal to 1e-12 on 1000 states, in C (NumPy above)."""
    if CC is None:
        pytest.skip("no C compiler")
    if which == "dense7":
        robot = chain7
        a = package(tmp_path_factory, "dense7_looped", robot, representation="looped")
        b = package(tmp_path_factory, "dense7_unrolled", robot, representation="unrolled")
    else:
        robot = symne.load_robot("lwr3")
        a = package(tmp_path_factory, "lwr3_looped_recursion", robot, representation="looped")
        sys.path.insert(0, str(ROOT))
        try:
            import generated.lwr3 as b  # the committed package: unrolled
        finally:
            sys.path.remove(str(ROOT))
        assert _looped_count(b) == 0
    for backend in ("numpy_backend", "c_backend"):
        got, want = _outputs(getattr(a, backend), robot), _outputs(getattr(b, backend), robot)
        for name in ROUTINE_NAMES:
            assert rel_err(got[name], want[name]) < TOLERANCE, (which, backend, name)


def test_mixed_joint_kinds_looped_and_unrolled_agree(tmp_path_factory):
    """A short chain of revolute and prismatic joints in loops: the kind table picks each link's body."""
    robot = random_robot(np.random.default_rng(3), 5)
    assert {"R", "P"} <= set(robot.joint_types)
    a = package(tmp_path_factory, "mixed5_looped", robot, representation="looped", targets="numpy")
    b = package(tmp_path_factory, "mixed5_unrolled", robot, representation="unrolled", targets="numpy")
    got, want = _outputs(a.numpy_backend, robot), _outputs(b.numpy_backend, robot)
    for name in ROUTINE_NAMES:
        assert rel_err(got[name], want[name]) < TOLERANCE, name
    check_backend(a.numpy_backend, robot)


def _tree(folder: Path) -> dict:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file()}


def test_looped_packages_are_the_same_bytes_across_runs_and_hash_seeds(tmp_path):
    robot = random_robot(np.random.default_rng(11), 4)
    path = tmp_path / "mixed4.toml"
    path.write_text(dump_robot(robot))
    trees = []
    for seed in ("0", "4242"):
        out = tmp_path / f"pkg{seed}"
        cmd = [sys.executable, str(ROOT / "cli.py"), "codegen", str(path), "--out", str(out), "-q"]
        cmd += ["--representation", "looped"]
        env = {**os.environ, "PYTHONHASHSEED": seed}
        subprocess.run(cmd, check=True, env=env, capture_output=True, text=True)
        trees.append(_tree(out))
    assert trees[0] == trees[1]
    assert b"_T[" in next(v for k, v in trees[0].items() if k.endswith("_dynamics.c"))


def test_auto_chooses_by_size_and_density():
    lwr3, chain7 = symne.load_robot("lwr3"), dense_7r()
    assert looped_module.looped_names("auto", lwr3) == frozenset()  # sparse DH table: unrolled
    composite = frozenset({"mass_matrix", "coriolis_matrix_christoffel"})
    assert looped_module.composite_names("auto", lwr3) == frozenset()  # the sweeps fold its zeros
    assert looped_module.composite_names("auto", chain7) == composite
    assert looped_module.looped_names("auto", chain7) == looped_module.MATRICES - composite
    big = random_robot(np.random.default_rng(1), looped_module.LOOPED_FROM_DOF)
    assert looped_module.looped_names("auto", big) == frozenset(ROUTINE_NAMES) - composite
    assert looped_module.looped_names("unrolled", big) == frozenset()
    assert looped_module.composite_names("unrolled", big) == frozenset()
    # The package's own C* is the Christoffel one: composite bodies too; the closed-form route keeps
    # its Christoffel C.
    chr_names = looped_module.composite_names(
        "composite", lwr3, christoffel="closed-form", variant="christoffel"
    )
    assert chr_names == {"mass_matrix", "coriolis_matrix_ne"}
    closed = looped_module.looped_names("looped", lwr3, christoffel="closed-form")
    assert "coriolis_matrix_christoffel" not in closed and "coriolis_matrix_ne" in closed


@pytest.mark.parametrize("backend", ["numpy", "c"])
def test_helical_revolute_prismatic_chain_in_loops(backend, tmp_path_factory):
    """All three joint kinds in one chain: three loop bodies, the helical one reading its pitch from
    the table; looped agrees with unrolled and with the numeric API on 1000 states."""
    robot = random_robot(np.random.default_rng(1), 6, helical=True)
    assert set(robot.joint_types) == {"R", "P", "H"}
    a = package(tmp_path_factory, "helical6_looped", robot, representation="looped")
    b = package(tmp_path_factory, "helical6_unrolled", robot, representation="unrolled", targets="numpy")
    source = next(Path(a.__file__).parent.glob("*_dynamics.c")).read_text()
    assert "2 helical" in source and "pitch" in source
    _check(a, robot, backend)
    got = _outputs(getattr(a, f"{backend}_backend"), robot)
    want = _outputs(b.numpy_backend, robot)
    for name in ROUTINE_NAMES:
        assert rel_err(got[name], want[name]) < TOLERANCE, name
