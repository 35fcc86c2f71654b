"""Voxel grids of point clouds: a key per point naming its voxel, and one real point per voxel.

Used by segmentation's down-sampling, the supervoxel seeds of LCCP (perception/lccp.py), cshape's
and concavity's voxelised clouds, and the voxel-linked clusters of geometry.clusters.
"""

from __future__ import annotations

import numpy as np


def voxel_keys(points: np.ndarray, voxel: float) -> np.ndarray:
    """One int64 key per point naming its voxel (floor(p / voxel) per axis, packed), built axis by
    axis so a 10-million-point cloud needs one (N,) int64 array, not (N, 3) intermediates."""
    lo = np.floor(points.min(axis=0) / voxel)
    span = np.floor(points.max(axis=0) / voxel) - lo + 1
    flat = np.zeros(len(points), np.int64)
    for j in range(3):
        k = np.floor(points[:, j] / voxel) - lo[j]
        flat *= np.int64(span[j])
        flat += k.astype(np.int64)
    return flat


def voxel_first(points: np.ndarray, voxel: float) -> np.ndarray:
    """Indices of the first point of each voxel, ascending (deterministic; the kept points are
    real surface points, unlike voxel centroids).

    Parameters
    ----------
    points : (N, 3) array, m.
    voxel : float
        Voxel edge (m); <= 0 keeps every point.

    Returns
    -------
    (M,) int array
        Ascending indices into `points`, one per occupied voxel.

    Examples
    --------
    >>> voxel_first(np.array([[0.0, 0, 0], [0.001, 0, 0], [0.02, 0, 0]]), 0.01)
    array([0, 2])
    """
    if voxel <= 0 or len(points) == 0:
        return np.arange(len(points))
    return np.sort(np.unique(voxel_keys(points, voxel), return_index=True)[1])


def voxel_downsample(points: np.ndarray, voxel: float) -> np.ndarray:
    """Indices of one representative point per voxel: the point nearest its voxel's centroid.

    Keeping real points (not centroids) keeps labels and normals meaningful; sorted indices
    make the result independent of point order within a voxel. One stable sort by voxel key,
    then per-voxel sums and minima with reduceat (no per-point Python work, no (N, 3) copies)."""
    n = len(points)
    if voxel <= 0 or n == 0:
        return np.arange(n)
    flat = voxel_keys(points, voxel)
    order = np.argsort(flat, kind="stable")  # within a voxel: ascending point index
    flat = flat[order]
    starts = np.flatnonzero(np.r_[True, flat[1:] != flat[:-1]])
    del flat
    counts = np.diff(np.r_[starts, n])
    vid = np.repeat(np.arange(len(starts)), counts)  # voxel of each sorted position
    d2 = np.zeros(n)
    for j in range(3):
        col = points[order, j]
        centroid = np.add.reduceat(col, starts) / counts
        d2 += (col - centroid[vid]) ** 2
    # Exact ties (two points about their midpoint) must go to the lower index whatever the
    # float rounding, so the choice stays the same when the cloud is moved rigidly.
    d2 = np.round(d2 / (voxel * voxel) * 1e9)
    best = d2 == np.minimum.reduceat(d2, starts)[vid]
    pos = np.flatnonzero(best)
    first = np.r_[True, vid[pos][1:] != vid[pos][:-1]]  # the lowest index among the nearest
    return np.sort(order[pos[first]])
