"""Batch kernels of a compiled robot: four states at a time in vector registers, on every free core.

A batch call of the generated package loops over its states and runs the scalar routine on each.
This module adds, beside each straight-line routine ``P_name`` of the generated C, a batch entry
point ``P_name_vbatch_checked(count, threads, args..., out)`` that

* runs the *same printed statements* with the scalar type ``double`` replaced by a vector of four
  doubles (GCC's vector extension), so one pass computes four states.  The body is taken from the
  generated scalar function, never written by hand; routines that are not straight-line
  statements (split into parts, aliases, loops) keep the scalar loop;
* computes every ``sin``/``cos`` lane by lane with the C library's scalar functions (``sincos`` with
  glibc: the two in one call), so each state's numbers are bit for bit those of the single-state
  call, on any thread count and batch size;
* splits a large batch into ``threads`` contiguous slices, one POSIX thread each (the caller's thread
  takes the first).  States are independent, so the split changes no number.

Portability: the vector kernel is compiled only by GCC (clang, MSVC and others get the scalar loop
behind the same entry point).  On x86 it is compiled for AVX2 with a ``target`` attribute and chosen
at run time with ``__builtin_cpu_supports``, so an extension built here still runs on a CPU without
AVX2 (scalar loop); elsewhere the compiler lowers the four lanes to what the CPU has (two NEON or
SSE2 registers).  No compiler flag of the package build changes: every code-generation choice of
the batch kernels is in :data:`KERNEL_CHOICES` below, in this file.

``$SYMNE_BATCH_KERNELS=portable`` (read by :func:`kernel_mode` when a robot is compiled, and part of its
cache key) builds the kernels without the vector code: every batch runs the scalar routine state by
state, as on a CPU without AVX2 or with a compiler other than GCC.  ``P_batch_lanes()`` says, at run
time, which path a batch takes (4: vectors, 1: state by state).
"""

from __future__ import annotations

import os
import re

from ..errors import ArgumentError

#: The batch kernels' code-generation choices, in one place (the package's own compiler flags are
#: in its build.py).  ``lanes``: states per vector; ``x86_target``: the ``target`` attribute of the
#: vector kernel on x86 (checked at run time); ``min_states_per_thread``: a thread is only worth
#: its start-up (tens of microseconds) for this many states or more.
KERNEL_CHOICES = {"lanes": 4, "x86_target": "avx2", "min_states_per_thread": 2048, "max_threads": 64}

#: Marker of the CDEF string in the generated build.py, after which the new declarations go.
CDEF_MARKER = '\nCDEF = """\n'

_STATEMENT = re.compile(r"    const double (\w+) = (.*);")
_RESULT = re.compile(r"    out\[(\d+)\] = (.*);")
_VOID = re.compile(r"    \(void\)(\w+);")
_TRIG = re.compile(r"\b(sin|cos)\(([^()]*)\)")
_CALL = re.compile(r"\b([A-Za-z_]\w*)\s*\(")
_NAME = re.compile(r"\b[A-Za-z_]\w*\b")
_V = "symne_v4"

#: The values of ``$SYMNE_BATCH_KERNELS``: ``vector`` (default) or ``portable`` (no vector code).
KERNEL_MODES = ("vector", "portable")


def kernel_mode() -> str:
    """``$SYMNE_BATCH_KERNELS`` (``vector`` when unset): how the batch kernels are to be built."""
    text = os.environ.get("SYMNE_BATCH_KERNELS", "").strip() or KERNEL_MODES[0]
    if text not in KERNEL_MODES:
        raise ArgumentError(f"SYMNE_BATCH_KERNELS: expected 'vector' or 'portable', got {text!r}")
    return text


def _function_body(c_text: str, c_name: str, arguments) -> list[str] | None:
    """The body lines of the scalar function ``c_name`` in the generated C, or None if absent."""
    header = f"void {c_name}({''.join(f'const double *{a}, ' for a in arguments)}double *out)\n{{\n"
    start = c_text.find("\n" + header)
    if start < 0:
        return None
    start += len(header) + 1
    end = c_text.find("\n}\n", start)
    return c_text[start:end].split("\n") if end >= 0 else None


