"""From a robot to a generated package: derive, print, write."""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

from ..errors import ArgumentError
from ..model import Robot
from ..packages import forget_package, import_package  # noqa: F401 (their home before symne.packages)
from ..variants import FACTORIZATIONS, Variant
from . import composite_loops, looped
from .output import OutputError, check_output_dir, write_package
from .render import TARGETS, PackageMeta, identifier, render_package
from .routines import (
    BY_RECURSION,
    CHRISTOFFEL_ROUTES,
    CLOSED_FORM,
    CLOSED_FORM_MAX_DOF,
    COMPOSITE,
    ROUTINE_NAMES,
    Routine,
    build_routines,
    catalogue,
)
from .targets import target_names
from .terms import SymbolicDynamics

#: ``progress(step, total, label)``, called as each stage starts (steps count from 1).
Progress = Callable[[int, int, str], None]
#: The targets of a package: names, a comma-separated str, or a function of the derived routines
#: returning them (to choose by the size of the code, as ``symne bench`` does for a raw closed form).
Targets = Iterable[str] | str | Callable[[list[Routine]], Iterable[str]]


class CodegenError(ArgumentError):
    """A bad argument to code generation; the message names it and what was expected."""


def _targets(targets: Iterable[str]) -> tuple[str, ...]:
    known = target_names()
    if isinstance(targets, str):
        targets = [t for t in targets.split(",") if t.strip()]
    chosen = []
    for t in targets:
        t = str(t).strip().lower()
        if t not in known:
            raise CodegenError(f"target: unknown target {t!r}: expected {' or '.join(known)}")
        if t not in chosen:
            chosen.append(t)
    if not chosen:
        raise CodegenError(f"target: expected at least one of {', '.join(known)}")
    return tuple(t for t in known if t in chosen)  # a fixed order: the same package, however asked


def _routines(routines) -> tuple[str, ...]:
    """The routine names asked for (``None``: every routine), checked against the catalogue."""
    if routines is None:
        return ROUTINE_NAMES
    if isinstance(routines, str):
        routines = [r for r in routines.split(",") if r.strip()]
    names = tuple(dict.fromkeys(str(r).strip() for r in routines))
    for name in names:
        if name not in ROUTINE_NAMES:
            raise CodegenError(
                f"routines: unknown routine {name!r}: expected some of {', '.join(ROUTINE_NAMES)}"
            )
    if not names:
        raise CodegenError("routines: expected at least one routine name")
    return names


def _variant(variant) -> Variant:
    try:
        v = Variant(variant)
    except ValueError as e:
        raise CodegenError(str(e)) from None
    if v not in FACTORIZATIONS:
        allowed = ", ".join(map(str, FACTORIZATIONS))
        raise CodegenError(
            f"variant: expected a skew-consistent variant ({allowed}), got {v}: "
            "the generated C* and passivity torque rely on Mdot = C* + C*^T"
        )
    return v


def _christoffel(route, robot: Robot, names=ROUTINE_NAMES) -> str:
    if route not in CHRISTOFFEL_ROUTES:
        raise CodegenError(f"christoffel: expected one of {', '.join(CHRISTOFFEL_ROUTES)}, got {route!r}")
    closed_form = any(name in BY_RECURSION for name in names)  # the routines the route changes
    if route == "closed-form" and closed_form and robot.dof > CLOSED_FORM_MAX_DOF:
        raise CodegenError(
            f"christoffel: the closed form is the paper's comparison route, offered up to "
            f"N = {CLOSED_FORM_MAX_DOF}; {robot.name} has {robot.dof} joints (use the default, recursion)"
        )
    return route


def _robot(robot) -> Robot:
    from ..loaders import load_robot

    return load_robot(robot)


def _argument(robot, package_dir=None) -> str:
    """How the package names its robot, so that ``python -m symne.codegen.check`` can load it again.

    A built-in name as it is; a robot file by its path relative to the
    package folder ``package_dir``, so the check finds it from any working
    directory (and after the project moves, as long as the two move together).
    """
    from ..loaders import names_a_file

    if isinstance(robot, Robot):
        return robot.name
    if package_dir is None or not names_a_file(robot):
        return str(robot)
    return Path(os.path.relpath(os.path.abspath(robot), os.path.abspath(package_dir))).as_posix()


