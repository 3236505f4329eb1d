"""Run the verification: choose the formulation, split it into problems, solve, merge.

Symbolic engine, general chains
    Every joint-space quantity is linear in each link's mass and inertia
    tensor, and the terms of link ``k`` involve joints ``1..k`` only.  A
    polynomial identity in the free variables therefore holds exactly when it
    holds for the mass part and for the inertia part of each link ``k`` on its
    own, on the chain of the first ``k`` joints with every other link
    massless.  These ``2 N`` problems are small (positions measured from the
    one centre of mass, see :mod:`symne.verify.world`), so the proof for
    ``N = 12`` takes seconds where one monolithic polynomial problem takes
    minutes and gigabytes.  ``split=False`` solves the monolithic problem.
Symbolic engine, a concrete robot
    One problem: its constants are numbers, so contributions of different
    links could cancel, and nothing is split.
Exact engine
    One problem, evaluated at ``trials`` random points, each in its own prime
    field; the degree bound comes from the same sweeps on
    :class:`~symne.verify.algebras.DegreeAlgebra`.
"""

from __future__ import annotations

import math
import multiprocessing
import time
from collections.abc import Callable, Iterable

import numpy as np

from ..errors import ArgumentError
from ..joints import kind_of_letter
from ..model import Robot
from ..variants import CHRISTOFFEL, Variant
from .algebras import PolyAlgebra
from .checks import analyse
from .degrees import DegreeAlgebra
from .dh import DHChain
from .prime_field import PrimeFieldAlgebra
from .problem import check_joints
from .report import VariantResult, VerifyReport
from .robot_chain import RobotChain, exact_constants
from .world import WorldChain, rigid_body_rule

ENGINES = ("auto", "symbolic", "exact")
#: What ``symne verify`` checks by default: the paper's 16 variants, then the Christoffel one.
DEFAULT_VARIANTS = (*Variant.all(), CHRISTOFFEL)
FORMULATIONS = ("world", "dh")
#: The polynomial libraries of the symbolic engine (``polynomials=``, ``--polynomials``).
POLYNOMIAL_LIBRARIES = ("flint", "sympy")
BACKENDS = POLYNOMIAL_LIBRARIES  # the old name


