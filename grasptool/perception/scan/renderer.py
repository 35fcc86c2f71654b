"""The renderer: open3d's RaycastingScene casts one ray per pixel of the pinhole camera; hits
become points in the WORLD frame, with the camera position as the cloud's viewpoint and its
orientation as viewpoint_rotation. The seeded sensor model adds what real structured-light
sensors do: depth noise growing with distance, random and edge dropout, loss at grazing angles,
optional disparity quantisation. Every point keeps its label (0 = table, k = k-th object)."""

from __future__ import annotations

from dataclasses import replace
from typing import Sequence

import numpy as np
import open3d as o3d
from scipy.special import ndtri

from grasptool.cloud import Cloud
from grasptool.errors import InputError
from grasptool.perception.scan.camera import CameraModel, CameraPose, Rig, View, load_camera
from grasptool.perception.scan.scans import CameraView, Scan, TwoCameraScan, merge_scans
from grasptool.perception.scan.tabletop import SceneObject, Table


def _raycasting_scene(objects: Sequence[SceneObject], table: Table | None):
    scene = o3d.t.geometry.RaycastingScene()
    label_of = {}

    def add(mesh, label):
        v = o3d.core.Tensor(np.asarray(mesh.vertices, dtype=np.float32))
        f = o3d.core.Tensor(np.asarray(mesh.faces, dtype=np.uint32))
        label_of[scene.add_triangles(v, f)] = label

    for k, obj in enumerate(objects, start=1):
        add(obj.posed_mesh(), k)
    if table is not None:
        add(table.mesh(), 0)
    return scene, label_of


def _depth_edges(depth: np.ndarray, jump: float) -> np.ndarray:
    """Pixels whose depth differs by more than `jump` from a 4-neighbour (a miss counts as far)."""
    d = np.where(np.isfinite(depth), depth, 1e6)
    edge = np.zeros(d.shape, dtype=bool)
    dv = np.abs(np.diff(d, axis=0)) > jump
    dh = np.abs(np.diff(d, axis=1)) > jump
    edge[1:] |= dv
    edge[:-1] |= dv
    edge[:, 1:] |= dh
    edge[:, :-1] |= dh
    return edge


def render(objects: Sequence[SceneObject], camera: CameraModel, pose: CameraPose, *,
           table: Table | None = Table(), noise: bool = True, seed=0, name: str = "camera",
           _scene=None) -> Scan:
    """Render the objects (and table) seen by `camera` at `pose` into a world-frame Scan.

    noise=False gives an ideal sensor: exact depths, no dropout or quantisation (the range
    limits still apply). With noise, every random draw comes from `seed`."""
    if not objects:
        raise InputError("nothing to render: no objects")
    scene, label_of = _scene or _raycasting_scene(objects, table)
    W, H = camera.width, camera.height
    rays = o3d.t.geometry.RaycastingScene.create_rays_pinhole(
        o3d.core.Tensor(camera.intrinsic_matrix), o3d.core.Tensor(pose.extrinsic), W, H)
    hit = scene.cast_rays(rays)
    # Ray directions have unit z in the camera frame, so t_hit is the depth itself.
    depth = hit["t_hit"].numpy()
    idx = np.flatnonzero(np.isfinite(depth.ravel()))  # the sensor model only touches hit pixels
    z_meas = depth.ravel()[idx].astype(np.float64)
    d = rays.numpy().reshape(-1, 6)[idx, 3:].astype(np.float64)

    rng = np.random.default_rng(seed)
    if noise and idx.size:
        drop = camera.dropout
        # Four uniform draws per pixel (not per hit), so a pixel's noise does not depend on what
        # the other pixels see; Gaussians come from them by the inverse normal CDF on hits only.
        u = rng.random((4, H * W))[:, idx]
        n = hit["primitive_normals"].numpy().reshape(-1, 3)[idx]
        cos_inc = np.abs(np.einsum("ij,ij->i", n, d)) / np.sqrt(np.einsum("ij,ij->i", d, d))
        angle = np.degrees(np.arccos(np.minimum(cos_inc, 1.0)))
        span = max(drop.grazing_max_deg - drop.grazing_start_deg, 1e-9)
        p_graze = np.clip((angle - drop.grazing_start_deg) / span, 0.0, 1.0)
        p_graze[angle > drop.grazing_max_deg] = 1.0
        # Independent losses multiply: one draw decides against the product of the survivals.
        survive = (1.0 - p_graze) * (1.0 - drop.random)
        if drop.edge_jump > 0 and drop.edge_dropout > 0:
            survive = survive * np.where(_depth_edges(depth, drop.edge_jump).ravel()[idx], 1.0 - drop.edge_dropout, 1.0)
        keep = u[0] < survive
        idx, z_meas, d = idx[keep], z_meas[keep], d[keep]
        g = ndtri(np.clip(u[1:, keep], 1e-12, 1.0 - 1e-12))
        z_meas = z_meas + g[0] * camera.noise.sigma(z_meas)
        q = camera.quantization
        if q.enabled:
            fb = camera.fx * q.baseline
            disp = np.maximum(np.round(fb / np.maximum(z_meas, 1e-6) / q.disparity_step_px), 1.0)
            z_meas = fb / (disp * q.disparity_step_px)
        if camera.noise.lateral_px > 0:
            du, dv = g[1, :, None] * camera.noise.lateral_px, g[2, :, None] * camera.noise.lateral_px
            d = d + (du / camera.fx) * pose.rotation[:, 0] + (dv / camera.fy) * pose.rotation[:, 1]
    in_range = (z_meas >= camera.min_range) & (z_meas <= camera.max_range)
    idx, z_meas, d = idx[in_range], z_meas[in_range], d[in_range]
    points = pose.position + d * z_meas[:, None]
    lookup = np.zeros(max(label_of) + 1, dtype=np.uint8)
    lookup[list(label_of)] = list(label_of.values())
    labels = lookup[hit["geometry_ids"].numpy().ravel()[idx]]
    cloud = Cloud(points=points, frame="world", viewpoint=pose.position,
                  viewpoint_rotation=pose.quaternion, source=f"scan:{name}")
    view = CameraView(name=name, model=camera, pose=pose, n_points=int(idx.size))
    return Scan(cloud=cloud, labels=labels, camera_index=np.zeros(idx.size, np.uint8), cameras=(view,),
                objects=tuple(objects), table=table, seed=int(seed) if np.isscalar(seed) else int(np.ravel(seed)[0]),
                noise=noise, pixel_index=idx.astype(np.int64))


def render_view(objects, view: View, *, table: Table | None = Table(), noise: bool = True, seed=0) -> Scan:
    return render(objects, load_camera(view.camera), view.pose(objects), table=table, noise=noise,
                  seed=seed, name=view.name)


def render_two_camera(objects: Sequence[SceneObject], rig: Rig = Rig(), *, table: Table | None = Table(),
                      noise: bool = True, seed: int = 0, head_pose: CameraPose | None = None,
                      hand_pose: CameraPose | None = None) -> TwoCameraScan:
    """Head and hand clouds of one scene and the merged "big" cloud (head points first)."""
    built = _raycasting_scene(objects, table)
    scans = []
    for k, (view, pose) in enumerate(((rig.head, head_pose), (rig.hand, hand_pose))):
        pose = pose or view.pose(objects)
        s = render(objects, load_camera(view.camera), pose, table=table, noise=noise,
                   seed=[int(seed), k], name=view.name, _scene=built)
        scans.append(replace(s, seed=int(seed)))
    return TwoCameraScan(head=scans[0], hand=scans[1], merged=merge_scans(scans))
