"""Run every benchmark case on one robot or a range of chain lengths, in one process, in one sitting.

All cases of a robot are timed back to back with the same options, so the
ratios between them are fair even on a shared machine; each case is checked
against symne's numeric API before it is timed.
"""

from __future__ import annotations

import os
import platform
import tempfile
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from .. import __version__
from ..model import Robot
from .cases import (
    CHECK_TOLERANCE,
    GROUPS,
    Case,
    CaseResult,
    Reference,
    State,
    check_output,
    compiled_cases,
    numeric_cases,
    pinocchio_cases,
    toolbox_cases,
)
from .chains import random_dh_robot
from .timing import TimingOptions, measure

__all__ = ["BenchOptions", "RobotResult", "BenchResult", "bench_robot", "bench_chains", "machine_info"]

Progress = Callable[[str], None]


@dataclass(frozen=True)
class BenchOptions:
    """What to run and how hard.

    Attributes
    ----------
    timing : TimingOptions
    closed_form_max_dof : int
        Largest N for the closed-form (Christoffel, Lagrangian) routes: their
        code generation and code size grow much faster than N (see the
        operation counts), so beyond this they are reported as skipped.
    raw_max_dof : int
        Largest N for the raw closed form (no CSE), which grows fastest of
        all: for a dense random chain about ten times per joint (360 000
        operations in ``C`` at N = 5, 3.5 million at N = 6).
    generated_max_dof : int
        Largest N for generated code of the NE* routes.
    raw_c : bool
        Compile the raw closed form to C however large it is.  By default it
        is compiled only up to :data:`~symne.bench.generated.RAW_C_MAX_OPS`
        operations, and timed in generated NumPy (the paper's interpreted
        setting) at every size up to ``raw_max_dof``.
    c_loop : bool
        Also time the generated C inside a compiled C loop.
    libraries : bool
        Include Pinocchio and the Robotics Toolbox where installed.
    seed : int
        Seed of the random states (and of the random chains of ``--dof``).
    work_dir : Path or None
        Where generated packages go; a temporary folder (removed afterwards)
        when None.
    """

    timing: TimingOptions = field(default_factory=TimingOptions)
    closed_form_max_dof: int = 7
    raw_max_dof: int = 7
    generated_max_dof: int = 12
    raw_c: bool = False
    c_loop: bool = True
    libraries: bool = True
    seed: int = 0
    work_dir: Path | None = None


@dataclass
class RobotResult:
    """Every case on one robot, plus the code-generation cost records."""

    robot: str
    dof: int
    fingerprint: str
    cases: list[CaseResult]
    codegen: list[dict] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    limits: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """The fields as plain data, each case as :meth:`CaseResult.to_dict`."""
        return {**asdict(self), "cases": [c.to_dict() for c in self.cases]}


@dataclass
class BenchResult:
    """A whole ``symne bench`` run."""

    machine: dict
    options: dict
    robots: list[RobotResult]

    def to_dict(self) -> dict:
        return {
            "schema": "symne-bench/1",
            "symne_version": __version__,
            "machine": self.machine,
            "options": self.options,
            "robots": [r.to_dict() for r in self.robots],
        }


