"""The Pinocchio C++ harness of benchmarks/bench_pinocchio_cpp.py computes what symne computes.

Its timings mean something only if the C++ program runs Pinocchio on the same robot as symne and the
generated C it links is called with the right arguments: here its outputs at check states meet symne's
numeric API (an independent route: NE* in Python) on a spatial revolute chain with rotors and on the
Stanford arm (a prismatic joint).  Pinocchio's ``computeCoriolisMatrix`` is the Christoffel ``C``, so
it must equal ``coriolis_matrix(robot, q, qd, "christoffel")``.

Building the C++ part takes about a minute of compiling (Pinocchio's templates), hence ``slow``; it is
built once for the module, against the wheel's precompiled library (the faster of the two builds).
"""

from __future__ import annotations

import numpy as np
import pytest

import symne
from symne.bench import pinocchio_cpp as pc
from symne.bench.c_loop import compiler
from symne.bench.chains import random_dh_robot


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    pytest.importorskip("pinocchio")
    try:
        pc.find_prefix()
        if pc.cxx() is None or compiler() is None:
            pytest.skip("no C or C++ compiler")
        folder = tmp_path_factory.mktemp("pinocchio_cpp")
        pc.build_pinocchio_object(folder, mode="library")
    except pc.HarnessUnavailableError as exc:
        pytest.skip(f"the Pinocchio C++ harness cannot be built here: {exc}")
    return folder


def _states(robot, count, seed):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        q = rng.uniform(-np.pi, np.pi, robot.dof)
        q[[j.type == "prismatic" for j in robot.joints]] = 0.1
        out.append((q, rng.standard_normal(robot.dof), rng.standard_normal(robot.dof)))
    return out


def _run(work, robot, name, cases=(), sources=(), headers=()):
    from symne.interop.pinocchio import to_pinocchio

    pc.write_model(to_pinocchio(robot), work / f"{name}.model")
    check = _states(robot, 3, seed=2)
    pc.write_states(work / f"{name}.states", _states(robot, 2, seed=1), check)
    exe = pc.build_harness(work, name, list(cases), tuple(sources), tuple(headers), mode="library")
    return pc.run_harness(
        exe, work / f"{name}.model", work / f"{name}.states", repeat=1, min_time=1e-4
    ), check


def _close(a, b, tol=1e-12):
    scale = max(1.0, float(np.max(np.abs(b))))
    assert np.max(np.abs(np.asarray(a) - b)) <= tol * scale


@pytest.mark.slow
@pytest.mark.parametrize("name", ["random3r", "stanford"])
def test_harness_pinocchio_matches_symne_numeric(work, name):
    robot = random_dh_robot(3) if name == "random3r" else symne.load_robot(name)
    n = robot.dof
    got, check = _run(work, robot, name)
    assert list(got) == [pc.OVERHEAD, *pc.PINOCCHIO_CASES]
    for s, (q, qd, qdd) in enumerate(check):
        C = got["pinocchio computeCoriolisMatrix"].outputs[s].reshape(n, n)
        _close(C, symne.coriolis_matrix(robot, q, qd, "christoffel"))
        ctqd = got["pinocchio C^T qd (computeCoriolisMatrix, then C^T qd)"].outputs[s]
        _close(ctqd, C.T @ qd)
        _close(ctqd, symne.coriolis_transpose_qd(robot, q, qd))
        _close(got["pinocchio crba"].outputs[s].reshape(n, n), symne.mass_matrix(robot, q))
        _close(got["pinocchio rnea"].outputs[s], symne.rnea(robot, q, qd, qdd))
        _close(got["pinocchio computeGeneralizedGravity"].outputs[s], symne.gravity_torques(robot, q))
    for result in got.values():
        assert result.timing.best > 0 and result.timing.calls >= 1


@pytest.mark.slow
def test_harness_calls_generated_c_with_its_arguments(work, tmp_path):
    """The wrappers pass (q, qd) and (q, qd, qdd) in order: the generated C meets the numeric API too."""
    from symne.codegen import generate_package

    robot = random_dh_robot(3)
    out = generate_package(robot, tmp_path / "pkg", targets="c")
    source, header = next(out.glob("*_dynamics.c")), next(out.glob("*_dynamics.h"))
    prefix = source.stem[: -len("_dynamics")]
    cases = [
        pc.SymneCase("chr", f"{prefix}_coriolis_matrix_christoffel", ("q", "qd"), 9),
        pc.SymneCase("rnea", f"{prefix}_inverse_dynamics", ("q", "qd", "qdd"), 3),
    ]
    got, check = _run(work, robot, "generated3r", cases, [source], [header])
    assert list(got)[-2:] == ["chr", "rnea"]
    for s, (q, qd, qdd) in enumerate(check):
        _close(got["chr"].outputs[s], got["pinocchio computeCoriolisMatrix"].outputs[s])
        _close(got["rnea"].outputs[s], symne.rnea(robot, q, qd, qdd))


def test_write_model_names_a_joint_it_cannot_rebuild(tmp_path):
    pin = pytest.importorskip("pinocchio")
    model = pin.Model()
    model.addJoint(0, pin.JointModelRevoluteUnaligned(1.0, 0.0, 0.0), pin.SE3.Identity(), "odd")
    with pytest.raises(pc.HarnessUnavailableError, match="joint odd: .*JointModelRevoluteUnaligned"):
        pc.write_model(model, tmp_path / "model.txt")
