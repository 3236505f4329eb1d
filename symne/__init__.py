"""symne: the modified Newton-Euler algorithm for Coriolis factorizations.

See the README for a tour; the public API is re-exported here.
"""

__version__ = "0.1.0"  # first: modules imported below read it

from .compiled import CompiledDynamics, CompileError, CompileWarning, compile  # noqa: A004
from .control import (
    ActuatorFault,
    ExternalForce,
    MomentumObserver,
    PassivityController,
    Quintic,
    Sinusoid,
    simulate,
)
from .dynamics import (
    coriolis_matrix,
    coriolis_transpose_qd,
    coriolis_vector,
    gravity_torques,
    mass_matrix,
    mass_matrix_derivative,
    momentum,
    ne_star,
    passivity_torque,
    rnea,
)
from .errors import ArgumentError, ArgumentTypeError, BuildError, SymneError
from .loaders import load_robot
from .model import DH, Inertia, Joint, Link, Origin, Robot, RobotModelError
from .variants import SKEW_CONSISTENT, Variant

__all__ = [
    "SymneError",
    "ArgumentError",
    "ArgumentTypeError",
    "BuildError",
    "ActuatorFault",
    "CompileError",
    "CompileWarning",
    "CompiledDynamics",
    "compile",
    "ExternalForce",
    "MomentumObserver",
    "PassivityController",
    "Quintic",
    "Sinusoid",
    "simulate",
    "DH",
    "Inertia",
    "Joint",
    "Link",
    "Origin",
    "Robot",
    "RobotModelError",
    "SKEW_CONSISTENT",
    "Variant",
    "coriolis_matrix",
    "coriolis_transpose_qd",
    "coriolis_vector",
    "gravity_torques",
    "load_robot",
    "mass_matrix",
    "mass_matrix_derivative",
    "momentum",
    "ne_star",
    "passivity_torque",
    "rnea",
    "__version__",
]
