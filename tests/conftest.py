"""Shared test set-up: a reproducible hypothesis profile and random robot builders.

Hypothesis runs derandomized (a fixed seed derived from each test) with few
examples, so CI is reproducible and the default suite stays fast;
``HYPOTHESIS_PROFILE=thorough`` runs many more examples, still derandomized.

The seeded builders (``random_robot``) are plain functions of a NumPy generator, so the Pinocchio
tests and the identity tests share them (``from conftest import ...``) and a
failing example is rebuilt from its seed alone.  The hypothesis strategies
(``robots``, ``spatial_robots``) draw every number of the robot instead, so a
failure shrinks to a short chain of simple links.
"""

from __future__ import annotations

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, settings
from hypothesis import strategies as st

from symne import DH, Inertia, Joint, Link, Origin, Robot
from symne.transforms import rpy_matrix

settings.register_profile(
    "ci",
    max_examples=12,
    derandomize=True,
    deadline=None,
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile("thorough", parent=settings.get_profile("ci"), max_examples=300)
# tests/mutate.py: find a failure and stop (no shrinking, no example database).
settings.register_profile(
    "mutation", parent=settings.get_profile("ci"), phases=[Phase.explicit, Phase.generate], database=None
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

# symne.compile (the default backend="auto" of the control code) caches its builds per user; the tests
# keep theirs apart, under .pytest_cache, where a later run finds them (keyed by symne's source).
os.environ.setdefault(
    "SYMNE_CACHE_DIR", os.path.join(os.path.dirname(os.path.dirname(__file__)), ".pytest_cache", "symne")
)

PLACEMENTS = ("dh", "mdh", "origin")

# --- no silent skips in CI ----------------------------------------------------------
#
# A test skips when what it needs is missing (a C compiler, Pinocchio, the
# Robotics Toolbox, setpriv to drop root's privileges).  CI has all of them,
# so .ci/run sets SYMNE_STRICT_SKIPS=1 and any skip there, of a test or of a
# whole module (a failed importorskip), is reported as a failure instead.
STRICT_SKIPS = os.environ.get("SYMNE_STRICT_SKIPS") == "1"


def _fail_a_skip(report):
    if STRICT_SKIPS and report.skipped and not hasattr(report, "wasxfail"):
        reason = report.longrepr[2] if isinstance(report.longrepr, tuple) else str(report.longrepr)
        report.outcome = "failed"
        report.longrepr = f"SYMNE_STRICT_SKIPS=1 turns this skip into a failure: {reason}"


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    _fail_a_skip(outcome.get_result())


@pytest.hookimpl(hookwrapper=True)
def pytest_make_collect_report(collector):
    outcome = yield
    _fail_a_skip(outcome.get_result())


def random_inertia(rng: np.random.Generator, mass: float) -> Inertia:
    """A physical inertia about the centre of mass with products of inertia.

    Principal moments ``y + z, x + z, x + y`` of positive ``x, y, z`` (second
    moments of a mass distribution) meet the triangle inequality by
    construction; a random rotation fills in the off-diagonal terms.
    """
    x, y, z = mass * rng.uniform(0.002, 0.05, 3)
    rot = rpy_matrix(rng.uniform(-np.pi, np.pi, 3))
    return Inertia.from_matrix(rot @ np.diag([y + z, x + z, x + y]) @ rot.T)


def random_link(rng: np.random.Generator, name: str) -> Link:
    mass = float(rng.uniform(0.5, 5.0))
    return Link(
        name=name,
        mass=mass,
        com=tuple(rng.uniform(-0.15, 0.15, 3)),
        inertia=random_inertia(rng, mass),
        inertia_rpy=tuple(rng.uniform(-np.pi, np.pi, 3)),
    )


def random_placement(rng: np.random.Generator, kind: str):
    """A generic (spatial) placement: no parallel or intersecting axes by accident."""
    if kind == "origin":
        return Origin(
            xyz=tuple(rng.uniform(-0.3, 0.3, 3)),
            rpy=tuple(rng.uniform(-np.pi, np.pi, 3)),
            axis=tuple(rng.normal(size=3)),
        )
    return DH(
        alpha=float(rng.uniform(-np.pi, np.pi)),
        a=float(rng.uniform(-0.3, 0.3)),
        d=float(rng.uniform(-0.3, 0.3)),
        theta=float(rng.uniform(-np.pi, np.pi)),
        modified=kind == "mdh",
    )


def random_robot(
    rng: np.random.Generator,
    dof: int,
    placements=PLACEMENTS,
    prismatic: bool = True,
    rotors: bool = True,
    gravity=None,
    helical: bool = False,
) -> Robot:
    """A random spatial serial robot.

    Parameters
    ----------
    placements : kinds to draw joint placements from ("dh", "mdh", "origin")
    prismatic : let about one joint in four be prismatic (keeping at least two
        revolute joints, so M depends on q and the Coriolis terms are not zero)
    rotors : give joints random reflected rotor inertias
    gravity : 3 numbers, or None for a random direction of magnitude 9.81
    helical : make about one joint in three of the others helical, with a pitch
        in (-0.1, 0.1) m/rad (off by default, so the other draws stay as they were)
    """
    slides = rng.uniform(size=dof) < 0.25 if prismatic else np.zeros(dof, dtype=bool)
    while dof - slides.sum() < min(2, dof):
        slides[np.flatnonzero(slides)[0]] = False
    screws = (rng.uniform(size=dof) < 1 / 3) & ~slides if helical else np.zeros(dof, dtype=bool)
    joints = []
    previous = None
    for i in range(dof):
        kind = placements[int(rng.integers(len(placements)))]
        if kind == "dh" and previous == "mdh":
            # A standard row turns about the parent frame's z, which a modified
            # row put on its own joint axis: the two joints would be coaxial.
            kind = "mdh"
        previous = kind
        joint_type = "prismatic" if slides[i] else "helical" if screws[i] else "revolute"
        pitch = float(rng.uniform(-0.1, 0.1)) if screws[i] else None
        joints.append(
            Joint(
                name=f"j{i + 1}",
                type=joint_type,
                placement=random_placement(rng, kind),
                link=random_link(rng, f"link{i + 1}"),
                rotor_inertia=float(rng.uniform(0.0, 2e-4)) if rotors else 0.0,
                gear_ratio=float(rng.uniform(20.0, 160.0)) if rotors else 1.0,
                pitch=pitch,
            )
        )
    if gravity is None:
        direction = rng.normal(size=3)
        gravity = 9.81 * direction / np.linalg.norm(direction)
    return Robot(f"random{dof}", joints, gravity=tuple(float(g) for g in gravity))


def planar_robot(rng: np.random.Generator, dof: int) -> Robot:
    """All axes parallel (standard DH with alpha = 0): the degenerate case where every variant passes."""
    joints = [
        Joint(
            name=f"j{i + 1}",
            type="revolute",
            placement=DH(alpha=0.0, a=float(rng.uniform(0.1, 0.5)), d=0.0, theta=float(rng.uniform(-1, 1))),
            link=Link(
                f"link{i + 1}",
                float(rng.uniform(0.5, 5.0)),
                com=(float(rng.uniform(-0.3, 0)), float(rng.uniform(-0.05, 0.05)), 0.0),
                inertia=Inertia(0.01, 0.02, float(rng.uniform(0.01, 0.03))),
            ),
        )
        for i in range(dof)
    ]
    return Robot(f"planar{dof}", joints, gravity=(0.0, -9.81, 0.0))


def random_state(rng: np.random.Generator, robot: Robot, batch=()) -> dict[str, np.ndarray]:
    """Random ``q, qd, qd_a, qdd`` (prismatic positions kept short), each of shape ``batch + (N,)``."""
    n = robot.dof
    shape = tuple(batch) + (n,)
    prismatic = np.array([j.type == "prismatic" for j in robot.joints])
    q = np.where(prismatic, rng.uniform(-0.3, 0.3, shape), rng.uniform(-np.pi, np.pi, shape))
    return {
        "q": q,
        "qd": rng.uniform(-2.0, 2.0, shape),
        "qd_a": rng.uniform(-2.0, 2.0, shape),
        "qdd": rng.uniform(-5.0, 5.0, shape),
    }


def rel_err(a, b) -> float:
    """Largest entrywise difference, relative to the largest entry of either side."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    scale = max(float(np.max(np.abs(a), initial=0.0)), float(np.max(np.abs(b), initial=0.0)), 1e-300)
    return float(np.max(np.abs(a - b), initial=0.0)) / scale


# --- hypothesis strategies that draw the robot itself ----------------------------------
#
# Every number of the robot is drawn by hypothesis, so a failing example
# shrinks to a short chain of simple links.  The bounds keep the geometry
# generic even at their ends (where shrinking goes): link lengths, twists,
# centres of mass and the gaps between principal moments stay away from zero,
# since a zero there can hide a variant bit (an isotropic inertia makes
# w x (I w) vanish, a centre of mass on the joint point the LAR term).

seeds = st.integers(min_value=0, max_value=2**32 - 1)
_PI = float(np.pi)
_angles = st.floats(-_PI, _PI)


def _away_from_zero(low: float, high: float):
    """Numbers with ``low <= |x| <= high``, either sign."""
    return st.builds(lambda sign, x: sign * x, st.sampled_from([1.0, -1.0]), st.floats(low, high))


def _unit_vectors(min_polar: float = 0.3):
    """Unit vectors from spherical angles, polar angle in ``[min_polar, pi - min_polar]``."""

    def unit(polar, azimuth):
        return (
            float(np.sin(polar) * np.cos(azimuth)),
            float(np.sin(polar) * np.sin(azimuth)),
            float(np.cos(polar)),
        )

    return st.builds(unit, st.floats(min_polar, _PI - min_polar), _angles)


@st.composite
def inertias(draw, mass: float) -> Inertia:
    """A physical inertia about the centre of mass: PSD with the triangle inequality by construction.

    Principal moments ``b + c, a + c, a + b`` of positive second moments
    ``a < b < c`` (distinct, so no two principal moments are equal), turned by
    a random rotation so the products of inertia are non-zero.
    """
    a = mass * draw(st.floats(0.002, 0.02))
    b = a + mass * draw(st.floats(0.004, 0.02))
    c = b + mass * draw(st.floats(0.004, 0.02))
    rot = rpy_matrix([draw(_angles) for _ in range(3)])
    return Inertia.from_matrix(rot @ np.diag([b + c, a + c, a + b]) @ rot.T)


@st.composite
def links(draw, name: str) -> Link:
    mass = draw(st.floats(0.5, 5.0))
    return Link(
        name=name,
        mass=mass,
        com=tuple(draw(_away_from_zero(0.02, 0.15)) for _ in range(3)),
        inertia=draw(inertias(mass)),
        inertia_rpy=tuple(draw(_angles) for _ in range(3)),
    )


def placements(kind: str):
    """A generic placement of the given kind ("dh", "mdh" or "origin")."""
    if kind == "origin":
        return st.builds(
            Origin,
            xyz=st.tuples(*[_away_from_zero(0.05, 0.3)] * 3),
            rpy=st.tuples(_angles, _angles, _angles),
            axis=_unit_vectors(),
        )
    return st.builds(
        DH,
        alpha=_away_from_zero(0.3, _PI - 0.3),
        a=_away_from_zero(0.05, 0.3),
        d=_away_from_zero(0.05, 0.3),
        theta=_angles,
        modified=st.just(kind == "mdh"),
    )


@st.composite
def robots(draw, min_dof=2, max_dof=7, placements_from=PLACEMENTS, prismatic=True, rotors=True):
    """Strategy: a random spatial serial robot, every number drawn (see :func:`random_robot`).

    At least ``min(2, dof)`` joints stay revolute, so M depends on q and the
    Coriolis terms are not zero.
    """
    dof = draw(st.integers(min_dof, max_dof))
    types = [
        draw(st.sampled_from(("revolute", "prismatic") if prismatic else ("revolute",))) for _ in range(dof)
    ]
    while types.count("revolute") < min(2, dof):
        types[types.index("prismatic")] = "revolute"
    joints, previous = [], None
    for i in range(dof):
        kind = draw(st.sampled_from(placements_from))
        if kind == "dh" and previous == "mdh":  # coaxial joints otherwise (see random_robot)
            kind = "mdh"
        previous = kind
        joints.append(
            Joint(
                name=f"j{i + 1}",
                type=types[i],
                placement=draw(placements(kind)),
                link=draw(links(f"link{i + 1}")),
                rotor_inertia=draw(st.floats(1e-5, 2e-4)) if rotors else 0.0,
                gear_ratio=draw(_away_from_zero(20.0, 160.0)) if rotors else 1.0,
            )
        )
    gravity = tuple(9.81 * x for x in draw(_unit_vectors(0.0)))
    return Robot(f"drawn{dof}", joints, gravity=gravity)


def spatial_robots(min_dof: int = 2, max_dof: int = 7, placements=PLACEMENTS, **options):
    """Strategy: ``(robot, rng)``, a drawn spatial robot and a seeded generator for its states."""
    return st.tuples(
        robots(min_dof, max_dof, placements_from=placements, **options),
        seeds.map(np.random.default_rng),
    )
