"""What a generated routine is: its inputs, its output, and the assignments that compute it.

A :class:`Routine` is plain data, independent of any target language: the
printers turn its expressions into code and the templates lay the code out.
:data:`CATALOGUE` lists every routine a package contains, each
:class:`RoutineSpec` with the docstring every target shares and its own
derivation (``derive``), so adding a routine is one entry;
:func:`build_routines` derives them for one robot.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import symengine as se
import sympy

from ..variants import CHRISTOFFEL
from .christoffel import christoffel_matrix
from .expressions import count_ops, to_sympy
from .terms import ARGUMENTS, SymbolicDynamics, matvec, transpose

CLOSED_FORM = "closed form"
NE_STAR = "NE*"
#: NE*'s N columns evaluated together in spatial vectors (:mod:`symne.composite`).
COMPOSITE = "composite bodies"
#: Where the ``*_christoffel`` routines come from: the recursion with every
#: weight 1/2 (default), or the Lagrangian closed form (the paper's comparison).
CHRISTOFFEL_ROUTES = ("recursion", "closed-form")
#: The closed form's derivation grows fast with N (79 s of CPU for a dense
#: random 7R chain): it is offered up to the paper's N = 7.
CLOSED_FORM_MAX_DOF = 7


@dataclass(frozen=True)
class RoutineSpec:
    """A catalogue entry: what a routine computes, independent of the robot.

    ``output`` is ``"vector"`` (shape ``(N,)``), ``"matrix"`` (``(N, N)``) or
    ``"pair"`` (``(2, N)``: two vectors, one per row).
    ``route`` says how the expressions are derived: :data:`CLOSED_FORM`
    (Lagrangian, printed expanded when CSE is off) or :data:`NE_STAR` (the
    unrolled recursion, always with its intermediate quantities).
    """

    name: str
    summary: str
    description: str
    arguments: tuple[str, ...]
    output: str
    output_description: str
    route: str
    alias: str | None = None  # the routine computing the same function, which this one calls
    variant: str | None = None  # the NE* variant, if not the package's
    #: ``derive(derivation) -> outputs``: the routine's output entries, row-major, from a
    #: :class:`Derivation` (the robot's symbolic terms, shared between routines).  Kept on the
    #: spec, so a routine is one registration: its documentation and its derivation together.
    derive: Callable[[Derivation], list] | None = field(default=None, compare=False, repr=False)


@dataclass(frozen=True)
class Routine:
    """One generated function for one robot.

    Attributes
    ----------
    spec : RoutineSpec
    shape : tuple of int
        Shape of one output (``(N,)``, ``(N, N)`` or ``(2, N)``).
    temporaries : tuple of (sympy.Symbol, sympy.Expr)
        Intermediate assignments, in evaluation order.
    results : tuple of sympy.Expr
        The output entries, row-major, in terms of the arguments and temporaries.
    used_arguments : tuple of str
        The arguments the expressions actually use (a C compiler warns about the others).
    ops_before_cse, ops_after_cse : int
        Operations of the output written out in full, and of the code as emitted
        (see :func:`~symne.codegen.expressions.count_ops`).
    cse : bool
        Whether common subexpressions were eliminated (``False`` only for a raw closed form).
    body : dict of str to str, or None
        The printed body per target of a routine of the looped representation
        (:mod:`symne.codegen.looped`), which has no temporaries or results of its own; or the C
        body alone of a composite-body routine (:mod:`symne.codegen.composite_loops`), whose
        temporaries and results the other targets print.
    """

    spec: RoutineSpec
    shape: tuple[int, ...]
    temporaries: tuple[tuple[sympy.Symbol, sympy.Expr], ...]
    results: tuple[sympy.Expr, ...]
    used_arguments: tuple[str, ...]
    ops_before_cse: int
    ops_after_cse: int
    cse: bool
    body: dict | None = None

    @property
    def name(self) -> str:
        return self.spec.name


def _spec(
    name,
    summary,
    description,
    arguments,
    output,
    output_description,
    route,
    derive=None,
    alias=None,
    variant=None,
):
    if (derive is None) == (alias is None):
        raise ValueError(
            f"routine {name}: expected exactly one of a derivation and an alias (the routine it calls)"
        )
    return RoutineSpec(
        name,
        summary,
        description,
        tuple(arguments),
        output,
        output_description,
        route,
        alias,
        variant,
        derive,
    )


def _flat(matrix) -> list:
    return [x for row in matrix for x in row]


def _passivity_christoffel(d: Derivation) -> list:
    """``M qdd_r + C(q, qd) qd_r + g`` with the closed-form Christoffel ``C``."""
    s = d.dyn.symbols
    return [
        a + b + c
        for a, b, c in zip(
            matvec(d.mass_matrix, s["qdd_r"]), matvec(d.christoffel, s["qd_r"]), d.gravity, strict=True
        )
    ]


_CT_QD = "``C^T(q, qd) qd``, the velocity term of the momentum-observer residual (paper, eq. 6)."

#: Every routine of a generated package, in the order they are emitted.
CATALOGUE: tuple[RoutineSpec, ...] = (
    _spec(
        "mass_matrix",
        "Joint-space inertia matrix ``M(q)``, reflected rotor inertias included.",
        "Column j is the Newton-Euler sweep ``NE_0(q, 0, e_j)``; the matrix is symmetric by construction.",
        ["q"],
        "matrix",
        "M(q)",
        CLOSED_FORM,
        derive=lambda d: _flat(d.mass_matrix),
    ),
    _spec(
        "gravity_torques",
        "Gravity torques ``g(q) = NE_g(q, 0, 0)``.",
        "",
        ["q"],
        "vector",
        "g(q)",
        CLOSED_FORM,
        derive=lambda d: d.gravity,
    ),
    _spec(
        "coriolis_vector",
        "Coriolis and centrifugal torques ``c(q, qd) = NE_0(q, qd, 0)``, one Newton-Euler sweep.",
        "",
        ["q", "qd"],
        "vector",
        "c(q, qd)",
        NE_STAR,
        derive=lambda d: d.dyn.coriolis_vector(),
    ),
    _spec(
        "coriolis_vector_christoffel",
        "Coriolis and centrifugal torques ``c = C(q, qd) qd`` from the Christoffel-symbol closed form.",
        "Equal to ``coriolis_vector``; the Lagrangian route, for comparison.",
        ["q", "qd"],
        "vector",
        "c(q, qd)",
        CLOSED_FORM,
        derive=lambda d: matvec(d.christoffel, d.dyn.symbols["qd"]),
    ),
    _spec(
        "coriolis_matrix_christoffel",
        "Coriolis matrix ``C(q, qd)`` from the Christoffel symbols of ``M(q)``, in closed form.",
        "``C_ij = sum_k 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) qd_k``; ``Mdot = C + C^T``. "
        "In general it differs from ``coriolis_matrix_ne``; ``C qd`` and ``C^T qd`` agree.",
        ["q", "qd"],
        "matrix",
        "C(q, qd)",
        CLOSED_FORM,
        derive=lambda d: _flat(d.christoffel),
    ),
    _spec(
        "coriolis_matrix_ne",
        "Coriolis matrix ``C*(q, qd)`` of the modified Newton-Euler algorithm NE* (paper, eq. 18-19).",
        "Column j is ``NE*_0(q, qd, e_j, 0)``, N sweeps; ``Mdot = C* + C*^T`` for the variant used.",
        ["q", "qd"],
        "matrix",
        "C*(q, qd)",
        NE_STAR,
        derive=lambda d: _flat(d.dyn.coriolis_matrix()),
    ),
    _spec(
        "coriolis_transpose_qd",
        _CT_QD,
        "The O(N) route: ``Mdot qd - c``, with ``Mdot qd`` the derivative of the momentum sweep "
        "``NE_0(q, 0, v)`` along ``qd`` (``v = qd`` held fixed). Holds for every factorization "
        "with ``Mdot = C + C^T``.",
        ["q", "qd"],
        "vector",
        "C^T(q, qd) qd",
        NE_STAR,
        derive=lambda d: d.dyn.coriolis_transpose_qd_dual(),
    ),
    _spec(
        "coriolis_transpose_qd_sweeps",
        _CT_QD,
        "The paper's route (eq. 28): component i is ``qd^T NE*_0(q, qd, e_i, 0)``, N sweeps.",
        ["q", "qd"],
        "vector",
        "C*^T(q, qd) qd",
        NE_STAR,
        derive=lambda d: d.dyn.coriolis_transpose_qd_sweeps(),
    ),
    _spec(
        "coriolis_transpose_qd_christoffel",
        _CT_QD,
        "From the Christoffel-symbol closed form ``C(q, qd)``, for comparison.",
        ["q", "qd"],
        "vector",
        "C^T(q, qd) qd",
        CLOSED_FORM,
        derive=lambda d: matvec(transpose(d.christoffel), d.dyn.symbols["qd"]),
    ),
    _spec(
        "momentum",
        "Generalized momentum ``p = M(q) qd = NE_0(q, 0, qd)`` (paper, eq. 26).",
        "",
        ["q", "qd"],
        "vector",
        "p(q, qd)",
        NE_STAR,
        derive=lambda d: d.dyn.momentum(),
    ),
    _spec(
        "inverse_dynamics",
        "Inverse dynamics ``M(q) qdd + c(q, qd) + g(q) = NE_g(q, qd, qdd)``.",
        "",
        ["q", "qd", "qdd"],
        "vector",
        "joint torques",
        NE_STAR,
        derive=lambda d: d.dyn.inverse_dynamics(),
    ),
    _spec(
        "passivity_torque",
        "Passivity-based control torque ``M qdd_r + C*(q, qd) qd_r + g`` in one NE* sweep (paper, eq. 25).",
        "``NE*_g(q, qd, qd_r, qdd_r)``; add the PD terms ``K_P e + K_D de`` of eq. (8) yourself.",
        ["q", "qd", "qd_r", "qdd_r"],
        "vector",
        "joint torques",
        NE_STAR,
        derive=lambda d: d.dyn.passivity_torque(),
    ),
    _spec(
        "passivity_torque_christoffel",
        "Passivity-based control torque ``M qdd_r + C(q, qd) qd_r + g`` with the Christoffel ``C``.",
        "The Lagrangian route to eq. (8), for comparison; it differs from ``passivity_torque`` "
        "wherever ``C`` differs from ``C*``.",
        ["q", "qd", "qd_r", "qdd_r"],
        "vector",
        "joint torques",
        CLOSED_FORM,
        derive=_passivity_christoffel,
    ),
    _spec(
        "observer_terms",
        "The momentum observer's terms ``p = M(q) qd`` and ``beta = C^T(q, qd) qd - g(q)`` in one call.",
        "The residual (paper, eq. 6) compares ``p`` with the integral of ``u + beta``. ``p`` is "
        "``momentum``, and ``beta`` is ``coriolis_transpose_qd`` (the O(N) route) minus "
        "``gravity_torques``, derived together so that what their sweeps share is computed once.",
        ["q", "qd"],
        "pair",
        "[p, beta]: row 0 p = M qd, row 1 beta = C^T qd - g",
        NE_STAR,
        derive=lambda d: [x for part in d.dyn.observer_terms() for x in part],
    ),
)

_SAME = "the same function for every factorization with ``Mdot = C + C^T``, generated once"

#: The ``*_christoffel`` routines derived by the recursion (``christoffel="recursion"``).
BY_RECURSION = {
    spec.name: spec
    for spec in (
        _spec(
            "coriolis_vector_christoffel",
            "Coriolis and centrifugal torques ``c = C(q, qd) qd`` with the Christoffel ``C``.",
            f"``c`` is {_SAME}: this calls ``coriolis_vector``.",
            ["q", "qd"],
            "vector",
            "c(q, qd)",
            NE_STAR,
            alias="coriolis_vector",
        ),
        _spec(
            "coriolis_matrix_christoffel",
            "Coriolis matrix ``C(q, qd)`` of the Christoffel symbols of ``M(q)``, by the NE* recursion.",
            "Column j is ``NE*_0(q, qd, e_j, 0)`` with every bit weighted 1/2 (variant ``christoffel``, "
            "the average of 0001 and 1110), N sweeps: skew-consistent and torsion-free, hence equal to "
            "``C_ij = sum_k 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) qd_k`` (proved by symne verify).",
            ["q", "qd"],
            "matrix",
            "C(q, qd)",
            NE_STAR,
            derive=lambda d: _flat(d.dyn.coriolis_matrix(variant=CHRISTOFFEL)),
            variant=str(CHRISTOFFEL),
        ),
        _spec(
            "coriolis_transpose_qd_christoffel",
            _CT_QD,
            f"``C^T qd = Mdot qd - c`` is {_SAME}: this calls ``coriolis_transpose_qd``.",
            ["q", "qd"],
            "vector",
            "C^T(q, qd) qd",
            NE_STAR,
            alias="coriolis_transpose_qd",
        ),
        _spec(
            "passivity_torque_christoffel",
            "Passivity-based control torque ``M qdd_r + C(q, qd) qd_r + g`` with the Christoffel ``C``.",
            "``NE*_g(q, qd, qd_r, qdd_r)`` with every bit weighted 1/2 (variant ``christoffel``), one "
            "sweep; torsion-free, the choice of Wensing and Slotine (2023).",
            ["q", "qd", "qd_r", "qdd_r"],
            "vector",
            "joint torques",
            NE_STAR,
            derive=lambda d: d.dyn.passivity_torque(variant=CHRISTOFFEL),
            variant=str(CHRISTOFFEL),
        ),
    )
}


#: The N-sweep matrices that composite bodies compute in O(N) 6x6 work plus a dot product or two per
#: entry (:mod:`symne.composite`); chosen per robot by ``representation`` (see
#: :func:`symne.codegen.looped.composite_names`).
BY_COMPOSITE = {
    spec.name: spec
    for spec in (
        _spec(
            "mass_matrix",
            "Joint-space inertia matrix ``M(q)``, reflected rotor inertias included.",
            "By composite bodies: ``M_ij = S_i . IC_i S_j`` for ``i >= j``, with ``S`` the joints' motion "
            "vectors and ``IC_i`` the inertia of the links from ``i`` on, in the first link's frame (the "
            "same function as the N sweeps ``NE_0(q, 0, e_j)``).",
            ["q"],
            "matrix",
            "M(q)",
            COMPOSITE,
            derive=lambda d: _flat(d.dyn.composite_matrices()[1]),
        ),
        _spec(
            "coriolis_matrix_christoffel",
            "Coriolis matrix ``C(q, qd)`` of the Christoffel symbols of ``M(q)``, by the NE* recursion.",
            "The N columns ``NE*_0(q, qd, e_j, 0)`` with every bit weighted 1/2 (variant ``christoffel``), "
            "evaluated together by composite bodies: ``C_ij = S_i . (BC_m S_j + IC_m (v_j x S_j))``, "
            "``m = max(i, j)``, with the subtree sums of the links' inertias and Coriolis tensors "
            "(symne.composite; Pinocchio's computeCoriolisMatrix computes the same).",
            ["q", "qd"],
            "matrix",
            "C(q, qd)",
            COMPOSITE,
            derive=lambda d: _flat(d.dyn.composite_matrices()[0]),
            variant=str(CHRISTOFFEL),
        ),
    )
}


def composite_spec(name: str) -> RoutineSpec:
    """The composite-body spec of routine ``name``: one of :data:`BY_COMPOSITE`, or ``coriolis_matrix_ne``
    of a package whose variant is the Christoffel one."""
    if name == "coriolis_matrix_ne":
        base = BY_COMPOSITE["coriolis_matrix_christoffel"]
        return RoutineSpec(
            name,
            "Coriolis matrix ``C*(q, qd)`` of the package's variant (``christoffel``), by composite bodies.",
            base.description,
            base.arguments,
            base.output,
            "C*(q, qd)",
            COMPOSITE,
            derive=base.derive,
        )
    return BY_COMPOSITE[name]


def catalogue(christoffel: str = "recursion") -> tuple[RoutineSpec, ...]:
    """:data:`CATALOGUE` with the ``*_christoffel`` routines from ``christoffel``'s route."""
    if christoffel not in CHRISTOFFEL_ROUTES:
        raise ValueError(f"christoffel: expected one of {', '.join(CHRISTOFFEL_ROUTES)}, got {christoffel!r}")
    if christoffel == "closed-form":
        return CATALOGUE
    return tuple(BY_RECURSION.get(spec.name, spec) for spec in CATALOGUE)


