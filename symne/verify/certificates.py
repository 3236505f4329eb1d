"""Certificates for failing variants: a concrete robot, a state, an entry, its exact value.

A certificate says: for this robot (exact rational parameters, as a TOML robot
that :func:`symne.load_robot` reads), at this state (rational ``cos q``,
``sin q``, ``qd``), entry ``(i, j)`` of ``Mdot - C* - C*^T`` is this non-zero
rational.  :func:`check_certificate` recomputes it exactly (rationals,
through the one recursion) and in floating point through the numeric API
(:func:`symne.mass_matrix_derivative`, :func:`symne.coriolis_matrix`), next to
the residual of the skew-consistent variant ``0001`` for contrast.

File format ``symne-certificate/1`` (JSON)
------------------------------------------
``format``          ``"symne-certificate/1"``
``variant``         the variant refuted, e.g. ``"0100"``
``joints``          the certificate robot's joint letters
``refutes``         the chain the run was about (a counterexample on a prefix
                    refutes every chain that extends it: add massless links)
``robot_toml``      the robot, in the TOML robot format
``fingerprint``     ``Robot.fingerprint()`` of that robot
``state``           ``q`` (floats, as the numeric API takes them), ``cos_q``,
                    ``sin_q`` (exact, ``null`` for joints that do not turn), ``qd`` (exact);
                    a joint that turns and slides (helical) sits at ``q = 0``, the
                    only angle whose ``q``, ``cos q`` and ``sin q`` are all rational
``entry``           ``[i, j]``, 1-based
``value``           the exact entry, e.g. ``"-1217/2500"``
``float_value``     the same in floating point
``claim``           one sentence
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

import numpy as np

from ..errors import SymneError
from ..files import write_text_atomic
from ..joints import kind_of_letter
from ..model import DH, Inertia, Joint, Link, Origin, Robot
from ..recursion import ne_star_sweep
from ..variants import Variant
from .algebras import RationalAlgebra
from .checks import analyse, eps
from .prime_field import PrimeFieldAlgebra
from .robot_chain import ExactRobot, RobotChain, _Reader, exact_constants

FORMAT = "symne-certificate/1"

# Integer vectors of integer length: exact unit axes (a, b, c) / n.
_AXES = (
    (1, 2, 2, 3),
    (2, 3, 6, 7),
    (1, 4, 8, 9),
    (4, 4, 7, 9),
    (2, 6, 9, 11),
    (6, 6, 7, 11),
    (2, 10, 11, 15),
)
# Half-angle tangents of the joint angles: rational cos and sin.
_TANGENTS = (Fraction(1, 2), Fraction(1, 3), Fraction(2, 3), Fraction(1, 4), Fraction(3, 4), Fraction(2, 5))


class CertificateError(SymneError, ValueError):
    """A certificate file that cannot be read or does not describe an exact robot and state."""


# --- making --------------------------------------------------------------------------------


def _decimal(rng, low, high, digits=2) -> float:
    return round(float(rng.uniform(low, high)), digits)


def _rational_angle(rng) -> float:
    """``2 atan(t)`` for a small rational ``t``: an angle with rational cosine and sine."""
    t = _TANGENTS[int(rng.integers(len(_TANGENTS)))] * int(rng.choice([-1, 1]))
    return 2 * math.atan(float(t))


def random_rational_robot(joints: str, rng, planar: bool = False, name: str = "certificate") -> Robot:
    """A spatial (or planar) robot whose every parameter is exactly rational.

    Spatial: standard DH rows with ``alpha`` and ``theta`` of rational cosine
    and sine (``2 atan t``) and two-decimal ``a``, ``d``: consecutive axes
    skew, and the last link's reference point off its joint axis, as in a
    general chain.  Planar: origin placements with revolute axes along ``z``
    and the axes of the other joints ``(3, 4, 0) / 5`` turned in the plane.
    A helical joint's pitch has two decimals.  Every link has a two-decimal
    centre of mass and a diagonal inertia ``(y + z, x + z, x + y)`` for
    positive ``x, y, z`` (physical: the triangle inequality holds).
    """
    out = []
    for k, letter in enumerate(joints):
        kind = kind_of_letter(letter)
        if planar:
            axis = (
                (0.0, 0.0, 1.0) if kind.turns else tuple(float(x) for x in rng.permutation([3, 4])) + (0.0,)
            )
            xyz = tuple(_decimal(rng, -0.3, 0.3) for _ in range(3))
            placement = Origin(xyz=xyz, rpy=(0.0, 0.0, 0.0), axis=axis)
        else:
            placement = DH(
                alpha=_rational_angle(rng),
                a=_decimal(rng, 0.05, 0.3) * float(rng.choice([-1, 1])),
                d=_decimal(rng, -0.3, 0.3),
                theta=0.0 if kind.turns else _rational_angle(rng),
            )
        m = _decimal(rng, 0.5, 3.0, 1)
        x, y, z = (_decimal(rng, 0.002, 0.05, 3) for _ in range(3))
        out.append(
            Joint(
                name=f"j{k + 1}",
                type=kind.name,
                placement=placement,
                pitch=_decimal(rng, -0.1, 0.1) if kind.pitched else None,
                link=Link(
                    name=f"link{k + 1}",
                    mass=m,
                    com=tuple(_decimal(rng, -0.15, 0.15) for _ in range(3)),
                    inertia=Inertia(round(y + z, 3), round(x + z, 3), round(x + y, 3)),
                ),
            )
        )
    return Robot(name, out, gravity=(0.0, 0.0, -9.81), description="symne verify certificate robot")


def random_state(robot: ExactRobot, rng) -> dict:
    """A state with exact rational ``cos q``, ``sin q`` (``q = 2 atan t``) and small integer velocities.

    A joint that turns and slides sits at ``q = 0`` (see the module notes).
    """
    q, cos_q, sin_q, qd = [], [], [], []
    for jc in robot.joints:
        if not jc.kind.turns:
            q.append(_decimal(rng, -0.2, 0.2))
            cos_q.append(None), sin_q.append(None)
        elif jc.kind.slides:
            q.append(0.0)
            cos_q.append("1"), sin_q.append("0")
        else:
            t = _TANGENTS[int(rng.integers(len(_TANGENTS)))] * int(rng.choice([-1, 1]))
            q.append(2 * math.atan(float(t)))  # cos q = (1 - t^2) / (1 + t^2), sin q = 2t / (1 + t^2)
            cos_q.append(str((1 - t * t) / (1 + t * t))), sin_q.append(str(2 * t / (1 + t * t)))
        qd.append(str(int(rng.choice([-3, -2, -1, 1, 2, 3]))))
    return {"q": q, "cos_q": cos_q, "sin_q": sin_q, "qd": qd}


def _assignment(robot: ExactRobot, state: dict) -> dict:
    """The state as exact values of :class:`RobotChain`'s variables."""
    values = {}
    for k, jc in enumerate(robot.joints):
        i = k + 1
        if jc.kind.slides:
            values[f"q{i}"] = Fraction(repr(float(state["q"][k])))
        if jc.kind.turns:
            values[f"c{i}"], values[f"s{i}"] = Fraction(state["cos_q"][k]), Fraction(state["sin_q"][k])
        values[f"qd{i}"] = Fraction(state["qd"][k])
        values[f"qdd{i}"] = Fraction(0)
    return values


