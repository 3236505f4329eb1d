"""The C kernels of composite bodies over per-link tables (symne/codegen/composite_loops.py).

A package's composite-body routines run in C as loops across the links; they must give the numeric
API's Christoffel ``C`` and ``M`` (held to the N sweeps in test_composite) on every kind of chain: DH
and URDF placements, revolute, prismatic and helical joints, rotors, and chains that fill one, two and
three vectors of links.  The vector clones the loader picks must give the same bits as plain C.
"""

from __future__ import annotations

import platform
import subprocess

import numpy as np
import pytest
from conftest import random_robot

import symne
from symne.cbuild import CBuildError, build_program, compiler, run_program
from symne.codegen import composite_loops, generate_package
from symne.packages import import_package

ROOT = __import__("pathlib").Path(__file__).resolve().parent.parent
ROUTINES = ["coriolis_matrix_christoffel", "mass_matrix"]


def _robots():
    rng = np.random.default_rng(11)
    yield symne.load_robot("stanford")  # a prismatic joint
    yield symne.load_robot(ROOT / "tests" / "data" / "arm_fixed_offsets.urdf")
    yield symne.load_robot(ROOT / "tests" / "data" / "helical_arm.toml")
    yield symne.load_robot(ROOT / "benchmarks" / "data" / "dense7.urdf")
    for dof in (1, 2, 8, 9, 17):  # one link; one vector; full; one over; three vectors
        yield random_robot(rng, dof, helical=True)


ROBOTS = list(_robots())


def _package(robot, folder, name):
    path = generate_package(
        robot, folder, targets=("c", "numpy"), routines=ROUTINES, representation="composite"
    )
    return path, import_package(path, name)


@pytest.mark.parametrize("robot", ROBOTS, ids=[f"{r.name}-{r.dof}" for r in ROBOTS])
def test_the_kernels_give_the_numeric_apis_christoffel_c_and_m(robot, tmp_path):
    _, package = _package(robot, tmp_path / "pkg", f"_composite_loops_{robot.dof}_{abs(hash(robot.name))}")
    source = next((tmp_path / "pkg").glob("*_dynamics.c")).read_text()
    assert "__composite_christoffel(" in source and "__composite_mass(" in source
    rng = np.random.default_rng(robot.dof)
    for _ in range(25):
        q, qd = rng.uniform(-3, 3, robot.dof), rng.uniform(-2, 2, robot.dof)
        want_c = symne.coriolis_matrix(robot, q, qd, variant="christoffel")
        want_m = symne.mass_matrix(robot, q)
        got_c = package.c_backend.coriolis_matrix_christoffel(q, qd)
        got_m = package.c_backend.mass_matrix(q)
        assert np.abs(got_c - want_c).max() <= 1e-12 * (1 + np.abs(want_c).max())
        assert np.abs(got_m - want_m).max() <= 1e-12 * (1 + np.abs(want_m).max())
        # The NumPy backend keeps the unrolled expressions: an independent print of the same derivation.
        assert np.abs(package.numpy_backend.coriolis_matrix_christoffel(q, qd) - got_c).max() <= 1e-12 * (
            1 + np.abs(want_c).max()
        )
    batch_q, batch_qd = rng.uniform(-3, 3, (4, robot.dof)), rng.uniform(-2, 2, (4, robot.dof))
    want = symne.coriolis_matrix(robot, batch_q, batch_qd, variant="christoffel")
    assert np.abs(package.c_backend.coriolis_matrix_christoffel(batch_q, batch_qd) - want).max() <= 1e-12 * (
        1 + np.abs(want).max()
    )


def test_constant_table_entries_fold_into_the_loop_bodies():
    """A DH table's structural zeros are numbers in the bodies, not table columns or array entries."""
    lwr3 = symne.load_robot("lwr3")
    tables = composite_loops.LinkTables(lwr3)
    assert tables.fixed[("spin", ())] == 1 and tables.fixed[("slide", ())] == 0
    assert tables.fixed[("rotor", ())] == 0
    assert len(tables.columns) == 17 and tables.width == 8  # of 47 entries a link
    body = composite_loops.c_body(lwr3, "christoffel")
    # Rz(theta) Rx(alpha): the first row has no constant part and the (0, 2) entry is 0 on every link.
    assert "R[2][k] =" not in body and "R[0][k] = CQ;" in body
    assert "q_k" not in body  # no joint slides: q enters through cos and sin only


