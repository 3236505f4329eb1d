"""The modified Newton-Euler recursion NE*, written once for every scalar type.

This is the only implementation of the recursion in symne.  Numeric, batched,
symbolic, dual-number and exact evaluation all call :func:`ne_star_sweep`, with
the scalars of their algebra in :class:`LinkTerms` and in the joint vectors.

Each link ``i`` works in its own frame (the paper's moving frames).  The joint
point ``P_i`` is a point on the axis of joint ``i`` fixed in link ``i - 1``;
the recursion carries the acceleration of the next joint point ``P_{i+1}``,
which for a standard DH chain is the paper's frame origin ``O_i``.  With
``rotation=None`` every link works in one common frame, which is the
world-frame, trig-free formulation used by the symbolic proof.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from .algebra import add, cross, dot, matTvec, matvec, mul, vadd, vneg, vscale
from .variants import Variant

Scalar = Any
Vector = Any  # a 3-tuple of scalars, or None for zero


@dataclass(frozen=True)
class LinkTerms:
    """What the recursion needs of one link, in that link's frame.

    Attributes
    ----------
    rotation : 3x3 tuple of scalars or None
        Maps vectors from the parent link's frame into this link's frame
        (``None``: the frames coincide).
    axis : vector
        Unit vector of the joint axis ``z_{i-1}``.
    spin, slide : scalar or None
        The joint's motion subspace (:mod:`symne.joints`): link ``i`` moves
        relative to link ``i - 1`` with angular velocity ``spin qd_i z`` and
        linear velocity ``slide qd_i z``.  ``None`` is an exact zero and the
        int 1 folds, so a revolute joint (``1, None``) and a prismatic one
        (``None, 1``) cost only their own terms; a helical joint is
        ``(1, pitch)``.
    to_next : vector
        ``r_{i-1,i}``: from joint point ``P_i`` to joint point ``P_{i+1}``.
    next_to_com : vector
        ``r_{i,Bi}``: from ``P_{i+1}`` to the centre of mass.
    to_com : vector
        From ``P_i`` to the centre of mass (``to_next + next_to_com``).
    mass : scalar
    inertia : 3x3 tuple of scalars
        About the centre of mass, in this frame.
    rotor : scalar or None
        Reflected rotor inertia, added to the joint's own acceleration term.
    """

    rotation: Any
    axis: Vector
    spin: Scalar
    slide: Scalar
    to_next: Vector
    next_to_com: Vector
    to_com: Vector
    mass: Scalar
    inertia: Any
    rotor: Scalar = None


def _quadratic(w, w_a, r, weight, pair, w_dot_w_a):
    """``w x (w_a x r)`` at weight 0, ``w_a x (w x r)`` at weight 1, their mix in between.

    The mix ``c0 w x (w_a x r) + c1 w_a x (w x r)`` with ``c0 + c1 = 1`` is, by
    the vector triple product, ``c0 (w.r) w_a + c1 (w_a.r) w - (w.w_a) r``:
    three dot products (one shared by the link's two terms) instead of four
    cross products.
    """
    if weight == 0:
        return cross(w, cross(w_a, r))
    if weight == 1:
        return cross(w_a, cross(w, r))
    if r is None:
        return None
    c0, c1 = pair
    return vadd(vscale(mul(c0, dot(w, r)), w_a), vscale(mul(c1, dot(w_a, r)), w), vneg(vscale(w_dot_w_a, r)))


def _mixed_axis(weight, pair, s0, v0, s1, v1, z):
    """``s0 (v0 x z)`` at weight 0, ``s1 (v1 x z)`` at weight 1, ``(c0 s0 v0 + c1 s1 v1) x z`` between."""
    if weight == 0:
        return vscale(s0, cross(v0, z))
    if weight == 1:
        return vscale(s1, cross(v1, z))
    c0, c1 = pair
    return cross(vadd(vscale(mul(c0, s0), v0), vscale(mul(c1, s1), v1)), z)


def variant_pairs(v: Variant, constant):
    """Per bit, the scalars ``(1 - b, b)`` of a fractional weight ``b`` (``None`` for 0 and 1)."""
    out, made = [], {}
    for b in v.weights:
        if b in (0, 1):
            out.append(None)
            continue
        for x in (1 - b, b):
            if x not in made:
                made[x] = constant(x)
        out.append((made[1 - b], made[b]))
    return out


def _project(weight, v, z):
    """``weight * v.z``, or an exact zero when the weight is (without forming ``v.z``)."""
    return None if weight is None else mul(weight, dot(v, z))


def _at(values, i):
    return None if values is None else values[i]


def forward_step(link: LinkTerms, v: Variant, pair, w, w_a, dw, acc, qd_i, qd_a_i, qdd_i):
    """One link of the forward recursion: the parent's ``w, w_a, dw, acc`` (in its frame) to this link's.

    ``v`` and ``pair`` are the sweep's variant and its weights (:func:`variant_pairs`);
    ``acc`` is the acceleration of joint point ``P_i``.  Returns ``(w, w_a, dw, acc, acc_com)``
    in this link's frame: ``acc`` is now that of ``P_{i+1}``, ``acc_com`` that of the centre of mass.
    :func:`ne_star_sweep` calls it for each link; code generation runs it on a generic link.
    """
    z = link.axis
    w_prev = matvec(link.rotation, w)
    w_a_prev = matvec(link.rotation, w_a)
    dw = matvec(link.rotation, dw)
    acc = matvec(link.rotation, acc)  # acceleration of P_i, now in frame i

    # The term qd_i * (w x z), from the axis z turning with the parent
    # link; bit i1 picks which velocity turns it (AAR' for revolute joints).
    turning_axis = _mixed_axis(v.aar, pair[0], qd_i, w_a_prev, qd_a_i, w_prev, z)

    spin, slide = link.spin, link.slide
    if spin is None:
        w, w_a = w_prev, w_a_prev
    else:
        w = vadd(w_prev, vscale(mul(spin, qd_i), z))
        w_a = vadd(w_a_prev, vscale(mul(spin, qd_a_i), z))
        dw = vadd(dw, vscale(mul(spin, qdd_i), z), vscale(spin, turning_axis))
    linear = None
    if slide is not None:
        # Sliding along a turning axis: 2 qd_i (w x z) splits into the
        # turning-axis term above and w x (qd_i z) from the sliding
        # velocity, whose factors follow bit i2 as in LAR'.  Both are
        # taken with the parent's w (the joint's own spin is along z, so
        # w x z is the same), and all of it scales by ``slide``: a
        # helical joint acts as a revolute joint followed by a coaxial
        # prismatic one moving ``slide qd_i``.
        sliding = _mixed_axis(v.origin, pair[1], qd_a_i, w_prev, qd_i, w_a_prev, z)
        linear = vscale(slide, vadd(vscale(qdd_i, z), turning_axis, sliding))
    w_dot_w_a = dot(w, w_a) if pair[1] or pair[2] else None

    # LAR': acceleration of the next joint point P_{i+1}.
    r = link.to_next
    acc = vadd(acc, linear, cross(dw, r), _quadratic(w, w_a, r, v.origin, pair[1], w_dot_w_a))
    # LAR: acceleration of the centre of mass.
    rb = link.next_to_com
    acc_com = vadd(acc, cross(dw, rb), _quadratic(w, w_a, rb, v.com, pair[2], w_dot_w_a))
    return w, w_a, dw, acc, acc_com


def backward_step(link: LinkTerms, v: Variant, pair, nxt, f, tau, w, w_a, alpha, acc_com, qdd_i):
    """One link of the backward recursion: the wrench on link ``i`` from ``i + 1`` to the one on ``i - 1``.

    ``f, tau`` are in frame ``i + 1`` and ``nxt`` is that frame's rotation (``None`` after the
    last link); ``w, w_a, alpha, acc_com`` are the link's from :func:`forward_step`.  Returns
    ``(f, tau, u_i)``: the force and the moment about ``P_i`` in frame ``i``, and the joint's ``u_i``.
    """
    f_next = matTvec(nxt, f)
    tau_next = matTvec(nxt, tau)
    f = vadd(f_next, vscale(link.mass, acc_com))
    if v.torque == 0:
        gyro = cross(w, matvec(link.inertia, w_a))
    elif v.torque == 1:
        gyro = cross(w_a, matvec(link.inertia, w))
    else:
        c0, c1 = pair[3]
        t0, t1 = cross(w, matvec(link.inertia, w_a)), cross(w_a, matvec(link.inertia, w))
        gyro = vscale(c0, vadd(t0, t1)) if c0 is c1 else vadd(vscale(c0, t0), vscale(c1, t1))
    # TR: moment about the joint point P_i.
    tau = vadd(
        tau_next,
        vneg(cross(f, link.to_com)),
        cross(f_next, link.next_to_com),
        matvec(link.inertia, alpha),
        gyro,
    )
    # The force projection onto the motion subspace: u = spin tau.z + slide f.z.
    force = add(_project(link.spin, tau, link.axis), _project(link.slide, f, link.axis))
    return f, tau, add(force, mul(link.rotor, qdd_i))


def ne_star_sweep(
    links: Sequence[LinkTerms],
    qd: Sequence[Scalar] | None,
    qd_a: Sequence[Scalar] | None,
    qdd: Sequence[Scalar] | None,
    variant: Variant | str = "0001",
    base_acceleration: Vector = None,
    constant=float,
) -> list[Scalar]:
    """One sweep of ``NE*(q, qd, qd_a, qdd)``: the joint forces and torques.

    Parameters
    ----------
    links : sequence of LinkTerms
        The chain at configuration ``q``, base to tip.
    qd, qd_a, qdd : sequences of N scalars, or None for zero
        Joint velocity, auxiliary velocity and acceleration.
    variant : Variant or str
        Which factor of each velocity-quadratic term takes ``qd_a`` (a bit),
        or in which proportion (a weight: ``"christoffel"`` has every weight 1/2).
    base_acceleration : vector or None
        Acceleration of the base, ``-g`` to include gravity, ``None`` without.
    constant : callable
        Turns an exact :class:`~fractions.Fraction` (a weight such as 1/2)
        into a scalar of the algebra; used only by weighted variants.  The
        default ``float`` suits floats and NumPy arrays; exact algebras pass
        their own (``Fraction``, ``sympy.Rational``, a prime field's inverse of 2).

    Returns
    -------
    list of scalars
        ``u_i`` for each joint; ``None`` where the result is exactly zero.
    """
    v = Variant(variant)
    pair = variant_pairs(v, constant)
    n = len(links)
    omega, omega_a, alpha, acc_com = [None] * n, [None] * n, [None] * n, [None] * n

    # Forward recursion: velocities and accelerations, base to tip.
    w = w_a = dw = None
    acc = base_acceleration
    for i, link in enumerate(links):
        w, w_a, dw, acc, acc_com[i] = forward_step(
            link, v, pair, w, w_a, dw, acc, _at(qd, i), _at(qd_a, i), _at(qdd, i)
        )
        omega[i], omega_a[i], alpha[i] = w, w_a, dw

    # Backward recursion: forces and torques, tip to base.
    u = [None] * n
    f = tau = None  # of link i + 1 on link i, in frame i + 1
    for i in range(n - 1, -1, -1):
        nxt = links[i + 1].rotation if i + 1 < n else None
        f, tau, u[i] = backward_step(
            links[i], v, pair, nxt, f, tau, omega[i], omega_a[i], alpha[i], acc_com[i], _at(qdd, i)
        )
    return u
