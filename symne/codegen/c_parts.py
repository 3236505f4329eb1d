"""A large C routine written as a chain of smaller functions, so that the C compiler's time stays linear.

gcc's register allocation grows about quadratically with the size of a straight-line function: alone,
at ``-O1``, a 268-temporary routine of a dense 7-joint arm compiles in 0.13 s, a 527-temporary one in
0.37 s and a 930-temporary one in 1.2 s.  A routine with more than :data:`SPLIT_ABOVE` temporaries is
therefore split, in order, into parts of :data:`PART_SIZE`; each part is a function of its own
(``noinline``, or gcc would inline it back) that reads the temporaries of earlier parts it needs from a
scratch array ``t`` and stores there those later parts need.  The arithmetic is the same, operation
for operation, so the numbers are too.
"""

from __future__ import annotations

#: Routines with more temporaries than this are split: above it, compile time is what splitting saves
#: (parts of 100 take the whole dense 7-joint arm from 4.9 s to 3.5 s at -O1); below it, the few percent
#: of run time the scratch array costs (coriolis_transpose_qd, 527 temporaries, stays one function).
SPLIT_ABOVE = 600
#: Temporaries per part.
PART_SIZE = 100


def c_parts(temporaries, printed_temporaries, results, printed_results):
    """The parts of a routine, or None when it is small enough to stay one function.

    Parameters
    ----------
    temporaries : sequence of (sympy.Symbol, sympy.Expr)
        The routine's temporaries, each using only earlier ones.
    printed_temporaries, printed_results : sequence
        ``(name, code)`` of each temporary and ``(index, code)`` of each result, as printed in C.
    results : sequence of sympy.Expr

    Returns
    -------
    dict or None
        ``{"size": slots of scratch, "parts": [{"loads": [(name, slot)], "temporaries": [(name, code)],
        "stores": [(slot, name)], "results": [(index, code)]}]}``; the last part computes the results.
    """
    if len(temporaries) <= SPLIT_ABOVE:
        return None
    part_of = {symbol.name: k // PART_SIZE for k, (symbol, _) in enumerate(temporaries)}
    count = (len(temporaries) + PART_SIZE - 1) // PART_SIZE
    uses = [set() for _ in range(count)]  # names each part reads, from any part
    for k, (_, e) in enumerate(temporaries):
        uses[k // PART_SIZE].update(s.name for s in e.free_symbols)
    for e in results:
        uses[-1].update(s.name for s in e.free_symbols)
    # A temporary is kept in scratch if a later part reads it; slots in order of definition.
    later = [set().union(*uses[j + 1 :]) for j in range(count)]
    shared = [s.name for s, _ in temporaries if s.name in later[part_of[s.name]]]
    slot = {name: k for k, name in enumerate(shared)}
    parts = []
    for j in range(count):
        chunk = printed_temporaries[j * PART_SIZE : (j + 1) * PART_SIZE]
        parts.append(
            {
                "loads": [(name, slot[name]) for name in shared if part_of[name] < j and name in uses[j]],
                "temporaries": list(chunk),
                "stores": [(slot[name], name) for name, _ in chunk if name in slot],
                "results": list(printed_results) if j == count - 1 else [],
            }
        )
    return {"size": max(len(shared), 1), "parts": parts}
