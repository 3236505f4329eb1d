"""Momentum-observer speed on lwr3: batched over a logged 10 s trajectory, and one streaming step.

Run from the project root::

    .venv/bin/python benchmarks/bench_observer.py [--json]

The log is 10 s at 1 kHz (10 001 samples) of lwr3 following the default
``symne simulate`` motion, with the torque of its inverse dynamics (so the
log is physically consistent; the observer's cost does not depend on it).
Times are the best of several repetitions of this process's CPU time
(``time.process_time``), which a busy shared machine disturbs far less than
wall time.  Targets
(issue 5): batched >= 200 000 samples/s; one streaming step with the
generated C backend < 5 us from Python.

With the generated C backend the streaming step is broken down by route:
symne's ``MomentumObserver.update`` (which calls the compiled step), the
generated ``c_backend.MomentumObserver.update`` alone, symne's Python
recurrence fed by one ``observer_terms`` call, and by the three calls
``momentum``, ``coriolis_transpose_qd`` and ``gravity_torques``.  When a C
compiler is found, ``lwr3_momentum_observer_step`` is also timed in symne.bench's
C loop (the cost to a controller written in C), 200 000 steps cycling through 64
logged samples, best of the repeats.
"""

from __future__ import annotations

import argparse
import json
import platform
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np

import symne
from symne.bench.c_loop import CPU, CLoopCase, CLoopUnavailableError, compiler, run_harness
from symne.bench.timing import TimingOptions
from symne.control import MomentumObserver, load_generated_backend
from symne.control.scenarios import default_trajectory

ROOT = Path(__file__).resolve().parent.parent

# CPU time of this process, not wall time: on a machine shared with other jobs
# wall time mostly measures the neighbours (it varied 2x here between runs).
CLOCK = time.process_time


