"""Where an object placed on the table comes to rest.

An object put down in its designed pose may not stand (a sitting teddy bear leans past its
support). Rendering a cloud of that pose and then grasping in a simulation where the object
topples while the gripper approaches measures nothing; so the evaluation lets the object settle
first, with the object and table physics of the trials (mass, inertia, friction; at a finer
1/240 s step than the trials' 1/120 s), and scans it where it stopped.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from grasptool.sim.objects import add_object, add_table, collision_mesh, mesh_pose, quiet_stdout
from grasptool.sim.protocol import ObjectPhysics


def rest_pose(mesh_path, scale: float, pose: np.ndarray, table_z: float, physics: ObjectPhysics,
              time_step: float = 1.0 / 240.0, max_time: float = 3.0, speed_at_rest: float = 1e-3) -> np.ndarray:
    """The 4x4 mesh pose after the object, released at `pose` on a table top at `table_z`, has
    stopped moving (centre speed and rim speed below `speed_at_rest` m/s for 0.1 s) or after
    `max_time` simulated seconds."""
    import pybullet
    import pybullet_utils.bullet_client as bc

    m = collision_mesh(mesh_path, physics, scale)
    with quiet_stdout():
        p = bc.BulletClient(connection_mode=pybullet.DIRECT)
    try:
        p.setGravity(0, 0, -9.81)
        p.setPhysicsEngineParameter(fixedTimeStep=time_step, deterministicOverlappingPairs=1)
        add_table(p, physics, pose[:2, 3], table_z)
        body = add_object(p, m, physics, pose[:3, 3], Rotation.from_matrix(pose[:3, :3]).as_quat())
        rim = float(np.linalg.norm(m.extents)) / 2  # turns count at the object's rim speed
        still_needed = max(int(round(0.1 / time_step)), 1)
        still = 0
        for _ in range(int(round(max_time / time_step))):
            p.stepSimulation()
            v, w = p.getBaseVelocity(body)
            speed = np.linalg.norm(v) + rim * np.linalg.norm(w)
            still = still + 1 if speed < speed_at_rest else 0
            if still >= still_needed:
                break
        mp, mq = mesh_pose(p, body, m)
    finally:
        p.disconnect()
    out = np.eye(4)
    out[:3, :3] = Rotation.from_quat(mq).as_matrix()
    out[:3, 3] = mp
    return out

