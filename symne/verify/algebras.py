"""The scalar worlds the verification runs the one recursion in: the exact ones.

Each algebra supplies the values of a formulation's variables, converts exact
rational constants into its scalars, and does the few matrix and vector steps
the checks need (:mod:`symne.verify.checks`), then judges each residual:

* :class:`PolyAlgebra` -- exact multivariate polynomials (python-flint, or
  SymPy's sparse rings as an independent second polynomial library).  A residual is
  judged by comparing its normal form with zero: a proof.
* :class:`RationalAlgebra` -- exact rationals at given values (certificates).
* :class:`~symne.verify.prime_field.PrimeFieldAlgebra` -- random values in
  prime fields, vectorised (the exact engine).
* :class:`~symne.verify.degrees.DegreeAlgebra` -- degree bounds only, for the
  exact engine's Schwartz-Zippel statement.

All four satisfy :class:`Algebra`, the protocol of what the formulations
(:mod:`~symne.verify.world`, :mod:`~symne.verify.dh`,
:mod:`~symne.verify.robot_chain`), the recursion (through ``const``) and the
checks call on them; a test holds each class to it.

Variables come as :class:`Var` specs.  A ``cos``/``sin`` pair shares a
``pair`` key and satisfies ``cos^2 + sin^2 = 1``: polynomials are reduced
modulo those relations, field values are drawn on the circle.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, Protocol, runtime_checkable

# Larger polynomials than this are abbreviated in witnesses (whole terms kept, the rest counted).
_DESCRIBE_CHARS = 2000


def abbreviate(text: str, limit: int = _DESCRIBE_CHARS) -> str:
    """A printed polynomial cut after whole terms: ``"2*a*b - c + ... (15 more terms)"``.

    Printed polynomials (python-flint and SymPy alike) separate their terms by
    ``" + "`` or ``" - "`` and have no space inside a term.
    """
    if len(text) <= limit:
        return text
    tokens = text.split(" ")  # term, sign, term, sign, ...
    kept, size = [tokens[0]], len(tokens[0])
    for k in range(1, len(tokens) - 1, 2):
        if size + 2 + len(tokens[k + 1]) + 1 > limit:
            break
        kept += tokens[k : k + 2]
        size += 3 + len(tokens[k + 1])
    more = (len(tokens) + 1) // 2 - (len(kept) + 1) // 2
    return " ".join(kept) + f" + ... ({more} more term{'s' if more != 1 else ''})"


@dataclass(frozen=True)
class Var:
    """One variable of a formulation.

    ``role`` is ``None`` for a free variable, or ``"cos"`` / ``"sin"`` for the
    two halves of a point ``(cos, sin)`` on the unit circle named by ``pair``.
    """

    name: str
    role: str | None = None
    pair: str | None = None


@dataclass(frozen=True)
class Witness:
    """A non-zero entry of a residual: where, and what it is.

    ``entry`` is 1-based ``(row, column)`` (a vector entry has column ``None``).
    ``value`` is the polynomial (abbreviated) or the residue found;
    ``terms`` its number of terms (polynomials only); ``trial`` and
    ``prime`` say which random point showed it (prime-field engine only).
    """

    entry: tuple
    value: str
    terms: int | None = None
    trial: int | None = None
    prime: int | None = None

    def to_dict(self) -> dict:
        out: dict[str, Any] = {"entry": list(self.entry), "value": self.value}
        if self.terms is not None:
            out["terms"] = self.terms
        if self.prime is not None:
            out["trial"] = self.trial
            out["prime"] = self.prime
        return out


@runtime_checkable
class Algebra(Protocol):
    """The scalar world a verification runs in: what the formulations and the checks call.

    A *scalar* is whatever the algebra computes with (a polynomial, a rational,
    a batch of residues, a degree bound); ``None`` is an exact zero throughout.
    A *matrix* or *vector* is the algebra's own container, built from the
    columns of sweeps of the recursion.  A *term list* is ``(coef, M,
    transposed)`` triples (matrices) or ``(coef, v)`` pairs (vectors) with
    small integer ``coef``.

    Attributes
    ----------
    kind : str
        ``"symbolic"``, ``"rational"``, ``"exact"`` (prime fields) or
        ``"degree"``; the checks skip work a degree bound cannot use.
    zero : scalar
        The algebra's zero, for dual numbers' missing ``eps`` parts.
    """

    kind: str
    zero: Any

    def values(self, variables: Sequence[Var]) -> dict[str, Any]:
        """The scalar each variable takes, by name."""
        ...

    def const(self, x: Fraction | int) -> Any:
        """An exact rational constant as a scalar (``None`` for 0, a plain ``int`` where it can be)."""
        ...

    def units(self, n: int) -> list[list[Any]]:
        """The unit vectors ``e_j`` to sweep, in batches (one per column, or one for all)."""
        ...

    def matrix(self, columns: Sequence[Sequence[Any]]) -> Any:
        """The matrix whose columns are the sweeps' results for :meth:`units`."""
        ...

    def combine(self, terms: Sequence[tuple[int, Any, bool]]) -> Any:
        """``sum coef * (M or M^T)``."""
        ...

    def vector(self, values: Sequence[Any]) -> Any:
        """A vector from one sweep's joint torques."""
        ...

    def matvec(self, m: Any, v: Any, transposed: bool = False) -> Any:
        """``M v`` (or ``M^T v``)."""
        ...

    def vcombine(self, terms: Sequence[tuple[int, Any]]) -> Any:
        """``sum coef * v``."""
        ...

    def judge_matrix(
        self, terms: Sequence[tuple[int, Any, bool]], upper: bool = False, describe: bool = True
    ) -> Any:
        """The judgement of ``sum coef * (M or M^T)``: ``None`` if zero, else a witness or a degree bound."""
        ...

    def judge_vector(self, terms: Sequence[tuple[int, Any]], describe: bool = True) -> Any:
        """The judgement of ``sum coef * v``, as :meth:`judge_matrix`."""
        ...


