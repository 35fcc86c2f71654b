"""Arm mode of `execute`: a robot arm (UR5 by default) carries the gripper.

The motion to the pre-grasp is planned with `grasptool.planning.plan_motion` (OMPL, the
robot's collision spheres against the table and the object's bounding box), played in pybullet
on the robot's URDF with position-controlled joints, then approach, lift and shakes follow the
gripper target through pybullet's inverse kinematics of the tool link. The gripper of the
gripper config hangs on the robot's `tcp` link (the grasp frame) by a fixed constraint; the
robot URDF's own placeholder gripper shapes are switched off.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from grasptool.errors import NoResultError
from grasptool.planning.planners import plan_motion, time_parametrize
from grasptool.planning.scene import Obstacle, Problem, Scene, StateSpec
from grasptool.robots.robot import matrix_to_pose


@dataclass
class ArmPlan:
    solved: bool
    path: np.ndarray  # (N, dof)
    times: np.ndarray  # (N,) s
    reason: str | None
    stats: dict


def arm_base_pose(obj_position, table_height: float, offset) -> np.ndarray:
    """4x4 world pose of the robot base: `offset` = (dx, dy, yaw_deg) from the object, on the
    table top."""
    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("z", float(offset[2]), degrees=True).as_matrix()
    T[:3, 3] = [obj_position[0] + offset[0], obj_position[1] + offset[1], table_height]
    return T


def plan_to(robot, base: np.ndarray, target: np.ndarray, obstacles: list, *, planner: str, time_limit: float,
            seed: int) -> ArmPlan:
    """A collision-free joint path from the robot's home to the tool pose `target` (4x4)."""
    scene = Scene(name="execute", obstacles=[Obstacle(**o) for o in obstacles], problems={
        robot.name: Problem(base=matrix_to_pose(base), start=StateSpec(joints=robot.home.tolist()),
                            goal=StateSpec(pose=matrix_to_pose(target)))})
    try:
        res = plan_motion(robot, scene, planner=planner, time_limit=time_limit, seed=seed)
    except NoResultError as exc:  # no collision-free IK solution for the pre-grasp
        return ArmPlan(False, np.zeros((0, robot.dof)), np.zeros(0), str(exc), {})
    if not res.solved:
        return ArmPlan(False, res.path, np.zeros(0), res.reason or res.status, res.stats)
    times = time_parametrize(res.path, robot.model.velocity, scale=0.5)
    return ArmPlan(True, res.path, times, None, res.stats)


class ArmDriver:
    """The robot in one pybullet world: loads it, carries the gripper, follows targets."""

    def __init__(self, p, robot, base: np.ndarray, max_force: float = 200.0):
        self.p, self.robot, self.base = p, robot, base
        quat = Rotation.from_matrix(base[:3, :3]).as_quat()
        self.body = p.loadURDF(str(robot.urdf_path), base[:3, 3].tolist(), quat.tolist(), useFixedBase=True)
        names = {}
        for j in range(p.getNumJoints(self.body)):
            info = p.getJointInfo(self.body, j)
            names[info[12].decode()] = j
            names[info[1].decode()] = j
        self.joints = [names[n] for n in robot.joint_names]
        self.tool = names[robot.cfg.tool_link]
        self.max_force = max_force
        for j in range(-1, p.getNumJoints(self.body)):
            p.changeDynamics(self.body, j, linearDamping=0.0, angularDamping=0.0)
        self.set_joints(robot.home)
        # the URDF's placeholder gripper: the simulated gripper replaces it
        if "gripper" in names:
            p.setCollisionFilterGroupMask(self.body, names["gripper"], 0, 0)
        self.lower, self.upper = robot.lower.tolist(), robot.upper.tolist()

    def set_joints(self, q) -> None:
        for j, v in zip(self.joints, q):
            self.p.resetJointState(self.body, j, float(v))
        self.command(q)

    def command(self, q) -> None:
        self.p.setJointMotorControlArray(self.body, self.joints, self.p.POSITION_CONTROL,
                                         targetPositions=[float(v) for v in q],
                                         forces=[self.max_force] * len(self.joints),
                                         positionGains=[0.3] * len(self.joints))

    def joint_positions(self) -> np.ndarray:
        return np.array([s[0] for s in self.p.getJointStates(self.body, self.joints)])

    def tool_pose(self):
        st = self.p.getLinkState(self.body, self.tool, computeForwardKinematics=True)
        return np.array(st[4]), np.array(st[5])

    def attach(self, gripper_body: int) -> int:
        """Fix the gripper's grasp frame to the tool link; the two bodies do not collide."""
        p = self.p
        pos, orn = self.tool_pose()
        p.resetBasePositionAndOrientation(gripper_body, pos.tolist(), orn.tolist())
        for a in range(-1, p.getNumJoints(self.body)):
            for b in range(-1, p.getNumJoints(gripper_body)):
                p.setCollisionFilterPair(self.body, gripper_body, a, b, 0)
        # the tool link's inertial frame is its link frame (URDF origin 0), as is the palm's
        cid = p.createConstraint(self.body, self.tool, gripper_body, -1, p.JOINT_FIXED, [0, 0, 0], [0, 0, 0],
                                 [0, 0, 0])
        p.changeConstraint(cid, maxForce=5000.0)
        return cid

    def track(self, position, orientation) -> None:
        """Joint targets that put the tool at the pose (pybullet IK from the current state)."""
        q = self.p.calculateInverseKinematics(
            self.body, self.tool, [float(v) for v in position], [float(v) for v in orientation],
            lowerLimits=self.lower, upperLimits=self.upper,
            jointRanges=[u - lo for lo, u in zip(self.lower, self.upper)],
            restPoses=self.joint_positions().tolist(), maxNumIterations=50, residualThreshold=1e-5)
        self.command(np.asarray(q)[: len(self.joints)])
