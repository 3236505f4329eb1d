"""``symne cache list|prune|clear``: what ``symne.compile`` keeps on disk, and clearing it."""

from __future__ import annotations

import time

import click

_MB = 1 << 20


def _megabytes(size: int) -> str:
    return f"{size / _MB:.1f} MB"


def _ago(stamp: float) -> str:
    days = (time.time() - stamp) / 86400.0
    if days < 1.0 / 24:
        return "just now" if days < 1.0 / 1440 else f"{days * 1440:.0f} min ago"
    return f"{days * 24:.0f} h ago" if days < 1 else f"{days:.0f} d ago"


@click.group()
def cache():
    """The cache of compiled robots (symne.compile): list it, prune it, clear it.

    It lives in $SYMNE_CACHE_DIR, else $XDG_CACHE_HOME/symne, else ~/.cache/symne.
    """


@cache.command("list")
def list_entries():
    """Each compiled robot: symne version, whether this symne can load it, last use, size."""
    from ..compiled import cache as store

    root = store.cache_root()
    found = store.entries(root)
    total = sum(e.size for e in found)
    click.echo(f"{root}: {len(found)} compiled robot(s), {_megabytes(total)}")
    if not found:
        return
    from .robots import _table

    rows = [
        (
            e.robot,
            e.variant,
            e.symne,
            "damaged" if e.damaged else ("current" if e.current else "stale"),
            _ago(e.last_used),
            _megabytes(e.size),
            e.path.name,
        )
        for e in reversed(found)  # most recently used first
    ]
    headers = ("robot", "variant", "symne", "status", "last used", "size", "entry")
    for line in _table(headers, rows):
        click.echo(line)


@cache.command()
@click.option(
    "--stale", is_flag=True, help="Also remove every entry this symne cannot load (other version or sources)."
)
@click.option(
    "--older-than",
    "days",
    type=click.FloatRange(min=0),
    default=None,
    metavar="DAYS",
    help="Remove entries unused for more than DAYS days [30].",
)
@click.option(
    "--max-size",
    "megabytes",
    type=click.FloatRange(min=0),
    default=None,
    metavar="MB",
    help="Then remove the least recently used entries while the cache is larger [1024].",
)
def prune(stale, days, megabytes):
    """Remove what is no longer needed (symne.compile does this with the defaults after each build)."""
    from ..compiled import cache as store

    removed = store.prune(
        max_age_days=store.MAX_AGE_DAYS if days is None else days,
        max_bytes=store.MAX_BYTES if megabytes is None else int(megabytes * _MB),
        stale=stale,
    )
    click.echo(f"{store.cache_root()}: removed {len(removed)} item(s)")
    for path in removed:
        click.echo(f"  {path.name}")


@cache.command()
def clear():
    """Remove every compiled robot and built extension (they are rebuilt when next needed)."""
    from ..compiled import cache as store

    removed, busy = store.clear()
    click.echo(f"{store.cache_root()}: removed {len(removed)} item(s)")
    for path in busy:
        click.echo(f"  kept {path.name}: another process is loading it")
