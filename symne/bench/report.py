"""The benchmark's text table, in the spirit of the paper's Fig. 3, and its JSON file.

One block per robot and group: function, calls timed, total time, time per
call (median), ratio to the fastest case of the group, and the check error.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

from .cases import GROUPS, CaseResult
from .runner import BenchResult, RobotResult

__all__ = [
    "PAPER",
    "format_seconds",
    "format_table",
    "paper_comparison",
    "read_json",
    "scaling_table",
    "write_json",
]

#: The paper's Sect. V measurement (MATLAB profiler, Intel Core Duo 1.83 GHz, LWR-III, N = 7).
PAPER = {
    "closed_form_seconds": 2.201,
    "ne_star_seconds": 0.105,
    "ne_star_calls": 7,
    "machine": "Intel Core Duo 1.83 GHz, 1 GB RAM, Mac OS X, MATLAB Symbolic Math Toolbox",
}


def format_seconds(t: float | None) -> str:
    """``1.23 us``-style, three significant digits."""
    if t is None:
        return "-"
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("us", 1e-6), ("ns", 1e-9)):
        if t >= scale or unit == "ns":
            return f"{t / scale:.3g} {unit}"
    raise AssertionError("unreachable")


def _fastest(cases: list[CaseResult]) -> float | None:
    times = [c.timing.per_call for c in cases if c.status == "ok" and c.timing is not None]
    return min(times) if times else None


def _robot_block(r: RobotResult) -> list[str]:
    caps = ", ".join(f"{k} {v}" for k, v in r.limits.items())
    lines = [f"== {r.robot} (N = {r.dof}, fingerprint {r.fingerprint}; {caps}) =="]
    for key, title in GROUPS.items():
        cases = [c for c in r.cases if c.group == key]
        if not cases:
            continue
        fastest = _fastest(cases)
        shown = [c for c in cases if c.status == "ok" and c.timing is not None]
        shown.sort(key=lambda c: c.timing.per_call)
        shown += [c for c in cases if c.status == "failed"]
        w_route = max([len(c.route) for c in shown] + [5])
        w_backend = max([len(c.backend) for c in shown] + [7])
        lines.append("")
        lines.append(title)
        if shown:
            lines.append(
                f"  {'route':<{w_route}}  {'backend':<{w_backend}}  {'calls':>8}  {'total':>8}  "
                f"{'per call':>9}  {'best':>9}  {'ratio':>8}  {'check':>6}  function"
            )
        for c in shown:
            head = f"  {c.route:<{w_route}}  {c.backend:<{w_backend}}"
            if c.status != "ok":
                lines.append(f"{head}  {c.status}: {c.note}  ({c.function})")
                continue
            t = c.timing
            ratio = t.per_call / fastest
            error = "-" if c.error is None else f"{c.error:.0e}"
            lines.append(
                f"{head}  {t.calls:>8}  {format_seconds(t.total):>8}  {format_seconds(t.per_call):>9}  "
                f"{format_seconds(t.best):>9}  {ratio:>7.1f}x  {error:>6}  {c.function}"
            )
        # Skipped cases, one line per reason, so a missing library or a size cap reads once.
        reasons: dict[str, list[str]] = {}
        for c in cases:
            if c.status == "skipped":
                reasons.setdefault(c.note, []).append(c.route)
        for note, routes in reasons.items():
            lines.append(f"  skipped, {len(routes)} cases ({'; '.join(dict.fromkeys(routes))}): {note}")
    if r.codegen:
        lines.append("")
        lines.append("code generation (one run each) and operation counts")
        for rec in r.codegen:
            lines.append("  " + rec.get("summary", json.dumps(rec)))
    for note in r.notes:
        lines.append(f"note: {note}")
    return lines


def paper_comparison(result: BenchResult) -> list[str]:
    """The paper's 20x beside the matching ratios of this run (robots with both cases)."""
    paper_ratio = PAPER["closed_form_seconds"] / PAPER["ne_star_seconds"]
    lines = [
        f"paper (Sect. V, {PAPER['machine']}): closed-form C {PAPER['closed_form_seconds']} s, "
        f"{PAPER['ne_star_calls']} NE* calls {PAPER['ne_star_seconds']} s: {paper_ratio:.1f}x"
    ]
    for r in result.robots:
        by_key = {
            (c.backend, c.route): c.timing.per_call
            for c in r.cases
            if c.group == "coriolis_matrix" and c.status == "ok" and c.timing
        }
        pairs = [
            (
                "interpreted, as in the paper",
                ("generated NumPy", "closed form, no CSE"),
                ("symne numeric", "NE* recursion, N sweeps"),
            ),
            (
                "generated NumPy, both routes",
                ("generated NumPy", "closed form, no CSE"),
                ("generated NumPy", "NE*, N sweeps unrolled"),
            ),
            (
                "generated C from Python, no CSE",
                ("generated C from Python", "closed form, no CSE"),
                ("generated C from Python", "NE*, N sweeps unrolled"),
            ),
            (
                "generated C, C loop, no CSE",
                ("generated C, C loop", "closed form, no CSE"),
                ("generated C, C loop", "NE*, N sweeps unrolled"),
            ),
            (
                "generated C, C loop, CSE",
                ("generated C, C loop", "closed form, CSE"),
                ("generated C, C loop", "NE*, N sweeps unrolled"),
            ),
        ]
        for label, closed, recursive in pairs:
            if closed in by_key and recursive in by_key:
                a, b = by_key[closed], by_key[recursive]
                lines.append(
                    f"{r.robot} (N = {r.dof}), {label}: closed form {format_seconds(a)}, "
                    f"NE* {format_seconds(b)}: {a / b:.1f}x"
                )
    return lines


