"""Concavity extraction and the 2-D analysis of one concavity (thesis 5.2.2 - 5.2.5).

salient_regions: the most concave points, split into single concavities by Euclidean clusters
    (grasptool.geometry.clusters, normal-aware and linked per voxel).
boundary_points: the projected concavity's concave hull, kept where it runs along the concave
    hull of the enlarged (less concave added) cloud: the distance rule of Eq 5.1.
order_boundary: from the x_min point, repeatedly the nearest remaining point.
step_points / circle_hit: the circle-segment intersections of Eq 5.2 / 5.3.
"""

from __future__ import annotations

import numpy as np

from grasptool.geometry.clusters import euclidean_clusters


def salient_regions(points: np.ndarray, values: np.ndarray, min_concavity: float, fraction: float,
                    tolerance: float, min_points: int, normals: np.ndarray | None = None,
                    min_normal_dot: float = 0.0, voxel: float = 0.0) -> list[tuple[np.ndarray, float]]:
    """Single salient concavities: the points at least `min_concavity` concave are clustered
    into pockets; in each pocket the points at least `fraction` of its own deepest value are
    its salient part (a mug's handle hole stays salient next to its much deeper inside), split
    again into clusters. Returns (indices, threshold) per concavity, most concave first."""
    cand = np.flatnonzero(values >= min_concavity)
    out = []
    nc = None if normals is None else normals[cand]
    for pocket in euclidean_clusters(points[cand], tolerance, min_points, normals=nc, min_normal_dot=min_normal_dot,
                                     voxel=voxel):
        idx = cand[pocket]
        thr = max(float(min_concavity), float(fraction) * float(values[idx].max()))
        keep = idx[values[idx] >= thr]
        nk = None if normals is None else normals[keep]
        for cl in euclidean_clusters(points[keep], tolerance, min_points, normals=nk, min_normal_dot=min_normal_dot,
                                     voxel=voxel):
            out.append((keep[cl], thr))
    out.sort(key=lambda r: -float(values[r[0]].max()))
    return out


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray):
    """For every point p (P,2) and segment a->b (S,2): perpendicular distance where the foot
    lies strictly between the ends (Eq 5.1), inf elsewhere; and the distance to the ends."""
    ab = b - a
    L2 = np.maximum((ab * ab).sum(1), 1e-300)
    ap = p[:, None, :] - a[None, :, :]
    t = (ap * ab[None]).sum(-1) / L2[None]
    foot = a[None] + t[..., None] * ab[None]
    d = np.linalg.norm(p[:, None, :] - foot, axis=-1)
    d = np.where((t > 0) & (t < 1), d, np.inf)
    de = np.linalg.norm(ap, axis=-1)
    return d, de


def boundary_points(hull_c: np.ndarray, hull_e: np.ndarray, d_threshold: float) -> np.ndarray:
    """Boolean mask over the concavity hull's vertices: on the object's boundary when closer
    than `d_threshold` to a segment of the enlarged cloud's hull (foot between the segment's two
    vertices, Eq 5.1) or to one of its vertices (the rule's gap at a hull corner)."""
    a = hull_e
    b = np.roll(hull_e, -1, axis=0)
    d, de = _segment_distance(hull_c, a, b)
    best = np.minimum(d.min(axis=1), de.min(axis=1))
    return best < d_threshold


def order_boundary(xy: np.ndarray) -> np.ndarray:
    """Order of the boundary points: start at x_min, then always the nearest unused point
    (thesis 5.2.5). Loops over boundary points only (tens to a few hundred)."""
    n = len(xy)
    if n == 0:
        return np.zeros(0, int)
    d = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
    used = np.zeros(n, bool)
    cur = int(np.argmin(xy[:, 0]))
    order = [cur]
    used[cur] = True
    for _ in range(n - 1):
        row = np.where(used, np.inf, d[cur])
        cur = int(np.argmin(row))
        order.append(cur)
        used[cur] = True
    return np.asarray(order)


def circle_hit(p0: np.ndarray, chain: np.ndarray, r: float):
    """First intersection of the circle (p0, r) with the polyline `chain` (Eq 5.2: the first
    segment n, n+1 whose ends straddle r, in either order; Eq 5.3: the crossing point).
    Returns (point, n) or (None, -1). The crossing is solved in a segment's own parameter, the
    same root as Eq 5.3 but without its division by (y_n - y_{n+1}) for level segments."""
    if len(chain) < 2:
        return None, -1
    d = np.linalg.norm(chain - p0, axis=1)
    # Eq 5.2, closed on the near end so a boundary point exactly at r counts
    straddle = ((d[:-1] <= r) & (r < d[1:])) | ((d[1:] < r) & (r <= d[:-1]))
    hits = np.flatnonzero(straddle)
    if hits.size == 0:
        return None, -1
    n = int(hits[0])
    a, b = chain[n], chain[n + 1]
    ab, ap = b - a, a - p0
    A = ab @ ab
    B = 2 * (ap @ ab)
    C = ap @ ap - r * r
    disc = max(B * B - 4 * A * C, 0.0)
    roots = [(-B + s * np.sqrt(disc)) / (2 * A) for s in (1, -1)]
    t = min((t for t in roots if -1e-9 <= t <= 1 + 1e-9), default=0.5)
    return a + t * ab, n


def step_points(chain: np.ndarray, step: float, hand_width: float | None, max_points: int = 200) -> np.ndarray:
    """Step points along the ordered boundary (thesis Fig 5.12 / 5.13): from chain[0], the
    circle of radius `step` cuts the boundary at the next step point; the points up to it are
    dropped and the search repeats while the farthest remaining point (d_max) is beyond the hand
    width from the current step point (`hand_width` None: to the end of the boundary)."""
    pts = [chain[0]]
    rest = chain
    cur = chain[0]
    while len(pts) < max_points:
        if len(rest) < 2:
            break
        if hand_width is not None and np.linalg.norm(rest - cur, axis=1).max() <= hand_width:
            break
        p, n = circle_hit(cur, rest, step)
        if p is None:
            break
        rest = np.vstack([p, rest[n + 1:]])
        cur = p
        pts.append(p)
    return np.asarray(pts)


def chain_normals(chain: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Unit 2-D normal of the ordered boundary at each of `points` (perpendicular to the chord
    between the boundary's neighbours of the nearest boundary point)."""
    n = len(chain)
    i = np.argmin(np.linalg.norm(chain[None] - points[:, None], axis=-1), axis=1)
    a = chain[np.maximum(i - 1, 0)]
    b = chain[np.minimum(i + 1, n - 1)]
    t = b - a
    t /= np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-12)
    return np.column_stack([-t[:, 1], t[:, 0]])
