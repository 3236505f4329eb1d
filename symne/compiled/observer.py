"""The momentum observer over a whole log on the batch kernels: ``p`` and ``beta`` four samples at a time.

The generated C's ``P_momentum_observer_run`` steps sample by sample, each step computing that
sample's ``[p, beta]`` with the scalar ``observer_terms`` and then the recurrence of the residual.  Only
the recurrence is sequential: the terms of every sample are independent.  This module adds, beside it,
``P_momentum_observer_vrun(obs, count, q, qd, u, r)`` that computes the terms of a block of samples
with the batch kernel of ``observer_terms`` (:mod:`symne.compiled.vector`: 4-lane vectors) and then runs
the step on them.  On one thread: a block takes well under a millisecond, and on this project's shared
2-core machine a second thread cost more CPU time (and, when the machine was busy, wall time) than it
saved.  The step is the generated one, taken from
the C text with its ``observer_terms`` call replaced by a copy of the given terms; the kernel gives
each sample the bits of the scalar call, so the residuals are those of ``P_momentum_observer_run``,
bit for bit (tests/test_compiled_batch.py checks it).  Where the generated step does not have the
expected form, nothing is added and the observer keeps the scalar run.
"""

from __future__ import annotations

import re
import sys

#: Samples whose terms are computed per block: 1024 x 2N doubles (115 kB for a 7-joint arm) stay in
#: the L2 cache of most CPUs until the step reads them.
BLOCK = 1024


def _step(prefix: str) -> str:
    return (
        f"int {prefix}_momentum_observer_step({prefix}_momentum_observer *obs, const double *q, "
        "const double *qd, const double *u, double *r)\n{\n"
    )


def add_observer_run(files: dict[str, str], prefix: str) -> bool:
    """Append ``P_momentum_observer_vrun`` to a package with batch kernels, in place; False if not added."""
    source, build = f"{prefix}_dynamics.c", "build.py"
    text = files[source]
    header = _step(prefix)
    start = text.find("\n" + header)
    if start < 0 or f"static void {prefix}_observer_terms_slice(" not in text:
        return False
    start += 1 + len(header)
    end = text.find("\n}\n", start)
    call = f"    {prefix}_observer_terms(q, qd, terms);\n"
    body = text[start : end + 1]
    if end < 0 or body.count(call) != 1 or "double terms[" not in body:
        return False
    body = body.replace(call, "    memcpy(terms, given, sizeof terms);\n")
    if re.search(r"\b(q|qd)\b", body):  # the step reads the state only through observer_terms
        return False
    dof = f"{prefix.upper()}_DOF"
    code = f"""
/* ---- The momentum observer over a log on the batch kernels (symne/compiled/observer.py): the terms of
   a block of samples four at a time, then the generated step on them; the residuals of
   {prefix}_momentum_observer_run, bit for bit. ---- */
#include <stdlib.h>
#include <string.h>

static int {prefix}_momentum_observer_step_given({prefix}_momentum_observer *obs, const double *given,
    const double *u, double *r)
{{
{body}}}

size_t {prefix}_momentum_observer_vrun({prefix}_momentum_observer *obs, size_t count, const double *q,
    const double *qd, const double *u, double *r)
{{
    const {prefix}_momentum_observer saved = *obs;
    const size_t block = count < {BLOCK} ? count : {BLOCK};
    double *terms = block ? (double *)malloc(block * 2 * {dof} * sizeof(double)) : NULL;
    size_t begin, k;
    if (terms == NULL) {{
        return {prefix}_momentum_observer_run(obs, count, q, qd, u, r);
    }}
    for (begin = 0; begin < count; begin += block) {{
        const size_t m = count - begin < block ? count - begin : block;
        const double *args[2];
        args[0] = q + begin * {dof};
        args[1] = qd + begin * {dof};
        {prefix}_observer_terms_slice(0, m, args, terms);
        for (k = 0; k < m; ++k) {{
            const size_t at = (begin + k) * {dof};
            if ({prefix}_momentum_observer_step_given(obs, terms + k * 2 * {dof}, u + at, r + at) < 0) {{
                *obs = saved;
                free(terms);
                return begin + k;
            }}
        }}
    }}
    free(terms);
    return count;
}}
"""
    files[source] = text + code
    declaration = (
        f"size_t {prefix}_momentum_observer_vrun({prefix}_momentum_observer *obs, size_t count, "
        "const double *q, const double *qd, const double *u, double *r);\n"
    )
    head, marker, rest = files[build].partition('\nCDEF = """\n')
    cdef, closing, tail = rest.partition('"""\n')
    if not marker or not closing or f"}} {prefix}_momentum_observer;" not in cdef:
        files[source] = text
        return False
    files[build] = head + marker + cdef + declaration + closing + tail
    return True


def observer_class(engine):
    """The generated ``MomentumObserver`` class, with :meth:`run` on ``P_momentum_observer_vrun``.

    The class is returned as it is when the extension has no ``vrun``.
    """
    base = engine.observer
    vrun = getattr(engine.lib, f"{engine.c_prefix}_momentum_observer_vrun", None)
    if base is None or vrun is None:
        return base
    module = sys.modules[base.__module__]

    class MomentumObserver(base):
        __doc__ = base.__doc__

        def run(self, Q, QD, U):
            """Process a log, arrays of shape (T, N) sampled every ``dt``, continuing from the current state.

            The numbers of the generated ``run``, with each block's ``p`` and ``beta`` computed by the batch
            kernel (symne/compiled/observer.py).  Raises ValueError (and leaves the state as it was) if some
            residual or torque is not finite.
            """
            log, buffer, double = module._log, module._buffer, module._D
            Q, QD, U = log(Q, "Q"), log(QD, "QD"), log(U, "U")
            count = Q.shape[0]
            if QD.shape[0] != count or U.shape[0] != count:
                raise ValueError(
                    f"Q, QD, U: expected the same number of samples, got {count}, {QD.shape[0]}, {U.shape[0]}"
                )
            R = module._empty((count, module.DOF))
            if count:
                arrays = [buffer(double, a) for a in (Q, QD, U, R)]
                done = vrun(self._state, count, *arrays)
                if done < count:
                    raise ValueError(
                        f"sample {done}: the residual or the torque is not finite; the observer is unchanged"
                    )
                limits = module.numpy.array(list(self._state.threshold))
                self.above = int(module.numpy.count_nonzero(module.numpy.abs(R[-1]) > limits))
            return R

    MomentumObserver.__qualname__ = base.__qualname__
    return MomentumObserver
