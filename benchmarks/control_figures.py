"""The measured figures of docs/control.md, from one run on lwr3.

Run from the project root::

    .venv/bin/python benchmarks/control_figures.py [--out benchmarks/results/control-lwr3.txt]

Every number docs/control.md quotes as a measurement comes from here (its
tolerances are the tests', in tests/test_control_*.py).  The plant is
Pinocchio's ABA (an algorithm symne does not share), integrated by
``symne.simulate`` (RK4 over each zero-order-hold period) unless said:

* the observer's fault-free residual floor on the default 10 s motion, at
  1 kHz and 500 Hz, with the trapezoidal rule for ``beta`` (symne's observer)
  and with the rectangle rule (the same recurrence, written out here);
* the same floor when the plant is integrated by semi-implicit Euler instead;
* the residual when the observer is given ``c = C qd`` in place of ``C^T qd``
  (tests/test_control_observer.py::test_wrong_velocity_term_is_caught);
* uniform gains ``K_D = 20`` against the M-scaled defaults: when the
  simulation diverges;
* the off-trajectory run of tests/test_control_controller.py (1 s at 1 kHz):
  ``V(0)``, ``V`` at the end, its largest step up, the mismatch with the
  integral of the predicted rate, the final tracking error;
* the exact Lyapunov rate on random spatial 5R robots, per variant;
* the simulator's cost on the library path and with the generated C backend
  (CPU time of this process; the machine may be shared).

Deterministic except for the timings.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

import symne
from symne.control import MomentumObserver, PassivityController, simulate
from symne.control.scenarios import Scenario, default_gains, default_trajectory, run_scenario
from symne.interop.pinocchio import to_pinocchio

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
from conftest import random_robot  # noqa: E402  (the tests' random spatial robots)
from cpu_line import cpu_line  # noqa: E402  (benchmarks/cpu_line.py)

ROBOT = symne.load_robot("lwr3")
GAIN = 50.0  # the observer gain K_I of the tests and the CLI, 1/s


class AbaPlant:
    """Pinocchio's forward dynamics as the simulated robot (as tests/test_control_support.py)."""

    def __init__(self, robot):
        self.model = to_pinocchio(robot)
        self.data = self.model.createData()

    def forward_dynamics(self, q, qd, tau):
        return pin.aba(self.model, self.data, q, qd, tau).copy()


def closed_loop(duration, dt, plant, **kwargs):
    trajectory = default_trajectory(ROBOT, duration)
    controller = PassivityController(ROBOT, *default_gains(ROBOT, trajectory(0.0)[0]))
    return simulate(ROBOT, controller, trajectory, duration, dt, backend=plant, **kwargs)


def rectangle_rule_residual(log, gain):
    """The observer's recurrence with ``beta_j`` in place of ``(beta_j + beta_{j+1}) / 2``."""
    p = symne.momentum(ROBOT, log.q, log.qd)
    beta = symne.coriolis_transpose_qd(ROBOT, log.q, log.qd) - symne.gravity_torques(ROBOT, log.q)
    dt, r, w = log.dt, np.zeros(ROBOT.dof), np.zeros(ROBOT.dof)
    out = np.zeros_like(p)
    for k in range(1, len(p)):
        w = w + dt * (log.u[k - 1] + beta[k - 1] + r)
        r = gain / (1.0 + gain * dt) * (p[k] - p[0] - w)
        out[k] = r
    return out


def euler_log(duration, dt, plant):
    """The closed loop with the plant integrated by semi-implicit Euler (qd first, then q)."""
    trajectory = default_trajectory(ROBOT, duration)
    controller = PassivityController(ROBOT, *default_gains(ROBOT, trajectory(0.0)[0]))
    steps = int(round(duration / dt))
    q, qd = trajectory(0.0)[0].copy(), np.zeros(ROBOT.dof)
    Q, QD, U = (np.zeros((steps + 1, ROBOT.dof)) for _ in range(3))
    for k in range(steps + 1):
        u = controller.torque(q, qd, *trajectory(k * dt))
        Q[k], QD[k], U[k] = q, qd, u
        qd = qd + dt * plant.forward_dynamics(q, qd, u)
        q = q + dt * qd
    return Q, QD, U


def e(x: float) -> str:
    """``9.8e-6``, as the docs write it (no zero-padded exponent)."""
    mantissa, exponent = f"{x:.1e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def peak(residual) -> tuple[float, int]:
    flat = np.abs(residual)
    index = np.unravel_index(flat.argmax(), flat.shape)
    return float(flat[index]), int(index[1]) + 1


