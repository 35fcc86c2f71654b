"""Boundary grasping (thesis chapter 4): golden shapes with known answers, the criteria on
hand-made finger pairs, the vectorised pairs against the plain double loop, determinism and
invariance under rigid motions of cloud + viewpoint."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from grasptool.cloud import Cloud
from grasptool.grasping.boundary import BoundaryConfig, build_contour, gravity_centre, limits_for, load_config, plan
from grasptool.grasping.boundary.contour import points_in_polygon, resample_ring, step_points
from grasptool.grasping.boundary.pairs import PairLimits, evaluate_pairs, evaluate_pairs_naive
from grasptool.grasp_types import load_gripper

from test_boundary_scenes import (camera_eye, cylinder_lying, cylinder_standing, l_plate, plate, scan,
                                  scan_from_above)

GRIPPERS = ["lacquey_fetch", "pr2"]


@pytest.fixture(scope="module")
def cfg() -> BoundaryConfig:
    return load_config()


@pytest.fixture(scope="module")
def l_scene():
    mesh, poly, rot = l_plate()
    return mesh, poly, rot, scan_from_above(mesh)


def _check_frame(g, viewpoint):
    r = g.rotation
    assert np.allclose(r.T @ r, np.eye(3), atol=1e-9) and np.linalg.det(r) > 0
    assert np.dot(g.approach, g.position - viewpoint) > 0  # approach = towards the object


# ---- golden shapes ------------------------------------------------------------------------

@pytest.mark.parametrize("gripper", GRIPPERS)
@pytest.mark.parametrize("yaw", [0.0, 35.0])
def test_plate_grasped_across_short_side_centred(gripper, yaw, cfg):
    mesh = plate((0.20, 0.08, 0.02), yaw)
    cloud = scan_from_above(mesh)
    res = plan(cloud, load_gripper(gripper), cfg)
    assert res.status == "ok", res.reason
    g = res.grasps[0]
    short = np.array([-np.sin(np.radians(yaw)), np.cos(np.radians(yaw)), 0.0])
    assert abs(np.dot(g.closing, short)) > 0.98  # closes across the 8 cm side
    assert g.approach[2] < -0.98  # from above, along the plate's normal
    centre = mesh.bounds.mean(axis=0)
    assert np.linalg.norm(g.position[:2] - centre[:2]) < cfg.step_radius  # centred
    assert 0.0 < g.position[2] < 0.02  # fingertips within the plate's thickness
    assert 0.074 < g.metrics["contact_width"] < 0.086  # the 8 cm side
    gr = load_gripper(gripper)
    assert g.metrics["contact_width"] + 0.006 <= g.width <= gr.max_opening
    for gr in res.grasps:
        assert gr.width <= load_gripper(gripper).max_opening
        _check_frame(gr, cloud.viewpoint)
    assert res.grasps == sorted(res.grasps, key=lambda q: -q.score)


@pytest.mark.parametrize("gripper", GRIPPERS)
def test_cylinder_lying_grasped_across_its_axis(gripper, cfg):
    mesh = cylinder_lying(0.03, 0.20, yaw_deg=-30.0)
    res = plan(scan_from_above(mesh), load_gripper(gripper), cfg)
    assert res.status == "ok", res.reason
    g = res.grasps[0]
    axis = np.array([np.cos(np.radians(-30)), np.sin(np.radians(-30)), 0.0])
    assert abs(np.dot(g.closing, axis)) < 0.1
    assert g.approach[2] < -0.9
    assert np.linalg.norm(g.position[:2] - mesh.bounds.mean(axis=0)[:2]) < cfg.step_radius
    assert 0.054 < g.metrics["contact_width"] < 0.066  # the diameter


@pytest.mark.parametrize("gripper", GRIPPERS)
def test_cylinder_standing_grasped_from_the_side(gripper, cfg):
    mesh = cylinder_standing(0.03, 0.16)
    target = mesh.bounds.mean(axis=0)
    eye = camera_eye(target, 0.6, 200.0, 25.0)
    res = plan(scan(mesh, eye, target), load_gripper(gripper), cfg)
    assert res.status == "ok", res.reason
    g = res.grasps[0]
    assert abs(g.closing[2]) < 0.1 and abs(g.approach[2]) < 0.15  # horizontal
    view = (target - eye)[:2] / np.linalg.norm((target - eye)[:2])
    assert np.dot(g.approach[:2], view) > 0.9  # towards the object, along the view
    assert abs(g.position[2] - 0.08) < cfg.step_radius  # mid-height
    assert 0.054 < g.metrics["contact_width"] < 0.066


@pytest.mark.parametrize("gripper", GRIPPERS)
def test_l_plate_gravity_picks_the_arm_nearest_the_centroid(gripper, cfg, l_scene):
    mesh, poly, rot, cloud = l_scene
    res = plan(cloud, load_gripper(gripper), cfg.model_copy(update={"all_candidates": True}))
    assert res.status == "ok", res.reason
    feasible = [g for g in res.grasps if g.metrics["feasible"]]
    best = feasible[0]
    # Across the long arm (closing along y), near the area centroid's x.
    cx, cy = poly.centroid.coords[0]
    assert abs(best.closing[1]) > 0.97
    assert 0.0 < best.position[1] < 0.06
    assert abs(best.position[0] - cx) < cfg.step_radius
    # Grasps across the short arm exist but their grasp lines pass farther from the centroid.
    short_arm = [g for g in feasible if g.position[1] > 0.07]
    assert short_arm, "expected feasible grasps on the short arm too"
    assert min(g.metrics["gravity_distance"] for g in short_arm) > best.metrics["gravity_distance"] + 0.005
    assert best.metrics["gravity_distance"] == min(g.metrics["gravity_distance"] for g in feasible)
    # The gravity centre is the area centroid of the L.
    assert np.linalg.norm(res.features["gravity_center"][:2] - [cx, cy]) < 0.004


def test_plate_wider_than_the_opening_has_no_grasp(cfg):
    res = plan(scan_from_above(plate((0.20, 0.12, 0.02))), load_gripper("pr2"), cfg)
    assert res.status == "no_grasp"
    assert "range" in res.reason
    assert res.extra["candidates"]["after"]["range"] == 0


def test_degenerate_clouds_give_a_reason_not_an_error(cfg):
    g = load_gripper("pr2")
    few = plan(Cloud(np.random.default_rng(0).random((5, 3))), g, cfg)
    assert few.status == "no_grasp" and "too few" in few.reason
    line = np.linspace(0, 1, 200)[:, None] * np.array([[1.0, 2.0, 0.5]])
    col = plan(Cloud(line), g, cfg)
    assert col.status == "no_grasp" and "colinear" in col.reason


# ---- stages -------------------------------------------------------------------------------

def test_step_points_are_r_apart_along_the_boundary():
    square = np.array([[0, 0], [0.1, 0], [0.1, 0.1], [0, 0.1]], float)
    ring = resample_ring(square, 0.002)
    pts, segs = step_points(ring, 0.013)
    gaps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    assert np.allclose(gaps, 0.013, atol=1e-12)  # Eq 4.1: each on the circle of radius r
    assert np.all(np.diff(segs) >= 0)  # in boundary order
    assert 0.4 / 0.013 - 2 <= len(pts) <= 0.4 / 0.013 + 1  # once around, no wrap-over
    # Each step point lies on its segment.
    a, b = ring[segs % len(ring)], ring[(segs + 1) % len(ring)]
    cross = (b - a)[:, 0] * (pts - a)[:, 1] - (b - a)[:, 1] * (pts - a)[:, 0]
    assert np.allclose(cross, 0, atol=1e-12)


def test_fingers_have_width_wf_and_point_inside(cfg, l_scene):
    *_, cloud = l_scene
    g = load_gripper("lacquey_fetch")
    c = build_contour(cloud.points, cloud.viewpoint, g, cfg)
    f = c.fingers
    assert len(f.mid) > 40
    assert np.allclose(np.linalg.norm(f.end - f.start, axis=1), g.finger_width, atol=1e-9)
    assert c.inward_sign == 1.0  # counter-clockwise hull: inside is on the left (Z x X)
    straight = f.variance < np.median(f.variance)  # corner fingers cut across the corner
    probe = (f.mid + 0.004 * f.inward)[straight]
    outside = (f.mid - 0.004 * f.inward)[straight]
    assert points_in_polygon(probe, c.hull).mean() > 0.9
    assert points_in_polygon(outside, c.hull).mean() < 0.1
    # Straight edges have small variance, corners large.
    assert np.median(f.variance) < cfg.max_variance / 2 < f.variance.max()


def _lim(**kw) -> PairLimits:
    base = dict(max_force_angle=0.35, max_torque=0.01, min_opening=0.0, max_opening=0.1, max_variance=1.0,
                hand_width=0.02, finger_thickness=0.01, open_width=0.11, contact_margin=0.003)
    return PairLimits(**{**base, **kw})


def _two_fingers(offset=0.0, gap=0.06, tilt=0.0):
    """Finger 0 on y = 0 pushing +y, finger 1 on y = gap pushing -y (shifted by `offset` in x,
    its force tilted by `tilt`)."""
    start = np.array([[-0.01, 0.0], [offset + 0.01, gap]])
    end = np.array([[0.01, 0.0], [offset - 0.01, gap]])
    inward = np.array([[0.0, 1.0], [np.sin(tilt), -np.cos(tilt)]])
    return start, end, (start + end) / 2, inward, np.zeros(2)


def test_pair_criteria_on_hand_made_fingers():
    s, e, m, n, v = _two_fingers()
    bnd = np.array([[0.5, 0.5]])
    t = evaluate_pairs(s, e, m, n, v, bnd, np.array([0.0, 0.03]), _lim())
    assert t.feasible.tolist() == [True]
    assert t.force_angle[0] == pytest.approx(0.0) and t.torque[0] == pytest.approx(0.0)
    assert t.width[0] == pytest.approx(0.06) and np.allclose(t.centre[0], [0, 0.03])
    assert np.allclose(t.closing[0], [0, 1]) and t.gravity_distance[0] == pytest.approx(0.0)
    # Torque = sideways offset of the lines of action.
    t = evaluate_pairs(*_two_fingers(offset=0.02), bnd, np.zeros(2), _lim())
    assert t.torque[0] == pytest.approx(0.02) and t.rejected_by() == ["torque"]
    # Force balance: a tilted second force.
    t = evaluate_pairs(*_two_fingers(tilt=0.5), bnd, np.zeros(2), _lim())
    assert t.force_angle[0] == pytest.approx(0.5) and t.rejected_by() == ["force"]
    # Grasp range.
    t = evaluate_pairs(*_two_fingers(gap=0.12), bnd, np.zeros(2), _lim())
    assert t.rejected_by() == ["range"]
    # Fingers pushing apart (the inside of a U) are not a grasp.
    s, e, m, n, v = _two_fingers()
    t = evaluate_pairs(s, e, m, -n, v, bnd, np.zeros(2), _lim())
    assert t.rejected_by() == ["facing"]
    # Gravity distance: centroid 0.05 beside the grasp line x = 0.
    t = evaluate_pairs(*_two_fingers(), bnd, np.array([0.05, 0.01]), _lim())
    assert t.gravity_distance[0] == pytest.approx(0.05)


def test_operability_eq_4_2():
    lim = _lim()
    fingers = _two_fingers()
    # A boundary point in the finger's sweep beyond the grasp side (y = -0.02): collision.
    t = evaluate_pairs(*fingers, np.array([[0.005, -0.02]]), np.zeros(2), lim)
    assert t.collisions[0] == 1 and t.rejected_by() == ["operability"]
    # Beside the finger (|x| > w_h / 2), beyond the open finger, or at the contact: no collision.
    for pt in ([0.02, -0.02], [0.0, -0.07], [0.0, -0.001], [0.0, 0.03]):
        t = evaluate_pairs(*fingers, np.array([pt]), np.zeros(2), lim)
        assert t.collisions[0] == 0 and t.feasible[0], pt


def test_vectorised_pairs_equal_the_double_loop(cfg, l_scene):
    *_, cloud = l_scene
    g = load_gripper("lacquey_fetch")
    c = build_contour(cloud.points, cloud.viewpoint, g, cfg)
    f = c.fingers
    k = slice(None, None, 2)  # every other finger keeps the double loop quick
    args = (f.start[k], f.end[k], f.mid[k], f.inward[k], f.variance[k], c.boundary,
            gravity_centre(c, cfg), limits_for(g, cfg))
    a, b = evaluate_pairs(*args), evaluate_pairs_naive(*args)
    assert a.feasible.any()
    for name in ("i", "j", "collisions", "facing"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    for name in ("force_angle", "torque", "width", "centre", "closing", "variance", "gravity_distance"):
        assert np.allclose(getattr(a, name), getattr(b, name), atol=1e-12), name
    for crit in a.passed:
        assert np.array_equal(a.passed[crit], b.passed[crit]), crit


# ---- determinism and invariance -----------------------------------------------------------

def _summary(res):
    return [(g.position.tolist(), g.quaternion.tolist(), g.width, g.score, sorted(g.metrics.items()))
            for g in res.grasps]


def test_deterministic(cfg, l_scene):
    *_, cloud = l_scene
    g = load_gripper("pr2")
    assert _summary(plan(cloud, g, cfg)) == _summary(plan(cloud, g, cfg))


def test_input_order_does_not_matter(cfg, l_scene):
    *_, cloud = l_scene
    g = load_gripper("pr2")
    perm = np.random.default_rng(1).permutation(len(cloud))
    a, b = plan(cloud, g, cfg).grasps[0], plan(cloud.select(perm), g, cfg).grasps[0]
    assert np.allclose(a.position, b.position, atol=1e-6) and a.metrics["fingers"] == b.metrics["fingers"]


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(q=st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(lambda v: np.linalg.norm(v) > 0.2),
       t=st.lists(st.floats(-2, 2), min_size=3, max_size=3))
def test_invariant_under_rigid_motion_of_cloud_and_viewpoint(q, t, cfg, l_scene):
    *_, cloud = l_scene
    g = load_gripper("lacquey_fetch")
    rot = Rotation.from_quat(np.asarray(q) / np.linalg.norm(q))
    t = np.asarray(t)
    moved = replace(cloud, points=rot.apply(cloud.points) + t, viewpoint=rot.apply(cloud.viewpoint) + t)
    a, b = plan(cloud, g, cfg).grasps[0], plan(moved, g, cfg).grasps[0]
    assert np.linalg.norm(rot.apply(a.position) + t - b.position) < 1e-5
    assert abs(np.dot(rot.apply(a.closing), b.closing)) > 1 - 1e-6
    assert np.dot(rot.apply(a.approach), b.approach) > 1 - 1e-6
    assert a.width == pytest.approx(b.width, abs=1e-6)


def test_minimal_obb_gives_the_same_plate_grasp(cfg):
    mesh = plate((0.20, 0.08, 0.02), 35.0)
    cloud = scan_from_above(mesh)
    g = load_gripper("pr2")
    a = plan(cloud, g, cfg).grasps[0]
    b = plan(cloud, g, cfg.model_copy(update={"obb": "minimal"})).grasps[0]
    assert abs(np.dot(a.closing, b.closing)) > 0.99 and np.dot(a.approach, b.approach) > 0.99
    assert np.linalg.norm(a.position - b.position) < cfg.step_radius
