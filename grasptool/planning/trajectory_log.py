"""The MCAP drawing of a trajectory (grasptool.planning.trajectory): the scene's obstacles, the
start and goal robots as ghosts, the robot's collision primitives at every waypoint and the tool
frame, as Foxglove SceneUpdates and transforms."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from foxglove_schemas_protobuf.CubePrimitive_pb2 import CubePrimitive
from foxglove_schemas_protobuf.CylinderPrimitive_pb2 import CylinderPrimitive
from foxglove_schemas_protobuf.SceneEntity_pb2 import SceneEntity
from foxglove_schemas_protobuf.SpherePrimitive_pb2 import SpherePrimitive
from foxglove_schemas_protobuf.Vector3_pb2 import Vector3
from scipy.spatial.transform import Rotation

from grasptool.io import mcaplog
from grasptool.planning.planners import time_parametrize
from grasptool.planning.pybullet_check import densify
from grasptool.planning.scene import Scene
from grasptool.robots.robot import Robot


def _cylinder(center_pose: np.ndarray, radius: float, length: float, rgba):
    d = 2 * radius
    return CylinderPrimitive(pose=mcaplog.pose(center_pose[:3, 3], _quat(center_pose)),
                             size=Vector3(x=d, y=d, z=length), bottom_scale=1.0, top_scale=1.0,
                             color=mcaplog.color(rgba))


def _cube(center_pose: np.ndarray, size, rgba):
    return CubePrimitive(pose=mcaplog.pose(center_pose[:3, 3], _quat(center_pose)),
                         size=Vector3(x=size[0], y=size[1], z=size[2]), color=mcaplog.color(rgba))


def _ball(center, radius, rgba):
    return mcaplog.sphere(center, radius, rgba)


def _quat(t: np.ndarray):
    return Rotation.from_matrix(t[:3, :3]).as_quat()


def _scene_entity(eid: str, prims, t: float):
    slots = {"cubes": [], "cylinders": [], "spheres": []}
    for p in prims:
        slots[{CubePrimitive: "cubes", CylinderPrimitive: "cylinders", SpherePrimitive: "spheres"}[type(p)]].append(p)
    return SceneEntity(timestamp=mcaplog._stamp(t), frame_id="world", id=eid, **slots)


def obstacle_entities(scene: Scene, t: float = 0.0) -> list:
    ents = []
    for o in scene.obstacles:
        m = o.matrix
        if o.type == "box":
            prim = _cube(m, o.size, o.color)
        elif o.type == "cylinder":
            prim = _cylinder(m, o.radius, o.length, o.color)
        else:
            prim = _ball(m[:3, 3], o.radius, o.color)
        ents.append(_scene_entity(f"obstacle/{o.name}", [prim], t))
    return ents


def robot_entity(robot: Robot, q, base: np.ndarray, t: float, rgba=(0.95, 0.55, 0.1, 1.0), eid: str = "robot"):
    """The robot's collision primitives (the URDF's cylinders and boxes) at joint values q."""
    prims = []
    for m, p in robot.posed_primitives(q, base):
        if p.kind == "cylinder":
            prims.append(_cylinder(m, p.size[0], p.size[1], rgba))
        elif p.kind == "box":
            prims.append(_cube(m, p.size, rgba))
        else:
            prims.append(_ball(m[:3, 3], p.size[0], rgba))
    return _scene_entity(eid, prims, t)


def write_trajectory_log(path: str | Path, robot: Robot, scene: Scene, doc: dict, base: np.ndarray,
                         goal_poses: list | None = None) -> None:
    """Obstacles once, the start and goal robots as ghosts, then the robot at every waypoint at
    its trajectory time (topic /planning/robot), the tool frame as a transform, and a log line."""

    with mcaplog.McapLog(path) as log:
        log.scene("/planning/obstacles", obstacle_entities(scene), t=0.0)
        if doc.get("start") is not None:
            start = np.asarray(doc["start"], float)
            log.scene("/planning/start", [robot_entity(robot, start, base, 0.0, (0.3, 0.8, 0.3, 0.35), "start")], t=0.0)
        for k, g in enumerate(doc.get("goals") or []):
            log.scene("/planning/goal", [robot_entity(robot, np.asarray(g, float), base, 0.0, (0.3, 0.5, 0.95, 0.35),
                                                      f"goal{k}")], t=0.0)
        for gp in goal_poses or []:
            m = np.asarray(gp)
            log.scene("/planning/goal_pose", [mcaplog.entity("goal_pose", mcaplog.arrow(m[:3, 3] - 0.1 * m[:3, 2], m[:3, 2], 0.1))], t=0.0)
        waypoints = np.asarray(doc.get("waypoints") or [], float).reshape(-1, robot.dof)
        # resample for a smooth playback (the JSON keeps the planner's waypoints)
        dense = densify(waypoints, 0.05) if len(waypoints) else waypoints
        times = time_parametrize(dense, robot.model.velocity, doc.get("velocity_scale", 0.5))
        for q, t in zip(dense, times):
            log.scene("/planning/robot", [robot_entity(robot, q, base, float(t))], t=float(t))
            tool = robot.tool_pose(q, base)
            log.transform("world", "tool", tool[:3, 3], _quat(tool), t=float(t))
        end = float(times[-1]) if len(times) else 0.0
        msg = (f"{doc['planner']}: {doc['status']}" + (f" ({doc['reason']})" if doc.get("reason") else "")
               + f", {len(doc.get('waypoints') or [])} waypoints")
        log.log("info" if doc["status"] == "ok" else "warning", msg, t=end)
