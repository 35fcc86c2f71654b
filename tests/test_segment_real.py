"""Segmentation of real cluttered tables: PCL's mOSD learn scenes (clouds/real/mosd_learn), their
labels, the scoring of results/tables/segment_real.md, and LCCP against Euclidean clustering on
a stacked-boxes scene and an occlusion scene."""

import numpy as np
import pytest

from grasptool.io.clouds import read_cloud
from grasptool.perception.segment import SegmentConfig
from grasptool.reports.segment_real import (
    CATEGORIES, learn_scenes, method_config, read_labels, score_labels, score_scene,
)

from conftest import ROOT

DATA = ROOT / "clouds" / "real" / "mosd_learn"


def test_all_45_learn_scenes_are_bundled_in_their_categories():
    scenes = learn_scenes(DATA)
    assert len(scenes) == 45
    assert [sum(c == name for _, c in scenes) for name, _ in CATEGORIES] == [17, 8, 8, 12]
    assert not (ROOT / "clouds" / "real" / "mosd_test").exists()


def test_labels_line_up_with_the_points_the_reader_keeps():
    path = DATA / "learn0.pcd"
    cloud, labels = read_cloud(path), read_labels(path)
    assert len(labels) == len(cloud) == 182292  # 640 x 480 minus the NaN (label 0) points
    assert cloud.dropped == {"non_finite": 640 * 480 - 182292}
    values, counts = np.unique(labels, return_counts=True)
    assert dict(zip(values.tolist(), counts.tolist())) == {1: 153323, 20: 20792, 30: 8177}
    # the table (label 1) is the large plane; the camera is at the origin of this frame
    assert np.allclose(cloud.viewpoint, 0)
    table = cloud.points[labels == 1]
    _, s, _ = np.linalg.svd(table[::50] - table[::50].mean(axis=0), full_matrices=False)
    assert s[2] / s[0] < 0.05


def test_read_labels_refuses_a_cloud_without_labels(tmp_path):
    from grasptool.errors import InputError

    with pytest.raises(InputError, match="no 'label' field"):
        read_labels(ROOT / "clouds" / "mug_table.pcd")


def test_scoring_counts_a_part_isolated_only_at_both_thresholds():
    # part 20: 10 points, 9 in cluster 0 (recall 0.9), cluster 0 also holds 2 table points
    # (precision 9/11 = 0.82): isolated. Part 30: 10 points split 7/3: not isolated.
    labels = np.array([20] * 10 + [30] * 10 + [1] * 2)
    assigned = np.array([0] * 9 + [-1] + [1] * 7 + [2] * 3 + [0, 0])
    parts, isolated, num, den = score_labels(labels, assigned, 3)
    assert (parts, isolated, den) == (2, 1, 20.0)
    assert num == pytest.approx(10 * 9 / 12 + 10 * 7 / 10)  # size x best IoU (9/12, 7/10) per part


@pytest.mark.parametrize("scene,category,parts", [("learn17", "stacked boxes", 2),
                                                  ("learn25", "occluded objects", 2)])
def test_lccp_isolates_stacked_and_occluding_boxes(scene, category, parts):
    base = SegmentConfig()
    lccp = score_scene(DATA / f"{scene}.pcd", method_config(base, "lccp"), category)
    assert (lccp.parts, lccp.isolated) == (parts, parts)
    assert lccp.wov_num / lccp.wov_den > 0.9  # measured 0.96-0.97


def test_euclidean_merges_the_stacked_boxes():
    euclid = score_scene(DATA / "learn17.pcd", method_config(SegmentConfig(), "euclidean"), "stacked boxes")
    assert (euclid.parts, euclid.isolated) == (2, 0)  # one cluster holds both boxes


def test_cli_segment_lccp_on_a_real_scene_writes_each_box(cli, tmp_path):
    out = tmp_path / "learn17.pcd"
    r = cli("segment", DATA / "learn17.pcd", "-o", out, "--method", "lccp", "--select", "all")
    assert r.code == 0, r.stderr
    scene_path = DATA / "learn17.pcd"
    cloud, labels = read_cloud(scene_path), read_labels(scene_path)
    from scipy.spatial import cKDTree

    tree = cKDTree(cloud.points)
    found = []
    for k in (0, 1):
        obj = read_cloud(tmp_path / f"learn17_{k}.pcd")
        _, idx = tree.query(obj.points)
        values, counts = np.unique(labels[idx], return_counts=True)
        found.append((int(values[np.argmax(counts)]), counts.max() / len(obj)))
    assert sorted(f[0] for f in found) == [20, 30]  # the two largest clusters are the two boxes
    assert min(f[1] for f in found) > 0.9


def test_a_sweep_writes_one_row_per_value(tmp_path, repo_root):
    """`--sweep KEY=V1,V2`: the default method under each value, on the chosen scenes; a value
    that changes nothing gives the same row."""
    from grasptool.reports.segment_real import main, parse_sweep

    assert parse_sweep("lccp.concavity_tolerance_deg=20, 30") == ("lccp.concavity_tolerance_deg", [20, 30])
    with pytest.raises(SystemExit):
        parse_sweep("lccp.concavity_tolerance_deg")
    out = tmp_path / "sweep.md"
    main(["--data", str(repo_root / "clouds" / "real" / "mosd_learn"), "--scenes", "0", "--corpus", "",
          "--sweep", "lccp.min_shared=3,3", "--out", str(out)])
    rows = [line for line in out.read_text().splitlines() if line.startswith("| 3 |")]
    assert len(rows) == 2 and rows[0].split("|")[2] == rows[1].split("|")[2]  # same isolated count
    assert "`lccp.min_shared` (lccp)" in out.read_text()