#: Shape of one output of each kind of routine, for N joints.
OUTPUT_SHAPES = {"vector": lambda n: (n,), "matrix": lambda n: (n, n), "pair": lambda n: (2, n)}

#: Names of the routines, in catalogue order.
ROUTINE_NAMES = tuple(spec.name for spec in CATALOGUE)


def argument_description(name: str) -> str:
    return ARGUMENTS[name]


class Derivation:
    """The symbolic terms of one robot, each derived at most once: what a spec's ``derive`` reads.

    ``dyn`` is the :class:`~symne.codegen.terms.SymbolicDynamics` (its ``symbols`` and sweeps);
    the properties are the terms several routines share, and :meth:`get` caches any other.
    """

    def __init__(self, dynamics: SymbolicDynamics):
        self.dyn = dynamics
        self._cache: dict[str, object] = {}

    def get(self, key: str, make: Callable[[], object]):
        if key not in self._cache:
            self._cache[key] = make()
        return self._cache[key]

    @property
    def mass_matrix(self):
        return self.get("M", self.dyn.mass_matrix)

    @property
    def gravity(self):
        return self.get("g", self.dyn.gravity_torques)

    @property
    def christoffel(self):
        s = self.dyn.symbols
        return self.get("C", lambda: christoffel_matrix(self.mass_matrix, s["q"], s["qd"]))


