"""Time generated C functions inside a compiled C loop, with no Python in between.

From Python every call to the generated C pays for argument conversion and
the cffi call (about a microsecond); a controller calling the same function
from C pays nothing of that.  This module writes a small C program
(``templates/bench_harness.c.j2``) that calls the generated functions in a
loop, compiles it with the generated source (``-O2``,
:data:`symne.cbuild.TIMING_HARNESS`; separate translation units, so nothing
is inlined into the loop), runs it, and reads back times and the results at
the check states, which are checked like every other case.  The scripts in
``benchmarks/`` time their C through the same harness (:func:`run_harness`).

The loop cycles through a few distinct states and adds one output entry to a
``volatile`` sink per call, so the compiler can neither hoist the call out of
the loop nor drop it.
"""

from __future__ import annotations

import statistics
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import cbuild
from ..cbuild import compiler
from ..errors import BuildError
from .cases import State
from .timing import Timing, TimingOptions

__all__ = [
    "CLoopCase",
    "CLoopResult",
    "CLoopUnavailableError",
    "compiler",
    "harness_source",
    "run_c_loop",
    "run_harness",
]

# Distinct states the loop cycles through (a power of two: the index is a mask).
_STATES = 8
#: The compiler flags of the harness and of the code it times (see :mod:`symne.cbuild`).
CFLAGS = cbuild.TIMING_HARNESS
_FIELDS = ("q", "qd", "qd_r", "qdd_r")
#: Key of the result for an empty function called the same way: the loop overhead per call.
OVERHEAD = "loop overhead"
#: Clocks of ``clock_gettime``: wall time, or this process's CPU time (less disturbed on a shared machine).
WALL, CPU = "CLOCK_MONOTONIC", "CLOCK_PROCESS_CPUTIME_ID"


class CLoopUnavailableError(BuildError):
    """No C compiler, or the harness did not compile or run; the message says which."""


@dataclass(frozen=True)
class CLoopCase:
    """One generated C function to time: ``name(in_1, ..., in_k, out)``.

    ``inputs`` name input tables (for :func:`run_c_loop`, fields of
    :class:`~symne.bench.cases.State`: ``"q"``, ``"qd"``, ``"qd_r"``,
    ``"qdd_r"``) in argument order; ``size`` is the output length (``N`` or
    ``N * N``, row-major).  ``call``, if given, is the C call instead, with
    ``{input}`` for each input's row and ``{out}`` (a stateful function, say).
    """

    key: str
    name: str
    inputs: tuple[str, ...]
    size: int
    call: str | None = None

    def c_call(self, table: str) -> str:
        """The call on row ``s`` of the ``table`` (``timing`` or ``check``) tables."""
        pattern = self.call or f"{self.name}({''.join(f'{{{f}}}, ' for f in self.inputs)}{{out}})"
        return pattern.format(out="out", **{f: f"{table}_{f}[s]" for f in self.inputs})


_NOTHING = CLoopCase(OVERHEAD, "nothing", (), 1)


def harness_source(
    headers: Sequence[str],
    cases: Sequence[CLoopCase],
    timing_tables: Mapping[str, np.ndarray],
    check_tables: Mapping[str, np.ndarray],
    clock: str = WALL,
    declarations: Sequence[str] = (),
    setup: Sequence[str] = (),
    loops: int = 0,
) -> str:
    """The C program (``templates/bench_harness.c.j2``): input tables, one function per case, a timing main.

    ``timing_tables`` and ``check_tables`` map each input name to an array of
    rows (one state each); the timing rows must be a power of two in number.
    Case 0 is an empty function called the same way (:data:`OVERHEAD`).
    ``loops`` calls make a repetition; 0 (default): the fewest of 1, 2, 5,
    10, ... lasting the harness's ``MIN_TIME`` argument, as ``timeit`` does.
    """
    from ..codegen.render import environment

    states = {len(t) for t in timing_tables.values()} or {1}
    checks = {len(t) for t in check_tables.values()} or {1}
    if len(states) != 1 or len(checks) != 1:
        raise ValueError("harness_source: every timing table, and every check table, needs the same rows")
    (states,), (checks,) = states, checks
    if states & (states - 1):
        raise ValueError(f"harness_source: the timing rows must be a power of two in number, got {states}")
    used = dict.fromkeys(f for c in cases for f in c.inputs)
    tables = [
        {
            "name": f"{kind}_{f}",
            "rows": [[repr(float(v)) for v in row] for row in rows],
            "width": rows.shape[1],
        }
        for kind, source in (("timing", timing_tables), ("check", check_tables))
        for f in used
        for rows in [np.atleast_2d(np.asarray(source[f], dtype=float))]
    ]
    everything = [_NOTHING, *cases]
    views = [
        {"index": k, "timing": c.c_call("timing"), "check": c.c_call("check"), "size": c.size}
        for k, c in enumerate(everything)
    ]
    return (
        environment()
        .get_template("bench_harness.c.j2")
        .render(
            headers=list(headers),
            clock=clock,
            states=states,
            checks=checks,
            tables=tables,
            declarations=list(declarations),
            setup=list(setup),
            cases=views,
            size=max(c.size for c in everything),
            loops=int(loops),
        )
    )


