"""``symne.compile``: build time, single-state calls against Pinocchio, batches, and the observer.

Run from the project root::

    .venv/bin/python benchmarks/bench_compiled.py [--json benchmarks/results/compiled.json]

Measured in one run (issue 11's targets):

* ``symne.compile`` of the dense 7-joint URDF arm ``benchmarks/data/dense7.urdf`` in a new process,
  with an empty cache (cold: generate, print, compile with gcc) and again (warm: load the build);
  target < 10 s cold, < 0.5 s warm (wall time; the CPU time of the process and its gcc beside it,
  which the machine's other jobs disturb less).
* one state from Python, on dense7, lwr3 and the panda and xarm7 URDF arms of example-robot-data:
  ``coriolis_transpose_qd``, ``mass_matrix``, ``rnea`` and ``passivity_torque`` of the compiled robot
  against Pinocchio (``computeCoriolisMatrix(...).T @ qd``, ``crba``, ``rnea``, ``rnea`` at zero
  velocity plus ``computeCoriolisMatrix(...) @ qd_r``), on the model
  :func:`symne.interop.pinocchio.to_pinocchio` builds; target: within 2x of Pinocchio.
* 100 000 states of ``coriolis_transpose_qd`` in one compiled call against a Python loop over
  Pinocchio, on one thread and on every CPU (``CompiledDynamics.threads``), with the generated
  package's scalar loop beside them; target >= 10x on every robot.
* the momentum observer's batched residual over a 10 s log at 1 kHz with ``backend="auto"`` (its
  terms on the batch kernels, symne/compiled/observer.py), the generated scalar run beside it, taking
  turns, in CPU time;
  target >= 4 M samples/s.

Every compiled result is checked against Pinocchio or the numeric API before it is timed.  Single
calls are the best of 31 rounds of 1000 calls, ours and Pinocchio's taking turns (the machine is
shared); batches the median of a few rounds of CPU time.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
import timeit
from pathlib import Path

import numpy as np

import symne
from symne.interop.pinocchio import import_pinocchio, to_pinocchio

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from bench_coriolis_transpose import machine, pinocchio_loop, relative_error  # noqa: E402

DENSE7 = HERE / "data" / "dense7.urdf"
TOLERANCE = 1e-10

COMPILE_PROBE = (
    "import time, sys; t0 = time.perf_counter(); import symne; t1 = time.perf_counter();"
    "d = symne.compile(sys.argv[1], fallback=False); t2 = time.perf_counter();"
    "print(t1 - t0, t2 - t1, d.backend)"
)


def compile_times(robot_file: Path) -> dict:
    """Cold and warm ``symne.compile`` of ``robot_file``, each in a new process on a fresh cache."""
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "SYMNE_CACHE_DIR": cache}
        env.pop("SYMNE_BUILD_DIR", None)
        out = {}
        for label in ("cold", "warm"):
            before = _children_cpu()
            result = subprocess.run(
                [sys.executable, "-c", COMPILE_PROBE, str(robot_file)],
                env=env,
                capture_output=True,
                text=True,
                check=True,
            )
            imported, compiled, backend = result.stdout.split()
            assert backend == "c", result.stderr
            out[label] = {
                "compile_s": float(compiled),
                "import_symne_s": float(imported),
                "process_cpu_s": _children_cpu() - before,  # the whole process, gcc included
            }
        return out


def kernel_compile_cost(dyn, rounds: int = 2) -> dict:
    """gcc's CPU time on the robot's generated C with and without the batch kernels
    (symne/compiled/vector.py), same flags as the package build, taking turns: what the kernels add to
    a cold compile (CPU time, which the machine's other jobs disturb less than wall time)."""
    import shlex

    build = dyn._engine.package.build
    source = next(Path(dyn.path).glob("*_dynamics.c")).read_text()
    marker = source.index("/* ---- Batch kernels")
    command, _ = build.compiler()
    out = {"without_kernels_s": [], "with_kernels_s": []}
    with tempfile.TemporaryDirectory() as tmp:
        for name in build.HERE.glob("*.h"):
            (Path(tmp) / name.name).write_bytes(name.read_bytes())
        files = {"without_kernels_s": source[:marker], "with_kernels_s": source}
        for label, text in files.items():
            (Path(tmp) / f"{label}.c").write_text(text)
        for _ in range(rounds):
            for label in files:
                args = [*shlex.split(command), *build.COMPILE_ARGS, "-fPIC", "-c", f"{label}.c", "-o", "x.o"]
                before = _children_cpu()
                subprocess.run(args, cwd=tmp, check=True)
                out[label].append(_children_cpu() - before)
    return {label: min(times) for label, times in out.items()}


def _children_cpu() -> float:
    import resource

    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def best_calls(ours, theirs, number=1000, rounds=31) -> tuple[float, float]:
    """Seconds per call of each: the best of ``rounds`` rounds of ``number`` calls, the two taking turns.

    Taking turns lets a burst of load from the machine's other jobs hit both; the best round is the
    one least disturbed.
    """
    a, b = timeit.Timer(ours), timeit.Timer(theirs)
    times = [(a.timeit(number), b.timeit(number)) for _ in range(rounds)]
    return min(t for t, _ in times) / number, min(t for _, t in times) / number


def single_state(robot, dyn, pin) -> dict:
    model = to_pinocchio(robot)
    data = model.createData()
    rng = np.random.default_rng(11)
    q, qd, qd_r, qdd_r = rng.uniform(-1, 1, size=(4, robot.dof))
    zero = np.zeros(robot.dof)

    def pin_mass():
        return pin.crba(model, data, q)

    def pin_passivity():
        return pin.rnea(model, data, q, zero, qdd_r) + pin.computeCoriolisMatrix(model, data, q, qd) @ qd_r

    cases = {
        "coriolis_transpose_qd": (
            lambda: dyn.coriolis_transpose_qd(q, qd),
            lambda: pin.computeCoriolisMatrix(model, data, q, qd).T @ qd,
        ),
        "mass_matrix": (lambda: dyn.mass_matrix(q), pin_mass),
        "rnea": (lambda: dyn.rnea(q, qd, qdd_r), lambda: pin.rnea(model, data, q, qd, qdd_r)),
        "passivity_torque": (lambda: dyn.passivity_torque(q, qd, qd_r, qdd_r), pin_passivity),
        # The Christoffel C: Pinocchio's is that one, so the matrices are compared entry by entry.
        "coriolis_matrix, christoffel": (
            lambda: dyn.coriolis_matrix(q, qd, variant="christoffel"),
            lambda: pin.computeCoriolisMatrix(model, data, q, qd),
        ),
    }
    out = {}
    for name, (ours, theirs) in cases.items():
        want = np.array(theirs())
        if name == "mass_matrix":  # crba fills the upper triangle
            want = np.triu(want) + np.triu(want, 1).T
        if name == "passivity_torque":  # Pinocchio's C is the Christoffel one: C qd_r differs from C* qd_r
            want = symne.passivity_torque(robot, q, qd, qd_r, qdd_r)
        assert relative_error(ours(), want) < TOLERANCE, name
        t_ours, t_pin = best_calls(ours, theirs)
        out[name] = {"symne_compiled_us": 1e6 * t_ours, "pinocchio_us": 1e6 * t_pin, "ratio": t_ours / t_pin}
    return out


def batched(robot, dyn, pin, count: int, rounds: int = 5) -> dict:
    """One batch of ``count`` states: the compiled call on one thread and on every CPU, the scalar loop
    of the generated package (what a batch was before the vector kernels), and a Python loop over
    Pinocchio, taking turns each round.

    One thread is timed in CPU time (the process's, so other jobs on the machine count less); the
    threaded call in wall time, against Pinocchio's wall time of the same rounds: its ratio depends on
    how many cores are free.
    """
    model = to_pinocchio(robot)
    data = model.createData()
    rng = np.random.default_rng(5)
    q = rng.uniform(-np.pi, np.pi, (count, robot.dof))
    qd = rng.uniform(-2, 2, (count, robot.dof))
    threads = dyn.threads
    ours = dyn.coriolis_transpose_qd(q, qd)
    theirs = pinocchio_loop(pin, model, data, q, qd)
    assert relative_error(ours, theirs) < TOLERANCE
    engine = dyn._engine
    scalar_loop = engine.function("coriolis_transpose_qd", batch=True)
    out = np.empty_like(qd)
    buffers = [engine.ffi.from_buffer(engine.double, a) for a in (q, qd, out)]
    assert scalar_loop(count, *buffers) == 0 and np.array_equal(out, ours)

    def one_thread():
        dyn.threads = 1
        dyn.coriolis_transpose_qd(q, qd)

    def all_threads():
        dyn.threads = threads
        dyn.coriolis_transpose_qd(q, qd)

    routes = {
        "one_thread": one_thread,
        "threaded": all_threads,
        "scalar_loop": lambda: scalar_loop(count, *buffers),
        "pinocchio_loop": lambda: pinocchio_loop(pin, model, data, q, qd),
    }
    cpu = {name: [] for name in routes}
    wall = {name: [] for name in routes}
    for _ in range(rounds + 1):  # the first round warms up
        for name, fn in routes.items():
            c0, w0 = time.process_time(), time.perf_counter()
            fn()
            cpu[name].append(time.process_time() - c0)
            wall[name].append(time.perf_counter() - w0)
    dyn.threads = threads
    cpu = {name: float(np.median(t[1:])) for name, t in cpu.items()}
    wall = {name: float(np.median(t[1:])) for name, t in wall.items()}
    return {
        "states": count,
        "threads": threads,
        "cpu_s": cpu,
        "wall_s": wall,
        "speedup_one_thread": cpu["pinocchio_loop"] / cpu["one_thread"],
        "speedup_threaded_wall": wall["pinocchio_loop"] / wall["threaded"],
        "speedup_scalar_loop": cpu["pinocchio_loop"] / cpu["scalar_loop"],
    }


def observer(robot) -> dict:
    from symne.control.scenarios import default_trajectory

    t = 1e-3 * np.arange(10001)
    q, qd, qdd = default_trajectory(robot, 10.0)(t)
    u = symne.rnea(robot, q, qd, qdd)
    obs = symne.MomentumObserver(robot, gains=50.0, dt=1e-3)  # backend="auto"
    library = symne.MomentumObserver(robot, gains=50.0, dt=1e-3, backend=None)
    assert relative_error(obs.run(q, qd, u).residual, library.run(q, qd, u).residual) < 1e-8

    # Before: the same observer on the generated class's own run, which steps sample by sample.
    scalar = symne.MomentumObserver(robot, gains=50.0, dt=1e-3)
    scalar._compiled = type(obs._compiled).__mro__[1](scalar.gains, scalar.dt)
    assert type(scalar._compiled).run is not type(obs._compiled).run
    obs.reset()
    assert np.array_equal(scalar.run(q, qd, u).residual, obs.run(q, qd, u).residual)
    times = {"kernels": [], "scalar": []}
    for _ in range(8):  # taking turns; the first round warms up
        for label, observer_ in (("kernels", obs), ("scalar", scalar)):
            observer_.reset()
            start = time.process_time()
            observer_.run(q, qd, u)
            times[label].append(time.process_time() - start)
    seconds, scalar_seconds = (float(np.median(times[k][1:])) for k in ("kernels", "scalar"))
    return {
        "samples": len(t),
        "backend": type(obs.backend).__name__,
        "samples_per_s": len(t) / seconds,
        "scalar_run_samples_per_s": len(t) / scalar_seconds,
    }


#: The robots of the single-state and batch measures (issue 11: lwr3, panda, xarm7 and a dense arm).
ROBOTS = ("dense7", "lwr3", "panda", "xarm7")


def load(name: str):
    """dense7 from benchmarks/data, lwr3 built in, the others from example-robot-data."""
    if name == "dense7":
        return symne.load_robot(str(DENSE7))
    if name == "lwr3":
        return symne.load_robot(name)
    from symne.interop.example_robots import ARMS, arm_path

    (arm,) = [a for a in ARMS if a.name == name]
    return symne.load_robot(str(arm_path(arm)), **arm.options())


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--states", type=int, default=100_000)
    parser.add_argument("--json", help="write the results to this file")
    args = parser.parse_args(argv)
    pin = import_pinocchio()
    report = {"machine": machine(), "load_average_at_start": os.getloadavg()[0]}
    report.update(compile_dense7=compile_times(DENSE7), robots={})
    for name in ROBOTS:
        robot = load(name)
        dyn = symne.compile(robot, fallback=False)
        if name == "dense7":
            report["kernel_compile_dense7"] = kernel_compile_cost(dyn)
        report["robots"][name] = {
            "single_state": single_state(robot, dyn, pin),
            "batched_coriolis_transpose_qd": batched(robot, dyn, pin, args.states),
        }
    report["observer_lwr3"] = observer(symne.load_robot("lwr3"))
    report["load_average_at_end"] = os.getloadavg()[0]
    text = render(report)
    print(text)
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=1) + "\n")
        Path(args.json).with_suffix(".txt").write_text(text + "\n")
    return 0


