"""Generated code for large N: loops over per-link constant tables, each loop body one link of NE*.

Unrolled routines (:mod:`symne.codegen.routines`) write every link's arithmetic out, with the robot's
numbers folded in.  Their size grows with N (N^2 for the N-sweep matrices), and so do code generation
and the compiler's time; from about N = 8 the unrolled ``C*`` no longer fits the instruction cache.
Here each routine is instead a few loops over the links, and each loop body is *one generic link* of
the one recursion: :func:`symne.recursion.forward_step` and :func:`~symne.recursion.backward_step`
run on symengine symbols, the link's constants (the rotation parts ``r_const, r_cos, r_sin``, axis,
``to_next``, ``next_to_com``, mass, inertia, rotor) being table entries read by index, and
:func:`symne.link_terms.link_terms` builds the link's rotation from them as it does for every scalar
type.  The body is CSE'd and printed once, whatever N; the numbers live in a table.

An entry that is the same 0, 1 or -1 for every link (a standard-DH rotation's structural zeros, an
absent rotor) is that number in the body rather than a table entry, so the body keeps the sparsity
the chain has.  A chain of several joint kinds (:mod:`symne.joints`: revolute, prismatic, helical)
gets one body per kind, chosen by a per-link kind table; the body reads the kind's motion subspace
``(spin, slide)`` as the recursion does (a helical joint's pitch is a table entry).

The matrices that take N sweeps (``C*``, the Christoffel ``C``, ``M``) share what does not depend on
the column: one pass computes every link's rotation (and, for ``C``, its angular velocity ``w``);
column ``j`` then runs the recursion from link ``j`` on only (``qd_a = e_j`` or ``qdd = e_j`` leaves
every earlier link at rest), and below link ``j`` only transports the wrench to the base (the same
:func:`~symne.recursion.backward_step`, with the link's own terms exactly zero).

:func:`looped_routines` builds the routines of :data:`symne.codegen.routines.CATALOGUE` this way;
:func:`representation` says which representation a package of a given size gets.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import symengine as se

from ..algebra import dot, matvec
from ..dual import Dual, eps_part, lift_joints, real_part
from ..joints import KINDS
from ..link_terms import JointConstants, chain_constants, link_terms
from ..model import Robot
from ..recursion import LinkTerms, backward_step, forward_step, variant_pairs
from ..variants import CHRISTOFFEL, Variant
from .expressions import count_ops, to_sympy
from .printers import BatchNumPyPrinter, CPrinter
from .terms import SymbolicDynamics, exact_constant

#: ``representation="auto"`` writes every routine as loops from this many joints on.
LOOPED_FROM_DOF = 8
#: ... and the routines that take N sweeps from this many joints on, in a dense chain.
LOOPED_MATRICES_FROM_DOF = 6
#: A chain is dense when its links have on average at least this many of their 45 constants other
#: than 0 and +-1 (a dense 7-joint URDF arm: 43; a random DH chain: 30; the LWR-III's DH table: 5).
#: Unrolled code folds the trivial constants and the rest into the arithmetic; a loop cannot.
DENSE_CONSTANTS = 20
#: The routines that take N sweeps.
MATRICES = frozenset(
    {"mass_matrix", "coriolis_matrix_ne", "coriolis_matrix_christoffel", "coriolis_transpose_qd_sweeps"}
)
REPRESENTATIONS = ("auto", "unrolled", "looped", "composite")
#: A joint kind's number in the per-link kind table: its place in :data:`symne.joints.KINDS`.
KIND_LIST = tuple(KINDS.values())
KIND_CODES = {k.name: code for code, k in enumerate(KIND_LIST)}
_KIND_LEGEND = ", ".join(f"{code} {k.name}" for code, k in enumerate(KIND_LIST))


def composite_names(choice: str, robot: Robot, christoffel: str = "recursion", variant="0001") -> frozenset:
    """The N-sweep matrices a package of ``robot`` derives by composite bodies (:mod:`symne.composite`).

    They are ``mass_matrix`` and the Christoffel ``C`` (``coriolis_matrix_christoffel`` on the
    recursion's route, and ``coriolis_matrix_ne`` when the package's variant is ``christoffel``).
    ``"composite"``: those; ``"unrolled"`` and ``"looped"``: none (N sweeps).  ``"auto"``: each one
    whose composite-body form has fewer operations after CSE than its N sweeps
    (:func:`composite_is_smaller`), and every one from :data:`LOOPED_FROM_DOF` joints on.
    """
    if choice not in REPRESENTATIONS:
        raise ValueError(f"representation: expected one of {', '.join(REPRESENTATIONS)}, got {choice!r}")
    if choice in ("unrolled", "looped"):
        return frozenset()
    wins = {"mass_matrix", "christoffel"} if choice == "composite" else composite_is_smaller(robot)
    names = set()
    if "mass_matrix" in wins:
        names.add("mass_matrix")
    if "christoffel" in wins:
        if christoffel == "recursion":
            names.add("coriolis_matrix_christoffel")
        if Variant(variant) == CHRISTOFFEL:
            names.add("coriolis_matrix_ne")
    return frozenset(names)


@lru_cache(maxsize=32)
def composite_is_smaller(robot: Robot) -> frozenset:
    """Which of ``"mass_matrix"`` and ``"christoffel"`` take fewer operations by composite bodies.

    From :data:`LOOPED_FROM_DOF` joints on, both (the N sweeps would be loops, which do N^2 link
    steps at run time).  Below, both forms are derived and CSE'd and the smaller one wins (0.2 s of
    CPU for a dense 7-joint arm, benchmarks/results/composite-ops.txt), and the same robot always
    gives the same choice.  The sweeps of
    a sparse DH table fold so many zeros that they stay smaller (lwr3: 1 695 operations against
    2 442 for the Christoffel ``C``, 661 against 816 for ``M``); in the first link's frame composite
    bodies win on dense and most real arms (a dense 7-joint URDF arm: 4 022 against 7 813; the panda:
    2 514 against 4 481).
    """
    if robot.dof >= LOOPED_FROM_DOF:
        return frozenset({"mass_matrix", "christoffel"})
    dyn = SymbolicDynamics(robot)
    c, m = dyn.composite_matrices()
    forms = {
        "mass_matrix": (m, dyn.mass_matrix()),
        "christoffel": (c, dyn.coriolis_matrix(variant=CHRISTOFFEL)),
    }
    return frozenset(name for name, (ours, sweeps) in forms.items() if _cse_ops(ours) < _cse_ops(sweeps))


def _cse_ops(matrix) -> int:
    temporaries, results = se.cse([x for row in matrix for x in row])
    return count_ops([e for _, e in temporaries] + list(results))


def looped_names(choice: str, robot: Robot, christoffel: str = "recursion", variant="0001") -> frozenset:
    """The routines a package of ``robot`` writes as loops, for ``representation=choice``.

    ``"unrolled"`` and ``"composite"``: none; ``"looped"``: all.  ``"auto"`` chooses by size,
    deterministically: all from :data:`LOOPED_FROM_DOF` joints on; the N-sweep :data:`MATRICES` from
    :data:`LOOPED_MATRICES_FROM_DOF` joints on in a dense chain (:data:`DENSE_CONSTANTS`); none
    below; never those derived by composite bodies (:func:`composite_names`).  The closed-form
    Christoffel routines (``christoffel="closed-form"``, N <= 7) are expressions by nature and stay
    unrolled.
    """
    from .routines import BY_RECURSION, ROUTINE_NAMES

    composite = composite_names(choice, robot, christoffel, variant)
    candidates = frozenset(ROUTINE_NAMES) - (
        frozenset(BY_RECURSION) if christoffel != "recursion" else frozenset()
    )
    if choice in ("unrolled", "composite"):
        return frozenset()
    if choice == "looped":
        return candidates
    if robot.dof >= LOOPED_FROM_DOF:
        return candidates - composite
    if robot.dof >= LOOPED_MATRICES_FROM_DOF and _dense(robot):
        return (candidates & MATRICES) - composite
    return frozenset()


def _dense(robot: Robot) -> bool:
    constants = chain_constants(robot)
    trivial = (0.0, 1.0, -1.0)
    count = sum(1 for jc in constants for _, _, x in _entries(jc) if x not in trivial)
    return count >= DENSE_CONSTANTS * len(constants)


# --- the generic link -------------------------------------------------------------------------------

_VECTORS = ("axis", "to_next", "next_to_com")
_MATRICES = ("r_const", "r_cos", "r_sin")
_INERTIA = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))


def _identity(x):
    return x


def _entries(jc: JointConstants, weights: bool = False):
    """``(field, index, value)`` of every constant of one joint, in table order.

    ``weights`` adds the joint's motion-subspace weights ``spin`` and ``slide``, for a body that serves
    every joint kind at once (:mod:`.composite_loops`); the looped bodies are one per kind instead.
    """
    for name in _MATRICES:
        m = getattr(jc, name)
        for r in range(3):
            for c in range(3):
                yield name, (r, c), float(m[r][c])
    for name in _VECTORS:
        v = getattr(jc, name)
        for k in range(3):
            yield name, (k,), float(v[k])
    yield "mass", (), float(jc.mass)
    for r, c in _INERTIA:
        yield "inertia", (r, c), float(jc.inertia[r][c])
    yield "rotor", (), float(jc.rotor)
    # A pitched (helical) joint's slide per radian; 0 elsewhere, so chains without one fold it away.
    yield "pitch", (), float(jc.slide) if jc.kind.pitched else 0.0
    if weights:
        yield "spin", (), float(jc.spin or 0)
        yield "slide", (), float(jc.slide or 0)


class Tables:
    """The per-link constants of a chain: which entries vary (a table column each), and their values.

    ``columns`` names the entries that are table columns; an entry equal to the same 0, 1 or -1 on
    every link is folded into the body as that number.  ``kinds`` is each link's joint kind as its
    index in :data:`symne.joints.KINDS` (0 revolute, 1 prismatic, 2 helical).
    """

    def __init__(self, robot: Robot, weights: bool = False):
        constants = chain_constants(robot)
        self.n = len(constants)
        per_link = [list(_entries(jc, weights)) for jc in constants]
        self.keys = [(name, index) for name, index, _ in per_link[0]]
        self.fixed: dict = {}
        self.columns: list = []
        for k, key in enumerate(self.keys):
            values = {row[k][2] for row in per_link}
            only = values.pop() if len(values) == 1 else None
            if only is not None and only in (0.0, 1.0, -1.0):
                self.fixed[key] = int(only)
            else:
                self.columns.append(key)
        col = {key: c for c, key in enumerate(self.columns)}
        self.values = [[row[self.keys.index(key)][2] for key in self.columns] for row in per_link]
        self.kinds = [KIND_CODES[jc.kind.name] for jc in constants]
        self._col = col

    def entry(self, name: str, index: tuple = ()):
        """The symbol ``T<column>`` of a link's entry ``name[index]``, or the number it folds to."""
        key = (name, index)
        if key in self.fixed:
            return self.fixed[key]
        return se.Symbol(f"T{self._col[key]}")

    def symbolic(self, kind: int | None) -> JointConstants:
        """A joint of kind ``kind`` whose constants are the table's symbols ``T<column>`` (or the folded
        numbers); its ``(spin, slide)`` are the kind's recursion weights, the pitch a table entry.

        ``kind=None``, of a table made with ``weights``: a joint of every kind at once, turning and
        sliding by the table's ``spin`` and ``slide`` (it turns, so link_terms builds its rotation
        from the cos and sin parts, which a chain of joints that only slide has at 0).
        """
        entry = self.entry
        if kind is None:
            joint_kind, spin, slide = KINDS["helical"], entry("spin", ()), entry("slide", ())
        else:
            joint_kind = KIND_LIST[kind]
            spin, slide = joint_kind.weights(entry("pitch", ()))

        def mat(name):
            return tuple(tuple(entry(name, (r, c)) for c in range(3)) for r in range(3))

        inertia = [[None] * 3 for _ in range(3)]
        for r, c in _INERTIA:
            inertia[r][c] = inertia[c][r] = entry("inertia", (r, c))
        return JointConstants(
            kind=joint_kind,
            spin=spin,
            slide=slide,
            r_const=mat("r_const"),
            r_cos=mat("r_cos"),
            r_sin=mat("r_sin"),
            axis=tuple(entry("axis", (k,)) for k in range(3)),
            to_next=tuple(entry("to_next", (k,)) for k in range(3)),
            next_to_com=tuple(entry("next_to_com", (k,)) for k in range(3)),
            to_com=None,  # link_terms sums to_next + next_to_com itself
            mass=entry("mass", ()),
            inertia=tuple(tuple(row) for row in inertia),
            rotor=entry("rotor", ()),
        )

    @property
    def kinds_present(self) -> list[int]:
        return sorted(set(self.kinds))