def verify_variants(
    dof: int | None = None,
    joints: str | None = None,
    *,
    robot: Robot | None = None,
    engine: str = "auto",
    formulation: str = "world",
    polynomials: str | None = None,
    planar: bool = False,
    variants: Iterable[str | Variant] | None = None,
    trials: int = 2,
    seed: int = 0,
    jobs: int = 1,
    exhaustive: bool = True,
    split: bool = True,
    progress: Callable[..., None] | None = None,
    derivative_rule: Callable | None = None,
    backend: str | None = None,
) -> VerifyReport:
    """Decide which NE* variants give ``Mdot = C* + C*^T``, for a general chain or a robot.

    Parameters
    ----------
    dof : int, optional
        Number of joints of a general chain (all revolute unless ``joints``).
    joints : str, optional
        Joint letters, e.g. ``"RRPR"`` (``dof`` may be omitted).
    robot : Robot, optional
        A concrete robot instead of a general chain (excludes ``dof``,
        ``joints``, ``formulation`` and ``planar``).
    engine : {"auto", "symbolic", "exact"}
        Exact polynomial identities, or random points of prime fields with a
        Schwartz-Zippel bound (fast for large ``N``).  ``"auto"`` is
        ``"symbolic"`` for a general chain; for a robot it proves the general
        theorem for its joint types and evaluates its own numbers exactly (see
        :mod:`symne.verify.robot_strategy`: sound, and seconds where the
        robot's own symbolic problem can take minutes and gigabytes).
    formulation : {"world", "dh"}
        Trig-free world-frame variables, or the paper's symbolic DH rows.
    polynomials : {"flint", "sympy"}
        The polynomial library of the symbolic engine: python-flint (default)
        or SymPy's sparse rings (pure Python, an independent cross-check).
    planar : bool
        The degenerate planar chain (world formulation).
    variants : list of str, optional
        Variants to check (default: :data:`DEFAULT_VARIANTS`, the paper's 16
        and ``christoffel``).
    trials, seed : int
        Random points of the exact engine (one prime field each) and their seed.
    jobs : int
        Worker processes; problems (and, for the big ones, variants) are shared out.
    exhaustive : bool
        Form every ``C*`` in every problem.  If False (one job), a variant's
        ``C*`` is no longer formed once it has failed; its ``C* qd = c`` and
        ``NE* = NE`` checks still run, its ``equals_christoffel`` may be undecided.
    split : bool
        Superposition over links (symbolic engine, general chains).
    progress : callable, optional
        ``progress(total)`` is called once, then ``progress(None, k)`` as ``k``
        more units of work are done; the units estimate time (a large link's
        problem counts for more), so an ETA drawn from them holds.
    derivative_rule : callable, optional
        Replaces the rigid-body rule of the world formulation (a test of the
        check itself: a broken rule must make every variant fail).
    backend : {"flint", "sympy"}, optional
        The old name of ``polynomials``, still accepted (giving both with
        different values is an error).

    Returns
    -------
    VerifyReport

    Raises
    ------
    ValueError
        On inconsistent or invalid arguments (one line, naming the argument).
    """
    polynomials = _polynomials(polynomials, backend)
    if engine == "auto":
        if robot is not None and isinstance(robot, Robot) and dof is None and joints is None:
            if formulation not in ("world", "robot") or planar or derivative_rule is not None:
                _chain(
                    dof, joints, robot, "exact", formulation, polynomials, planar, derivative_rule
                )  # its errors
            from .robot_strategy import verify_robot

            return verify_robot(
                robot,
                variants=variants,
                trials=trials,
                seed=seed,
                jobs=jobs,
                exhaustive=exhaustive,
                polynomials=polynomials,
                progress=progress,
            )
        engine = "symbolic"
    started = time.perf_counter()
    chain, formulation, robot_info = _chain(
        dof, joints, robot, engine, formulation, polynomials, planar, derivative_rule
    )
    variants = [str(Variant(v)) for v in (variants or DEFAULT_VARIANTS)]
    if not isinstance(jobs, int) or jobs < 1:
        raise ArgumentError(f"jobs: expected a positive number of worker processes, got {jobs!r}")
    if not isinstance(trials, int) or trials < 1:
        raise ArgumentError(f"trials: expected a positive number of random points, got {trials!r}")
    n = len(chain.joints)

    if engine == "symbolic":
        splitting = split and robot is None
        problems = (
            [(k, part) for k in range(1, n + 1) for part in ("mass", "inertia")]
            if splitting
            else [(None, "all")]
        )
        # A weighted variant's exact 1/2 needs rational coefficients.
        weighted = any(not Variant(v).is_paper for v in variants)
        spec = {"engine": "symbolic", "polynomials": polynomials, "rational": robot is not None or weighted}
    else:
        problems = [(None, "all")]
        spec = {"engine": "exact", "trials": trials, "seed": seed}
    runs = _solve(chain, problems, spec, variants, jobs, exhaustive, progress)
    results = _merge(variants, problems, runs)
    first = next(iter(runs.values()))
    common = {name: all(run.common[name] is None for run in runs.values()) for name in first.common}

    exact_info = None
    if engine == "exact":
        exact_info = _schwartz_zippel(chain, variants, trials, seed, results)
    # Degenerate: every angular velocity parallel (planar, or fewer than two joints that turn).
    turning = sum(kind_of_letter(letter).turns for letter in chain.joints)
    planar_chain = planar or turning < 2 or (robot is not None and _is_planar(robot))
    return VerifyReport(
        dof=n,
        joints=chain.joints,
        engine=engine,
        formulation=formulation,
        polynomials=polynomials if engine == "symbolic" else None,
        variants=results,
        common=common,
        method=_method(engine, formulation, robot is not None, len(problems)),
        seconds=time.perf_counter() - started,
        tasks=len(problems),
        exhaustive=exhaustive or jobs > 1,
        jobs=jobs,
        planar=planar_chain,
        robot=robot_info,
        exact=exact_info,
    )


# --- arguments ---------------------------------------------------------------------------


def _polynomials(polynomials, backend):
    """``polynomials=``, or its old name ``backend=`` (kept so existing scripts run); default flint."""
    if backend is not None and polynomials is not None and backend != polynomials:
        raise ArgumentError(
            f"polynomials: {polynomials!r} and its old name backend={backend!r} disagree; give one"
        )
    chosen = polynomials if polynomials is not None else backend if backend is not None else "flint"
    if chosen not in POLYNOMIAL_LIBRARIES:
        name = "polynomials" if polynomials is not None else "backend"
        raise ArgumentError(f"{name}: expected one of {', '.join(POLYNOMIAL_LIBRARIES)}, got {chosen!r}")
    return chosen


