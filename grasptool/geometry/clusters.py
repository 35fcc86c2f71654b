"""Euclidean clusters of a point cloud (PCL's Euclidean cluster extraction): the connected
components of the graph linking points closer than a tolerance.

One definition for segmentation's object clusters (perception/segment.py, thesis 3.2.2) and the
concavities of chapter 5 (grasping/concavity/regions.py), which add two options: neighbours whose
normals disagree are not linked (the two faces of a thin wall stay apart), and the graph may be
built on one point per voxel (far fewer pairs; every point takes its voxel's label).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from grasptool.geometry.voxels import voxel_keys

# a fixed direction splitting the unit sphere in two halves (no axis-aligned normal lies on its border)
_SPLIT = np.array([0.577, 0.578, 0.577])


def euclidean_clusters(points: np.ndarray, tolerance: float, min_points: int = 1, max_points: int | None = None,
                       normals: np.ndarray | None = None, min_normal_dot: float = 0.0,
                       voxel: float = 0.0) -> list[np.ndarray]:
    """Point indices of each connected component of the `tolerance`-neighbour graph.

    Parameters
    ----------
    points : (N, 3) array, m.
    tolerance : float
        Largest gap between linked points (m).
    min_points, max_points : int
        Components with fewer (more) points are dropped; `max_points` None = no limit.
    normals : (N, 3) array, optional
        With normals, neighbours whose normals' dot product is below `min_normal_dot` are not
        linked.
    voxel : float
        > 0: link one representative per voxel of this size (m) and give every point its voxel's
        label. With normals, the points of a voxel are first split by the hemisphere of their
        normal (the two faces of a wall thinner than the voxel may share it).

    Returns
    -------
    list of int arrays
        Ascending indices per component; the largest component first, components of equal size
        in the order of their representatives (without `voxel`: of their smallest index).

    Examples
    --------
    >>> pts = np.array([[0.0, 0, 0], [0.01, 0, 0], [1.0, 0, 0]])
    >>> [c.tolist() for c in euclidean_clusters(pts, 0.02)]
    [[0, 1], [2]]
    """
    n = len(points)
    if n == 0:
        return []
    rep = np.arange(n)
    inv = np.arange(n)
    if voxel > 0:
        keys = voxel_keys(points, voxel) * 2
        if normals is not None:
            keys += (normals @ _SPLIT > 0)
        _, rep, inv = np.unique(keys, return_index=True, return_inverse=True)
        inv = inv.reshape(-1)
    m = len(rep)
    pairs = cKDTree(points[rep]).query_pairs(tolerance, output_type="ndarray")
    if normals is not None and len(pairs):
        nr = normals[rep]
        pairs = pairs[np.einsum("ij,ij->i", nr[pairs[:, 0]], nr[pairs[:, 1]]) >= min_normal_dot]
    graph = sp.coo_matrix((np.ones(len(pairs), bool), (pairs[:, 0], pairs[:, 1])), shape=(m, m))
    # components are numbered in the order of their first representative
    _, labels = connected_components(graph, directed=False)
    labels = labels[inv]
    sizes = np.bincount(labels)
    keep = sizes >= min_points
    if max_points is not None:
        keep &= sizes <= max_points
    order = [k for k in np.argsort(-sizes, kind="stable") if keep[k]]
    # one stable sort gives every component's indices, ascending, without a scan per component
    by_label = np.argsort(labels, kind="stable")
    bounds = np.r_[0, np.cumsum(sizes)]
    return [by_label[bounds[k]:bounds[k + 1]] for k in order]
