"""pca's upward views (`upward_views`, ours, off by default) and the no-grasp reason's last check.

A table camera looking down at the object closes the fingers of the camera's object frame
(Eq 3.3) across its viewing ray, tilted as much from the table; the lower open finger of a side
grasp goes below the table and `reject_below_table` refuses every candidate that passed steps
4-7. The upward views scan the same points in frames turned about the principal axis towards
overhead and keep the smallest turn whose grasp clears the table.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from grasptool.cloud import Cloud
from grasptool.grasp_types import load_gripper
from grasptool.grasping.pca import load_config, object_axes, plan
from grasptool.grasping.pca import scan as pca_scan
from grasptool.perception.features import pca_frame

TABLE = [0.0, 0.0, 1.0, 0.0]  # z = 0, normal up


def visible_points(mesh: trimesh.Trimesh, viewpoint, n: int, seed: int = 1) -> np.ndarray:
    pts, face = trimesh.sample.sample_surface(mesh, n, seed=seed)
    facing = np.einsum("ij,ij->i", mesh.face_normals[face], np.asarray(viewpoint) - pts) > 0
    return pts[facing]


@pytest.fixture(scope="module")
def gripper():
    return load_gripper("lacquey_fetch")


@pytest.fixture(scope="module")
def lifted_rod() -> Cloud:
    """A 3 cm rod, 15 cm long along x, its axis 4 cm above the table (on a support), seen from
    0.7 m at 60° above the horizontal: a sparse single view (~650 points, about 2 mm apart)."""
    rod = trimesh.creation.cylinder(radius=0.015, height=0.15, sections=64)
    rod.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))
    rod.apply_translation([0.0, 0.0, 0.04])
    e = np.deg2rad(60.0)
    vp = np.array([0.05, -0.7 * np.cos(e), 0.04 + 0.7 * np.sin(e)])
    return Cloud(points=visible_points(rod, vp, 1500), viewpoint=vp, frame="world")


def _tilt_deg(closing) -> float:
    return float(np.degrees(np.arcsin(abs(np.asarray(closing) @ np.asarray(TABLE[:3])))))


def test_the_table_refuses_every_camera_frame_grasp_and_the_reason_says_so(lifted_rod, gripper):
    res = plan(lifted_rod, gripper, load_config(), table_plane=TABLE)
    assert not res.grasps
    status = res.features["status"]
    assert (status == pca_scan.BELOW_TABLE).sum() > 10 and not (status == pca_scan.ACCEPTED).any()
    # the most common reason is not the one that decided; the reason names both
    assert "last check reached: gripper_below_table" in res.reason
    assert "upward_view" not in res.extra
    # without the table the camera frame's grasp exists: it is the table that refuses it
    assert plan(lifted_rod, gripper, load_config()).grasps


def test_upward_views_turn_one_step_and_clear_the_table(lifted_rod, gripper):
    cfg = load_config(None, {"upward_views": True})
    res = plan(lifted_rod, gripper, cfg, table_plane=TABLE)
    assert res.grasps, res.reason
    up = res.extra["upward_view"]
    assert up["index"] == 1 and abs(up["turn_deg"]) == pytest.approx(10.0)
    frame = pca_frame(lifted_rod.points)
    camera_axes = object_axes(frame.axes[:, 0], frame.centroid, lifted_rod.viewpoint)
    n = np.asarray(TABLE[:3])
    for g in res.grasps:
        assert g.metrics["upward_turn_deg"] == up["turn_deg"]
        assert abs(g.closing @ np.array([1.0, 0, 0])) < 0.05  # across the rod
        # the closing line is 10° nearer the table's plane than the camera frame's
        assert _tilt_deg(g.closing) == pytest.approx(_tilt_deg(camera_axes[:, 0]) - 10.0, abs=1.5)
        assert g.width == pytest.approx(0.03 + cfg.clearance, abs=0.005)
        assert abs(g.position[2] - 0.04) < 0.015  # about the rod's axis
        # the open gripper, taken in by the fingers' lead, stays above the table all the way in
        lead = gripper.tip_lead(g.width) * min(0.0, float(n @ g.approach))
        assert g.lowest_on_approach(gripper, TABLE, 0.10) + lead >= 0.0
    # the view the grasps come from is the one drawn: its frame turned, not the camera's
    assert not np.allclose(res.features["axes"][:, 0], camera_axes[:, 0], atol=1e-3)


def test_upward_views_change_nothing_without_a_table_or_when_the_camera_frame_grasps(lifted_rod, gripper):
    up = load_config(None, {"upward_views": True})
    plain = load_config()
    a, b = plan(lifted_rod, gripper, up), plan(lifted_rod, gripper, plain)  # no table: no "up"
    assert [g.to_json() for g in a.grasps] == [g.to_json() for g in b.grasps] and a.grasps
    # a box seen from straight above: the camera's frame already grasps it above the table
    box = trimesh.creation.box([0.15, 0.04, 0.03])
    box.apply_translation([0.0, 0.0, 0.015])
    vp = np.array([0.0, 0.0, 0.7])
    cloud = Cloud(points=visible_points(box, vp, 4000), viewpoint=vp, frame="world")
    a, b = plan(cloud, gripper, up, table_plane=TABLE), plan(cloud, gripper, plain, table_plane=TABLE)
    assert a.grasps and [g.to_json() for g in a.grasps] == [g.to_json() for g in b.grasps]
    assert "upward_view" not in a.extra


def test_upward_views_are_off_by_default():
    cfg = load_config()
    assert cfg.upward_views is False and cfg.upward_step_deg == 10.0
