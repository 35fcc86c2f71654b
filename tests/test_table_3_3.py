"""Table 3.3 from the bundled two-camera clouds: the thesis's five objects in its column order,
a final grasp with small force-balance numbers where the object fits the gripper, and the
oatmeal box explained by the gripper's range (no grasp, then a grasp when opened wider)."""

import json
import re
from pathlib import Path

import pytest

from grasptool.reports import table_3_3

ROOT = Path(__file__).resolve().parent.parent
CORPUS = ROOT / "clouds"


@pytest.fixture(scope="module")
def produced(tmp_path_factory):
    out = tmp_path_factory.mktemp("table_3_3")
    assert table_3_3.main(["--corpus", str(CORPUS), "--out", str(out), "--no-pictures"]) == 0
    doc = json.loads((out / "table_3_3.json").read_text())
    return out, doc["rows"], (out / "table_3_3.md").read_text()


def test_rows_are_the_thesis_objects_in_its_order(produced):
    _, rows, md = produced
    plain = [r for r in rows if not r["what_if"]]
    assert [r["corpus"] for r in plain] == ["spray_bottle", "table_tennis_racket", "vase", "shampoo_bottle",
                                            "oatmeal_box"]
    assert [r["thesis_column"] for r in plain] == [1, 2, 3, 4, 5]
    assert [r["thesis_xoy_rad"] for r in plain] == [0.3576, 0.0618, 0.0034, 0.0003, 8.5e-6]
    # one Markdown row per result, ours beside the thesis's
    body = [ln for ln in md.splitlines() if re.match(r"\| (Spray|Table tennis|Vase|Shampoo|Oatmeal)", ln)]
    assert len(body) == 2 * len(rows)  # the final-grasp table and the per-viewpoint table
    assert "| Spray bottle (spray_bottle) | 1 | " in md and "| 0.3576 |" in md


def test_objects_that_fit_have_a_balanced_checked_grasp(produced):
    _, rows, _ = produced
    for r in rows[:4]:
        assert r["status"] == "ok", r
        assert r["xoy_rad"] < 0.05 and r["xoz_mm"] < 5.0  # Zdif_max of configs/algorithms/pca.yaml
        assert r["width_mm"] <= 115.0  # within the Lacquey Fetch's opening
        assert r["collision_free"]
        # the final grasp is the viewpoint of smallest ΔZ among the viewpoints' best XOY grasps (Eq 3.10)
        dz = [d for d in r["dz_mm_per_viewpoint"] if d is not None]
        assert r["xoz_mm"] == pytest.approx(min(dz))
        assert r["dz_mm_per_viewpoint"][r["viewpoint"]] == pytest.approx(r["xoz_mm"])


def test_oatmeal_box_is_out_of_the_grippers_range(produced):
    _, rows, md = produced
    box = [r for r in rows if r["corpus"] == "oatmeal_box"]
    plain, wide = box
    assert plain["status"] == "no_grasp" and plain["viewpoints_with_grasp"] == 0
    assert min(plain["extent_mm"]) > plain["grasp_range_mm"]  # 132 mm against 109 mm
    assert wide["what_if"] and wide["status"] == "ok" and wide["width_mm"] > plain["grasp_range_mm"]
    assert "wider than the grasp range" in md and "what-if" in md


def test_picture_of_a_final_grasp(tmp_path):
    from grasptool.grasping.pca import load_config
    from grasptool.grasp_types import load_gripper

    gripper = load_gripper("lacquey_fetch")
    cloud, res, _ = table_3_3.plan_object(CORPUS / "shampoo_bottle_twocam.pcd", gripper, load_config())
    path = tmp_path / "pics" / "shampoo_bottle.png"
    table_3_3.picture(path, cloud, res, gripper, "shampoo bottle")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 10_000

