"""A memory bound for long computations: stop with a clear message instead of growing without limit.

:class:`MemoryGuard` polls the resident memory of this process and its
children (``/proc``, so Linux; elsewhere it does nothing) from a daemon thread.
Past the bound it interrupts the main thread, which raises
:class:`MemoryLimitError`; a main thread stuck in one long C call (a big
polynomial product) is given a few seconds, then the process prints the same
message and exits with code 3.  The bound is ``SYMNE_MAX_MEMORY`` (GiB, default
2; ``0`` turns the guard off).
"""

from __future__ import annotations

import _thread
import os
import sys
import threading
from pathlib import Path

from .errors import SymneError

__all__ = ["MemoryGuard", "MemoryLimitError", "memory_limit", "resident_bytes"]

DEFAULT_GIB = 2.0
_PAGE = os.sysconf("SC_PAGE_SIZE") if hasattr(os, "sysconf") else 4096
_GRACE_S = 5.0


class MemoryLimitError(SymneError, RuntimeError):
    """The computation passed the memory bound and was stopped.

    A :class:`symne.SymneError` (the user chose the bound, or the problem size),
    and still a ``RuntimeError`` for callers that caught it as one.  The
    ``symne`` command maps it to its own exit code, 3, not the 2 of other
    user errors.
    """


def memory_limit() -> int | None:
    """The bound in bytes from ``SYMNE_MAX_MEMORY`` (GiB), None when off."""
    text = os.environ.get("SYMNE_MAX_MEMORY", "").strip()
    try:
        gib = float(text) if text else DEFAULT_GIB
    except ValueError:
        gib = DEFAULT_GIB
    return None if gib <= 0 else int(gib * 2**30)


def _rss(pid: int) -> int:
    try:
        return int(Path(f"/proc/{pid}/statm").read_text().split()[1]) * _PAGE
    except (OSError, ValueError, IndexError):
        return 0


def _children(pid: int) -> list[int]:
    out = []
    try:
        for task in Path(f"/proc/{pid}/task").iterdir():
            out += [int(c) for c in (task / "children").read_text().split()]
    except (OSError, ValueError):
        pass
    return out


def resident_bytes(pid: int | None = None) -> int:
    """Resident memory of a process and all its descendants (0 where /proc is missing)."""
    total, stack = 0, [os.getpid() if pid is None else pid]
    while stack:
        p = stack.pop()
        total += _rss(p)
        stack += _children(p)
    return total


class MemoryGuard:
    """``with MemoryGuard(what):`` stops the block past :func:`memory_limit` with one clear line.

    Parameters
    ----------
    what : str
        The work being guarded, for the message (``"symne verify"``).
    limit : int, optional
        Bytes; default from :func:`memory_limit`.
    interval : float
        Seconds between polls.
    """

    def __init__(self, what: str, limit: int | None = -1, interval: float = 0.1):
        self.what = what
        self.limit = memory_limit() if limit == -1 else limit
        self.interval = interval
        self.tripped = False
        self.peak = 0
        self._stop = threading.Event()
        self._thread = None

    @property
    def message(self) -> str:
        gib = self.limit / 2**30
        return (
            f"{self.what}: stopped at {self.peak / 2**30:.2f} GiB, past the memory bound of {gib:g} GiB "
            "(set SYMNE_MAX_MEMORY=GiB to change it, 0 for none)"
        )

    def __enter__(self):
        if self.limit is not None and Path("/proc/self/statm").exists():
            self._thread = threading.Thread(target=self._watch, daemon=True)
            self._thread.start()
        return self

    def _watch(self):
        while not self._stop.wait(self.interval):
            self.peak = max(self.peak, resident_bytes())
            if self.peak > self.limit:
                self.tripped = True
                _thread.interrupt_main()
                if not self._stop.wait(_GRACE_S):  # stuck in C: end the process
                    sys.stderr.write(f"Error: {self.message}\n")
                    sys.stderr.flush()
                    os._exit(3)
                return

    def __exit__(self, kind, value, traceback):
        self._stop.set()
        # The interrupt may arrive wrapped (click turns KeyboardInterrupt into Abort).
        if self.tripped and kind is not None:
            raise MemoryLimitError(self.message) from None
        return False
