"""Where the control code gets its dynamic terms: the library, or generated code.

The observer, the controller and the simulator ask a *dynamics backend* for
the terms they need, by the names ``symne codegen`` gives its generated
functions::

    mass_matrix(q)                        inverse_dynamics(q, qd, qdd)
    gravity_torques(q)                    momentum(q, qd)
    coriolis_transpose_qd(q, qd)          passivity_torque(q, qd, qd_r, qdd_r)

:class:`LibraryDynamics` answers them from :mod:`symne.dynamics` for any
robot; a generated module (``generated/<robot>/numpy_backend`` or
``c_backend``) answers them with no symne at run time.  Any object or module
with the functions a user needs will do: :func:`resolve_backend` checks.

``backend="auto"`` (the default of the observer, the controller and the
simulator) resolves the same way in every folder, by :func:`auto_backend`:
the robot compiled by :func:`symne.compile` (C), else its generated NumPy
code (no compiler or cffi here), else the library.
"""

from __future__ import annotations

import importlib
import os
import sys
import types
import warnings
from collections.abc import Sequence
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import dynamics
from ..errors import ArgumentError, ArgumentTypeError
from ..model import Robot
from ..variants import Variant

__all__ = [
    "AUTO",
    "DynamicsBackend",
    "LibraryDynamics",
    "auto_backend",
    "resolve_backend",
    "load_generated_backend",
    "generated_fingerprint",
    "BACKEND_FUNCTIONS",
]