def _ops(record: dict | None, routine: str, which: str) -> int | None:
    if record is None:
        return None
    counts = record.get("operation_counts", {}).get(routine)
    return None if counts is None else counts[which]


def scaling_table(result: BenchResult) -> list[str]:
    """Code-generation cost and operation counts against N: why the closed form loses as N grows.

    ``C`` is the Christoffel closed form: expanded (the raw package), as a
    tree written out in full (no subexpression shared) and after CSE; then
    the same ``C`` by NE* with every weight 1/2 and ``C*`` (variant 0001),
    both the unrolled N sweeps after CSE; then the CPU seconds to derive and
    print the raw and CSE packages.
    """
    rows = []
    for r in result.robots:
        by_kind = {rec["package"]: rec for rec in r.codegen}
        raw, cse, rec = by_kind.get("raw"), by_kind.get("cse"), by_kind.get("rec")
        rows.append(
            (
                f"{r.robot} ({r.dof})",
                _ops(raw, "coriolis_matrix_christoffel", "after_cse"),
                _ops(cse, "coriolis_matrix_christoffel", "before_cse"),
                _ops(cse, "coriolis_matrix_christoffel", "after_cse"),
                _ops(rec, "coriolis_matrix_christoffel", "after_cse"),
                _ops(cse, "coriolis_matrix_ne", "after_cse"),
                _ops(cse, "coriolis_transpose_qd", "after_cse"),
                None if raw is None else raw["generate_cpu_seconds"],
                None if cse is None else cse["generate_cpu_seconds"],
                cse is not None and "coriolis_matrix_christoffel" not in cse["routines"],
            )
        )
    rows = [row for row in rows if any(v is not None for v in row[1:-1])]
    if not rows:
        return []
    head = (
        "robot (N)",
        "C expanded",
        "C as a tree",
        "C after CSE",
        "C by NE*",
        "C* after CSE",
        "C^T qd O(N)",
        "raw gen CPU",
        "CSE gen CPU",
    )
    width = max(len(head[0]), *(len(row[0]) for row in rows))

    def cell(v):
        if v is None:
            return "-"
        return f"{v:.1f} s" if isinstance(v, float) else f"{v:,}"

    lines = [
        "operations per generated function (C: Christoffel, closed form or NE* with every weight 1/2; "
        "C*: NE* 0001), code-generation CPU time",
        "  " + f"{head[0]:<{width}}" + "".join(f"  {h:>13}" for h in head[1:]),
    ]
    for *row, ne_only in rows:
        mark = " (NE* only)" if ne_only else ""
        lines.append("  " + f"{row[0]:<{width}}" + "".join(f"  {cell(v):>13}" for v in row[1:]) + mark)
    return lines


def format_table(result: BenchResult) -> str:
    """The whole run as text: machine, one block per robot, the paper comparison."""
    m = result.machine
    versions = ", ".join(f"{k} {v}" for k, v in m["versions"].items())
    lines = [
        f"symne bench on {m['cpu']} ({m['cores']} cores, {m['machine']}, {m['system']}); {versions}",
        f"each time: median of {result.options['repeat']} repetitions of at least "
        f"{result.options['min_time']:g} s after a warm-up (best: the fastest repetition); "
        "ratio: of medians, to the fastest of its group; check: relative error against symne's numeric API",
        "",
    ]
    for r in result.robots:
        lines += _robot_block(r)
        lines.append("")
    scaling = scaling_table(result)
    if scaling:
        lines += scaling + [""]
    lines += paper_comparison(result)
    return "\n".join(lines) + "\n"


def public_mode() -> int:
    """The mode a plain ``open()`` would give a new file (mkstemp's files are private)."""
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def write_json(result: BenchResult, path) -> Path:
    """Write the run as JSON, atomically (a temporary file renamed into place)."""
    path = Path(path)
    text = json.dumps(result.to_dict(), indent=2, allow_nan=False)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text + "\n")
        os.chmod(tmp, public_mode())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def read_json(path) -> BenchResult:
    """A run written by :func:`write_json`, back as a :class:`BenchResult` (to re-render or re-plot it)."""
    from .cases import CaseResult
    from .timing import Timing

    data = json.loads(Path(path).read_text(encoding="utf-8"))
    if data.get("schema") != "symne-bench/1":
        raise ValueError(f"{path}: expected a symne bench JSON file (schema symne-bench/1)")
    robots = []
    for r in data["robots"]:
        cases = [
            CaseResult(
                c["group"],
                c["function"],
                c["route"],
                c["backend"],
                c["status"],
                c["note"],
                None if c["timing"] is None else Timing(**c["timing"]),
                c["error"],
                c.get("extra", {}),
            )
            for c in r["cases"]
        ]
        robots.append(
            RobotResult(r["robot"], r["dof"], r["fingerprint"], cases, r["codegen"], r["notes"], r["limits"])
        )
    return BenchResult(data["machine"], data["options"], robots)