# --- loop bodies ------------------------------------------------------------------------------------


@dataclass
class Body:
    """One loop body: read ``loads``, compute, write ``stores``.

    ``loads`` are ``(symbol name, place)``; ``stores`` are ``(place, expression)``; a place is a
    key of the kernel's :class:`Place` table (an array slot or a loop-carried variable).
    """

    loads: list
    temporaries: list
    stores: list
    ops: int
    ops_before: int = 0


def _vec(prefix):
    return tuple(se.Symbol(f"{prefix}{k}") for k in range(3))


def _mat(prefix):
    return tuple(tuple(se.Symbol(f"{prefix}{3 * r + c}") for c in range(3)) for r in range(3))


def _flat(m):
    return [x for row in m for x in row]


def _expr(x):
    return se.Integer(0) if x is None else se.sympify(x)


@dataclass
class _Raw:
    """A body before CSE: what it reads and the expressions it stores."""

    loads: list
    stores: list


def _body(loads, stores) -> _Raw:
    unique = list(dict.fromkeys(loads))  # qd_a = qd loads the same slot under the same name twice
    return _Raw(unique, [(p, _expr(e)) for p, e in stores])


#: Places that are not arrays of the kernel: arguments, the joint's trigonometry, the output.
_INPUTS = ("arg", "cos", "sin", "q")


