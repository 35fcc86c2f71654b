"""Golden C-shape grasps on shapes with known answers, rendered by the virtual depth camera
(grasptool.perception.scan), each result checked against the true mesh."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh

from grasptool.corpus.objects import make
from grasptool.grasping.cshape import plan
from grasptool.grasping.cshape.config import CShapeConfig
from grasptool.grasping.quality import MeshChecker
from grasptool.grasp_types import load_gripper
from test_cshape_scenes import shot

FETCH = load_gripper("lacquey_fetch")
TABLE = {"mode": "plane", "plane": (0.0, 0.0, 1.0, 0.0)}


def run(mesh, mode="best", gripper=FETCH, table=True, **view):
    cloud, posed = shot(mesh, table=table, **view)
    cfg = CShapeConfig(mode=mode, top_k=10, table=TABLE if table else {"mode": "none"})
    return plan(cloud, gripper, cfg), posed, cloud


def assert_valid(result, posed, gripper=FETCH, table=True):
    """Every grasp: no wider than the gripper, collision-free against the true mesh and table."""
    checker = MeshChecker(posed, [0, 0, 1, 0] if table else None)
    for g in result.grasps:
        assert gripper.min_opening <= g.width <= gripper.max_opening
        col = checker.collision(g, gripper)
        assert col.free, (g.metrics, col)
    return checker


@pytest.fixture(scope="module")
def cylinder():
    return run(make("golden_cylinder"))


def test_cylinder(cylinder):
    result, posed, _ = cylinder
    assert result.grasps, result.reason
    assert_valid(result, posed)
    g = result.grasps[0]
    axis = np.array([0.0, 0.0, 1.0])
    centre = posed.bounds.mean(axis=0)
    assert abs(g.closing @ axis) < np.sin(np.radians(15))  # closing ⟂ axis (δ = 15°)
    assert abs(g.width - 0.06) <= 0.005
    # the best grasp from the side (approach ⟂ axis) closes through the axis
    side = [x for x in result.grasps if abs(x.approach @ axis) < np.sin(np.radians(15))]
    assert side
    assert np.hypot(*(side[0].position - centre)[:2]) <= 0.005 and abs(side[0].width - 0.06) <= 0.005
    assert set(result.timing_s) >= {"table", "normals", "unseen", "collision_cloud", "search", "total"}
    m = g.metrics
    assert m["collisions_visible"] == 0 and m["collisions_unseen"] == 0 and 0 <= m["sigma"] <= 0.35
    assert m["variance"] <= 0.004 and 0 <= m["delta"] < np.pi


def test_cylinder_first_mode_is_valid_too():
    result, posed, _ = run(make("golden_cylinder"), mode="first")
    assert len(result.grasps) >= 1 and result.extra["normals_tested"] >= 1
    assert_valid(result, posed)
    # the thesis's search stops at the first normal that yields a grasp
    assert len({g.metrics["normal_index"] for g in result.grasps}) == 1


def test_box():
    result, posed, _ = run(make("golden_box"), yaw=30.0)
    assert result.grasps, result.reason
    assert_valid(result, posed)
    g = result.grasps[0]
    yaw = np.radians(30.0)
    faces = {0.06: np.array([np.cos(yaw), np.sin(yaw), 0]), 0.08: np.array([-np.sin(yaw), np.cos(yaw), 0]),
             0.12: np.array([0, 0, 1.0])}
    side, normal = max(faces.items(), key=lambda kv: abs(kv[1] @ g.closing))
    assert abs(normal @ g.closing) > np.cos(np.radians(10))  # along a face normal
    assert side < FETCH.max_opening and abs(g.width - side) <= 0.006


def test_sphere_on_the_table_and_raised():
    for table, lift in ((True, 0.0), (False, 0.05)):
        result, posed, _ = run(make("golden_sphere"), table=table, lift=lift)
        assert result.grasps, result.reason
        assert_valid(result, posed, table=table)
        g = result.grasps[0]
        centre = posed.bounds.mean(axis=0)
        assert np.linalg.norm(g.position - centre) <= 0.008
        assert abs(g.width - 0.07) <= 0.006
        if table:  # nothing may reach under the sphere's equator into the table
            assert result.extra["rejected"]["table"] > 0


def standing_plate(thickness=0.02):
    m = trimesh.creation.box((thickness, 0.10, 0.15))
    return m


def test_plate_edge_grasp_when_the_gripper_can_close_on_it():
    result, posed, _ = run(standing_plate(), elevation=60.0, azimuth=180.0)
    assert_valid(result, posed)
    edge = [g for g in result.grasps if abs(g.closing[0]) > 0.9]  # closing across the thickness
    assert edge, [g.closing for g in result.grasps]
    assert any(g.approach[2] < -0.9 and g.metrics["contact_width"] < 0.03 for g in edge)  # from above


def test_plate_no_grasp_across_the_thickness_it_cannot_close_on():
    gripper = FETCH.model_copy(update={"min_opening": 0.03})  # cannot close below 3 cm
    result, posed, _ = run(standing_plate(), elevation=60.0, azimuth=180.0, gripper=gripper)
    assert_valid(result, posed, gripper)
    assert result.extra["rejected"]["too_narrow"] > 0
    for g in result.grasps:
        assert g.metrics["contact_width"] >= 0.03
        assert abs(g.closing[0]) < 0.9 or g.width >= 0.03


def test_lying_plate_has_no_grasp_through_the_table():
    result, posed, _ = run(make("golden_plate"), elevation=60.0)
    assert_valid(result, posed)
    assert not result.grasps and result.reason
    assert result.extra["rejected"]["table"] > 0


def test_deterministic():
    mesh = make("golden_box")
    cloud, _ = shot(mesh, yaw=30.0)
    for mode in ("first", "best"):
        cfg = CShapeConfig(mode=mode, seed=7, table=TABLE)
        a, b = plan(cloud, FETCH, cfg), plan(cloud, FETCH, cfg)
        assert json.dumps([g.to_json() for g in a.grasps]) == json.dumps([g.to_json() for g in b.grasps])
    # the seed picks the random normal order of the thesis's search
    orders = {plan(cloud, FETCH, CShapeConfig(mode="first", seed=s, table=TABLE)).grasps[0].metrics["normal_index"]
              for s in range(4)}
    assert len(orders) > 1


def test_gravity_sigma_rank_takes_the_best_balanced_of_the_central_grasps():
    """rank gravity-sigma: the gravity_shortlist most central candidates come first, by σ; the
    rest follow in gravity-arm order, as rank gravity has them."""
    cloud, posed = shot(make("golden_box"), table=True)
    common = dict(mode="best", top_k=1000, table=TABLE)
    by_arm = plan(cloud, FETCH, CShapeConfig(rank="gravity", **common)).grasps
    n = 5
    ranked = plan(cloud, FETCH, CShapeConfig(rank="gravity-sigma", gravity_shortlist=n, **common)).grasps
    assert len(ranked) == len(by_arm) > n
    key = lambda g: (g.metrics["normal_index"], g.metrics["delta_deg"])  # noqa: E731 - one candidate
    assert sorted(map(key, ranked[:n])) == sorted(map(key, by_arm[:n]))
    sig = [g.metrics["sigma"] for g in ranked[:n]]
    assert sig == sorted(sig)
    assert sig[0] < by_arm[0].metrics["sigma"]  # on this box the most central grasp is not the best balanced
    assert list(map(key, ranked[n:])) == list(map(key, by_arm[n:]))
    # a shortlist of one is rank gravity
    one = plan(cloud, FETCH, CShapeConfig(rank="gravity-sigma", gravity_shortlist=1, **common)).grasps
    assert list(map(key, one)) == list(map(key, by_arm))
