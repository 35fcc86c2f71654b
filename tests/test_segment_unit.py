"""segment: each stage on synthetic scenes with known answers, plus properties."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from grasptool.cloud import Cloud
from grasptool.errors import NoResultError
from grasptool.perception.segment import (
    Clustering, SegmentConfig, TableRemoval, euclidean_clusters, label_scores, ransac_plane, segment,
    voxel_downsample,
)


def table_scene(seed=0, n_table=20000, tilt_deg=0.0, objects=((0.0, 0.0),)):
    """A noisy table (z=0, optionally tilted about x) with spheres r=4 cm standing on it."""
    rng = np.random.default_rng(seed)
    table = np.c_[rng.uniform(-0.4, 0.4, (n_table, 2)), rng.normal(0, 0.0015, n_table)]
    parts, labels = [table], [np.zeros(n_table, int)]
    for k, (x, y) in enumerate(objects, start=1):
        s = rng.normal(size=(4000, 3))
        s = s / np.linalg.norm(s, axis=1, keepdims=True) * 0.04 + [x, y, 0.04]
        s = s[s[:, 2] > 0.012]  # the part resting on the table is hidden by it
        parts.append(s)
        labels.append(np.full(len(s), k))
    pts = np.concatenate(parts)
    t = np.radians(tilt_deg)
    rot = np.array([[1, 0, 0], [0, np.cos(t), -np.sin(t)], [0, np.sin(t), np.cos(t)]])
    return pts @ rot.T, np.concatenate(labels), rot @ np.array([0, 0, 1.0])


def test_voxel_downsample_one_point_per_voxel_and_real_points():
    rng = np.random.default_rng(1)
    pts = rng.uniform(0, 0.1, (5000, 3))
    idx = voxel_downsample(pts, 0.01)
    keys = np.floor(pts[idx] / 0.01).astype(int)
    assert len(np.unique(keys, axis=0)) == len(idx)  # one per voxel
    assert len(np.unique(np.floor(pts / 0.01).astype(int), axis=0)) == len(idx)  # every voxel kept
    assert np.all(np.diff(idx) > 0)


def test_voxel_downsample_is_independent_of_point_order():
    rng = np.random.default_rng(2)
    pts = rng.uniform(0, 0.05, (2000, 3))
    perm = rng.permutation(len(pts))
    a = pts[voxel_downsample(pts, 0.01)]
    b = pts[perm][voxel_downsample(pts[perm], 0.01)]
    assert np.allclose(np.sort(a, axis=0), np.sort(b, axis=0))


@pytest.mark.parametrize("tilt", [0.0, 20.0])
def test_ransac_finds_the_table_plane(tilt):
    pts, _, normal = table_scene(tilt_deg=tilt)
    plane = ransac_plane(pts, TableRemoval(), np.array([0, 0, 1.0]) + normal, np.random.default_rng(0))
    assert abs(abs(plane.normal @ normal) - 1) < 1e-3
    assert plane.normal @ normal > 0  # oriented towards the viewpoint side
    assert (plane.distance(pts) <= TableRemoval().distance_threshold).sum() >= 0.98 * 20000


def test_euclidean_clusters_separate_objects_and_order_by_size():
    rng = np.random.default_rng(3)
    a = rng.uniform(0, 0.05, (800, 3))
    b = rng.uniform(0, 0.05, (300, 3)) + [0.2, 0, 0]
    noise = np.array([[1.0, 1.0, 1.0]])
    groups = euclidean_clusters(np.r_[b, a, noise], Clustering(tolerance=0.02, min_points=10))
    assert [len(g) for g in groups] == [800, 300]
    assert set(groups[0]) == set(range(300, 1100))


@pytest.mark.parametrize("tilt", [0.0, 15.0])
def test_segment_keeps_object_and_drops_table(tilt):
    pts, labels, normal = table_scene(tilt_deg=tilt)
    cloud = Cloud(pts, viewpoint=0.6 * normal + [0.3, 0, 0], frame="world")
    cfg = SegmentConfig()
    res = segment(cloud, cfg)
    scores = label_scores(res.objects[0].points, pts, labels == 1, radius=cfg.voxel_size * np.sqrt(3))
    assert scores["object_kept"] >= 0.95
    assert scores["table_fraction"] <= 0.02
    assert res.counts["clusters"] == 1


def test_segment_select_nearest_and_all():
    pts, labels, _ = table_scene(objects=((0.0, 0.0), (0.25, 0.0)))
    cloud = Cloud(pts, viewpoint=[0.3, 0.0, 0.5], frame="world")
    near = segment(cloud, SegmentConfig(select="nearest")).objects
    assert len(near) == 1 and near[0].points[:, 0].mean() > 0.2
    every = segment(cloud, SegmentConfig(select="all")).objects
    assert len(every) == 2


def test_segment_is_deterministic():
    pts, _, _ = table_scene(seed=5)
    cloud = Cloud(pts, viewpoint=[0.3, 0, 0.6])
    a, b = segment(cloud, SegmentConfig(seed=7)), segment(cloud, SegmentConfig(seed=7))
    assert np.array_equal(a.objects[0].points, b.objects[0].points)


def test_segment_nothing_in_range_is_no_result():
    pts, _, _ = table_scene()
    cloud = Cloud(pts, viewpoint=[10.0, 0, 0])
    with pytest.raises(NoResultError, match="distance filter"):
        segment(cloud, SegmentConfig())


@settings(max_examples=25, deadline=None)
@given(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1), st.floats(0, 2 * np.pi))
def test_segment_is_invariant_to_rigid_motion(tx, ty, tz, yaw):
    """Moving cloud and viewpoint together moves the object cloud the same way (voxel grids
    are axis-aligned, so compare with down-sampling off, and with Euclidean clustering: LCCP's
    supervoxel seeds lie on such a grid too; in the scene's working frame both are frame-free,
    see test_scene.py)."""
    pts, _, _ = table_scene(seed=11, n_table=6000)
    rot = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    t = np.array([tx, ty, tz])
    cfg = SegmentConfig(voxel_size=0.0, method="euclidean")
    a = segment(Cloud(pts, viewpoint=[0.3, 0, 0.6]), cfg).objects[0].points
    b = segment(Cloud(pts @ rot.T + t, viewpoint=rot @ [0.3, 0, 0.6] + t), cfg).objects[0].points
    assert len(a) == len(b)
    assert np.allclose(np.sort(a @ rot.T + t, axis=0), np.sort(b, axis=0), atol=1e-9)
