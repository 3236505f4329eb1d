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
        axis = matvec(world, link.axis)
        # S_i about the reference point: spin along the axis through P_i, slide along it.
        linear = vadd(vscale(link.slide, axis), vscale(link.spin, cross(point, axis)))
        motion = (vscale(link.spin, axis), linear)
        velocity = _add6(velocity, _scale6(rate, motion))
        inertia = _link_inertia(link, world, vadd(point, matvec(world, link.to_com)))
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

    motion_rates = [motion_cross(v, s) for v, s in zip(velocities, motions, strict=True)]  # v_j x S_j
    # 2 BC_m S and 2 BC_m^T S: dIC_m/dt S +- S x* h_m.
    above, inertia_rows, tensor_rows = [], [], []
    for m, s in enumerate(motions):
        rate_s, twist = subtree_rate[m].apply(s), force_cross(s, subtree_momentum[m])
        above.append(_add6(_scale6(half, _add6(rate_s, twist)), subtree_inertia[m].apply(motion_rates[m])))
        tensor_rows.append(_scale6(half, _add6(rate_s, _neg6(twist))))
        inertia_rows.append(subtree_inertia[m].apply(s))

    c = [[None] * n for _ in range(n)]
    mass = [[None] * n for _ in range(n)]
    for i in range(n):
        for j in range(n):
            if i <= j:
                c[i][j] = _dot6(motions[i], above[j])
            else:
                c[i][j] = add(_dot6(tensor_rows[i], motions[j]), _dot6(inertia_rows[i], motion_rates[j]))
                mass[i][j] = mass[j][i] = _dot6(inertia_rows[i], motions[j])
        mass[i][i] = add(_dot6(inertia_rows[i], motions[i]), links[i].rotor)
    return c, mass
