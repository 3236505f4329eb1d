"""Build a Pinocchio model from a symne robot: the independent cross-check.

Pinocchio (the ``pin`` package) is optional; it is imported when a function
here is called, with a clear error if it is missing.

Frames.  A symne joint ``i`` goes from the parent link frame through a fixed
``pre`` transform to the joint frame, moves about (or along) a unit axis, and
a fixed ``post`` transform takes the moved joint frame to link frame ``i``
(see :func:`symne.link_terms.placement_frames`; for standard DH ``pre`` is
the identity and ``post`` is ``Rz(theta) Tz(d) Tx(a) Rx(alpha)``).  Pinocchio
wants a fixed placement *before* each joint and a joint along one of its
supported axes.  So every Pinocchio joint frame is the symne joint frame
turned by a constant ``R_a`` that maps ``z`` onto the joint axis, the joint is
the kind's Pinocchio model along ``z`` (``RZ``, ``PZ``, or a helical joint
about ``z`` with the same pitch, :meth:`symne.joints.JointKind.pinocchio_model`;
rotation about ``a`` equals ``R_a Rz(q) R_a^T``), and the constant ``X_i = R_a^T * post_i`` from the
Pinocchio joint frame to the symne link frame is folded into the next joint's
placement and into link ``i``'s inertia.  A frame named after each symne link
is added at ``X_i``, so link poses can be compared too.
"""

from __future__ import annotations

import numpy as np

from ..errors import ArgumentError, ArgumentTypeError, pip_install
from ..link_terms import placement_frames
from ..model import Robot

__all__ = [
    "to_pinocchio",
    "pinocchio_configuration",
    "import_pinocchio",
    "reduced_urdf_model",
    "dynamics_errors",
]


def import_pinocchio():
    """The ``pinocchio`` module, or an ImportError that says how to get it."""
    try:
        import pinocchio
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(f"symne.interop.pinocchio needs Pinocchio: {pip_install('pin')}") from exc
    return pinocchio


def _z_onto(axis: np.ndarray) -> np.ndarray:
    """A rotation ``R`` with ``R @ e_z == axis`` (axis a unit vector)."""
    z = np.array([0.0, 0.0, 1.0])
    c = float(z @ axis)
    if c > 1.0 - 1e-15:
        return np.eye(3)
    if c < -1.0 + 1e-15:  # half turn about x; any axis normal to z would do
        return np.diag([1.0, -1.0, -1.0])
    v = np.cross(z, axis)
    s = np.linalg.norm(v)
    k = v / s
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + s * kx + (1.0 - c) * (kx @ kx)


def to_pinocchio(robot: Robot):
    """A ``pinocchio.Model`` with the same kinematics and dynamics as ``robot``.

    Parameters
    ----------
    robot : symne.Robot

    Returns
    -------
    pinocchio.Model
        One ``RZ``, ``PZ`` or helical joint per symne joint, in order (``nq == nv ==
        robot.dof``, configuration vectors are symne's), link inertias at
        their centres of mass in rotated inertial frames, the reflected rotor
        inertias ``gear_ratio**2 * rotor_inertia`` in ``model.armature``, and
        the robot's gravity in ``model.gravity``.
    """
    pin = import_pinocchio()
    if not isinstance(robot, Robot):
        raise ArgumentTypeError(f"robot: expected a symne Robot, got {type(robot).__name__}")
    model = pin.Model()
    model.name = robot.name
    parent = 0  # the universe joint
    parent_frame = 0
    # The symne link frame of the previous joint, seen from its Pinocchio joint frame.
    offset_r, offset_p = np.eye(3), np.zeros(3)
    for joint in robot.joints:
        r_pre, p_pre, axis, r_post, p_post = placement_frames(joint.placement)
        r_a = _z_onto(axis)
        # Placement = X_{i-1} * pre * R_a.
        placement = pin.SE3(offset_r @ r_pre @ r_a, offset_r @ p_pre + offset_p)
        joint_model = joint.kind.pinocchio_model(pin, joint.pitch)
        joint_id = model.addJoint(parent, joint_model, placement, joint.name)
        # X_i = R_a^T * post: Pinocchio joint frame -> symne link frame.
        offset_r, offset_p = r_a.T @ r_post, r_a.T @ p_post
        link = joint.link
        com = offset_r @ np.asarray(link.com, dtype=float) + offset_p
        inertia = offset_r @ link.inertia_in_link_frame() @ offset_r.T
        model.appendBodyToJoint(joint_id, pin.Inertia(float(link.mass), com, inertia), pin.SE3.Identity())
        parent_frame = model.addFrame(
            pin.Frame(
                link.name or f"link_{joint_id}",
                joint_id,
                parent_frame,
                pin.SE3(offset_r, offset_p),
                pin.FrameType.BODY,
            )
        )
        parent = joint_id
    model.armature = np.array([j.reflected_inertia for j in robot.joints], dtype=float)
    model.gravity = pin.Motion(np.asarray(robot.gravity, dtype=float), np.zeros(3))
    return model