def exact_constant(x: Fraction | int, convert, integers: bool = True):
    """The rule every algebra's ``const`` follows: ``None`` for 0, a plain ``int`` where it can be.

    Plain ints fold in :mod:`symne.algebra` (0, +-1) and mix with every
    algebra's scalars, so they cost nothing; ``integers=False`` keeps only
    +-1 as an int (the vectorised algebras, whose own scalar is as cheap).
    Anything else is ``convert(Fraction(x))``.
    """
    x = Fraction(x)
    if x == 0:
        return None
    if x.denominator == 1 and (integers or abs(x.numerator) == 1):
        return int(x)
    return convert(x)


def circle_pairs(variables):
    pairs = {}
    for v in variables:
        if v.role is not None:
            pairs.setdefault(v.pair, {})[v.role] = v.name
    for key, roles in pairs.items():
        if set(roles) != {"cos", "sin"}:
            raise ValueError(
                f"circle pair {key!r}: expected one cos and one sin variable, got {sorted(roles)}"
            )
    return [(roles["cos"], roles["sin"]) for roles in pairs.values()]


# --- matrices as lists of entries (polynomials, exact rationals) ---------------------


class EntryAlgebra:
    """Matrix and vector steps entry by entry; columns are swept one by one.

    Subclasses define ``zero``, :meth:`const`, :meth:`is_zero` and :meth:`describe`.
    """

    zero: Any = 0

    def units(self, n: int):
        """The unit vectors ``e_j`` to sweep, one batch per column."""
        return [[1 if k == j else None for k in range(n)] for j in range(n)]

    def matrix(self, columns):
        """The matrix whose column ``j`` is ``columns[j]`` (``None`` entries are zero)."""
        n = len(columns)
        z = self.zero
        return [[z if columns[j][i] is None else columns[j][i] for j in range(n)] for i in range(n)]

    @staticmethod
    def _entry(terms, i, j):
        out = None
        for coef, m, transposed in terms:
            x = m[j][i] if transposed else m[i][j]
            if out is None:
                out = x if coef == 1 else coef * x
            elif coef == 1:
                out = out + x
            elif coef == -1:
                out = out - x
            else:
                out = out + coef * x
        return out

    def combine(self, terms):
        """``sum coef * (M or M^T)`` over ``terms`` of ``(coef, M, transposed)``."""
        n = len(terms[0][1])
        return [[self._entry(terms, i, j) for j in range(n)] for i in range(n)]

    def matvec(self, m, v, transposed=False):
        n = len(m)
        out = []
        for i in range(n):
            acc = self.zero
            for j in range(n):
                if v[j] is None:
                    continue
                x = m[j][i] if transposed else m[i][j]
                acc = acc + x * v[j]
            out.append(acc)
        return out

    def vector(self, values):
        z = self.zero
        return [z if x is None else x for x in values]

    def vcombine(self, terms):
        n = len(terms[0][1])
        return [self._entry([(c, [v], False) for c, v in terms], 0, i) for i in range(n)]

    def judge_matrix(self, terms, upper=False, describe=True):
        """The first non-zero entry of ``sum coef * (M or M^T)`` (row by row; ``i <= j`` if ``upper``).

        Entries are formed one at a time and the search stops at the first
        non-zero one, so a failing check costs little.  Without ``describe``
        the witness names the entry only.
        """
        n = len(terms[0][1])
        for i in range(n):
            for j in range(i if upper else 0, n):
                x = self._entry(terms, i, j)
                if not self.is_zero(x):
                    return self._witness((i + 1, j + 1), x, describe)
        return None

    def judge_vector(self, terms, describe=True):
        """The first non-zero entry of ``sum coef * v``, or ``None``."""
        n = len(terms[0][1])
        for i in range(n):
            x = self._entry([(c, [v], False) for c, v in terms], 0, i)
            if not self.is_zero(x):
                return self._witness((i + 1, None), x, describe)
        return None

    def _witness(self, entry, x, describe=True):
        if not describe:
            return Witness(entry=entry, value="")
        value, terms = self.describe(x)
        return Witness(entry=entry, value=value, terms=terms)