def _chain(dof, joints, robot, engine, formulation, polynomials, planar, derivative_rule):
    if engine not in ENGINES:
        raise ArgumentError(f"engine: expected one of {', '.join(ENGINES)}, got {engine!r}")
    if robot is not None:
        if not isinstance(robot, Robot):
            raise ArgumentError(f"robot: expected a symne Robot, got {type(robot).__name__}")
        if dof is not None or joints is not None:
            raise ArgumentError("robot: give either a robot or dof/joints, not both")
        if planar:
            raise ArgumentError("planar: applies to general chains; a robot's planarity is detected")
        if formulation not in ("world", "robot"):
            raise ArgumentError("formulation: a robot is verified in its own frames (no --formulation)")
        exact = exact_constants(robot)
        info = {
            "name": robot.name,
            "fingerprint": robot.fingerprint(),
            "exact": exact.exact,
            "max_deviation": exact.max_deviation,
            "notes": list(exact.notes),
        }
        return RobotChain(exact), "robot", info
    if formulation not in FORMULATIONS:
        raise ArgumentError(f"formulation: expected one of {', '.join(FORMULATIONS)}, got {formulation!r}")
    if joints is None:
        if dof is None:
            raise ArgumentError("dof: give the number of joints (or joints, or a robot)")
        if isinstance(dof, bool) or not isinstance(dof, int) or dof < 1:
            raise ArgumentError(f"dof: expected a positive number of joints, got {dof!r}")
        joints = "R" * dof
    else:
        joints = check_joints(joints.upper() if isinstance(joints, str) else joints)
        if dof is not None and dof != len(joints):
            raise ArgumentError(f"dof: {dof} does not match joints {joints!r} ({len(joints)} joints)")
    if formulation == "dh":
        if planar:
            raise ArgumentError("planar: supported by the world formulation only")
        if derivative_rule is not None:
            raise ArgumentError("derivative_rule: applies to the world formulation only")
        return DHChain(joints), "dh", None
    return WorldChain(joints, planar=planar, rule=derivative_rule or rigid_body_rule), "world", None


def _method(engine, formulation, is_robot, problems):
    frames = {
        "world": "free world-frame axes, points, inertias and masses (no trigonometry, no unit norms)",
        "dh": "symbolic DH rows, reduced modulo cos^2 + sin^2 = 1",
        "robot": "the robot's exact constants with symbolic (cos q, sin q), reduced modulo cos^2 + sin^2 = 1",
    }[formulation]
    how = (
        "exact polynomial identities"
        if engine == "symbolic"
        else "evaluation at random points of prime fields (Schwartz-Zippel)"
    )
    split = (
        f", by superposition over the links' mass and inertia parts ({problems} problems)"
        if problems > 1
        else ""
    )
    return f"{how} in {frames}{split}; time derivatives as dual numbers through the one NE* recursion"


# --- solving --------------------------------------------------------------------------------


def _problem_chain(chain, key):
    dof, part = key
    return chain if dof is None else chain.prefix(dof, part)


def _algebra(spec, chain):
    if spec["engine"] == "symbolic":
        return PolyAlgebra(chain.variables(), library=spec["polynomials"], rational=spec["rational"])
    return PrimeFieldAlgebra(trials=spec["trials"], seed=spec["seed"])


def _run(args):
    """One problem (or a share of its variants): build, sweep, judge.  Runs in workers too."""
    chain, key, spec, variants, form = args
    sub = _problem_chain(chain, key)
    alg = _algebra(spec, sub)
    return key, analyse(sub.build(alg), alg, variants=variants, form=form)


def cost(key) -> int:
    """The relative time of a problem, so that progress (and its ETA) counts time, not problems.

    Split problems grow with their link ``k``: measured with the world
    formulation (N = 16, one run), the mass part about as ``k^3.5`` and the
    inertia part as ``k^3``, so the last links take most of the run and an
    ETA that counted problems would promise far too little.
    """
    k, part = key
    if k is None:
        return 1
    return max(1, round(k**3.5 if part == "mass" else k**3))


