"""Supervoxels: an over-segmentation of a cloud into small, compact patches of similar normal
(in the spirit of Papon et al. 2013, VCCS), the units that LCCP joins into objects.

Seeds are one point per cell of a coarse voxel grid; each point joins the nearby seed that is
closest in a distance mixing space (in seed resolutions) and normal deviation; seeds then move to
their points' mean, a few times (k-means restricted to nearby seeds, vectorised). A patch that
ended up in pieces is split into its connected pieces, so no patch ever spans a gap.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from grasptool.geometry.voxels import voxel_downsample

# seeds considered per point: enough to reach every seed whose cell touches the point's cell
NEAREST_SEEDS = 8


def supervoxels(points: np.ndarray, normals: np.ndarray, seed_resolution: float,
                normal_weight: float = 1.0, iterations: int = 3,
                pairs: np.ndarray | None = None, link_radius: float | None = None) -> np.ndarray:
    """Patch label (0..P-1) of every point.

    Parameters
    ----------
    points, normals : (N, 3) arrays; normals unit length, oriented consistently (to the sensor).
    seed_resolution : spacing of the seed grid (m), about the patch diameter.
    normal_weight : weight of the normal term (1 - n·n_seed) against the squared spatial
        distance in seed resolutions.
    iterations : assignment / update rounds.
    pairs : (E, 2) point pairs that are neighbours on the surface (as from
        `cKDTree.query_pairs(link_radius)`); computed when None.
    link_radius : neighbour distance (m) for `pairs` when they are computed here.

    Returns
    -------
    (N,) int array of patch labels, every patch connected through `pairs`.
    """
    n = len(points)
    if n == 0:
        return np.zeros(0, int)
    seeds = voxel_downsample(points, seed_resolution)
    centres, seed_normals = points[seeds], normals[seeds]
    labels = np.zeros(n, int)
    for _ in range(max(1, iterations)):
        k = min(NEAREST_SEEDS, len(centres))
        dist, idx = cKDTree(centres).query(points, k=k)
        dist, idx = dist.reshape(n, k), idx.reshape(n, k)
        cos = np.einsum("nkj,nj->nk", seed_normals[idx], normals)
        cost = (dist / seed_resolution) ** 2 + normal_weight * (1.0 - cos)
        labels = idx[np.arange(n), np.argmin(cost, axis=1)]
        # seeds move to their points' mean position and mean normal; empty seeds vanish
        _, labels = np.unique(labels, return_inverse=True)
        counts = np.bincount(labels)
        centres = np.stack([np.bincount(labels, points[:, j]) for j in range(3)], axis=1) / counts[:, None]
        sn = np.stack([np.bincount(labels, normals[:, j]) for j in range(3)], axis=1)
        seed_normals = sn / np.maximum(np.linalg.norm(sn, axis=1, keepdims=True), 1e-12)
    if pairs is None:
        radius = link_radius if link_radius is not None else seed_resolution / 4
        pairs = cKDTree(points).query_pairs(radius, output_type="ndarray")
    return split_disconnected(labels, pairs, n)


def split_disconnected(labels: np.ndarray, pairs: np.ndarray, n: int) -> np.ndarray:
    """Relabel so that each label is one connected component of the graph `pairs` restricted
    to edges inside a label (a patch that spans a gap becomes two patches)."""
    same = labels[pairs[:, 0]] == labels[pairs[:, 1]]
    inner = pairs[same]
    graph = coo_matrix((np.ones(len(inner), bool), (inner[:, 0], inner[:, 1])), shape=(n, n))
    _, comp = connected_components(graph, directed=False)
    return comp