def skew_witness_mod_p(robot: ExactRobot, state: dict, variant: str):
    """The first non-zero entry of ``Mdot - C* - C*^T`` modulo a prime, or ``None`` (fast, vectorised)."""
    chain = RobotChain(robot)
    alg = PrimeFieldAlgebra(trials=1, assignment=_assignment(robot, state))
    found = analyse(chain.build(alg), alg, variants=[variant], lagrange=False)
    return found.variants[str(Variant(variant))]["skew"]


def skew_entry(robot: ExactRobot, state: dict, variant: str, i: int, j: int) -> Fraction:
    """Entry ``(i, j)`` (1-based) of ``Mdot - C* - C*^T``, exactly: three sweeps of the recursion."""
    chain = RobotChain(robot)
    alg = RationalAlgebra(_assignment(robot, state))
    problem = chain.build(alg)
    n = problem.dof

    def unit(k):
        return [1 if m == k else None for m in range(n)]

    mdot_col = ne_star_sweep(problem.dual_terms(problem.qd), None, None, unit(j - 1))
    c_col_j = ne_star_sweep(problem.terms, problem.qd, unit(j - 1), None, variant, constant=alg.const)
    c_col_i = ne_star_sweep(problem.terms, problem.qd, unit(i - 1), None, variant, constant=alg.const)

    def fraction(x):
        return Fraction(0) if x is None else Fraction(int(x.p), int(x.q)) if hasattr(x, "p") else Fraction(x)

    return fraction(eps(mdot_col[i - 1])) - fraction(c_col_j[i - 1]) - fraction(c_col_i[j - 1])