def vector_body(lines, arguments) -> list[str] | None:
    """The vector statements of a scalar body, or None when it is not straight-line code.

    Each ``const double x = e;`` becomes ``const symne_v4 x = e';`` where ``e'`` is ``e`` with every
    ``sin(a)``/``cos(a)`` replaced by a lane-wise value computed first; an expression of constants only
    is broadcast.  Anything else (a call other than sin/cos, a loop, a part of a split routine) gives None.
    """
    trig: list[str] = []  # the distinct arguments of sin and cos, in order of first use
    vectors = set(arguments)
    out = []

    def lane(match):
        a = match.group(2)
        if a not in trig:
            trig.append(a)
        k = trig.index(a)
        return f"{'vs' if match.group(1) == 'sin' else 'vc'}{k}"

    def value(code):
        code = _TRIG.sub(lane, code)
        if _CALL.search(code):
            return None
        names = set(_NAME.findall(code))
        if not names & vectors and not re.search(r"\bv[sc]\d+\b", code):
            return f"symne_splat4({code})"
        return code

    for line in lines:
        if not line.strip():
            continue
        if m := _STATEMENT.fullmatch(line):
            code = value(m.group(2))
            if code is None:
                return None
            vectors.add(m.group(1))
            out.append(f"    const {_V} {m.group(1)} = {code};")
        elif m := _RESULT.fullmatch(line):
            code = value(m.group(2))
            if code is None:
                return None
            out.append(f"    out[{m.group(1)}] = {code};")
        elif _VOID.fullmatch(line):
            out.append(line)
        else:
            return None
    for a in trig:  # an argument of sin/cos must itself be a lane-wise value of the inputs
        if _CALL.search(a) or not set(_NAME.findall(a)) <= set(arguments):
            return None
    lanes = KERNEL_CHOICES["lanes"]
    prelude = [f"    {_V} vs{k}, vc{k};" for k in range(len(trig))]
    if trig:
        prelude += ["    {", "        int j;", f"        for (j = 0; j < {lanes}; ++j) {{"]
        prelude += [f"            SYMNE_SINCOS(({a})[j], vs{k}[j], vc{k}[j]);" for k, a in enumerate(trig)]
        prelude += ["        }", "    }"]
    return prelude + out


