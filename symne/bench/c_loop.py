"""Time generated C functions inside a compiled C loop, with no Python in between.

From Python every call to the generated C pays for argument conversion and
the cffi call (about a microsecond); a controller calling the same function
from C pays nothing of that.  This module writes a small C program that
calls the generated functions in a loop, compiles it with the generated
source (``gcc -O2``, separate translation units, so nothing is inlined into
the loop), runs it, and reads back times and the results at the check
states, which are checked like every other case.

The loop cycles through a few distinct states and adds one output entry to a
``volatile`` sink per call, so the compiler can neither hoist the call out of
the loop nor drop it.
"""

from __future__ import annotations

import os
import shutil
import statistics
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import BuildError
from .cases import State
from .timing import Timing, TimingOptions

__all__ = ["CLoopCase", "CLoopResult", "CLoopUnavailableError", "compiler", "run_c_loop"]

# Distinct states the loop cycles through (a power of two: the index is a mask).
_STATES = 8
CFLAGS = ("-O2", "-std=c99")
_FIELDS = ("q", "qd", "qd_r", "qdd_r")
#: Key of the result for an empty function called the same way: the loop overhead per call.
OVERHEAD = "loop overhead"


class CLoopUnavailableError(BuildError):
    """No C compiler, or the harness did not compile or run; the message says which."""


@dataclass(frozen=True)
class CLoopCase:
    """One generated C function to time: ``name(in_1, ..., in_k, out)``.

    ``inputs`` name fields of :class:`~symne.bench.cases.State` (``"q"``,
    ``"qd"``, ``"qd_r"``, ``"qdd_r"``) in argument order; ``size`` is the
    output length (``N`` or ``N * N``, row-major).
    """

    key: str
    name: str
    inputs: tuple[str, ...]
    size: int


def compiler() -> str | None:
    """The C compiler to use (``$CC``, else ``cc``/``gcc``/``clang`` on the PATH), or None."""
    for name in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if name and shutil.which(name):
            return name
    return None


def _array(values) -> str:
    return "{" + ", ".join(repr(float(v)) for v in values) + "}"


def _state_block(name: str, states: list[State], field: str, n: int) -> str:
    rows = ",\n    ".join(_array(getattr(s, field)) for s in states)
    return f"static const double {name}_{field}[{len(states)}][{n}] = {{\n    {rows}\n}};"


def _case_functions(index: int, case: CLoopCase) -> str:
    """``case_<k>_time(s, out)`` and ``case_<k>_check(s, out)``: one call at row ``s`` of a state table."""
    out = []
    for table in ("timing", "check"):
        args = ", ".join(f"{table}_{f}[s]" for f in case.inputs)
        out.append(f"static void case_{index}_{table}(int s, double *out) {{ {case.name}({args}, out); }}")
    return "\n".join(out)


