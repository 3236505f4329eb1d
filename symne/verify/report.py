"""The result of ``symne verify``: per-variant verdicts, a table, a summary line and JSON.

JSON schema ``symne-verify/1`` (:meth:`VerifyReport.to_dict`)
--------------------------------------------------------------
``schema``       ``"symne-verify/1"``
``dof``          number of joints ``N``
``joints``       joint letters, e.g. ``"RRPR"``
``engine``       ``"symbolic"`` (exact polynomial identities), ``"exact"``
                 (random points of prime fields) or ``"auto"`` (a robot: the
                 general theorem for its joint types, then its own numbers in
                 prime fields; see ``strategy`` and each variant's ``proof``)
``formulation``  ``"world"`` (trig-free world frame), ``"dh"`` (symbolic DH
                 rows) or ``"robot"`` (a concrete robot, symbolic ``q``, ``qd``)
``polynomials``  polynomial library (``"flint"`` / ``"sympy"``), ``null`` for ``exact``
``backend``      the same, under its old name
``robot``        ``null``, or ``{name, fingerprint, exact, max_deviation, notes}``
``planar``       every angular velocity is parallel (the axes of all joints that
                 turn parallel, or fewer than two such joints): a degenerate case
``method``       one sentence: what was proved and how
``variants``     list, one per variant, in binary order:
                 ``variant`` (``"0001"``), ``skew_consistent`` (bool),
                 ``witness`` (``null`` or ``{entry: [i, j] (1-based), value,
                 terms?, link?, part?, trial?, prime?}``: a non-zero entry of
                 ``Mdot - C* - C*^T``), ``seconds``, ``c_matches_lagrange``
                 (``C* qd = c``), ``ne_matches_lagrange`` (``NE*(q, qd, qd,
                 qdd) = M qdd + c``), ``torsion_free`` (``C*(qd) v = C*(v)
                 qd`` for every ``v``; checked for skew-consistent variants,
                 ``null`` otherwise), ``christoffel`` (``C*`` is the
                 Christoffel-symbol ``C``: skew-consistent and torsion-free,
                 which determine ``C`` uniquely), ``equals_christoffel`` (the
                 same, by direct comparison with the Christoffel symbols of
                 ``M``; ``null`` when not decided), and for the exact engine
                 ``false_pass_bound``
``passing``      the skew-consistent variants, e.g. ``["0001", "1110"]``
``common``       variant-independent checks: ``mass_matrix_symmetric``,
                 ``mass_matrix_derivative_symmetric`` (bools)
``exact``        for the exact engine: ``{trials, primes, seed, degree_bound,
                 false_pass_bound}``; ``null`` otherwise
``tasks``        number of polynomial problems solved (superposition over links)
``exhaustive``   every ``C*`` was formed in every problem (else a variant's
                 ``C*`` stops being formed once it has failed)
``jobs``         worker processes used
``seconds``      wall time of the whole run
``certificates`` list of ``{variant, path}`` written for failing variants
``strategy``     engine ``"auto"`` only: ``{theorem: {joints, passing, seconds,
                 polynomials, backend (old name)}, robot: {engine, passing, trials, seconds},
                 contradictions, statement}``
"""

from __future__ import annotations

import json
import textwrap
from dataclasses import dataclass, field

SCHEMA = "symne-verify/1"


def witness_text(witness: dict | None) -> str:
    """A witness for the table: ``(1, 1) in link 2 (inertia), 18 terms``; ``-`` for none."""
    if witness is None:
        return "-"
    i, j = witness["entry"]
    text = f"({i}, {j})" if j is not None else f"({i})"
    if "link" in witness:
        text += f" in link {witness['link']} ({witness['part']})"
    if witness.get("terms") is not None:
        text += f", {witness['terms']} term{'s' if witness['terms'] != 1 else ''}"
    if witness.get("prime") is not None:
        text += f", mod p = {witness['prime']}"
    return text


def compact_joints(joints: str) -> str:
    """``"RRRRRRRRRRRRRRP"`` as ``"R*14 P"`` once it gets long; short strings as they are."""
    if len(joints) <= 12:
        return joints
    runs, start = [], 0
    for k in range(1, len(joints) + 1):
        if k == len(joints) or joints[k] != joints[start]:
            size = k - start
            runs.append(joints[start] * size if size <= 2 else f"{joints[start]}*{size}")
            start = k
    return " ".join(runs)


