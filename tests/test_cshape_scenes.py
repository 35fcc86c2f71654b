"""Rendered single-view clouds of primitives on a table for the C-shape tests (open3d raycast).

`view(mesh, eye)` returns the object's visible points as a world-frame Cloud seen from `eye`,
plus the posed mesh; the table is in the render (it occludes) but not in the cloud."""

from __future__ import annotations

import numpy as np
import open3d as o3d
import pytest
import trimesh

from grasptool.cloud import Cloud


def look_at_rays(eye, target, width=240, height=180, fov_deg=50.0):
    eye, target = np.asarray(eye, float), np.asarray(target, float)
    return o3d.t.geometry.RaycastingScene.create_rays_pinhole(
        fov_deg=fov_deg, center=o3d.core.Tensor(target, o3d.core.float32),
        eye=o3d.core.Tensor(eye, o3d.core.float32), up=o3d.core.Tensor([0.0, 0.0, 1.0], o3d.core.float32),
        width_px=width, height_px=height)


def view(mesh: trimesh.Trimesh, eye, target=None, *, table_z: float | None = 0.0, noise: float = 0.0,
         seed: int = 0, width=240, height=180, fov_deg=50.0) -> Cloud:
    scene = o3d.t.geometry.RaycastingScene()
    obj = scene.add_triangles(o3d.core.Tensor(np.asarray(mesh.vertices, np.float32)),
                              o3d.core.Tensor(np.asarray(mesh.faces, np.uint32)))
    if table_z is not None:
        s = 2.0
        v = np.array([[-s, -s, table_z], [s, -s, table_z], [s, s, table_z], [-s, s, table_z]], np.float32)
        scene.add_triangles(o3d.core.Tensor(v), o3d.core.Tensor(np.array([[0, 1, 2], [0, 2, 3]], np.uint32)))
    target = mesh.bounds.mean(axis=0) if target is None else target
    rays = look_at_rays(eye, target, width, height, fov_deg)
    hit = scene.cast_rays(rays)
    t = hit["t_hit"].numpy().ravel()
    gid = hit["geometry_ids"].numpy().ravel()
    r = rays.numpy().reshape(-1, 6).astype(np.float64)
    ok = np.isfinite(t) & (gid == obj)
    pts = r[ok, :3] + r[ok, 3:] * t[ok, None]
    if noise > 0:
        pts = pts + np.random.default_rng(seed).normal(0, noise, pts.shape)
    return Cloud(points=pts, frame="world", viewpoint=np.asarray(eye, float), source="test-render")


def standing(mesh: trimesh.Trimesh, xy=(0.0, 0.0)) -> trimesh.Trimesh:
    m = mesh.copy()
    lo, hi = m.bounds
    m.apply_translation([xy[0] - (lo[0] + hi[0]) / 2, xy[1] - (lo[1] + hi[1]) / 2, -lo[2]])
    return m


def cylinder(radius=0.03, height=0.16):
    return standing(trimesh.creation.cylinder(radius=radius, height=height, sections=64))


def box(extents=(0.06, 0.08, 0.14)):
    return standing(trimesh.creation.box(extents=extents))


def sphere(radius=0.035):
    return standing(trimesh.creation.icosphere(subdivisions=4, radius=radius))


EYE = (0.55, -0.25, 0.40)


def test_view_renders_only_the_visible_side():
    m = cylinder()
    c = view(m, EYE)
    assert len(c) > 500
    # every point is on the surface, and on the camera's side of the axis
    r = np.hypot(c.points[:, 0], c.points[:, 1])
    side = (r > 0.029) & (c.points[:, 2] < 0.159)
    assert np.all(np.abs(r[side] - 0.03) < 1e-3)
    to_eye = np.asarray(EYE[:2]) / np.linalg.norm(EYE[:2])
    assert np.all(c.points[side, :2] @ to_eye > -0.01)
