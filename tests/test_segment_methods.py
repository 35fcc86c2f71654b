"""segment --method: region growing and LCCP on synthetic scenes of known geometry (touching
and stacked boxes on a table), properties, and the command line."""

import json

import numpy as np
import pytest
from scipy.spatial import cKDTree
from hypothesis import given, settings, strategies as st

from grasptool.cloud import Cloud
from grasptool.io.clouds import read_cloud
from grasptool.perception.features import estimate_normals
from grasptool.perception.lccp import LCCPConfig, convex_edges, lccp_labels
from grasptool.perception.region_growing import RegionGrowingConfig, region_growing_labels
from grasptool.perception.segment import SegmentConfig, segment

VIEW = np.array([-0.5, -0.4, 0.7])  # a camera above and in front of the table


def box_surface(rng, centre_xy, size, z0=0.0, spacing=0.002):
    """Points on the faces of a box (x, y, z sizes) standing at z0 that the camera at VIEW sees:
    top, -x and -y sides (1 mm noise)."""
    sx, sy, sz = size
    cx, cy = centre_xy
    faces = []
    for dims, fixed_axis, fixed_value in (((sx, sy), 2, z0 + sz), ((sy, sz), 0, cx - sx / 2),
                                          ((sx, sz), 1, cy - sy / 2)):
        n = int(dims[0] * dims[1] / spacing ** 2)
        u = rng.uniform(-0.5, 0.5, (n, 2)) * dims
        p = np.zeros((n, 3))
        free = [a for a in range(3) if a != fixed_axis]
        centre = {0: cx, 1: cy, 2: z0 + sz / 2}
        for k, a in enumerate(free):
            p[:, a] = u[:, k] + centre[a]
        p[:, fixed_axis] = fixed_value
        faces.append(p)
    return np.concatenate(faces) + rng.normal(0, 0.0005, (sum(len(f) for f in faces), 3))


def scene(boxes, seed=0):
    """Table (z = 0) plus boxes [(centre_xy, size, z0)]; returns points and labels (0 = table)."""
    rng = np.random.default_rng(seed)
    n_table = 40000
    parts = [np.c_[rng.uniform(-0.25, 0.25, (n_table, 2)), rng.normal(0, 0.0005, n_table)]]
    labels = [np.zeros(n_table, int)]
    for k, (xy, size, z0) in enumerate(boxes, start=1):
        b = box_surface(rng, xy, size, z0)
        if z0 == 0:  # the table is hidden under a box standing on it
            inside = (np.abs(parts[0][:, 0] - xy[0]) < size[0] / 2) & (np.abs(parts[0][:, 1] - xy[1]) < size[1] / 2)
            parts[0], labels[0] = parts[0][~inside], labels[0][~inside]
        for other_xy, other_size, other_z0 in boxes:  # faces pressed against another box are hidden
            if (other_xy, other_size, other_z0) == (xy, size, z0):
                continue
            half = np.asarray(other_size) / 2 + 0.001
            centre = np.r_[other_xy, other_z0 + other_size[2] / 2]
            b = b[~np.all(np.abs(b - centre) <= half, axis=1)]
        parts.append(b)
        labels.append(np.full(len(b), k))
    return np.concatenate(parts), np.concatenate(labels)


def object_labels_isolated(points, labels, cfg):
    """Per box label: is it one cluster at recall and precision >= 0.8 (on the down-sampled
    points the clusters are made of)?"""
    res = segment(Cloud(points, viewpoint=VIEW), cfg)
    down = res.stages["downsample"].points
    _, idx = cKDTree(points).query(down)
    down_labels = labels[idx]
    tree = cKDTree(down)
    assigned = np.full(len(down), -1)
    for i, c in enumerate(res.clusters):
        _, j = tree.query(c.points)
        assigned[j] = i
    ok = []
    for k in np.unique(labels[labels > 0]):
        m = down_labels == k
        ids, cnt = np.unique(assigned[m], return_counts=True)
        cnt = np.where(ids >= 0, cnt, 0)
        j = int(np.argmax(cnt))
        recall = cnt[j] / m.sum()
        precision = cnt[j] / max(np.sum(assigned == ids[j]), 1)
        ok.append(bool(ids[j] >= 0 and recall >= 0.8 and precision >= 0.8))
    return ok, res


