"""What the virtual camera looks at: a table top and meshes standing on it, each placed by a pose
in the WORLD frame (table top at z = 0 by default)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import lazy_loader as lazy
import numpy as np
from pydantic import Field
from scipy.spatial.transform import Rotation

from grasptool.strict_model import StrictModel

trimesh = lazy.load("trimesh")  # loaded when a table mesh is first built


class Table(StrictModel):
    """Table top: a rectangle (thickness 0) or a slab, top face at z = top_z."""

    size: tuple[float, float] = (0.6, 0.5)
    thickness: float = Field(0.0, ge=0, description="0 = a plane rectangle; > 0 = a box below the top face")
    center: tuple[float, float] = (0.0, 0.0)
    top_z: float = 0.0

    def mesh(self):
        sx, sy = self.size
        cx, cy = self.center
        if self.thickness > 0:
            T = np.eye(4)
            T[:3, 3] = (cx, cy, self.top_z - self.thickness / 2)
            return trimesh.creation.box((sx, sy, self.thickness), transform=T)
        v = np.array([[cx - sx / 2, cy - sy / 2, self.top_z], [cx + sx / 2, cy - sy / 2, self.top_z],
                      [cx + sx / 2, cy + sy / 2, self.top_z], [cx - sx / 2, cy + sy / 2, self.top_z]])
        return trimesh.Trimesh(v, [[0, 1, 2], [0, 2, 3]], process=False)

    @property
    def plane(self) -> list[float]:
        return [0.0, 0.0, 1.0, 0.0 - float(self.top_z)]

    def as_dict(self) -> dict:
        return {"kind": "box" if self.thickness > 0 else "plane", "size": list(self.size),
                "thickness": self.thickness, "center": list(self.center), "top_z": self.top_z,
                "plane": self.plane}


@dataclass(frozen=True)
class SceneObject:
    """A mesh in its own frame, `pose` (4x4) placing it in the world; `mesh_scale` records a unit
    conversion applied on loading so the sidecar can reproduce the mesh."""

    name: str
    mesh: object
    pose: np.ndarray = field(default_factory=lambda: np.eye(4))
    mesh_path: Path | None = None
    mesh_scale: float = 1.0

    def posed_mesh(self):
        m = self.mesh.copy()
        m.apply_transform(self.pose)
        return m


def place_on_table(mesh, xy=(0.0, 0.0), yaw_deg: float = 0.0, top_z: float = 0.0) -> np.ndarray:
    """Pose that turns the mesh by `yaw_deg` about z and stands it on the table top with its
    bounding-box centre over `xy`."""
    R = Rotation.from_euler("z", yaw_deg, degrees=True).as_matrix()
    v = np.asarray(mesh.vertices) @ R.T
    lo, hi = v.min(axis=0), v.max(axis=0)
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = (xy[0] - (lo[0] + hi[0]) / 2, xy[1] - (lo[1] + hi[1]) / 2, top_z - lo[2])
    return T


def scene_center(objects: Sequence[SceneObject]) -> np.ndarray:
    """Centre of the objects' joint bounding box in the world (the default look-at point)."""
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for obj in objects:
        v = np.asarray(obj.mesh.vertices) @ obj.pose[:3, :3].T + obj.pose[:3, 3]
        lo, hi = np.minimum(lo, v.min(axis=0)), np.maximum(hi, v.max(axis=0))
    return (lo + hi) / 2
