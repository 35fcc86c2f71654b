"""Planning to a grasp: the pre-grasp and grasp poses from a grasp JSON, and the straight
approach from one to the other (`grasptool plan-motion --grasp`).

The planner brings the arm to the pre-grasp pose, `approach` metres back along the grasp's
approach axis; the last stretch is a straight move in joint space to an IK solution of the
grasp pose next to the pre-grasp joints. That move is accepted only when it is collision-free
at a fine step and short: a large change of any joint means the IK solution lies on another
branch of the arm, and the joint-space line between them is then no straight tool motion.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from grasptool.errors import InputError, NoResultError
from grasptool.io.grasps import read_grasps
from grasptool.planning.pybullet_check import densify
from grasptool.robots.robot import pose_to_matrix


@dataclass(frozen=True)
class ApproachCheck:
    """Limits of the straight approach.

    Attributes
    ----------
    max_joint_change : float
        Largest change of any joint from the pre-grasp to the grasp (rad). 0.6 rad (about 34°)
        is far more than an 8 cm straight move needs for the arms we plan for, and far less than
        a jump to another IK branch (elbow or wrist flip, typically ≥ 1.5 rad).
    resolution : float
        Joint-space step (rad) at which the approach is checked for collisions.
    restarts : int
        IK restarts when solving the grasp pose near the pre-grasp joints.
    """

    max_joint_change: float = 0.6
    resolution: float = 0.005
    restarts: int = 10


STRAIGHT_APPROACH = ApproachCheck()


def grasp_goals(path, index: int, approach: float, frame_pose=None) -> tuple[np.ndarray, np.ndarray]:
    """(pre-grasp pose, grasp pose), 4x4 in the world, of grasp `index` of a grasp JSON.

    Parameters
    ----------
    path : path of a grasp JSON (grasptool.grasps/1).
    index : rank of the grasp (0 = best).
    approach : distance (m) of the pre-grasp pose back along the grasp's approach axis (z).
    frame_pose : x, y, z, qx, qy, qz, qw of the grasp file's frame in the world (None: the same).
    """
    _, grasps = read_grasps(path)
    if not grasps:
        raise NoResultError(f"{path}: the grasp file holds no grasp")
    if index >= len(grasps):
        raise InputError(f"{path}: --grasp-index {index} but the file has {len(grasps)} grasps")
    g = grasps[index]
    world = pose_to_matrix(frame_pose) if frame_pose is not None else np.eye(4)
    t = world @ pose_to_matrix([*np.asarray(g.position, float), *np.asarray(g.quaternion, float)])
    pre = t.copy()
    pre[:3, 3] -= approach * t[:3, 2]  # back off along the approach axis (grasp z)
    return pre, t


def straight_approach(robot, checker, grasp_pose: np.ndarray, pre_joints: np.ndarray, *, base: np.ndarray,
                      seed: int, check: ApproachCheck = STRAIGHT_APPROACH) -> np.ndarray | None:
    """The joints at `grasp_pose` reached by a straight joint-space move from `pre_joints`, or
    None when the grasp pose has no IK solution there, the move collides, or it changes a joint
    by more than `check.max_joint_change`.

    Parameters
    ----------
    robot : grasptool.robots.robot.Robot
    checker : the planning scene's collision checker (`is_valid`, `check_many`).
    grasp_pose : 4x4 grasp pose in the world.
    pre_joints : (dof,) joints at the pre-grasp pose (the planned path's last state).
    base : 4x4 pose of the robot's base in the world.
    seed : IK seed.
    """
    sols = robot.ik(grasp_pose, seed=seed, base=base, reference=pre_joints, valid=checker.is_valid,
                    max_solutions=1, restarts=check.restarts)
    if not len(sols.solutions):
        return None
    q = sols.solutions[0]
    seg = densify(np.vstack([pre_joints, q]), check.resolution)
    if bool(checker.check_many(seg).all()) and float(np.abs(q - pre_joints).max()) < check.max_joint_change:
        return q
    return None