def _live(raws) -> set:
    """The arrays and carried variables some live store feeds: stores to anything else are dead."""
    needed = {p[0] for r in raws for _, p in r.loads if p[0] not in _INPUTS}
    while True:
        read = set()
        for r in raws:
            symbols = set()
            for p, e in r.stores:
                if p[0] == "out" or p[0] in needed:
                    symbols.update(x.name for x in e.free_symbols)
            read.update(p[0] for name, p in r.loads if name in symbols and p[0] not in _INPUTS)
        if read == needed:
            return needed
        needed = read


def _compile(raw: _Raw, live: set) -> Body:
    """CSE of the live stores; loads the body does not use are dropped."""
    stores = [(p, e) for p, e in raw.stores if p[0] == "out" or p[0] in live]
    places = [p for p, _ in stores]
    exprs = [e for _, e in stores]
    temporaries, results = se.cse(exprs)
    used = set()
    for e in [e for _, e in temporaries] + list(results):
        used.update(s.name for s in e.free_symbols)
    memo: dict = {}
    return Body(
        loads=[(name, place) for name, place in raw.loads if name in used],
        temporaries=[(t.name, to_sympy(e, memo)) for t, e in temporaries],
        stores=[(p, to_sympy(e, memo)) for p, e in zip(places, results, strict=True)],
        ops=count_ops([e for _, e in temporaries] + list(results)),
        ops_before=count_ops(exprs),
    )


def _vec_loads(symbols, place, row):
    return [(s.name, (place, row, k)) for k, s in enumerate(symbols)]


def _vec_stores(place, row, values):
    values = (None, None, None) if values is None else values
    return [((place, row, k), v) for k, v in enumerate(values)]


class _Link:
    """The generic link of each kind: its link terms on symbols, with ``cos q_i``, ``sin q_i`` as loads."""

    def __init__(self, tables: Tables, kind: int, dual_velocity=None):
        self.kind = kind
        self.q, self.c, self.s = se.Symbol("qi"), se.Symbol("ci"), se.Symbol("si")
        jc = tables.symbolic(kind)
        self.joint_kind = jc.kind
        q, c, s = [self.q], [self.c], [self.s]
        if dual_velocity is not None:
            q, c, s = lift_joints(q, c, s, [dual_velocity])
        self.terms = link_terms((jc,), q, c, s, convert=_identity)[0]

    def joint_loads(self):
        loads = []
        if self.joint_kind.turns:
            loads += [("ci", ("cos", "i")), ("si", ("sin", "i"))]
        if self.joint_kind.slides:
            loads.append(("qi", ("q", "i")))
        return loads

    def with_rotation(self, rotation):
        return dataclasses.replace(self.terms, rotation=rotation)


# --- kernels ----------------------------------------------------------------------------------------


@dataclass
class Kernel:
    """A generated function of the looped representation.

    ``arguments`` are the joint vectors it reads; ``size`` the length of its ``out``;
    ``program`` a list of statements: ``("arrays", {name: rows x width})``,
    ``("loop", var, start, stop, step, {kind: Body})`` or ``("body", {kind: Body}, link index)``.
    ``ops`` counts the arithmetic it executes for the robot (each body's operations times its trips).
    """

    name: str
    arguments: tuple
    size: int
    program: list
    ops: int = 0
    ops_before: int = 0


def _joint(name, arguments, i="i"):
    """The symbol of joint vector ``name`` at link ``i``, its load, or None when absent."""
    if name is None:
        return None, []
    sym = se.Symbol(f"{name}_i")
    return sym, [(sym.name, ("arg", name, i))]


def _per_kind(tables, make):
    return {kind: make(kind) for kind in tables.kinds_present}


def sweep_kernel(tables, name, qd, qd_a, qdd, variant, gravity=None) -> Kernel:
    """One NE* sweep ``NE*(q, qd, qd_a, qdd)`` (arguments named, or None for zero): ``out = u``.

    ``qd_a == qd`` shares the velocity (one ``w`` carried); ``gravity`` is the base acceleration.
    """
    v = Variant(variant)
    pair = variant_pairs(v, exact_constant)
    n = tables.n
    shared = qd_a == qd
    w_in, wa_in, dw_in, acc_in = _vec("wp"), _vec("wap"), _vec("dwp"), _vec("accp")
    wa_in = w_in if shared else wa_in
    arguments = tuple(a for a in dict.fromkeys([qd, qd_a, qdd]) if a is not None)

    def forward(kind):
        link = _Link(tables, kind)
        qd_i, l1 = _joint(qd, arguments)
        qd_a_i, l2 = _joint(qd_a, arguments)
        qdd_i, l3 = _joint(qdd, arguments)
        if shared:
            qd_a_i = qd_i
        w = w_in if qd is not None else None
        wa = wa_in if qd_a is not None else None
        w_o, wa_o, dw_o, acc_o, acc_com = forward_step(
            link.terms, v, pair, w, wa, dw_in, acc_in, qd_i, qd_a_i, qdd_i
        )
        loads = link.joint_loads() + l1 + l2 + l3
        loads += (
            _vec_loads(w_in, "w", "carry")
            + _vec_loads(dw_in, "dw", "carry")
            + _vec_loads(acc_in, "acc", "carry")
        )
        if not shared:
            loads += _vec_loads(wa_in, "wa", "carry")
        stores = [(("R", "i + 1", k), x) for k, x in enumerate(_flat(link.terms.rotation))]
        stores += _vec_stores("W", "i", w_o) + _vec_stores("DW", "i", dw_o) + _vec_stores("AC", "i", acc_com)
        if not shared:
            stores += _vec_stores("WA", "i", wa_o)
        stores += _vec_stores("w", "carry", w_o) + _vec_stores("dw", "carry", dw_o)
        stores += _vec_stores("acc", "carry", acc_o)
        if not shared:
            stores += _vec_stores("wa", "carry", wa_o)
        return _body(loads, stores)

    def backward(kind):
        link = _Link(tables, kind)
        qdd_i, l3 = _joint(qdd, arguments)
        nxt, f_in, tau_in = _mat("Rn"), _vec("fp"), _vec("taup")
        w, wa, alpha, acc_com = _vec("wl"), _vec("wal"), _vec("al"), _vec("acl")
        loads = link.joint_loads() + l3 + [(f"Rn{k}", ("R", "i + 2", k)) for k in range(9)]
        loads += _vec_loads(f_in, "f", "carry") + _vec_loads(tau_in, "tau", "carry")
        loads += _vec_loads(w, "W", "i") + _vec_loads(alpha, "DW", "i") + _vec_loads(acc_com, "AC", "i")
        loads += _vec_loads(wa, "W" if shared else "WA", "i")
        wl = w if qd is not None else None
        wal = wa if qd_a is not None else None
        f, tau, u = backward_step(
            link.with_rotation(_mat("Rl")), v, pair, nxt, f_in, tau_in, wl, wal, alpha, acc_com, qdd_i
        )
        stores = _vec_stores("f", "carry", f) + _vec_stores("tau", "carry", tau) + [(("out", "i"), u)]
        return _body(loads, stores)

    base = [None if g is None else g for g in (gravity or (None, None, None))]
    program = [
        ("arrays", {"R": (n + 2, 9), "W": (n, 3), "WA": (n, 3), "DW": (n, 3), "AC": (n, 3)}),
        ("carry", {"w": (0, 0, 0), "wa": (0, 0, 0), "dw": (0, 0, 0), "acc": tuple(base)}),
        ("zero", ("R", n + 1)),
        ("loop", "i", 0, n, 1, _per_kind(tables, forward)),
        ("carry", {"f": (0, 0, 0), "tau": (0, 0, 0)}),
        ("loop", "i", n - 1, -1, -1, _per_kind(tables, backward)),
    ]
    return _finish(Kernel(name, arguments, n, program), tables)