def default_out_dir(robot: Robot) -> Path:
    """``generated/<robot name>``, relative to the working directory."""
    return Path("generated") / identifier(robot.name)


def render_files(
    robot,
    targets: Targets = TARGETS,
    variant="0001",
    cse: bool = True,
    progress: Progress | None = None,
    package_dir=None,
    christoffel: str = "recursion",
    routines: Iterable[str] | None = None,
    representation: str = "auto",
) -> dict[str, str]:
    """The files of the package for ``robot``, in memory: relative file name -> text.

    ``package_dir`` is the folder the package is meant for: a robot file is
    recorded relative to it (see :func:`generate_package`, for the other arguments).
    """
    model = _robot(robot)
    request = _request(model, _argument(robot, package_dir), targets, variant, cse, christoffel, routines)
    return _render(request, representation, progress)[0]


def _looped(choice, robot: Robot, christoffel: str, variant="0001") -> frozenset:
    try:
        return looped.looped_names(choice, robot, christoffel, variant)
    except ValueError as e:
        raise CodegenError(str(e)) from None


@dataclass(frozen=True)
class _Request:
    """What a package is asked to hold, every argument checked (see :func:`generate_package`)."""

    robot: Robot
    argument: str  # how the package names its robot (see _argument)
    targets: tuple[str, ...] | Callable[[list[Routine]], Iterable[str]]
    variant: Variant
    cse: bool
    christoffel: str
    names: tuple[str, ...]


def _request(model: Robot, argument: str, targets, variant, cse, christoffel, routines) -> _Request:
    names = _routines(routines)
    return _Request(
        robot=model,
        argument=argument,
        targets=targets if callable(targets) else _targets(targets),
        variant=_variant(variant),
        cse=cse,
        christoffel=_christoffel(christoffel, model, names),
        names=names,
    )


def _render(request: _Request, representation: str, progress, extra_steps: int = 0):
    """Derive and print; ``progress`` sees every stage, plus ``extra_steps`` the caller will report."""
    robot, variant, cse = request.robot, request.variant, request.cse
    christoffel, names = request.christoffel, request.names
    specs = {spec.name: spec for spec in catalogue(christoffel)}
    # The package: the routines asked for, and the routine each alias among them calls.
    chosen = set(names) | {specs[n].alias for n in names if specs[n].alias}
    in_loops = _looped(representation, robot, christoffel, variant) & chosen
    composite = looped.composite_names(representation, robot, christoffel, variant) & chosen
    derived = sum(1 for n in chosen if not specs[n].alias)
    total = 1 + derived + len(chosen) + 1 + extra_steps
    step = 0

    def stage(label):
        nonlocal step
        step += 1
        if progress is not None:
            progress(step, total, label)

    stage(f"symbolic NE* terms of {robot.name} ({robot.dof} joints)")
    dynamics = SymbolicDynamics(robot, variant)

    def derive(name):
        route = COMPOSITE if name in composite else specs[name].route
        how = "CSE" if cse or route != CLOSED_FORM else "expanded, no CSE"
        stage(f"derive {name} ({route}, {how})")

    def derive_loop(name):
        stage(f"derive {name} (NE*, loops over per-link tables)")

    unrolled = [name for name in names if name not in in_loops]
    routines = build_routines(
        dynamics, cse=cse, names=unrolled, progress=derive, christoffel=christoffel, composite=composite
    )
    # Composite bodies in C: kernels of loops over per-link tables, vectorizable across the links.
    prefix = identifier(robot.name)
    own = [r for r in routines if r.name in composite and not r.spec.alias]
    code = composite_loops.shared_code(robot, prefix, own)
    routines = [composite_loops.attach(r, prefix) if r in own else r for r in routines]
    if in_loops:
        loop_specs = [spec for spec in specs.values() if spec.name in in_loops]
        more, loop_code = looped.looped_routines(robot, variant, loop_specs, progress=derive_loop)
        code = loop_code if code is None else {t: f"{loop_code[t]}\n{code[t]}" for t in loop_code}
        by_name = {r.name: r for r in routines + more}
        routines = [by_name[name] for name in specs if name in by_name]
    targets = _targets(request.targets(routines)) if callable(request.targets) else request.targets
    meta = PackageMeta.of(
        robot, variant, cse, targets, request.argument, christoffel=christoffel, representation=representation
    )
    files = render_package(meta, routines, progress=stage, robot=robot, looped=code)
    return files, stage