def _share_repeated(outputs: Sequence[se.Basic]) -> tuple[list[tuple[se.Symbol, se.Basic]], list[se.Basic]]:
    """Without CSE, still evaluate an expression that fills several entries (``M_ij = M_ji``) once."""
    seen: dict[se.Basic, int] = {}
    for e in outputs:
        if not isinstance(e, (se.Number, se.Symbol)):
            seen[e] = seen.get(e, 0) + 1
    names: dict[se.Basic, se.Symbol] = {}
    temporaries = []
    for e in outputs:  # in output order: deterministic names
        if seen.get(e, 0) > 1 and e not in names:
            names[e] = se.Symbol(f"e{len(names)}")
            temporaries.append((names[e], e))
    return temporaries, [names.get(e, e) for e in outputs]


def _without_dead(temporaries, results):
    """Drop temporaries nothing uses: symengine's CSE leaves one behind when a larger one absorbs it."""
    needed = set()
    for e in results:
        needed.update(e.free_symbols)
    kept = []
    for symbol, e in reversed(temporaries):  # each temporary uses only earlier ones
        if symbol in needed:
            kept.append((symbol, e))
            needed.update(e.free_symbols)
    return kept[::-1]


#: No statement sums more terms than this: Python's compiler recurses once per
#: ``+`` and fails on the tens of thousands of terms of a raw closed form.
MAX_TERMS = 64


