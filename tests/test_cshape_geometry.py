"""C-shape geometry (Eq 6.1-6.4, 6.9): properties checked against independent formulations."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull
from scipy.spatial.transform import Rotation

from grasptool.grasping import cshape as C
from grasptool.grasping.cshape.config import CShapeConfig
from grasptool.grasping.cshape.geometry import CShape, centre_height, circle_points, fit_lines, inside_cshape, outline
from grasptool.grasp_types import load_gripper

FETCH = load_gripper("lacquey_fetch")
CS = CShape.from_gripper(FETCH)

coord = st.floats(-0.12, 0.12, allow_nan=False)
shapes = st.builds(lambda w, r1, t: CShape(w, r1, r1 + t), st.floats(0.005, 0.05), st.floats(0.01, 0.08),
                   st.floats(0.003, 0.03))


def test_from_gripper_derivation():
    assert CS.r1 == FETCH.max_opening / 2
    assert CS.r2 == FETCH.max_opening / 2 + FETCH.finger_thickness
    assert CS.w == FETCH.finger_width
    assert np.isclose(CS.tip_depth, np.sqrt(CS.r2**2 - CS.r1**2))


@settings(max_examples=300, deadline=None)
@given(c=shapes, x=coord, y=coord, z=coord, zc=st.floats(-0.05, 0.05))
def test_inside_iff_radial_and_axial_inequalities(c, x, y, z, zc):
    # C_c = C_out - C_in - C_red, written out as inequalities on (x, y, z - zc)
    rho = np.hypot(y, z - zc)
    in_cylinders = abs(x) <= c.w / 2 and c.r1 + 1e-9 < rho <= c.r2
    in_red = abs(y) <= c.r1 and -c.r2 <= z - zc <= 0
    assert bool(inside_cshape(np.float64(y), np.float64(z), np.float64(x), c, zc)) == (in_cylinders and not in_red)


@settings(max_examples=100, deadline=None)
@given(c=shapes, s=st.floats(0, 1), t=st.floats(0, 2 * np.pi), f=st.floats(0.001, 0.999))
def test_parametric_cylinder_points(c, s, t, f):
    # Eq 6.4 with the axis along x: points at radius r between r1 and r2 are in the C unless
    # they fall in the slot C_red
    r = c.r1 + f * (c.r2 - c.r1)
    x = -c.w / 2 + s * c.w
    y, z = r * np.sin(t), r * np.cos(t)
    expected = not (abs(y) <= c.r1 and -c.r2 <= z <= 0)
    assert bool(inside_cshape(y, z, x, c)) == expected
    # points of C_in are never in the C
    assert not bool(inside_cshape(0.9 * c.r1 * np.sin(t), 0.9 * c.r1 * np.cos(t), x, c))


@settings(max_examples=100, deadline=None)
@given(n=st.tuples(coord, coord, coord).filter(lambda v: np.linalg.norm(v) > 1e-3),
       p=st.tuples(coord, coord, coord), r=st.floats(0.001, 0.2))
def test_circle_eq_6_3_lies_in_the_plane(n, p, r):
    n = np.asarray(n) / np.linalg.norm(n)
    pts = circle_points(np.asarray(p), n, r, np.linspace(0, 2 * np.pi, 17))
    assert np.allclose(np.linalg.norm(pts - p, axis=1), r, atol=1e-9)
    assert np.allclose((pts - p) @ n, 0.0, atol=1e-9)


def _thesis_centre(y, z, c):
    """Step 5 as written: convex hull of the YOZ projection, then for each hull vertex with
    |y| <= r1 the lower intersection of its r1 circle with the Z axis; the maximum (Eq 6.9)."""
    pts = np.column_stack([y, z])
    strip = pts[np.abs(pts[:, 0]) <= c.r1]
    hull = strip[ConvexHull(strip).vertices]
    return float(np.max(hull[:, 1] - np.sqrt(c.r1**2 - hull[:, 0] ** 2)))


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(5, 60))
def test_centre_height_equals_the_convex_hull_construction(seed, n):
    rng = np.random.default_rng(seed)
    y = rng.uniform(-CS.r1, CS.r1, n)
    z = rng.uniform(-0.05, 0.05, n)
    got = centre_height(y[None], z[None], np.ones((1, n), bool), CS)[0]
    assert np.isclose(got, _thesis_centre(y, z, CS))


def test_fit_lines_recovers_slopes():
    x = np.linspace(-0.01, 0.01, 9)
    rows = np.stack([0.3 * x + 0.02, -0.1 * x - 0.02])
    k, b, dist, n, ok = fit_lines(np.stack([x, x]), rows, np.ones_like(rows, bool), 3)
    assert np.allclose(k, [0.3, -0.1]) and np.allclose(b, [0.02, -0.02])
    assert np.allclose(dist, 0) and ok.all() and list(n) == [9, 9]


def test_outline_bounds_the_c():
    rng = np.random.default_rng(1)
    y, z = rng.uniform(-0.1, 0.1, (2, 20000))
    inside = inside_cshape(y, z, np.zeros_like(y), CS)
    ol = outline(CS)
    assert inside.sum() > 100
    # every C point lies above the outline's lowest point along any direction
    for ang in np.linspace(0, 2 * np.pi, 13):
        d = np.array([np.cos(ang), np.sin(ang)])
        assert (np.column_stack([y, z])[inside] @ d).min() >= (ol @ d).min() - 1e-12


def _scene(points, viewpoint, cfg):
    cloud = C.Cloud(points=points, frame="camera", viewpoint=viewpoint)
    scene, normals, why = C.prepare(cloud, FETCH, cfg, {}, {})
    assert why is None
    return scene, normals


@settings(max_examples=12, deadline=None)
@given(rot=st.lists(st.floats(-np.pi, np.pi), min_size=3, max_size=3),
       shift=st.lists(st.floats(-1, 1), min_size=3, max_size=3))
def test_candidates_invariant_under_rigid_motion(rot, shift):
    """Centres, collisions, σ and widths of the C-shapes about one normal do not change when
    the cloud, viewpoint, normal and axis move rigidly together."""
    rng = np.random.default_rng(0)
    # a half cylinder (radius 3 cm) seen from +x, in the camera frame
    th = rng.uniform(-np.pi / 2, np.pi / 2, 1500)
    h = rng.uniform(-0.07, 0.07, 1500)
    pts = np.column_stack([0.03 * np.cos(th), 0.03 * np.sin(th), h]) + [0.0, 0.0, 0.6]
    vp = np.array([0.6, 0.0, 0.6])
    cfg = CShapeConfig(table={"mode": "none"}, unseen={"enabled": True})
    R = Rotation.from_euler("xyz", rot).as_matrix()
    t = np.asarray(shift)
    scene_a, (sel, nrm, axes) = _scene(pts, vp, cfg)
    scene_b, _ = _scene(pts @ R.T + t, R @ vp + t, cfg)
    i = int(np.argmax(nrm[:, 0]))
    p = scene_a.points[sel[i]]
    ra = C.evaluate_normal(scene_a, p, nrm[i], axes[i])
    rb = C.evaluate_normal(scene_b, R @ p + t, R @ nrm[i], R @ axes[i])
    assert list(ra["reason"]) == list(rb["reason"])
    assert np.allclose(ra["zc"], rb["zc"], atol=1e-9)
    for key in ("sigma", "width", "variance"):
        if key in ra:
            assert np.allclose(ra[key], rb[key], atol=1e-9, equal_nan=True)
    if "position" in ra:
        ok = np.isfinite(ra["position"][:, 0])
        assert np.allclose(ra["position"][ok] @ R.T + t, rb["position"][ok], atol=1e-9)


@settings(max_examples=6, deadline=None)
@given(rot=st.lists(st.floats(-np.pi, np.pi), min_size=3, max_size=3),
       shift=st.lists(st.floats(-1, 1), min_size=3, max_size=3), mode=st.sampled_from(["first", "best"]))
def test_plan_invariant_under_rigid_motion(rot, shift, mode):
    """The whole search (voxel grids, boundary image, normal order) moves with the cloud."""
    rng = np.random.default_rng(3)
    th = rng.uniform(-np.pi / 2, np.pi / 2, 1200)
    h = rng.uniform(-0.07, 0.07, 1200)
    pts = np.column_stack([0.03 * np.cos(th), 0.03 * np.sin(th), h]) + [0.0, 0.0, 0.6]
    vp = np.array([0.6, 0.05, 0.7])
    R = Rotation.from_euler("xyz", rot).as_matrix()
    t = np.asarray(shift)
    cfg = CShapeConfig(table={"mode": "none"}, mode=mode, max_normals=30)
    a = C.plan(C.Cloud(points=pts, viewpoint=vp, frame="camera"), FETCH, cfg)
    b = C.plan(C.Cloud(points=pts @ R.T + t, viewpoint=R @ vp + t, frame="camera"), FETCH, cfg)
    assert a.grasps and len(a.grasps) == len(b.grasps)
    for ga, gb in zip(a.grasps, b.grasps):
        assert np.allclose(R @ ga.position + t, gb.position, atol=1e-7)
        assert np.allclose(R @ ga.rotation, gb.rotation, atol=1e-7)
        assert np.isclose(ga.width, gb.width) and np.isclose(ga.score, gb.score)


@settings(max_examples=200, deadline=None)
@given(c=shapes, x=coord, y=coord, z=coord)
def test_approach_path_is_the_corridor_above_the_c(c, x, y, z):
    from grasptool.grasping.cshape.geometry import in_approach_path

    got = bool(in_approach_path(np.float64(y), np.float64(z), np.float64(x), c))
    want = abs(x) <= c.w / 2 and c.r1 < abs(y) <= c.r2 and z > np.sqrt(c.r2**2 - y * y)
    assert got == want
    # disjoint from the C itself: the corridor is what the C passed through
    assert not (got and bool(inside_cshape(np.float64(y), np.float64(z), np.float64(x), c)))