_COMMON = r"""
/* ---- Batch kernels: four states per vector, batches split over threads (symne/compiled/vector.py).
   Each state's numbers are those of the single-state function, bit for bit. ---- */
#include <stddef.h>
@PORTABLE@#if (defined(__unix__) || defined(__APPLE__)) && !defined(SYMNE_NO_THREADS)
#include <pthread.h>
#define SYMNE_THREADS 1
#endif

#if defined(__GNUC__) && !defined(__clang__) && !defined(SYMNE_NO_VECTOR)
#define SYMNE_VECTOR 1
typedef double symne_v4 __attribute__((vector_size(32)));
#if defined(__x86_64__) || defined(__i386__)
#define SYMNE_VECTOR_TARGET __attribute__((target("@X86_TARGET@")))
#define SYMNE_VECTOR_OK() __builtin_cpu_supports("@X86_TARGET@")
#else
#define SYMNE_VECTOR_TARGET
#define SYMNE_VECTOR_OK() 1
#endif
#if defined(__GLIBC__)
/* glibc's sincos gives the bits of its sin and cos, in one call. */
#define SYMNE_SINCOS(a, s, c) \
    do { double s_, c_; __builtin_sincos((a), &s_, &c_); (s) = s_; (c) = c_; } while (0)
#else
#define SYMNE_SINCOS(a, s, c) do { (s) = sin(a); (c) = cos(a); } while (0)
#endif
static inline SYMNE_VECTOR_TARGET symne_v4 symne_splat4(double x)
{
    symne_v4 v = {x, x, x, x};
    return v;
}
#endif

/* 4 when a batch runs on vectors on this CPU, 1 when it runs state by state. */
int @PREFIX@_batch_lanes(void)
{
#ifdef SYMNE_VECTOR
    if (SYMNE_VECTOR_OK()) {
        return @LANES@;
    }
#endif
    return 1;
}

/* A slice [begin, end) of a batch; args are the routine's input arrays. */
typedef void (*symne_slice)(size_t begin, size_t end, const double *const *args, double *out);

#ifdef SYMNE_THREADS
struct symne_job {
    symne_slice fn;
    size_t begin, end;
    const double *const *args;
    double *out;
};

static void *symne_run_job(void *p)
{
    struct symne_job *job = (struct symne_job *)p;
    job->fn(job->begin, job->end, job->args, job->out);
    return NULL;
}
#endif

/* The batch in up to `threads` contiguous slices (multiples of four states), the first on this thread. */
static void symne_parallel(symne_slice fn, size_t count, int threads, const double *const *args, double *out)
{
#ifdef SYMNE_THREADS
    struct symne_job jobs[@MAX_THREADS@];
    pthread_t ids[@MAX_THREADS@];
    int started[@MAX_THREADS@];
    size_t chunk, most = count / @MIN_STATES@;
    int t, used;
    if (threads > @MAX_THREADS@) {
        threads = @MAX_THREADS@;
    }
    if ((size_t)threads > most) {
        threads = (int)most;
    }
    if (threads > 1) {
        chunk = (count + (size_t)threads - 1) / (size_t)threads;
        chunk = (chunk + 3) / 4 * 4;
        used = (int)((count + chunk - 1) / chunk);
        for (t = 0; t < used; ++t) {
            jobs[t].fn = fn;
            jobs[t].begin = (size_t)t * chunk;
            jobs[t].end = jobs[t].begin + chunk < count ? jobs[t].begin + chunk : count;
            jobs[t].args = args;
            jobs[t].out = out;
        }
        for (t = 1; t < used; ++t) {
            started[t] = pthread_create(&ids[t], NULL, symne_run_job, &jobs[t]) == 0;
        }
        symne_run_job(&jobs[0]);
        for (t = 1; t < used; ++t) {
            if (started[t]) {
                pthread_join(ids[t], NULL);
            } else {
                symne_run_job(&jobs[t]); /* no thread to be had: this one does it */
            }
        }
        return;
    }
#else
    (void)threads;
#endif
    fn(0, count, args, out);
}
"""


_PORTABLE = "#define SYMNE_NO_VECTOR 1 /* SYMNE_BATCH_KERNELS=portable: no vector code */\n"


def _routine_code(prefix: str, name: str, arguments, n: int, size: int, body) -> str:
    """The C of one routine's slice function and its ``_vbatch_checked`` entry point."""
    c_name = f"{prefix}_{name}"
    lanes = KERNEL_CHOICES["lanes"]
    params = "".join(f"const double *{a}, " for a in arguments)
    step = ", ".join(f"{a} + k * {n}" for a in arguments)
    lines = []
    if body is not None:
        vparams = ", ".join(f"const {_V} *{a}" for a in arguments)
        loads = " ".join(f"{a}4[i][j] = {a}[(k + j) * {n} + i];" for a in arguments)
        lines += [
            "#ifdef SYMNE_VECTOR",
            f"static SYMNE_VECTOR_TARGET __attribute__((noinline)) void {c_name}_x4({vparams}, {_V} *out)",
            "{",
            *body,
            "}",
            "",
            f"static SYMNE_VECTOR_TARGET void {c_name}_x4_slice(size_t begin, size_t end, "
            f"{params}double *out)",
            "{",
            "    size_t k;",
            f"    for (k = begin; k < end; k += {lanes}) {{",
            f"        {_V} {', '.join(f'{a}4[{n}]' for a in arguments)}, out4[{size}];",
            "        int i, j;",
            f"        for (i = 0; i < {n}; ++i) {{",
            f"            for (j = 0; j < {lanes}; ++j) {{",
            f"                {loads}",
            "            }",
            "        }",
            f"        {c_name}_x4({', '.join(f'{a}4' for a in arguments)}, out4);",
            f"        for (i = 0; i < {size}; ++i) {{",
            f"            for (j = 0; j < {lanes}; ++j) {{",
            f"                out[(k + j) * {size} + i] = out4[i][j];",
            "            }",
            "        }",
            "    }",
            "}",
            "#endif",
            "",
        ]
    lines += [
        f"static void {c_name}_slice(size_t begin, size_t end, const double *const *args, double *out)",
        "{",
        "    size_t k = begin;",
    ]
    lines += [f"    const double *{a} = args[{i}];" for i, a in enumerate(arguments)]
    if body is not None:
        lines += [
            "#ifdef SYMNE_VECTOR",
            "    if (SYMNE_VECTOR_OK()) {",
            f"        size_t whole = begin + (end - begin) / {lanes} * {lanes};",
            f"        {c_name}_x4_slice(begin, whole, {', '.join(arguments)}, out);",
            "        k = whole;",
            "    }",
            "#endif",
        ]
    lines += [
        "    for (; k < end; ++k) {",
        f"        {c_name}({step}, out + k * {size});",
        "    }",
        "}",
        "",
        _vbatch_prototype(c_name, arguments),
        "{",
        f"    const double *args[{len(arguments)}] = {{{', '.join(arguments)}}};",
    ]
    for i, a in enumerate(arguments):
        lines += [f"    if (!all_finite({a}, count * {n})) {{", f"        return {i + 1};", "    }"]
    lines += [f"    symne_parallel({c_name}_slice, count, threads, args, out);", "    return 0;", "}", ""]
    return "\n".join(lines)


