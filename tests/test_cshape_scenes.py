"""Single-view scenes for the C-shape tests, rendered by grasptool.perception.scan (the virtual
depth camera of the corpus): `shot(mesh, ...)` stands a mesh on the table, renders it and returns
the segmented object cloud (world frame, table at z = 0) and the posed mesh."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import trimesh
from scipy.spatial.transform import Rotation

from grasptool.cloud import Cloud
from grasptool.corpus.objects import make
from grasptool.perception.scan import SceneObject, Table, View, place_on_table, render_view


def shot(mesh: trimesh.Trimesh, *, azimuth=200.0, elevation=40.0, distance=0.7, yaw=0.0,
         table: bool = True, noise: bool = True, seed: int = 0, camera: str = "kinect_qvga",
         lift: float = 0.0):
    """(object cloud, posed mesh). `lift` raises the object above the table top (m)."""
    pose = place_on_table(mesh, yaw_deg=yaw, top_z=lift)
    obj = SceneObject("obj", mesh, pose)
    view = View(camera=camera, distance=distance, azimuth_deg=azimuth, elevation_deg=elevation)
    scan = render_view([obj], view, table=Table() if table else None, noise=noise, seed=seed)
    cloud = scan.cloud.select(scan.labels > 0)
    return replace(cloud, source="test-scene"), obj.posed_mesh()


def standing_plate():
    """The corpus's golden plate (15 x 10 x 0.4 cm) stood on its 10 cm edge: 15 cm tall."""
    m = make("golden_plate")
    m.apply_transform(np.r_[np.c_[Rotation.from_euler("y", 90, degrees=True).as_matrix(), np.zeros(3)],
                            [[0, 0, 0, 1]]])
    return m


def test_shot_sees_the_front_of_a_cylinder():
    mesh = make("golden_cylinder")
    cloud, posed = shot(mesh, noise=False)
    assert isinstance(cloud, Cloud) and len(cloud) > 300
    r = np.hypot(*(cloud.points[:, :2] - posed.bounds.mean(axis=0)[:2]).T)
    side = cloud.points[:, 2] < posed.bounds[1, 2] - 1e-3
    assert np.all(np.abs(r[side] - 0.03) < 1e-3)  # on the surface
    # only the half facing the camera
    to_cam = cloud.viewpoint[:2] - posed.bounds.mean(axis=0)[:2]
    assert np.all((cloud.points[side, :2] - posed.bounds.mean(axis=0)[:2]) @ to_cam > -0.005)
