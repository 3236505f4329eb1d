"""What ``symne bench`` times: the cases, grouped by the quantity they compute, and how each is checked.

A case is one way of computing one quantity (a group): symne's numeric API,
a generated module, Pinocchio, the Robotics Toolbox.  Before it is timed,
every case is run on check states and compared with symne's numeric API on
quantities every skew-consistent factorization shares (``C qd``,
``Mdot - C - C^T``, ``C^T qd``, the passivity torque at ``qd_r = qd``), so a
fast wrong answer shows up as a failed check, not as a win.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from .. import dynamics
from ..errors import ArgumentError, pip_install
from ..model import Robot
from .timing import Timing

__all__ = [
    "GROUPS",
    "Case",
    "CaseResult",
    "State",
    "Reference",
    "check_output",
    "compiled_cases",
    "numeric_cases",
    "pinocchio_cases",
    "toolbox_cases",
]

#: Group key -> heading, in the order the report shows them.
GROUPS = {
    "coriolis_matrix": "Coriolis matrix C(q, qd)",
    "coriolis_transpose_qd": "C(q, qd)^T qd, the momentum-observer term (paper eq. 6)",
    "passivity_torque": "passivity torque M qdd_r + C(q, qd) qd_r + g (paper eq. 8)",
    "inverse_dynamics": "inverse dynamics M qdd + c + g, the standard NE (reference)",
}

# A case's relative error above this fails its check (generated code agrees
# with the numeric API to ~1e-13; sums of 1e3 terms lose a few digits).
CHECK_TOLERANCE = 1e-8


@dataclass(frozen=True)
class State:
    """One robot state: the arguments every case is called with."""

    q: np.ndarray
    qd: np.ndarray
    qd_r: np.ndarray
    qdd_r: np.ndarray

    @classmethod
    def random(cls, dof: int, seed: int) -> State:
        rng = np.random.default_rng([seed, dof, 7])
        q = rng.uniform(-np.pi, np.pi, dof)
        qd, qd_r, qdd_r = rng.uniform(-1.5, 1.5, (3, dof))
        return cls(q, qd, qd_r, qdd_r)

    def with_reference_equal_to_actual(self) -> State:
        """``qd_r = qd``: every factorization's passivity torque is then the inverse dynamics."""
        return State(self.q, self.qd, self.qd.copy(), self.qdd_r)


class Reference:
    """symne numeric-API values at one state, computed when first asked for."""

    def __init__(self, robot: Robot, state: State):
        self.robot, self.state = robot, state

    @cached_property
    def coriolis_vector(self):
        return dynamics.coriolis_vector(self.robot, self.state.q, self.state.qd)

    @cached_property
    def mass_matrix_derivative(self):
        return dynamics.mass_matrix_derivative(self.robot, self.state.q, self.state.qd)

    @cached_property
    def coriolis_transpose_qd(self):
        return dynamics.coriolis_transpose_qd(self.robot, self.state.q, self.state.qd)

    @cached_property
    def passivity_ne_star(self):
        s = self.state
        return dynamics.passivity_torque(self.robot, s.q, s.qd, s.qd_r, s.qdd_r)

    @cached_property
    def inverse_dynamics(self):
        s = self.state
        return dynamics.rnea(self.robot, s.q, s.qd, s.qdd_r)