@runtime_checkable
class DynamicsBackend(Protocol):
    """What the observer, the controller and the simulator call on a dynamics backend.

    :class:`LibraryDynamics`, a generated ``numpy_backend`` or ``c_backend``
    module and the result of :func:`symne.compile` all have these functions
    (each takes one state, shape ``(N,)``; the generated and compiled ones take
    a batch ``(..., N)`` too).  A caller needs only the ones it calls:
    :func:`resolve_backend` checks those by name, so a partial backend (just
    ``mass_matrix`` and ``inverse_dynamics`` for a plant) is fine; an object
    with all of them is an instance of this protocol.
    """

    def mass_matrix(self, q: ArrayLike) -> NDArray[np.float64]: ...

    def gravity_torques(self, q: ArrayLike) -> NDArray[np.float64]: ...

    def inverse_dynamics(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> NDArray[np.float64]: ...

    def momentum(self, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]: ...

    def coriolis_transpose_qd(self, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]: ...

    def passivity_torque(
        self, q: ArrayLike, qd: ArrayLike, qd_r: ArrayLike, qdd_r: ArrayLike
    ) -> NDArray[np.float64]: ...


#: The functions of :class:`DynamicsBackend`, by name (a test holds the two equal).
BACKEND_FUNCTIONS = (
    "mass_matrix",
    "gravity_torques",
    "inverse_dynamics",
    "momentum",
    "coriolis_transpose_qd",
    "passivity_torque",
)


AUTO = "auto"
#: ``backend="auto"`` compiles robots up to this many joints (``C*`` alone is N sweeps over N joints, so a
#: cold compile grows fast from its seconds at 7; ``symne bench`` generates code up to the same N).
AUTO_MAX_DOF = 12


class LibraryDynamics:
    """The backend functions, computed by symne's numeric API for one robot.

    Parameters
    ----------
    robot : Robot
    ctqd : {"dual", "sweeps"}
        Route for ``C^T qd``: the O(N) dual-number sweep (default) or the
        paper's N sweeps (eq. 28); see :func:`symne.coriolis_transpose_qd`.
    variant : str
        NE* variant of the passivity torque and of the ``"sweeps"`` route.
    """

    def __init__(self, robot: Robot, ctqd: str = "dual", variant: str | Variant = "0001") -> None:
        if ctqd not in ("dual", "sweeps"):
            raise ArgumentError(f"ctqd: expected 'dual' or 'sweeps', got {ctqd!r}")
        self.robot = robot
        self.ctqd = ctqd
        self.variant = variant

    def __repr__(self) -> str:
        return f"LibraryDynamics({self.robot.name!r}, ctqd={self.ctqd!r}, variant={self.variant!r})"

    def mass_matrix(self, q: ArrayLike) -> NDArray[np.float64]:
        return dynamics.mass_matrix(self.robot, q)

    def gravity_torques(self, q: ArrayLike) -> NDArray[np.float64]:
        return dynamics.gravity_torques(self.robot, q)

    def inverse_dynamics(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> NDArray[np.float64]:
        return dynamics.rnea(self.robot, q, qd, qdd)

    def momentum(self, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]:
        return dynamics.momentum(self.robot, q, qd)

    def coriolis_transpose_qd(self, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]:
        return dynamics.coriolis_transpose_qd(self.robot, q, qd, method=self.ctqd, variant=self.variant)

    def passivity_torque(
        self, q: ArrayLike, qd: ArrayLike, qd_r: ArrayLike, qdd_r: ArrayLike
    ) -> NDArray[np.float64]:
        return dynamics.ne_star(self.robot, q, qd, qd_r, qdd_r, variant=self.variant, gravity=True)

    def passivity_torque_christoffel(
        self, q: ArrayLike, qd: ArrayLike, qd_r: ArrayLike, qdd_r: ArrayLike
    ) -> NDArray[np.float64]:
        """The passivity torque with the Christoffel ``C``, as generated packages name it."""
        return dynamics.ne_star(self.robot, q, qd, qd_r, qdd_r, variant="christoffel", gravity=True)


def auto_backend(
    robot: Robot, ctqd: str = "dual", variant: str | Variant = "0001"
) -> tuple[DynamicsBackend, str, list[str]]:
    """``(backend, label, skipped)`` for ``backend="auto"``: compiled C, else generated NumPy, else library.

    ``label`` names what is used ("compiled C", "generated NumPy", "library"); ``skipped`` lists, one
    line each, why faster ones were passed over.  Whatever the current folder: a ``generated/``
    package there plays no part.
    """
    from ..compiled import CompileWarning, compile

    if ctqd == "sweeps":  # the paper's N sweeps, asked for by name: the library runs them as written
        return (
            LibraryDynamics(robot, ctqd=ctqd, variant=variant),
            "library",
            ["ctqd='sweeps' asks for the library"],
        )
    if robot.dof > AUTO_MAX_DOF:
        note = f"{robot.dof} joints: not compiled automatically beyond {AUTO_MAX_DOF} (symne.compile does it)"
        return LibraryDynamics(robot, ctqd=ctqd, variant=variant), "library", [note]
    skipped = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", CompileWarning)
        try:
            dyn = compile(robot, variant=variant)
        except (OSError, ValueError, ImportError, RuntimeError) as e:  # e.g. an unwritable cache
            dyn = None
            skipped.append(f"symne.compile: {str(e).splitlines()[0] if str(e) else type(e).__name__}")
    skipped += [str(w.message) for w in caught if issubclass(w.category, CompileWarning)]
    if dyn is None:
        return LibraryDynamics(robot, ctqd=ctqd, variant=variant), "library", skipped
    label = "compiled C" if dyn.target == "c" else "generated NumPy"
    return dyn, f"{label} (symne.compile)", skipped


def resolve_backend(
    robot: Robot, backend: Any, needs: Sequence[str], ctqd: str = "dual", variant: str | Variant = "0001"
) -> DynamicsBackend:
    """The backend to use: ``backend`` itself once checked, the library's, or the automatic choice.

    Parameters
    ----------
    robot : Robot
    backend : "auto", None, object or module
        ``"auto"`` for :func:`auto_backend` (its notices become one :class:`symne.CompileWarning`
        line each), ``None`` for :class:`LibraryDynamics`; otherwise anything with the functions
        named in ``needs``.
    needs : sequence of str
        Function names the caller will call.
    """
    if isinstance(backend, str) and backend == AUTO:
        from ..compiled import CompileWarning

        backend, _, skipped = auto_backend(robot, ctqd=ctqd, variant=variant)
        for reason in skipped:
            if not isinstance(backend, LibraryDynamics) or "sweeps" not in reason:
                warnings.warn(reason, CompileWarning, stacklevel=3)
    if backend is None:
        return LibraryDynamics(robot, ctqd=ctqd, variant=variant)
    if isinstance(backend, str):
        raise ArgumentError(f"backend: expected 'auto', None or a dynamics backend, got {backend!r}")
    label = getattr(backend, "__name__", type(backend).__name__)
    missing = [name for name in needs if not callable(getattr(backend, name, None))]
    if missing:
        raise ArgumentTypeError(
            f"backend: {label} has no function {', '.join(missing)} (expected {', '.join(needs)})"
        )
    dof = getattr(backend, "DOF", None)  # generated modules say how many joints they were made for
    if isinstance(dof, int) and dof != robot.dof:
        raise ArgumentError(f"backend: {label} is for {dof} joints, the robot {robot.name} has {robot.dof}")
    return backend


def load_generated_backend(
    robot_name: str, target: str = "c", root: str | os.PathLike | None = None
) -> types.ModuleType:
    """Import the generated backend ``generated.<robot_name>.<target>_backend``.

    ``symne codegen ROBOT`` writes it into ``generated/ROBOT/``, a package
    importable from the project root.  When ``generated`` is not importable
    as it stands (the ``symne`` console script does not put the working
    folder on ``sys.path``), a ``generated/ROBOT/`` in the working folder
    (or in ``root``, when given) is found too.

    Raises
    ------
    ImportError
        With a one-line message saying how to generate it.
    """
    if target not in ("c", "numpy"):
        raise ArgumentError(f"target: expected 'c' or 'numpy', got {target!r}")
    name = f"generated.{robot_name}.{target}_backend"
    try:
        try:
            return importlib.import_module(name)
        except ModuleNotFoundError as exc:
            here = os.path.abspath(os.getcwd() if root is None else os.fspath(root))
            if exc.name != "generated" or not os.path.isdir(os.path.join(here, "generated", robot_name)):
                raise
            sys.path.append(here)
            return importlib.import_module(name)
    except ImportError as exc:
        raise ImportError(
            f"no generated {target} backend for {robot_name!r} ({name}: {exc}); "
            f"run `symne codegen {robot_name}` from the project root first"
        ) from exc


def generated_fingerprint(module: Any) -> str | None:
    """The robot fingerprint a generated backend was made from (``FINGERPRINT`` of it or its package)."""
    fingerprint = getattr(module, "FINGERPRINT", None)
    if fingerprint is None and "." in getattr(module, "__name__", ""):
        package = importlib.import_module(module.__name__.rsplit(".", 1)[0])
        fingerprint = getattr(package, "FINGERPRINT", None)
    return fingerprint