#: What the column pass keeps of each link in the common (base) frame, and its width.
_WORLD = {"axis": 3, "to_next": 3, "next_to_com": 3, "to_com": 3, "inertia": 6}


def _world_link(kind: int, tables: Tables) -> LinkTerms:
    """The generic link in the common frame: its vectors and inertia loaded from the column pass."""
    jc = tables.symbolic(kind)
    sym = {name: [se.Symbol(f"L{name}{k}") for k in range(width)] for name, width in _WORLD.items()}
    a, b, c, d, e, f = sym["inertia"]
    return LinkTerms(
        rotation=None,  # every link in one frame: the recursion's common-frame formulation
        axis=tuple(sym["axis"]),
        spin=jc.spin,
        slide=jc.slide,
        to_next=tuple(sym["to_next"]),
        next_to_com=tuple(sym["next_to_com"]),
        to_com=tuple(sym["to_com"]),
        mass=jc.mass,
        inertia=((a, b, c), (b, d, e), (c, e, f)),
        rotor=jc.rotor,
    )


def _world_loads():
    out, offset = [], 0
    for name, width in _WORLD.items():
        out += [(f"L{name}{k}", ("L", "i", offset + k)) for k in range(width)]
        offset += width
    return out


def _to_world(frame, link: LinkTerms):
    """The link's vectors and inertia turned by ``frame`` (link frame to base frame), in ``_WORLD`` order."""

    def turn(v):
        return list(matvec(frame, v)) if v is not None else [None] * 3

    rows = [matvec(frame, row) for row in link.inertia]  # (I E^T)^T = E I, by rows of I (symmetric)
    e_i = [[row[k] for row in rows] for k in range(3)]  # (E I)[k][.]
    inertia = [dot(e_i[r], frame[c]) for r, c in _INERTIA]  # (E I E^T)[r][c]
    return turn(link.axis) + turn(link.to_next) + turn(link.next_to_com) + turn(link.to_com) + inertia


def column_kernel(tables, name, variant, mass: bool = False) -> Kernel:
    """``C*(q, qd)`` of ``variant`` (or ``M(q)`` with ``mass``), N sweeps sharing the column-free part.

    Column ``j`` is ``NE*_0(q, qd, e_j, 0)`` (``NE_0(q, 0, e_j)`` for ``M``).  One pass over the links
    computes what no column changes: each link's frame in the base frame, its vectors and inertia
    turned into that frame and (for ``C``) its angular velocity ``w``.  The columns then run the
    recursion in that one common frame (``rotation=None``), so no column rotates anything.  Links before
    ``j`` are at rest in column ``j``, so its forward recursion starts at link ``j``; below ``j`` its
    backward recursion only carries the wrench down.  ``M`` needs rows ``i >= j`` only (symmetric).
    """
    v = Variant(variant)
    pair = variant_pairs(v, exact_constant)
    n = tables.n
    w_in, wa_in, dw_in, acc_in = _vec("wp"), _vec("wap"), _vec("dwp"), _vec("accp")
    arguments = () if mass else ("qd",)
    one = se.Integer(1)
    width = sum(_WORLD.values())
    meaning: dict = {}

    def shared(kind):
        link = _Link(tables, kind)
        parent = _mat("Ep")
        # frame i -> base: E_i = E_{i-1} R_i^T (R_i maps the parent's frame into link i's)
        rot = link.terms.rotation
        frame = tuple(tuple(dot(parent[r], rot[c]) for c in range(3)) for r in range(3))
        loads = link.joint_loads() + [(f"Ep{k}", ("E", "i", k)) for k in range(9)]
        stores = [(("E", "i + 1", k), x) for k, x in enumerate(_flat(frame))]
        world = _to_world(frame, link.terms)
        stores += [(("L", "i", k), x) for k, x in enumerate(world)]
        # What a column body's symbols of link i are, in this body's terms (for the hoisting below).
        names = [name for name, _ in _world_loads()]
        meaning[kind] = {se.Symbol(name): _expr(x) for name, x in zip(names, world, strict=True)}
        if not mass:
            qd_i, l1 = _joint("qd", arguments)
            wl = _world_link(kind, tables)
            wl = dataclasses.replace(wl, axis=tuple(world[:3]))
            w = forward_step(wl, v, pair, w_in, None, None, None, qd_i, None, None)[0]
            loads += l1 + _vec_loads(w_in, "W", "i")
            stores += _vec_stores("W", "i + 1", w)
            meaning[kind].update({s: _expr(x) for s, x in zip(_vec("wl"), w, strict=True)})
        return _body(loads, stores)

    def forward(kind, first):
        wl = _world_link(kind, tables)
        loads = _world_loads()
        if mass:
            qd_i, qd_a_i, qdd_i, w = None, None, one if first else None, None
            dw, acc, wa = (None, None, None) if first else (dw_in, acc_in, None)
        else:
            qd_i, l1 = _joint("qd", arguments)
            loads += l1 + _vec_loads(w_in, "W", "i")
            w, qdd_i, qd_a_i = w_in, None, one if first else None
            dw, acc, wa = (None, None, None) if first else (dw_in, acc_in, wa_in)
        if not first:
            loads += _vec_loads(dw_in, "dw", "carry") + _vec_loads(acc_in, "acc", "carry")
            if not mass:
                loads += _vec_loads(wa_in, "wa", "carry")
        _, wa_o, dw_o, acc_o, acc_com = forward_step(wl, v, pair, w, wa, dw, acc, qd_i, qd_a_i, qdd_i)
        stores = _vec_stores("DW", "i", dw_o) + _vec_stores("AC", "i", acc_com)
        stores += _vec_stores("dw", "carry", dw_o) + _vec_stores("acc", "carry", acc_o)
        if not mass:
            stores += _vec_stores("WA", "i", wa_o) + _vec_stores("wa", "carry", wa_o)
        return _body(loads, stores)

    def backward(kind, active, diagonal=False):
        wl = _world_link(kind, tables)
        f_in, tau_in = _vec("fp"), _vec("taup")
        loads = _world_loads() + _vec_loads(f_in, "f", "carry") + _vec_loads(tau_in, "tau", "carry")
        w = wa = alpha = acc_com = None
        if active:
            w_l, wa_l, al, acl = _vec("wl"), _vec("wal"), _vec("al"), _vec("acl")
            loads += _vec_loads(al, "DW", "i") + _vec_loads(acl, "AC", "i")
            alpha, acc_com = al, acl
            if not mass:
                loads += _vec_loads(w_l, "W", "i + 1") + _vec_loads(wa_l, "WA", "i")
                w, wa = w_l, wa_l
        qdd_i = one if diagonal else None
        f, tau, u = backward_step(wl, v, pair, None, f_in, tau_in, w, wa, alpha, acc_com, qdd_i)
        stores = _vec_stores("f", "carry", f) + _vec_stores("tau", "carry", tau)
        stores += [(("out", "i", "j"), u)]
        if mass:
            stores += [(("out", "j", "i"), u)]
        return _body(loads, stores)

    k = _per_kind
    arrays = {"E": (n + 1, 9), "L": (n, width), "DW": (n, 3), "AC": (n, 3)}
    if not mass:
        arrays.update({"W": (n + 1, 3), "WA": (n, 3)})
    carried = (
        {"dw": (0, 0, 0), "acc": (0, 0, 0)} if mass else {"dw": (0, 0, 0), "acc": (0, 0, 0), "wa": (0, 0, 0)}
    )
    column = [
        ("carry", carried),
        ("body", "j", k(tables, lambda kind: forward(kind, True))),
        ("loop", "i", "j + 1", n, 1, k(tables, lambda kind: forward(kind, False))),
        ("carry", {"f": (0, 0, 0), "tau": (0, 0, 0)}),
    ]
    if mass:
        column += [
            ("loop", "i", n - 1, "j", -1, k(tables, lambda kind: backward(kind, True))),
            ("body", "j", k(tables, lambda kind: backward(kind, True, diagonal=True))),
        ]
    else:
        column += [
            ("loop", "i", n - 1, "j - 1", -1, k(tables, lambda kind: backward(kind, True))),
            ("loop", "i", "j - 1", -1, -1, k(tables, lambda kind: backward(kind, False))),
        ]
    first_pass = k(tables, shared)
    hoisted = _hoist(first_pass, [st[-1] for st in column if st[0] in ("loop", "body")], meaning)
    if hoisted:
        arrays["H"] = (n, hoisted)
    program = [
        ("arrays", arrays),
        ("identity", ("E", 0)),
        *([("zero", ("W", 0))] if not mass else []),
        ("loop", "i", 0, n, 1, first_pass),
        ("loop", "j", 0, n, 1, column),
    ]
    return _finish(Kernel(name, arguments, n * n, program), tables)