@dataclass
class VariantResult:
    """The verdict on one NE* variant."""

    variant: str
    skew_consistent: bool
    witness: dict | None
    seconds: float
    c_matches_lagrange: bool
    ne_matches_lagrange: bool
    equals_christoffel: bool | None
    torsion_free: bool | None = None
    false_pass_bound: float | None = None
    # For a robot under engine "auto": "theorem", "robot (exact witness)" or "robot (random points)".
    proof: str | None = None

    @property
    def christoffel(self) -> bool:
        """``C*`` is the Christoffel ``C``: skew-consistent and torsion-free (unique; docs/verify.md)."""
        return bool(self.skew_consistent and self.torsion_free)

    def to_dict(self) -> dict:
        out = {
            "variant": self.variant,
            "skew_consistent": self.skew_consistent,
            "witness": self.witness,
            "seconds": round(self.seconds, 6),
            "c_matches_lagrange": self.c_matches_lagrange,
            "ne_matches_lagrange": self.ne_matches_lagrange,
            "torsion_free": self.torsion_free,
            "christoffel": self.christoffel,
            "equals_christoffel": self.equals_christoffel,
        }
        if self.false_pass_bound is not None:
            out["false_pass_bound"] = self.false_pass_bound
        if self.proof is not None:
            out["proof"] = self.proof
        return out


