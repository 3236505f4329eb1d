"""Robot loaders: built-in names, TOML robot files and URDF.

:func:`load_robot` is the one entry point (re-exported as ``symne.load_robot``).
"""

from __future__ import annotations

import os
from pathlib import Path

from .. import robots as _builtin
from ..model import Robot, RobotModelError
from .toml_loader import dump_robot, load_toml, loads_robot
from .urdf_loader import load_urdf

__all__ = ["load_robot", "load_toml", "loads_robot", "dump_robot", "load_urdf", "names_a_file"]

_EXTENSIONS = (".toml", ".urdf")


def names_a_file(name_or_path) -> bool:
    """True if :func:`load_robot` reads ``name_or_path`` as a file path, False for a built-in name."""
    if isinstance(name_or_path, os.PathLike):
        return True
    text = str(name_or_path)
    return bool(Path(text).suffix) or os.sep in text or "/" in text


def load_robot(name_or_path, tip: str | None = None, base: str | None = None) -> Robot:
    """Load a robot: a built-in name (see ``symne robots``), a ``.toml`` or a ``.urdf`` file.

    Parameters
    ----------
    name_or_path : str or path-like
        ``"lwr3"``, ``"puma560"``, ... or a path to a robot file.  A
        :class:`~symne.model.Robot` is returned unchanged, so functions can
        accept either.
    tip, base : str, optional
        For URDF files only: the link the chain ends at, and the link taken as
        the fixed base.

    Raises
    ------
    RobotModelError
        Unknown name (the message lists the built-in robots), missing file,
        unknown extension, or any mistake in the file (one line naming the
        file, the joint or link, the field and what was expected).
    """
    if isinstance(name_or_path, Robot):
        if tip is not None or base is not None:
            raise RobotModelError("tip and base apply when loading a URDF file, not to a Robot")
        return name_or_path
    if not isinstance(name_or_path, (str, os.PathLike)):
        raise RobotModelError(
            f"expected a built-in robot name or a path to a robot file, got {type(name_or_path).__name__}"
        )
    text = os.fspath(name_or_path)
    path = Path(text)
    suffix = path.suffix.lower()
    if not names_a_file(name_or_path):
        if tip is not None or base is not None:
            raise RobotModelError(f"{text}: tip and base apply to URDF files only")
        return load_toml(_builtin.path(text))
    if path.is_dir():
        raise RobotModelError(f"{text}: is a directory, expected a robot file ({' or '.join(_EXTENSIONS)})")
    if not suffix:
        raise RobotModelError(
            f"{text}: expected a robot file ending in {' or '.join(_EXTENSIONS)}, or a built-in robot name"
        )
    if suffix not in _EXTENSIONS:
        raise RobotModelError(
            f"{path}: unknown robot file extension {path.suffix!r}: expected {' or '.join(_EXTENSIONS)}"
        )
    if not path.exists():
        raise RobotModelError(f"{path}: no such file")
    if suffix == ".urdf":
        return load_urdf(path, tip=tip, base=base)
    if tip is not None or base is not None:
        raise RobotModelError(f"{path}: tip and base apply to URDF files only")
    return load_toml(path)