class PolyAlgebra(EntryAlgebra):
    """Exact multivariate polynomials over the integers (or rationals).

    Parameters
    ----------
    variables : list of Var
    library : {"flint", "sympy"}
        The polynomial library: python-flint's ``fmpz_mpoly`` / ``fmpq_mpoly``, or SymPy's sparse
        ``PolyRing`` (pure Python, much slower; an independent check).
    rational : bool
        Rational coefficients (needed for a concrete robot's constants).
    """

    kind = "symbolic"

    def __init__(self, variables, library: str = "flint", rational: bool = False):
        self.library = library
        self.rational = rational
        # Each sin comes right before its cos: in degrevlex order sin^2 then
        # leads sin^2 + cos^2 - 1, and division by it keeps sin's degree <= 1.
        names = _ordered_names(variables)
        if library == "flint":
            import flint

            cls = flint.fmpq_mpoly_ctx if rational else flint.fmpz_mpoly_ctx
            self._ctx = cls.get(tuple(names), "degrevlex")
            gens = self._ctx.gens()
            self.zero = self._ctx.from_dict({})
            self._fmpq = flint.fmpq
        elif library == "sympy":
            from sympy import QQ, ZZ
            from sympy.polys.rings import ring

            self._ring, *gens = ring(names, QQ if rational else ZZ, order="grevlex")
            self.zero = self._ring.zero
            self._domain = self._ring.domain
        else:
            raise ValueError(f"library: expected 'flint' or 'sympy', got {library!r}")
        self.gens = dict(zip(names, gens, strict=True))
        pairs = circle_pairs(variables)
        self._relations = [self.gens[s] ** 2 + self.gens[c] ** 2 - 1 for c, s in pairs]
        self._pair_index = [(names.index(s), self.gens[c]) for c, s in pairs]

    def values(self, variables):
        return {v.name: self.gens[v.name] for v in variables}

    def const(self, x: Fraction | int):
        """An exact constant; ``None`` for zero, a plain int for integers."""
        return exact_constant(x, self._rational)

    def _rational(self, x: Fraction):
        if not self.rational:
            raise ValueError(f"constant {x}: an integer polynomial ring cannot hold it (use rational=True)")
        if self.library == "flint":
            return self._fmpq(x.numerator, x.denominator)
        return self._domain(x.numerator, x.denominator)

    def normal_form(self, x):
        """``x`` modulo every ``sin^2 + cos^2 - 1``: degree at most 1 in each sine."""
        if x is None:
            return self.zero
        if not isinstance(x, type(self.zero)):
            x = self.zero + x  # a bare constant (an entry that no variable reached)
        if not self._relations:
            return x
        # The relations' leading terms sin_i^2 are coprime: they are a Groebner
        # basis, and dividing by one after the other gives the normal form.
        if self.library == "sympy":
            for index, cos in self._pair_index:
                x = self._reduce_sine(x, index, cos)
            return x
        for rel in self._relations:
            x = divmod(x, rel)[1]
        return x

    def _reduce_sine(self, x, index, cos):
        """``x`` with ``sin^(2k + e) = sin^e (1 - cos^2)^k`` for the sine at ``index`` (SymPy rings).

        SymPy's own ``rem`` finds each leading term anew, quadratic in the
        number of terms; grouping the terms by ``k`` is linear.
        """
        groups = {}
        for monom, coeff in x.items():
            k, e = divmod(monom[index], 2)
            reduced = monom[:index] + (e,) + monom[index + 1 :]
            group = groups.setdefault(k, {})
            group[reduced] = group.get(reduced, 0) + coeff
        if set(groups) <= {0}:
            return x
        one_minus = 1 - cos**2
        out = self.zero
        for k, terms in groups.items():
            out += self._ring.from_dict(terms) * one_minus**k
        return out

    def is_zero(self, x) -> bool:
        return x is None or self.normal_form(x) == 0

    def describe(self, x):
        x = self.normal_form(x)
        return abbreviate(str(x)), len(x)


