"""`grasptool execute` and `grasptool evaluate` end to end (real CLI in a subprocess)."""

from __future__ import annotations

import json

import pytest
import trimesh

from grasptool.grasp_types import Grasp, GraspResult, load_gripper
from grasptool.io.grasps import write_grasps


@pytest.fixture(scope="module")
def box_case(tmp_path_factory):
    return make_box_case(tmp_path_factory.mktemp("exec"))


def make_box_case(d):
    """A 5 x 5 x 10 cm box standing at the origin, a grasp across it and one 7 cm beside it."""
    mesh = trimesh.creation.box([0.05, 0.05, 0.10])
    mesh.apply_translation([0, 0, 0.05])
    mesh.export(d / "box.obj")
    grasps = [Grasp.from_axes([0, 0, 0.07], [1, 0, 0], [0, 0, -1], 0.05, 1.0),
              Grasp.from_axes([0, 0.07, 0.07], [1, 0, 0], [0, 0, -1], 0.05, 0.5)]
    write_grasps(d / "grasps.json", GraspResult("manual", grasps, {"total": 0.0}), input_path=None, cloud=None,
                 gripper=load_gripper("robotiq_2f85"), config=None)
    return d


def test_execute_writes_every_trial(cli, box_case):
    out = box_case / "result.json"
    r = cli("execute", box_case / "grasps.json", "--object", box_case / "box.obj", "--hold", "1", "-o", out,
            "--log", box_case / "run.mcap")
    assert r.code == 0, r.stderr
    doc = json.loads(out.read_text())
    assert doc["schema"] == "grasptool.execution/1"
    assert [t["success"] for t in doc["trials"]] == [True, False]
    assert doc["trials"][1]["reason"] == "missed"
    for key in ("slip_distance", "time_held", "contact_count", "reason"):
        assert key in doc["trials"][0]
    assert doc["summary"]["n_success"] == 1 and doc["summary"]["trials_per_s"] > 0
    assert (box_case / "run.mcap").stat().st_size > 1000
    assert r.stdout == ""  # the engine's start-up chatter stays off stdout


def test_execute_top_and_no_success_exit_3(cli, box_case):
    grasps = [Grasp.from_axes([0, 0.07, 0.07], [1, 0, 0], [0, 0, -1], 0.05, 1.0)]
    write_grasps(box_case / "bad.json", GraspResult("manual", grasps, {"total": 0.0}), input_path=None,
                 cloud=None, gripper=load_gripper("robotiq_2f85"), config=None)
    r = cli("execute", box_case / "bad.json", "--object", box_case / "box.obj", "--hold", "0",
            "-o", box_case / "bad_result.json")
    assert r.code == 3
    assert json.loads((box_case / "bad_result.json").read_text())["summary"]["n_success"] == 0


def test_execute_bad_object_exits_2(cli, box_case):
    r = cli("execute", box_case / "grasps.json", "--object", box_case / "missing.obj", "-o", box_case / "x.json")
    assert r.code == 2
    assert "not found" in r.stderr and "Traceback" not in r.stderr
    assert not (box_case / "x.json").exists()


def test_execute_arm_mode_reaches_and_holds(cli, box_case):
    out = box_case / "arm.json"
    r = cli("execute", box_case / "grasps.json", "--object", box_case / "box.obj", "--mode", "arm", "--robot", "ur5",
            "--top", "1", "--hold", "1", "-o", out)
    assert r.code == 0, r.stderr
    doc = json.loads(out.read_text())
    assert doc["mode"] == "arm" and doc["robot"] == "ur5"
    assert doc["trials"][0]["success"], doc["trials"][0]


def _block_corpus(tmp_path):
    """A one-cloud corpus: a 5 x 6 x 9 cm block scanned on the table, with its sidecar."""
    from grasptool.perception.scan import SceneObject, Table, View, place_on_table, render_view, write_scan

    corpus = tmp_path / "corpus"
    corpus.mkdir()
    m = trimesh.creation.box([0.05, 0.06, 0.09])
    m.export(corpus / "block.obj")
    obj = SceneObject("block", m, place_on_table(m), corpus / "block.obj", 1.0)
    write_scan(corpus / "block.pcd", render_view([obj], View(camera="kinect_qvga"), table=Table(), seed=0))
    return corpus


def test_evaluate_quick_on_a_tiny_corpus(cli, tmp_path):
    corpus = _block_corpus(tmp_path)
    out = tmp_path / "eval"
    r = cli("evaluate", "--algorithm", "concavity,random", "--corpus", corpus, "-o", out, "--quick",
            "--gripper", "robotiq_2f85", "--hold", "0.5", "--poses", "1")
    assert r.code == 0, r.stderr
    doc = json.loads((out / "results.json").read_text())
    algs = {row["algorithm"] for row in doc["table"]}
    assert algs == {"concavity", "random"}
    rand = [row for row in doc["table"] if row["algorithm"] == "random" and row["object"] == "ALL"][0]
    assert rand["poses"] == 1
    for name in ("success.md", "success.csv", "success.png"):
        assert (out / name).stat().st_size > 0
    assert "random" in (out / "success.md").read_text()


def test_evaluate_cshape_variants_and_the_fits_row(cli, tmp_path):
    corpus = _block_corpus(tmp_path)
    out = tmp_path / "eval"
    r = cli("evaluate", "--algorithm", "cshape,cshape-best", "--corpus", corpus, "-o", out, "--quick",
            "--no-baseline", "--hold", "0.5", "--poses", "1")
    assert r.code == 0, r.stderr
    doc = json.loads((out / "results.json").read_text())
    assert {rec["algorithm"] for rec in doc["records"]} == {"cshape", "cshape-best"}
    assert all(rec["fits_gripper"] for rec in doc["records"])  # a 5 cm block fits the 115 mm hand
    best = [rec for rec in doc["records"] if rec["algorithm"] == "cshape-best"][0]
    assert best["status"] == "ok"
    assert "gravity_arm" in best["trials"][0]["grasp"]["metrics"]  # ranked by the weight's lever
    rows = {(row["algorithm"], row["object"]) for row in doc["table"]}
    assert ("cshape-best", "ALL that fit the gripper") in rows
    assert "ALL that fit the gripper" in (out / "success.md").read_text()
    r = cli("evaluate", "--algorithm", "cshape-worst", "--corpus", corpus, "-o", out)
    assert r.code == 2 and "cshape-best" in r.stderr  # the known names are listed