def _clone_support() -> bool:
    if platform.machine() not in ("x86_64", "AMD64") or compiler() is None:
        return False
    probe = subprocess.run([compiler(), "-dumpversion"], capture_output=True, text=True, check=False)
    return (
        probe.returncode == 0 and int(probe.stdout.split(".")[0]) >= 11 and platform.libc_ver()[0] == "glibc"
    )


HARNESS = r"""
#include <stdio.h>
#include <stdlib.h>
#include "{prefix}_dynamics.h"
int main(void) {{
    double q[{n}], qd[{n}], c[{n} * {n}];
    int s, k;
    srand(3);
    for (s = 0; s < 200; ++s) {{
        for (k = 0; k < {n}; ++k) {{
            q[k] = 6.0 * rand() / RAND_MAX - 3.0;
            qd[k] = 4.0 * rand() / RAND_MAX - 2.0;
        }}
        {prefix}_coriolis_matrix_christoffel(q, qd, c);
        for (k = 0; k < {n} * {n}; ++k) printf("%a\n", c[k]);
    }}
    return 0;
}}
"""


def _run(tmp_path, robot, label, extra):
    """The package's Christoffel C at 200 random states, built with ``extra`` flags: the printed doubles."""
    path = tmp_path / "pkg"
    if not path.exists():
        generate_package(robot, path, targets="c", routines=ROUTINES, representation="composite")
    prefix = next(path.glob("*_dynamics.c")).name[: -len("_dynamics.c")]
    (tmp_path / "main.c").write_text(HARNESS.format(prefix=prefix, n=robot.dof))
    exe = tmp_path / label / "run"
    exe.parent.mkdir()
    flags = ("-std=c99", "-O1", "-ffp-contract=off", "-Wall", "-Wextra", "-Werror", "-pedantic", *extra)
    try:
        build_program(
            [tmp_path / "main.c", path / f"{prefix}_dynamics.c"], exe, flags=flags, include_dirs=[path]
        )
    except CBuildError as e:
        pytest.fail(str(e))
    return [float.fromhex(x) for x in run_program([str(exe)], 60, "the lane check").split()], exe.parent


def test_both_c_forms_compile_cleanly_and_agree(tmp_path):
    """``SYMNE_LANE_LOOPS`` 1 (the kernels) and 0 (the straight-line code) build without a warning."""
    robot = random_robot(np.random.default_rng(5), 9, helical=True)
    loops, _ = _run(tmp_path, robot, "loops", ("-DSYMNE_LANE_LOOPS=1",))
    straight, _ = _run(tmp_path, robot, "straight", ("-DSYMNE_LANE_LOOPS=0",))
    scale = 1 + max(map(abs, straight))
    assert max(abs(a - b) for a, b in zip(loops, straight, strict=True)) <= 1e-12 * scale
    assert loops != straight  # two derivations of one matrix, not one code path twice


@pytest.mark.skipif(not _clone_support(), reason="vector clones need x86-64, glibc and GCC 11 or later")
def test_the_vector_clones_give_the_same_bits_as_plain_loops(tmp_path):
    robot = symne.load_robot(ROOT / "benchmarks" / "data" / "dense7.urdf")
    cloned, folder = _run(tmp_path, robot, "cloned", ())
    plain, _ = _run(tmp_path, robot, "plain", ("-DSYMNE_NO_LANE_CLONES", "-DSYMNE_LANE_LOOPS=1"))
    objects = " ".join(str(o) for o in folder.glob("*_dynamics.o"))
    symbols = subprocess.run(f"nm {objects}", shell=True, capture_output=True, text=True).stdout
    assert "__composite_christoffel.arch_x86_64_v4" in symbols  # the clones were built, and are used
    assert cloned == plain