#: Loads a column body may hoist: what depends on the link and on ``q, qd`` but not on the column.
_INVARIANT_PLACES = ("L", "W", "arg", "q")


def _hoist(first_pass: dict, column_bodies: list, meaning: dict) -> int:
    """Move what the column bodies compute from column-free values alone into the first pass.

    In every column body (per joint kind), each largest subexpression whose symbols are all
    column-free (the link's constants and vectors in the common frame, its ``w``, ``qd_i``) becomes
    a load of ``H[i][k]``, and the first pass stores ``H[i][k]``, computed from its own expressions
    (``meaning``).  Sums and products keep their column-dependent terms and factors in the body.
    The arithmetic is the same, moved: it is done once per link instead of once per column.
    Returns the width of ``H`` (0: nothing to hoist).
    """
    width = 0
    for kind, raw_first in first_pass.items():
        hoister = _Hoister()
        for bodies in column_bodies:
            hoister.rewrite(bodies[kind])
        subs = meaning[kind]
        raw_first.stores += [(("H", "i", k), e.xreplace(subs)) for k, e in enumerate(hoister.table)]
        width = max(width, len(hoister.table))
    return width


class _Hoister:
    """The hoisted expressions of one joint kind's column bodies, each named ``H<k>`` once."""

    def __init__(self):
        self.table: dict = {}  # expression -> its H symbol, in order of first use

    def name_of(self, e) -> se.Symbol:
        if e not in self.table:
            self.table[e] = se.Symbol(f"H{len(self.table)}")
        return self.table[e]

    def rewrite(self, raw: _Raw) -> None:
        self.free = {name for name, place in raw.loads if place[0] in _INVARIANT_PLACES}
        self.memo: dict = {}
        raw.stores = [(p, self.rebuild(e)) for p, e in raw.stores]
        used = set()
        for _, e in raw.stores:
            used.update(x.name for x in e.free_symbols)
        raw.loads = [(n, p) for n, p in raw.loads if n in used or p[0] not in _INVARIANT_PLACES]
        raw.loads += [(h.name, ("H", "i", int(h.name[1:]))) for h in self.table.values() if h.name in used]

    def invariant(self, e) -> bool:
        if e not in self.memo:
            if isinstance(e, se.Symbol):
                self.memo[e] = e.name in self.free or e.name.startswith("T")
            else:
                self.memo[e] = all(self.invariant(a) for a in e.args)
        return self.memo[e]

    def rebuild(self, e):
        if isinstance(e, (se.Symbol, se.Number)):
            return e
        if self.invariant(e):
            return self.name_of(e)
        if not isinstance(e, (se.Add, se.Mul)):
            return e.func(*[self.rebuild(a) for a in e.args])
        # A sum or product: its column-free terms (factors) together become one hoisted value.
        fixed = [a for a in e.args if self.invariant(a)]
        rest = [self.rebuild(a) for a in e.args if not self.invariant(a)]
        op = se.Add if isinstance(e, se.Add) else se.Mul
        others = [a for a in fixed if not isinstance(a, se.Number)]
        if len(others) > 1 or (others and len(fixed) > len(others)):
            fixed = [self.name_of(op(*fixed))]
        elif others:
            fixed = [self.rebuild(others[0])]
        return op(*fixed, *rest)


