"""The manmade unseen part of thesis step 4 (Fig 6.9, Eq 6.8).

A single view shows only the front of the object. The boundary points Ω_b of the cloud as the
camera sees it are found on a small occupancy image of the cloud projected through the
viewpoint; the camera rays through them are extended behind the object, and the points sampled
on those extensions form C_unseen, so C_obj = C'_obj + C_unseen and a collision test does not
take the hidden back for free space.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from grasptool.geometry import morphology


@dataclass(frozen=True)
class Unseen:
    points: np.ndarray  # (M, 3) manmade points behind the boundary
    boundary: np.ndarray  # (B,) indices into the input points: Ω_b, one per boundary pixel
    depth: float  # how far the rays were extended (m)


def view_basis(points: np.ndarray, viewpoint: np.ndarray) -> np.ndarray:
    """Rows e1, e2, d: d from the viewpoint to the centroid, e1 the cloud's main axis across the
    view (signed by its third moment), e2 = d × e1. The frame moves with the cloud and the
    viewpoint, so pixel and voxel grids laid out in it make the search invariant under rigid
    motions."""
    c = points.mean(axis=0)
    d = c - viewpoint
    d = d / np.linalg.norm(d)
    q = points - c
    q = q - np.outer(q @ d, d)
    w, v = np.linalg.eigh(q.T @ q)
    e1 = v[:, 2] - d * (v[:, 2] @ d)
    if np.linalg.norm(e1) < 1e-9:  # a cloud collapsed to a line along the view: any axis
        e1 = np.cross(d, np.eye(3)[int(np.argmin(np.abs(d)))])
    e1 /= np.linalg.norm(e1)
    if np.sum((q @ e1) ** 3) < 0:
        e1 = -e1
    return np.stack([e1, np.cross(d, e1), d])


def boundary_points(points: np.ndarray, viewpoint: np.ndarray, cell: float) -> np.ndarray:
    """Indices of Ω_b: for every occupied pixel on the border of the cloud's image (outer
    silhouette and holes), the point of that pixel farthest from the camera.

    `cell` is the pixel size in metres at the cloud's median depth; one closing pass fills
    pixels left empty by sampling so they do not count as holes."""
    q = (points - viewpoint) @ view_basis(points, viewpoint).T
    s = q[:, 2]
    # Points beside or behind the viewpoint (a wrong viewpoint) have no place on the image.
    seen = np.flatnonzero(s > 1e-3)
    if len(seen) < 3:
        return np.zeros(0, np.int64)
    uv = q[seen, :2] / s[seen, None]
    pix = cell / float(np.median(s[seen]))
    lo = uv.min(axis=0)
    pix = max(pix, float(np.max(uv.max(axis=0) - lo)) / 2048)  # at most a 2k x 2k image
    ij = np.floor((uv - lo) / pix).astype(np.int64) + 2  # 2-pixel empty border
    shape = ij.max(axis=0) + 3
    occ = np.zeros(shape, bool)
    occ[ij[:, 0], ij[:, 1]] = True
    occ = morphology.binary_closing(occ, morphology.SQUARE)
    border = occ & ~morphology.binary_erosion(occ, morphology.CROSS)
    on_border = np.flatnonzero(border[ij[:, 0], ij[:, 1]])
    if len(on_border) == 0:
        return seen[on_border]
    flat = ij[on_border, 0] * shape[1] + ij[on_border, 1]
    idx = seen[on_border]
    order = np.lexsort((idx, -s[idx], flat))  # per pixel: deepest point first, ties by index
    first = np.ones(len(order), bool)
    first[1:] = flat[order][1:] != flat[order][:-1]
    return np.sort(idx[order[first]])


def manmade_unseen(points: np.ndarray, viewpoint: np.ndarray, cell: float, depth: float,
                   step: float) -> Unseen:
    """Extend the camera ray through each boundary point by `depth` behind it, one sample
    every `step` (the dashed orange lines of Fig 6.9 c)."""
    points = np.asarray(points, float)
    viewpoint = np.asarray(viewpoint, float)
    b = boundary_points(points, viewpoint, cell)
    if len(b) == 0 or depth <= 0:
        return Unseen(np.zeros((0, 3)), b, float(depth))
    rays = points[b] - viewpoint
    rays /= np.linalg.norm(rays, axis=1, keepdims=True)
    t = np.arange(1, int(np.floor(depth / step)) + 1) * step
    pts = points[b][:, None, :] + rays[:, None, :] * t[None, :, None]
    return Unseen(pts.reshape(-1, 3), b, float(depth))