def generate_package(
    robot: Robot | str | os.PathLike,
    out_dir: str | os.PathLike | None = None,
    targets: Targets = TARGETS,
    variant: str | Variant = "0001",
    cse: bool = True,
    progress: Progress | None = None,
    christoffel: str = "recursion",
    routines: Iterable[str] | None = None,
    representation: str = "auto",
) -> Path:
    """Generate the standalone NumPy and C code of a robot's dynamics as a Python package.

    Parameters
    ----------
    robot : Robot, or str
        A robot, a built-in robot name or a robot file (see :func:`symne.load_robot`).
    out_dir : path-like, optional
        The package directory; default ``generated/<robot name>``.  It is
        replaced atomically, and only if it is empty or was generated by symne.
    targets : iterable of str, a comma-separated str, or callable
        Registered targets (:mod:`symne.codegen.targets`; built in: ``"numpy"``,
        ``"c"``, the default both), or a function called with the derived
        routines (a list of :class:`~symne.codegen.routines.Routine`) that
        returns them, to choose by the size of the code.
    variant : str
        The NE* variant behind ``coriolis_matrix_ne`` and ``passivity_torque``;
        one of the skew-consistent ``"0001"``, ``"1110"`` and ``"christoffel"``.
    cse : bool
        Eliminate common subexpressions (default).  ``False`` writes the
        closed-form (Lagrangian) functions as raw expanded expressions, the
        setting of the paper's MATLAB comparison; the NE* functions keep the
        recursion's intermediate quantities either way, since without them
        they would be the same expanded expressions again.
    progress : callable, optional
        ``progress(step, total, label)`` as each stage starts.
    christoffel : {"recursion", "closed-form"}
        Route of the ``*_christoffel`` routines: NE* with every bit weighted
        1/2 (default, any N), or the Lagrangian closed form from the
        Christoffel symbols of ``M`` (the paper's comparison, N <= 7).
    routines : iterable of str, optional
        The routines of the package (names of :data:`~symne.codegen.ROUTINE_NAMES`;
        a routine that calls another brings it along); default every routine.
    representation : {"auto", "unrolled", "looped", "composite"}
        Straight-line code per routine, or loops over per-link constant tables
        whose bodies are one generic link of NE* (:mod:`symne.codegen.looped`);
        ``"composite"`` derives ``M`` and the Christoffel ``C`` by composite bodies
        (:mod:`symne.composite`; in C also as loops across the links, which the build
        runs where it vectorizes them, :mod:`symne.codegen.composite_loops`) and writes
        the rest straight.  ``"auto"`` chooses
        by size (:func:`~symne.codegen.looped.composite_names`,
        :func:`~symne.codegen.looped.looped_names`).

    Returns
    -------
    pathlib.Path
        The absolute path of the package.

    Raises
    ------
    CodegenError
        Unknown target or routine, or a variant that is not skew-consistent.
    OutputError
        The output folder cannot be written (checked before any work).
    symne.RobotModelError
        Unknown robot name or a bad robot file.
    """
    model = _robot(robot)
    out_dir = Path(out_dir) if out_dir is not None else default_out_dir(model)
    request = _request(model, _argument(robot, out_dir), targets, variant, cse, christoffel, routines)
    _looped(representation, model, request.christoffel, request.variant)  # before the expensive part
    check_output_dir(out_dir)  # before the expensive part
    files, stage = _render(request, representation, progress, extra_steps=1)
    stage(f"write {out_dir}")
    return write_package(files, out_dir)


__all__ = ["CodegenError", "OutputError", "generate_package", "render_files", "default_out_dir"]