def dual_momentum_kernel(tables, name) -> Kernel:
    """``NE_0(q, 0, qd)`` on dual numbers along ``qd``: ``out[:N] = M qd``, ``out[N:] = Mdot qd``.

    The link terms are :func:`~symne.link_terms.link_terms` of the generic link on dual ``cos q_i``,
    ``sin q_i`` (:func:`symne.dual.lift_joints`); every carried quantity has a real and an ``eps`` part.
    """
    v = Variant("0001")
    pair = variant_pairs(v, exact_constant)
    n = tables.n
    qd_sym = se.Symbol("qd_i")

    def dvec(prefix):
        return tuple(Dual(se.Symbol(f"{prefix}{k}"), se.Symbol(f"{prefix}e{k}")) for k in range(3))

    def dloads(vec, place, row):
        out = []
        for k, d in enumerate(vec):
            out += [(d.re.name, (place, row, k)), (d.eps.name, (place, row, 3 + k))]
        return out

    def dstores(place, row, values):
        values = (None, None, None) if values is None else values
        out = []
        for k, x in enumerate(values):
            out += [((place, row, k), None if x is None else real_part(x))]
            out += [((place, row, 3 + k), None if x is None else eps_part(x))]
        return out

    def dmat_rows(rotation):
        return [real_part(x) for x in _flat(rotation)] + [eps_part(x) for x in _flat(rotation)]

    def forward(kind):
        link = _Link(tables, kind, dual_velocity=qd_sym)
        dw_in, acc_in = dvec("dwp"), dvec("accp")
        loads = link.joint_loads() + [("qd_i", ("arg", "qd", "i"))]
        loads += dloads(dw_in, "dw", "carry") + dloads(acc_in, "acc", "carry")
        _, _, dw_o, acc_o, acc_com = forward_step(
            link.terms, v, pair, None, None, dw_in, acc_in, None, None, qd_sym
        )
        stores = [(("R", "i + 1", k), x) for k, x in enumerate(dmat_rows(link.terms.rotation))]
        stores += dstores("DW", "i", dw_o) + dstores("AC", "i", acc_com)
        stores += dstores("dw", "carry", dw_o) + dstores("acc", "carry", acc_o)
        return _body(loads, stores)

    def backward(kind):
        link = _Link(tables, kind, dual_velocity=qd_sym)
        f_in, tau_in, alpha, acc_com = dvec("fp"), dvec("taup"), dvec("al"), dvec("acl")
        nxt = tuple(
            tuple(Dual(se.Symbol(f"Rn{3 * r + c}"), se.Symbol(f"Rn{9 + 3 * r + c}")) for c in range(3))
            for r in range(3)
        )
        loads = link.joint_loads() + [("qd_i", ("arg", "qd", "i"))]
        loads += [(f"Rn{k}", ("R", "i + 2", k)) for k in range(18)]
        loads += dloads(f_in, "f", "carry") + dloads(tau_in, "tau", "carry")
        loads += dloads(alpha, "DW", "i") + dloads(acc_com, "AC", "i")
        f, tau, u = backward_step(link.terms, v, pair, nxt, f_in, tau_in, None, None, alpha, acc_com, qd_sym)
        stores = dstores("f", "carry", f) + dstores("tau", "carry", tau)
        stores += [(("out", "i"), None if u is None else real_part(u))]
        stores += [(("out", f"{n} + i"), None if u is None else eps_part(u))]
        return _body(loads, stores)

    program = [
        ("arrays", {"R": (n + 2, 18), "DW": (n, 6), "AC": (n, 6)}),
        ("carry", {"dw": (0,) * 6, "acc": (0,) * 6}),
        ("zero", ("R", n + 1)),
        ("loop", "i", 0, n, 1, _per_kind(tables, forward)),
        ("carry", {"f": (0,) * 6, "tau": (0,) * 6}),
        ("loop", "i", n - 1, -1, -1, _per_kind(tables, backward)),
    ]
    return _finish(Kernel(name, ("qd",), 2 * n, program), tables)


def _raws(program):
    for st in program:
        if st[0] == "loop" and isinstance(st[5], list):
            yield from _raws(st[5])
        elif st[0] in ("loop", "body"):
            yield from st[-1].values()


def _pruned(program, live):
    """The program with every body CSE'd over its live stores, and no array or carry nothing reads."""
    out = []
    for st in program:
        op = st[0]
        if op in ("arrays", "carry"):
            kept = {name: spec for name, spec in st[1].items() if name in live}
            if kept:
                out.append((op, kept))
        elif op in ("zero", "identity"):
            if st[1][0] in live:
                out.append(st)
        elif op == "loop" and isinstance(st[5], list):
            out.append((*st[:5], _pruned(st[5], live)))
        else:
            out.append((*st[:-1], {kind: _compile(raw, live) for kind, raw in st[-1].items()}))
    return out


def _finish(kernel: Kernel, tables: Tables) -> Kernel:
    """Prune and CSE the bodies; count the operations the kernel executes: each body's, times its trips."""
    n, kinds = tables.n, tables.kinds
    kernel.program = _pruned(kernel.program, _live(list(_raws(kernel.program))))

    def visit(program, columns, field):
        ops = 0
        for st in program:
            if st[0] == "loop":
                _, _, start, stop, step, inner = st
                if isinstance(inner, list):
                    ops += visit(inner, range(n), field)
                    continue
                for j in columns:
                    a = eval(str(start), {"j": j})  # noqa: S307 - the loop bounds written above
                    b = eval(str(stop), {"j": j})  # noqa: S307
                    ops += sum(getattr(inner[kinds[i]], field) for i in range(a, b, step))
            elif st[0] == "body":
                ops += sum(getattr(st[2][kinds[j]], field) for j in columns)
        return ops

    kernel.ops = visit(kernel.program, [0], "ops")
    kernel.ops_before = visit(kernel.program, [0], "ops_before")
    return kernel


# --- the routines -----------------------------------------------------------------------------------


@dataclass(frozen=True)
class LoopedPackage:
    """The looped representation of one robot's package: tables, kernels and each routine's glue."""

    tables: Tables
    kernels: tuple
    glue: dict  # routine name -> (kernels called, combination)


def kernels_for(robot: Robot, variant, names: Sequence[str]):
    """The kernels the routines ``names`` call, and per routine how its output combines them."""
    tables = Tables(robot)
    variant = Variant(variant)
    g = tuple(None if x == 0 else -float(x) for x in robot.gravity)
    made: dict[str, Kernel] = {}

    def kernel(key):
        if key not in made:
            make = {
                "mass": lambda: column_kernel(tables, "mass", "0001", mass=True),
                "gravity": lambda: sweep_kernel(tables, "gravity", None, None, None, "0001", gravity=g),
                "c": lambda: sweep_kernel(tables, "c", "qd", "qd", None, "0001"),
                "cstar": lambda: column_kernel(tables, "cstar", variant),
                "cchr": lambda: column_kernel(tables, "cchr", CHRISTOFFEL),
                "dual": lambda: dual_momentum_kernel(tables, "dual"),
                "momentum": lambda: sweep_kernel(tables, "momentum", None, None, "qd", "0001"),
                "id": lambda: sweep_kernel(tables, "id", "qd", "qd", "qdd", "0001", gravity=g),
                "pt": lambda: sweep_kernel(tables, "pt", "qd", "qd_r", "qdd_r", variant, gravity=g),
                "ptchr": lambda: sweep_kernel(tables, "ptchr", "qd", "qd_r", "qdd_r", CHRISTOFFEL, gravity=g),
            }[key]
            made[key] = make()
        return made[key]

    # routine -> (kernels, how the output is formed from them)
    recipes = {
        "mass_matrix": (["mass"], "copy"),
        "gravity_torques": (["gravity"], "copy"),
        "coriolis_vector": (["c"], "copy"),
        "coriolis_matrix_christoffel": (["cchr"], "copy"),
        "coriolis_matrix_ne": (["cstar"], "copy"),
        "coriolis_transpose_qd": (["dual", "c"], "ctqd"),
        "coriolis_transpose_qd_sweeps": (["cstar"], "transpose_qd"),
        "momentum": (["momentum"], "copy"),
        "inverse_dynamics": (["id"], "copy"),
        "passivity_torque": (["pt"], "copy"),
        "passivity_torque_christoffel": (["ptchr"], "copy"),
        "observer_terms": (["dual", "c", "gravity"], "observer"),
    }
    glue = {}
    for name in names:
        if name in recipes:
            keys, how = recipes[name]
            glue[name] = ([kernel(k) for k in keys], how)
    return tables, list(made.values()), glue


