"""`grasptool boundary` end to end: JSON per the schema, exit codes, MCAP log, batch."""

from __future__ import annotations

import json

import numpy as np
import pytest

from grasptool.io.clouds import write_cloud
from grasptool.io.grasps import read_grasps

from test_boundary_scenes import l_plate, plate, scan_from_above


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    d = tmp_path_factory.mktemp("boundary_in")
    mesh, *_ = l_plate()
    write_cloud(d / "l_plate.pcd", scan_from_above(mesh))
    write_cloud(d / "plate.ply", scan_from_above(plate()))
    write_cloud(d / "wide.npy", scan_from_above(plate((0.20, 0.12, 0.02))))
    return d


def test_one_input_writes_valid_grasps_and_a_log(cli, inputs, tmp_path):
    out, log = tmp_path / "g.json", tmp_path / "run.mcap"
    r = cli("boundary", inputs / "l_plate.pcd", "-o", out, "--gripper", "pr2", "--log", log)
    assert r.code == 0, r.stderr
    doc, grasps = read_grasps(out)  # validates against the JSON Schema
    assert doc["algorithm"] == "boundary" and doc["status"] == "ok" and doc["gripper"]["name"] == "pr2"
    assert 1 <= len(grasps) <= doc["config"]["max_grasps"]
    for g in grasps:
        assert g.width <= doc["gripper"]["max_opening"]
        for key in ("force_angle", "torque", "contact_width", "variance", "operable", "gravity_distance"):
            assert key in g.metrics
    for stage in ("obb", "hull", "step_points", "finger_candidates", "pairs", "total"):
        assert stage in doc["timing_s"]
    assert doc["extra"]["candidates"]["after"]["operability"] >= len(grasps)

    from mcap.reader import make_reader

    with open(log, "rb") as fh:
        topics = {ch.topic for ch in make_reader(fh).get_summary().channels.values()}
    for t in ("/boundary/input", "/boundary/obb", "/boundary/hull", "/boundary/step_points",
              "/boundary/finger_candidates", "/boundary/gravity_center", "/boundary/grasps/0"):
        assert t in topics


def test_no_grasp_is_exit_3_with_the_json_written(cli, inputs, tmp_path):
    out = tmp_path / "wide.json"
    r = cli("boundary", inputs / "wide.npy", "-o", out, "--gripper", "pr2")
    assert r.code == 3
    doc, grasps = read_grasps(out)
    assert doc["status"] == "no_grasp" and grasps == [] and "range" in doc["reason"]


def test_all_candidates_and_batch(cli, inputs, tmp_path):
    out = tmp_path / "many"
    r = cli("boundary", inputs / "l_plate.pcd", inputs / "plate.ply", "-o", out, "--all-candidates",
            "--include-rejected", "--jobs", "2")
    assert r.code == 0, r.stderr
    doc, grasps = read_grasps(out / "plate.json")
    assert len(grasps) > doc["config"]["max_grasps"]  # no cap, no de-duplication
    assert all(g.metrics["feasible"] for g in grasps)
    dist = [g.metrics["gravity_distance"] for g in grasps]
    assert dist == sorted(dist)  # ranked by the gravity criterion
    rejected = doc["extra"]["rejected_candidates"]
    assert rejected and all(not g["metrics"]["feasible"] and g["score"] == 0 for g in rejected)
    assert {g["metrics"]["rejected_by"] for g in rejected} <= {"force", "torque", "variance", "operability"}
    assert (out / "l_plate.json").exists()


def _in_process(*args) -> int:
    """The same entry point without a new interpreter, for the cheaper checks: its exit code."""
    from grasptool.cli import main

    with pytest.raises(SystemExit) as done:
        main([str(a) for a in args])
    return done.value.code


def test_nan_only_and_no_grasp_exit_codes_in_process(inputs, tmp_path):
    bad = tmp_path / "nan.npy"
    np.save(bad, np.full((50, 3), np.nan))
    assert _in_process("boundary", bad, "-o", tmp_path / "nan.json") == 2
    assert not (tmp_path / "nan.json").exists()
    assert _in_process("boundary", inputs / "wide.npy", "-o", tmp_path / "w.json", "--gripper", "pr2") == 3


def test_deterministic_json(inputs, tmp_path):
    docs = []
    for k in range(2):
        out = tmp_path / f"d{k}.json"
        assert _in_process("boundary", inputs / "plate.ply", "-o", out) == 0
        d = json.loads(out.read_text())
        d.pop("timing_s")
        docs.append(d)
    assert docs[0] == docs[1]


@pytest.mark.parametrize("args, needle", [
    (["--gripper", "nosuch"], "unknown gripper"),
    (["--viewpoint", "1,2"], "--viewpoint"),
])
def test_bad_options_exit_2(cli, inputs, tmp_path, args, needle):
    r = cli("boundary", inputs / "plate.ply", "-o", tmp_path / "x.json", *args)
    assert r.code == 2 and needle in r.stderr and "Traceback" not in r.stderr


def test_bad_config_and_missing_input_exit_2(cli, inputs, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("step_radius: -1\n")
    r = cli("boundary", inputs / "plate.ply", "-o", tmp_path / "x.json", "--config", bad)
    assert r.code == 2 and "step_radius" in r.stderr
    r = cli("boundary", tmp_path / "missing.pcd", "-o", tmp_path / "y.json")
    assert r.code == 2 and "missing.pcd" in r.stderr
    assert not (tmp_path / "y.json").exists()


def test_viewpoint_option_sets_the_approach(inputs, tmp_path):
    out = tmp_path / "v.json"
    # A sensor below the table: the approach must now point up, towards the object from it.
    assert _in_process("boundary", inputs / "plate.ply", "-o", out, "--viewpoint", "0,0,-0.6") == 0
    _, grasps = read_grasps(out)
    assert grasps[0].approach[2] > 0.95
    assert np.all([g.width <= 0.115 for g in grasps])