def make_certificate(
    variant: str | Variant,
    joints: str,
    refutes: str | None = None,
    planar: bool = False,
    seed: int = 0,
    robot: Robot | None = None,
) -> dict | None:
    """A certificate that ``variant`` is not skew-consistent, or ``None`` if no violation was found.

    Parameters
    ----------
    variant : str
    joints : str
        The chain refuted; the certificate robot is its shortest prefix on
        which a random rational robot shows a violation.
    robot : Robot, optional
        Use this robot (a run on a concrete robot) instead, at random states;
        it must be exactly representable.
    """
    variant = str(Variant(variant))
    rng = np.random.default_rng(seed)
    if robot is not None:
        exact = exact_constants(robot)
        if not exact.exact:
            return None
        candidates = [(robot, exact)] * 4
    else:
        candidates = []
        for k in range(1, len(joints) + 1):
            for _ in range(2):
                r = random_rational_robot(joints[:k], rng, planar=planar, name=f"certificate-{variant}")
                candidates.append((r, exact_constants(r)))
    for candidate, exact in candidates:
        state = random_state(exact, rng)
        witness = skew_witness_mod_p(exact, state, variant)
        if witness is None:
            continue
        i, j = witness.entry
        value = skew_entry(exact, state, variant, i, j)
        if value == 0:  # a residue is never non-zero for a zero rational; defensive only
            continue
        from ..loaders import dump_robot

        return {
            "format": FORMAT,
            "claim": (
                f"NE* variant {variant} is not skew-consistent: entry ({i}, {j}) of Mdot - C* - C*^T "
                f"is {value}, not 0, for this robot at this state"
            ),
            "variant": variant,
            "joints": exact.joint_types,
            "refutes": refutes or joints,
            "robot_toml": dump_robot(candidate),
            "fingerprint": candidate.fingerprint(),
            "state": state,
            "entry": [i, j],
            "value": str(value),
            "float_value": float(value),
        }
    return None


