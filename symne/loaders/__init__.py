"""Robot loaders: built-in names, TOML robot files, URDF and MJCF.

:func:`load_robot` is the one entry point (re-exported as ``symne.load_robot``).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import replace
from pathlib import Path

from .. import robots as _builtin
from ..model import Robot, RobotModelError
from .toml_loader import dump_robot, load_toml, loads_robot
from .urdf_loader import load_urdf

__all__ = ["load_robot", "load_toml", "loads_robot", "dump_robot", "load_urdf", "names_a_file"]

_EXTENSIONS = (".toml", ".urdf", ".xml")
_EXPECTED = ".toml, .urdf or .xml"


def names_a_file(name_or_path) -> bool:
    """True if :func:`load_robot` reads ``name_or_path`` as a file path, False for a built-in name."""
    if isinstance(name_or_path, os.PathLike):
        return True
    text = str(name_or_path)
    return bool(Path(text).suffix) or os.sep in text or "/" in text


def load_robot(
    name_or_path: str | os.PathLike | Robot,
    tip: str | None = None,
    base: str | None = None,
    *,
    lock: Mapping[str, float] | None = None,
    gravity: Sequence[float] | None = None,
) -> Robot:
    """Load a robot: a built-in name (see ``symne robots``), a ``.toml``, ``.urdf`` or MJCF ``.xml`` file.

    Parameters
    ----------
    name_or_path : str or path-like
        ``"lwr3"``, ``"puma560"``, ... or a path to a robot file.  A
        :class:`~symne.model.Robot` is returned unchanged (with ``gravity``
        applied if given), so functions can accept either.
    tip, base : str, optional
        URDF and MJCF only: the link (body) the chain ends at, and the one taken
        as the fixed base.
    lock : dict, optional
        URDF and MJCF only: joint name to position (rad or m).  Joints off the
        chain are merged rigidly at these positions (0 for those not given);
        a joint on the chain given here becomes rigid too.
    gravity : 3 numbers, optional
        Gravity acceleration (m/s^2): in the world frame for URDF and MJCF
        (turned into the base link's frame), in the base frame for TOML robots.
        Default: the file's own (URDF: ``(0, 0, -9.81)``).

    Raises
    ------
    RobotModelError
        Unknown name (the message lists the built-in robots), missing file,
        unknown extension, or any mistake in the file (one line naming the
        file, the joint or link, the field and what was expected).
    """
    tree_options = {"tip": tip, "base": base, "lock": lock or None}
    given = [k for k, v in tree_options.items() if v is not None]
    if gravity is not None:
        gravity = _gravity(gravity)
    if isinstance(name_or_path, Robot):
        if given:
            raise RobotModelError(
                f"{' and '.join(given)}: apply when loading a URDF or MJCF file, not to a Robot"
            )
        return name_or_path if gravity is None else replace(name_or_path, gravity=gravity)
    if not isinstance(name_or_path, (str, os.PathLike)):
        raise RobotModelError(
            f"expected a built-in robot name or a path to a robot file, got {type(name_or_path).__name__}"
        )
    text = os.fspath(name_or_path)
    path = Path(text)
    suffix = path.suffix.lower()
    if not names_a_file(name_or_path):
        if given:
            raise RobotModelError(f"{text}: {_only_trees(given)} to URDF and MJCF files only")
        return _with_gravity(load_toml(_builtin.path(text)), gravity)
    if path.is_dir():
        raise RobotModelError(f"{text}: is a directory, expected a robot file ({_EXPECTED})")
    if not suffix:
        raise RobotModelError(
            f"{text}: expected a robot file ending in {_EXPECTED}, or a built-in robot name"
        )
    if suffix not in _EXTENSIONS:
        raise RobotModelError(f"{path}: unknown robot file extension {path.suffix!r}: expected {_EXPECTED}")
    if not path.exists():
        raise RobotModelError(f"{path}: no such file")
    if suffix == ".urdf":
        return load_urdf(path, gravity=gravity, **tree_options)
    if suffix == ".xml":
        from .mjcf_loader import load_mjcf

        return load_mjcf(path, gravity=gravity, **tree_options)
    if given:
        raise RobotModelError(f"{path}: {_only_trees(given)} to URDF and MJCF files only")
    return _with_gravity(load_toml(path), gravity)


def _only_trees(given) -> str:
    """``"tip applies"``, ``"tip and lock apply"``: the options that select part of a tree."""
    if len(given) == 1:
        return f"{given[0]} applies"
    return f"{', '.join(given[:-1])} and {given[-1]} apply"


def _gravity(value) -> tuple[float, float, float]:
    try:
        g = tuple(float(x) for x in value)
    except (TypeError, ValueError):
        g = ()
    if len(g) != 3 or not all(math.isfinite(x) for x in g):
        raise RobotModelError(f"gravity: expected 3 finite numbers (gx, gy, gz), got {value!r}")
    return g


def _with_gravity(robot: Robot, gravity) -> Robot:
    return robot if gravity is None else replace(robot, gravity=gravity)