def observer_floor(lines, plant):
    lines.append(
        "observer residual floor, fault-free, lwr3 default motion, 10 s, K_I = 50 1/s, ABA plant (RK4):"
    )
    peaks = {}
    for dt in (1e-3, 2e-3):
        log = closed_loop(10.0, dt, plant)
        trapezoid = peak(MomentumObserver(ROBOT, GAIN, dt).run(log.q, log.qd, log.u).residual)
        rectangle = peak(rectangle_rule_residual(log, GAIN))
        peaks[dt] = (trapezoid[0], rectangle[0])
        lines.append(
            f"  dt = {dt * 1e3:g} ms: peak |r| trapezoid {e(trapezoid[0])} N m (joint {trapezoid[1]}), "
            f"rectangle rule {e(rectangle[0])} N m (joint {rectangle[1]}); "
            f"max |qd| {np.abs(log.qd).max():.2f} rad/s"
        )
    lines.append(
        f"  ratio 500 Hz / 1 kHz: trapezoid {peaks[2e-3][0] / peaks[1e-3][0]:.1f}, "
        f"rectangle {peaks[2e-3][1] / peaks[1e-3][1]:.1f}; "
        f"rectangle / trapezoid at 1 kHz: {peaks[1e-3][1] / peaks[1e-3][0]:.0f}"
    )
    q, qd, u = euler_log(2.0, 1e-3, plant)
    euler = peak(MomentumObserver(ROBOT, GAIN, 1e-3).run(q, qd, u).residual)
    lines.append(
        f"  plant integrated by semi-implicit Euler instead (2 s at 1 kHz): peak |r| {e(euler[0])} N m "
        f"(joint {euler[1]}), {euler[0] / peaks[1e-3][0]:.0f} times the RK4 floor"
    )


def wrong_velocity_term(lines, plant):
    """As the test: 2 s at 1 kHz on the ABA plant, the observer fed ``c = C qd`` instead of ``C^T qd``."""
    log = closed_loop(2.0, 1e-3, plant)
    wrong = MomentumObserver(
        ROBOT, GAIN, 1e-3, thresholds=0.1, ctqd=lambda q, qd: symne.coriolis_vector(ROBOT, q, qd)
    ).run(log.q, log.qd, log.u)
    worst = peak(wrong.residual)
    crossing = "none" if wrong.detection is None else f"at t = {wrong.detection.time:.3f} s"
    lines.append(
        f"observer fed c = C qd in place of C^T qd (2 s at 1 kHz, ABA plant, threshold 0.1 N m): "
        f"peak |r| {worst[0]:.1f} N m (joint {worst[1]}), first crossing {crossing}"
    )


class Counting:
    """A controller that counts its calls: the last one is the sample the simulation stopped at."""

    def __init__(self, inner):
        self.inner, self.calls = inner, 0

    def torque(self, *args):
        self.calls += 1
        return self.inner.torque(*args)


def uniform_gains(lines, plant):
    trajectory = default_trajectory(ROBOT, 0.5)
    m = np.diag(symne.mass_matrix(ROBOT, trajectory(0.0)[0]))
    kd, lam, dt = 20.0, 10.0, 1e-3
    controller = Counting(PassivityController(ROBOT, np.full(7, 100.0), np.full(7, kd), np.full(7, lam)))
    try:
        with np.errstate(all="ignore"):
            simulate(ROBOT, controller, trajectory, 0.5, dt, backend=plant)
        outcome = "ran to the end"
    except (FloatingPointError, symne.SymneError) as error:
        t = (controller.calls - 1) * dt
        outcome = f"stopped with an error at the sample t = {t * 1e3:.0f} ms ({error})"
    lines.append(
        f"uniform gains K_P = 100, K_D = {kd:g}, Lambda = {lam:g} at 1 kHz: "
        f"wrist joint 7 M_77(q0) = {e(m[6])} kg m^2, "
        f"(Lambda + K_D / m) dt = {(lam + kd / m[6]) * dt:.1f}; {outcome}"
    )


def lyapunov(lines, plant):
    for dt in (1e-3, 5e-4):
        trajectory = default_trajectory(ROBOT, 1.0)
        ctrl = PassivityController(ROBOT, *default_gains(ROBOT, trajectory(0.0)[0]))
        q0 = trajectory(0.0)[0] + 0.1
        log = simulate(ROBOT, ctrl, trajectory, 1.0, dt, q0=q0, qd0=np.full(7, 0.3), backend=plant)
        args = (log.q, log.qd, log.q_d, log.qd_d, log.qdd_d)
        v, rate = ctrl.lyapunov(*args), ctrl.lyapunov_rate(*args)
        integral = np.concatenate([[0.0], np.cumsum(0.5 * dt * (rate[1:] + rate[:-1]))])
        mismatch = np.abs((v - v[0]) - integral).max() / v[0]
        err = np.abs(log.error).max(axis=1)
        lines.append(
            f"off-trajectory run (0.1 rad off, 0.3 rad/s), 1 s at {1 / dt:g} Hz: "
            f"V from {v[0]:.3g} to {e(v[-1])}, "
            f"largest step up {e(max(np.diff(v).max(), 0.0))}, V(t) - V(0) against the integrated rate "
            f"{100 * mismatch:.2f} % of V(0), final |e| {e(err[-1])} rad"
        )