def _split_long_sums(temporaries, results):
    """Write every sum of more than :data:`MAX_TERMS` terms as a chain of partial sums.

    The partial sums are new temporaries ``s0, s1, ...`` placed just before
    their first use; the arithmetic is the same.
    """
    names = (se.Symbol(f"s{k}") for k in itertools.count())

    def split(e, out):
        if not isinstance(e, se.Add) or len(e.args) <= MAX_TERMS:
            return e
        terms = list(e.args)
        partial = []
        for start in range(0, len(terms) - MAX_TERMS, MAX_TERMS):
            name = next(names)
            out.append((name, se.Add(*partial, *terms[start : start + MAX_TERMS])))
            partial = [name]
        rest = terms[(len(terms) - 1) // MAX_TERMS * MAX_TERMS :]
        return se.Add(*partial, *rest)

    new_temporaries = []
    for symbol, e in temporaries:
        new_temporaries.append((symbol, split(e, new_temporaries)))
    tail = []
    new_results = [split(e, tail) for e in results]
    return new_temporaries + tail, new_results


def _parts(outputs, groups):
    start = 0
    for size in groups:
        yield outputs[start : start + size]
        start += size


def _cse_groups(outputs, groups):
    """``se.cse`` of each group of consecutive outputs on its own, temporaries renamed to stay distinct.

    symengine's CSE of several large sweeps together can take minutes on a dense arm (observer_terms of
    a 7-joint URDF arm, for the reason in build_routine) where each sweep alone takes a tenth of a second.
    """
    temporaries, results = [], []
    for part in _parts(outputs, groups):
        part_temps, part_results = se.cse(part)
        rename = {t: se.Symbol(f"x{len(temporaries) + k}") for k, (t, _) in enumerate(part_temps)}
        temporaries += [(rename[t], e.xreplace(rename)) for t, e in part_temps]
        results += [e.xreplace(rename) for e in part_results]
    return temporaries, results


def build_routine(
    spec: RoutineSpec, outputs: Sequence[se.Basic], n: int, cse: bool, groups: Sequence[int] | None = None
) -> Routine:
    """CSE (or expansion, for a raw closed form), operation counts and conversion for the printers.

    ``groups``, sizes of consecutive runs of ``outputs``, eliminates common subexpressions within each
    run only (faster to derive, some sharing lost); by default across all outputs.
    """
    outputs = [se.sympify(e) for e in outputs]
    # The NE* routines keep their intermediate quantities either way: without
    # them the unrolled recursion would be a (much larger) closed form again.
    eliminate = cse or spec.route != CLOSED_FORM
    if not eliminate:
        outputs = [se.expand(e) for e in outputs]
    # Count each group apart too: expressions equal in structure but built apart (the dual sweep's real
    # part and the momentum sweep) compare node by node over their whole tree when they meet in one memo.
    before = sum(count_ops(part) for part in _parts(outputs, groups or [len(outputs)]))
    if eliminate:
        temporaries, results = se.cse(outputs) if groups is None else _cse_groups(outputs, groups)
        temporaries = _without_dead(temporaries, results)
    else:
        temporaries, results = _share_repeated(outputs)
    temporaries, results = _split_long_sums(temporaries, results)
    after = count_ops([e for _, e in temporaries] + list(results))
    memo: dict = {}
    used = set()
    for e in [e for _, e in temporaries] + list(results):
        used.update(s.name.rsplit("_", 1)[0] for s in e.free_symbols)
    return Routine(
        spec=spec,
        shape=OUTPUT_SHAPES[spec.output](n),
        temporaries=tuple((sympy.Symbol(t.name), to_sympy(e, memo)) for t, e in temporaries),
        results=tuple(to_sympy(e, memo) for e in results),
        used_arguments=tuple(a for a in spec.arguments if a in used),
        ops_before_cse=before,
        ops_after_cse=after,
        cse=eliminate,
    )


def _alias(spec: RoutineSpec, target: Routine) -> Routine:
    """A routine that calls ``target``: no code of its own, ``target``'s operation counts."""
    return dataclasses.replace(target, spec=spec, temporaries=(), results=())


def build_routines(
    dynamics: SymbolicDynamics,
    cse: bool = True,
    names: Sequence[str] = ROUTINE_NAMES,
    progress=None,
    christoffel: str = "recursion",
    composite: frozenset = frozenset(),
) -> list[Routine]:
    """Derive every routine of ``names`` for the robot of ``dynamics``.

    ``progress``, if given, is called with each routine's name before it is built.
    ``christoffel`` chooses the route of the ``*_christoffel`` routines
    (:data:`CHRISTOFFEL_ROUTES`); the routines of ``composite`` are derived by
    composite bodies (:func:`composite_spec`).  A routine that computes the same
    function as another in the package (an alias) calls it, and its target is built too.
    """
    derivation = Derivation(dynamics)
    by_name = {spec.name: spec for spec in catalogue(christoffel)}
    by_name.update({name: composite_spec(name) for name in composite})
    built: dict[str, Routine] = {}

    def build(name):
        if name not in built:
            spec = by_name[name]
            if spec.alias:
                built[name] = _alias(spec, build(spec.alias))
            else:
                if progress is not None:
                    progress(name)
                built[name] = build_routine(spec, spec.derive(derivation), dynamics.n, cse)
        return built[name]

    for name in names:
        build(name)
    # In catalogue order; an alias's target is part of the package.
    return [built[spec.name] for spec in catalogue(christoffel) if spec.name in built]
