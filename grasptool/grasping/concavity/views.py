"""A full cloud of an object from several virtual cameras around it (input for chapter 5).

`fuse_views(mesh, views)` renders the mesh (no table: the object seen from all sides, below
included) with the virtual depth camera of grasptool.perception.scan from a ring of poses,
merges the clouds, keeps one point per voxel and gives every point a normal oriented towards
the camera that saw it (so the normals point out of the object, which Poisson meshing needs).
"""

from __future__ import annotations

import numpy as np
from pydantic import Field

from grasptool.cloud import Cloud
from grasptool.strict_model import StrictModel
from grasptool.errors import InputError
from grasptool.geometry.voxels import voxel_first
from grasptool.perception.features import estimate_normals
from grasptool.perception.scan import SceneObject, load_camera, orbit_pose, render, scene_center


class ViewsConfig(StrictModel):
    camera: str = Field("kinect_qvga", description="camera model (configs/cameras/)")
    distance: float = Field(0.6, gt=0, description="camera distance from the object's centre (m)")
    azimuths_deg: tuple[float, ...] = (0.0, 60.0, 120.0, 180.0, 240.0, 300.0)
    elevations_deg: tuple[float, ...] = (-35.0, 20.0, 60.0)
    top: bool = Field(True, description="one more camera straight above (a mug's inside)")
    noise: bool = Field(False, description="sensor noise and dropout of the camera model")
    voxel: float = Field(0.002, ge=0, description="merged cloud: one point per voxel (m); 0 = all")
    normal_k: int = Field(16, ge=3, le=100)


def ring_poses(center: np.ndarray, views: ViewsConfig):
    """(name, CameraPose) for every azimuth x elevation, plus the top view."""
    poses = [(f"az{az:g}_el{el:g}", orbit_pose(center, views.distance, az, el))
             for el in views.elevations_deg for az in views.azimuths_deg]
    if views.top:
        poses.append(("top", orbit_pose(center, views.distance, 0.0, 89.0)))
    return poses


def fuse_views(mesh, views: ViewsConfig | None = None, seed: int = 0) -> Cloud:
    """Full cloud of `mesh` (trimesh, in the world frame) from the ring of `views`."""
    views = views or ViewsConfig()
    obj = SceneObject(name="object", mesh=mesh)
    center = scene_center([obj])
    camera = load_camera(views.camera)
    pts, nrm, cam_pos = [], [], []
    for k, (name, pose) in enumerate(ring_poses(center, views)):
        scan = render([obj], camera, pose, table=None, noise=views.noise, seed=[int(seed), k], name=name)
        p = scan.cloud.points
        if len(p) < 3:
            continue
        n, _ = estimate_normals(p, pose.position, k=views.normal_k)  # towards this camera
        pts.append(p)
        nrm.append(n)
        cam_pos.append(pose.position)
    if not pts:
        raise InputError("no camera of the ring sees the object")
    P, N = np.vstack(pts), np.vstack(nrm)
    keep = voxel_first(P, views.voxel)
    return Cloud(points=P[keep], normals=N[keep], frame="world", viewpoint=cam_pos[0],
                 source=f"fused:{len(pts)} views")
