"""A Robotics Toolbox for Python (``roboticstoolbox``) model of a symne DH robot, for comparison only.

The toolbox is optional (the ``bench`` extra).  Only chains whose joints are
all DH rows of one convention can be expressed as its ``DHRobot``; other
robots are reported as skipped by the benchmark, with the reason.
"""

from __future__ import annotations

import numpy as np

from ..errors import SymneError, pip_install
from ..model import DH, Robot

__all__ = ["ToolboxUnavailableError", "to_toolbox"]


class ToolboxUnavailableError(SymneError):
    """The Robotics Toolbox is not installed, or cannot express this robot; the message says which.

    The benchmark catches it and reports the comparison as skipped; a caller of
    :func:`to_toolbox` can catch it as any other :class:`symne.SymneError`.
    """


def to_toolbox(robot: Robot):
    """A ``roboticstoolbox.DHRobot`` with the kinematics and dynamics of ``robot``.

    Link frames, centres of mass and inertias (about the centre of mass, link
    frame axes) carry over one to one, since both libraries put link ``i``'s
    data in DH frame ``i``; rotors go to ``Jm`` and ``G`` (the toolbox adds
    ``G**2 Jm`` to the diagonal of M, as symne does); friction stays zero.

    Raises
    ------
    ToolboxUnavailableError
        If ``roboticstoolbox`` is missing or a joint is not a DH row, or the
        chain mixes standard and modified DH, or has a joint kind the toolbox
        lacks (helical).
    """
    try:
        import roboticstoolbox as rtb
    except ImportError:
        raise ToolboxUnavailableError(
            f"roboticstoolbox not installed ({pip_install('roboticstoolbox-python')})"
        ) from None
    placements = [j.placement for j in robot.joints]
    if not all(isinstance(p, DH) for p in placements):
        raise ToolboxUnavailableError("the Robotics Toolbox comparison needs every joint as a DH row")
    if len({p.modified for p in placements}) > 1:
        raise ToolboxUnavailableError(
            "the Robotics Toolbox comparison needs one DH convention for all joints"
        )
    unexpressed = sorted({j.type for j in robot.joints if not j.kind.toolbox})
    if unexpressed:
        raise ToolboxUnavailableError(f"the Robotics Toolbox has no {' or '.join(unexpressed)} joint")
    links = []
    for joint in robot.joints:
        p, link = joint.placement, joint.link
        dynamics = dict(
            m=float(link.mass),
            r=np.asarray(link.com, dtype=float),
            I=link.inertia_in_link_frame(),
            Jm=float(joint.rotor_inertia),
            G=float(joint.gear_ratio),
            B=0.0,
            Tc=np.zeros(2),
        )
        if joint.type == "revolute":
            cls = rtb.RevoluteMDH if p.modified else rtb.RevoluteDH
            links.append(cls(d=p.d, a=p.a, alpha=p.alpha, offset=p.theta, **dynamics))
        else:
            cls = rtb.PrismaticMDH if p.modified else rtb.PrismaticDH
            links.append(cls(theta=p.theta, a=p.a, alpha=p.alpha, offset=p.d, **dynamics))
    model = rtb.DHRobot(links, name=robot.name)
    model.gravity = np.asarray(robot.gravity, dtype=float)
    return model
