"""Single-view clouds of known shapes for the boundary tests: trimesh primitives seen by the
project's virtual depth camera (grasptool.perception.scan: Kinect QVGA intrinsics, depth noise,
dropout at grazing angles and silhouette edges, all seeded). The table is left out, as after
segmentation; shapes lie on the table plane z = 0.
"""

from __future__ import annotations

import numpy as np
import trimesh

from grasptool.cloud import Cloud
from grasptool.perception.scan import SceneObject, load_camera, look_at, render


def camera_eye(target, distance=0.6, azimuth_deg=180.0, elevation_deg=70.0) -> np.ndarray:
    az, el = np.radians(azimuth_deg), np.radians(elevation_deg)
    return np.asarray(target, float) + distance * np.array(
        [np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])


def scan(mesh: trimesh.Trimesh, eye, target=None, camera="kinect_qvga", noise=True, seed=0) -> Cloud:
    """Visible surface of `mesh` seen from `eye` (the viewpoint of the returned cloud)."""
    target = mesh.bounds.mean(axis=0) if target is None else target
    return render([SceneObject("shape", mesh)], load_camera(camera), look_at(eye, target), table=None,
                  noise=noise, seed=seed).cloud


def on_table(mesh: trimesh.Trimesh, yaw_deg=0.0, xy=(0.0, 0.0)) -> trimesh.Trimesh:
    m = mesh.copy()
    m.apply_transform(trimesh.transformations.rotation_matrix(np.radians(yaw_deg), [0, 0, 1]))
    lo, hi = m.bounds
    m.apply_translation([xy[0] - (lo[0] + hi[0]) / 2, xy[1] - (lo[1] + hi[1]) / 2, -lo[2]])
    return m


def plate(size=(0.20, 0.08, 0.02), yaw_deg=0.0):
    return on_table(trimesh.creation.box(size), yaw_deg)


def cylinder_lying(radius=0.03, length=0.20, yaw_deg=0.0):
    c = trimesh.creation.cylinder(radius=radius, height=length, sections=64)
    c.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))  # axis along x
    return on_table(c, yaw_deg)


def cylinder_standing(radius=0.03, height=0.16):
    return on_table(trimesh.creation.cylinder(radius=radius, height=height, sections=64))


def l_plate(long=(0.25, 0.06), short=(0.06, 0.10), thickness=0.015, yaw_deg=0.0):
    """An L of a long arm along x ([0, long_x] x [0, long_y]) and a short arm up at x in
    [0, short_x] above it; the area centroid lies inside the long arm."""
    from shapely.geometry import Polygon

    lx, ly = long
    sx, sy = short
    poly = Polygon([(0, 0), (lx, 0), (lx, ly), (sx, ly), (sx, ly + sy), (0, ly + sy)])
    m = trimesh.creation.extrude_polygon(poly, thickness)
    lo, hi = m.bounds
    rot = trimesh.transformations.rotation_matrix(np.radians(yaw_deg), [0, 0, 1])
    m.apply_transform(rot)
    return m, poly, rot[:3, :3]


def scan_from_above(mesh, elevation_deg=75.0, azimuth_deg=200.0, distance=0.6, seed=0, **kw) -> Cloud:
    target = mesh.bounds.mean(axis=0)
    return scan(mesh, camera_eye(target, distance, azimuth_deg, elevation_deg), target, seed=seed, **kw)


# ---- the scanner itself ---------------------------------------------------------------------

def test_scan_sees_only_the_visible_surface():
    m = plate()
    cloud = scan_from_above(m, elevation_deg=89.0, noise=False)
    assert len(cloud) > 500
    # Seen straight from above: (nearly) every hit is on the top face.
    assert np.mean(np.abs(cloud.points[:, 2] - 0.02) < 1e-6) > 0.97
    assert np.allclose(cloud.viewpoint, camera_eye(m.bounds.mean(axis=0), 0.6, 200.0, 89.0))


def test_scan_is_seeded():
    m = plate()
    a = scan_from_above(m, seed=3)
    b = scan_from_above(m, seed=3)
    c = scan_from_above(m, seed=4)
    assert np.array_equal(a.points, b.points)
    assert not np.array_equal(a.points, c.points)
