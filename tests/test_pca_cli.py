"""`grasptool pca` end to end: JSON per input (schema-valid), exit codes, MCAP log, two cameras."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import trimesh

from grasptool.cloud import Cloud
from grasptool.io.clouds import write_cloud
from grasptool.io.grasps import read_grasps


def _write_view(path, mesh, vp, n=20000, seed=0):
    vp = np.asarray(vp, float)
    pts, face = trimesh.sample.sample_surface(mesh, n, seed=seed)
    keep = np.einsum("ij,ij->i", mesh.face_normals[face], vp - pts) > 0
    write_cloud(path, Cloud(points=pts[keep], viewpoint=vp, frame="world"))
    return path


@pytest.fixture(scope="module")
def clouds(tmp_path_factory):
    d = tmp_path_factory.mktemp("pca_cli")
    cyl = trimesh.creation.cylinder(radius=0.03, height=0.2, sections=64)
    wide = trimesh.creation.box([0.15, 0.05, 0.25])
    return {
        "cyl": _write_view(d / "cyl.pcd", cyl, [0.5, 0.1, 0.3]),
        "wide": _write_view(d / "wide.pcd", wide, [0.2, -0.5, 0.2]),
        "dir": d,
    }


def test_batch_writes_one_valid_json_per_input_and_exit_3_for_no_grasp(cli, clouds, tmp_path):
    out = tmp_path / "out"
    r = cli("pca", clouds["cyl"], clouds["wide"], "-o", out, "--gripper", "pr2", "--log", tmp_path / "logs")
    assert r.code == 3, r.stderr  # the wide box has no grasp from this view
    doc, grasps = read_grasps(out / "cyl.json")
    assert doc["status"] == "ok" and doc["algorithm"] == "pca" and grasps
    assert grasps[0].width <= 0.09 and set(grasps[0].metrics) >= {"xoy_angle", "xoz_dz", "zone", "viewpoint"}
    assert set(doc["timing_s"]) >= {"pca", "scan", "total"}
    assert doc["extra"]["features"]["concave_hull"]["type"] == "polygon"
    wide, _ = read_grasps(out / "wide.json")
    assert wide["status"] == "no_grasp" and wide["reason"]
    move = wide["extra"]["camera_move"]
    assert move["case"] in ("tangent", "perpendicular") and len(move["to"]) == 3 and len(move["axis"]) == 3
    from mcap.reader import make_reader

    with open(tmp_path / "logs" / "cyl.mcap", "rb") as fh:
        topics = {c.topic for c in make_reader(fh).get_summary().channels.values()}
    assert {"/pca/input", "/pca/grasp", "/pca/features", "/pca/scan_lines", "/tf"} <= topics


def test_two_camera_viewpoints_option_and_bad_values(cli, clouds, tmp_path):
    out = tmp_path / "two.json"
    r = cli("pca", clouds["cyl"], "-o", out, "--gripper", "pr2", "--two-camera", "0.5,0,0.2;0,0.5,0.5",
            "--all-candidates")
    assert r.code == 0, r.stderr
    doc = json.loads(out.read_text())
    assert doc["extra"]["mode"] == "two_camera" and doc["extra"]["n_viewpoints"] == 10
    dz = [g["metrics"]["xoz_dz"] for g in doc["grasps"]]
    assert dz == sorted(dz) and len(dz) > 10
    bad = cli("pca", clouds["cyl"], "-o", tmp_path / "x.json", "--two-camera", "1,2,3")
    assert bad.code == 2 and "--two-camera" in bad.stderr
    missing = cli("pca", tmp_path / "nope.pcd", "-o", tmp_path / "y.json")
    assert missing.code == 2 and "nope.pcd" in missing.stderr and "Traceback" not in missing.stderr
    badcfg = tmp_path / "bad.yaml"
    badcfg.write_text("scan_stepp: 0.002\n")
    r = cli("pca", clouds["cyl"], "-o", tmp_path / "z.json", "--config", badcfg)
    assert r.code == 2 and "scan_stepp" in r.stderr


CORPUS = Path(__file__).resolve().parent.parent / "clouds"


def test_camera_move_is_rescanned_from_the_sidecar_and_runs_are_byte_identical(cli, tmp_path):
    src = CORPUS / "shampoo_bottle_notable.pcd"  # no grasp from the corpus view with the Lacquey Fetch
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    r = cli("pca", src, "-o", a)
    assert r.code == 0, r.stderr
    doc = json.loads(a.read_text())
    move = doc["extra"]["camera_move"]
    assert move["rescanned"] is True and move["result"] == "ok"
    assert doc["grasps"][0]["metrics"]["viewpoint"] == 1
    assert "rescan" in doc["timing_s"]
    assert cli("pca", src, "-o", b).code == 0
    strip = lambda d: {k: v for k, v in json.loads(d.read_text()).items() if k != "timing_s"}  # noqa: E731
    assert strip(a) == strip(b)
    r = cli("pca", src, "-o", tmp_path / "c.json", "--no-rescan")
    assert r.code == 3
    assert json.loads((tmp_path / "c.json").read_text())["extra"]["camera_move"]["rescanned"] is False


def test_two_camera_from_the_sidecar_and_segment_first(cli, tmp_path):
    from grasptool.io.meshes import load_sidecar

    src = CORPUS / "spray_bottle_twocam.pcd"
    r = cli("pca", src, "-o", tmp_path / "two.json", "--two-camera", "sidecar")
    assert r.code == 0, r.stderr
    doc = json.loads((tmp_path / "two.json").read_text())
    cams = {c["name"]: c["position"] for c in load_sidecar(src).cameras}
    np.testing.assert_allclose(doc["extra"]["camera_viewpoints"], [cams["hand"], cams["head"]])
    r = cli("pca", CORPUS / "water_bottle_table.pcd", "-o", tmp_path / "seg.json", "--segment", "--no-rescan")
    assert r.code == 0, r.stderr
    seg = json.loads((tmp_path / "seg.json").read_text())
    assert seg["input"]["n_points"] < 3000  # the table's points are gone
    assert abs(seg["extra"]["table_plane"][2]) > 0.99


def test_output_named_like_the_other_grasp_commands_and_an_old_name_is_told(cli, clouds, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "cyl.grasps.json").write_text("{}")  # what an earlier version wrote
    r = cli("pca", clouds["cyl"], clouds["wide"], "-o", out, "--gripper", "pr2")
    assert r.code == 3, r.stderr
    assert (out / "cyl.json").exists() and (out / "wide.json").exists()
    assert "cyl.grasps.json: pca now writes <stem>.json" in r.stderr
    assert (out / "cyl.grasps.json").read_text() == "{}"
