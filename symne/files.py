"""Writing the files a user asks for: all or nothing, with the permissions a plain ``open()`` gives.

Every output (a JSON report, a certificate, a plot) is written to a temporary
file beside its target and renamed into place, so an interrupted run never
leaves half a file.  ``tempfile.mkstemp`` makes that file private (mode
0600); it is given the mode the user's umask asks for before the rename, so
the result is as readable as any other file the user creates.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

__all__ = ["public_mode", "public_dir_mode", "atomic_path", "write_text_atomic"]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def public_mode() -> int:
    """The mode a plain ``open()`` would give a new file under the current umask."""
    return 0o666 & ~_umask()


def public_dir_mode() -> int:
    """The mode ``mkdir`` would give a new folder under the current umask."""
    return 0o777 & ~_umask()


@contextlib.contextmanager
def atomic_path(path, suffix: str = ".tmp") -> Iterator[str]:
    """A temporary file name beside ``path``, renamed to ``path`` when the block succeeds.

    The file exists (empty) when the block starts; on success it gets
    :func:`public_mode` and replaces ``path``; on any error it is removed and
    ``path`` is left as it was.
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=path.parent)
    os.close(fd)
    try:
        yield tmp
        os.chmod(tmp, public_mode())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text_atomic(path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically, with the user's file mode."""
    path = Path(path)
    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    return path
