"""Grasps kept clear of the other objects of a scene (grasptool/grasping/clearance.py)."""

import json

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from grasptool.grasping.clearance import obstacle_hits, swept_boxes, with_more_candidates
from grasptool.grasp_types import Grasp, load_gripper
from grasptool.io.clouds import read_cloud

from conftest import ROOT

GRIPPER = load_gripper("lacquey_fetch")
# a top-down grasp at 10 cm height closing along x: fingers at x = ±(opening/2 + t/2)
TOP_DOWN = Grasp.from_axes([0.0, 0.0, 0.10], [1, 0, 0], [0, 0, -1], 0.05, 1.0)


def test_points_in_the_path_of_the_open_gripper_count():
    finger_x = GRIPPER.max_opening / 2 + GRIPPER.finger_thickness / 2
    top = 0.10 + GRIPPER.finger_depth + GRIPPER.palm_depth  # of the palm, at the grasp pose
    above_finger = [finger_x, 0.0, top + 0.05]  # where the palm passes on the way down
    far_above = [finger_x, 0.0, top + 0.15]
    between_fingers = [0.0, 0.0, 0.09]  # the object's place
    beside = [finger_x + 0.05, 0.0, 0.10]
    hits = [obstacle_hits([TOP_DOWN], GRIPPER, np.array([p]), approach_distance=0.10)[0]
            for p in (above_finger, far_above, between_fingers, beside)]
    assert hits == [1, 0, 0, 0]
    # no sweep: only what the gripper holds at the grasp pose
    assert obstacle_hits([TOP_DOWN], GRIPPER, np.array([above_finger]), approach_distance=0.0)[0] == 0


@settings(max_examples=40, deadline=None)
@given(st.floats(0.0, 0.2), st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1))
def test_a_point_the_gripper_passes_through_on_the_way_in_counts(back, u, v, w):
    """Any point inside the open gripper at some pose along the approach lies in the swept boxes."""
    box = TOP_DOWN.gripper_boxes(GRIPPER)[2]  # the palm
    local = np.array([u, v, w]) * box.half_extents * 0.999
    point = box.center + box.rotation @ local - TOP_DOWN.approach * back
    assert obstacle_hits([TOP_DOWN], GRIPPER, point[None], approach_distance=0.2)[0] == 1
    inside = [b.contains(point[None])[0] for b in swept_boxes(TOP_DOWN, GRIPPER, 0.2)]
    assert any(inside)


def test_more_candidates_and_a_full_search_when_there_are_neighbours():
    from grasptool import grasping

    cfg, wanted = with_more_candidates(grasping.load_config("cshape"), 4)
    assert wanted == 5 and cfg.top_k == 20 and cfg.mode == "best"
    cfg, wanted = with_more_candidates(grasping.load_config("boundary"), 4)
    assert cfg.max_grasps == 4 * wanted


def test_grasp_keeps_every_grasp_clear_of_the_neighbours(tmp_path, cli):
    """Two real boxes 5.5 cm apart (mOSD learn0), the default algorithm: every grasp written is
    clear of the other object."""
    src = ROOT / "clouds" / "real" / "mosd_learn" / "learn0.pcd"
    out = tmp_path / "learn0.json"
    r = cli("grasp", src, "-o", out)
    assert r.code == 0, r.stderr
    doc = json.loads(out.read_text())
    boxes = [o for o in doc["objects"] if o["n_points"] > 1000]
    assert len(boxes) == 2
    # every object was checked against the other's points (what touched them was dropped, or,
    # for cshape's grasps, never chosen)
    assert all(o["extra"]["neighbour_clearance"]["obstacle_points"] > 1000 for o in boxes)
    assert any(o["grasps"] for o in boxes)
    # recompute: no written grasp touches the other box's points (the cloud's own points, near
    # the other box's centroid, stand in for its cluster)
    cloud = read_cloud(src).points
    for o in boxes:
        other = next(b for b in boxes if b is not o)
        near_other = cloud[np.linalg.norm(cloud - other["centroid"], axis=1) < 0.5 * max(other["extents"])]
        near_other = near_other[np.linalg.norm(near_other - o["centroid"], axis=1)
                                > np.linalg.norm(near_other - other["centroid"], axis=1)]
        grasps = [Grasp.from_json(g) for g in o["grasps"]]
        assert not obstacle_hits(grasps, GRIPPER, near_other).any()


def test_cshape_searches_around_the_neighbours_it_is_given():
    """cshape takes the neighbours as obstacles: on learn0 its first passing candidates of the
    smaller box put the palm into the other box; told about that box, cshape passes them over and
    returns grasps clear of it, so none has to be dropped afterwards."""
    from grasptool import grasping
    from grasptool.grasping.scene_plan import plan_scene
    from grasptool.perception.segment import SegmentConfig
    from grasptool.scene import resolve_scene

    cloud = read_cloud(ROOT / "clouds" / "real" / "mosd_learn" / "learn0.pcd")
    found = plan_scene(cloud, resolve_scene(cloud, seed=0), GRIPPER, "cshape", grasping.load_config("cshape"),
                       SegmentConfig(select="all"))
    small = next(k for k, o in enumerate(found.objects) if 1000 < len(o) < 3000)
    clearance = found.records[small]["extra"]["neighbour_clearance"]
    assert found.planned[small].result.grasps and clearance["blocked"] == 0
    other = next(o for k, o in enumerate(found.objects) if len(o) >= 3000)
    assert not obstacle_hits(found.planned[small].result.grasps, GRIPPER, other.points).any()
    # without the obstacles the same search returns grasps that run into the other box
    blind = grasping.plan("cshape", found.objects[small], GRIPPER, found.scene,
                          grasping.load_config("cshape").model_copy(update={"mode": "best", "top_k": 20}))
    assert obstacle_hits(blind.result.grasps, GRIPPER, other.points).any()
