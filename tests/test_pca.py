"""pca (thesis chapter 3): unit tests of the scan-line core and golden shapes with known answers."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh

from grasptool.cloud import Cloud
from grasptool.grasping.pca import (PcaConfig, load_config, merge_clouds, object_axes, plan,
                                    virtual_viewpoints)
from grasptool.grasping.pca import scan as pca_scan
from grasptool.grasping.pca.move import camera_move
from grasptool.grasp_types import load_gripper


def visible_points(mesh: trimesh.Trimesh, viewpoint, n: int = 30000, seed: int = 0) -> np.ndarray:
    """Surface samples facing the camera: the exact single view of a convex mesh."""
    pts, face = trimesh.sample.sample_surface(mesh, n, seed=seed)
    facing = np.einsum("ij,ij->i", mesh.face_normals[face], np.asarray(viewpoint) - pts) > 0
    return pts[facing]


def view(mesh, viewpoint, n=30000, seed=0) -> Cloud:
    vp = np.asarray(viewpoint, float)
    return Cloud(points=visible_points(mesh, vp, n, seed), viewpoint=vp, frame="world")


@pytest.fixture(scope="module")
def cfg() -> PcaConfig:
    return load_config()


@pytest.fixture(scope="module")
def pr2():
    return load_gripper("pr2")


# ---- unit: the vectorised scan-line pieces ---------------------------------------------------

def test_line_crossings_of_a_known_polygon():
    # A "T": wide top bar (x in [-2, 2], y in [1, 2]) over a narrow stem (x in [-0.5, 0.5]).
    t = np.array([[-0.5, 0], [0.5, 0], [0.5, 1], [2, 1], [2, 2], [-2, 2], [-2, 1], [-0.5, 1]], float)
    ys = np.array([-1.0, 0.5, 1.5, 3.0])
    left, right = pca_scan.line_crossings(t, ys)
    assert np.isnan(left[0]) and np.isnan(right[3])
    np.testing.assert_allclose([left[1], right[1]], [-0.5, 0.5])
    np.testing.assert_allclose([left[2], right[2]], [-2.0, 2.0])


def test_window_fit_recovers_slopes_eq_3_5():
    ys = np.arange(50) * 0.002
    xs = 0.3 * ys + 0.01
    valid = np.ones(50, bool)
    valid[10] = False  # a missing line inside a window must not bias the fit
    k, rms = pca_scan._side_fit(ys, np.where(valid, xs, np.nan), valid, 5)
    np.testing.assert_allclose(rms[~np.isnan(rms)], 0.0, atol=1e-7)  # cumulative-sum round-off
    np.testing.assert_allclose(k[~np.isnan(k)], 0.3, atol=1e-9)
    # same as a direct least-squares fit of one window
    sel = np.arange(15, 26)
    np.testing.assert_allclose(k[20], np.polyfit(ys[sel], xs[sel], 1)[0], atol=1e-9)


def test_outline_subset_keeps_every_rows_extremes_for_each_view():
    rng = np.random.default_rng(1)
    y = rng.uniform(-0.1, 0.1, 20000)
    X = np.c_[rng.uniform(-0.03, 0.03, 20000), rng.uniform(-0.05, 0.02, 20000)]  # two views
    pi, vi = pca_scan._outline_subsets(y, X, 0.001)
    assert len(pi) < 2 * 2000
    rows = np.floor(y / 0.001)
    for v in (0, 1):
        sub = pi[vi == v]
        for r in np.unique(rows)[::40]:
            in_row = rows == r
            assert X[sub[in_row[sub]], v].min() == X[in_row, v].min()
            assert X[sub[in_row[sub]], v].max() == X[in_row, v].max()


def test_batched_views_equal_one_view_at_a_time(cfg, pr2):
    from grasptool.grasping.pca import scan_params

    rng = np.random.default_rng(2)
    pts = rng.normal(size=(5000, 3)) * [0.02, 0.06, 0.015]
    p = scan_params(cfg, pr2)
    X = np.c_[pts[:, 0], pts[:, 0] * 0.8 + pts[:, 2] * 0.6]
    Z = np.c_[pts[:, 2], -pts[:, 0] * 0.6 + pts[:, 2] * 0.8]
    both = pca_scan.scan_views(pts[:, 1], X, Z, p)
    for v in (0, 1):
        one = pca_scan.scan_view(np.c_[X[:, v], pts[:, 1], Z[:, v]], p)
        for name in ("left", "right", "status", "angle", "dz", "z_tip", "width"):
            np.testing.assert_array_equal(getattr(one, name), getattr(both[v], name))


def test_object_frame_eq_3_3_is_right_handed_with_z_away_from_the_camera():
    c = np.zeros(3)
    axes = object_axes(np.array([0, 0, 1.0]), c, np.array([1.0, 0, 0.3]))
    np.testing.assert_allclose(axes.T @ axes, np.eye(3), atol=1e-12)
    assert np.linalg.det(axes) == pytest.approx(1.0)
    # X = OcPs x OcPp, Z points from the camera to the object
    np.testing.assert_allclose(axes[:, 0], np.cross([1.0, 0, 0.3], [0, 0, 1.0]) / np.linalg.norm(np.cross([1.0, 0, 0.3], [0, 0, 1.0])))
    assert axes[:, 2] @ (c - np.array([1.0, 0, 0.3])) > 0
    assert object_axes(np.array([0, 0, 1.0]), c, np.array([0, 0, 2.0])) is None


# ---- golden shapes ---------------------------------------------------------------------------

def _check_frame_and_width(res, gripper, axis, width, tol=0.005):
    assert res.status == "ok", res.reason
    g = res.grasps[0]
    assert abs(g.closing @ axis) < 0.05, "closing must be perpendicular to the object's axis"
    assert g.width == pytest.approx(width, abs=tol)
    assert g.width <= gripper.max_opening
    assert np.linalg.det(g.rotation) == pytest.approx(1.0)
    return g


def test_box_lying_grasped_across_the_short_side_centred(cfg, pr2):
    box = trimesh.creation.box([0.20, 0.05, 0.04])  # long along x, short along y
    res = plan(view(box, [0.0, 0.0, 0.6]), pr2, cfg)
    g = _check_frame_and_width(res, pr2, np.array([1.0, 0, 0]), 0.05)
    assert abs(g.closing[1]) > 0.99  # closes across the 5 cm side
    assert abs(g.position[0]) < 0.005 and abs(g.position[1]) < 0.005  # centred
    assert g.approach[2] < -0.99  # from the camera above, downwards
    for gr in res.grasps:
        assert gr.metrics["xoy_angle"] < 0.05 and gr.metrics["xoz_dz"] < cfg.zdif_max


def test_cylinder_standing(cfg, pr2):
    cyl = trimesh.creation.cylinder(radius=0.03, height=0.20, sections=96)  # axis z
    res = plan(view(cyl, [0.5, 0.1, 0.3]), pr2, cfg)
    _check_frame_and_width(res, pr2, np.array([0, 0, 1.0]), 0.06)
    assert res.grasps[0].metrics["xoy_angle"] < 0.02


def test_cylinder_lying(cfg, pr2):
    cyl = trimesh.creation.cylinder(radius=0.035, height=0.22, sections=96)
    cyl.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))  # axis x
    res = plan(view(cyl, [0.1, -0.3, 0.5]), pr2, cfg)
    g = _check_frame_and_width(res, pr2, np.array([1.0, 0, 0]), 0.07)
    # the fingertips reach below the seen top but the palm stays above the cylinder
    assert g.position[2] < 0.035


def test_cone_side_angle_matches_the_taper(cfg, pr2):
    # frustum: radius 0.04 at the bottom to 0.02 at the top over 0.2 m; sides 2·atan(0.1) apart
    cyl = trimesh.creation.cylinder(radius=1.0, height=0.2, sections=128)
    v = cyl.vertices.copy()
    r = 0.03 - 0.1 * v[:, 2]
    v[:, :2] *= r[:, None]
    frustum = trimesh.Trimesh(v, cyl.faces)
    res = plan(view(frustum, [0.6, 0.0, 0.0]), pr2, cfg)
    assert res.status == "ok"
    for g in res.grasps:
        assert g.metrics["xoy_angle"] == pytest.approx(2 * np.arctan(0.1), abs=0.02)


def test_too_wide_everywhere_gives_no_grasp_and_a_camera_move(cfg, pr2):
    box = trimesh.creation.box([0.15, 0.05, 0.25])
    cloud = view(box, [0.2, -0.5, 0.2])
    res = plan(cloud, pr2, cfg)
    assert res.status == "no_grasp" and "grasp range" in res.reason + str(res.extra["rejected"]).replace("_", " ")
    move = res.extra["camera_move"]
    # the main plane (the 0.15 m face) is wider than the grasp range: look along it, β = α
    assert move["case"] == "tangent"
    assert move["main_plane"]["width"] > move["grasp_range"]
    assert move["beta"] == pytest.approx(move["alpha"])
    n = np.array(move["main_plane"]["normal"])
    assert abs(n[1]) > 0.99
    new_dir = np.array(move["view_direction"])
    assert abs(new_dir @ n) < 1e-6  # the new viewing direction lies in the main plane
    # distance to the pivot is kept (a rotation, Eq 3.6)
    piv = np.array(move["pivot"])
    assert np.linalg.norm(np.array(move["to"]) - piv) == pytest.approx(np.linalg.norm(cloud.viewpoint - piv))
    assert move["rescanned"] is False


def test_camera_move_perpendicular_case_then_rescan_finds_the_grasp(cfg):
    franka = load_gripper("franka_hand")  # grasp range 0.08 - 2·0.003 = 0.074
    box = trimesh.creation.box([0.06, 0.05, 0.25])
    vp = np.array([0.35, -0.35, 0.0])  # 45°, the top is not seen
    cloud = view(box, vp)
    first = plan(cloud, franka, cfg)
    assert first.status == "no_grasp"  # diagonal silhouette ≈ 0.078 > 0.074
    move = first.extra["camera_move"]
    assert move["case"] == "perpendicular"  # main plane 0.06 < 0.074: look at it face-on
    assert move["beta"] == pytest.approx(np.pi / 2 - move["alpha"])
    assert move["beta"] == pytest.approx(np.pi / 4, abs=0.05)
    res = plan(cloud, franka, cfg, rescan=lambda v: view(box, v, seed=1))
    assert res.status == "ok"
    assert res.extra["camera_move"]["rescanned"] is True
    g = res.grasps[0]
    assert g.width == pytest.approx(0.06, abs=0.005)
    assert g.metrics["viewpoint"] == 1


def test_camera_move_is_the_rotation_of_eq_3_6():
    # Eq 3.6 written out, against the move's new viewpoint
    rng = np.random.default_rng(3)
    pts = np.c_[rng.uniform(-0.1, 0.1, 3000), np.zeros(3000), rng.uniform(-0.1, 0.1, 3000)]
    vp = np.array([0.3, -0.4, 0.1])
    mv = camera_move(pts, vp, np.zeros(3), np.array([0, 0, 1.0]), 0.08, 0.003, 100, 0)
    x, y, z = mv["axis"]
    c, s = np.cos(mv["beta"]), np.sin(mv["beta"])
    r = np.array([[x * x * (1 - c) + c, x * y * (1 - c) - z * s, x * z * (1 - c) + y * s],
                  [y * x * (1 - c) + z * s, y * y * (1 - c) + c, y * z * (1 - c) - x * s],
                  [x * z * (1 - c) - y * s, y * z * (1 - c) + x * s, z * z * (1 - c) + c]])
    np.testing.assert_allclose(mv["to"], r @ vp, atol=1e-12)


def test_too_few_points_and_empty_outline(cfg, pr2):
    res = plan(Cloud(points=np.zeros((5, 3)) + [0, 0, 1]), pr2, cfg)
    assert res.status == "no_grasp" and "points" in res.reason
    line = np.c_[np.linspace(0, 0.1, 100), np.zeros(100), np.ones(100)]
    res = plan(Cloud(points=line), pr2, cfg)
    assert res.status == "no_grasp"


# ---- two cameras (3.5) -----------------------------------------------------------------------

def test_virtual_viewpoints_span_the_two_cameras():
    c = np.zeros(3)
    y = np.array([0, 0, 1.0])
    hand, head = np.array([0.5, 0, 0.2]), np.array([0, 0.8, 0.6])
    views, span = virtual_viewpoints(c, y, hand, head, np.deg2rad(10), 100)
    assert span == pytest.approx(np.pi / 2)
    assert len(views) == 10
    np.testing.assert_allclose(views[0], hand, atol=1e-12)
    np.testing.assert_allclose(views[-1], head, atol=1e-12)
    ang = np.arctan2(views[:, 1], views[:, 0])
    np.testing.assert_allclose(np.diff(ang), np.deg2rad(10), atol=1e-9)


def test_two_camera_picks_the_smallest_dz_of_the_per_view_best(cfg, pr2):
    cyl = trimesh.creation.cylinder(radius=0.03, height=0.2, sections=96)
    hand, head = np.array([0.5, 0.0, 0.2]), np.array([0.0, 0.5, 0.5])
    big, vps = merge_clouds([view(cyl, hand, 15000, 1), view(cyl, head, 15000, 2)])
    res = plan(big, pr2, cfg, viewpoints=vps)
    assert res.status == "ok", res.reason
    assert res.extra["n_viewpoints"] == int(np.floor(90 / cfg.two_camera.step_deg)) + 1
    dz = [g.metrics["xoz_dz"] for g in res.grasps]
    assert dz == sorted(dz)
    per_view = [d for d in res.extra["dz_per_viewpoint"] if d is not None]
    assert dz[0] == pytest.approx(min(per_view))
    g = res.grasps[0]
    assert abs(g.closing[2]) < 0.05 and g.width == pytest.approx(0.06, abs=0.005)
    # each grasp's approach is the direction from its virtual viewpoint, perpendicular to the axis
    vp = res.features["viewpoints"][g.metrics["viewpoint"]]
    to_obj = res.features["centroid"] - vp
    to_obj[2] = 0
    assert g.approach @ (to_obj / np.linalg.norm(to_obj)) > 0.99


# ---- determinism -----------------------------------------------------------------------------

def test_same_input_same_output(cfg, pr2):
    box = trimesh.creation.box([0.15, 0.05, 0.25])
    cloud = view(box, [0.2, -0.5, 0.2])
    for c in (cloud, view(trimesh.creation.cylinder(radius=0.03, height=0.2), [0.5, 0.1, 0.3])):
        a, b = plan(c, pr2, cfg), plan(c, pr2, cfg)
        dump = lambda r: json.dumps([[g.to_json() for g in r.grasps], r.reason, r.extra], sort_keys=True)  # noqa: E731
        assert dump(a) == dump(b)


def test_a_rescan_that_sees_nothing_leaves_the_move_in_the_result(cfg, pr2):
    from grasptool.errors import InputError

    def blind(_viewpoint):
        raise InputError("the moved camera does not see the object")

    res = plan(view(trimesh.creation.box([0.15, 0.05, 0.25]), [0.2, -0.5, 0.2]), pr2, cfg, rescan=blind)
    assert res.status == "no_grasp"
    assert res.extra["camera_move"]["rescanned"] is False
    assert "does not see" in res.extra["camera_move"]["rescan_error"]
    assert "rescan" in res.timing_s
