"""The C compiler and its flags, by purpose: every C build symne does or writes takes its flags from here.

Three kinds of build, and why their flags differ:

* :data:`PACKAGE_BUILD`, the generated package's ``build.py`` (cffi, a Python
  extension).  Generation writes these flags into ``build.py``, which stays
  standalone; the same flags give the same bytes.  ``-O1``: a cold build is
  mostly gcc's time on long straight-line functions, and ``-O2`` ran no faster
  and compiled 40% longer (docs/codegen.md).  ``-g0``: debug information only
  slows the build of a cached, generated extension.  ``-ffp-contract=off``: no
  fused multiply-add, so the C rounds as the same expressions do in NumPy
  (and the C observer step gives the Python observer's residuals bit for bit).
* :data:`COMPILED_CACHE`, ``symne.compile``'s cached packages.  They are
  generated packages and build through their own ``build.py``, so today this is
  :data:`PACKAGE_BUILD`; a compiled-only loop with other needs sets its own here.
* :data:`TIMING_HARNESS`, the C-loop benchmarks (``symne bench``, the scripts
  in ``benchmarks/``).  ``-O2``: the setting a controller written in C would
  be built with, and the paper's comparison; without contraction, as the
  package's build, so the loop's results are checked against the same numbers.

:data:`STRICT_WARNINGS` is what the generated C must compile cleanly under.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from collections.abc import Sequence
from pathlib import Path

from .errors import BuildError

__all__ = [
    "CBuildError",
    "COMPILED_CACHE",
    "PACKAGE_BUILD",
    "STRICT_WARNINGS",
    "TIMING_HARNESS",
    "build_program",
    "compiler",
]

PACKAGE_BUILD = ("-std=c99", "-O1", "-g0", "-ffp-contract=off")
COMPILED_CACHE = PACKAGE_BUILD
TIMING_HARNESS = ("-std=c99", "-O2", "-ffp-contract=off")
STRICT_WARNINGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic")


class CBuildError(BuildError):
    """A C program did not compile, link or finish compiling in time; the message says which."""


def compiler() -> str | None:
    """The C compiler for symne's own programs (``$CC``, else ``cc``/``gcc``/``clang`` on the PATH), or None.

    A generated ``build.py`` finds its compiler on its own (``$CC``, else the
    one Python was built with, as cffi does): it must run without symne.
    """
    for name in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if name and shutil.which(name):
            return name
    return None


def build_program(
    sources: Sequence[Path],
    exe: Path,
    flags: Sequence[str] = TIMING_HARNESS,
    include_dirs: Sequence[Path] = (),
    timeout: float = 3600.0,
    what: str = "the C program",
) -> Path:
    """Compile each of ``sources`` to its own object file beside ``exe``, link them with libm; return ``exe``.

    One translation unit per source, so nothing in one is inlined into another
    (a timing loop cannot inline the function it times).

    Raises
    ------
    CBuildError
        No compiler, a compile or link error (its first error line), or ``timeout`` seconds passed.
    """
    cc = compiler()
    if cc is None:
        raise CBuildError("no C compiler found (set CC, or install gcc)")
    includes = [f"-I{d}" for d in include_dirs]
    objects = []
    for src in map(Path, sources):
        obj = Path(exe).parent / (src.stem + ".o")
        run_compiler([cc, *flags, *includes, "-c", str(src), "-o", str(obj)], timeout, what)
        objects.append(str(obj))
    run_compiler([cc, *objects, "-o", str(exe), "-lm"], timeout, what)
    return Path(exe)


def run_compiler(command: list[str], timeout: float, what: str) -> None:
    """Run one compiler or linker command; :class:`CBuildError` with its first error line if it fails."""
    try:
        proc = subprocess.run(command, capture_output=True, text=True, timeout=timeout, check=False)
    except subprocess.TimeoutExpired:
        raise CBuildError(f"compiling {what} took over {timeout:g} s") from None
    if proc.returncode != 0:
        first = next((line for line in proc.stderr.splitlines() if "error" in line), proc.stderr.strip())
        raise CBuildError(f"{what} did not compile: {first[:200]}")


def run_program(argv: list[str], timeout: float, what: str, error: type[Exception] = CBuildError) -> str:
    """Run a built timing program; its stdout, or ``error`` naming ``what`` if it fails or overruns."""
    try:
        proc = subprocess.run(argv, capture_output=True, text=True, timeout=timeout, check=False)
    except subprocess.TimeoutExpired:
        raise error(f"{what} did not finish within {timeout:g} s") from None
    if proc.returncode != 0:
        raise error(f"{what} exited with {proc.returncode}: {proc.stderr.strip()[:300]}")
    return proc.stdout
