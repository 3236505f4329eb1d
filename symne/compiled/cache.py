"""The on-disk cache of compiled robots: one directory per robot, model and symne source.

An entry is a generated package (NumPy and C code, see :mod:`symne.codegen`) with a ``MANIFEST.json``
that records the key and a hash of every file.  Entries are written into a temporary directory and
renamed into place, so two processes that build at once never see half an entry (the second rename
loses and its copy is dropped), and an entry whose files no longer match their hashes is rebuilt.
The C extension built from an entry goes where the package's own ``build.py`` puts it, under the same
root, keyed by the interpreter, cffi and the compiler.

Nothing grows without bound: :func:`prune` removes entries unused for a month, the least recently used
beyond a size cap (and, asked to, every entry another symne made); ``symne.compile`` runs it after each
new entry, and ``symne cache list|prune|clear`` shows and clears the cache from the shell.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import shutil
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from .. import __version__

MANIFEST = "MANIFEST.json"
_SYMNE = Path(__file__).resolve().parent.parent
_TEMPLATES = _SYMNE / "templates"  # where symne.codegen.render reads them (a link to the top level)


class CacheError(Exception):
    """An entry that is missing, unreadable or does not match its manifest (the message says which)."""


def cache_root() -> Path:
    """``$SYMNE_CACHE_DIR``, else ``$XDG_CACHE_HOME/symne``, else ``~/.cache/symne``."""
    explicit = os.environ.get("SYMNE_CACHE_DIR")
    if explicit:
        return Path(explicit)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "symne"


def source_digest() -> str:
    """A hash of symne's Python sources and code templates: an edited symne never loads an old entry."""
    digest = hashlib.sha256()
    files = sorted(_SYMNE.rglob("*.py")) + sorted(_TEMPLATES.glob("*.j2"))
    for path in files:
        digest.update(str(path.relative_to(path.parents[1])).encode())
        digest.update(hashlib.sha256(path.read_bytes()).digest())
    return digest.hexdigest()[:16]


def entry_key(robot, variant, kernels="vector") -> dict:
    """What an entry depends on (its C extension adds the interpreter, cffi and compiler).

    ``kernels`` is how its batch kernels are built (``$SYMNE_BATCH_KERNELS``, see
    :mod:`symne.compiled.vector`): a portable build is an entry of its own.
    """
    return {
        "symne": __version__,
        "source": source_digest(),
        "robot": robot.name,
        "fingerprint": robot.fingerprint(),
        "variant": str(variant),
        "kernels": kernels,
    }


def entry_dir(key: dict) -> Path:
    text = json.dumps(key, sort_keys=True).encode()
    readable = re.sub(r"[^\w.]", "_", key["robot"], flags=re.ASCII)[:40]
    return cache_root() / "compiled" / f"{readable}-{hashlib.sha256(text).hexdigest()[:16]}"


def _hash(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def check_entry(directory: Path, key: dict) -> None:
    """Raise :class:`CacheError` unless ``directory`` holds a whole, unaltered entry for ``key``."""
    try:
        manifest = json.loads((directory / MANIFEST).read_text())
    except FileNotFoundError:
        raise CacheError(f"{directory}: no {MANIFEST}") from None
    except (OSError, ValueError) as e:
        raise CacheError(f"{directory / MANIFEST}: unreadable ({e})") from None
    if (
        not isinstance(manifest, dict)
        or manifest.get("key") != key
        or not isinstance(manifest.get("files"), dict)
    ):
        raise CacheError(f"{directory / MANIFEST}: not the manifest of this entry")
    for name, digest in manifest["files"].items():
        try:
            if _hash(directory / name) != digest:
                raise CacheError(f"{directory / name}: does not match its hash in {MANIFEST}")
        except OSError as e:
            raise CacheError(f"{directory / name}: unreadable ({e.strerror})") from None


def write_entry(directory: Path, key: dict, files: dict[str, str]) -> None:
    """Write ``files`` and their manifest as the entry ``directory``, atomically.

    If another process put a valid entry there first, that one is kept.
    """
    directory.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=".tmp-", dir=directory.parent))
    try:
        for name, text in files.items():
            (staging / name).write_text(text)
        manifest = {"key": key, "files": {name: _hash(staging / name) for name in sorted(files)}}
        (staging / MANIFEST).write_text(json.dumps(manifest, indent=1, sort_keys=True) + "\n")
        os.chmod(staging, 0o755)  # mkdtemp makes it private; the cache is the user's, like pip's
        try:
            os.rename(staging, directory)
        except OSError:
            check_entry(directory, key)  # lost the race: keep the winner's, if it is whole
            return
        staging = None
    finally:
        if staging is not None:
            shutil.rmtree(staging, ignore_errors=True)


