"""The upkeep of symne.compile's disk cache: pruning (age, staleness, size cap), clearing, the CLI.

Most tests lay out entries by hand in a temporary cache (what prune reads is the layout: an entry
directory with its manifest, its ``.lock`` file stamping the last use and listing its extensions);
one compiles a small robot for real and checks the whole round trip, and one holds an entry from a
second process to check that pruning leaves an entry being loaded alone.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import time
import warnings
from pathlib import Path

import pytest

import symne
from symne.cli import main as cli_main
from symne.compiled import cache as store
from symne.errors import ArgumentError

DAY = 86400.0


def _key(robot="arm", current=True):
    return {
        "symne": symne.__version__,
        "source": store.source_digest() if current else "0" * 16,
        "robot": robot,
        "fingerprint": "f" * 16,
        "variant": "0001",
        "targets": ["c"],
    }


def _fake_entry(root: Path, name: str, *, age_days=0.0, current=True, size=1000, extension=True) -> Path:
    """An entry as symne.compile leaves it, used ``age_days`` ago, with one built extension."""
    entry = root / "compiled" / name
    (entry / "c").mkdir(parents=True)
    (entry / "c" / "code.c").write_bytes(b"x" * size)
    manifest = {"key": _key(name.rsplit("-", 1)[0], current), "files": {}}
    (entry / "c" / store.MANIFEST).write_text(json.dumps(manifest))
    lock = store.lock_path(entry)
    text = ""
    if extension:
        so = root / f"_{name.split('-')[0]}_dynamics_{name.rsplit('-', 1)[1]}.cpython-311-x86_64-linux-gnu.so"
        so.write_bytes(b"y" * size)
        text = so.name + "\n"
    lock.write_text(text)
    stamp = time.time() - age_days * DAY
    os.utime(lock, (stamp, stamp))
    return entry


def _names(paths):
    return sorted(Path(p).name for p in paths)


def test_prune_removes_entries_unused_for_long_with_their_extensions(tmp_path):
    old = _fake_entry(tmp_path, "old-0123456789abcdef", age_days=40)
    new = _fake_entry(tmp_path, "new-fedcba9876543210", age_days=1)
    listing = store.entries(tmp_path)
    assert [e.path for e in listing] == [old, new]  # least recently used first
    assert listing[0].size == 2000 + len(json.dumps({"key": _key("old"), "files": {}}))
    removed = store.prune(root=tmp_path)
    assert removed == [old]
    assert not old.exists() and not store.lock_path(old).exists()
    assert not list(tmp_path.glob("_old_dynamics_*"))
    assert new.exists() and len(list(tmp_path.glob("_new_dynamics_*"))) == 1


def test_prune_stale_removes_what_another_symne_made(tmp_path):
    other = _fake_entry(tmp_path, "other-0123456789abcdef", current=False)
    mine = _fake_entry(tmp_path, "mine-fedcba9876543210")
    damaged = _fake_entry(tmp_path, "bad-0000000000000000")
    (damaged / "c" / store.MANIFEST).write_text("{not json")
    status = {e.path.name: (e.current, e.damaged) for e in store.entries(tmp_path)}
    assert status == {other.name: (False, False), mine.name: (True, False), damaged.name: (False, True)}
    assert store.prune(root=tmp_path) == []  # recent: kept unless asked
    assert _names(store.prune(root=tmp_path, stale=True)) == sorted([other.name, damaged.name])
    assert [e.path for e in store.entries(tmp_path)] == [mine]


def test_prune_keeps_the_cache_under_its_size_cap_least_recently_used_first(tmp_path):
    entries = [_fake_entry(tmp_path, f"r{k}-{k:016x}", age_days=3 - k, size=100_000) for k in range(3)]
    removed = store.prune(root=tmp_path, max_bytes=300_000)  # each entry is a little over 200 kB
    assert removed == entries[:2]
    assert [e.path for e in store.entries(tmp_path)] == [entries[2]]


def test_prune_leaves_alone_an_entry_another_process_is_loading(tmp_path):
    busy = _fake_entry(tmp_path, "busy-0123456789abcdef", age_days=40)
    idle = _fake_entry(tmp_path, "idle-fedcba9876543210", age_days=40)
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys; from pathlib import Path; from symne.compiled import cache\n"
            "with cache.in_use(Path(sys.argv[1])):\n    print('held', flush=True); sys.stdin.readline()",
            str(busy),
        ],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "held"
        assert store.prune(root=tmp_path, max_bytes=0) == [idle]
        removed, in_use = store.clear(root=tmp_path)
        assert in_use == [busy] and busy not in removed
    finally:
        holder.communicate("\n", timeout=60)
    assert busy.exists()
    # Released: its use stamped just now, so age does not take it; clear does.
    assert store.prune(root=tmp_path) == []
    removed, in_use = store.clear(root=tmp_path)
    assert busy in removed and in_use == [] and store.entries(tmp_path) == []
    assert not list(tmp_path.glob("*.so"))


def test_prune_removes_leftovers_of_interrupted_builds_and_old_orphan_extensions(tmp_path):
    (tmp_path / "compiled" / "arm-0123456789abcdef" / ".tmp-abc").mkdir(parents=True)
    (tmp_path / ".build-xyz").mkdir()
    fresh = tmp_path / "compiled" / ".tmp-running"
    fresh.mkdir()
    orphan = tmp_path / "_arm_dynamics_0123456789abcdef.cpython-311-x86_64-linux-gnu.so"
    orphan.write_bytes(b"so")
    recent_orphan = tmp_path / "_arm_dynamics_fedcba9876543210.cpython-311-x86_64-linux-gnu.so"
    recent_orphan.write_bytes(b"so")
    stamp = time.time() - 40 * DAY
    for path in (
        tmp_path / "compiled" / "arm-0123456789abcdef" / ".tmp-abc",
        tmp_path / ".build-xyz",
        orphan,
    ):
        os.utime(path, (stamp, stamp))
    removed = _names(store.prune(root=tmp_path))
    assert removed == sorted([".tmp-abc", ".build-xyz", orphan.name])
    assert fresh.exists() and recent_orphan.exists()  # a build may be running; a codegen package's


def test_prune_refuses_negative_limits_in_one_line(tmp_path):
    with pytest.raises(ArgumentError, match=r"^max_age_days: expected a number >= 0, got -1$"):
        store.prune(root=tmp_path, max_age_days=-1)
    with pytest.raises(ArgumentError, match=r"^max_bytes: expected a number >= 0, got 'big'$"):
        store.prune(root=tmp_path, max_bytes="big")


def test_the_cli_lists_prunes_and_clears(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("SYMNE_CACHE_DIR", str(tmp_path))
    _fake_entry(tmp_path, "other-0123456789abcdef", current=False, age_days=2)
    _fake_entry(tmp_path, "mine-fedcba9876543210")
    assert cli_main(["cache", "list"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith(f"{tmp_path}: 2 compiled robot(s), ")
    assert out[1].split() == ["robot", "variant", "symne", "status", "last", "used", "size", "entry"]
    assert out[2].split()[:4] == ["mine", "0001", symne.__version__, "current"]  # most recent first
    assert out[3].split()[:5] == ["other", "0001", symne.__version__, "stale", "2"]
    assert cli_main(["cache", "prune", "--stale"]) == 0
    assert capsys.readouterr().out.splitlines() == [
        f"{tmp_path}: removed 1 item(s)",
        "  other-0123456789abcdef",
    ]
    assert cli_main(["cache", "prune", "--older-than", "-1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("Error: Invalid value for '--older-than'") and "\n" not in err
    assert cli_main(["cache", "clear"]) == 0
    assert capsys.readouterr().out.strip() == f"{tmp_path}: removed 1 item(s)"
    assert store.entries(tmp_path) == [] and not list(tmp_path.glob("*.so"))


def test_a_compile_records_its_extension_prunes_the_old_and_rebuilds_after_a_clear(tmp_path):
    """A real round trip on a 2-joint arm: the first build prunes a month-old entry of the cache."""
    old = _fake_entry(tmp_path, "old-0123456789abcdef", age_days=40)
    script = textwrap.dedent(
        """
        import json, warnings
        from symne.bench.chains import random_dh_robot
        import symne
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            d = symne.compile(random_dh_robot(2), fallback=False)
        print(json.dumps({"backend": d.backend, "warnings": [str(x.message) for x in w]}))
        """
    )
    env = {**os.environ, "SYMNE_CACHE_DIR": str(tmp_path)}
    env.pop("SYMNE_BUILD_DIR", None)

    def run():
        result = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True)
        assert result.returncode == 0, result.stderr
        return json.loads(result.stdout)

    assert run() == {"backend": "c", "warnings": []}
    assert not old.exists()
    (entry,) = store.entries(tmp_path)
    assert entry.current and len(entry.extensions) == 1 and entry.extensions[0].exists()
    assert time.time() - entry.last_used < 600
    (fast,) = tmp_path.glob("_symne_fastcall_*")  # the packages' shared fast-call build
    store.prune(root=tmp_path)
    assert fast.exists()  # in use by every entry: pruning leaves it
    removed, in_use = store.clear(root=tmp_path)
    assert in_use == [] and not entry.extensions[0].exists() and not fast.exists()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert run() == {"backend": "c", "warnings": []}  # a cache miss, built again


def test_in_use_takes_the_lock_file_now_at_the_path_if_a_pruner_replaced_it(tmp_path, monkeypatch):
    """A pruner that removes an entry unlinks its lock file: a process that opened that file before and
    was waiting for it must not then hold a lock nobody else sees, and lock the new file instead."""
    entry = _fake_entry(tmp_path, "arm-0123456789abcdef")
    lock = store.lock_path(entry)
    real = store.fcntl.flock
    calls = []

    def flock(fd, operation):
        calls.append(operation)
        if len(calls) == 1:  # what a pruner does while we wait: remove the lock file; a compile remakes it
            lock.unlink()
            lock.write_text("")
        return real(fd, operation)

    monkeypatch.setattr(store.fcntl, "flock", flock)
    with store.in_use(entry) as use:
        assert use.fd is not None and len(calls) == 2
        assert os.fstat(use.fd).st_ino == os.stat(lock).st_ino
        monkeypatch.setattr(store.fcntl, "flock", real)
        assert store._take(entry) is None  # held: a pruner cannot take it
    fd = store._take(entry)
    assert fd is not None
    os.close(fd)


def test_prune_removes_a_day_old_lock_file_of_an_entry_never_written(tmp_path):
    (tmp_path / "compiled").mkdir()
    orphan = tmp_path / "compiled" / "arm-0123456789abcdef.lock"
    fresh = tmp_path / "compiled" / "arm-fedcba9876543210.lock"
    orphan.write_text("")
    fresh.write_text("")
    stamp = time.time() - 2 * DAY
    os.utime(orphan, (stamp, stamp))
    assert store.prune(root=tmp_path) == [orphan]
    assert fresh.exists()


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["cache", "prune", "--max-size", "big"], "Error: Invalid value for '--max-size'"),
        (["cache", "prune", "--older-than", "soon"], "Error: Invalid value for '--older-than'"),
        (["cache", "prune", "--older-than"], "Error: Option '--older-than' requires an argument"),
        (["cache", "list", "extra"], "Error: Got unexpected extra argument (extra)"),
        (["cache", "clear", "--all"], "Error: No such option '--all'"),
        (["cache", "empty"], "Error: No such command 'empty'"),
    ],
)
def test_the_cli_refuses_bad_input_in_one_line_with_exit_2(tmp_path, monkeypatch, capsys, argv, message):
    monkeypatch.setenv("SYMNE_CACHE_DIR", str(tmp_path))
    entry = _fake_entry(tmp_path, "mine-fedcba9876543210", age_days=40)
    assert cli_main(argv) == 2
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert err.startswith(message) and "\n" not in err and "Traceback" not in err
    assert captured.out == "" and entry.exists()  # nothing done


def test_the_cli_cache_group_alone_shows_its_commands(capsys):
    assert cli_main(["cache"]) == 2
    out = capsys.readouterr().out
    assert out.startswith("Usage: symne cache") and all(c in out for c in ("list", "prune", "clear"))


def test_the_cli_on_a_cache_directory_that_is_a_file_lists_nothing(tmp_path, monkeypatch, capsys):
    path = tmp_path / "not-a-directory"
    path.write_text("")
    monkeypatch.setenv("SYMNE_CACHE_DIR", str(path))
    for command in ("list", "prune", "clear"):
        assert cli_main(["cache", command]) == 0
    assert path.read_text() == ""