@dataclass(frozen=True)
class CLoopResult:
    """Timing and the results at the check states for one case."""

    timing: Timing
    outputs: list[np.ndarray]


def run_harness(
    cases: Sequence[CLoopCase],
    sources: Sequence[Path],
    headers: Sequence[str],
    work: Path,
    timing_tables: Mapping[str, np.ndarray],
    check_tables: Mapping[str, np.ndarray],
    options: TimingOptions,
    include_dirs: Sequence[Path] = (),
    clock: str = WALL,
    declarations: Sequence[str] = (),
    setup: Sequence[str] = (),
    loops: int = 0,
    flags: Sequence[str] = CFLAGS,
    timeout: float = 3600.0,
) -> dict[str, CLoopResult]:
    """Write, compile (each source its own object: the loop cannot inline what it times) and run the harness.

    Returns ``{case.key: CLoopResult}``, with :data:`OVERHEAD` too.  See
    :func:`harness_source` for the tables, ``clock``, ``declarations`` (file
    scope C), ``setup`` (statements run once, before any call) and ``loops``.

    Raises
    ------
    CLoopUnavailableError
        No compiler, a compile error, or the program failed.
    """
    work.mkdir(parents=True, exist_ok=True)
    harness = work / "bench_loop.c"
    text = harness_source(headers, cases, timing_tables, check_tables, clock, declarations, setup, loops)
    harness.write_text(text, encoding="utf-8")
    exe = work / "bench_loop"
    try:
        cbuild.build_program([*sources, harness], exe, flags, include_dirs, timeout, what="the C loop")
    except cbuild.CBuildError as exc:
        raise CLoopUnavailableError(str(exc)) from None
    argv = [str(exe), str(options.repeat), repr(float(options.min_time))]
    stdout = cbuild.run_program(argv, timeout, "C loop", CLoopUnavailableError)
    checks = len(next(iter(check_tables.values()))) if check_tables else 1
    return _parse(stdout, [_NOTHING, *cases], checks)


def run_c_loop(
    cases: list[CLoopCase],
    source: Path,
    header: Path,
    work: Path,
    timing_state: State,
    check_states: list[State],
    options: TimingOptions,
    n: int,
    include_dirs: tuple[Path, ...] = (),
    timeout: float = 3600.0,
) -> dict[str, CLoopResult]:
    """Time ``cases`` of ``source`` at ``timing_state`` and 7 states near it (see :func:`run_harness`).

    The outputs are those at ``check_states``.
    """
    # The loop's states: the timing state and small perturbations of it.
    rng = np.random.default_rng(12345)
    states = [timing_state] + [
        State(*(getattr(timing_state, f) + 1e-3 * rng.standard_normal(n) for f in _FIELDS))
        for _ in range(_STATES - 1)
    ]
    return run_harness(
        cases,
        [source],
        [header.name],
        work,
        {f: np.array([getattr(s, f) for s in states]) for f in _FIELDS},
        {f: np.array([getattr(s, f) for s in check_states]) for f in _FIELDS},
        options,
        include_dirs=(header.parent, *include_dirs),
        timeout=timeout,
    )


def _parse(stdout: str, cases: list[CLoopCase], n_checks: int) -> dict[str, CLoopResult]:
    outputs: dict[int, list[np.ndarray]] = {k: [] for k in range(len(cases))}
    timings: dict[int, Timing] = {}
    for line in stdout.splitlines():
        words = line.split()
        if words[0] == "check":
            outputs[int(words[1])].append(np.array([float(w) for w in words[3:]]))
        elif words[0] == "time":
            k, loops = int(words[1]), int(words[2])
            runs = [float(w) for w in words[3:]]
            per_call = [t / loops for t in runs]
            timings[k] = Timing(
                per_call=statistics.median(per_call),
                best=min(per_call),
                calls=loops * len(runs),
                total=sum(runs),
            )
    result = {}
    for k, case in enumerate(cases):
        if k not in timings or len(outputs[k]) != n_checks:
            raise CLoopUnavailableError(f"C loop output incomplete for {case.key}")
        result[case.key] = CLoopResult(timings[k], outputs[k])
    return result
