"""Locally convex connected patches (LCCP; Stein, Schoeler, Papon and Woergoetter, "Object
partitioning using local convexity", CVPR 2014): supervoxel patches joined across convex
edges, cut along concave ones.

Objects are (mostly) convex and meet each other and the table in concave creases: two boxes
side by side, a box on a box, a can against a box. Euclidean clustering merges whatever touches;
LCCP keeps the pieces apart where the surface folds inwards. The convexity test per pair of
adjacent patches (centroids x1, x2, normals n1, n2, d = (x1 - x2)/|x1 - x2|):

- convex when (n1 - n2)·d > 0, or when the normals differ by less than the concavity tolerance
  (a smooth, nearly flat connection);
- the sanity criterion of the paper rejects "convex" edges whose patches only touch
  at a step (the connection line runs nearly along n1 × n2).

Segments are the connected components over convex edges; segments smaller than
`min_segment_points` are merged into the neighbour they share most boundary with, as PCL does.
"""

from __future__ import annotations

import numpy as np
from pydantic import Field
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from grasptool.strict_model import StrictModel
from grasptool.perception.supervoxels import supervoxels


class LCCPConfig(StrictModel):
    normal_neighbours: int = Field(16, ge=3, description="k of the normal estimation")
    seed_resolution: float = Field(0.025, gt=0, description="supervoxel seed spacing (m)")
    normal_weight: float = Field(1.0, ge=0, description="normal term against space in supervoxels")
    iterations: int = Field(3, ge=1, le=20, description="supervoxel assignment rounds")
    link_radius: float = Field(0.008, gt=0, description="points this close are surface neighbours (m)")
    min_shared: int = Field(3, ge=1, description="neighbouring point pairs that make two patches adjacent")
    concavity_tolerance_deg: float = Field(30.0, ge=0, le=90)
    sanity_criterion: bool = True
    min_segment_points: int = Field(40, ge=0, description="smaller segments join their main neighbour")


def lccp_labels(points: np.ndarray, normals: np.ndarray, cfg: LCCPConfig) -> np.ndarray:
    """Segment label (0..S-1) of every point.

    Parameters
    ----------
    points, normals : (N, 3); normals unit length and oriented towards the sensor.
    cfg : the LCCP parameters.

    Returns
    -------
    (N,) int array of segment labels.
    """
    n = len(points)
    if n == 0:
        return np.zeros(0, int)
    pairs = cKDTree(points).query_pairs(cfg.link_radius, output_type="ndarray")
    patch = supervoxels(points, normals, cfg.seed_resolution, cfg.normal_weight, cfg.iterations, pairs=pairs)
    n_patch = int(patch.max()) + 1
    counts = np.bincount(patch, minlength=n_patch)
    centroids = np.stack([np.bincount(patch, points[:, j], n_patch) for j in range(3)], axis=1) / counts[:, None]
    sn = np.stack([np.bincount(patch, normals[:, j], n_patch) for j in range(3)], axis=1)
    pnormals = sn / np.maximum(np.linalg.norm(sn, axis=1, keepdims=True), 1e-12)

    edges, shared = patch_adjacency(patch, pairs, n_patch)
    strong = shared >= cfg.min_shared
    convex = convex_edges(centroids, pnormals, edges, cfg.concavity_tolerance_deg, cfg.sanity_criterion)
    join = edges[convex & strong]
    graph = coo_matrix((np.ones(len(join), bool), (join[:, 0], join[:, 1])), shape=(n_patch, n_patch))
    _, seg_of_patch = connected_components(graph, directed=False)
    seg_of_patch = merge_small(seg_of_patch, counts, edges, shared, cfg.min_segment_points)
    return seg_of_patch[patch]


def patch_adjacency(patch: np.ndarray, pairs: np.ndarray, n_patch: int) -> tuple[np.ndarray, np.ndarray]:
    """Adjacent patch pairs (E, 2) with a < b, and how many neighbouring point pairs join each."""
    a, b = patch[pairs[:, 0]], patch[pairs[:, 1]]
    cross = a != b
    lo, hi = np.minimum(a[cross], b[cross]), np.maximum(a[cross], b[cross])
    key, shared = np.unique(lo.astype(np.int64) * n_patch + hi, return_counts=True)
    return np.stack([key // n_patch, key % n_patch], axis=1), shared


def convex_edges(centroids: np.ndarray, normals: np.ndarray, edges: np.ndarray,
                 concavity_tolerance_deg: float, sanity: bool) -> np.ndarray:
    """LCCP's convexity of each edge (boolean per edge), with the paper's sanity criterion."""
    if len(edges) == 0:
        return np.zeros(0, bool)
    x1, x2 = centroids[edges[:, 0]], centroids[edges[:, 1]]
    n1, n2 = normals[edges[:, 0]], normals[edges[:, 1]]
    d = x1 - x2
    d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)
    normal_angle = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", n1, n2), -1, 1)))
    convex = (np.einsum("ij,ij->i", n1 - n2, d) > 0) | (normal_angle < concavity_tolerance_deg)
    if sanity:
        # Patches meeting at a step look convex by the normals alone; the connection line then runs
        # close to the crease direction n1 x n2. The threshold grows with the normals' angle
        # (the paper's sigmoid: 60 deg at large angles, lenient for nearly parallel normals).
        cross = np.cross(n1, n2)
        cn = np.linalg.norm(cross, axis=1)
        ok = cn > 1e-9
        cos_i = np.abs(np.einsum("ij,ij->i", cross, d)) / np.maximum(cn, 1e-12)
        intersect = np.degrees(np.arccos(np.clip(cos_i, 0, 1)))  # in [0, 90]
        thresh = 60.0 / (1.0 + np.exp(-0.25 * (normal_angle - 25.0)))
        convex &= ~(ok & (intersect < thresh))
    return convex


def merge_small(seg_of_patch: np.ndarray, patch_counts: np.ndarray, edges: np.ndarray,
                shared: np.ndarray, min_points: int) -> np.ndarray:
    """Merge segments with fewer than `min_points` points into the adjacent segment with the
    longest common boundary (smallest first; a loop over small segments, not points)."""
    seg = seg_of_patch.copy()
    if min_points <= 0 or len(edges) == 0:
        return np.unique(seg, return_inverse=True)[1]
    while True:
        sizes = np.bincount(seg, weights=patch_counts)
        sa, sb = seg[edges[:, 0]], seg[edges[:, 1]]
        between = sa != sb
        has_neighbour = np.zeros(len(sizes), bool)
        has_neighbour[sa[between]] = True
        has_neighbour[sb[between]] = True
        # only small segments with a neighbour can merge; the smallest first (ties: lowest id)
        small = np.flatnonzero((sizes > 0) & (sizes < min_points) & has_neighbour)
        if len(small) == 0:
            break
        s = small[np.argmin(sizes[small])]
        touch = between & ((sa == s) | (sb == s))
        other = np.where(sa[touch] == s, sb[touch], sa[touch])
        weight = np.bincount(other, weights=shared[touch])
        seg[seg == s] = int(np.argmax(weight))
    return np.unique(seg, return_inverse=True)[1]