def render(report: dict) -> str:
    m = report["machine"]
    lines = [
        f"symne.compile benchmark on {m['machine']}, {m['cpus']} CPUs ({m['processor']}), "
        f"Python {m['python']}, NumPy {m['numpy']}; load average {report['load_average_at_start']:.1f} "
        f"at the start, {report['load_average_at_end']:.1f} at the end (the machine is shared)",
        "",
        "compile of benchmarks/data/dense7.urdf, new process:",
    ]
    for label, row in report["compile_dense7"].items():
        lines.append(
            f"  {label:5s} {row['compile_s']:.2f} s (import symne {row['import_symne_s']:.2f} s); "
            f"the process and gcc {row['process_cpu_s']:.2f} s CPU"
        )
    k = report["kernel_compile_dense7"]
    lines.append(
        f"  gcc on the C alone: {k['with_kernels_s']:.2f} s CPU, {k['without_kernels_s']:.2f} s without the "
        "batch kernels (best of 2, taking turns)"
    )
    for name, robot in report["robots"].items():
        lines += ["", f"{name}, one state from Python     compiled     Pinocchio   ratio"]
        for call, row in robot["single_state"].items():
            ours, theirs = row["symne_compiled_us"], row["pinocchio_us"]
            lines.append(f"  {call:28s} {ours:7.2f} us {theirs:8.2f} us  {row['ratio']:5.2f}x")
        b = robot["batched_coriolis_transpose_qd"]
        cpu, wall = b["cpu_s"], b["wall_s"]
        pin_cpu, pin_wall = 1e3 * cpu["pinocchio_loop"], 1e3 * wall["pinocchio_loop"]
        lines += [
            f"  coriolis_transpose_qd, {b['states']} states in one call, vs a Python loop over Pinocchio:",
            f"    one thread            {1e3 * cpu['one_thread']:6.1f} ms CPU, Pinocchio {pin_cpu:.0f} ms: "
            f"{b['speedup_one_thread']:.1f}x",
            f"    {b['threads']} threads             {1e3 * wall['threaded']:6.1f} ms wall, Pinocchio "
            f"{pin_wall:.0f} ms: {b['speedup_threaded_wall']:.1f}x",
            f"    scalar loop (before)  {1e3 * cpu['scalar_loop']:6.1f} ms CPU: "
            f"{b['speedup_scalar_loop']:.1f}x",
        ]
    o = report["observer_lwr3"]
    lines += [
        "",
        f"observer, batched residual, lwr3, backend='auto' ({o['backend']}): "
        f"{o['samples_per_s'] / 1e6:.1f} M samples/s over {o['samples']} samples (CPU time); "
        f"the generated scalar run {o['scalar_run_samples_per_s'] / 1e6:.1f} M samples/s",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
