"""`grasptool cshape` end to end: JSON per the schema, exit codes, MCAP log, batch, options."""

from __future__ import annotations

import json

import pytest

from grasptool.corpus.objects import make
from grasptool.io.clouds import write_cloud
from grasptool.io.grasps import read_grasps
from test_cshape_scenes import shot


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    d = tmp_path_factory.mktemp("cshape_in")
    cyl, _ = shot(make("golden_cylinder"))
    write_cloud(d / "cylinder.pcd", cyl)
    box, _ = shot(make("golden_box"), yaw=30.0)
    write_cloud(d / "box.ply", box)
    # a plate lying on the table: wider than the opening, too thin to reach under
    flat, _ = shot(make("golden_plate"), elevation=60.0)
    write_cloud(d / "flat.pcd", flat)
    write_cloud(d / "no_viewpoint.npy", cyl)  # NPY keeps no viewpoint: the origin is assumed
    return d


def test_one_input_writes_valid_grasps_and_a_log(cli, inputs, tmp_path):
    out, log = tmp_path / "g.json", tmp_path / "run.mcap"
    r = cli("cshape", inputs / "cylinder.pcd", "-o", out, "--log", log, "--mode", "best", "--top-k", "3")
    assert r.code == 0, r.stderr
    doc, grasps = read_grasps(out)  # validated against the JSON Schema
    assert doc["algorithm"] == "cshape" and doc["status"] == "ok" and doc["gripper"]["name"] == "lacquey_fetch"
    assert 1 <= len(grasps) <= 3 and doc["config"]["mode"] == "best" and doc["config"]["top_k"] == 3
    for g in grasps:
        assert g.width <= doc["gripper"]["max_opening"]
        for key in ("sigma", "variance", "delta", "normal_index", "collisions_visible", "collisions_unseen"):
            assert key in g.metrics
    assert [g.score for g in grasps] == sorted((g.score for g in grasps), reverse=True)
    for stage in ("table", "normals", "unseen", "collision_cloud", "search", "total"):
        assert stage in doc["timing_s"]
    assert doc["extra"]["c_shape"]["r1"] == pytest.approx(0.115 / 2)

    from mcap.reader import make_reader

    with open(log, "rb") as fh:
        topics = {ch.topic for ch in make_reader(fh).get_summary().channels.values()}
    for t in ("/cshape/input", "/cshape/normals", "/cshape/unseen", "/cshape/boundary", "/cshape/candidates",
              "/cshape/grasps/0", "/log"):
        assert t in topics


def test_rank_option_orders_by_the_learned_model(cli, inputs, tmp_path):
    out = tmp_path / "learned.json"
    r = cli("cshape", inputs / "box.ply", "-o", out, "--mode", "best", "--rank", "learned", "--top-k", "20")
    assert r.code == 0, r.stderr
    doc, grasps = read_grasps(out)
    assert doc["config"]["rank"] == "learned"
    scored = [g.metrics["learned_score"] for g in grasps if "learned_score" in g.metrics]
    assert len(scored) >= 2 and scored == sorted(scored, reverse=True)
    assert all(0.0 < s < 1.0 for s in scored)


def test_no_grasp_is_exit_3_with_the_json_written(cli, inputs, tmp_path):
    out = tmp_path / "flat.json"
    r = cli("cshape", inputs / "flat.pcd", "-o", out)
    assert r.code == 3, r.stderr
    doc, grasps = read_grasps(out)
    assert doc["status"] == "no_grasp" and grasps == [] and doc["reason"]


def test_batch_seed_and_same_output(cli, inputs, tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    args = [inputs / "cylinder.pcd", inputs / "box.ply", "--seed", "3", "--all-candidates", "--include-rejected"]
    r1 = cli("cshape", *args, "-o", a, "--jobs", "2")
    r2 = cli("cshape", *args, "-o", b)
    assert r1.code == 0 and r2.code == 0, r1.stderr + r2.stderr
    for name in ("cylinder.json", "box.json"):
        da, db = json.loads((a / name).read_text()), json.loads((b / name).read_text())
        assert da["config"]["seed"] == 3 and da["config"]["mode"] == "best"  # --all-candidates searches every normal
        # every passing candidate is a grasp (as in pca and boundary), not only the top_k
        assert len(da["grasps"]) == da["extra"]["passed"] > da["config"]["top_k"]
        rows = da["extra"]["tested_candidates"]["rows"]
        assert len(rows) == da["extra"]["candidates"] and sum(r[2] == "ok" for r in rows) >= len(da["grasps"])
        assert da["grasps"] == db["grasps"]  # same input, config and seed: same grasps


def test_all_candidates_needs_mode_best(cli, inputs, tmp_path):
    r = cli("cshape", inputs / "cylinder.pcd", "-o", tmp_path / "x.json", "--mode", "first", "--all-candidates")
    assert r.code == 2 and "--all-candidates" in r.stderr and not (tmp_path / "x.json").exists()


def test_bad_inputs(cli, inputs, tmp_path):
    r = cli("cshape", tmp_path / "missing.pcd", "-o", tmp_path / "x.json")
    assert r.code == 2 and "missing.pcd" in r.stderr and "Traceback" not in r.stderr
    bad = tmp_path / "bad.yaml"
    bad.write_text("delta_deg: -3\n")
    r = cli("cshape", inputs / "cylinder.pcd", "-o", tmp_path / "x.json", "--config", bad)
    assert r.code == 2 and "delta_deg" in r.stderr
    r = cli("cshape", inputs / "cylinder.pcd", "-o", tmp_path / "x.json", "--viewpoint", "1,2")
    assert r.code == 2
    r = cli("cshape", inputs / "cylinder.pcd", "-o", tmp_path / "x.txt")
    assert r.code == 2 and ".json" in r.stderr


def test_viewpoint_option_is_used(cli, inputs, tmp_path):
    out = tmp_path / "v.json"
    r = cli("cshape", inputs / "cylinder.pcd", "-o", out, "--viewpoint", "0.1,0.2,0.3")
    assert r.code in (0, 3), r.stderr
    assert json.loads(out.read_text())["input"]["viewpoint"] == [0.1, 0.2, 0.3]


def test_a_wrong_viewpoint_is_survived(cli, inputs, tmp_path):
    # the origin lies inside the cylinder's bounding box: no crash, a JSON either way
    r = cli("cshape", inputs / "no_viewpoint.npy", "-o", tmp_path / "n.json")
    assert r.code in (0, 3), r.stderr
    assert json.loads((tmp_path / "n.json").read_text())["status"] in ("ok", "no_grasp")
