"""The Christoffel ``C`` and ``M`` by composite bodies: the N columns of NE* (weights 1/2) at once.

Column ``j`` of the Christoffel ``C`` is the sweep ``NE*_0(q, qd, e_j, 0)`` with
every bit weighted 1/2 (:mod:`symne.recursion`).  N such sweeps cost N full
link steps each; this module computes the same N columns together, the way
Pinocchio's ``computeCoriolisMatrix`` does (Echeandia and Wensing 2021), by
writing the sweep in spatial vectors about one point fixed at this instant:

* with ``qd_a = e_j`` the auxiliary velocity of every link ``k`` from ``j`` on
  is ``S_j``, joint ``j``'s motion vector, and the velocity-product terms,
  each weighted 1/2, give link ``k`` the acceleration
  ``v_j x S_j - 1/2 v_k x S_j``;
* so link ``k``'s force is ``I_k (v_j x S_j) + B_k S_j`` with its Coriolis
  tensor ``B_k = 1/2 (v_k x* I_k - I_k v_k x + X(I_k v_k))``, where
  ``X(h) u = u x* h``: the weighted gyroscopic term and the
  ``-1/2 v_k x S_j`` part of the acceleration, both linear in ``S_j``;
* about a fixed point forces add without moment arms, so joint ``i`` sees the
  sum over the links from ``m = max(i, j)`` on:
  ``C_ij = S_i . (BC_m S_j + IC_m (v_j x S_j))`` with the subtree sums
  ``IC_m = sum_{k >= m} I_k`` and ``BC_m = sum_{k >= m} B_k``.

``v x* I - I v x`` is ``dI/dt``, symmetric, and ``X(h)`` is skew and linear in
``h``; so ``BC_m = 1/2 (dIC_m/dt + X(h_m))`` needs only the subtree sums of
the inertia rates and of the momenta ``h = I v``.  Each entry of ``C`` is then
one or two 6-vector dot products: ``S_i . F_j`` with
``F_j = BC_j S_j + IC_j (v_j x S_j)`` on and above the diagonal, and
``G_i . S_j + H_i . (v_j x S_j)`` with ``G_i = BC_i^T S_i`` and
``H_i = IC_i S_i`` below it.  ``M_ij = H_i . S_j`` (``i >= j``) comes from the
same quantities: the composite-rigid-body algorithm.

This evaluates what the recursion defines; it defines nothing new.  Only the
Christoffel ``C`` has this spatial form (the paper's bit variants choose factors
of point accelerations; none of the spatial tensors tests/test_composite.py tries reproduces them),
and the tests hold it to the N sweeps of :func:`symne.recursion.ne_star_sweep`.
Like the recursion it is generic over the scalars, with ``None`` an exact zero:
code generation runs it on symengine expressions, the tests on floats.

Spatial vectors are pairs of 3-vectors, ``(angular, linear)`` for a motion and
``(moment, force)`` for a force, in the frame of the first link (fixed at this
instant; joint 1's axis and the first link's inertia are then constants) about
the first joint point.
"""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction
from typing import Any

from .algebra import add, cross, dot, matvec, mul, sub, total, vadd, vneg, vscale
from .recursion import LinkTerms

Scalar = Any
_UPPER = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))


def _add6(a, b):
    return (vadd(a[0], b[0]), vadd(a[1], b[1]))


def _neg6(a):
    return (vneg(a[0]), vneg(a[1]))


def _scale6(s, a):
    return (vscale(s, a[0]), vscale(s, a[1]))


def _dot6(a, b):
    """A force on a motion (or two motions, coordinate-wise): ``n.w + f.v``."""
    return add(dot(a[0], b[0]), dot(a[1], b[1]))


def motion_cross(a, b):
    """``a x b`` for motion vectors: ``(w x w2, w x v2 + v x w2)``."""
    return (cross(a[0], b[0]), vadd(cross(a[0], b[1]), cross(a[1], b[0])))


def force_cross(a, h):
    """``a x* h`` for a motion ``a`` and a force ``h``: ``(w x n + v x f, w x f)``."""
    return (vadd(cross(a[0], h[0]), cross(a[1], h[1])), cross(a[0], h[1]))


def _symmetric(entries):
    """A symmetric 3x3 tuple from its upper triangle, in :data:`_UPPER` order."""
    xx, xy, xz, yy, yz, zz = entries
    return ((xx, xy, xz), (xy, yy, yz), (xz, yz, zz))


