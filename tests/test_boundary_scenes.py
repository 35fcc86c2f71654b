"""Synthetic single-view clouds of known shapes for the boundary tests and benchmark.

A pinhole camera ray-casts a trimesh primitive with open3d's RaycastingScene; only the first
hits (the visible surface) become points, with seeded Gaussian depth noise. The table is left
out (as after segmentation). Shapes lie on the table plane z = 0.
"""

from __future__ import annotations

import numpy as np
import trimesh

from grasptool.cloud import Cloud


def look_at_extrinsic(eye, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    eye, target = np.asarray(eye, float), np.asarray(target, float)
    z = target - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    if np.linalg.norm(x) < 1e-6:
        x = np.cross(z, [1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    rot = np.column_stack([x, y, z])
    ext = np.eye(4)
    ext[:3, :3] = rot.T
    ext[:3, 3] = -rot.T @ eye
    return ext


def camera_eye(target, distance=0.6, azimuth_deg=180.0, elevation_deg=70.0) -> np.ndarray:
    az, el = np.radians(azimuth_deg), np.radians(elevation_deg)
    return np.asarray(target, float) + distance * np.array(
        [np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])


def scan(mesh: trimesh.Trimesh, eye, target=None, width=320, height=240, fov_deg=58.0,
         noise=0.0008, seed=0) -> Cloud:
    """Visible surface of `mesh` seen from `eye` (viewpoint of the returned cloud)."""
    import open3d as o3d

    target = mesh.bounds.mean(axis=0) if target is None else target
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(np.asarray(mesh.vertices, np.float32)),
                        o3d.core.Tensor(np.asarray(mesh.faces, np.uint32)))
    f = (width / 2) / np.tan(np.radians(fov_deg) / 2)
    intr = np.array([[f, 0, width / 2], [0, f, height / 2], [0, 0, 1.0]])
    rays = o3d.t.geometry.RaycastingScene.create_rays_pinhole(
        o3d.core.Tensor(intr), o3d.core.Tensor(look_at_extrinsic(eye, target)), width, height)
    hit = scene.cast_rays(rays)
    t = hit["t_hit"].numpy().ravel().astype(float)
    r = rays.numpy().reshape(-1, 6).astype(float)
    ok = np.isfinite(t)
    d = r[ok, 3:]
    rng = np.random.default_rng(seed)
    tt = t[ok] + rng.standard_normal(ok.sum()) * noise  # depth noise along the ray
    pts = r[ok, :3] + d * tt[:, None]
    return Cloud(points=pts, frame="world", viewpoint=np.asarray(eye, float), source="synthetic")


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
    cloud = scan_from_above(m, elevation_deg=89.0, noise=0.0)
    assert len(cloud) > 1000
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
