"""Geometric features shared by the grasp algorithms: PCA frames, normals, OBBs, 2-D hulls.

All functions are vectorised over points (numpy / the KD-tree of geometry.neighbours / shapely); none
loops per point.
"""

from __future__ import annotations

import numpy as np

# the PCA frame and the oriented box are geometry (grasptool.geometry.boxes); named here too
from grasptool.geometry.boxes import OrientedBox, PCAFrame, box_in_axes, pca_frame  # noqa: F401

from grasptool.geometry.neighbours import KDTree


def local_pca(points: np.ndarray, neighbours: np.ndarray):
    """Eigen-decomposition of each point's neighbourhood covariance.

    `neighbours` is (N, k) indices into `points`. Returns eigenvalues (N,3) ascending and
    eigenvectors (N,3,3) (columns) so [:, :, 0] is the normal and [:, :, 2] the local main axis."""
    nb = points[neighbours]  # (N,k,3)
    centred = nb - nb.mean(axis=1, keepdims=True)
    cov = np.einsum("nki,nkj->nij", centred, centred) / neighbours.shape[1]
    return np.linalg.eigh(cov)


def estimate_normals(points: np.ndarray, viewpoint: np.ndarray, k: int = 16,
                     tree: KDTree | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Normals by local PCA over the k nearest neighbours, oriented towards the viewpoint
    (thesis Eq 6.5). Returns (normals (N,3), curvature (N,) = λ0 / Σλ)."""
    pts = np.asarray(points, float)
    k = int(min(k, len(pts)))
    if k < 3:
        raise ValueError("need at least 3 points to estimate normals")
    tree = tree or KDTree(pts)
    _, idx = tree.query(pts, k=k)
    w, v = local_pca(pts, idx)
    normals = v[:, :, 0]
    to_view = np.asarray(viewpoint, float) - pts
    normals = np.where((np.einsum("ij,ij->i", normals, to_view) < 0)[:, None], -normals, normals)
    curvature = w[:, 0] / np.maximum(w.sum(axis=1), 1e-30)
    return normals, curvature


def oriented_bounding_box(points: np.ndarray) -> OrientedBox:
    """Minimal-volume-ish OBB (open3d's), axes sorted by extent (largest first), right-handed."""
    import open3d as o3d

    pts = np.asarray(points, float)
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    try:
        box = pcd.get_minimal_oriented_bounding_box(robust=True)
    except RuntimeError:  # degenerate (flat/colinear) input: fall back to PCA axes
        f = pca_frame(pts)
        return box_in_axes(pts, f.centroid, f.axes)
    rot = np.asarray(box.R, float)
    ext = np.asarray(box.extent, float)
    order = np.argsort(ext)[::-1]
    rot, ext = rot[:, order], ext[order]
    if np.linalg.det(rot) < 0:
        rot[:, 2] = -rot[:, 2]
    return OrientedBox(np.asarray(box.center, float), rot, ext)


def project(points: np.ndarray, origin: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """Coordinates of points in the frame (origin, axes columns); take [:, :2] for a plane."""
    return (np.asarray(points, float) - origin) @ axes


def concave_hull_2d(xy: np.ndarray, ratio: float = 0.3) -> np.ndarray:
    """Ordered (counter-clockwise) vertices of the concave hull of 2-D points (shapely's
    concave_hull; ratio 1 = convex hull, smaller = tighter). Closed ring without repeat."""
    import shapely

    xy = np.asarray(xy, float)
    geom = shapely.concave_hull(shapely.multipoints(xy), ratio=ratio)
    if geom.geom_type != "Polygon":  # degenerate input: fall back to the convex hull
        geom = shapely.convex_hull(shapely.multipoints(xy))
        if geom.geom_type != "Polygon":
            raise ValueError("points are colinear: no 2-D hull")
    geom = shapely.geometry.polygon.orient(geom, sign=1.0)
    ring = np.asarray(geom.exterior.coords)[:-1]
    return ring


def points_in_polygon(xy: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Ray-parity (even-odd) point-in-polygon test, vectorised over points and edges."""
    xy = np.asarray(xy, float)
    poly = np.asarray(polygon, float)
    x, y = xy[:, 0:1], xy[:, 1:2]
    x0, y0 = poly[:, 0], poly[:, 1]
    x1, y1 = np.roll(x0, -1), np.roll(y0, -1)
    crosses = (y0 > y) != (y1 > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_at = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
    return (np.sum(crosses & (x < x_at), axis=1) % 2) == 1


def concave_hulls_2d(xy: np.ndarray, groups: np.ndarray, n_groups: int, ratio: float = 0.3) -> list:
    """Concave hulls of several 2-D point sets in one shapely call (GEOS loops in C):
    `groups[i]` in [0, n_groups) says which set point i belongs to. Returns one (H,2) ring per
    group (vertices, no repeat; orientation as GEOS gives it), or None where the set has no
    2-D hull (fewer than 3 points, or colinear)."""
    import shapely

    xy = np.asarray(xy, float)
    groups = np.asarray(groups, dtype=np.int64)
    present = np.bincount(groups, minlength=n_groups) >= 3
    keep = present[groups]
    out: list = [None] * n_groups
    if not keep.any():
        return out
    ids = np.flatnonzero(present)
    remap = np.cumsum(present) - 1
    geoms = shapely.multipoints(xy[keep], indices=remap[groups[keep]])
    hulls = shapely.concave_hull(geoms, ratio=ratio)
    bad = shapely.get_type_id(hulls) != 3  # not a Polygon: fall back to the convex hull
    if bad.any():
        hulls[bad] = shapely.convex_hull(geoms[bad])
    ok = shapely.get_type_id(hulls) == 3
    rings = shapely.get_exterior_ring(hulls[ok])
    coords, idx = shapely.get_coordinates(rings, return_index=True)
    starts = np.flatnonzero(np.r_[True, idx[1:] != idx[:-1]])
    ends = np.r_[starts[1:], len(idx)]
    for g, s, e in zip(ids[ok], starts, ends):
        out[int(g)] = coords[s:e - 1]  # drop the closing repeat
    return out
