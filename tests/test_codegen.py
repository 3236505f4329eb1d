"""symne codegen: golden files, byte-stable output, printers, operation counts, the CLI's errors,
atomic writes, the staleness check, and the NumPy module standing alone.

Golden files live in ``tests/golden/generated/<robot>`` (a ``generated`` folder,
so linters skip them like the committed ``generated/``): planar2r, the
degenerate planar case, and spatial3, a spatial chain.  No test writes them:
after an intended change to the output, regenerate them with
``python -m tests.golden.regenerate`` and review the diff.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
import symengine as se
import sympy
from conftest import random_robot, random_state, rel_err
from golden.regenerate import GOLDENS
from golden.regenerate import render as render_golden
from reference_models import lagrangian_terms, raw_from_toml

import symne
from symne.cli import main
from symne.codegen import CodegenError, OutputError, generate_package, render_files
from symne.codegen.check import check_package, find_packages, generated_with, regenerate_command
from symne.codegen.expressions import count_ops, to_sympy
from symne.codegen.observer_step import c_view
from symne.codegen.output import write_package
from symne.codegen.printers import BatchNumPyPrinter, CPrinter, slots
from symne.codegen.render import TARGETS, PackageMeta, identifier, render_package
from symne.codegen.routines import MAX_TERMS, _split_long_sums, build_routines
from symne.codegen.terms import SymbolicDynamics
from symne.loaders import dump_robot

ROOT = Path(__file__).resolve().parent.parent
GOLDEN_ROOT = ROOT / "tests" / "golden" / "generated"
GOLDEN = GOLDEN_ROOT / "planar2r"


def tree(path: Path) -> dict[str, bytes]:
    """Every file under ``path`` (relative name -> bytes), build caches aside."""
    return {
        p.relative_to(path).as_posix(): p.read_bytes()
        for p in sorted(path.rglob("*"))
        if p.is_file() and "__pycache__" not in p.parts
    }


# --- golden files and byte stability ------------------------------------------------


@pytest.mark.parametrize("golden", sorted(GOLDENS))
def test_golden_packages(golden):
    files = render_golden(golden)
    expected = tree(GOLDEN_ROOT / golden)
    assert sorted(expected) == sorted(files)
    for name, text in files.items():
        assert text.encode() == expected[name], f"{name} differs: python -m tests.golden.regenerate, review"


def test_golden_spatial_code_agrees_with_symne_and_the_lagrangian():
    """The golden NumPy code of a spatial chain, run: against the library and the independent Lagrangian."""
    import importlib.util

    robot_file = ROOT / "tests" / "golden" / "spatial3.toml"
    robot, raw = symne.load_robot(str(robot_file)), raw_from_toml(robot_file)
    assert robot.joint_types == "RRP" and np.linalg.norm(np.cross(robot.gravity, [0, 0, 1])) > 1
    spec = importlib.util.spec_from_file_location(
        "spatial3_numpy", GOLDEN_ROOT / "spatial3" / "numpy_backend.py"
    )
    code = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(code)
    rng = np.random.default_rng(3)
    states = random_state(rng, robot, batch=(4,))
    q, qd, qd_r, qdd = states["q"], states["qd"], states["qd_a"], states["qdd"]
    library = {
        "mass_matrix": symne.mass_matrix(robot, q),
        "gravity_torques": symne.gravity_torques(robot, q),
        "coriolis_vector": symne.coriolis_vector(robot, q, qd),
        "coriolis_transpose_qd": symne.coriolis_transpose_qd(robot, q, qd),
        "momentum": symne.momentum(robot, q, qd),
        "inverse_dynamics": symne.rnea(robot, q, qd, qdd),
        "passivity_torque": symne.passivity_torque(robot, q, qd, qd_r, qdd),
    }
    generated = {
        "mass_matrix": code.mass_matrix(q),
        "gravity_torques": code.gravity_torques(q),
        "coriolis_vector": code.coriolis_vector(q, qd),
        "coriolis_transpose_qd": code.coriolis_transpose_qd(q, qd),
        "momentum": code.momentum(q, qd),
        "inverse_dynamics": code.inverse_dynamics(q, qd, qdd),
        "passivity_torque": code.passivity_torque(q, qd, qd_r, qdd),
    }
    for name, value in generated.items():
        assert rel_err(value, library[name]) < 1e-12, name
    for k in range(4):
        oracle = lagrangian_terms(raw, q[k], qd[k])
        assert rel_err(generated["mass_matrix"][k], oracle["M"]) < 1e-10
        assert rel_err(generated["gravity_torques"][k], oracle["g"]) < 1e-10
        assert rel_err(generated["coriolis_vector"][k], oracle["c"]) < 1e-10
        assert rel_err(generated["coriolis_transpose_qd"][k], oracle["C^T qd"]) < 1e-10
        tau = oracle["M"] @ qdd[k] + oracle["c"] + oracle["g"]
        assert rel_err(generated["inverse_dynamics"][k], tau) < 1e-10


def test_every_generated_file_opens_with_the_generated_line():
    robot = symne.load_robot("planar2r")
    files = render_files(robot)
    for name, text in files.items():
        first = text.splitlines()[0]
        assert f"@generated by symne {symne.__version__} from robot planar2r" in first, name
        assert f"(fingerprint {robot.fingerprint()}) -- do not edit" in first, name
        assert first.startswith("/* " if name.endswith((".c", ".h")) else "# "), name


@pytest.fixture(scope="module")
def spatial_robot_file(tmp_path_factory):
    """A 3-joint spatial robot with a prismatic joint, as a robot file."""
    robot = random_robot(np.random.default_rng(11), 3)
    assert "P" in robot.joint_types and "R" in robot.joint_types
    path = tmp_path_factory.mktemp("robot") / "spatial3.toml"
    path.write_text(dump_robot(robot))
    return path


def _generate_in_subprocess(robot_file: Path, out: Path, seed: str):
    env = {**os.environ, "PYTHONHASHSEED": seed}
    cmd = [sys.executable, str(ROOT / "cli.py"), "codegen", str(robot_file), "--out", str(out), "-q"]
    subprocess.run(cmd, check=True, env=env, capture_output=True, text=True)
    return tree(out)


def test_same_bytes_across_runs_and_hash_seeds(spatial_robot_file, tmp_path):
    first = _generate_in_subprocess(spatial_robot_file, tmp_path / "a", "0")
    second = _generate_in_subprocess(spatial_robot_file, tmp_path / "b", "4242")
    assert sorted(first) == ["__init__.py", "build.py", "c_backend.py", "fastcall.c", "numpy_backend.py"] + [
        "random3_dynamics.c",
        "random3_dynamics.h",
    ]
    assert first == second


# --- expressions, operation counts, printers ----------------------------------------------


def _corpus():
    x, y, z, w = se.symbols("x y z w")
    return [
        x + y,
        x - y,
        -x - y,
        -x * y + z,
        2.5 * x * y - 1.5 * z,
        se.sin(x) * se.cos(y) + 0.5 * x,
        x**2 * y**3 - se.cos(z) ** 2,
        x / y,
        (x + y) * (z - w) - x * (y + 0.25 * z),
        -(x * y) * se.sin(w + z),
    ]


def test_count_ops_matches_sympy_count_ops():
    for e in _corpus():
        assert count_ops([e]) == sympy.count_ops(to_sympy(e)), e


def test_count_ops_counts_shared_subexpressions_every_time():
    x, y = se.symbols("x y")
    shared = se.sin(x) * y + x  # 3 operations
    # (shared) * cos(shared) + shared: one ADD, one MUL, one COS and shared three times.
    assert count_ops([shared * se.cos(shared) + shared]) == 3 + 3 * 3


def test_to_sympy_keeps_the_tree_and_the_value():
    values = {"x": 0.3, "y": -1.7, "z": 2.2, "w": 0.9}
    for e in _corpus():
        s = to_sympy(e)
        got = float(s.subs({sympy.Symbol(k): v for k, v in values.items()}))
        want = float(e.subs({se.Symbol(k): v for k, v in values.items()}))
        assert got == pytest.approx(want, rel=1e-15)
    two = to_sympy(2 * (se.Symbol("x") + se.Symbol("y")))
    assert two.is_Mul  # SymPy would have distributed the 2


def test_printers_map_symbols_to_slots_and_keep_every_bit():
    q1, qd0, t = sympy.symbols("q_1 qd_0 x3")
    value = 0.1 + 0.2  # 0.30000000000000004: 15 digits would lose it
    e = sympy.Mul(sympy.Float(value), sympy.cos(q1), qd0**2, t, evaluate=False)
    c = CPrinter(slots(("q", "qd"), 2, "c")).doprint(e)
    py = BatchNumPyPrinter(slots(("q", "qd"), 2, "numpy")).doprint(e)
    assert c == "0.30000000000000004*cos(q[1])*qd[0]*qd[0]*x3"  # factors in canonical order (order="none")
    assert py == "0.30000000000000004*numpy.cos(q[..., 1])*qd[..., 0]**2*x3"
    assert CPrinter({}).doprint(sympy.Symbol("a") ** 7) == "pow(a, 7)"


@pytest.mark.parametrize("terms", [1, 2, 64, 65, 128, 129, 1000])
def test_long_sums_become_chains_of_partial_sums_with_the_same_arithmetic(terms):
    xs = se.symbols(f"a0:{terms}")
    e = se.Add(*xs)
    temporaries, (result,) = _split_long_sums([], [e])
    for _, v in temporaries + [(None, result)]:
        assert not isinstance(v, se.Add) or len(v.args) <= MAX_TERMS + 1
    assert count_ops([v for _, v in temporaries] + [result]) == count_ops([e])
    for symbol, value in reversed(temporaries):
        result = result.subs({symbol: value})
    assert se.expand(result - e) == 0


def test_observer_step_prints_the_python_observers_operations_in_their_order():
    """Every statement is printed with its tree intact (``order="none"``, unevaluated): the C rounds
    where symne.control.observer rounds, e.g. ``(p - w) - s``, never ``p - (w + s)``."""
    code = c_view("arm", "arm_observer_terms")["code"]
    assert code == {
        "gain": "gains[i]/(1.0 + gains[i]*obs->dt)",
        "first_w": "p[i]",
        "first_s": "obs->s[i]",
        "held_w": "obs->w[i] + obs->dt*(obs->u_prev[i] + 0.5*(obs->beta_prev[i] + beta[i]))",
        "sampled_w": "obs->w[i] + obs->dt*(0.5*(obs->u_prev[i] + u[i]) + 0.5*(obs->beta_prev[i] + beta[i]))",
        "s": "obs->s[i] + obs->dt*obs->r[i]",
        "r": "obs->gain[i]*((p[i] - w_new[i]) - s_new[i])",
    }


@pytest.mark.skipif(shutil.which("gcc") is None, reason="no C compiler")
def test_a_package_without_observer_terms_has_no_observer_step(tmp_path):
    """symne bench writes packages of a few routines: the observer step comes only with what it calls."""
    robot = symne.load_robot("planar2r")
    meta = PackageMeta(
        symne.__version__, "planar2r", "planar2r", robot.fingerprint(), 2, "RR", "0001", True, TARGETS
    )
    files = render_package(meta, build_routines(SymbolicDynamics(robot), names=["momentum"]))
    assert not any("momentum_observer" in text or "MomentumObserver" in text for text in files.values())
    assert "planar2r_momentum_observer_step" in render_files(robot)["planar2r_dynamics.c"]
    (tmp_path / "planar2r_dynamics.h").write_text(files["planar2r_dynamics.h"])
    (tmp_path / "planar2r_dynamics.c").write_text(files["planar2r_dynamics.c"])
    subprocess.run(
        ["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-c", "planar2r_dynamics.c"],
        cwd=tmp_path,
        check=True,
    )


def test_identifier_from_robot_names():
    assert identifier("lwr3") == "lwr3"
    assert identifier("my-robot v2") == "my_robot_v2"
    assert identifier("6dof") == "robot_6dof"
    assert identifier("class") == "class_"


# --- errors: one line, nothing written ------------------------------------------------------


def _run_cli(capsys, *args):
    code = main(["codegen", *args])
    captured = capsys.readouterr()
    return code, captured.err.strip().splitlines()


@pytest.mark.parametrize(
    "args, expected",
    [
        (["no_such_robot"], "no_such_robot"),
        (["planar2r", "--target", "numpy,fortran"], "unknown target 'fortran': expected numpy or c"),
        (["planar2r", "--target", ","], "expected at least one of numpy, c"),
        (
            ["planar2r", "--variant", "0100"],
            "expected a skew-consistent variant (0001, 1110, christoffel), got 0100",
        ),
        (["planar2r", "--variant", "12"], "expected four bits"),
        (["planar2r", "--representation", "rolled"], "'rolled' is not one of 'auto', 'unrolled', 'looped'"),
    ],
)
def test_bad_arguments_give_one_line_and_write_nothing(capsys, tmp_path, args, expected):
    out = tmp_path / "pkg"
    code, err = _run_cli(capsys, *args, "--out", str(out))
    assert code == 2
    assert len(err) == 1 and err[0].startswith("Error:") and expected in err[0], err
    assert list(tmp_path.iterdir()) == []


def test_unwritable_output_folder_is_one_line_and_nothing_is_written(capsys, tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    code, err = _run_cli(capsys, "planar2r", "--out", str(blocker / "sub" / "pkg"))
    assert code == 2 and len(err) == 1 and "is not a directory" in err[0], err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]


def test_read_only_output_folder(capsys, tmp_path):
    if os.geteuid() == 0:
        code, err, left = _codegen_as_nobody_into_a_read_only_folder()
    else:
        tmp_path.chmod(0o500)
        try:
            code, err = _run_cli(capsys, "planar2r", "--out", str(tmp_path / "pkg"))
        finally:
            tmp_path.chmod(0o700)
        left = list(tmp_path.iterdir())
    assert code == 2 and len(err) == 1 and "not writable" in err[0], err
    assert left == []


def _codegen_as_nobody_into_a_read_only_folder():
    """Root writes into read-only folders, so drop to ``nobody`` (setpriv) for the CLI run."""
    setpriv = shutil.which("setpriv")
    if setpriv is None:
        pytest.skip("running as root and setpriv (util-linux) is missing: cannot drop privileges")
    import pwd
    import tempfile

    nobody = pwd.getpwnam("nobody")
    folder = Path(tempfile.mkdtemp(prefix="symne-read-only-"))
    try:
        os.chown(folder, nobody.pw_uid, nobody.pw_gid)
        folder.chmod(0o500)
        cmd = [setpriv, f"--reuid={nobody.pw_uid}", f"--regid={nobody.pw_gid}", "--clear-groups"]
        cmd += [sys.executable, str(ROOT / "cli.py"), "codegen", "planar2r", "--out", str(folder / "pkg")]
        env = {**os.environ, "HOME": str(folder), "PYTHONDONTWRITEBYTECODE": "1"}
        result = subprocess.run(cmd, capture_output=True, text=True, cwd=folder, env=env)
        return result.returncode, result.stderr.strip().splitlines(), list(folder.iterdir())
    finally:
        shutil.rmtree(folder)


def test_refuses_to_replace_a_folder_it_did_not_generate(capsys, tmp_path):
    precious = tmp_path / "work"
    precious.mkdir()
    (precious / "thesis.tex").write_text("years of work")
    code, err = _run_cli(capsys, "planar2r", "--out", str(precious))
    assert code == 2 and len(err) == 1 and "refusing to replace it" in err[0], err
    assert tree(precious) == {"thesis.tex": b"years of work"}


def test_cli_writes_the_targets_asked_for_with_progress_on_stderr(capsys, tmp_path):
    code = main(["codegen", "planar2r", "--out", str(tmp_path / "p"), "--target", "numpy"])
    captured = capsys.readouterr()
    assert code == 0
    assert sorted(tree(tmp_path / "p")) == ["__init__.py", "numpy_backend.py"]
    stages = captured.err.strip().splitlines()
    assert stages[0].startswith("[1/") and stages[-1].startswith(f"[{len(stages)}/{len(stages)}] write")
    assert captured.out.startswith("wrote ")


def test_cli_representation_is_recorded_and_checked(capsys, tmp_path):
    """``--representation looped`` writes loops over the per-link table even for a small robot; the
    choice is recorded in GENERATED_WITH (only when not auto, so auto packages keep their bytes) and
    the staleness check regenerates with it."""
    out = tmp_path / "p"
    code = main(["codegen", "planar2r", "--out", str(out), "--target", "numpy", "--representation", "looped"])
    capsys.readouterr()
    assert code == 0
    text = (out / "numpy_backend.py").read_text()
    assert "_T = (" in text and "def _k_" in text
    assert generated_with(out)["representation"] == "looped"
    assert check_package(out) == []
    assert "--representation looped" in regenerate_command(out)
    main(["codegen", "planar2r", "--out", str(out), "--target", "numpy"])
    capsys.readouterr()
    assert "representation" not in generated_with(out)
    assert "_T = (" not in (out / "numpy_backend.py").read_text()
    with pytest.raises(CodegenError, match="representation: expected one of auto, unrolled, looped"):
        generate_package("planar2r", tmp_path / "x", representation="rolled")


def test_generate_package_errors_are_value_errors_naming_the_argument(tmp_path):
    with pytest.raises(CodegenError, match="target: unknown target 'cuda'"):
        generate_package("planar2r", tmp_path / "x", targets=["cuda"])
    (tmp_path / "f").write_text("")
    with pytest.raises(OutputError, match="exists and is not a directory"):
        generate_package("planar2r", tmp_path / "f")
    with pytest.raises(symne.RobotModelError):
        generate_package("no_such_robot", tmp_path / "y")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f"]


def test_a_failed_write_leaves_the_previous_package_and_no_debris(tmp_path, monkeypatch):
    out = tmp_path / "pkg"
    write_package(
        {"__init__.py": "# @generated by symne (old)\n", "a.py": "# @generated by symne\nold = 1\n"}, out
    )
    before = tree(out)
    real_open = open
    written = []

    def failing_open(path, *args, **kwargs):
        written.append(path)
        if len(written) == 2:  # the second file: the new package is half written
            raise KeyboardInterrupt
        return real_open(path, *args, **kwargs)

    monkeypatch.setattr("builtins.open", failing_open)
    with pytest.raises(KeyboardInterrupt):
        write_package({"__init__.py": "# @generated by symne (new)\n", "a.py": "new = 1\n", "b.py": ""}, out)
    monkeypatch.undo()
    assert tree(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pkg"]


def test_regenerating_replaces_the_whole_package(tmp_path):
    out = tmp_path / "pkg"
    generate_package("planar2r", out, targets="numpy,c")
    (out / "__pycache__").mkdir()
    generate_package("planar2r", out, targets="numpy")
    assert sorted(tree(out)) == ["__init__.py", "numpy_backend.py"]


# --- the staleness check (CI) -----------------------------------------------------------------


def test_check_passes_on_a_fresh_package_and_names_what_changed(tmp_path):
    out = generate_package("planar2r", tmp_path / "planar2r", targets="numpy,c")
    assert find_packages(tmp_path) == [out]
    assert check_package(out) == []
    with open(out / "planar2r_dynamics.c", "a") as f:
        f.write("/* a hand edit */\n")
    (out / "notes.txt").write_text("")
    (out / "numpy_backend.py").unlink()
    assert check_package(out) == [
        "numpy_backend.py: missing",
        "notes.txt: not generated by symne any more",
        "planar2r_dynamics.c: differs",
    ]
    result = subprocess.run(
        [sys.executable, "-m", "symne.codegen.check", str(tmp_path)], capture_output=True, text=True
    )
    assert result.returncode == 1
    assert "regenerate with: symne codegen planar2r --out" in result.stdout


def test_committed_generated_packages_are_up_to_date():
    """CI's guard: the committed packages are what the generator writes today (else: symne codegen lwr3)."""
    result = subprocess.run(
        [sys.executable, "-m", "symne.codegen.check", str(ROOT / "generated")],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "generated/lwr3: up to date" in result.stdout


# --- standalone code ---------------------------------------------------------------------------

STANDALONE = r"""
import importlib.util, json, sys
assert importlib.util.find_spec("symne") is None, "symne is importable"
import numpy_backend as nb
q = [0.3, -1.1]
qd = [0.7, 0.2]
print(json.dumps({
    "M": nb.mass_matrix(q).tolist(),
    "CTqd": nb.coriolis_transpose_qd(q, qd).tolist(),
    "batch": nb.passivity_torque([q, q], qd, [1.0, -1.0], [0.5, 2.0]).tolist(),
    "modules": sorted(m.split(".")[0] for m in sys.modules),
}))
"""


def test_numpy_module_runs_where_symne_cannot_be_imported(tmp_path):
    shutil.copy(GOLDEN / "numpy_backend.py", tmp_path / "numpy_backend.py")
    numpy_home = str(Path(np.__file__).resolve().parent.parent)
    # -I: no user site or working directory; -S: no site-packages .pth files,
    # which is how the editable install of symne gets onto sys.path.
    code = f"import sys; sys.path[:0] = [{str(tmp_path)!r}, {numpy_home!r}]\n" + STANDALONE
    result = subprocess.run(
        [sys.executable, "-I", "-S", "-c", code], capture_output=True, text=True, cwd=tmp_path
    )
    assert result.returncode == 0, result.stderr
    import json

    data = json.loads(result.stdout)
    assert not {"symne", "sympy", "symengine", "jinja2"} & set(data["modules"])
    robot = symne.load_robot("planar2r")
    q, qd = np.array([0.3, -1.1]), np.array([0.7, 0.2])
    assert rel_err(data["M"], symne.mass_matrix(robot, q)) < 1e-12
    assert rel_err(data["CTqd"], symne.coriolis_transpose_qd(robot, q, qd)) < 1e-12
    want = symne.passivity_torque(robot, q, qd, [1.0, -1.0], [0.5, 2.0])
    assert rel_err(data["batch"], [want, want]) < 1e-12


def test_c_backend_without_a_compiler_says_so_in_one_line(tmp_path):
    package = tmp_path / "planar2r_pkg"
    shutil.copytree(GOLDEN, package)
    env = {**os.environ, "CC": str(tmp_path / "no-such-compiler"), "SYMNE_BUILD_DIR": str(tmp_path / "build")}
    code = (
        "import planar2r_pkg as p\n"
        "assert p.numpy_backend.mass_matrix([0.0, 0.0]).shape == (2, 2)\n"
        "try:\n    p.c_backend\nexcept Exception as e:\n"
        "    print(type(e).__name__, str(e).splitlines()[0]); raise SystemExit(3)\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, env=env
    )
    assert result.returncode == 3, result.stdout + result.stderr
    assert result.stdout.startswith("BuildError cannot build the C backend of planar2r:")
    assert "C compiler" in result.stdout
    assert not list((tmp_path / "build").glob("*.so"))


@pytest.mark.slow
def test_wheel_ships_the_templates(tmp_path):
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", str(ROOT), "--no-deps", "-q", "-w", str(tmp_path)],
        check=True,
        capture_output=True,
    )
    (wheel,) = tmp_path.glob("symne-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    templates = sorted(p.name for p in (ROOT / "templates").glob("*.j2"))
    assert templates and {f"symne/templates/{t}" for t in templates} <= names


def test_packages_keep_routines_whole_longer_than_symne_compile():
    """Splitting costs run time (c_parts): a package splits above SPLIT_ABOVE, symne.compile from 600."""
    from symne.codegen import c_parts

    q = sympy.Symbol("q_0")
    temporaries = [(sympy.Symbol(f"x{k}"), q + k) for k in range(700)]
    printed = [(t.name, str(e)) for t, e in temporaries]
    results = [temporaries[-1][0]]
    assert c_parts.SPLIT_ABOVE > 700 > c_parts.COMPILE_SPLIT_ABOVE
    assert c_parts.c_parts(temporaries, printed, results, [(0, "x699")]) is None
    with c_parts.splitting_above(c_parts.COMPILE_SPLIT_ABOVE):
        split = c_parts.c_parts(temporaries, printed, results, [(0, "x699")])
    assert split is not None and len(split["parts"]) == 7
    assert c_parts.c_parts(temporaries, printed, results, [(0, "x699")]) is None  # the block has ended