def _ordered_names(variables):
    names = [v.name for v in variables]
    if len(set(names)) != len(names):
        raise ValueError("variables: duplicate names")
    cos_of = {v.pair: v.name for v in variables if v.role == "cos"}
    out = []
    for v in variables:
        if v.role == "cos":
            continue
        out.append(v.name)
        if v.role == "sin":
            out.append(cos_of[v.pair])
    return out


class RationalAlgebra(EntryAlgebra):
    """Exact rationals (python-flint ``fmpq``) at given values: certificates.

    Parameters
    ----------
    assignment : mapping name -> Fraction, optional
        The values of the variables (as :class:`PrimeFieldAlgebra`'s); needed
        by :meth:`values`, not for constants.
    """

    kind = "rational"

    def __init__(self, assignment: Mapping[str, Fraction] | None = None):
        import flint

        self._fmpq = flint.fmpq
        self.zero = flint.fmpq(0)
        self._assignment = assignment

    def values(self, variables: Sequence[Var], assignment: Mapping[str, Fraction] | None = None):
        """The variables at ``assignment`` (default: the one given to the constructor)."""
        assignment = self._assignment if assignment is None else assignment
        if assignment is None:
            raise ValueError("RationalAlgebra.values: no assignment of the variables given")
        return {v.name: self.const_value(assignment[v.name]) for v in variables}

    def const_value(self, x):
        x = Fraction(x)
        return self._fmpq(x.numerator, x.denominator)

    def const(self, x):
        return exact_constant(x, self.const_value)

    def is_zero(self, x) -> bool:
        return x is None or x == 0

    def describe(self, x):
        return str(Fraction(int(x.p), int(x.q))), None
