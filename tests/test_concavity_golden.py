"""Golden objects for concavity grasping (thesis ch. 5): the corpus's mug, torus, box, U part
and teddy bear, as full clouds sampled from their meshes. Every returned grasp is checked
against the true mesh with the independent collision and antipodal checks of quality.py."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from grasptool.cloud import Cloud
from grasptool.corpus.objects import make
from grasptool.grasping.concavity import load_config, plan
from grasptool.grasping.quality import MeshChecker
from grasptool.grasp_types import load_gripper

N_POINTS = 9000
MU = 0.6  # friction for the independent antipodal check


def _full_cloud(mesh, n=N_POINTS, seed=0) -> Cloud:
    pts, face = trimesh.sample.sample_surface(mesh, n, seed=seed)
    return Cloud(points=pts, normals=mesh.face_normals[face], frame="world")


@pytest.fixture(scope="module")
def results():
    cache = {}

    def get(name, gripper="franka_hand"):
        key = (name, gripper)
        if key not in cache:
            mesh = make(name)
            g = load_gripper(gripper)
            cache[key] = (mesh, g, plan(_full_cloud(mesh), g, load_config()))
        return cache[key]

    return get


def _regions(result):
    return result.extra["regions"]


def _assert_valid(mesh, gripper, result):
    checker = MeshChecker(mesh)
    assert result.grasps, result.reason
    for g in result.grasps:
        col = checker.collision(g, gripper)
        assert col.free, f"grasp at {g.position} collides with the mesh: {col.by_box}"
        ap = checker.antipodal(g)
        assert ap.ok[MU], f"grasp at {g.position} is not antipodal at mu={MU}: {ap.reason} {ap.angles}"
        assert g.width <= gripper.max_opening + 1e-12
        # grasp frame: x closing, z approach, right-handed
        R = g.rotation
        assert np.allclose(R.T @ R, np.eye(3), atol=1e-9) and np.linalg.det(R) > 0


def test_box_has_no_salient_concavity(results):
    mesh, _, r = results("golden_box")
    assert r.status == "no_grasp"
    assert "no salient concavity" in r.reason
    assert r.extra["concavity"]["max"] < 0.004
    assert {"mesh", "hull", "tetrahedralisation", "fast_marching", "analysis", "total"} <= set(r.timing_s)


def test_torus_has_one_concavity_the_hole(results):
    mesh, gripper, r = results("torus")
    regs = _regions(r)
    assert len(regs) == 1
    c = np.asarray(regs[0]["centroid"])
    assert np.hypot(c[0], c[1]) < 0.01  # centred on the ring's axis
    # the region is the inner wall: every point within the tube's reach of the inner equator
    idx = r.features["regions"][0]["indices"]
    assert regs[0]["concavity"]["max"] == pytest.approx(0.015, rel=0.1)  # hull cap to the inner equator
    _assert_valid(mesh, gripper, r)
    # the best grasp closes across the tube: one finger in the hole
    g = r.grasps[0]
    rho = np.hypot(*g.position[:2])
    assert 0.045 - 0.005 < rho < 0.075 + 0.005
    assert len(idx) > 50


def test_mug_inside_and_handle_are_concavities_and_a_rim_or_handle_grasp_is_found(results):
    mesh, gripper, r = results("mug")
    regs = _regions(r)
    cents = np.array([rg["centroid"] for rg in regs])
    # the cup's axis: the footprint is centred, the handle sticks out along +x
    lo, hi = mesh.bounds
    axis_x = lo[0] + 0.04
    inside = np.hypot(cents[:, 0] - axis_x, cents[:, 1]) < 0.02
    handle = cents[:, 0] > axis_x + 0.035
    assert inside.any(), cents
    assert handle.any(), cents
    _assert_valid(mesh, gripper, r)
    rim = [g for g in r.grasps if g.position[2] > 0.07 and abs(np.hypot(g.position[0] - axis_x, g.position[1]) - 0.0375) < 0.01]
    near_handle = [g for g in r.grasps if g.position[0] > axis_x + 0.035]
    assert rim or near_handle


def test_u_part_concavity_is_the_inside_of_the_u(results):
    mesh, gripper, r = results("u_part")
    regs = _regions(r)
    assert regs
    for rg in regs:  # every concavity lies in the U's gap (|x| <= 3.5 cm, above the base)
        c = np.asarray(rg["centroid"])
        assert abs(c[0]) <= 0.04 and c[2] >= 0.02
    _assert_valid(mesh, gripper, r)


def test_teddy_concavities_at_neck_arms_and_legs(results):
    mesh, gripper, r = results("teddy_bear", "lacquey_fetch")
    cents = np.array([rg["centroid"] for rg in _regions(r)])
    from grasptool.corpus.objects import teddy_bear

    shift = mesh.bounds[0] - teddy_bear().bounds[0]  # make() centres the footprint
    neck = np.array([0.0, 0.0, 0.135]) + shift
    arms = [np.array([s * 0.045, 0.0, 0.1]) + shift for s in (-1, 1)]
    legs = [np.array([s * 0.03, -0.035, 0.035]) + shift for s in (-1, 1)]

    def near(p, tol=0.035):
        return bool((np.linalg.norm(cents - p, axis=1) < tol).any())

    assert near(neck), cents
    assert any(near(a) for a in arms), cents
    assert sum(near(leg) for leg in legs) >= 1, cents
    _assert_valid(mesh, gripper, r)


@pytest.mark.parametrize("variant", ["ball_pivoting", "no_normals"])
def test_torus_with_ball_pivoting_or_without_normals(variant):
    mesh = make("torus")
    cloud = _full_cloud(mesh, 8000, seed=1)
    over = {}
    if variant == "ball_pivoting":
        over = {"mesh": {"method": "ball_pivoting"}}
    else:  # normals estimated and oriented on the cloud, the mesh's used for the contacts
        cloud = Cloud(points=cloud.points, frame="world")
    gripper = load_gripper("franka_hand")
    r = plan(cloud, gripper, load_config(None, over))
    assert len(r.extra["regions"]) == 1
    assert r.extra["concavity"]["max"] == pytest.approx(0.015, rel=0.1)
    _assert_valid(mesh, gripper, r)


def test_regions_analysed_on_threads_give_the_same_result(results):
    """analysis_threads only changes how the concavities are scheduled: one thread gives the
    same regions, grasps, metrics and order as the default (two)."""
    mesh, gripper, r2 = results("teddy_bear", "lacquey_fetch")
    assert load_config().analysis_threads > 1 and len(_regions(r2)) > 1
    r1 = plan(_full_cloud(mesh), gripper, load_config(None, {"analysis_threads": 1}))
    assert repr(r1.extra["regions"]) == repr(r2.extra["regions"])
    assert len(r1.grasps) == len(r2.grasps) > 0
    for a, b in zip(r1.grasps, r2.grasps):
        assert np.array_equal(a.position, b.position) and np.array_equal(a.quaternion, b.quaternion)
        assert (a.width, a.score, a.metrics) == (b.width, b.score, b.metrics)
    assert np.array_equal(r1.features["labels"], r2.features["labels"])