def write_certificate(certificate: dict, path: str | os.PathLike) -> Path:
    """Write atomically (temporary file, then rename): never a half-written certificate."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return write_text_atomic(path, json.dumps(certificate, indent=2) + "\n")


# --- checking ------------------------------------------------------------------------------


@dataclass
class CertificateCheck:
    """What re-checking a certificate found."""

    holds: bool
    variant: str
    entry: tuple
    stated: Fraction
    exact: Fraction
    floating: float
    float_residual_0001: float
    lines: list = field(default_factory=list)


def _field(data, key, where):
    if key not in data:
        raise CertificateError(f"{where}: {key}: missing (required)")
    return data[key]


def load_certificate(path: str | os.PathLike) -> dict:
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise CertificateError(f"{path}: cannot read: {e.strerror or e}") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise CertificateError(f"{path}: not JSON: {e.msg} at line {e.lineno}") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise CertificateError(f"{path}: format: expected {FORMAT!r}")
    return data


def check_certificate(certificate: dict | str | os.PathLike, where: str = "certificate") -> CertificateCheck:
    """Re-check a certificate (a dict, or a path to its JSON file) exactly and in floating point.

    Raises
    ------
    CertificateError
        The file is malformed, or its robot or state is not exactly rational.
    """
    if not isinstance(certificate, dict):
        where = str(certificate)
        certificate = load_certificate(certificate)
    from ..dynamics import coriolis_matrix, mass_matrix_derivative
    from ..loaders import loads_robot
    from ..model import RobotModelError

    variant = str(Variant(_field(certificate, "variant", where)))
    try:
        robot = loads_robot(_field(certificate, "robot_toml", where), source=f"{where}: robot_toml")
    except RobotModelError as e:
        raise CertificateError(str(e)) from None
    if "fingerprint" in certificate and certificate["fingerprint"] != robot.fingerprint():
        raise CertificateError(f"{where}: fingerprint: does not match the robot in robot_toml")
    exact = exact_constants(robot)
    if not exact.exact:
        raise CertificateError(f"{where}: robot_toml: not exactly rational ({'; '.join(exact.notes)})")
    state = _field(certificate, "state", where)
    _check_state(exact, state, where)
    entry = tuple(_field(certificate, "entry", where))
    n = robot.dof
    if len(entry) != 2 or not all(isinstance(k, int) and 1 <= k <= n for k in entry):
        raise CertificateError(f"{where}: entry: expected [i, j] with 1 <= i, j <= {n}, got {list(entry)}")
    try:
        stated = Fraction(str(_field(certificate, "value", where)))
    except ValueError:
        raise CertificateError(f"{where}: value: expected a rational such as '-12/5'") from None
    value = skew_entry(exact, state, variant, *entry)

    q = np.array(state["q"], dtype=float)
    qd = np.array([float(Fraction(x)) for x in state["qd"]])
    mdot = mass_matrix_derivative(robot, q, qd)
    residual = mdot - (c := coriolis_matrix(robot, q, qd, variant)) - c.T
    reference = mdot - (c0 := coriolis_matrix(robot, q, qd, "0001")) - c0.T
    floating = float(residual[entry[0] - 1, entry[1] - 1])
    scale = max(float(np.abs(mdot).max()), float(np.abs(c).max()), 1e-300)
    agrees = abs(floating - float(value)) <= 1e-9 * scale
    holds = value == stated and value != 0 and agrees
    i, j = entry
    lines = [
        f"robot {robot.name} ({exact.joint_types}), variant {variant}, entry ({i}, {j}) of Mdot - C* - C*^T",
        f"exact:    {value}  ({'equals' if value == stated else 'DIFFERS FROM'} the stated {stated})",
        f"floating: {floating:.17g}  (numeric API; {'agrees' if agrees else 'DISAGREES'} with it)",
        f"variant 0001 at the same state: max |Mdot - C* - C*^T| = {float(np.abs(reference).max()):.3g}",
        "certificate holds: the variant is not skew-consistent" if holds else "certificate does NOT hold",
    ]
    return CertificateCheck(
        holds, variant, entry, stated, value, floating, float(np.abs(reference).max()), lines
    )


def _check_state(exact: ExactRobot, state, where):
    if not isinstance(state, dict):
        raise CertificateError(f"{where}: state: expected a table with q, cos_q, sin_q, qd")
    n = len(exact.joints)
    for key in ("q", "cos_q", "sin_q", "qd"):
        if not isinstance(state.get(key), list) or len(state[key]) != n:
            raise CertificateError(f"{where}: state.{key}: expected a list of {n} entries")
    reader = _Reader()
    for k, jc in enumerate(exact.joints):
        if not jc.kind.turns:
            continue
        if jc.kind.slides and state["q"][k] != 0:
            raise CertificateError(
                f"{where}: state.q[{k}]: a {jc.kind.name} joint's position must be 0 "
                "(only there are q, cos q and sin q all rational)"
            )
        try:
            stated = (Fraction(state["cos_q"][k]), Fraction(state["sin_q"][k]))
        except (TypeError, ValueError):
            raise CertificateError(
                f"{where}: state.cos_q/sin_q[{k}]: expected rationals such as '3/5'"
            ) from None
        if reader.angle(state["q"][k], "q") != stated or reader.notes:
            raise CertificateError(
                f"{where}: state.q[{k}]: {state['q'][k]!r} has not cos {stated[0]}, sin {stated[1]}"
            )
    for k, x in enumerate(state["qd"]):
        try:
            Fraction(str(x))
        except ValueError:
            raise CertificateError(f"{where}: state.qd[{k}]: expected a rational, got {x!r}") from None