def remove_entry(directory: Path) -> None:
    """Drop a damaged entry (renamed away first, so no process sees it half deleted)."""
    graveyard = Path(tempfile.mkdtemp(prefix=".old-", dir=directory.parent))
    try:
        os.rename(directory, graveyard / "entry")
    except OSError:
        pass
    shutil.rmtree(graveyard, ignore_errors=True)


# --- use and upkeep --------------------------------------------------------------------------------
#
# Each entry ``compiled/NAME`` has a sibling ``compiled/NAME.lock``: a process holds a shared lock on it
# (POSIX ``flock``) from checking the entry to having loaded its code, and stamps its time of change
# as the entry's last use; the file also lists the entry's built extensions (one per interpreter and
# compiler), which live in the cache root beside those of ``symne codegen`` packages.  Pruning takes
# the lock exclusively, without waiting, and leaves an entry alone when it cannot: another process is
# loading it.  An entry already loaded needs its files no more (Linux and macOS keep a removed shared
# library mapped), so a process running with it is unaffected, and the next ``symne.compile`` builds
# it again.

#: Automatic pruning, after each new entry is written: entries and extensions unused for this long go.
MAX_AGE_DAYS = 30.0
#: ... and the least recently used ones while the cache holds more than this.
MAX_BYTES = 1 << 30
#: Leftovers of an interrupted build or removal (``.tmp-*``, ``.old-*``, ``.build-*``) older than this go.
LEFTOVER_AGE_S = 24 * 3600.0
_LEFTOVERS = (".tmp-", ".old-", ".build-")
_EXTENSION = re.compile(r"_\w+_dynamics_[0-9a-f]{16}\..*")
#: The packages' shared fast-call extension (their build.fastcall()): in use by every entry, so only
#: ``clear`` removes it (it is rebuilt, in about a second, when next needed).
_FASTCALL = re.compile(r"_symne_fastcall_[0-9a-f]{16}\..*")
_DAY = 86400.0

try:
    import fcntl
except ImportError:  # Windows: no locks; pruning then only spares what was used within MAX_AGE_DAYS
    fcntl = None


def lock_path(directory: Path) -> Path:
    return directory.with_name(directory.name + ".lock")


class in_use:  # noqa: N801 (a context manager, used as a verb)
    """``with in_use(entry):`` holds the entry against pruning and stamps its last use on exit."""

    def __init__(self, directory: Path):
        self.path = lock_path(directory)
        self.fd = None
        self.wrote = False  # set by symne.compile when it wrote the entry (then it prunes the cache)

    def __enter__(self):
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            for _ in range(100):
                self.fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_APPEND, 0o644)
                if fcntl is None:
                    break
                fcntl.flock(self.fd, fcntl.LOCK_SH)
                if _is_current(self.fd, self.path):
                    break
                # A pruner removed the entry and unlinked this lock file while we waited for it:
                # a lock on that file guards nothing; take the one now at the path.
                self._close()
        except OSError:  # a read-only cache still loads; it just cannot be marked
            self._close()
        return self

    def note_extension(self, path: Path) -> None:
        """Record a built extension of the entry (once), so that pruning the entry removes it too."""
        if self.fd is None:
            return
        with contextlib.suppress(OSError):
            if path.name not in _recorded(self.path):
                os.write(self.fd, (path.name + "\n").encode())

    def __exit__(self, *exc):
        if self.fd is not None:
            with contextlib.suppress(OSError):
                os.utime(self.path)
        self._close()

    def _close(self):
        if self.fd is not None:
            os.close(self.fd)  # releases the lock
            self.fd = None


