"""Code generation: standalone NumPy and C code of one robot's dynamics.

``symne codegen ROBOT`` (or :func:`generate_package`) writes a Python package
with a NumPy backend and a C99 backend (built into an extension with cffi),
holding the same functions: ``M``, ``g``, ``c``, both Coriolis matrices (the
Christoffel closed form and the NE* ``C*``), ``C^T qd`` by three routes, the
momentum, inverse dynamics and the passivity torque.

Layers, one module each: :mod:`.terms` runs the one NE* recursion on
symengine scalars; :mod:`.christoffel` differentiates ``M``; :mod:`.routines`
says what each generated function is (inputs, output, assignments after CSE);
:mod:`.printers` are SymPy's C99 and NumPy printers with array slots;
:mod:`.targets` registers each target (printer, slots, views, templates):
a new language is one :func:`register_target`;
:mod:`.render` lays the printed code out with the Jinja templates;
:mod:`.output` writes the package atomically; :mod:`.check` verifies that a
committed package is what the generator writes today.
"""

from .output import OutputError
from .package import (
    CodegenError,
    default_out_dir,
    forget_package,
    generate_package,
    import_package,
    render_files,
)
from .routines import CATALOGUE, ROUTINE_NAMES
from .targets import Target, register_target, target_names

__all__ = [
    "CATALOGUE",
    "CodegenError",
    "OutputError",
    "ROUTINE_NAMES",
    "default_out_dir",
    "forget_package",
    "generate_package",
    "import_package",
    "register_target",
    "render_files",
    "Target",
    "target_names",
]
