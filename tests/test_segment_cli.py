"""`grasptool segment` end to end: outputs, summary, MCAP log, batch, options, errors."""

import json

import numpy as np

from grasptool.io.clouds import read_cloud

from conftest import ROOT

SCENE = ROOT / "clouds" / "spray_bottle_table.pcd"


def test_segment_writes_object_summary_and_log(cli, tmp_path):
    out, log = tmp_path / "obj.pcd", tmp_path / "seg.mcap"
    r = cli("segment", SCENE, "-o", out, "--log", log)
    assert r.code == 0, r.stderr
    obj = read_cloud(out)
    summary = json.loads((tmp_path / "obj.segment.json").read_text())
    assert summary["counts"]["selected_points"] == len(obj) > 300
    # the default (LCCP) cuts the spray bottle at its neck: the body is the largest cluster
    assert summary["table"]["inliers"] > 1000 and summary["counts"]["clusters"] == 2
    assert summary["config"]["method"] == "lccp"
    assert np.allclose(obj.viewpoint, read_cloud(SCENE).viewpoint)  # viewpoint carried through
    assert set(summary["timing_s"]) >= {"distance_filter", "voxel_downsample", "table_removal", "clustering", "total"}
    from mcap.reader import make_reader

    with open(log, "rb") as fh:
        topics = {c.topic for c in make_reader(fh).get_summary().channels.values()}
    assert {"/segment/input", "/segment/table", "/segment/object/0", "/segment/table_plane"} <= topics


def test_segment_is_deterministic_byte_for_byte(cli, tmp_path):
    for name in ("a", "b"):
        assert cli("segment", SCENE, "-o", tmp_path / f"{name}.pcd").code == 0
    assert (tmp_path / "a.pcd").read_bytes() == (tmp_path / "b.pcd").read_bytes()


def test_segment_options_override_config(cli, tmp_path):
    r = cli("segment", SCENE, "-o", tmp_path / "o.ply", "--voxel-size", "0.01", "--no-table",
            "--select", "all", "--seed", "3")
    assert r.code == 0, r.stderr
    summary = json.loads((tmp_path / "o.segment.json").read_text())
    assert summary["config"]["voxel_size"] == 0.01 and summary["config"]["table"]["enabled"] is False
    # with the table kept, the object and table form one cluster
    assert summary["table"] is None and (tmp_path / "o_0.ply").exists()


def test_segment_batch_directory_with_a_bad_file(cli, tmp_path):
    src = tmp_path / "in"
    src.mkdir()
    for name in ("mug_table", "vase_table"):
        (src / f"{name}.pcd").write_bytes((ROOT / "clouds" / f"{name}.pcd").read_bytes())
    (src / "broken.pcd").write_text("not a cloud\n")
    r = cli("segment", src, "-o", tmp_path / "out", "--jobs", "2")
    assert r.code == 2
    errors = [ln for ln in r.stderr.splitlines() if ln.startswith("grasptool: error: ")]
    assert len(errors) == 1 and "broken.pcd" in errors[0]
    assert r.stderr.strip().splitlines()[-1].startswith("grasptool: segment: 2 ok, 0 no grasp, 1 bad input")
    assert (tmp_path / "out" / "mug_table.pcd").exists() and (tmp_path / "out" / "vase_table.pcd").exists()


def test_segment_nothing_in_reach_is_exit_3(cli, tmp_path):
    r = cli("segment", SCENE, "-o", tmp_path / "o.pcd", "--max-distance", "0.05")
    assert r.code == 3 and "distance filter" in r.stderr and "Traceback" not in r.stderr
    assert str(SCENE) in r.stderr  # the line names the input
    summary = json.loads((tmp_path / "o.segment.json").read_text())
    assert summary["status"] == "no_result" and "distance filter" in summary["reason"]
    assert not (tmp_path / "o.pcd").exists()


def test_segment_bad_option_value_is_exit_2(cli, tmp_path):
    r = cli("segment", SCENE, "-o", tmp_path / "o.pcd", "--voxel-size", "-1")
    assert r.code == 2 and "voxel_size" in r.stderr
    r = cli("segment", SCENE, "-o", tmp_path / "o.txt")
    assert r.code == 2 and "output format" in r.stderr
