"""grasptool.geometry's voxels, clusters and boxes: properties against naive references
(hypothesis) and the old callers' conventions (segmentation's cluster order, concavity's box)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.transform import Rotation

from grasptool.geometry.boxes import box_in_axes, pca_box, pca_frame
from grasptool.geometry.clusters import euclidean_clusters
from grasptool.geometry.voxels import voxel_first, voxel_keys

coords = st.floats(-0.5, 0.5, allow_nan=False, width=64)
clouds = arrays(np.float64, st.tuples(st.integers(1, 60), st.just(3)), elements=coords)


@settings(max_examples=60, deadline=None)
@given(clouds, st.floats(0.005, 0.3))
def test_voxel_keys_name_the_same_voxel_exactly_when_the_floors_agree(pts, voxel):
    keys = voxel_keys(pts, voxel)
    cells = np.floor(pts / voxel).astype(np.int64)
    same_key = keys[:, None] == keys[None, :]
    same_cell = (cells[:, None, :] == cells[None, :, :]).all(axis=-1)
    assert np.array_equal(same_key, same_cell)


@settings(max_examples=60, deadline=None)
@given(clouds, st.floats(0.005, 0.3))
def test_voxel_first_keeps_the_first_point_of_every_voxel(pts, voxel):
    first = voxel_first(pts, voxel)
    cells = [tuple(c) for c in np.floor(pts / voxel).astype(np.int64)]
    naive = [i for i, c in enumerate(cells) if c not in cells[:i]]
    assert first.tolist() == naive


def _naive_components(pts, tol, normals=None, min_dot=0.0):
    """Union-find over all pairs, then largest first, ties by smallest index."""
    n = len(pts)
    parent = list(range(n))

    def root(i):
        while parent[i] != i:
            i = parent[i]
        return i

    for i in range(n):
        for j in range(i + 1, n):
            if np.linalg.norm(pts[i] - pts[j]) <= tol and (normals is None or normals[i] @ normals[j] >= min_dot):
                parent[root(j)] = root(i)
    groups: dict[int, list[int]] = {}
    for i in range(n):
        groups.setdefault(root(i), []).append(i)
    return sorted(groups.values(), key=lambda g: (-len(g), g[0]))


@settings(max_examples=60, deadline=None)
@given(clouds, st.floats(0.01, 0.4), st.integers(1, 4))
def test_clusters_are_the_components_largest_first_ties_by_smallest_index(pts, tol, min_points):
    got = [c.tolist() for c in euclidean_clusters(pts, tol, min_points)]
    want = [g for g in _naive_components(pts, tol) if len(g) >= min_points]
    assert got == want


@settings(max_examples=40, deadline=None)
@given(clouds, st.floats(0.01, 0.4), st.integers(0, 2**31 - 1))
def test_normals_only_cut_links(pts, tol, seed):
    rng = np.random.default_rng(seed)
    nrm = rng.normal(size=pts.shape)
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    got = [c.tolist() for c in euclidean_clusters(pts, tol, normals=nrm, min_normal_dot=0.2)]
    assert got == _naive_components(pts, tol, nrm, 0.2)
    # every normal-aware cluster lies inside one plain cluster
    plain = np.zeros(len(pts), int)
    for k, c in enumerate(euclidean_clusters(pts, tol)):
        plain[c] = k
    assert all(len(set(plain[c])) == 1 for c in got)


@settings(max_examples=40, deadline=None)
@given(clouds, st.floats(0.05, 0.4), st.floats(0.001, 0.02))
def test_voxel_linked_clusters_never_split_a_voxel_and_cover_every_point(pts, tol, voxel):
    got = euclidean_clusters(pts, tol, voxel=voxel)
    assert sorted(np.concatenate(got).tolist()) == list(range(len(pts)))
    label = np.empty(len(pts), int)
    for k, c in enumerate(got):
        label[c] = k
    keys = voxel_keys(pts, voxel)
    for key in np.unique(keys):
        assert len(set(label[keys == key])) == 1


def test_max_points_drops_the_large_clusters():
    a = np.zeros((5, 3)) + np.arange(5)[:, None] * [0.001, 0, 0]
    b = a[:2] + [1.0, 0, 0]
    got = euclidean_clusters(np.vstack([a, b]), 0.01, 1, max_points=3)
    assert [c.tolist() for c in got] == [[5, 6]]


@settings(max_examples=50, deadline=None)
@given(st.integers(0, 2**31 - 1), st.floats(0.02, 0.3), st.floats(0.02, 0.3), st.floats(0.02, 0.3))
def test_pca_box_of_a_rotated_box_is_the_box(seed, a, b, c):
    rng = np.random.default_rng(seed)
    if min(abs(a - b), abs(b - c), abs(a - c)) < 0.01:  # equal extents: the PCA axes are not unique
        a, b, c = 0.3, 0.15, 0.05
    corners = np.array(np.meshgrid([-a / 2, a / 2], [-b / 2, b / 2], [-c / 2, c / 2])).reshape(3, -1).T
    R = Rotation.random(random_state=seed).as_matrix()
    t = rng.uniform(-1, 1, 3)
    pts = corners @ R.T + t
    box = pca_box(pts)
    assert np.allclose(box.extents, sorted([a, b, c], reverse=True), atol=1e-9)
    assert np.allclose(box.center, t, atol=1e-9)
    assert np.isclose(np.linalg.det(box.rotation), 1.0)
    assert np.allclose(box.rotation.T @ box.rotation, np.eye(3), atol=1e-9)
    # every point inside the box
    local = (pts - box.center) @ box.rotation
    assert np.all(np.abs(local) <= box.extents / 2 + 1e-9)


@settings(max_examples=50, deadline=None)
@given(arrays(np.float64, st.tuples(st.integers(4, 40), st.just(3)), elements=coords))
def test_box_in_axes_is_the_tightest_box_and_pca_box_sorts_it(pts):
    f = pca_frame(pts)
    box = box_in_axes(pts, f.centroid, f.axes)
    local = (pts - box.center) @ box.rotation
    assert np.allclose(np.abs(local).max(axis=0), box.extents / 2, atol=1e-9)  # touches every face
    sorted_box = pca_box(pts)
    assert np.allclose(sorted_box.center, box.center)
    assert np.allclose(np.sort(sorted_box.extents)[::-1], sorted_box.extents)
    assert np.allclose(np.sort(sorted_box.extents), np.sort(box.extents))