def _matrix_sum(a, b):
    return tuple(tuple(add(x, y) for x, y in zip(ra, rb, strict=True)) for ra, rb in zip(a, b, strict=True))


class SpatialInertia:
    """A spatial inertia about the reference point: mass ``m``, first moment ``h = m c``, rotational ``J``.

    ``J = I_c + m (|c|^2 1 - c c^T)`` is about the reference point, a symmetric
    3x3 tuple.  A rate of change of an inertia has the same form with ``m = 0``.
    """

    def __init__(self, mass, first_moment, rotational):
        self.mass = mass
        self.first_moment = first_moment
        self.rotational = rotational

    def apply(self, motion):
        """``I (w, v) = (J w + h x v, m v - h x w)``."""
        w, v = motion
        h = self.first_moment
        return (vadd(matvec(self.rotational, w), cross(h, v)), vadd(vscale(self.mass, v), vneg(cross(h, w))))

    def __add__(self, other):
        return SpatialInertia(
            add(self.mass, other.mass),
            vadd(self.first_moment, other.first_moment),
            _matrix_sum(self.rotational, other.rotational),
        )

    def rate(self, velocity) -> SpatialInertia:
        """``dI/dt = v x* I - I v x`` for a body moving with ``velocity = (w, nu)``.

        ``dh/dt = m nu + w x h`` and ``dJ/dt = A + A^T - h nu^T - nu h^T + 2 (nu.h) 1`` with
        ``A = [w]x J``: six and three entries, where the 6x6 products would take 36.
        """
        w, nu = velocity
        h, j = self.first_moment, self.rotational
        a = None if w is None else [cross(w, tuple(row[c] for row in j)) for c in range(3)]  # columns
        nu_h = dot(nu, h)
        entries = []
        for r, c in _UPPER:
            x = None if a is None else add(a[c][r], a[r][c])
            if nu is not None and h is not None:
                x = sub(x, add(mul(h[r], nu[c]), mul(nu[r], h[c])))
                if r == c:
                    x = add(x, add(nu_h, nu_h))
            entries.append(x)
        return SpatialInertia(None, vadd(vscale(self.mass, nu), cross(w, h)), _symmetric(entries))


def _rotated(world, matrix):
    """``world @ matrix @ world.T`` of a symmetric ``matrix``: the upper triangle only, mirrored."""
    if world is None:
        return matrix
    rotated = [tuple(dot(world[a], tuple(row[c] for row in matrix)) for c in range(3)) for a in range(3)]
    return _symmetric([dot(rotated[r], world[c]) for r, c in _UPPER])


def _link_inertia(link: LinkTerms, world, com) -> SpatialInertia:
    """The link's spatial inertia about the reference point (from its mass, centre and central inertia)."""
    central = _rotated(world, link.inertia)
    first = vscale(link.mass, com)
    if first is None:
        return SpatialInertia(link.mass, None, central)
    # m (|c|^2 1 - c c^T), written with h = m c.
    h_c = dot(first, com)
    shift = _symmetric([sub(h_c if r == c else None, mul(first[r], com[c])) for r, c in _UPPER])
    return SpatialInertia(link.mass, first, _matrix_sum(central, shift))


def _next_world(world, rotation):
    """``world @ rotation.T``: a link's rotation into the reference frame from its parent's."""
    if rotation is None:
        return world
    if world is None:
        return tuple(tuple(rotation[b][a] for b in range(3)) for a in range(3))
    return tuple(tuple(total(*(mul(w[c], r[c]) for c in range(3))) for r in rotation) for w in world)


def link_motion(link: LinkTerms, world, point):
    """``S`` of the link's joint about the reference point: a spin about the axis through ``P_i``, a slide.

    ``world`` turns the link's frame into the reference frame (``None``: they coincide); ``point``
    is ``P_i`` from the reference point (``None``: it is the reference point).
    """
    axis = matvec(world, link.axis)
    linear = vadd(vscale(link.slide, axis), vscale(link.spin, cross(point, axis)))
    return (vscale(link.spin, axis), linear)


def link_inertia(link: LinkTerms, world, point) -> SpatialInertia:
    """The link's spatial inertia about the reference point (``world``, ``point``: as :func:`link_motion`)."""
    return _link_inertia(link, world, vadd(point, matvec(world, link.to_com)))