@dataclass
class VerifyReport:
    """Everything one verification run found; see the module notes for the JSON schema."""

    dof: int
    joints: str
    engine: str
    formulation: str
    polynomials: str | None
    variants: list[VariantResult]
    common: dict
    method: str
    seconds: float
    tasks: int
    exhaustive: bool
    jobs: int
    planar: bool = False
    robot: dict | None = None
    exact: dict | None = None
    certificates: list = field(default_factory=list)
    strategy: dict | None = None  # engine "auto" on a robot: the theorem and the robot's own run

    @property
    def backend(self) -> str | None:
        """The old name of :attr:`polynomials`."""
        return self.polynomials

    @property
    def passing(self) -> list[str]:
        return [r.variant for r in self.variants if r.skew_consistent]

    @property
    def consistent(self) -> bool:
        """Every sanity check held: symmetric ``M`` and ``Mdot``, ``C* qd = c``, ``NE* = NE``, and
        ``christoffel`` (by torsion) agreeing with the direct comparison wherever that was made."""
        return all(self.common.values()) and all(
            r.c_matches_lagrange and r.ne_matches_lagrange and r.equals_christoffel in (None, r.christoffel)
            for r in self.variants
        )

    def result(self, variant: str) -> VariantResult:
        for r in self.variants:
            if r.variant == str(variant):
                return r
        raise KeyError(f"variant {variant!r} was not checked")

    def to_dict(self) -> dict:
        return {
            "schema": SCHEMA,
            "dof": self.dof,
            "joints": self.joints,
            "engine": self.engine,
            "formulation": self.formulation,
            "polynomials": self.polynomials,
            "backend": self.polynomials,  # the old key, kept for existing readers
            "robot": self.robot,
            "planar": self.planar,
            "method": self.method,
            "variants": [r.to_dict() for r in self.variants],
            "passing": self.passing,
            "common": self.common,
            "exact": self.exact,
            "tasks": self.tasks,
            "exhaustive": self.exhaustive,
            "jobs": self.jobs,
            "seconds": round(self.seconds, 6),
            "certificates": self.certificates,
            **({"strategy": self.strategy} if self.strategy is not None else {}),
        }

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2) + "\n"

    # -- text --------------------------------------------------------------------------

    def table(self) -> str:
        """One line per variant: verdict, where ``Mdot - C* - C*^T`` is first non-zero, Christoffel, time.

        Two legend lines follow: what the witness column shows (and why it is
        so often ``(1, 1)``) and what ``C* = Christoffel C`` means.
        """
        names = (
            "variant",
            "skew-consistent",
            "first non-zero entry of Mdot - C* - C*^T",
            "C* = Christoffel C",
        )
        rows = [
            (
                r.variant,
                "yes" if r.skew_consistent else "no",
                witness_text(r.witness),
                "yes" if r.christoffel else "no",
                f"{r.seconds:.3f}",
            )
            for r in self.variants
        ]
        widths = [max(len(h), *(len(row[k]) for row in rows)) for k, h in enumerate(names)]
        header = "  ".join(h.ljust(w) for h, w in zip(names, widths, strict=True)) + "  " + "seconds"
        lines = [header, "-" * len(header)]
        for row in rows:
            cells = "  ".join(c.ljust(w) for c, w in zip(row[:-1], widths, strict=True))
            lines.append(f"{cells}  {row[-1]:>7}")
        legend = (
            "entry (i,\xa0j), 1-based, searched row by row: a failing variant usually fails on the diagonal "
            "already, hence (1,\xa01); where the proof is split, the link and part (mass or inertia) whose "
            "problem shows it, and the size of the non-zero polynomial (its value in --json).",
            "C* = Christoffel C: whether C* is the Coriolis matrix of Christoffel symbols of M, the one "
            "Pinocchio and the Robotics Toolbox compute: skew-consistent and torsion-free "
            "(C*(qd) v = C*(v) qd), which determines it uniquely (docs/verify.md).",
        )
        for text in legend:  # no break inside "(1, 1)": wrapped with a no-break space, printed with a space
            lines += [line.replace("\xa0", " ") for line in textwrap.wrap(text, 110, subsequent_indent="  ")]
        return "\n".join(lines)

    def summary(self) -> str:
        """The one-line verdict, plus a line for degenerate or inconsistent runs."""
        passing = ", ".join(self.passing) or "none"
        what = f"robot {self.robot['name']}" if self.robot else f"general {compact_joints(self.joints)} chain"
        count = f"{len(self.passing)} of {len(self.variants)} variants"
        line = (
            f"skew-consistent (Mdot = C* + C*^T): {passing} ({count}) -- {what}, N = {self.dof}, "
            f"{self.formulation} formulation, {self._engine_words()}, {self.seconds:.2f} s"
        )
        notes = [line]
        if self.planar:
            notes.append(
                "degenerate chain: every angular velocity is parallel (all turning axes parallel, or fewer "
                "than two joints that turn), so the variants' velocity-quadratic terms (nearly all) "
                "coincide; "
                "spatial chains differ"
            )
        if self.robot and not self.robot["exact"]:
            deviation = self.robot["max_deviation"]
            within = "to float precision" if deviation < 1e-15 else f"within {deviation:.1e}"
            notes.append(
                f"note: some parameters of {self.robot['name']} were rationalised ({within}) to make the "
                "rotations exactly orthogonal"
            )
        if self.strategy is not None:
            s = self.strategy
            proved = ", ".join(s["theorem"]["passing"]) or "none"
            others = (
                f"fails exactly except {', '.join(s['robot']['passing'])} "
                "(random points: degenerate geometry)"
                if s["robot"]["passing"]
                else "fails exactly (a non-zero residue)"
            )
            notes.append(
                f"proved: {proved} for every {compact_joints(self.joints)} chain (general theorem, "
                f"{s['theorem']['seconds']:.2f} s); on {self.robot['name']}'s own numbers every other "
                f"variant {others} ({s['robot']['seconds']:.2f} s)"
            )
            if s["contradictions"]:
                notes.append(
                    f"WARNING: the theorem and the robot disagree on {', '.join(s['contradictions'])}"
                )
        if not self.consistent:
            notes.append(
                "WARNING: a sanity check failed (M symmetric, C* qd = c, NE* = NE or the two Christoffel "
                "checks agreeing); see --json"
            )
        return "\n".join(notes)

    def _engine_words(self) -> str:
        if self.engine == "auto":
            e = self.exact
            return f"general theorem ({self.polynomials}) + {e['trials']} random point(s) on its own numbers"
        if self.engine == "symbolic":
            return f"exact polynomial identities ({self.polynomials})"
        e = self.exact
        bound = e["false_pass_bound"]
        return f"{e['trials']} random point(s) in prime fields, false pass <= {bound:.1e} per variant"
