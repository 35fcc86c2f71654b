"""geometry.neighbours (hypothesis): the KD-tree returns what scipy's cKDTree returns — the same
distances bit for bit, the same neighbour sets up to points tied at the k-th distance, the same
radius sets (boundary included) — on random clouds, clouds with repeated points and integer grids
(where many distances tie exactly)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from grasptool.geometry.neighbours import KDTree

seeds = st.integers(0, 2**32 - 1)


@st.composite
def clouds(draw, min_points=1):
    """(points, queries): uniform, clustered with repeats, or on an integer grid."""
    rng = np.random.default_rng(draw(seeds))
    n = draw(st.integers(min_points, 300))
    kind = draw(st.sampled_from(["uniform", "repeats", "grid"]))
    if kind == "uniform":
        pts = rng.normal(size=(n, 3)) * draw(st.sampled_from([1e-3, 0.1, 10.0]))
    elif kind == "repeats":  # duplicated points: zero distances and exact ties
        base = rng.random((max(1, n // 4), 3))
        pts = base[rng.integers(0, len(base), n)]
    else:
        pts = rng.integers(0, 6, size=(n, 3)).astype(float)
    m = draw(st.integers(1, 40))
    own = pts[rng.integers(0, n, m)]
    other = own + rng.normal(size=own.shape) * (0.5 if kind != "grid" else 0.0)
    queries = np.vstack([own, other]) if kind != "grid" else np.vstack([own, rng.integers(-1, 7, (m, 3)).astype(float)])
    return pts, queries


def _same_neighbours(d_ref, i_ref, d, i, n, k):
    """Equal distances; equal index sets below each row's k-th distance (a point at the k-th
    distance may be another one at exactly that distance: a tie)."""
    assert np.array_equal(d, d_ref)
    assert i.dtype == np.intp
    d, d_ref, i, i_ref = (a.reshape(-1, k) for a in (d, d_ref, i, i_ref))
    for row in range(len(d)):
        kth = d_ref[row, -1]
        below = d_ref[row] < kth
        assert set(i[row, below]) == set(i_ref[row, below])
        if np.isinf(kth):  # missing neighbours: index n, as cKDTree
            assert set(i[row, ~below]) <= {n}


@settings(max_examples=150, deadline=None)
@given(cloud=clouds(), k=st.integers(1, 40))
def test_knn_matches_ckdtree(cloud, k):
    pts, q = cloud
    d_ref, i_ref = cKDTree(pts).query(q, k=k)
    d, i = KDTree(pts).query(q, k=k)
    assert d.shape == d_ref.shape and i.shape == i_ref.shape
    _same_neighbours(d_ref, i_ref, d, i, len(pts), k)
    # a tied neighbour is still at the reported distance
    d2, i2 = d.reshape(-1, k), i.reshape(-1, k)
    found = i2 < len(pts)
    rows = np.nonzero(found)[0]
    exact = np.sqrt(((pts[i2[found]] - q[rows]) ** 2).sum(axis=1))
    assert np.allclose(exact, d2[found], rtol=1e-12, atol=0)


@settings(max_examples=100, deadline=None)
@given(cloud=clouds(), k=st.integers(1, 20), bound=st.floats(0.0, 3.0))
def test_knn_with_an_upper_bound_matches_ckdtree(cloud, k, bound):
    pts, q = cloud
    d_ref, i_ref = cKDTree(pts).query(q, k=k, distance_upper_bound=bound)
    d, i = KDTree(pts).query(q, k=k, distance_upper_bound=bound)
    _same_neighbours(d_ref, i_ref, d, i, len(pts), k)
    assert np.all(i[np.isinf(d)] == len(pts))  # "none" is index n, as in cKDTree


@settings(max_examples=150, deadline=None)
@given(cloud=clouds(), r=st.one_of(st.floats(0.0, 4.0), st.sampled_from([0.0, 1.0, 2.0, 3.0, np.sqrt(2.0)])))
def test_radius_query_matches_ckdtree(cloud, r):
    pts, q = cloud
    ref = [sorted(x) for x in cKDTree(pts).query_ball_point(q, r)]
    got = KDTree(pts).query_ball_point(q, r)
    assert got == ref
    assert KDTree(pts).query_ball_point(q[0], r) == sorted(cKDTree(pts).query_ball_point(q[0], r))


def test_radius_query_past_the_first_k_finds_every_point():
    # more points inside than the first k asked for: k is doubled until the ball is complete
    pts = np.random.default_rng(3).random((5000, 3)) * 0.1
    got = KDTree(pts).query_ball_point(np.array([[0.05, 0.05, 0.05]]), 0.2)
    assert got == [list(range(5000))]


def test_the_boundary_is_inclusive_as_in_ckdtree():
    grid = np.stack(np.meshgrid(*[np.arange(5.0)] * 3, indexing="ij"), -1).reshape(-1, 3)
    centre = np.array([2.0, 2.0, 2.0])
    assert len(KDTree(grid).query_ball_point(centre, 1.0)) == 7  # itself and 6 at exactly 1
    d, i = KDTree(grid).query(centre, k=30, distance_upper_bound=1.0)  # strict, as cKDTree
    assert np.isfinite(d).sum() == 1


def test_single_point_and_k1_shapes_are_ckdtree_s():
    pts = np.random.default_rng(0).random((50, 3))
    for x, k in ((pts[3], 1), (pts[3], 4), (pts[:5], 1), (pts[:5], 4)):
        ref, got = cKDTree(pts).query(x, k=k), KDTree(pts).query(x, k=k)
        assert np.shape(got[0]) == np.shape(ref[0]) and np.shape(got[1]) == np.shape(ref[1])
        assert np.array_equal(got[0], ref[0]) and np.array_equal(got[1], ref[1])


def test_fewer_points_than_k_and_an_empty_tree():
    pts = np.random.default_rng(1).random((3, 3))
    d, i = KDTree(pts).query(pts, k=5)
    d_ref, i_ref = cKDTree(pts).query(pts, k=5)
    assert np.array_equal(d, d_ref) and np.array_equal(i, i_ref)
    empty = KDTree(np.zeros((0, 3)))
    d, i = empty.query(pts, k=2)
    assert np.all(np.isinf(d)) and np.all(i == 0)
    assert empty.query_ball_point(pts, 1.0) == [[], [], []]


def test_bad_shapes_are_refused():
    with pytest.raises(ValueError):
        KDTree(np.zeros(3))
    with pytest.raises(ValueError):
        KDTree(np.zeros((4, 3))).query(np.zeros((2, 2)))
    with pytest.raises(ValueError):
        KDTree(np.zeros((4, 3))).query(np.zeros(3), k=0)