def _vbatch_prototype(c_name: str, arguments) -> str:
    params = "".join(f"const double *{a}, " for a in arguments)
    return f"int {c_name}_vbatch_checked(size_t count, int threads, {params}double *out)"


def add_batch_kernels(files: dict[str, str], prefix: str, n: int, routines, mode="vector") -> list[str]:
    """Append the batch kernels to a generated package's C source and cffi declarations, in place.

    ``routines`` are the package's :class:`~symne.codegen.routines.Routine` objects; ``mode`` one of
    :data:`KERNEL_MODES` (``portable``: no vector code).  Returns the names of the routines whose
    kernel is vectorised (the others loop over the scalar function).
    """
    if mode not in KERNEL_MODES:
        raise ValueError(f"mode: expected one of {KERNEL_MODES}, got {mode!r}")
    source, build = f"{prefix}_dynamics.c", "build.py"
    if CDEF_MARKER not in files[build]:
        raise RuntimeError(f"symne.compiled.vector: no {CDEF_MARKER.strip()!r} in the generated build.py")
    common = (
        _COMMON.replace("@X86_TARGET@", KERNEL_CHOICES["x86_target"])
        .replace("@MIN_STATES@", str(KERNEL_CHOICES["min_states_per_thread"]))
        .replace("@MAX_THREADS@", str(KERNEL_CHOICES["max_threads"]))
        .replace("@LANES@", str(KERNEL_CHOICES["lanes"]))
        .replace("@PREFIX@", prefix)
        .replace("@PORTABLE@", _PORTABLE if mode == "portable" else "")
    )
    code, declarations, vectorised = [common], [f"int {prefix}_batch_lanes(void);\n"], []
    for r in routines:
        arguments = list(r.spec.arguments)
        lines = _function_body(files[source], f"{prefix}_{r.spec.name}", arguments)
        body = None if lines is None else vector_body(lines, arguments)
        if body is not None and mode == "vector":
            vectorised.append(r.spec.name)
        code.append(_routine_code(prefix, r.spec.name, arguments, n, _size(r), body))
        declarations.append(_vbatch_prototype(f"{prefix}_{r.spec.name}", arguments) + ";\n")
    files[source] = files[source] + "\n".join(code)
    files[build] = files[build].replace(CDEF_MARKER, CDEF_MARKER + "".join(declarations), 1)
    return vectorised


def _size(routine) -> int:
    """Doubles per state of a routine's output (an alias has no results of its own)."""
    size = 1
    for d in routine.shape:
        size *= d
    return size
