"""The on-disk cache of compiled robots: one directory per robot, model and symne source.

An entry is a generated package (NumPy and C code, see :mod:`symne.codegen`) with a ``MANIFEST.json``
that records the key and a hash of every file.  Entries are written into a temporary directory and
renamed into place, so two processes that build at once never see half an entry (the second rename
loses and its copy is dropped), and an entry whose files no longer match their hashes is rebuilt.
The C extension built from an entry goes where the package's own ``build.py`` puts it, under the same
root, keyed by the interpreter, cffi and the compiler.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import tempfile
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


def entry_key(robot, variant) -> dict:
    """What an entry depends on (its C extension adds the interpreter, cffi and compiler)."""
    return {
        "symne": __version__,
        "source": source_digest(),
        "robot": robot.name,
        "fingerprint": robot.fingerprint(),
        "variant": str(variant),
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