def _is_current(fd: int, path: Path) -> bool:
    """Whether the open file ``fd`` is still the file at ``path`` (not unlinked or replaced)."""
    try:
        mine, there = os.fstat(fd), os.stat(path)
    except OSError:
        return False
    return (mine.st_dev, mine.st_ino) == (there.st_dev, there.st_ino)


def _recorded(lock: Path) -> list[str]:
    try:
        names = lock.read_text().split()
    except OSError:
        return []
    return [n for n in dict.fromkeys(names) if _EXTENSION.fullmatch(n)]


@dataclass(frozen=True)
class Entry:
    """One compiled robot in the cache, as :func:`entries` sees it.

    ``current`` is True when this symne (version and sources) made it, so that ``symne.compile`` can
    load it; ``last_used`` is a time stamp (seconds since the epoch); ``size`` counts its extensions.
    """

    path: Path
    robot: str
    variant: str
    symne: str
    current: bool
    damaged: bool
    last_used: float
    size: int
    extensions: tuple[Path, ...]


def _size(path: Path) -> int:
    if path.is_file():
        return path.stat().st_size
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file())


def _entry(directory: Path, here: tuple[str, str]) -> Entry:
    key = None
    for part in ("c", "numpy"):
        try:
            key = json.loads((directory / part / MANIFEST).read_text())["key"]
            break
        except (OSError, ValueError, KeyError, TypeError):
            continue
    lock = lock_path(directory)
    extensions = tuple(p for p in (directory.parent.parent / n for n in _recorded(lock)) if p.exists())
    try:
        last_used = lock.stat().st_mtime
    except OSError:
        last_used = directory.stat().st_mtime
    damaged = not isinstance(key, dict)
    key = {} if damaged else key
    return Entry(
        path=directory,
        robot=str(key.get("robot", directory.name.rsplit("-", 1)[0])),
        variant=str(key.get("variant", "?")),
        symne=str(key.get("symne", "?")),
        current=not damaged and (key.get("symne"), key.get("source")) == here,
        damaged=damaged,
        last_used=last_used,
        size=_size(directory) + sum(_size(p) for p in extensions),
        extensions=extensions,
    )


def entries(root: Path | None = None) -> list[Entry]:
    """The compiled robots in the cache ``root`` (default :func:`cache_root`), least recently used first."""
    folder = (root or cache_root()) / "compiled"
    if not folder.is_dir():
        return []
    here = (__version__, source_digest())
    found = []
    for path in folder.iterdir():
        if path.is_dir() and not path.name.startswith("."):
            with contextlib.suppress(OSError):  # removed by another process meanwhile
                found.append(_entry(path, here))
    return sorted(found, key=lambda e: (e.last_used, e.path.name))


def _take(directory: Path):
    """An exclusive lock on the entry's lock file, or None if another process holds it."""
    try:
        fd = os.open(lock_path(directory), os.O_RDWR | os.O_CREAT, 0o644)
    except OSError:
        return None
    if fcntl is not None:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            return None
        if not _is_current(fd, lock_path(directory)):  # another pruner removed it meanwhile
            os.close(fd)
            return None
    return fd


def _drop(entry: Entry) -> bool:
    """Remove an entry, its extensions and its lock file, unless a process is using it."""
    fd = _take(entry.path)
    if fd is None:
        return False
    try:
        remove_entry(entry.path)
        for path in entry.extensions:
            with contextlib.suppress(OSError):
                path.unlink()
        with contextlib.suppress(OSError):
            lock_path(entry.path).unlink()
    finally:
        os.close(fd)
    return True


