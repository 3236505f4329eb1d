"""The benchmark's text table, in the spirit of the paper's Fig. 3, and its JSON file.

One block per robot and group: route, backend, calls timed, time per call
(median and best), ratio to the fastest case of the group, and the check
error; the library calls timed are named under each group, the generated
functions in the code-generation lines.  Every line fits :data:`WIDTH`
columns; the JSON file has everything (function names, total times).
"""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

from ..files import write_text_atomic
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


#: Columns of the text table: every line fits a 120-column terminal.
WIDTH = 120


def _wrap(text: str, indent: str = "", more: str = "    ") -> list[str]:
    """``text`` as lines of at most :data:`WIDTH` columns, continuation lines indented by ``more``."""
    return textwrap.wrap(
        text,
        WIDTH,
        initial_indent=indent,
        subsequent_indent=indent + more,
        break_long_words=False,
        break_on_hyphens=False,
    ) or [indent]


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


_GENERATED = ("generated",)


def _case_table(cases: list[CaseResult]) -> list[str]:
    """The timed and failed cases of one group, fastest first, in at most :data:`WIDTH` columns."""
    fastest = _fastest(cases)
    shown = [c for c in cases if c.status == "ok" and c.timing is not None]
    shown.sort(key=lambda c: c.timing.per_call)
    shown += [c for c in cases if c.status == "failed"]
    if not shown:
        return []
    w_backend = max([len(c.backend) for c in shown] + [7])
    numbers = f"  {'calls':>8}  {'per call':>8}  {'best':>8}  {'ratio':>8}  {'check':>5}"
    # The route column takes what is left; a longer route wraps within it.
    room = WIDTH - 2 - 2 - w_backend - len(numbers)
    w_route = min(max([len(c.route) for c in shown] + [5]), room)
    lines = [f"  {'route':<{w_route}}  {'backend':<{w_backend}}{numbers}"]
    for c in shown:
        route = textwrap.wrap(c.route, w_route, break_long_words=False) or [""]
        head = f"  {route[0]:<{w_route}}  {c.backend:<{w_backend}}"
        if c.status != "ok":
            lines += _wrap(f"{head}  {c.status}: {c.note} ({c.function})", more=" " * (4 + w_route))
        else:
            t = c.timing
            error = "-" if c.error is None else f"{c.error:.0e}"
            lines.append(
                f"{head}  {t.calls:>8}  {format_seconds(t.per_call):>8}  {format_seconds(t.best):>8}  "
                f"{t.per_call / fastest:>7.1f}x  {error:>5}"
            )
        lines += [f"  {part}" for part in route[1:]]
    calls = dict.fromkeys(c.function for c in shown if not c.backend.startswith(_GENERATED))
    if calls:
        lines += _wrap("calls timed: " + "; ".join(calls), "  ")
    return lines


def _robot_block(r: RobotResult) -> list[str]:
    caps = ", ".join(f"{k} {v}" for k, v in r.limits.items())
    lines = _wrap(f"== {r.robot} (N = {r.dof}, fingerprint {r.fingerprint}; {caps}) ==")
    for key, title in GROUPS.items():
        cases = [c for c in r.cases if c.group == key]
        if not cases:
            continue
        lines.append("")
        lines.append(title)
        lines += _case_table(cases)
        # Skipped cases, one line per reason, so a missing library or a size cap reads once.
        reasons: dict[str, dict[str, list[str]]] = {}
        for c in cases:
            if c.status == "skipped":
                reasons.setdefault(c.note, {}).setdefault(c.route, []).append(c.backend)
        for note, routes in reasons.items():
            count = sum(len(b) for b in routes.values())
            which = "; ".join(
                " / ".join(b) if route in ("", "-") else f"{route} in {' / '.join(b)}"
                for route, b in routes.items()
            )
            lines += _wrap(f"skipped, {count} case{'s' if count > 1 else ''} ({which}): {note}", "  ")
    if r.codegen:
        lines.append("")
        lines.append("code generation (one run each) and operation counts")
        for rec in r.codegen:
            lines += _wrap(rec.get("summary", json.dumps(rec)), "  ")
    for note in r.notes:
        lines += _wrap(f"note: {note}")
    return lines


def paper_comparison(result: BenchResult) -> list[str]:
    """The paper's 20x beside the matching ratios of this run (robots with both cases)."""
    paper_ratio = PAPER["closed_form_seconds"] / PAPER["ne_star_seconds"]
    lines = _wrap(
        f"paper (Sect. V, {PAPER['machine']}): closed-form C {PAPER['closed_form_seconds']} s, "
        f"{PAPER['ne_star_calls']} NE* calls {PAPER['ne_star_seconds']} s: {paper_ratio:.1f}x"
    )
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
                lines += _wrap(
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

    def cell(v):
        if v is None:
            return "-"
        return f"{v:.1f} s" if isinstance(v, float) else f"{v:,}"

    cells = [[row[0], *(cell(v) for v in row[1:-1])] for row in rows]
    widths = [max(len(h), *(len(c[k]) for c in cells)) for k, h in enumerate(head)]

    def line(values) -> str:
        first, *rest = zip(values, widths, strict=True)
        return "  " + f"{first[0]:<{first[1]}}" + "".join(f"  {v:>{w}}" for v, w in rest)

    lines = [
        "operations per generated function, code-generation CPU time",
        "  (C: Christoffel, closed form or NE* with every weight 1/2; C*: NE* 0001)",
        line(head),
    ]
    for row, c in zip(rows, cells, strict=True):
        lines.append(line(c) + (" *" if row[-1] else ""))
    if any(row[-1] for row in rows):
        lines.append("  * NE* only: the closed form is past --closed-form-max-dof")
    return lines


def format_table(result: BenchResult) -> str:
    """The whole run as text: machine, one block per robot, the paper comparison."""
    m = result.machine
    versions = ", ".join(f"{k} {v}" for k, v in m["versions"].items())
    lines = [
        *_wrap(f"symne bench on {m['cpu']} ({m['cores']} cores, {m['machine']}, {m['system']}); {versions}"),
        *_wrap(
            f"each time: median of {result.options['repeat']} repetitions of at least "
            f"{result.options['min_time']:g} s after a warm-up (best: the fastest repetition); "
            "ratio: of medians, to the fastest of its group; "
            "check: relative error against symne's numeric API"
        ),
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


def write_json(result: BenchResult, path) -> Path:
    """Write the run as JSON, atomically (a temporary file renamed into place)."""
    return write_text_atomic(path, json.dumps(result.to_dict(), indent=2, allow_nan=False) + "\n")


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