def touching(w2=0.08, d2=0.04, h1=0.12, h2=0.06):
    """A tall box and a lower one pressed against its camera-side (-x) face, set back in y so
    no face of one is flush with a face of the other (flush coplanar faces are one surface to
    any geometric method)."""
    return [((0.0, 0.0), (0.08, 0.06, h1), 0.0), ((-0.04 - w2 / 2, 0.03 - d2 / 2), (w2, d2, h2), 0.0)]


TOUCHING = touching()
STACKED = [((0.0, 0.0), (0.10, 0.08, 0.06), 0.0), ((0.0, 0.0), (0.06, 0.05, 0.05), 0.06)]


@pytest.mark.parametrize("boxes", [TOUCHING, STACKED], ids=["touching", "stacked"])
def test_lccp_keeps_touching_and_stacked_boxes_apart_euclidean_merges_them(boxes):
    pts, labels = scene(boxes)
    ok, res = object_labels_isolated(pts, labels, SegmentConfig(method="lccp", select="all"))
    assert ok == [True, True], res.counts
    ok_e, _ = object_labels_isolated(pts, labels, SegmentConfig(method="euclidean", select="all"))
    assert ok_e == [False, False]  # one cluster holds both boxes


# The lower box's top is at least one supervoxel seed spacing (2.5 cm) below the tall one's: a
# smaller step can fall inside one supervoxel, which then joins both boxes across the crease.
# At a 2 cm step with the tall box 8.8 cm high, 1 seed in 6 merged them (hypothesis found it);
# from 2.5 cm, 0 of 70 random cases and 0 of 24 seeds at that corner did. docs/segment.md.
@settings(max_examples=6, deadline=None)
@given(w2=st.floats(0.05, 0.10), d2=st.floats(0.03, 0.045), h1=st.floats(0.08, 0.15),
       lower=st.floats(0.025, 0.05), seed=st.integers(0, 1000))
def test_lccp_isolates_two_touching_boxes_of_any_size(w2, d2, h1, lower, seed):
    pts, labels = scene(touching(w2, d2, h1, h1 - lower), seed)
    ok, res = object_labels_isolated(pts, labels, SegmentConfig(method="lccp", select="all"))
    assert ok == [True, True], res.counts


def test_lccp_partition_does_not_depend_on_point_order():
    # (RANSAC draws point indices, so the whole pipeline is seeded per order; the method is not)
    pts, labels = scene(TOUCHING, seed=3)
    boxes = pts[labels > 0]
    perm = np.random.default_rng(0).permutation(len(boxes))
    normals, _ = estimate_normals(boxes, VIEW, k=16)
    a = lccp_labels(boxes, normals, LCCPConfig())
    b = lccp_labels(boxes[perm], normals[perm], LCCPConfig())
    pairs = set(zip(a[perm].tolist(), b.tolist()))  # same partition: labels map one to one
    assert len(pairs) == len(set(a.tolist())) == len(set(b.tolist())) >= 2


def test_region_growing_splits_a_box_at_its_creases_and_keeps_each_face_whole():
    rng = np.random.default_rng(1)
    box = box_surface(rng, (0.0, 0.0), (0.10, 0.08, 0.12))
    normals, curvature = estimate_normals(box, VIEW, k=16)
    labels = region_growing_labels(box, normals, curvature, RegionGrowingConfig())
    n_top = int(0.10 * 0.08 / 0.002 ** 2)
    top = labels[:n_top]
    # the top face is one region (crease points aside) and no side-face point is in it
    main = np.bincount(top[top >= 0]).argmax()
    assert np.mean(top == main) > 0.85
    assert np.mean(labels[n_top:] == main) < 0.02