def _solve(chain, problems, spec, variants, jobs, exhaustive, progress):
    """``{problem key: Findings}``, sequentially or in ``jobs`` worker processes.

    ``progress`` counts in units of :func:`cost`: each problem is worth its
    cost once for its common part and once per variant.
    """
    total = sum(cost(key) for key in problems) * (1 + len(variants))
    if progress:
        progress(total)
    runs = {}
    if jobs == 1:
        failed = set()
        for key in problems:
            form = None if exhaustive else [v for v in variants if v not in failed]
            sub = _problem_chain(chain, key)
            alg = _algebra(spec, sub)
            weight = cost(key)
            tick = (lambda: progress(None, weight)) if progress else None  # noqa: B023 - called in this loop
            found = analyse(sub.build(alg), alg, variants=variants, form=form, progress=tick)
            failed |= {v for v, f in found.variants.items() if f.get("skew") is not None}
            runs[key] = found
        return runs
    # Largest problems first; the largest ones are shared out by variant too.
    order = sorted(problems, key=lambda k: -(k[0] or 10**6))
    tasks = []
    for rank, key in enumerate(order):
        chunks = jobs if rank < 2 else 1
        for c in range(chunks):
            share = variants[c::chunks]
            if share:
                tasks.append((chain, key, spec, share, None))
    context = multiprocessing.get_context(
        "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
    )
    with context.Pool(jobs) as pool:
        for key, found in pool.imap_unordered(_run, tasks):
            common = key not in runs  # the common part counts once, however many shares a problem has
            if common:
                runs[key] = found
            else:
                runs[key].variants.update(found.variants)
                runs[key].seconds.update(found.seconds)
            if progress:
                progress(None, cost(key) * (len(found.variants) + common))
    return runs


def _merge(variants, problems, runs) -> list[VariantResult]:
    """Per variant: the first failure in problem order, and every check over all problems."""
    out = []
    for v in variants:
        witness, seconds = None, 0.0
        c_ok = ne_ok = torsion_free = True
        christoffel = True
        for key in problems:
            found = runs[key].variants[v]
            seconds += runs[key].seconds[v]
            c_ok &= found.get("c_matches_lagrange") is None
            ne_ok &= found.get("ne_matches_lagrange") is None
            if "torsion_free" not in found:
                torsion_free = None if torsion_free is True else torsion_free
            elif found["torsion_free"] is not None:
                torsion_free = False
            if "skew" not in found:
                if christoffel is True:
                    christoffel = None  # not formed here: undecided unless refuted elsewhere
            else:
                if found["skew"] is not None and witness is None:
                    witness = found["skew"].to_dict()
                    if key[0] is not None:
                        witness.update(link=key[0], part=key[1])
                if found.get("equals_christoffel") is not None:
                    christoffel = False
        out.append(
            VariantResult(
                variant=v,
                skew_consistent=witness is None,
                witness=witness,
                seconds=seconds,
                c_matches_lagrange=c_ok,
                ne_matches_lagrange=ne_ok,
                equals_christoffel=christoffel,
                torsion_free=torsion_free,
            )
        )
    return out


def _schwartz_zippel(chain, variants, trials, seed, results):
    """Degree bounds from the same sweeps, and the false-pass bound of each passing variant."""
    alg = DegreeAlgebra(chain.variables())
    # Degrees add under * and take the maximum under +, so a weighted term
    # c0 t0 + c1 t1 bounds both t0 and t1: the sweeps of one variant with
    # every weight strictly between 0 and 1 bound every variant's residuals.
    found = analyse(chain.build(alg), alg, variants=[CHRISTOFFEL])
    bound = max(alg.schwartz_zippel_degree(x) for x in found.variants[str(CHRISTOFFEL)].values())
    primes = PrimeFieldAlgebra(trials=trials, seed=seed).primes
    worst = 0
    for r in results:
        d = bound
        worst = max(worst, d)
        if r.skew_consistent:
            # Each trial is an independent point of its own field: a non-zero
            # residual of degree d vanishes at it with probability <= d / p.
            r.false_pass_bound = math.prod(min(1.0, d / p) for p in primes)
    return {
        "trials": trials,
        "primes": list(primes),
        "seed": seed,
        "degree_bound": worst,
        "false_pass_bound": math.prod(min(1.0, worst / p) for p in primes),
        "statement": (
            "a failure is exact (a non-zero residue proves a non-zero polynomial); a pass is wrong only if "
            "every trial's point is a root, probability <= prod(degree / p) by Schwartz-Zippel, unless p "
            "divides every coefficient of the residual"
        ),
    }


def _is_planar(robot: Robot) -> bool:
    """All axes of joints that turn parallel in the base frame (at q = 0, hence at every q).

    Then every angular velocity is parallel to that axis.
    """
    from ..link_terms import chain_constants

    orientation = np.eye(3)
    axes = []
    for jc in chain_constants(robot):
        orientation = orientation @ (jc.r_const + jc.r_cos).T  # link frame at q = 0, in the base
        axes.append((jc.kind.turns, orientation @ jc.axis))
    revolute = [a for turns, a in axes if turns]
    if not revolute:
        return False
    e = revolute[0] / np.linalg.norm(revolute[0])
    return all(np.linalg.norm(np.cross(e, a)) < 1e-9 * np.linalg.norm(a) for a in revolute)