def harness_source(header: str, cases: list[CLoopCase], timing_states, check_states, n: int) -> str:
    """The C program: state tables, one function per case, and a main that times and prints."""
    parts = [
        "/* symne bench: C-loop timing harness (generated at run time, not part of symne's output). */",
        "#define _POSIX_C_SOURCE 199309L",
        "#include <stdio.h>",
        "#include <stdlib.h>",
        "#include <time.h>",
        f'#include "{header}"',
        "",
        "static volatile double sink;",
        "static double now(void) {",
        "    struct timespec t;",
        "    clock_gettime(CLOCK_MONOTONIC, &t);",
        "    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;",
        "}",
    ]
    parts += [_state_block("timing", timing_states, f, n) for f in _FIELDS]
    parts += [_state_block("check", check_states, f, n) for f in _FIELDS]
    # Case 0 calls an empty function the same way: the loop's own cost per call.
    parts.append("static void nothing(double *out) { out[0] = 0.0; }")
    parts.append("static void case_0_timing(int s, double *out) { (void)s; nothing(out); }")
    parts.append("static void case_0_check(int s, double *out) { (void)s; nothing(out); }")
    cases = [CLoopCase(OVERHEAD, "nothing", (), 1)] + list(cases)
    parts += [_case_functions(k, c) for k, c in enumerate(cases) if k > 0]
    size = max(c.size for c in cases)
    table = ", ".join(f"case_{k}_timing" for k in range(len(cases)))
    checks = ", ".join(f"case_{k}_check" for k in range(len(cases)))
    sizes = ", ".join(str(c.size) for c in cases)
    parts += [
        f"static void (*const timed[])(int, double *) = {{{table}}};",
        f"static void (*const checked[])(int, double *) = {{{checks}}};",
        f"static const int sizes[] = {{{sizes}}};",
        "",
        "static double run(int k, long loops) {",
        f"    double out[{size}];",
        "    double t0 = now();",
        "    for (long i = 0; i < loops; ++i) {",
        f"        timed[k]((int)(i & {_STATES - 1}), out);",
        "        sink += out[0];",
        "    }",
        "    return now() - t0;",
        "}",
        "",
        "int main(int argc, char **argv) {",
        '    if (argc != 3) { fprintf(stderr, "usage: harness REPEAT MIN_TIME\\n"); return 2; }',
        "    int repeat = atoi(argv[1]);",
        "    double min_time = atof(argv[2]);",
        f"    double out[{size}];",
        f"    for (int k = 0; k < {len(cases)}; ++k) {{",
        f"        for (int s = 0; s < {len(check_states)}; ++s) {{",
        "            checked[k](s, out);",
        '            printf("check %d %d", k, s);',
        '            for (int i = 0; i < sizes[k]; ++i) printf(" %.17g", out[i]);',
        '            printf("\\n");',
        "        }",
        "        long loops = 1;",  # warm-up and autorange, 1-2-5 like timeit
        "        for (;;) {",
        "            if (run(k, loops) >= min_time) break;",
        "            if (run(k, 2 * loops) >= min_time) { loops *= 2; break; }",
        "            if (run(k, 5 * loops) >= min_time) { loops *= 5; break; }",
        "            loops *= 10;",
        "        }",
        '        printf("time %d %ld", k, loops);',
        '        for (int r = 0; r < repeat; ++r) printf(" %.9g", run(k, loops));',
        '        printf("\\n");',
        "    }",
        "    return 0;",
        "}",
    ]
    return "\n".join(parts) + "\n"


@dataclass(frozen=True)
class CLoopResult:
    """Timing and the results at the check states for one case."""

    timing: Timing
    outputs: list[np.ndarray]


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
    """Compile and run the harness for ``cases``; return ``{case.key: CLoopResult}``.

    The result also holds :data:`OVERHEAD`: an empty function timed the same way.

    Raises
    ------
    CLoopUnavailableError
        No compiler, a compile error, or the program failed.
    """
    cc = compiler()
    if cc is None:
        raise CLoopUnavailableError("no C compiler found (set CC, or install gcc)")
    work.mkdir(parents=True, exist_ok=True)
    # The loop's states: the timing state and small perturbations of it.
    rng = np.random.default_rng(12345)
    states = [timing_state] + [
        State(
            *(getattr(timing_state, f) + 1e-3 * rng.standard_normal(n) for f in ("q", "qd", "qd_r", "qdd_r"))
        )
        for _ in range(_STATES - 1)
    ]
    harness = work / "bench_loop.c"
    harness.write_text(harness_source(header.name, cases, states, check_states, n), encoding="utf-8")
    exe = work / "bench_loop"
    includes = [f"-I{d}" for d in (header.parent, *include_dirs)]
    # Generated code as its own object file: the loop cannot inline it.
    objects = []
    for src in (source, harness):
        obj = work / (src.stem + ".o")
        _compile([cc, *CFLAGS, *includes, "-c", str(src), "-o", str(obj)], timeout)
        objects.append(str(obj))
    _compile([cc, *objects, "-o", str(exe), "-lm"], timeout)
    try:
        proc = subprocess.run(
            [str(exe), str(options.repeat), repr(float(options.min_time))],
            capture_output=True,
            text=True,
            timeout=timeout,
            check=False,
        )
    except subprocess.TimeoutExpired:
        raise CLoopUnavailableError(f"C loop did not finish within {timeout:g} s") from None
    if proc.returncode != 0:
        raise CLoopUnavailableError(f"C loop exited with {proc.returncode}: {proc.stderr.strip()[:200]}")
    return _parse(proc.stdout, [CLoopCase(OVERHEAD, "nothing", (), 1)] + list(cases), len(check_states))


def _compile(command: list[str], timeout: float) -> None:
    try:
        proc = subprocess.run(command, capture_output=True, text=True, timeout=timeout, check=False)
    except subprocess.TimeoutExpired:
        raise CLoopUnavailableError(f"compiling the C loop took over {timeout:g} s") from None
    if proc.returncode != 0:
        first = next((line for line in proc.stderr.splitlines() if "error" in line), proc.stderr.strip())
        raise CLoopUnavailableError(f"C loop did not compile: {first[:200]}")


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
