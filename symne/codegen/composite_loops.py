"""``M`` and the Christoffel ``C`` by composite bodies, in C, as loops over per-link tables across links.

The unrolled composite-body routines (:mod:`symne.composite` run on symbols, CSE'd) fold the robot's
numbers into straight-line code.  Most of that code is per-link work that does not depend on the other
links once each link's frame is known: its spatial inertia turned into the first link's frame, the
inertia's rate and momentum, and the vectors ``F_m, G_m, H_m, v_m x S_m`` of each column.  Written as
loops over the links, with the links' constants in tables of one column per link (structure of arrays,
padded to a multiple of :data:`LANES`), that work is one vectorizable loop body per stage: a compiler
that targets a vector unit (``-O3 -march=native`` with AVX-512 does eight links in one instruction)
runs the whole chain's stage at once.  What stays serial is cheap: each link's rotation and joint point
from its parent's, the running velocity, and the subtree sums.

The kernel runs the stages of :func:`symne.composite.christoffel_and_mass` in its order; each loop body is
that module's own per-link function (:func:`~symne.composite.link_motion`,
:func:`~symne.composite.link_inertia`, :meth:`~symne.composite.SpatialInertia.rate`,
:func:`~symne.composite.column_vectors`, :func:`~symne.composite.coriolis_entry`, ...) evaluated on
symbols for the table entries and the lane's quantities, CSE'd and printed once, whatever N.  Only the C
target has this form; NumPy keeps the unrolled expressions, which are already vectorized over a batch.

A build that cannot vectorize the loops would run them one link at a time, which on a sparse arm is
slower than the straight-line code (benchmarks/results/composite-loops-ab.txt).  So the C keeps both:
the routines call the kernels where the toolchain compiles them for the machine's vector level
(:data:`LANES_MACRO`: GCC 11 or later, x86-64, glibc), and run their straight-line code elsewhere.

An entry that is the same 0, 1 or -1 on every link (the zeros of a DH rotation, the weights of a chain
of revolute joints) is that number in the bodies, not a table column, as in :mod:`.looped`.
"""

from __future__ import annotations

import dataclasses
from fractions import Fraction

import symengine as se

from .. import composite
from ..algebra import matvec, vadd
from ..link_terms import link_terms
from ..model import Robot
from ..recursion import LinkTerms
from .expressions import to_sympy
from .looped import KIND_LIST, Tables, _column_name, _identity
from .printers import CPrinter
from .terms import exact_constant

#: Links per vector: eight doubles fill an AVX-512 register.  Tables are padded to a multiple of it,
#: so every loop over the links has a trip count the compiler knows and no remainder.
LANES = 8
#: The composite-body routines this module writes, and what each computes.
ROUTINES = {
    "coriolis_matrix_christoffel": "christoffel",
    "mass_matrix": "mass",
    "coriolis_matrix_ne": "christoffel",
}
_UPPER = composite._UPPER  # the upper triangle of a symmetric 3x3, in its order


