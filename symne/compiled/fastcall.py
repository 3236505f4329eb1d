"""Single-state calls without cffi in between: a small CPython extension, built once per interpreter.

A compiled robot's methods are Python functions around cffi calls; for one state cffi's argument
conversion (``ffi.from_buffer`` per array) costs more than a small kernel.  ``fastcall.c``, the same
for every robot, makes a callable that checks its arguments are float64 arrays of shape ``(N,)`` and
calls the kernel's address directly, handing every other call to the Python function it wraps.  It
is built here with the C compiler, cached under the cache root keyed by everything the binary depends
on (the source, the interpreter's ABI, NumPy's version, the compiler), and loaded once per process.

Without a compiler, Python or NumPy headers, or with ``SYMNE_FASTCALL=0``, :func:`extension` returns
None and the Python functions are used as they are: the same numbers, only slower.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import shutil
import sys
import sysconfig
import tempfile
from functools import lru_cache
from pathlib import Path

from ..cbuild import CBuildError, compiler, run_compiler

SOURCE = Path(__file__).with_name("fastcall.c")
MODULE = "symne_fastcall"
FLAGS = ("-O2", "-g0", "-shared", "-fPIC", "-std=c99")
#: macOS links an extension without libpython, leaving its symbols to the interpreter that loads it.
LINK = ("-undefined", "dynamic_lookup") if sys.platform == "darwin" else ()


def enabled() -> bool:
    """False with ``SYMNE_FASTCALL=0`` (the Python path only)."""
    return os.environ.get("SYMNE_FASTCALL", "1").strip() != "0"


def _key(cc: str) -> str:
    import numpy

    parts = [
        hashlib.sha256(SOURCE.read_bytes()).hexdigest(),
        sysconfig.get_config_var("EXT_SUFFIX") or "",
        sysconfig.get_paths()["include"],
        numpy.__version__,
        shutil.which(cc) or cc,
        *FLAGS,
        *LINK,
    ]
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()[:16]


def _build(folder: Path, cc: str) -> Path:
    """Compile the extension into ``folder`` (atomically: a finished file or none); return its path."""
    import numpy

    target = folder / f"{MODULE}{sysconfig.get_config_var('EXT_SUFFIX') or '.so'}"
    if target.exists():
        return target
    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=folder) as temp:
        built = Path(temp) / target.name
        includes = [f"-I{sysconfig.get_paths()['include']}", f"-I{numpy.get_include()}"]
        command = [cc, *FLAGS, *includes, str(SOURCE), *LINK, "-o", str(built)]
        run_compiler(command, 120.0, "the fast-call extension")
        os.replace(built, target)  # two processes at once: the second rename replaces an equal file
    return target


@lru_cache(maxsize=1)
def extension():
    """The extension module (built if need be), or None if it cannot be had here."""
    from .cache import cache_root

    if not enabled():
        return None
    cc = compiler()
    if cc is None:
        return None
    try:
        path = _build(cache_root() / "fastcall" / _key(cc), cc)
        spec = importlib.util.spec_from_file_location(MODULE, path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    except (CBuildError, OSError, ImportError):
        return None
    return module


def wrap(address: int, arity: int, n: int, shape: tuple[int, ...], fallback):
    """``fallback`` with its single-state calls going straight to the kernel at ``address``.

    ``shape`` is the output's, ``(n,)``, ``(n, n)`` or ``(2, n)``; returns ``fallback`` itself when
    the extension is not available.
    """
    module = extension()
    if module is None:
        return fallback
    rows, cols = (0, 0) if len(shape) == 1 else shape
    call = module.make(address, arity, n, rows, cols, fallback)
    call.__name__ = call.__qualname__ = fallback.__name__
    call.__doc__ = fallback.__doc__
    return call
