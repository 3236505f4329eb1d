"""Real arms from the ``example-robot-data`` package: the corpus symne is tested on.

``pip install example-robot-data`` (a test extra) ships the URDF files of many
public robots (Franka panda, UR, Kinova, Unitree, TIAGo, PR2, Talos, iCub, ...)
under its install prefix; nothing is fetched at run time.  :data:`ARMS` names
one serial chain in each: the file, the base and tip links and what symne does
with the rest (fingers merged at 0, legs on the base ignored, ...).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path

__all__ = ["Arm", "ARMS", "robots_dir", "arm_path"]


@dataclass(frozen=True)
class Arm:
    """One chain of one robot file: ``load_robot(path, tip=tip, base=base, lock=lock)``."""

    name: str
    file: str  # relative to the package's robots/ folder
    tip: str | None = None
    base: str | None = None
    lock: dict = field(default_factory=dict)
    what: str = ""  # the kind of robot: an arm, an arm on a humanoid, ...

    def options(self) -> dict:
        return {"tip": self.tip, "base": self.base, "lock": dict(self.lock) or None}


ARMS = (
    Arm("panda", "panda_description/urdf/panda.urdf", tip="panda_hand", what="arm, two-finger gripper"),
    Arm("ur3", "ur_description/urdf/ur3_robot.urdf", what="arm"),
    Arm("ur5", "ur_description/urdf/ur5_robot.urdf", what="arm"),
    Arm("ur10", "ur_description/urdf/ur10_robot.urdf", what="arm"),
    Arm("ur5_gripper", "ur_description/urdf/ur5_gripper.urdf", what="arm with a gripper"),
    Arm("kinova", "kinova_description/robots/kinova.urdf", what="arm with fingers"),
    Arm("z1", "z1_description/urdf/z1.urdf", what="arm, gripper joint"),
    Arm("xarm7", "xarm_description/urdf/xarm7.urdf", what="arm"),
    Arm("so100", "so_arm_description/urdf/so100.urdf", what="small arm with a jaw"),
    Arm("so101", "so_arm_description/urdf/so101.urdf", what="small arm with a jaw"),
    Arm(
        "baxter_right",
        "baxter_description/urdf/baxter.urdf",
        tip="right_hand_link",
        what="dual-arm robot, head on the base",
    ),
    Arm(
        "tiago",
        "tiago_description/robots/tiago.urdf",
        tip="arm_7_link",
        what="mobile manipulator: torso lift + arm, head and hand merged",
    ),
    Arm(
        "pr2_right",
        "pr2_description/urdf/pr2.urdf",
        base="torso_lift_link",
        tip="r_wrist_roll_link",
        what="mobile dual-arm robot, from the torso",
    ),
    Arm(
        "talos_left",
        "talos_data/robots/talos_full_v2.urdf",
        tip="arm_left_7_link",
        what="humanoid: torso + left arm",
    ),
    Arm("icub_right", "icub_description/robots/icub.urdf", tip="r_hand", what="humanoid: torso + right arm"),
    Arm("b1_z1", "b1_description/urdf/b1-z1.urdf", tip="gripperMover", what="arm on a quadruped"),
    Arm(
        "anymal_kinova",
        "anymal_b_simple_description/robots/anymal-kinova.urdf",
        tip="j2s6s200_link_6",
        what="arm on a quadruped",
    ),
)


def robots_dir() -> Path | None:
    """The package's ``robots/`` folder, or None when ``example-robot-data`` is not installed."""
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        return None
    for f in dist.files or ():
        parts = Path(str(f)).parts
        if "robots" in parts and parts[-1].endswith(".urdf"):
            k = parts.index("robots")
            return Path(dist.locate_file(Path(*parts[: k + 1])))
    return None


def arm_path(arm: Arm) -> Path:
    """The arm's URDF file (``example-robot-data`` must be installed)."""
    root = robots_dir()
    if root is None:
        raise FileNotFoundError("example-robot-data is not installed: pip install example-robot-data")
    return root / arm.file
