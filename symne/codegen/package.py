"""From a robot to a generated package: derive, print, write."""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from pathlib import Path

from ..errors import ArgumentError
from ..model import Robot
from ..packages import forget_package, import_package  # noqa: F401 (their home before symne.packages)
from ..variants import FACTORIZATIONS, Variant
from .output import OutputError, check_output_dir, write_package
from .render import TARGETS, PackageMeta, identifier, render_package
from .routines import (
    CHRISTOFFEL_ROUTES,
    CLOSED_FORM_MAX_DOF,
    NE_STAR,
    ROUTINE_NAMES,
    build_routines,
    catalogue,
)
from .terms import SymbolicDynamics

#: ``progress(step, total, label)``, called as each stage starts (steps count from 1).
Progress = Callable[[int, int, str], None]


class CodegenError(ArgumentError):
    """A bad argument to code generation; the message names it and what was expected."""


def _targets(targets: Iterable[str]) -> tuple[str, ...]:
    if isinstance(targets, str):
        targets = [t for t in targets.split(",") if t.strip()]
    chosen = []
    for t in targets:
        t = str(t).strip().lower()
        if t not in TARGETS:
            raise CodegenError(f"target: unknown target {t!r}: expected {' or '.join(TARGETS)}")
        if t not in chosen:
            chosen.append(t)
    if not chosen:
        raise CodegenError(f"target: expected at least one of {', '.join(TARGETS)}")
    return tuple(t for t in TARGETS if t in chosen)  # a fixed order: the same package, however asked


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


def _christoffel(route, robot: Robot) -> str:
    if route not in CHRISTOFFEL_ROUTES:
        raise CodegenError(f"christoffel: expected one of {', '.join(CHRISTOFFEL_ROUTES)}, got {route!r}")
    if route == "closed-form" and robot.dof > CLOSED_FORM_MAX_DOF:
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
    targets: Iterable[str] = TARGETS,
    variant="0001",
    cse: bool = True,
    progress: Progress | None = None,
    package_dir=None,
    christoffel: str = "recursion",
) -> dict[str, str]:
    """The files of the package for ``robot``, in memory: relative file name -> text.

    ``package_dir`` is the folder the package is meant for: a robot file is
    recorded relative to it (see :func:`generate_package`).
    """
    robot, argument = _robot(robot), _argument(robot, package_dir)
    targets, variant = _targets(targets), _variant(variant)
    christoffel = _christoffel(christoffel, robot)
    return _render(robot, argument, targets, variant, cse, progress, christoffel=christoffel)[0]


def _render(robot, argument, targets, variant, cse, progress, extra_steps=0, christoffel="recursion"):
    """Derive and print; ``progress`` sees every stage, plus ``extra_steps`` the caller will report."""
    specs = catalogue(christoffel)
    derived = sum(1 for spec in specs if not spec.alias)
    total = 1 + derived + len(ROUTINE_NAMES) + 1 + extra_steps
    step = 0

    def stage(label):
        nonlocal step
        step += 1
        if progress is not None:
            progress(step, total, label)

    stage(f"symbolic NE* terms of {robot.name} ({robot.dof} joints)")
    dynamics = SymbolicDynamics(robot, variant)
    routes = {spec.name: spec.route for spec in specs}

    def derive(name):
        how = "CSE" if cse or routes[name] == NE_STAR else "expanded, no CSE"
        stage(f"derive {name} ({routes[name]}, {how})")

    routines = build_routines(dynamics, cse=cse, progress=derive, christoffel=christoffel)
    meta = PackageMeta.of(robot, variant, cse, targets, argument, christoffel=christoffel)
    files = render_package(meta, routines, progress=stage)
    return files, stage


def generate_package(
    robot: Robot | str | os.PathLike,
    out_dir: str | os.PathLike | None = None,
    targets: Iterable[str] | str = TARGETS,
    variant: str | Variant = "0001",
    cse: bool = True,
    progress: Progress | None = None,
    christoffel: str = "recursion",
) -> Path:
    """Generate the standalone NumPy and C code of a robot's dynamics as a Python package.

    Parameters
    ----------
    robot : Robot, or str
        A robot, a built-in robot name or a robot file (see :func:`symne.load_robot`).
    out_dir : path-like, optional
        The package directory; default ``generated/<robot name>``.  It is
        replaced atomically, and only if it is empty or was generated by symne.
    targets : iterable of {"numpy", "c"}, or a comma-separated str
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

    Returns
    -------
    pathlib.Path
        The absolute path of the package.

    Raises
    ------
    CodegenError
        Unknown target, or a variant that is not skew-consistent.
    OutputError
        The output folder cannot be written (checked before any work).
    symne.RobotModelError
        Unknown robot name or a bad robot file.
    """
    targets, variant = _targets(targets), _variant(variant)
    model = _robot(robot)
    christoffel = _christoffel(christoffel, model)
    out_dir = Path(out_dir) if out_dir is not None else default_out_dir(model)
    check_output_dir(out_dir)  # before the expensive part
    robot, argument = model, _argument(robot, out_dir)
    files, stage = _render(
        robot, argument, targets, variant, cse, progress, extra_steps=1, christoffel=christoffel
    )
    stage(f"write {out_dir}")
    return write_package(files, out_dir)


__all__ = ["CodegenError", "OutputError", "generate_package", "render_files", "default_out_dir"]
