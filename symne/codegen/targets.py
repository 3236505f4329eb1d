"""The codegen targets as data: a registry, as SymPy keeps its printers, so that a target is one registration.

A :class:`Target` says everything :mod:`.render` needs to write one language:

* the printer (a SymPy code printer class taking a symbol-to-slot map) and the
  slot pattern of an argument entry (``q[3]`` in C, ``q[..., 3]`` in NumPy);
* ``routine_view``: each routine's printed code as its templates read it
  (``r.<target name>`` in a template);
* ``package_view``, optional: extra names for the templates, for the package
  as a whole (the C target's momentum-observer step);
* the files it contributes: (template, file-name pattern) pairs, the pattern
  formatted with ``prefix`` (the robot's name as an identifier);
* ``template_dir``, optional: where its templates are, if not in symne's
  ``templates/``; ``backend``, optional: the Python module of the package that
  calls its code (listed in the package's ``_BACKENDS``).

A new target (Rust, CasADi, C++/Eigen, or a looped C that reads per-link
tables) is a :class:`Target` passed to :func:`register_target`, plus its
templates and tests.  The built-in ones are registered at the bottom of this
module, in the order every package lists them.  A target's hooks see the
derived :class:`~symne.codegen.routines.Routine` objects and the
:class:`~symne.codegen.render.PackageMeta`; ``package_view`` also gets the
:class:`~symne.model.Robot` when the caller has it (for a representation built
from the robot's constants rather than from the printed routines).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from .. import cbuild
from ..errors import ArgumentError
from . import observer_step
from .c_parts import c_parts
from .printers import C_SLOT, NUMPY_SLOT, BatchNumPyPrinter, CPrinter, slots


@dataclass(frozen=True)
class Target:
    """One output language of :func:`~symne.codegen.generate_package` (see the module docstring).

    Attributes
    ----------
    name : str
        What ``--target`` and ``generate_package(targets=...)`` call it.
    files : tuple of (str, str)
        (template name, file-name pattern with ``{prefix}``), rendered in this order.
    printer : type
        A SymPy code printer class, called as ``printer(slots)``.
    slot : str
        Pattern of an argument entry, with ``{name}`` and ``{i}`` (from 0) or ``{i1}`` (from 1).
    routine_view : callable
        ``routine_view(routine, printer, dof) -> dict``: the routine's printed code.
    package_view : callable, optional
        ``package_view(meta, routines, robot) -> dict``: extra template names (``robot`` may be None).
    template_dir : path, optional
        A directory searched for this target's templates after symne's own.
    backend : str, optional
        The Python module of the package that calls this target's code.
    """

    name: str
    files: tuple[tuple[str, str], ...]
    printer: type
    slot: str
    routine_view: Callable[..., dict]
    package_view: Callable[..., dict] | None = None
    template_dir: Path | None = None
    backend: str | None = None

    def print_routine(self, routine, dof: int) -> dict:
        """``routine`` printed for this target, as its templates see it.

        A routine of the looped representation (:mod:`.looped`) arrives printed already, for the
        built-in targets only: ``routine.body[name]``.  A composite-body routine carries its C in
        loops (:mod:`.composite_loops`) and its expressions for every other target.
        """
        if routine.body is not None and self.name not in routine.body and not routine.results:
            raise ArgumentError(
                f"target {self.name!r}: {routine.name} is in the looped representation, which only "
                f"{' and '.join(routine.body)} print; generate with representation='unrolled'"
            )
        printer = self.printer(slots(routine.spec.arguments, dof, self.slot))
        return self.routine_view(routine, printer, dof)


_REGISTRY: dict[str, Target] = {}


def register_target(target: Target, replace: bool = False) -> Target:
    """Add ``target`` to the registry (after the others); ``replace=True`` replaces one of that name."""
    if not isinstance(target, Target):
        raise TypeError(f"register_target: expected a Target, got {type(target).__name__}")
    if target.name in _REGISTRY and not replace:
        raise ValueError(f"register_target: a target named {target.name!r} is registered already")
    _REGISTRY[target.name] = target
    return target


def unregister_target(name: str) -> None:
    """Remove the target ``name`` (a test's toy target, say); the built-in ones are needed by symne."""
    if name in BUILT_IN:
        raise ValueError(f"unregister_target: {name!r} is built in")
    _REGISTRY.pop(name, None)


def target(name: str) -> Target:
    """The registered target ``name`` (KeyError if there is none)."""
    return _REGISTRY[name]


def target_names() -> tuple[str, ...]:
    """The registered targets' names, in registration order (the order of a package's files)."""
    return tuple(_REGISTRY)


def template_dirs(names: Sequence[str]) -> tuple[Path, ...]:
    """The extra template directories of the targets ``names``."""
    return tuple(dict.fromkeys(t.template_dir for t in map(target, names) if t.template_dir is not None))


# --- the built-in targets -----------------------------------------------------------------


def _numpy_view(routine, printer, dof: int) -> dict:
    if routine.body is not None and "numpy" in routine.body:  # the looped representation: printed already
        return {"body": routine.body["numpy"]}
    shape = routine.shape
    indices = [(k,) if len(shape) == 1 else divmod(k, dof) for k in range(len(routine.results))]
    return {
        "temporaries": [(t.name, printer.doprint(e)) for t, e in routine.temporaries],
        "results": [(idx, printer.doprint(e)) for idx, e in zip(indices, routine.results, strict=True)],
    }


def _c_view(routine, printer, dof: int) -> dict:
    lanes = None if routine.body is None else routine.body.get("c")
    if lanes is not None and not routine.results:  # the looped representation: printed already
        return {"temporaries": [], "results": [], "split": None, "body": lanes}
    temporaries = [(t.name, printer.doprint(e)) for t, e in routine.temporaries]
    results = list(enumerate(printer.doprint(e) for e in routine.results))
    view = {
        "temporaries": temporaries,
        "results": results,
        # A large routine is a chain of functions: gcc's time grows about quadratically with a function.
        "split": c_parts(routine.temporaries, temporaries, routine.results, results),
    }
    if lanes is not None:  # composite bodies: loops across links where the build vectorizes them
        view["lanes"] = lanes
    return view


def _c_package_view(meta, routines, robot=None) -> dict:
    """The build's compiler flags, and the C momentum-observer step in a package with the routine it calls."""
    observer = None
    if observer_step.ROUTINE in {r.name for r in routines}:
        observer = observer_step.c_view(meta.prefix, f"{meta.prefix}_{observer_step.ROUTINE}")
    # Written into the standalone build.py: the same flags, the same bytes.
    return {
        "observer": observer,
        "compile_args": cbuild.PACKAGE_BUILD,
        "fastcall_source": FASTCALL_SOURCE.read_text().rstrip("\n"),
    }


#: The single-state entry of a package's C functions (and of symne.compile), copied into each package.
FASTCALL_SOURCE = Path(__file__).resolve().parent / "fastcall.c"


NUMPY = Target(
    name="numpy",
    files=(("numpy_backend.py.j2", "numpy_backend.py"),),
    printer=BatchNumPyPrinter,
    slot=NUMPY_SLOT,
    routine_view=_numpy_view,
    backend="numpy_backend",
)
C = Target(
    name="c",
    files=(
        ("dynamics.h.j2", "{prefix}_dynamics.h"),
        ("dynamics.c.j2", "{prefix}_dynamics.c"),
        ("build.py.j2", "build.py"),
        ("c_backend.py.j2", "c_backend.py"),
        ("fastcall.c.j2", "fastcall.c"),
    ),
    printer=CPrinter,
    slot=C_SLOT,
    routine_view=_c_view,
    package_view=_c_package_view,
    backend="c_backend",
)
#: The targets symne ships, and the default of ``generate_package(targets=...)``.
BUILT_IN = ("numpy", "c")
register_target(NUMPY)
register_target(C)