def lyapunov_rate(lines):
    """As tests/test_control_controller.py: the closed-loop dV/dt against the passivity prediction."""
    errors = {v: [] for v in ("0001", "1110", "christoffel", "0000", "0101")}
    for seed in range(4):
        rng = np.random.default_rng(100 + seed)
        robot = random_robot(rng, 5, prismatic=False)
        q, qd, q_d, qd_d, qdd_d = rng.uniform(-2.0, 2.0, (5, 5))
        kp, kd, lam = rng.uniform(5.0, 50.0, (3, 5))
        model = to_pinocchio(robot)
        data = model.createData()
        for variant, found in errors.items():
            ctrl = PassivityController(robot, kp, kd, lam, variant=variant, backend=None)
            u = ctrl.torque(q, qd, q_d, qd_d, qdd_d)
            qdd = pin.aba(model, data, q, qd, u)
            c = pin.computeCoriolisMatrix(model, data, q, qd)
            m = symne.mass_matrix(robot, q)
            pos_err, e_dot = q_d - q, qd_d - qd
            s = e_dot + lam * pos_err
            s_dot = (qdd_d - qdd) + lam * e_dot
            actual = s @ m @ s_dot + 0.5 * s @ (c + c.T) @ s + pos_err @ ((kp + lam * kd) * e_dot)
            predicted = ctrl.lyapunov_rate(q, qd, q_d, qd_d, qdd_d)
            found.append(abs(actual - predicted) / abs(predicted))
    lines.append(
        "Lyapunov rate, random spatial 5R robots (seeds 100-103), |actual - predicted| / |predicted|: "
        + "; ".join(f"{v} {e(min(f))} to {e(max(f))}" for v, f in errors.items())
    )


def cost(lines):
    trajectory = default_trajectory(ROBOT, 0.05)
    ctrl = PassivityController(ROBOT, *default_gains(ROBOT, trajectory(0.0)[0]), backend=None)
    start = time.process_time()
    simulate(ROBOT, ctrl, trajectory, 0.05, 1e-3, backend=None)
    per_step = (time.process_time() - start) / 51
    q, qd, tau = trajectory(0.0)[0], np.full(7, 0.3), np.zeros(7)
    start = time.process_time()
    for _ in range(20):
        m = symne.mass_matrix(ROBOT, q)
        np.linalg.solve(m, tau - symne.rnea(ROBOT, q, qd, np.zeros(7)))
    forward = (time.process_time() - start) / 20
    lines.append(
        f"simulator on the library path (Python floats), lwr3, 1 kHz: {per_step * 1e3:.1f} ms CPU per step "
        f"(RK4: four forward dynamics, M by symne.mass_matrix and c + g by symne.rnea, "
        f"{forward * 1e3:.1f} ms CPU each)"
    )
    for backend in ("library", "auto"):
        start = time.process_time()
        run_scenario(ROBOT, Scenario(duration=2.0), backend=None if backend == "library" else "auto")
        lines.append(
            f"symne simulate lwr3 (2 s collision scenario), backend {backend}: "
            f"{time.process_time() - start:.1f} s CPU"
        )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, help="Also write the results to this file.")
    args = parser.parse_args(argv)
    load = os.getloadavg()
    lines = [
        f"benchmarks/control_figures.py on {cpu_line()}, "
        f"Python {platform.python_version()}, "
        f"NumPy {np.__version__}, Pinocchio {pin.__version__}; load average {load[0]:.2f} / {load[1]:.2f} / "
        f"{load[2]:.2f} at the start"
    ]
    plant = AbaPlant(ROBOT)
    for step in (observer_floor, wrong_velocity_term, uniform_gains, lyapunov):
        before = len(lines)
        step(lines, plant)
        print("\n".join(lines[before - 1 if step is observer_floor else before :]), flush=True)
    lyapunov_rate(lines)
    print(lines[-1], flush=True)
    cost(lines)
    print("\n".join(lines[-3:]), flush=True)
    load = os.getloadavg()
    lines.append(f"load average {load[0]:.2f} / {load[1]:.2f} / {load[2]:.2f} at the end")
    if args.out:
        args.out.write_text("\n".join(lines) + "\n")
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