# --- printing ---------------------------------------------------------------------------------------


class _Emit:
    """Prints kernels in C or NumPy; ``target`` is ``"c"`` or ``"numpy"``."""

    def __init__(self, target: str, prefix: str, n: int, tables: Tables):
        self.target, self.prefix, self.n, self.tables = target, prefix, n, tables
        self.printer = CPrinter({}) if target == "c" else BatchNumPyPrinter({})
        self.mixed = len(tables.kinds_present) > 1
        self.widths: dict = {}

    # places -----------------------------------------------------------------------------------------
    def place(self, p):
        c = self.target == "c"
        kind = p[0]
        if kind == "arg":
            _, name, i = p
            return f"{name}[{i}]" if c else f"{name}[..., {i}]"
        if kind in ("cos", "sin", "q"):
            i = p[1]
            if kind == "q":
                return f"q[{i}]" if c else f"q[..., {i}]"
            return f"{kind}(q[{i}])" if c else f"numpy.{kind}(q[..., {i}])"
        if kind == "out":
            if len(p) == 3:
                return f"out[({p[1]}) * {self.n} + {p[2]}]" if c else f"out[..., {p[1]}, {p[2]}]"
            return f"out[{p[1]}]" if c else f"out[..., {p[1]}]"
        name, row, k = p
        if row == "carry":
            return f"{name}_{k}"
        return f"{name}[{row}][{k}]"

    def table(self, column):
        return f"{self.prefix}_T[i][{column}]" if self.target == "c" else f"_T[i][{column}]"

    # statements -------------------------------------------------------------------------------------
    def body(self, body: Body, pad: str) -> list[str]:
        """A loop body over link ``i``: table entries and loads, temporaries, stores."""
        c = self.target == "c"
        lines = []
        used = set()
        for _, e in body.temporaries:
            used.update(s.name for s in e.free_symbols)
        for _, e in body.stores:
            used.update(s.name for s in e.free_symbols)
        for col in range(len(self.tables.columns)):
            if f"T{col}" in used:
                lines.append(self._assign(pad, f"T{col}", self.table(col)))
        for name, place in body.loads:
            lines.append(self._assign(pad, name, self.place(place)))
        for name, e in body.temporaries:
            lines.append(self._assign(pad, name, self.printer.doprint(e)))
        for place, e in body.stores:
            lines.append(f"{pad}{self.place(place)} = {self.printer.doprint(e)}{';' if c else ''}")
        return lines

    def _assign(self, pad, name, code):
        return f"{pad}const double {name} = {code};" if self.target == "c" else f"{pad}{name} = {code}"

    def bodies(self, bodies: dict, pad: str) -> list[str]:
        """The body of link ``i``'s joint kind (one body when the chain has one kind)."""
        c = self.target == "c"
        if not self.mixed:
            return self.body(next(iter(bodies.values())), pad)
        kind_table = f"{self.prefix}_KIND" if c else "_KIND"
        lines = []
        for n_kind, (kind, body) in enumerate(sorted(bodies.items())):
            cond = f"{kind_table}[i] == {kind}"
            if c:
                lines.append(f"{pad}{'if' if n_kind == 0 else '} else if'} ({cond}) {{")
            else:
                lines.append(f"{pad}{'if' if n_kind == 0 else 'elif'} {cond}:")
            lines += self.body(body, pad + "    ")
        if c:
            lines.append(f"{pad}}}")
        return lines

    def program(self, program, pad: str) -> list[str]:
        c = self.target == "c"
        lines = []
        for st in program:
            op = st[0]
            if op == "arrays":
                for name, (rows, width) in st[1].items():
                    self.widths[name] = width
                    if c:
                        lines.append(f"{pad}double {name}[{rows}][{width}];")
                    else:
                        lines.append(f"{pad}{name} = [[0.0] * {width} for _ in range({rows})]")
            elif op == "zero":
                name, row = st[1]
                width = self.widths[name]
                if c:
                    lines.append(f"{pad}memset({name}[{row}], 0, sizeof {name}[{row}]);")
                else:
                    lines.append(f"{pad}{name}[{row}] = [0.0] * {width}")
            elif op == "identity":
                name, row = st[1]
                for k in range(9):
                    value = "1.0" if k in (0, 4, 8) else "0.0"
                    lines.append(f"{pad}{name}[{row}][{k}] = {value}{';' if c else ''}")
            elif op == "carry":
                for name, values in st[1].items():
                    for k, x in enumerate(values):
                        value = repr(float(0 if x is None else x))
                        lines.append(f"{pad}{'double ' if c else ''}{name}_{k} = {value}{';' if c else ''}")
            elif op == "body":
                _, index, bodies = st
                if c:
                    lines += [
                        f"{pad}i = {index};",
                        f"{pad}{{",
                        *self.bodies(bodies, pad + "    "),
                        f"{pad}}}",
                    ]
                else:
                    lines += [f"{pad}i = {index}", *self.bodies(bodies, pad)]
            elif op == "loop":
                _, var, start, stop, step, inner = st
                if c:
                    cmp = "<" if step > 0 else ">"
                    inc = f"++{var}" if step > 0 else f"--{var}"
                    lines.append(f"{pad}for ({var} = {start}; {var} {cmp} {stop}; {inc}) {{")
                else:
                    rng = f"range({start}, {stop})" if step > 0 else f"range({start}, {stop}, -1)"
                    lines.append(f"{pad}for {var} in {rng}:")
                if isinstance(inner, list):
                    lines += self.program(inner, pad + "    ")
                else:
                    lines += self.bodies(inner, pad + "    ")
                if c:
                    lines.append(f"{pad}}}")
        return lines

    # kernels ----------------------------------------------------------------------------------------
    def kernel(self, k: Kernel) -> list[str]:
        c = self.target == "c"
        args = ["q", *k.arguments]
        uses_j = any(st[0] == "loop" and st[1] == "j" for st in k.program)
        if c:
            params = ", ".join(f"const double *{a}" for a in args)
            head = [f"static void {self.prefix}__{k.name}({params}, double *out)", "{"]
            head.append("    int i, j;" if uses_j else "    int i;")
            return head + self.program(k.program, "    ") + ["}"]
        head = [f"def _k_{k.name}({', '.join(args)}, out):"]
        return head + self.program(k.program, "    ")

    def call(self, k: Kernel, out: str) -> str:
        args = ", ".join(["q", *k.arguments, out])
        return f"{self.prefix}__{k.name}({args});" if self.target == "c" else f"_k_{k.name}({args})"

    def glue(self, kernels, how: str, pad: str) -> list[str]:
        """A routine's body: call its kernels and combine their outputs (the same in both targets)."""
        n, c = self.n, self.target == "c"
        call = self.call
        if how == "copy":
            return [pad + call(kernels[0], "out")]
        if c:
            if how == "ctqd":
                return [
                    f"{pad}double d[{2 * n}], c[{n}];",
                    f"{pad}int k;",
                    pad + call(kernels[0], "d"),
                    pad + call(kernels[1], "c"),
                    f"{pad}for (k = 0; k < {n}; ++k) {{",
                    f"{pad}    out[k] = d[{n} + k] - c[k];",
                    f"{pad}}}",
                ]
            if how == "transpose_qd":
                return [
                    f"{pad}double m[{n * n}];",
                    f"{pad}int a, b;",
                    pad + call(kernels[0], "m"),
                    f"{pad}for (a = 0; a < {n}; ++a) {{",
                    f"{pad}    double s = 0.0;",
                    f"{pad}    for (b = 0; b < {n}; ++b) {{",
                    f"{pad}        s += m[b * {n} + a] * qd[b];",
                    f"{pad}    }}",
                    f"{pad}    out[a] = s;",
                    f"{pad}}}",
                ]
            if how == "observer":
                return [
                    f"{pad}double d[{2 * n}], c[{n}], g[{n}];",
                    f"{pad}int k;",
                    pad + call(kernels[0], "d"),
                    pad + call(kernels[1], "c"),
                    pad + call(kernels[2], "g"),
                    f"{pad}for (k = 0; k < {n}; ++k) {{",
                    f"{pad}    out[k] = d[k];",
                    f"{pad}    out[{n} + k] = (d[{n} + k] - c[k]) - g[k];",
                    f"{pad}}}",
                ]
        else:
            batch = "out.shape[:-2]" if how == "observer" else "out.shape[:-1]"
            if how == "ctqd":
                return [
                    f"{pad}d = numpy.empty({batch} + ({2 * n},))",
                    f"{pad}c = numpy.empty(out.shape)",
                    pad + call(kernels[0], "d"),
                    pad + call(kernels[1], "c"),
                    f"{pad}out[...] = d[..., {n}:] - c",
                ]
            if how == "transpose_qd":
                return [
                    f"{pad}m = numpy.empty(out.shape + ({n},))",
                    pad + call(kernels[0], "m"),
                    f'{pad}out[...] = numpy.einsum("...ki,...k->...i", m, qd)',
                ]
            if how == "observer":
                return [
                    f"{pad}d = numpy.empty({batch} + ({2 * n},))",
                    f"{pad}c = numpy.empty({batch} + ({n},))",
                    f"{pad}g = numpy.empty({batch} + ({n},))",
                    pad + call(kernels[0], "d"),
                    pad + call(kernels[1], "c"),
                    pad + call(kernels[2], "g"),
                    f"{pad}out[..., 0, :] = d[..., :{n}]",
                    f"{pad}out[..., 1, :] = (d[..., {n}:] - c) - g",
                ]
        raise ValueError(how)

    def preamble(self, kernels) -> str:
        """The tables and the kernels, once per file."""
        c = self.target == "c"
        t = self.tables
        lines = []
        if c:
            lines.append(
                "/* Per-link constants of the looped representation (see symne/codegen/looped.py): */"
            )
            lines.append(f"/* columns {', '.join(_column_name(k) for k in t.columns)}. */")
            lines.append(f"static const double {self.prefix}_T[{t.n}][{max(len(t.columns), 1)}] = {{")
            for row in t.values:
                lines.append("    {" + ", ".join(repr(x) for x in row or [0.0]) + "},")
            lines.append("};")
            if self.mixed:
                kinds = ", ".join(str(k) for k in t.kinds)
                lines.append(f"/* Joint kind per link: {_KIND_LEGEND}. */")
                lines.append(f"static const unsigned char {self.prefix}_KIND[{t.n}] = {{{kinds}}};")
        else:
            lines.append("# Per-link constants of the looped representation (see symne/codegen/looped.py):")
            lines.append(f"# columns {', '.join(_column_name(k) for k in t.columns)}.")
            lines.append("_T = (")
            for row in t.values:
                lines.append(
                    "    (" + ", ".join(repr(x) for x in row) + ("," if len(row) == 1 else "") + "),"
                )
            lines.append(")")
            if self.mixed:
                lines.append(f"# Joint kind per link: {_KIND_LEGEND}.")
                lines.append(f"_KIND = ({', '.join(str(k) for k in t.kinds)},)")
        for k in kernels:
            lines.append("")
            if not c:
                lines.append("")
            lines += self.kernel(k)
        return "\n".join(lines) + "\n"