def column_vectors(motion, velocity, inertia: SpatialInertia, rate: SpatialInertia, momentum, half):
    """What row and column ``m`` of ``C`` and ``M`` need of joint ``m`` and the subtree from link ``m`` on.

    ``motion`` is ``S_m``, ``velocity`` link ``m``'s ``v_m``; ``inertia``, ``rate`` and ``momentum``
    are the subtree sums ``IC_m``, ``dIC_m/dt`` and ``h_m``.  Returns ``(above, tensor_row,
    inertia_row, motion_rate)``: ``F_m = BC_m S_m + IC_m (v_m x S_m)``, ``G_m = BC_m^T S_m``,
    ``H_m = IC_m S_m`` and ``v_m x S_m``, with ``2 BC_m S = dIC_m/dt S + S x* h_m`` and
    ``2 BC_m^T S = dIC_m/dt S - S x* h_m``.
    """
    motion_rate = motion_cross(velocity, motion)
    rate_s, twist = rate.apply(motion), force_cross(motion, momentum)
    above = _add6(_scale6(half, _add6(rate_s, twist)), inertia.apply(motion_rate))
    tensor_row = _scale6(half, _add6(rate_s, _neg6(twist)))
    return above, tensor_row, inertia.apply(motion), motion_rate


def coriolis_entry(i: int, j: int, motion_i, above_j, tensor_i, inertia_row_i, motion_j, motion_rate_j):
    """``C_ij``: ``S_i . F_j`` on and above the diagonal, ``G_i . S_j + H_i . (v_j x S_j)`` below it."""
    if i <= j:
        return _dot6(motion_i, above_j)
    return add(_dot6(tensor_i, motion_j), _dot6(inertia_row_i, motion_rate_j))


def mass_entry(inertia_row_i, motion_j):
    """``M_ij = H_i . S_j`` for ``i >= j`` (the composite-rigid-body algorithm)."""
    return _dot6(inertia_row_i, motion_j)


def christoffel_and_mass(links: Sequence[LinkTerms], qd: Sequence[Scalar], constant=float):
    """The Christoffel ``C(q, qd)`` and ``M(q)`` of a chain, by composite bodies.

    Parameters
    ----------
    links : sequence of LinkTerms
        The chain at ``q``, base to tip, as :func:`symne.link_terms.link_terms` builds it.
    qd : sequence of N scalars
    constant : callable
        Turns the exact 1/2 of the Coriolis tensor into a scalar of the algebra
        (``float`` suits floats and NumPy arrays; code generation passes an exact rational).

    Returns
    -------
    (C, M) : two N x N lists of lists of scalars (``None`` for exact zeros)
        ``M`` includes the reflected rotor inertias on its diagonal.
    """
    half = constant(Fraction(1, 2))
    n = len(links)
    motions, velocities, inertias, rates, momenta = [], [], [], [], []
    world = point = None  # rotation into the first link's frame; joint point P_i from P_1
    velocity = (None, None)
    for i, (link, rate) in enumerate(zip(links, qd, strict=True)):
        if i > 0:
            world = _next_world(world, link.rotation)
        motion = link_motion(link, world, point)
        velocity = _add6(velocity, _scale6(rate, motion))
        inertia = link_inertia(link, world, point)
        motions.append(motion)
        velocities.append(velocity)
        inertias.append(inertia)
        rates.append(inertia.rate(velocity))
        momenta.append(inertia.apply(velocity))
        point = vadd(point, matvec(world, link.to_next))

    # Subtree sums, tip to base, of the inertias, their rates and the momenta.
    subtree_inertia, subtree_rate, subtree_momentum = list(inertias), list(rates), list(momenta)
    for k in range(n - 2, -1, -1):
        subtree_inertia[k] = subtree_inertia[k + 1] + inertias[k]
        subtree_rate[k] = subtree_rate[k + 1] + rates[k]
        subtree_momentum[k] = _add6(subtree_momentum[k + 1], momenta[k])

    columns = [
        column_vectors(*args, half)
        for args in zip(motions, velocities, subtree_inertia, subtree_rate, subtree_momentum, strict=True)
    ]
    above, tensor_rows, inertia_rows, motion_rates = (list(x) for x in zip(*columns, strict=True))
    c = [[None] * n for _ in range(n)]
    mass = [[None] * n for _ in range(n)]
    for i in range(n):
        for j in range(n):
            c[i][j] = coriolis_entry(
                i, j, motions[i], above[j], tensor_rows[i], inertia_rows[i], motions[j], motion_rates[j]
            )
            if i > j:
                mass[i][j] = mass[j][i] = mass_entry(inertia_rows[i], motions[j])
        mass[i][i] = add(mass_entry(inertia_rows[i], motions[i]), links[i].rotor)
    return c, mass
