"""An independent, Python-callable validity checker: pybullet loads the robot's URDF (its real
cylinders and boxes, not the planner's spheres) and the scene, and measures signed distances.
It checks final paths and stands in for the C++ checker when a scene needs meshes."""

from __future__ import annotations

import numpy as np

from grasptool.planning.scene import Constraint, Scene
from grasptool.robots.robot import Robot


class PybulletChecker:
    def __init__(self, robot: Robot, scene: Scene | None = None, base: np.ndarray | None = None,
                 constraint: Constraint | None = None):
        import pybullet as pb
        from scipy.spatial.transform import Rotation

        self.pb = pb
        self.robot = robot
        self.client = pb.connect(pb.DIRECT)
        base = np.eye(4) if base is None else base
        quat = Rotation.from_matrix(base[:3, :3]).as_quat()
        self.body = pb.loadURDF(str(robot.urdf_path), basePosition=base[:3, 3].tolist(), baseOrientation=quat.tolist(),
                                useFixedBase=True, physicsClientId=self.client)
        link_index = {pb.getBodyInfo(self.body, physicsClientId=self.client)[0].decode(): -1}
        joint_index = {}
        for j in range(pb.getNumJoints(self.body, physicsClientId=self.client)):
            info = pb.getJointInfo(self.body, j, physicsClientId=self.client)
            link_index[info[12].decode()] = j
            joint_index[info[1].decode()] = j
        self._joints = [joint_index[n] for n in robot.joint_names]
        # links that never move (base and what is fixed to it) stand on the scene: not checked
        static = {i for i, k in enumerate(robot.model.q_index) if not self._moves(robot, i)}
        self._static = {link_index[robot.model.links[i]] for i in static}
        names = robot.model.links
        self._self_pairs = [(link_index[names[a]], link_index[names[b]]) for a, b in robot.self_pairs]
        self._obstacles = []
        for o in (scene.obstacles if scene is not None else []):
            if o.type == "box":
                shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[s / 2 for s in o.size], physicsClientId=self.client)
            elif o.type == "cylinder":
                shape = pb.createCollisionShape(pb.GEOM_CYLINDER, radius=o.radius, height=o.length, physicsClientId=self.client)
            else:
                shape = pb.createCollisionShape(pb.GEOM_SPHERE, radius=o.radius, physicsClientId=self.client)
            self._obstacles.append(pb.createMultiBody(baseMass=0, baseCollisionShapeIndex=shape, basePosition=o.pose[:3],
                                                      baseOrientation=o.pose[3:], physicsClientId=self.client))
        self.constraint = constraint
        if constraint is not None:
            self._c_link = link_index[constraint.link]
            self._c_axis = np.asarray(constraint.axis, float) / np.linalg.norm(constraint.axis)
            self._c_dir = np.asarray(constraint.direction, float) / np.linalg.norm(constraint.direction)
        self.lower, self.upper = robot.lower, robot.upper

    @staticmethod
    def _moves(robot: Robot, i: int) -> bool:
        while i >= 0:
            if robot.model.q_index[i] >= 0:
                return True
            i = robot.model.parents[i]
        return False

    def close(self) -> None:
        if self.client is not None:
            self.pb.disconnect(self.client)
            self.client = None

    def __del__(self):  # pragma: no cover - interpreter shutdown order varies
        try:
            self.close()
        except Exception:
            pass

    def set_state(self, q) -> None:
        for j, v in zip(self._joints, q):
            self.pb.resetJointState(self.body, j, float(v), physicsClientId=self.client)

    def distances(self, q, margin: float = 0.1) -> tuple[float, float]:
        """(min signed distance robot-obstacles, min signed distance between checked link pairs),
        each capped at `margin` (pybullet only reports pairs closer than that)."""
        pb = self.pb
        self.set_state(q)
        env = margin
        for ob in self._obstacles:
            for c in pb.getClosestPoints(self.body, ob, margin, physicsClientId=self.client):
                if c[3] not in self._static:
                    env = min(env, c[8])
        self_d = margin
        for a, b in self._self_pairs:
            for c in pb.getClosestPoints(self.body, self.body, margin, linkIndexA=a, linkIndexB=b, physicsClientId=self.client):
                self_d = min(self_d, c[8])
        return env, self_d

    def constraint_ok(self, q) -> bool:
        if self.constraint is None:
            return True
        self.set_state(q)
        if self._c_link < 0:
            return True
        orn = self.pb.getLinkState(self.body, self._c_link, computeForwardKinematics=True, physicsClientId=self.client)[5]
        m = np.array(self.pb.getMatrixFromQuaternion(orn)).reshape(3, 3)
        angle = np.arccos(np.clip((m @ self._c_axis) @ self._c_dir, -1.0, 1.0))
        return bool(angle <= self.constraint.tolerance)

    def is_valid(self, q) -> bool:
        q = np.asarray(q, float)
        if np.any(q < self.lower) or np.any(q > self.upper):
            return False
        env, self_d = self.distances(q, margin=1e-4)
        return env > 0 and self_d > 0 and self.constraint_ok(q)

    def path_valid(self, path, step: float = 0.01) -> tuple[bool, int]:
        """Whether every state of the path resampled at joint steps <= `step` is valid;
        returns (ok, index of the first invalid sample or -1)."""
        pts = densify(np.asarray(path, float), step)
        for i, q in enumerate(pts):
            if not self.is_valid(q):
                return False, i
        return True, -1


def densify(path: np.ndarray, step: float) -> np.ndarray:
    """Straight-line joint-space resampling at L2 steps of at most `step`."""
    if len(path) < 2:
        return path
    out = [path[:1]]
    for a, b in zip(path[:-1], path[1:]):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
        t = (np.arange(1, n + 1) / n)[:, None]
        out.append(a + t * (b - a))
    return np.vstack(out)
