"""`grasptool concavity` end to end: JSON (schema, stages, regions), MCAP log, no_grasp exit 3,
bad input; and multi-view fusion into a full cloud."""

from __future__ import annotations

import json

import numpy as np
import pytest

from grasptool.corpus.objects import make
from grasptool.grasping.concavity import load_config, plan
from grasptool.grasping.concavity.views import ViewsConfig, fuse_views
from grasptool.grasping.quality import MeshChecker
from grasptool.grasp_types import load_gripper
from grasptool.io.grasps import validation_errors

STAGES = {"mesh", "hull", "tetrahedralisation", "fast_marching", "analysis", "total"}


def test_cli_mesh_input_writes_grasps_and_log(cli, repo_root, tmp_path):
    out, log = tmp_path / "torus.json", tmp_path / "torus.mcap"
    r = cli("concavity", repo_root / "clouds/meshes/torus.obj", "-o", out, "--log", log, "--gripper", "franka_hand",
            "--sample-points", "5000")
    assert r.code == 0, r.stderr
    assert r.stdout == ""  # nothing leaks from the tetrahedraliser
    doc = json.loads(out.read_text())
    assert validation_errors(doc) == []
    assert doc["status"] == "ok" and doc["algorithm"] == "concavity"
    assert STAGES <= set(doc["timing_s"])
    regs = doc["extra"]["regions"]
    assert [g["id"] for g in regs] == [0]
    assert {"min", "max", "mean", "median"} <= set(regs[0]["concavity"])
    g = doc["grasps"][0]
    assert g["width"] <= 0.080 and {"beta_deg", "region", "sigma_deg"} <= set(g["metrics"])
    assert log.stat().st_size > 1000
    from mcap.reader import make_reader

    with open(log, "rb") as fh:
        topics = {c.topic for c in make_reader(fh).get_summary().channels.values()}
    assert {"/concavity/values", "/concavity/salient", "/concavity/regions", "/concavity/grasps/0"} <= topics


def test_cli_box_is_no_grasp_with_a_reason(cli, repo_root, tmp_path):
    out = tmp_path / "box.json"
    r = cli("concavity", repo_root / "clouds/meshes/golden_box.obj", "-o", out, "--sample-points", "5000")
    assert r.code == 3, r.stderr
    doc = json.loads(out.read_text())
    assert doc["status"] == "no_grasp" and "no salient concavity" in doc["reason"]


def test_cli_bad_inputs(cli, repo_root, tmp_path):
    r = cli("concavity", tmp_path / "missing.pcd", "-o", tmp_path / "x.json")
    assert r.code == 2 and "missing.pcd" in r.stderr and "Traceback" not in r.stderr
    bad = tmp_path / "bad.yaml"
    bad.write_text("regions:\n  min_concavty: 0.01\n")
    r = cli("concavity", repo_root / "clouds/meshes/torus.obj", "-o", tmp_path / "x.json", "--config", bad)
    assert r.code == 2 and "min_concavty" in r.stderr
    r = cli("concavity", repo_root / "clouds/meshes/torus.obj", "-o", tmp_path / "x.json",
            "--mesh", tmp_path / "nope.obj")
    assert r.code == 2 and "nope.obj" in r.stderr


def test_shipped_config_is_the_default():
    from grasptool.grasping.concavity import ConcavityConfig

    assert load_config() == ConcavityConfig()


def test_fused_views_make_a_full_cloud_of_the_torus():
    mesh = make("torus")
    views = ViewsConfig(azimuths_deg=(0, 90, 180, 270), elevations_deg=(-35, 35))
    cloud = fuse_views(mesh, views)
    assert len(cloud) > 2000 and cloud.normals is not None
    # normals point out of the object (towards the cameras): away from the tube's centre line
    rho = np.hypot(cloud.points[:, 0], cloud.points[:, 1])
    radial = np.column_stack([cloud.points[:, :2] * (1 - 0.06 / rho)[:, None], cloud.points[:, 2] - 0.015])
    assert np.mean(np.einsum("ij,ij->i", radial, cloud.normals) > 0) > 0.95
    # de-duplicated: no two points in one 2 mm voxel
    keys = np.floor(cloud.points / views.voxel).astype(np.int64)
    assert len(np.unique(keys, axis=0)) == len(cloud)
    gripper = load_gripper("franka_hand")
    result = plan(cloud, gripper, load_config())
    assert len(result.extra["regions"]) == 1 and result.grasps
    checker = MeshChecker(mesh)
    for g in result.grasps:
        assert checker.collision(g, gripper).free
        assert checker.antipodal(g).ok[0.6]


def test_same_input_same_output():
    mesh = make("torus")
    views = ViewsConfig(azimuths_deg=(0, 120, 240), elevations_deg=(40,))
    a = plan(fuse_views(mesh, views), load_gripper("franka_hand"), load_config())
    b = plan(fuse_views(mesh, views), load_gripper("franka_hand"), load_config())
    assert [g.to_json() for g in a.grasps] == [g.to_json() for g in b.grasps]
    assert np.array_equal(a.features["concavity"], b.features["concavity"])


@pytest.mark.parametrize("bad", [np.zeros((10, 3))])
def test_too_few_points_is_no_grasp(bad):
    from grasptool.cloud import Cloud

    r = plan(Cloud(points=bad), load_gripper("pr2"), load_config())
    assert r.status == "no_grasp" and "too few points" in r.reason


def test_fused_views_of_the_mug_find_its_inside_and_handle():
    mesh = make("mug")
    cloud = fuse_views(mesh)  # the default ring of configs/algorithms/concavity.yaml
    gripper = load_gripper("franka_hand")
    r = plan(cloud, gripper, load_config())
    axis_x = mesh.bounds[0][0] + 0.04
    cents = np.array([rg["centroid"] for rg in r.extra["regions"]])
    assert (np.hypot(cents[:, 0] - axis_x, cents[:, 1]) < 0.02).any(), cents
    assert (cents[:, 0] > axis_x + 0.035).any(), cents
    checker = MeshChecker(mesh)
    assert r.grasps
    for g in r.grasps:
        assert checker.collision(g, gripper).free
        assert checker.antipodal(g).ok[0.6]
