"""geometry.planes (hypothesis): the plane's distances and orientation, its rigid motion, the
least-squares fit and the seeded RANSAC fit that segmentation and pca's camera move share."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from grasptool.geometry.planes import Plane, fit_plane_lstsq, fit_plane_ransac

coord = st.floats(-2.0, 2.0, allow_nan=False)
vec3 = st.tuples(coord, coord, coord).map(np.array)
unit = st.tuples(coord, coord, coord).filter(lambda v: np.linalg.norm(v) > 0.1).map(
    lambda v: np.array(v) / np.linalg.norm(v))
seeds = st.integers(0, 2**32 - 1)


def _in_plane_axes(normal: np.ndarray) -> np.ndarray:
    helper = np.eye(3)[int(np.argmin(np.abs(normal)))]
    u = np.cross(normal, helper)
    u /= np.linalg.norm(u)
    return np.stack([u, np.cross(normal, u)])


@given(point=vec3, normal=unit, t=st.floats(-1.0, 1.0))
def test_signed_distance_is_the_offset_along_the_normal(point, normal, t):
    plane = Plane.through(point, normal * 3.0)  # any length: normalised
    assert np.isclose(np.linalg.norm(plane.normal), 1.0)
    q = (point + t * plane.normal)[None]
    assert np.isclose(plane.signed_distance(q)[0], t, atol=1e-9)
    assert np.isclose(plane.distance(q)[0], abs(t), atol=1e-9)
    assert np.allclose(plane.distance(plane.project(q)), 0.0, atol=1e-9)


@given(point=vec3, normal=unit, probe=vec3)
def test_facing_puts_the_point_on_the_positive_side(point, normal, probe):
    plane = Plane.through(point, normal)
    faced = plane.facing(probe)
    assert faced.signed_distance(probe[None])[0] >= -1e-12
    # the same plane: only the sign of (n, d) may change
    assert np.allclose(np.abs(faced.coefficients()), np.abs(plane.coefficients()))


@given(abcd=st.tuples(coord, coord, coord, coord).filter(lambda p: np.linalg.norm(p[:3]) > 0.1),
       scale=st.floats(0.1, 10.0))
def test_coefficients_define_the_plane_up_to_scale(abcd, scale):
    a = Plane.from_coefficients(abcd)
    b = Plane.from_coefficients(np.asarray(abcd) * scale)
    assert np.allclose(a.coefficients(), b.coefficients())
    assert np.isclose(np.linalg.norm(a.normal), 1.0)


def test_zero_normal_coefficients_are_refused():
    with pytest.raises(ValueError, match="normal"):
        Plane.from_coefficients([0, 0, 0, 1])


@given(point=vec3, normal=unit, quat=st.tuples(coord, coord, coord, coord).filter(
    lambda q: np.linalg.norm(q) > 0.2), shift=vec3, probe=vec3)
def test_a_rigid_motion_keeps_every_distance(point, normal, quat, shift, probe):
    pose = np.eye(4)
    pose[:3, :3] = Rotation.from_quat(quat).as_matrix()
    pose[:3, 3] = shift
    plane = Plane.through(point, normal)
    moved = plane.transformed(pose)
    q = pose[:3, :3] @ probe + shift
    assert np.isclose(moved.signed_distance(q[None])[0], plane.signed_distance(probe[None])[0], atol=1e-9)


@settings(max_examples=30, deadline=None)
@given(point=vec3, normal=unit, seed=seeds)
def test_least_squares_fit_recovers_the_plane_and_faces_the_viewpoint(point, normal, seed):
    rng = np.random.default_rng(seed)
    uv = rng.uniform(-0.3, 0.3, (50, 2))
    pts = point + uv @ _in_plane_axes(normal)
    viewpoint = point + normal
    plane, centroid = fit_plane_lstsq(pts, towards=viewpoint)
    assert np.isclose(plane.normal @ normal, 1.0, atol=1e-6)
    assert np.allclose(plane.distance(pts), 0.0, atol=1e-9)
    assert np.allclose(centroid, pts.mean(axis=0))


@settings(max_examples=25, deadline=None)
@given(point=vec3, normal=unit, seed=seeds, outlier_fraction=st.floats(0.0, 0.4),
       score_all=st.booleans())
def test_ransac_finds_the_largest_plane_among_outliers(point, normal, seed, outlier_fraction, score_all):
    rng = np.random.default_rng(seed)
    n_plane = 600
    uv = rng.uniform(-0.5, 0.5, (n_plane, 2))
    on_plane = point + uv @ _in_plane_axes(normal) + rng.uniform(-0.001, 0.001, (n_plane, 1)) * normal
    n_out = int(outlier_fraction * n_plane)
    outliers = point + rng.uniform(-0.5, 0.5, (n_out, 3)) + 0.05 * normal  # a cloud above it
    pts = np.r_[on_plane, outliers]
    viewpoint = point + 2.0 * normal
    fit = fit_plane_ransac(pts, 0.004, 200, np.random.default_rng(seed), score_points=500,
                           towards=viewpoint, miss_probability=None if score_all else 1e-3)
    assert fit is not None
    assert np.isclose(fit.plane.normal @ normal, 1.0, atol=1e-3)  # the table's normal, towards the sensor
    inl = set(fit.inliers.tolist())
    assert inl >= set(range(n_plane))
    assert np.allclose(fit.centroid, pts[fit.inliers].mean(axis=0))
    assert fit.plane.distance(on_plane).max() <= 0.004  # the refit stays on the plane's points


@given(seed=seeds)
@settings(max_examples=10, deadline=None)
def test_ransac_is_deterministic_for_a_seed(seed):
    pts = np.random.default_rng(seed).normal(size=(300, 3)) * [1, 1, 0.01]
    a = fit_plane_ransac(pts, 0.02, 100, np.random.default_rng(seed))
    b = fit_plane_ransac(pts, 0.02, 100, np.random.default_rng(seed))
    assert np.array_equal(a.inliers, b.inliers)
    assert np.array_equal(a.plane.coefficients(), b.plane.coefficients())


def test_ransac_tilt_limit_refuses_a_plane_too_far_from_the_hint():
    rng = np.random.default_rng(0)
    wall = np.c_[np.zeros(400), rng.uniform(-1, 1, (400, 2))]  # the plane x = 0
    assert fit_plane_ransac(wall, 0.01, 100, rng, normal_hint=(0, 0, 1), max_tilt_deg=25) is None
    fit = fit_plane_ransac(wall, 0.01, 100, np.random.default_rng(0), normal_hint=(1, 0, 0), max_tilt_deg=25)
    assert abs(fit.plane.normal[0]) > 0.999


def test_too_few_points_give_no_plane():
    assert fit_plane_ransac(np.zeros((2, 3)), 0.01, 10, np.random.default_rng(0)) is None
    assert fit_plane_ransac(np.zeros((10, 3)), 0.01, 10, np.random.default_rng(0)) is None  # no valid triple