def best_of(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = CLOCK()
        fn()
        times.append(CLOCK() - start)
    return min(times)


def logged_trajectory(robot, duration=10.0, dt=1e-3):
    t = dt * np.arange(int(round(duration / dt)) + 1)
    q, qd, qdd = default_trajectory(robot, duration)(t)
    return q, qd, symne.rnea(robot, q, qd, qdd)


def generated(target):
    try:
        return load_generated_backend("lwr3", target, root=ROOT)
    except ImportError:
        return None


def c_loop_step_ns(Q, QD, U, repeat, states=64, loops=200_000):
    """ns of CPU per ``lwr3_momentum_observer_step`` in symne.bench's C loop, or None without a C compiler."""
    source = ROOT / "generated" / "lwr3"
    if compiler() is None or not (source / "lwr3_dynamics.c").exists():
        return None
    n = Q.shape[1]
    step = CLoopCase(
        "step",
        "lwr3_momentum_observer_step",
        ("q", "qd", "u"),
        n,
        "lwr3_momentum_observer_step(&obs, {q}, {qd}, {u}, {out})",
    )
    with tempfile.TemporaryDirectory() as tmp:
        measured = run_harness(
            [step],
            [source / "lwr3_dynamics.c"],
            ["lwr3_dynamics.h"],
            Path(tmp),
            {"q": Q[:states], "qd": QD[:states], "u": U[:states]},
            {"q": Q[:1], "qd": QD[:1], "u": U[:1]},
            TimingOptions(repeat=repeat),
            include_dirs=[source],
            clock=CPU,  # as the rest of this script: CPU time, less disturbed by the neighbours
            declarations=[
                "static lwr3_momentum_observer obs;",
                f"static const double gains[LWR3_DOF] = {{{', '.join(['50.0'] * n)}}};",
                f"static const double thresholds[LWR3_DOF] = {{{', '.join(['1.0'] * n)}}};",
            ],
            setup=["lwr3_momentum_observer_init(&obs, gains, 1e-3, thresholds, 0);"],
            loops=loops,
        )
    return measured["step"].timing.best * 1e9


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print the results as JSON")
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()

    robot = symne.load_robot("lwr3")
    Q, QD, U = logged_trajectory(robot)
    samples = Q.shape[0]
    results = {
        "machine": f"{platform.machine()}, {platform.python_implementation()} {platform.python_version()}"
    }
    results["samples"] = samples

    def batched(**options):
        return lambda: MomentumObserver(robot, 50.0, 1e-3, thresholds=1.0, **options).run(Q, QD, U)

    for label, options in (("dual", {}), ("sweeps", {"ctqd": "sweeps"})):
        seconds = best_of(batched(**options), args.repeat)
        results[f"batched_{label}_s"] = seconds
        results[f"batched_{label}_samples_per_s"] = samples / seconds
    # Where the batched time goes: the vectorised terms versus the sequential recurrence.
    terms = best_of(
        lambda: (
            symne.momentum(robot, Q, QD),
            symne.coriolis_transpose_qd(robot, Q, QD),
            symne.gravity_torques(robot, Q),
        ),
        args.repeat,
    )
    results["batched_dual_terms_s"] = terms

    def streaming_step(backend, count):
        obs = MomentumObserver(robot, 50.0, 1e-3, thresholds=1.0, backend=backend)
        rows = list(zip(Q[:count], QD[:count], U[:count], strict=True))

        def go():
            for q, qd, u in rows:
                obs.update(q, qd, u)

        return best_of(go, args.repeat) / count

    results["streaming_library_us"] = 1e6 * streaming_step(None, 200)
    for target in ("numpy", "c"):
        module = generated(target)
        if module is None:
            results[f"streaming_{target}_us"] = None
            results[f"batched_{target}_samples_per_s"] = None
            continue
        results[f"streaming_{target}_us"] = 1e6 * streaming_step(module, 2000)
        seconds = best_of(
            lambda module=module: MomentumObserver(robot, 50.0, 1e-3, backend=module).run(Q, QD, U),
            args.repeat,
        )
        results[f"batched_{target}_samples_per_s"] = samples / seconds

    module = generated("c")
    if module is not None:
        # The streaming step with the C backend, route by route.
        rows = list(zip(Q[:2000], QD[:2000], U[:2000], strict=True))
        standalone = module.MomentumObserver(50.0, 1e-3, thresholds=1.0)

        def generated_class():
            for q, qd, u in rows:
                standalone.update(q, qd, u)

        results["streaming_c_generated_class_us"] = 1e6 * best_of(generated_class, args.repeat) / len(rows)
        one_call = SimpleNamespace(observer_terms=module.observer_terms)
        results["streaming_c_observer_terms_python_us"] = 1e6 * streaming_step(one_call, 2000)
        three = SimpleNamespace(
            **{n: getattr(module, n) for n in ("momentum", "coriolis_transpose_qd", "gravity_torques")}
        )
        results["streaming_c_three_calls_python_us"] = 1e6 * streaming_step(three, 2000)
        try:
            results["c_loop_step_ns"] = c_loop_step_ns(Q, QD, U, args.repeat)
        except CLoopUnavailableError as e:
            print(f"bench_observer: the C loop failed: {e}")
            results["c_loop_step_ns"] = None

    if args.json:
        print(json.dumps(results, indent=2))
        return
    print(f"lwr3 momentum observer, {samples} samples (10 s at 1 kHz), {results['machine']}")
    for label in ("dual", "sweeps"):
        print(
            f"  batched, library {label:6s}: {1e3 * results[f'batched_{label}_s']:7.1f} ms  "
            f"{results[f'batched_{label}_samples_per_s']:10,.0f} samples/s"
        )
    print(f"    of which p, C^T qd, g (vectorised): {1e3 * terms:.1f} ms")
    for target in ("numpy", "c"):
        rate = results[f"batched_{target}_samples_per_s"]
        text = f"{rate:10,.0f} samples/s" if rate else "not generated (symne codegen lwr3)"
        print(f"  batched, generated {target:5s}: {text}")
    print(f"  streaming step, library:         {results['streaming_library_us']:8.1f} us")
    for target in ("numpy", "c"):
        step = results[f"streaming_{target}_us"]
        text = f"{step:8.2f} us" if step else "not generated (symne codegen lwr3)"
        print(f"  streaming step, generated {target:5s}: {text}")
    if "streaming_c_generated_class_us" in results:
        print("  the C-backend streaming step by route:")
        ns = results["c_loop_step_ns"]
        for label, value in (
            ("c_backend.MomentumObserver.update alone", results["streaming_c_generated_class_us"]),
            ("Python recurrence, one observer_terms call", results["streaming_c_observer_terms_python_us"]),
            ("Python recurrence, momentum + C^T qd + g", results["streaming_c_three_calls_python_us"]),
            ("lwr3_momentum_observer_step in a C loop", None if ns is None else ns / 1e3),
        ):
            text = "no C compiler" if value is None else f"{value:6.2f} us"
            print(f"    {label + ':':44s} {text}")


if __name__ == "__main__":
    main()