def _leftovers(root: Path, now: float, extension_age: float) -> list[Path]:
    """Staging and graveyard directories of interrupted builds (a day old: a build may be running), and
    built extensions no entry lists that are older than ``extension_age`` seconds."""
    listed = {p for e in entries(root) for p in e.extensions}
    folders = [root, root / "compiled"]
    if folders[1].is_dir():
        folders += [p for p in folders[1].iterdir() if p.is_dir() and not p.name.startswith(".")]
    found = []
    for folder in folders:
        if not folder.is_dir():
            continue
        for path in folder.iterdir():
            try:
                old = now - path.stat().st_mtime
            except OSError:
                continue
            if path.name.startswith(_LEFTOVERS) and old > LEFTOVER_AGE_S:
                found.append(path)
            elif folder == root / "compiled" and _orphan_lock(path) and old > LEFTOVER_AGE_S:
                found.append(path)  # the lock of an entry that was never written (a build that failed)
            elif folder == root and _EXTENSION.fullmatch(path.name) and path not in listed:
                if old > extension_age:  # a symne codegen package's, or an old symne's: rebuilt when needed
                    found.append(path)
            elif folder == root and _FASTCALL.fullmatch(path.name) and extension_age < 0:
                found.append(path)
    return found


def _orphan_lock(path: Path) -> bool:
    """Whether ``path`` is the lock file of an entry that does not exist."""
    if not path.name.endswith(".lock") or not path.is_file():
        return False
    return not path.with_name(path.name[: -len(".lock")]).exists()


def _remove_path(path: Path) -> bool:
    """Remove a leftover; False if it is an orphan lock file a process holds (it builds that entry)."""
    if _orphan_lock(path):
        fd = _take(path.with_name(path.name[: -len(".lock")]))
        if fd is None:
            return False
        with contextlib.suppress(OSError):
            path.unlink()
        os.close(fd)
        return True
    if path.is_dir():
        shutil.rmtree(path, ignore_errors=True)
    else:
        with contextlib.suppress(OSError):
            path.unlink()
    return True


def prune(
    *, max_age_days: float = MAX_AGE_DAYS, max_bytes: int = MAX_BYTES, stale: bool = False, root=None
) -> list[Path]:
    """Remove what the cache no longer needs; return the paths removed.

    Removed: entries (with their built extensions) unused for more than ``max_age_days``; with
    ``stale=True`` also every entry this symne cannot load (another version or other sources, or
    damaged); then the least recently used entries while the cache holds more than ``max_bytes``;
    and the leftovers of interrupted builds.  An entry another process is loading is left alone.
    ``symne.compile`` runs this with the defaults after each new entry it writes.

    Raises
    ------
    symne.ArgumentError
        A negative ``max_age_days`` or ``max_bytes``.
    """
    from ..errors import ArgumentError

    for name, value in (("max_age_days", max_age_days), ("max_bytes", max_bytes)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not value >= 0:
            raise ArgumentError(f"{name}: expected a number >= 0, got {value!r}")
    root = Path(root) if root is not None else cache_root()
    now = time.time()
    age = max_age_days * _DAY
    removed, kept = [], []
    for entry in entries(root):
        gone = now - entry.last_used > age or (stale and not entry.current)
        if gone and _drop(entry):
            removed.append(entry.path)
        else:
            kept.append(entry)
    total = sum(e.size for e in kept)
    for entry in kept:  # least recently used first
        if total <= max_bytes:
            break
        if _drop(entry):
            removed.append(entry.path)
            total -= entry.size
    removed += [path for path in _leftovers(root, now, age) if _remove_path(path)]
    return removed


def clear(root=None) -> tuple[list[Path], list[Path]]:
    """Remove every entry and built extension of the cache; return ``(removed, in_use)``.

    An entry another process is loading stays (listed in ``in_use``); one merely loaded by a running
    process goes (it needs its files no more).
    """
    root = Path(root) if root is not None else cache_root()
    removed, busy = [], []
    for entry in entries(root):
        (removed if _drop(entry) else busy).append(entry.path)
    removed += [path for path in _leftovers(root, time.time(), -1.0) if _remove_path(path)]
    return removed, busy
