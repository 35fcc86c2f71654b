"""The real-scene report of `grasptool grasp` (grasptool/reports/grasp_real.py), on one real
mOSD learn scene: two boxes 5.5 cm apart."""

import json

import numpy as np

from grasptool.reports import grasp_real

from conftest import ROOT

DATA = ROOT / "clouds" / "real" / "mosd_learn"


def test_report_judges_each_best_grasp_on_the_real_points(tmp_path):
    out = tmp_path / "grasp_real.md"
    grasp_real.main(["--data", str(DATA), "--scenes", "0", "--algorithms", "cshape,random", "--out", str(out)])
    rows = json.loads(out.with_suffix(".json").read_text())["rows"]
    assert set(rows) == {"cshape", "random"}
    for alg, scenes in rows.items():
        (scene,) = scenes
        assert scene["scene"] == "learn0" and scene["category"] == "boxes"
        boxes = [o for o in scene["objects"] if o["points"] > 1000]
        assert len(boxes) == 2 and all(o["one_object"] for o in boxes)
        for o in scene["objects"]:
            if o["grasps"]:  # every grasp written stays above the table
                assert o["clears_table"] and o["table_clearance_mm"] >= 0
    assert any(o["grasps"] and o["encloses"] and o["clear_of_scene"] for o in rows["cshape"][0]["objects"])
    text = out.read_text()
    assert "| cshape | boxes | 1 |" in text and "| random | **all** | 1 |" in text


def test_scene_obstacles_leave_out_the_table_and_the_object():
    obj = np.array([[0.0, 0.0, 0.05], [0.0, 0.01, 0.05]])
    other = np.array([[0.2, 0.0, 0.05]])
    table = np.array([[0.1, 0.1, 0.002]])
    pts = np.vstack([obj, other, table])
    rest = grasp_real.scene_obstacles(pts, obj, pts[:, 2])
    np.testing.assert_array_equal(rest, other)