def _relative(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape:
        return float("inf")
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


def check_output(group: str, output, ref: Reference, factorization: str | None) -> float:
    """Relative error of ``output`` (computed at ``ref.state``) against factorization-independent references.

    Parameters
    ----------
    group : key of :data:`GROUPS`
    output : the case's result at ``ref.state``
    ref : Reference
    factorization : {"ne_star", "christoffel", None}
        Which Coriolis matrix the case uses; passivity torques of the NE*
        factorization are also compared directly with symne's.
    """
    out = np.asarray(output, dtype=float)
    if group == "coriolis_matrix":
        if out.shape != ref.mass_matrix_derivative.shape:
            return float("inf")
        return max(
            _relative(out @ ref.state.qd, ref.coriolis_vector),
            _relative(out + out.T, ref.mass_matrix_derivative),
        )
    if group == "coriolis_transpose_qd":
        return _relative(out, ref.coriolis_transpose_qd)
    if group == "passivity_torque":
        if np.array_equal(ref.state.qd_r, ref.state.qd):
            return _relative(out, ref.inverse_dynamics)
        if factorization == "ne_star":
            return _relative(out, ref.passivity_ne_star)
        return 0.0  # a general qd_r depends on the factorization; covered at qd_r = qd
    if group == "inverse_dynamics":
        return _relative(out, ref.inverse_dynamics)
    raise ArgumentError(f"group: expected one of {', '.join(GROUPS)}, got {group!r}")


@dataclass(frozen=True)
class Case:
    """One timed way of computing one group's quantity.

    Attributes
    ----------
    group : key of :data:`GROUPS`
    function : str
        What is called, as a user would write it.
    route : str
        The algorithm: e.g. ``"NE* recursion, N sweeps"``, ``"closed form, CSE"``.
    backend : str
        Where it runs: ``"symne numeric"``, ``"generated NumPy"``, ``"Pinocchio"``...
    bind : callable
        ``bind(state) -> (function, args)``; ``function(*args)`` is what is
        timed (no wrapper) and what is checked.
    factorization : {"ne_star", "christoffel", None}
    """

    group: str
    function: str
    route: str
    backend: str
    bind: Callable[[State], tuple[Callable, tuple]]
    factorization: str | None = None


@dataclass
class CaseResult:
    """The outcome of one case on one robot.

    ``status`` is ``"ok"`` (timed and checked), ``"skipped"`` (``note`` says
    why) or ``"failed"`` (it raised or missed its check; ``note`` says which).
    """

    group: str
    function: str
    route: str
    backend: str
    status: str
    note: str = ""
    timing: Timing | None = None
    error: float | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict:
        """The fields as plain data (``timing`` as :meth:`Timing.to_dict`); ``extra`` only if not empty."""
        out = asdict(self)
        if not out["extra"]:
            del out["extra"]
        return out


def skipped(group: str, function: str, route: str, backend: str, note: str) -> CaseResult:
    return CaseResult(group, function, route, backend, "skipped", note)


# --- symne's numeric API -------------------------------------------------------------


def numeric_cases(robot: Robot) -> list[Case]:
    """symne's numeric API: the NE* recursion in Python, one state per call."""
    d = dynamics
    return [
        Case(
            "coriolis_matrix",
            "symne.coriolis_matrix",
            "NE* recursion, N sweeps",
            "symne numeric",
            lambda s: (d.coriolis_matrix, (robot, s.q, s.qd)),
            "ne_star",
        ),
        Case(
            "coriolis_matrix",
            "symne.coriolis_matrix(variant='christoffel')",
            "NE* christoffel, N sweeps",
            "symne numeric",
            lambda s: (d.coriolis_matrix, (robot, s.q, s.qd, "christoffel")),
            "christoffel",
        ),
        Case(
            "coriolis_transpose_qd",
            "symne.coriolis_transpose_qd(method='sweeps')",
            "NE*, paper's N sweeps (eq. 28)",
            "symne numeric",
            lambda s: (d.coriolis_transpose_qd, (robot, s.q, s.qd, "sweeps")),
            "ne_star",
        ),
        Case(
            "coriolis_transpose_qd",
            "symne.coriolis_transpose_qd",
            "O(N): Mdot qd - c, dual numbers",
            "symne numeric",
            lambda s: (d.coriolis_transpose_qd, (robot, s.q, s.qd)),
        ),
        Case(
            "passivity_torque",
            "symne.passivity_torque",
            "NE*, one sweep (eq. 25)",
            "symne numeric",
            lambda s: (d.passivity_torque, (robot, s.q, s.qd, s.qd_r, s.qdd_r)),
            "ne_star",
        ),
        Case(
            "inverse_dynamics",
            "symne.rnea",
            "NE, one sweep",
            "symne numeric",
            lambda s: (d.rnea, (robot, s.q, s.qd, s.qdd_r)),
        ),
    ]


# --- symne.compile ---------------------------------------------------------------------


def compiled_cases(robot: Robot) -> list[Case] | list[CaseResult]:
    """The methods of ``symne.compile(robot)`` (generated C through cffi), or skipped results saying why."""
    rows = [
        ("coriolis_matrix", "symne.compile(robot).coriolis_matrix", "NE* C*, N sweeps (C)", "ne_star"),
        (
            "coriolis_transpose_qd",
            "symne.compile(robot).coriolis_transpose_qd",
            "O(N): Mdot qd - c (C)",
            None,
        ),
        ("passivity_torque", "symne.compile(robot).passivity_torque", "NE*, one sweep (C)", "ne_star"),
        ("inverse_dynamics", "symne.compile(robot).rnea", "NE, one sweep (C)", None),
    ]
    from ..compiled import CompileError, compile

    try:
        dyn = compile(robot, fallback=False)
    except CompileError as exc:
        return _skipped_rows("symne.compile", rows, str(exc), with_route=True)
    calls = {
        "coriolis_matrix": lambda s: (dyn.coriolis_matrix, (s.q, s.qd)),
        "coriolis_transpose_qd": lambda s: (dyn.coriolis_transpose_qd, (s.q, s.qd)),
        "passivity_torque": lambda s: (dyn.passivity_torque, (s.q, s.qd, s.qd_r, s.qdd_r)),
        "inverse_dynamics": lambda s: (dyn.rnea, (s.q, s.qd, s.qdd_r)),
    }
    return _row_cases("symne.compile", rows, calls)


def _row_cases(backend: str, rows, calls) -> list[Case]:
    """One case per row ``(group, function, route, factorization)``, timing ``calls[group]``."""
    return [Case(g, f, r, backend, calls[g], fact) for g, f, r, fact in rows]


def _skipped_rows(backend: str, rows, note: str, with_route: bool = False) -> list[CaseResult]:
    """The rows as skipped results (route ``"-"`` unless ``with_route``)."""
    return [skipped(g, f, r if with_route else "-", backend, note) for g, f, r, _ in rows]


# --- Pinocchio ------------------------------------------------------------------------


def _pinocchio_transpose_qd(pin, model, data, q, qd):
    return pin.computeCoriolisMatrix(model, data, q, qd).T @ qd


def _pinocchio_passivity(pin, model, data, zero, q, qd, qd_r, qdd_r):
    # M qdd_r + g is one RNEA call at zero velocity; only C qd_r needs the matrix.
    return pin.rnea(model, data, q, zero, qdd_r) + pin.computeCoriolisMatrix(model, data, q, qd) @ qd_r


def pinocchio_cases(robot: Robot) -> list[Case] | list[CaseResult]:
    """Pinocchio (C++, called from Python) on the same robot, or skipped results saying why."""
    rows = [
        ("coriolis_matrix", "pinocchio.computeCoriolisMatrix", "Christoffel, recursive (C++)", "christoffel"),
        (
            "coriolis_transpose_qd",
            "pinocchio.computeCoriolisMatrix(...).T @ qd",
            "Christoffel matrix, transposed",
            "christoffel",
        ),
        (
            "passivity_torque",
            "pinocchio.rnea(q, 0, qdd_r) + computeCoriolisMatrix(q, qd) @ qd_r",
            "NE for M qdd_r + g, matrix C (C++)",
            "christoffel",
        ),
        ("inverse_dynamics", "pinocchio.rnea", "NE, one sweep (C++)", None),
    ]
    try:
        import pinocchio as pin

        from ..interop.pinocchio import to_pinocchio
    except ImportError as exc:
        return _skipped_rows("Pinocchio", rows, f"Pinocchio unavailable ({exc}); {pip_install('pin')}")
    model = to_pinocchio(robot)
    data = model.createData()
    zero = np.zeros(robot.dof)
    calls = {
        "coriolis_matrix": lambda s: (pin.computeCoriolisMatrix, (model, data, s.q, s.qd)),
        "coriolis_transpose_qd": lambda s: (_pinocchio_transpose_qd, (pin, model, data, s.q, s.qd)),
        "passivity_torque": lambda s: (
            _pinocchio_passivity,
            (pin, model, data, zero, s.q, s.qd, s.qd_r, s.qdd_r),
        ),
        "inverse_dynamics": lambda s: (pin.rnea, (model, data, s.q, s.qd, s.qdd_r)),
    }
    return _row_cases("Pinocchio", rows, calls)


# --- Robotics Toolbox -----------------------------------------------------------------


def _toolbox_passivity(model, q, qd, qd_r, qdd_r):
    return model.inertia(q) @ qdd_r + model.coriolis(q, qd) @ qd_r + model.gravload(q)


def _toolbox_transpose_qd(model, q, qd):
    return model.coriolis(q, qd).T @ qd


def toolbox_cases(robot: Robot) -> list[Case] | list[CaseResult]:
    """The Robotics Toolbox for Python on the same robot, or skipped results saying why."""
    from .toolbox import ToolboxUnavailableError, to_toolbox

    rows = [
        (
            "coriolis_matrix",
            "roboticstoolbox DHRobot.coriolis",
            "Christoffel, N(N+1)/2 NE calls",
            "christoffel",
        ),
        (
            "coriolis_transpose_qd",
            "roboticstoolbox coriolis(...).T @ qd",
            "Christoffel matrix, transposed",
            "christoffel",
        ),
        (
            "passivity_torque",
            "roboticstoolbox inertia + coriolis + gravload",
            "matrices M, C, g",
            "christoffel",
        ),
        ("inverse_dynamics", "roboticstoolbox DHRobot.rne", "NE, one sweep (C extension)", None),
    ]
    try:
        model = to_toolbox(robot)
    except ToolboxUnavailableError as exc:
        return _skipped_rows("Robotics Toolbox", rows, str(exc))
    calls = {
        "coriolis_matrix": lambda s: (model.coriolis, (s.q, s.qd)),
        "coriolis_transpose_qd": lambda s: (_toolbox_transpose_qd, (model, s.q, s.qd)),
        "passivity_torque": lambda s: (_toolbox_passivity, (model, s.q, s.qd, s.qd_r, s.qdd_r)),
        "inverse_dynamics": lambda s: (model.rne, (s.q, s.qd, s.qdd_r)),
    }
    return _row_cases("Robotics Toolbox", rows, calls)