def pinocchio_configuration(model, q) -> np.ndarray:
    """Pinocchio's configuration vector for joint positions ``q`` (one per velocity).

    Models from :func:`to_pinocchio` take ``q`` as it is; models loaded from
    URDF may hold unbounded ("continuous") revolute joints, whose
    configuration is ``(cos q, sin q)``.
    """
    q = np.asarray(q, dtype=float)
    if q.shape != (model.nv,):
        raise ArgumentError(f"q: expected shape ({model.nv},), got {q.shape}")
    out = np.empty(model.nq)
    for jm in model.joints[1:]:
        iq, iv = jm.idx_q, jm.idx_v
        if jm.nv != 1:
            raise ArgumentError(f"joint {jm.shortname()}: expected one degree of freedom, got {jm.nv}")
        if jm.nq == 1:
            out[iq] = q[iv]
        else:  # unbounded revolute: a point on the unit circle
            out[iq], out[iq + 1] = np.cos(q[iv]), np.sin(q[iv])
    return out


def reduced_urdf_model(path, robot: Robot, lock=None):
    """Pinocchio's own reading of a URDF file, reduced to ``robot``'s chain.

    ``pinocchio.buildModelFromUrdf`` (its own parser, independent of symne's)
    then ``buildReducedModel`` with every joint not in ``robot`` locked at
    ``lock`` (0 where not given): the reference for symne's merging of
    locked bodies.  Gravity is Pinocchio's default in the root frame unless
    ``robot`` was loaded with another (pass the same to both).
    """
    pin = import_pinocchio()
    full = pin.buildModelFromUrdf(str(path))
    # A link and a joint of one name give two frames of one name, which
    # buildReducedModel cannot tell apart: rename the later ones (frames are
    # names only here; the dynamics do not use them).
    seen = set()
    for frame in full.frames:
        if frame.name in seen:
            frame.name = f"{frame.name}#{frame.type}"
        seen.add(frame.name)
    chain = {j.name for j in robot.joints}
    q0 = pin.neutral(full)
    locked = []
    for jid in range(1, full.njoints):
        name = full.names[jid]
        if name in chain and name not in (lock or {}):
            continue
        jm = full.joints[jid]
        value = float((lock or {}).get(name, 0.0))
        if jm.nq == 1:
            q0[jm.idx_q] = value
        elif jm.nq == 2 and jm.nv == 1:  # unbounded revolute: (cos q, sin q)
            q0[jm.idx_q], q0[jm.idx_q + 1] = np.cos(value), np.sin(value)
        locked.append(jid)
    reduced = pin.buildReducedModel(full, locked, q0)
    names = [reduced.names[i] for i in range(1, reduced.njoints)]
    if names != [j.name for j in robot.joints]:
        raise ValueError(
            f"Pinocchio's reduced chain {names} differs from symne's {[j.name for j in robot.joints]}"
        )
    return reduced


def dynamics_errors(robot: Robot, model, samples: int = 5, seed: int = 0) -> dict:
    """Largest relative difference between symne and a Pinocchio model of the same chain.

    Over ``samples`` seeded random states: ``M``, ``g``, ``c = C qd``,
    ``C^T qd`` (factorization-independent: every skew-consistent ``C`` gives
    ``Mdot qd - c``) and inverse dynamics, each as ``max |a - b| / max(1, max |b|)``.
    """
    from .. import dynamics as dyn

    pin = import_pinocchio()
    data = model.createData()
    rng = np.random.default_rng(seed)
    worst = {"M": 0.0, "g": 0.0, "c": 0.0, "CTqd": 0.0, "rnea": 0.0}

    def err(a, b):
        return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))

    for _ in range(samples):
        q = rng.uniform(-np.pi, np.pi, robot.dof)
        for k, j in enumerate(robot.joints):
            if not j.kind.turns:
                q[k] = rng.uniform(-0.2, 0.2)
        qd, qdd = rng.uniform(-2, 2, (2, robot.dof))
        qp = pinocchio_configuration(model, q)
        m = pin.crba(model, data, qp)
        m = np.triu(m) + np.triu(m, 1).T
        g = pin.computeGeneralizedGravity(model, data, qp)
        c = pin.nonLinearEffects(model, data, qp, qd) - g
        cmat = pin.computeCoriolisMatrix(model, data, qp, qd)
        tau = pin.rnea(model, data, qp, qd, qdd)
        mine = {
            "M": dyn.mass_matrix(robot, q),
            "g": dyn.gravity_torques(robot, q),
            "c": dyn.coriolis_vector(robot, q, qd),
            "CTqd": dyn.coriolis_transpose_qd(robot, q, qd),
            "rnea": dyn.rnea(robot, q, qd, qdd),
        }
        ref = {"M": m, "g": g, "c": c, "CTqd": cmat.T @ qd, "rnea": tau}
        for key in worst:
            worst[key] = max(worst[key], err(mine[key], ref[key]))
    return worst