class LinkTables(Tables):
    """The looped representation's per-link tables (:class:`~symne.codegen.looped.Tables`), with the
    joints' weights ``spin`` and ``slide`` as entries, laid out one row per entry and one lane per
    link, padded to :data:`LANES`."""

    def __init__(self, robot: Robot):
        super().__init__(robot, weights=True)
        self.width = -(-self.n // LANES) * LANES
        self.turns = any(KIND_LIST[kind].turns for kind in self.kinds)
        self.lanes = [[*column, *[0.0] * (self.width - self.n)] for column in zip(*self.values, strict=True)]

    def nonzero(self, name: str):
        """The entry ``name`` of the lane's link (:meth:`entry`), with ``None`` for a folded 0."""
        x = self.entry(name)
        return None if isinstance(x, int) and x == 0 else x

    def loads(self, index: str = "k") -> dict[str, str]:
        return {f"T{c}": f"T[{c}][{index}]" for c in range(len(self.columns))}

    def link(self) -> LinkTerms:
        """The lane's link at its joint position (symbols ``CQ``, ``SQ``, ``QK``), built by link_terms.

        Its joint turns and slides by the table's weights, so one body serves revolute, prismatic and
        helical links alike; weights the same on every link fold.
        """
        q, cos, sin = se.Symbol("QK"), se.Symbol("CQ"), se.Symbol("SQ")
        return link_terms((self.symbolic(None),), [q], [cos], [sin], convert=_identity)[0]


def _is_number(x) -> bool:
    """Whether ``x`` is a number (``None`` is zero) rather than an expression of the lane's values."""
    return x is None or isinstance(x, int | float) or (isinstance(x, se.Basic) and x.is_Number)


def _symbols(prefix: str, count: int):
    return tuple(se.Symbol(f"{prefix}{k}") for k in range(count))


def _vec6(symbols):
    return (tuple(symbols[:3]), tuple(symbols[3:6]))


def _matrix(symbols):
    return tuple(tuple(symbols[3 * r + c] for c in range(3)) for r in range(3))


def _inertia(mass, first, upper) -> composite.SpatialInertia:
    return composite.SpatialInertia(mass, tuple(first), composite._symmetric(upper))


def _flat6(v):
    return [x for part in v for x in ((None,) * 3 if part is None else part)]


def _inertia_entries(i: composite.SpatialInertia, with_mass: bool = True):
    first = (None,) * 3 if i.first_moment is None else i.first_moment
    return ([i.mass] if with_mass else []) + list(first) + [i.rotational[r][c] for r, c in _UPPER]


class _Writer:
    """The lines of one kernel: loops whose bodies are CSE'd stores over named loads."""

    def __init__(self, width: int):
        self.c = CPrinter({})
        self.width = width
        self.lines: list[str] = []

    def say(self, *lines: str) -> None:
        self.lines += [f"    {line}" for line in lines]

    def body(self, loads: dict[str, str], stores, pad: str = "        ") -> set:
        """CSE of ``(lvalue, expression)`` stores, reading the ``loads`` (name: C) they use; those names."""
        exprs = [se.Integer(0) if e is None else se.sympify(e) for _, e in stores]
        temporaries, results = se.cse(exprs)
        used = set()
        for e in [e for _, e in temporaries] + list(results):
            used.update(s.name for s in e.free_symbols)
        memo: dict = {}
        self.lines += [f"{pad}const double {name} = {code};" for name, code in loads.items() if name in used]
        self.lines += [
            f"{pad}const double {t} = {self.c.doprint(to_sympy(e, memo))};" for t, e in temporaries
        ]
        self.lines += [
            f"{pad}{lv} = {self.c.doprint(to_sympy(e, memo))};"
            for (lv, _), e in zip(stores, results, strict=True)
        ]
        return used

    def loop(self, start, stop, loads, stores) -> None:
        """``for (k = start; k < stop; ++k)`` over one body; over every lane it vectorizes."""
        self.say(f"for (k = {start}; k < {stop}; ++k) {{")
        self.body(loads, stores)
        self.say("}")

    def lanes(self, loads, stores) -> None:
        self.loop(0, self.width, loads, stores)


def _lanes(name: str, count: int, index: str = "k", array: str | None = None) -> dict[str, str]:
    """Loads of symbols ``<name>0, <name>1, ...`` from ``array[c][index]`` (the array ``name`` by default)."""
    return {f"{name}{c}": f"{array or name}[{c}][{index}]" for c in range(count)}


def _stores(array: str, values) -> list:
    return [(f"{array}[{c}][k]", x) for c, x in enumerate(values)]


def c_body(robot: Robot, what: str) -> str:
    """The C body of ``mass_matrix`` (``what="mass"``) or the Christoffel ``C`` (``"christoffel"``).

    The body of ``void f(const double *q, [const double *qd,] double *out)``: ``out`` row-major N x N.
    The stages are those of :func:`symne.composite.christoffel_and_mass`, in its order.
    """
    christoffel = what == "christoffel"
    t = LinkTables(robot)
    n, width = t.n, t.width
    w = _Writer(width)
    _declare(w, t, christoffel)
    link = t.link()
    lane = {**t.loads(), "CQ": "cos_q[k]", "SQ": "sin_q[k]", "QK": "q_k[k]"}
    # Each link's rotation from its parent's frame, and its next joint point, in its own frame; an
    # entry that is the same number on every link (a DH rotation's zeros) is that number below.
    rotation = [v for r in link.rotation for v in r]
    to_next = list(link.to_next or (None,) * 3)
    stores = [(f"R[{e}][k]", x) for e, x in enumerate(rotation) if not _is_number(x)]
    w.lanes(lane, stores + [(f"D[{c}][k]", x) for c, x in enumerate(to_next) if not _is_number(x)])
    # Serial: W_k = W_{k-1} R_k^T turns link k's frame into link 1's; P_k = P_{k-1} + W_{k-1} D_{k-1}.
    # The padding lanes stay at rest, with finite values.
    w.say(f"for (k = 0; k < {width}; ++k) {{", *[f"    W[{e}][k] = 0.0;" for e in range(9)])
    w.say(*[f"    P[{c}][k] = 0.0;" for c in range(3)], "}", "W[0][0] = W[4][0] = W[8][0] = 1.0;")
    w_prev, p_prev = _matrix(_symbols("WP", 9)), _symbols("PP", 3)
    r_k = tuple(x if _is_number(x) else se.Symbol(f"RK{e}") for e, x in enumerate(rotation))
    d_prev = tuple(x if _is_number(x) else se.Symbol(f"DP{c}") for c, x in enumerate(to_next))
    world = composite._next_world(w_prev, _matrix(r_k))
    point = vadd(p_prev, matvec(w_prev, d_prev))
    loads = {
        **_lanes("WP", 9, "k - 1", "W"),
        **_lanes("RK", 9, "k", "R"),
        **_lanes("DP", 3, "k - 1", "D"),
        **_lanes("PP", 3, "k - 1", "P"),
    }
    w.loop(1, n, loads, _stores("W", [v for r in world for v in r]) + _stores("P", point))
    # Lanes: S_k, joint k's motion vector about P_1.
    w_k, p_k, s_k = _matrix(_symbols("W", 9)), _symbols("P", 3), _vec6(_symbols("S", 6))
    here = {**lane, **_lanes("W", 9), **_lanes("P", 3)}
    w.lanes(here, _stores("S", _flat6(composite.link_motion(link, w_k, p_k))))
    inertia = composite.link_inertia(link, w_k, p_k)
    per_link = _inertia_entries(inertia)
    if christoffel:
        # Serial: the velocity v_k = v_{k-1} + qd_k S_k (v_0 = qd_0 S_0).
        v_prev, qd_k = _vec6(_symbols("VP", 6)), se.Symbol("QD")
        loads = {
            **{f"VP{c}": f"(k ? V[{c}][k - 1] : 0.0)" for c in range(6)},
            **_lanes("S", 6),
            "QD": "qd[k]",
        }
        w.loop(0, n, loads, _stores("V", _flat6(composite._add6(v_prev, composite._scale6(qd_k, s_k)))))
        w.say("for (c = 0; c < 6; ++c) {", f"    for (k = {n}; k < {width}; ++k) V[c][k] = 0.0;", "}")
        v_k = _vec6(_symbols("V", 6))
        per_link += _inertia_entries(inertia.rate(v_k), with_mass=False) + _flat6(inertia.apply(v_k))
        here = {**here, **_lanes("V", 6)}
    # Lanes: each link's inertia about P_1 (and its rate and momentum); then the subtree sums.
    w.lanes(here, _stores("X", per_link))
    w.say(
        f"for (k = {n - 2}; k >= 0; --k) {{",
        f"    for (c = 0; c < {len(per_link)}; ++c) X[c][k] += X[c][k + 1];",
        "}",
    )
    # Lanes: what row and column m need of the subtree from link m on.
    x = _symbols("X", len(per_link))
    subtree = _inertia(x[0], x[1:4], x[4:10])
    if christoffel:
        rate = _inertia(None, x[10:13], x[13:19])
        vectors = composite.column_vectors(
            s_k, v_k, subtree, rate, _vec6(x[19:25]), exact_constant(Fraction(1, 2))
        )
        values = [v for vector in vectors for v in _flat6(vector)]
    else:
        values = _flat6(subtree.apply(s_k))
    w.lanes(
        {**_lanes("S", 6), **_lanes("X", len(per_link)), **(_lanes("V", 6) if christoffel else {})},
        _stores("F", values),
    )
    _entries_c(w, t, christoffel, s_k)
    return "\n".join(w.lines)


def _declare(w: _Writer, t: LinkTables, christoffel: bool) -> None:
    """The table, the per-lane arrays, the joints' trigonometry (and positions, if a joint slides)."""
    n, width = t.n, t.width
    w.say(
        f"/* Composite bodies over per-link tables, {width // LANES} vector(s) of {LANES} links "
        "(symne/codegen/composite_loops.py). */",
        f"/* Columns: {', '.join(map(_column_name, t.columns))}. */",
        f"static const double T[{max(len(t.columns), 1)}][{width}] = {{",
    )
    for row in t.lanes or [[0.0] * width]:
        w.say(f"    {{{', '.join(map(repr, row))}}},")
    w.say("};")
    if t.turns:
        w.say(f"double cos_q[{width}], sin_q[{width}];")
    if t.nonzero("slide") is not None:
        w.say(f"double q_k[{width}];")
    per_link, columns = (25, 24) if christoffel else (10, 6)
    w.say(
        f"double R[9][{width}], D[3][{width}], W[9][{width}], P[3][{width}], S[6][{width}];",
        f"double X[{per_link}][{width}], F[{columns}][{width}], row[{width}];",
    )
    if christoffel:
        w.say(f"double V[6][{width}];")
    w.say("int i, k, c;")
    if t.turns:  # link 1's rotation is not used (its frame is the reference frame), nor the padding's
        w.say(f"for (k = 0; k < {width}; ++k) {{", "    cos_q[k] = 1.0;", "    sin_q[k] = 0.0;", "}")
        w.say(f"for (k = 1; k < {n}; ++k) {{", "    cos_q[k] = cos(q[k]);", "    sin_q[k] = sin(q[k]);", "}")
    if t.nonzero("slide") is not None:
        w.say(f"for (k = 0; k < {width}; ++k) q_k[k] = k < {n} ? q[k] : 0.0;")


def _entries_c(w: _Writer, t: LinkTables, christoffel: bool, lane_s) -> None:
    """The entries, row i against the lanes j = k: one or two 6-vector dot products each."""
    n = t.n
    row_s = _vec6(_symbols("SI", 6))
    row_loads = {f"SI{c}": f"S[{c}][i]" for c in range(6)}
    if christoffel:
        above, rate_j = _vec6(_symbols("FA", 6)), _vec6(_symbols("FD", 6))
        row_tensor, row_inertia = _vec6(_symbols("GI", 6)), _vec6(_symbols("HI", 6))
        row_loads.update({f"GI{c}": f"F[{6 + c}][i]" for c in range(6)})
        row_loads.update({f"HI{c}": f"F[{12 + c}][i]" for c in range(6)})
        lane_loads = {**_lanes("S", 6), **{f"FA{c}": f"F[{c}][k]" for c in range(6)}}
        lane_loads.update({f"FD{c}": f"F[{18 + c}][k]" for c in range(6)})
        upper = composite.coriolis_entry(0, 0, row_s, above, None, None, None, None)
        lower = composite.coriolis_entry(1, 0, None, None, row_tensor, row_inertia, lane_s, rate_j)
        pick, extra = "row[k] = k >= i ? upper : lower;", set()
    else:  # M is symmetric: M_ij = H_i . S_j on and below the diagonal, H_j . S_i above it
        row_inertia, lane_inertia = _vec6(_symbols("HI", 6)), _vec6(_symbols("F", 6))
        row_loads.update({f"HI{c}": f"F[{c}][i]" for c in range(6)})
        lane_loads = {**_lanes("S", 6), **_lanes("F", 6)}
        lower, upper = composite.mass_entry(row_inertia, lane_s), composite.mass_entry(lane_inertia, row_s)
        rotor, extra = t.nonzero("rotor"), set()  # the reflected rotor inertia, on the diagonal
        if isinstance(rotor, se.Symbol):
            row_loads["RI"], extra = f"T[{t.columns.index(('rotor', ()))}][i]", {"RI"}
        on_diagonal = "RI" if isinstance(rotor, se.Symbol) else f"{rotor}.0"
        diagonal = "" if rotor is None else f" + (k == i ? {on_diagonal} : 0.0)"
        pick = f"row[k] = (k <= i ? lower : upper){diagonal};"
    inner = _Writer(t.width)
    used = inner.body(lane_loads, [("const double upper", upper), ("const double lower", lower)], " " * 12)
    w.say(f"for (i = 0; i < {n}; ++i) {{")
    w.say(*[f"    const double {name} = {code};" for name, code in row_loads.items() if name in used | extra])
    w.say(f"    for (k = 0; k < {t.width}; ++k) {{")
    w.lines += inner.lines
    w.say(f"        {pick}", "    }", f"    for (k = 0; k < {n}; ++k) out[i * {n} + k] = row[k];", "}")


#: Before the kernels.  On x86-64 with glibc and GCC 11 or later each kernel is compiled for three vector
#: levels (AVX-512, AVX2, baseline) and the loader picks the machine's, so a package built at -O1 without
#: -march runs its loops vectorized; there the routines call the kernels.  Elsewhere the loops would run
#: one link at a time, slower than the straight-line code on a sparse arm, so the routines keep that code
#: (``SYMNE_LANE_LOOPS`` = 1 or 0 chooses either way).  Every level does each link's arithmetic in the
#: same order without contraction (the build's -ffp-contract=off holds): the same bits on every machine.
LANES_MACRO = """/* Composite-body kernels (symne/codegen/composite_loops.py): loops across links, compiled
   for each x86-64 vector level where the toolchain can choose one at load time; there the routines
   call them.  Elsewhere the routines keep their straight-line code.  -DSYMNE_LANE_LOOPS=1 or 0 chooses
   either way; -DSYMNE_NO_LANE_CLONES compiles the kernels once, with the build's flags.  Every vector
   level computes the same bits. */
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ >= 11 && defined(__x86_64__) && defined(__GLIBC__) \\
    && !defined(SYMNE_NO_LANE_CLONES)
#define SYMNE_LANES \\
    __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default"), optimize("O3")))
#ifndef SYMNE_LANE_LOOPS
#define SYMNE_LANE_LOOPS 1
#endif
#else
#define SYMNE_LANES
#ifndef SYMNE_LANE_LOOPS
#define SYMNE_LANE_LOOPS 0
#endif
#endif"""


def kernel_name(prefix: str, what: str) -> str:
    return f"{prefix}__composite_{what}"


def c_kernel(robot: Robot, what: str, prefix: str) -> str:
    """The C kernel ``<prefix>__composite_<what>`` (``what``: ``"christoffel"`` or ``"mass"``)."""
    arguments = (
        "const double *q, const double *qd, double *out"
        if what == "christoffel"
        else "const double *q, double *out"
    )
    return f"SYMNE_LANES static void {kernel_name(prefix, what)}({arguments})\n{{\n{c_body(robot, what)}\n}}"


def attach(routine, prefix: str):
    """``routine`` (one of :data:`ROUTINES`) calling its composite-body kernel in C where it vectorizes.

    The routine keeps its expressions: the C prints them for the builds without vector clones
    (:data:`LANES_MACRO`), and every other target prints them as before.
    """
    what = ROUTINES[routine.name]
    call = f"    {kernel_name(prefix, what)}(q, {'qd, ' if what == 'christoffel' else ''}out);"
    return dataclasses.replace(routine, body={"c": call})


def shared_code(robot: Robot, prefix: str, routines) -> dict | None:
    """The C kernels the composite-body ``routines`` call, once each, for the file's shared code."""
    kinds = sorted({ROUTINES[r.name] for r in routines})
    if not kinds:
        return None
    kernels = [c_kernel(robot, what, prefix) for what in kinds]
    return {"c": "\n\n".join([LANES_MACRO, "#if SYMNE_LANE_LOOPS", *kernels, "#endif"]), "numpy": ""}
