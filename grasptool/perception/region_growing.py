"""Region growing with a normal-smoothness constraint (Rabbani et al. 2006; PCL's
RegionGrowing): neighbouring points join one region when their normals differ by less than
`smoothness_deg`; only points of low curvature pass a region on, so growth stops at creases and
edges.

The grown regions are the connected components of the graph of smooth links between
low-curvature points, with every high-curvature point attached to the region of its nearest
low-curvature neighbour along a smooth link (a vectorised equivalent of PCL's seed-and-grow
loop that does not depend on point order).
"""

from __future__ import annotations

import numpy as np
from pydantic import Field
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from grasptool.strict_model import StrictModel


class RegionGrowingConfig(StrictModel):
    normal_neighbours: int = Field(16, ge=3, description="k of the normal estimation")
    neighbours: int = Field(12, ge=2, description="k nearest points a point can join")
    link_radius: float = Field(0.008, gt=0, description="farther neighbours are not linked (m)")
    smoothness_deg: float = Field(8.0, gt=0, le=90, description="largest normal angle inside a region")
    curvature_threshold: float = Field(0.04, ge=0, description="points above it join but do not grow")


def region_growing_labels(points: np.ndarray, normals: np.ndarray, curvature: np.ndarray,
                          cfg: RegionGrowingConfig) -> np.ndarray:
    """Region label of every point (-1: a high-curvature point with no smooth low-curvature
    neighbour).

    Parameters
    ----------
    points, normals : (N, 3); normals unit length and oriented consistently.
    curvature : (N,) surface variation λ0 / Σλ of each point's neighbourhood.
    cfg : the region-growing parameters.

    Returns
    -------
    (N,) int array of region labels.
    """
    n = len(points)
    if n == 0:
        return np.zeros(0, int)
    k = min(cfg.neighbours + 1, n)
    dist, idx = cKDTree(points).query(points, k=k, distance_upper_bound=cfg.link_radius)
    dist, idx = dist.reshape(n, k)[:, 1:], idx.reshape(n, k)[:, 1:]
    src = np.repeat(np.arange(n), k - 1)
    dst, d = idx.ravel(), dist.ravel()
    real = np.isfinite(d)
    src, dst, d = src[real], dst[real], d[real]
    cos_min = np.cos(np.radians(cfg.smoothness_deg))
    # |n_i·n_j|: PCL compares unoriented normals
    smooth = np.abs(np.einsum("ij,ij->i", normals[src], normals[dst])) >= cos_min
    src, dst, d = src[smooth], dst[smooth], d[smooth]
    grows = curvature < cfg.curvature_threshold
    inner = grows[src] & grows[dst]
    graph = coo_matrix((np.ones(int(inner.sum()), bool), (src[inner], dst[inner])), shape=(n, n))
    _, comp = connected_components(graph, directed=False)
    labels = np.where(grows, comp, -1)
    # a high-curvature point joins the region of its nearest smooth, growing neighbour
    attach = ~grows[src] & grows[dst]
    s, t, dd = src[attach], dst[attach], d[attach]
    order = np.lexsort((t, dd, s))  # per point: nearest first, ties by index
    first = np.ones(len(order), bool)
    first[1:] = s[order][1:] != s[order][:-1]
    labels[s[order][first]] = comp[t[order][first]]
    return labels
