"""``symne.compile(robot)``: the numeric API at compiled speed, with no codegen step to run.

The first call for a robot generates its NE*-based routines from the recursion (seconds, no closed
form), writes them as a package into the user's cache directory and builds the C with cffi; later
calls, in any process, load that build.  See :mod:`symne.compiled.cache` for the key and the
guarantees, and :class:`~symne.compiled.dynamics.CompiledDynamics` for the methods.
"""

from __future__ import annotations

import importlib
import os
import sys
import tempfile
import warnings
from pathlib import Path

from ..errors import ArgumentError, ArgumentTypeError, BuildError
from ..model import Robot
from ..variants import Variant
from . import cache as store
from .dynamics import CompiledDynamics

__all__ = ["compile", "CompiledDynamics", "CompileError", "CompileWarning"]


class CompileError(BuildError):
    """The C code of a robot could not be built or loaded; the message says what is missing.

    A user's environment, not a bug: the CLI prints it as one line with exit code 2.
    """


class CompileWarning(UserWarning):
    """A one-line notice from :func:`symne.compile`: a fallback taken, or a damaged cache entry rebuilt."""


#: Compiled robots of this process, by cache entry (loading an extension twice gains nothing).
_LOADED: dict[tuple, CompiledDynamics] = {}


def compile(  # noqa: A001
    robot: Robot | str | os.PathLike,
    *,
    variant: str | Variant = "0001",
    cache: bool = True,
    fallback: bool = True,
    target: str = "c",
) -> CompiledDynamics:
    """Compiled dynamics of ``robot``: the numeric API's functions as methods, at C speed.

    Parameters
    ----------
    robot : Robot, or str
        A robot, a built-in robot name or a robot file (see :func:`symne.load_robot`).
    variant : str
        The NE* variant of ``passivity_torque``, ``ne_star`` and the default ``coriolis_matrix``.
        ``coriolis_matrix`` also carries the other skew-consistent variant(s).
    cache : bool
        Keep the generated code and its build in the user cache directory (``$SYMNE_CACHE_DIR``, else
        ``$XDG_CACHE_HOME/symne``, else ``~/.cache/symne``) and reuse them; ``False`` builds afresh
        in a temporary directory.
    fallback : bool
        Without cffi or a working C compiler, use the generated NumPy code and say so in one
        :class:`CompileWarning` line (default); ``False`` raises :class:`CompileError` instead.
    target : {"c", "numpy"}
        ``"numpy"`` skips C and uses the generated NumPy code (no compiler needed, slower).

    Returns
    -------
    CompiledDynamics
        ``mass_matrix(q)``, ``gravity_torques(q)``, ``coriolis_vector(q, qd)``,
        ``coriolis_matrix(q, qd, variant=None)``, ``mass_matrix_derivative(q, qd)``,
        ``coriolis_transpose_qd(q, qd)``, ``momentum(q, qd)``, ``rnea(q, qd, qdd)``,
        ``ne_star(q, qd, qd_a, qdd)``, ``passivity_torque(q, qd, qd_r, qdd_r)``: each takes one state,
        shape ``(N,)``, or a batch, ``(..., N)`` (one C call for the whole batch), checks its
        arguments as the numeric API does (a NaN or an infinity is refused), and returns its numbers.
        ``target`` says whether C or NumPy runs them.

    Notes
    -----
    Two environment variables steer the C batch calls (neither changes a number: each state of a
    batch has the bits of the single-state call).  ``$SYMNE_THREADS``: how many threads a large
    batch is split over (default: the CPUs this process may run on; ``CompiledDynamics.threads``
    sets it per robot; set 1 when the caller runs its own threads or processes, so that they do
    not oversubscribe the CPUs).  ``$SYMNE_BATCH_KERNELS=portable``, read here: build without the
    vector code (GCC's 4-lane vectors, AVX2 on x86), as a compiler or CPU without them gets; a
    build of its own in the cache.  ``CompiledDynamics.batch_lanes`` says which path runs.

    Raises
    ------
    CompileError
        With ``fallback=False``, when the C cannot be built; the message names what is missing.
    symne.ArgumentError
        A bad ``variant``, ``target`` or ``$SYMNE_BATCH_KERNELS``/``$SYMNE_THREADS``.
    symne.RobotModelError
        Unknown robot name or a bad robot file.
    """
    robot = _robot(robot)
    variant = Variant(variant)
    if target not in ("c", "numpy"):
        raise ArgumentError(f"target: expected 'c' or 'numpy', got {target!r}")
    from .vector import kernel_mode

    key = store.entry_key(robot, variant, kernels=kernel_mode())
    if not cache_enabled(cache):
        scratch = Path(tempfile.mkdtemp(prefix="symne-compile-"))
        return _build(robot, variant, key, scratch, fallback, target, temp=True)
    directory = store.entry_dir(key)
    loaded = _LOADED.get((directory, fallback, target))
    if loaded is not None:
        return loaded
    with store.in_use(directory) as use:  # held against pruning until loaded
        result = _build(robot, variant, key, directory, fallback, target, use=use)
        if use.wrote:
            _prune_quietly()
    _LOADED[(directory, fallback, target)] = result
    return result