def machine_info() -> dict:
    """CPU model, core count and library versions, so a table says where it was measured."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    versions = {"python": platform.python_version(), "numpy": np.__version__}
    for name, module in (
        ("pinocchio", "pinocchio"),
        ("roboticstoolbox", "roboticstoolbox"),
        ("sympy", "sympy"),
    ):
        try:
            versions[name] = __import__(module).__version__
        except Exception:  # noqa: BLE001 - absent or broken: just not listed
            pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "machine": platform.machine(),
        "system": platform.system(),
        "versions": versions,
    }


def _options_dict(options: BenchOptions) -> dict:
    return {
        "repeat": options.timing.repeat,
        "min_time": options.timing.min_time,
        "closed_form_max_dof": options.closed_form_max_dof,
        "raw_max_dof": options.raw_max_dof,
        "generated_max_dof": options.generated_max_dof,
        "raw_c": options.raw_c,
        "c_loop": options.c_loop,
        "libraries": options.libraries,
        "seed": options.seed,
    }


def run_case(
    case: Case, robot: Robot, checks: list[Reference], state: State, timing: TimingOptions
) -> CaseResult:
    """Check ``case`` at the check states, then time it at ``state``."""
    result = CaseResult(case.group, case.function, case.route, case.backend, "ok")
    try:
        errors = []
        for ref in checks:
            function, args = case.bind(ref.state)
            errors.append(check_output(case.group, function(*args), ref, case.factorization))
        result.error = max(errors)
        if not result.error <= CHECK_TOLERANCE:
            result.status = "failed"
            result.note = f"check failed: relative error {result.error:.3g} > {CHECK_TOLERANCE:g}"
            return result
        function, args = case.bind(state)
        result.timing = measure(function, *args, options=timing)
    except Exception as exc:  # noqa: BLE001 - one broken case must not end the run; it is reported
        result.status = "failed"
        result.note = f"{type(exc).__name__}: {exc}".splitlines()[0][:200]
    return result


def _group_order(result: CaseResult) -> int:
    return list(GROUPS).index(result.group)


def bench_robot(
    robot: Robot,
    options: BenchOptions | None = None,
    progress: Progress | None = None,
    work_dir: Path | None = None,
) -> RobotResult:
    """Run every case on one robot.

    Parameters
    ----------
    robot : Robot
    options : BenchOptions, optional
    progress : callable, optional
        Called with a short line before each case.
    work_dir : Path, optional
        Folder for generated packages (overrides ``options.work_dir``).

    Returns
    -------
    RobotResult
    """
    from .generated import generated_cases

    options = options or BenchOptions()
    say = progress or (lambda message: None)
    n = robot.dof
    state = State.random(n, options.seed)
    checks = [
        Reference(robot, State.random(n, options.seed + 1)),
        Reference(robot, State.random(n, options.seed + 2).with_reference_equal_to_actual()),
    ]
    cases: list[Case | CaseResult] = list(numeric_cases(robot))
    cases += compiled_cases(robot)
    if options.libraries:
        cases += pinocchio_cases(robot)
        cases += toolbox_cases(robot)
    limits = {
        "closed_form_max_dof": options.closed_form_max_dof,
        "raw_max_dof": options.raw_max_dof,
        "generated_max_dof": options.generated_max_dof,
    }
    result = RobotResult(robot.name, n, robot.fingerprint(), [], limits=limits)
    folder = work_dir or options.work_dir
    with tempfile.TemporaryDirectory(prefix="symne-bench-") as tmp:
        generated = generated_cases(robot, options, Path(folder or tmp), checks, state, say)
        cases += generated.cases
        result.codegen = generated.codegen
        for case in cases:
            if isinstance(case, CaseResult):
                result.cases.append(case)
                continue
            say(f"{robot.name}: {case.function} [{case.backend}]")
            result.cases.append(run_case(case, robot, checks, state, options.timing))
        result.cases += generated.run_c_loops(say)
        result.notes += generated.notes  # after the C loops, which add theirs
    result.cases.sort(key=_group_order)  # stable: the order within a group is kept
    return result


def bench_chains(
    dofs, options: BenchOptions | None = None, progress: Progress | None = None
) -> list[RobotResult]:
    """Run :func:`bench_robot` on the seeded random spatial chain of each N in ``dofs``."""
    options = options or BenchOptions()
    return [bench_robot(random_dh_robot(n, options.seed), options, progress) for n in dofs]


def bench(robots, options: BenchOptions | None = None, progress: Progress | None = None) -> BenchResult:
    """A whole run: each robot in turn, with the machine description.

    ``robots`` holds robots, or ``(robot, options)`` pairs for robots that need
    their own limits (the CLI gives random chains a lower raw closed-form cap).
    """
    options = options or BenchOptions()
    results = []
    for item in robots:
        robot, own = item if isinstance(item, tuple) else (item, options)
        results.append(bench_robot(robot, own, progress))
    return BenchResult(machine_info(), _options_dict(options), results)
