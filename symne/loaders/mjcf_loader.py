"""MJCF (MuJoCo XML) files, read through MuJoCo's own compiler.

``mujoco.MjModel.from_xml_path`` applies every compiler convention (angles in
degrees or radians, ``euler`` sequences, ``quat``/``axisangle``/``xyaxes``,
``inertiafromgeom``, defaults classes, includes); symne then reads the compiled
fields: ``body_pos``, ``body_quat``, ``body_ipos``, ``body_iquat``,
``body_mass``, ``body_inertia`` (principal moments in the ``body_iquat``
frame), ``jnt_type``, ``jnt_axis``, ``jnt_pos``, ``qpos0`` (the joint
reference), ``dof_armature`` (the reflected rotor inertia) and ``opt.gravity``.

Each body becomes a link of a :class:`~symne.loaders.tree.Tree`, so chain
selection, locking and merging are those of URDF files.  A hinge or slide
joint turns about (slides along) its axis through its anchor ``jnt_pos``; the
link frame sits at the anchor and the body frame at ``-jnt_pos`` from it.  A
body with several joints gets one massless link per joint but the last.
``ball`` and ``free`` joints on the chain and equality constraints are refused
in one line; a free body hanging on the world (a loose object) is ignored.

``mujoco`` is optional: ``pip install 'symne[mjcf]'``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..joints import KINDS
from ..model import Inertia, Robot, RobotModelError
from ..transforms import matmul
from .tree import Inertial, Tree, TreeJoint, serial_chain

__all__ = ["load_mjcf"]

INSTALL_HINT = "reading MJCF needs MuJoCo: pip install 'symne[mjcf]' (or pip install mujoco)"
UNSUPPORTED = {
    "ball": "a ball joint (symne models one-degree-of-freedom hinge and slide joints)",
    "free": "a free joint (symne models fixed-base chains; pass base=<body> to start below it)",
}


def _quat_matrix(q) -> np.ndarray:
    w, x, y, z = (float(v) for v in q)
    n = w * w + x * x + y * y + z * z
    return (
        np.array(
            [
                [w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y)],
                [2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x)],
                [2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z],
            ]
        )
        / n
    )


def _compile(path: Path, source: str):
    try:
        import mujoco
    except ImportError:
        raise RobotModelError(f"{source}: {INSTALL_HINT}") from None
    try:
        return mujoco, mujoco.MjModel.from_xml_path(str(path))
    except ValueError as exc:  # MuJoCo's compiler errors: keep its first line
        reason = " ".join(str(exc).split())
        raise RobotModelError(f"{source}: MuJoCo cannot compile it: {reason}") from None


def _tree(path: Path) -> Tree:
    source = str(path)
    mujoco, m = _compile(path, source)
    # MuJoCo's joint types: those of symne's kinds (a kind names its MJCF type; helical has
    # none), and two symne does not model.
    kinds = {
        int(getattr(mujoco.mjtJoint, f"mjJNT_{k.mjcf.upper()}")): k.name for k in KINDS.values() if k.mjcf
    }
    kinds[int(mujoco.mjtJoint.mjJNT_BALL)] = "ball"
    kinds[int(mujoco.mjtJoint.mjJNT_FREE)] = "free"

    def name(kind, i, fallback):
        return mujoco.mj_id2name(m, kind, i) or fallback

    if m.neq > 0:
        first = name(mujoco.mjtObj.mjOBJ_EQUALITY, 0, "0")
        raise RobotModelError(
            f"{source}: equality {first!r}: equality constraints are not supported "
            "(symne models open serial chains with independent joints)"
        )
    bodies = [name(mujoco.mjtObj.mjOBJ_BODY, b, f"body{b}") for b in range(m.nbody)]
    links: dict[str, Inertial | None] = {bodies[0]: None}
    joints: dict[str, TreeJoint] = {}
    for b in range(1, m.nbody):
        body = bodies[b]
        parent = bodies[int(m.body_parentid[b])]
        links[body] = Inertial(
            mass=float(m.body_mass[b]),
            com=tuple(float(x) for x in m.body_ipos[b]),
            inertia=Inertia(*(float(x) for x in m.body_inertia[b])),
            rotation=_quat_matrix(m.body_iquat[b]),
        )
        rotation, xyz = _quat_matrix(m.body_quat[b]), np.array(m.body_pos[b], dtype=float)
        first, count = int(m.body_jntadr[b]), int(m.body_jntnum[b])
        if count == 0:
            fixed = f"{body}(fixed)"
            joints[fixed] = TreeJoint(fixed, "fixed", parent, body, tuple(xyz), rotation)
            continue
        anchor_before = np.zeros(3)
        for k, j in enumerate(range(first, first + count)):
            jname = name(mujoco.mjtObj.mjOBJ_JOINT, j, f"joint{j}")
            kind = kinds[int(m.jnt_type[j])]
            child = body if k == count - 1 else f"{body}/{jname}"
            if child != body:
                links[child] = Inertial(0.0, (0.0, 0.0, 0.0), Inertia(0.0, 0.0, 0.0), np.eye(3))
            axis = tuple(float(x) for x in m.jnt_axis[j])
            anchor = np.array(m.jnt_pos[j], dtype=float)
            ref = float(m.qpos0[m.jnt_qposadr[j]]) if kind in KINDS else 0.0
            # Joint frame at the anchor, turned (shifted) back by the reference so that q is MuJoCo's qpos.
            offset, turn = anchor - anchor_before, np.eye(3)
            if ref:
                turn, back = KINDS[kind].motion(axis, -ref)
                offset = offset + back
            joints[jname] = TreeJoint(
                name=jname,
                type=kind,
                parent=parent,
                child=child,
                xyz=tuple(float(x) for x in xyz + matmul(rotation, offset)),
                rotation=matmul(rotation, turn),
                axis=axis,
                armature=float(m.dof_armature[m.jnt_dofadr[j]]),
            )
            parent, rotation, xyz, anchor_before = child, np.eye(3), np.zeros(3), anchor
        # The body frame, seen from the last joint's link frame (at the anchor).
        if np.any(anchor_before):
            links[f"{body}/anchor"] = links[body]
            links[body] = None
            joints[f"{body}(anchor)"] = TreeJoint(
                f"{body}(anchor)", "fixed", body, f"{body}/anchor", tuple(-anchor_before), np.eye(3)
            )
    # Children of a body hang on its body frame: re-hang them on the anchor link where there is one.
    for joint in joints.values():
        moved = f"{joint.parent}/anchor"
        if moved in links and not joint.name.endswith("(anchor)"):
            joint.parent = moved
    return Tree(
        source=source,
        name=path.stem,
        kind="MJCF",
        links=links,
        joints=joints,
        gravity=tuple(float(x) for x in m.opt.gravity),
        unsupported=UNSUPPORTED,
        filename=path.name,
    )


def load_mjcf(path, tip: str | None = None, base: str | None = None, lock=None, gravity=None) -> Robot:
    """A serial robot from an MJCF file (bodies are links: ``tip`` and ``base`` name bodies).

    Parameters are those of :func:`symne.loaders.urdf_loader.load_urdf`; the
    default gravity is the file's ``<option gravity>``, the base the world body.
    """
    path = Path(path)
    return serial_chain(_tree(path), tip=tip, base=base, lock=lock, gravity=gravity)