def _prune_quietly() -> None:
    """The cache's automatic upkeep after a new entry (see cache.prune); it never fails a compile."""
    try:
        store.prune()
    except OSError:
        pass


def cache_enabled(value) -> bool:
    if not isinstance(value, bool):
        raise ArgumentTypeError(f"cache: expected True or False, got {value!r}")
    return value


def _robot(robot) -> Robot:
    if isinstance(robot, Robot):
        return robot
    from ..loaders import load_robot

    return load_robot(robot)


def _notice(message: str) -> None:
    warnings.warn(message, CompileWarning, stacklevel=3)


def _entry(robot, variant, key, directory, temp) -> bool:
    """Make sure the entry ``directory`` holds the package: checked if cached, else generated (True)."""
    if not temp:
        try:
            store.check_entry(directory, key)
            return False
        except store.CacheError as e:
            if directory.exists():
                _notice(f"symne.compile({robot.name}): damaged cache entry rebuilt ({e})")
                store.remove_entry(directory)
    files = _generate(robot, variant, key["targets"], key.get("kernels", "vector"))
    if temp:
        directory.mkdir()
        for name, text in files.items():
            (directory / name).write_text(text)
        return True
    try:
        store.write_entry(directory, key, files)
    except store.CacheError:  # another process won the race with a damaged entry: replace it once
        store.remove_entry(directory)
        store.write_entry(directory, key, files)
    return True


def _generate(robot, variant, targets, kernels="vector") -> dict[str, str]:
    from ..codegen import c_parts
    from ..codegen.render import PackageMeta, render_package
    from . import observer, routines, vector

    meta = PackageMeta.of(robot, variant, True, targets)
    derived = routines.derive(robot, variant)
    with c_parts.splitting_above(c_parts.COMPILE_SPLIT_ABOVE):  # a cold compile is the first call
        files = render_package(meta, derived)
    if "c" in targets:
        vector.add_batch_kernels(files, meta.prefix, robot.dof, derived, mode=kernels)
        observer.add_observer_run(files, meta.prefix)
    return files


def _package(robot, variant, key, directory, temp, use=None):
    from ..packages import forget_package, import_package

    if _entry(robot, variant, key, directory, temp) and use is not None:
        use.wrote = True
    name = f"_symne_compiled_{directory.parent.name.rsplit('-', 1)[-1]}_{directory.name}"
    forget_package(name)
    package = import_package(directory, name)
    if "c" in key["targets"]:
        importlib.import_module(name + ".build")
        if temp:
            package.build.BUILD_DIR = directory
    return package, name


def _build(robot, variant, key, directory, fallback, target, temp=False, use=None) -> CompiledDynamics:
    """Only the C is generated (printing is most of a cold compile); the NumPy code only if C fails."""
    if target == "numpy":
        reason = "target='numpy' asked for"
    else:
        package, name = _package(robot, variant, dict(key, targets=["c"]), directory / "c", temp, use)
        reason = _load_c(robot, package, name)
        if reason is None:
            if use is not None:
                use.note_extension(package.build.extension_path())
            return CompiledDynamics(robot, variant, package, directory / "c")
        if not fallback:
            raise CompileError(f"symne.compile({robot.name}): {reason}")
        _notice(f"symne.compile({robot.name}): using the generated NumPy code, not C: {reason}")
    package, _ = _package(robot, variant, dict(key, targets=["numpy"]), directory / "numpy", temp, use)
    return CompiledDynamics(robot, variant, package, directory / "numpy", reason=reason)


def _load_c(robot, package, name) -> str | None:
    """Import the package's C backend, building it if need be; None, or why it cannot be had."""
    BuildError = package.build.BuildError
    try:
        package.c_backend  # noqa: B018 (imports and builds)
        return None
    except BuildError as e:
        if "cannot load" not in str(e):
            return _reason(e)
        first = e
    # The build on disk is damaged: rebuild it once.
    _notice(f"symne.compile({robot.name}): damaged C build rebuilt ({first})")
    sys.modules.pop(name + ".c_backend", None)
    try:
        package.build.build(force=True)
        package.c_backend  # noqa: B018
        return None
    except BuildError as e:
        return _reason(e)


def _reason(error) -> str:
    text = str(error)
    prefix = "cannot build the C backend of "
    if text.startswith(prefix):  # "... of ROBOT: what" -> "what"
        text = text.split(": ", 1)[-1]
    return text