def _column_name(key) -> str:
    name, index = key
    return name + "".join(f"[{i}]" for i in index)


# --- the routines of a looped package ---------------------------------------------------------------


def looped_routines(robot: Robot, variant, specs, progress=None):
    """The routines ``specs`` of ``robot`` in the looped representation, and the files' shared code.

    Returns ``(routines, code)``: each :class:`~symne.codegen.routines.Routine` carries its printed
    body per target in ``body`` (no temporaries or results of its own); ``code[target]`` is the
    tables and kernels every body calls.  An alias spec (``*_christoffel`` that calls another
    routine) becomes an alias routine as in the unrolled package.
    """
    from .routines import OUTPUT_SHAPES, Routine

    specs = list(specs)
    own = [s for s in specs if not s.alias]
    if progress is not None:
        for s in own:
            progress(s.name)
    tables, kernels, glue = kernels_for(robot, variant, [s.name for s in own])
    n = robot.dof
    emit = {t: _Emit(t, _prefix(robot), n, tables) for t in ("c", "numpy")}
    built = {}
    for spec in own:
        ks, how = glue[spec.name]
        body = {t: "\n".join(e.glue(ks, how, "    ")) for t, e in emit.items()}
        built[spec.name] = Routine(
            spec=dataclasses.replace(spec, description=(spec.description + " " + _LOOPED_NOTE).strip()),
            shape=OUTPUT_SHAPES[spec.output](n),
            temporaries=(),
            results=(),
            used_arguments=tuple(spec.arguments),
            ops_before_cse=sum(k.ops_before for k in ks),
            ops_after_cse=sum(k.ops for k in ks),
            cse=True,
            body=body,
        )
    for spec in specs:
        if spec.alias:
            built[spec.name] = dataclasses.replace(built[spec.alias], spec=spec, body=None)
    code = {t: e.preamble(kernels) for t, e in emit.items()}
    return [built[s.name] for s in specs], code


_LOOPED_NOTE = "Written as loops over per-link constant tables (symne/codegen/looped.py)."


def _prefix(robot: Robot) -> str:
    from .render import identifier

    return identifier(robot.name)
