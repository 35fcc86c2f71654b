"""segment on the bundled table scenes, scored against the scan sidecars' ground truth: the
thesis's pipeline (Euclidean clustering), and the default (LCCP), which may cut a non-convex
object into parts but must lose none of it."""

import numpy as np
import pytest

from grasptool.config import default_config_path, load_model
from grasptool.io.clouds import read_cloud
from grasptool.io.meshes import load_sidecar
from grasptool.perception.segment import Clustering, SegmentConfig, euclidean_clusters
from grasptool.perception.segment_methods import THESIS_METHOD
from grasptool.reports.segment_scores import score_scene, table_scenes

from conftest import ROOT

SCENES = table_scenes(ROOT / "clouds")
# Scenes where no table-plane segmentation can keep 95 %, each with the reason a test proves:
SPLIT_IN_THE_CLOUD = {"kinect_table", "wine_glass_table"}  # thin stand/stem unseen: two pieces
# most of it is within the inlier distance of the table (tray bottom, a 4 mm plate)
LIES_IN_THE_TABLE_PLANE = {"tray_table", "golden_plate_table"}
THESIS = SegmentConfig(method=THESIS_METHOD)


def test_there_are_table_scenes():
    assert len(SCENES) >= 10


def test_bundled_yaml_is_the_model_defaults():
    assert load_model(SegmentConfig, default_config_path("algorithms", "segment")) == SegmentConfig()


@pytest.mark.parametrize("path", SCENES, ids=lambda p: p.stem)
def test_segment_keeps_object_and_drops_table(path):
    s = score_scene(path, THESIS)
    assert s.table_fraction <= 0.02
    if path.stem in SPLIT_IN_THE_CLOUD | LIES_IN_THE_TABLE_PLANE:
        return
    assert s.object_kept >= 0.95, f"{path.stem}: kept {s.object_kept:.3f}"


@pytest.mark.parametrize("name", sorted(SPLIT_IN_THE_CLOUD))
def test_objects_split_in_the_cloud_are_kept_whole_with_select_all(name):
    path = ROOT / "clouds" / f"{name}.pcd"
    cloud, gt = read_cloud(path), load_sidecar(path)
    cfg = THESIS
    pieces = euclidean_clusters(cloud.points[gt.object_mask()], Clustering(tolerance=cfg.cluster.tolerance, min_points=30))
    assert len(pieces) >= 2  # the reason: the object's own points are not connected
    s = score_scene(path, cfg.model_copy(update={"select": "all"}))
    assert s.object_kept >= 0.95 and s.table_fraction <= 0.02


@pytest.mark.parametrize("name", sorted(LIES_IN_THE_TABLE_PLANE))
def test_flat_objects_keep_what_stands_above_the_inlier_distance(name):
    path = ROOT / "clouds" / f"{name}.pcd"
    cloud, gt = read_cloud(path), load_sidecar(path)
    cfg = THESIS
    a, b, c, d = gt.table_plane
    height = cloud.points @ np.array([a, b, c]) + d
    obj = gt.object_mask()
    near = obj & (height < 2 * cfg.table.distance_threshold)
    assert near.sum() > 0.5 * obj.sum()  # the reason: most of it lies in the table's inlier band
    from grasptool.perception.segment import label_scores, segment

    res = segment(cloud, cfg.model_copy(update={"select": "all"}))  # the rim may come apart
    pts = np.vstack([o.points for o in res.objects])
    high = obj & ~near
    if high.any():  # what stands above the band must survive
        s = label_scores(pts, cloud.points, high, radius=cfg.voxel_size * np.sqrt(3))
        assert s["object_kept"] >= 0.95


@pytest.mark.parametrize("path", SCENES, ids=lambda p: p.stem)
def test_default_method_may_cut_an_object_but_keeps_all_of_it(path):
    cfg = SegmentConfig()
    assert cfg.method == "lccp"
    s = score_scene(path, cfg.model_copy(update={"select": "all"}))
    assert s.table_fraction <= 0.02
    if path.stem in LIES_IN_THE_TABLE_PLANE:
        return
    assert s.object_kept >= 0.95, f"{path.stem}: kept {s.object_kept:.3f} over {s.clusters} clusters"