def test_region_growing_does_not_depend_on_point_order():
    rng = np.random.default_rng(2)
    box = box_surface(rng, (0.0, 0.0), (0.08, 0.08, 0.08))
    perm = rng.permutation(len(box))
    cfg = RegionGrowingConfig()
    n1, c1 = estimate_normals(box, VIEW, k=16)
    a = region_growing_labels(box, n1, c1, cfg)
    b = region_growing_labels(box[perm], n1[perm], c1[perm], cfg)
    # same partition: a one-to-one map between the label sets
    pairs = set(zip(a[perm].tolist(), b.tolist()))
    assert len(pairs) == len(set(a.tolist())) == len(set(b.tolist()))


def test_convexity_of_a_box_edge_and_of_a_crease():
    # top face and side face of a box meet convexly; box side and table meet concavely
    centroids = np.array([[0, 0, 1.0], [1.0, 0, 0], [2.0, 0, 0], [1.0, 0, 0.5]])
    normals = np.array([[0, 0, 1.0], [1.0, 0, 0], [0, 0, 1.0], [1.0, 0, 0]])
    edges = np.array([[0, 1], [2, 3]])
    assert convex_edges(centroids, normals, edges, 10.0, sanity=True).tolist() == [True, False]
    # nearly parallel normals join whatever the sign (a flat, noisy surface)
    flat_n = np.array([[0, 0, 1.0], [np.sin(0.05), 0, np.cos(0.05)]])
    flat_c = np.array([[0, 0, 0.0], [0.02, 0, 0.0]])
    assert convex_edges(flat_c, flat_n, np.array([[0, 1]]), 10.0, sanity=True).tolist() == [True]


def test_config_rejects_unknown_method_and_keys():
    from grasptool.config import validate
    from grasptool.errors import ConfigError

    with pytest.raises(ConfigError, match="allowed"):
        validate(SegmentConfig, {"method": "watershed"})
    with pytest.raises(ConfigError, match="unknown key 'lccp.seed'"):
        validate(SegmentConfig, {"lccp": {"seed": 1}})
    assert validate(SegmentConfig, {"lccp": {"concavity_tolerance_deg": 15}}).lccp.concavity_tolerance_deg == 15


def test_cli_segment_method_lccp_end_to_end(cli, tmp_path):
    from grasptool.io.pcd import write_pcd

    pts, _ = scene(STACKED)
    src = tmp_path / "stacked.pcd"
    write_pcd(src, Cloud(pts, viewpoint=VIEW))
    out = tmp_path / "obj.pcd"
    r = cli("segment", src, "-o", out, "--method", "lccp", "--select", "all")
    assert r.code == 0, r.stderr
    summary = json.loads((tmp_path / "obj.segment.json").read_text())
    assert summary["config"]["method"] == "lccp"
    # the two largest clusters: the lower box (top at 6 cm) and the box on it (6-11 cm)
    tops = sorted(np.percentile(read_cloud(p).points[:, 2], [5, 95]).tolist() for p in summary["outputs"][:2])
    assert tops[0][1] < 0.062 and tops[1][0] > 0.058 and tops[1][1] == pytest.approx(0.11, abs=0.004)


def test_cli_segment_bad_method_is_exit_2(cli, tmp_path):
    r = cli("segment", "clouds/mug_table.pcd", "-o", tmp_path / "o.pcd", "--method", "watershed")
    assert r.code == 2
    assert "watershed" in r.stderr and "lccp" in r.stderr
    assert not (tmp_path / "o.pcd").exists()


def test_the_method_names_are_the_config_models():
    # segment --help lists perception.segment_methods.METHODS without importing the methods
    from typing import get_args

    from grasptool.perception.segment_methods import METHODS

    assert get_args(SegmentConfig.model_fields["method"].annotation) == METHODS
