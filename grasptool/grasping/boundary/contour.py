"""Main-plane contour and finger candidates of the boundary algorithm (thesis 4.3.1).

OBB -> main plane (face spanned by the two largest extents) -> projection -> ordered concave
hull -> step points at radius r along the boundary (Eq 4.1, circle/segment crossing of Eq 5.3)
-> finger candidates of width w_f -> inward grasping direction by ray-parity point-in-polygon.
All per-point work is vectorised; the only Python loop walks the step points (tens per object),
each step vectorised over the boundary vertices it searches.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from grasptool.geometry.boxes import pca_box
from grasptool.perception.features import (
    concave_hull_2d,
    oriented_bounding_box,
    points_in_polygon,
    project,
)


@dataclass(frozen=True)
class MainPlane:
    """Object frame of the OBB: origin = box centre, axes columns (e1, e2, e3).

    e1, e2 span the main plane (largest, second-largest extent); e3 is its normal, pointing
    away from the viewpoint, i.e. along the approach direction. (e1, e2, e3) is right-handed,
    so a counter-clockwise ring in (e1, e2) coordinates has its interior on the left."""

    origin: np.ndarray
    axes: np.ndarray
    extents: np.ndarray
    z_top: float  # smallest e3 coordinate of the cloud: the face nearest the sensor
    z_bottom: float

    def to_3d(self, xy: np.ndarray, z: float | np.ndarray | None = None) -> np.ndarray:
        xy = np.asarray(xy, float).reshape(-1, 2)
        zz = np.broadcast_to(np.asarray(self.z_top if z is None else z, float), (len(xy),))
        return self.origin + xy[:, 0:1] * self.axes[:, 0] + xy[:, 1:2] * self.axes[:, 1] + zz[:, None] * self.axes[:, 2]


def main_plane(points: np.ndarray, viewpoint: np.ndarray, method: str = "inertia") -> tuple[MainPlane, np.ndarray]:
    """The OBB's main plane and the cloud's coordinates in it (N,3).

    `inertia`: box axes from the moment of inertia (PCA), as the thesis's OBB; `minimal`: the
    minimal-volume box (open3d), computed on the convex-hull vertices only (same box, faster).
    Axis signs are fixed from the cloud itself (third moment along e1) and the viewpoint (e3),
    so the frame moves rigidly with the cloud and its sensor."""
    pts = np.asarray(points, float)
    if method == "minimal":
        from scipy.spatial import ConvexHull, QhullError

        try:
            hull_pts = pts[ConvexHull(pts).vertices]
        except (QhullError, ValueError):  # flat input: the box code handles it
            hull_pts = pts
        box = oriented_bounding_box(hull_pts)
        axes = box.rotation.copy()
    else:
        axes = pca_box(pts).rotation  # PCA axes, largest extent first (signs are fixed below)
    centroid = pts.mean(axis=0)
    e1 = axes[:, 0]
    s1 = ((pts - centroid) @ e1) ** 3
    if s1.sum() < 0:
        e1 = -e1
    e3 = axes[:, 2]
    if np.dot(e3, centroid - np.asarray(viewpoint, float)) < 0:
        e3 = -e3
    e2 = np.cross(e3, e1)
    frame = np.column_stack([e1, e2, e3])
    local = project(pts, centroid, frame)
    lo, hi = local.min(axis=0), local.max(axis=0)
    centre = (lo + hi) / 2
    origin = centroid + frame @ np.array([centre[0], centre[1], 0.0])
    local = local - np.array([centre[0], centre[1], 0.0])
    plane = MainPlane(origin, frame, hi - lo, float(lo[2]), float(hi[2]))
    return plane, local


def grid_downsample(xy: np.ndarray, cell: float) -> np.ndarray:
    """Mean of the points in each occupied square cell (vectorised), sorted by cell key, so the
    hull input is small and its order independent of the input order."""
    keys = np.floor(xy / cell).astype(np.int64)
    keys -= keys.min(axis=0)
    flat = keys[:, 0] * (keys[:, 1].max() + 1) + keys[:, 1]
    uniq, inverse, counts = np.unique(flat, return_inverse=True, return_counts=True)
    sums = np.zeros((len(uniq), 2))
    np.add.at(sums, inverse, xy)
    return sums / counts[:, None]


def resample_ring(ring: np.ndarray, spacing: float) -> np.ndarray:
    """Points every `spacing` along a closed polyline (keeps its order and orientation)."""
    closed = np.vstack([ring, ring[:1]])
    seg = np.linalg.norm(np.diff(closed, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    n = max(int(np.ceil(cum[-1] / spacing)), 3)
    s = np.arange(n) * (cum[-1] / n)
    return np.column_stack([np.interp(s, cum, closed[:, 0]), np.interp(s, cum, closed[:, 1])])


def canonical_start(ring: np.ndarray) -> np.ndarray:
    """Roll the ring to start at its vertex of largest x (ties: largest y), so the step points
    depend on the shape and frame, not on where the hull routine happened to start."""
    key = np.round(ring[:, 0], 9) * 1e3 + ring[:, 1]
    return np.roll(ring, -int(np.argmax(key)), axis=0)


def _exit_root(a: np.ndarray, b: np.ndarray, p: np.ndarray, r: float) -> np.ndarray:
    """Parameter t in [0,1] where segment a->b leaves the circle (p, r), given |a-p| < r <= |b-p|
    (Eq 5.3 in vector form: |a - p + t (b - a)| = r, the positive root)."""
    d = b - a
    f = a - p
    qa = np.einsum("...i,...i->...", d, d)
    qb = 2 * np.einsum("...i,...i->...", f, d)
    qc = np.einsum("...i,...i->...", f, f) - r * r
    disc = np.sqrt(np.maximum(qb * qb - 4 * qa * qc, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (-qb + disc) / (2 * qa)
    return np.clip(np.nan_to_num(t, nan=1.0), 0.0, 1.0)


def _exit_root_scalar(a, b, p, r: float) -> float:
    """`_exit_root` for one segment, in plain floats (the step walk calls it once per step)."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    fx, fy = a[0] - p[0], a[1] - p[1]
    qa = dx * dx + dy * dy
    if qa <= 0.0:
        return 1.0
    qb = 2 * (fx * dx + fy * dy)
    qc = fx * fx + fy * fy - r * r
    t = (-qb + math.sqrt(max(qb * qb - 4 * qa * qc, 0.0))) / (2 * qa)
    return min(max(t, 0.0), 1.0)


def step_points(ring: np.ndarray, r: float) -> tuple[np.ndarray, np.ndarray]:
    """Step points along the closed ordered boundary, each at distance r from the previous
    (Eq 4.1: the first segment n, n+1 with d_n < r <= d_n+1; the smallest n wins).

    Returns (points (S,2), segment index (S,) of each point: segment k joins ring[k] and
    ring[(k+1) % K]). The walk ends when it passes the start again. One iteration per step
    point; each searches the next boundary vertices at once."""
    k_n = len(ring)
    ext = np.vstack([ring, ring[:1]])  # vertex K is the start again
    pts, segs = [ring[0]], [0]
    p, seg = ring[0], 0
    spacing = float(np.median(np.linalg.norm(np.diff(ext, axis=0), axis=1)))
    window = int(min(k_n, 2 * r / max(spacing, 1e-12) + 16))
    while True:
        stop = min(seg + 1 + window, k_n + 1)
        dist = np.hypot(ext[seg + 1:stop, 0] - p[0], ext[seg + 1:stop, 1] - p[1])
        hit = np.flatnonzero(dist >= r)
        if len(hit) == 0:
            if stop >= k_n + 1:  # reached the start again without another full step
                break
            window = min(2 * window, k_n)
            continue
        j = seg + 1 + int(hit[0])
        a = p if j == seg + 1 else ext[j - 1]
        b = ext[j]
        t = _exit_root_scalar(a, b, p, r)
        p = np.array([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])])
        seg = j - 1
        if j == k_n:  # on the closing segment: within r of the start, the walk is done
            break
        pts.append(p)
        segs.append(seg)
    return np.asarray(pts), np.asarray(segs, dtype=np.int64)


@dataclass(frozen=True)
class Fingers:
    """Finger candidates: contact segments on the boundary, with their inward force direction."""

    start: np.ndarray  # (m,2)
    end: np.ndarray  # (m,2)
    mid: np.ndarray  # (m,2)
    inward: np.ndarray  # (m,2) unit grasping (force) direction, into the object
    variance: np.ndarray  # (m,) ν_i = Σ distance of the boundary points under the finger to its line
    n_points: np.ndarray  # (m,) boundary points under the finger


def finger_candidates(ring: np.ndarray, starts: np.ndarray, segs: np.ndarray, wf: float) -> Fingers:
    """For every step point, the end point at distance w_f further along the boundary (the same
    circle search as the step points, vectorised over all step points), the finger line
    start->end and the boundary points between them (for the variance ν)."""
    k_n = len(ring)
    spacing = np.median(np.linalg.norm(np.diff(ring, axis=0), axis=1))
    w = int(min(k_n, np.ceil(4 * wf / max(spacing, 1e-9)) + 8))
    idx = segs[:, None] + 1 + np.arange(w)[None, :]  # candidate vertices after each start
    verts = ring[idx % k_n]  # (S,w,2)
    dist = np.linalg.norm(verts - starts[:, None, :], axis=2)
    outside = dist >= wf
    found = outside.any(axis=1)
    first = np.argmax(outside, axis=1)
    rows = np.arange(len(starts))
    b = verts[rows, first]
    prev = np.where((first == 0)[:, None], starts, verts[rows, np.maximum(first - 1, 0)])
    t = _exit_root(prev, b, starts, wf)[:, None]
    ends = prev + t * (b - prev)
    chord = ends - starts
    length = np.linalg.norm(chord, axis=1)
    ok = found & (length > 1e-9)
    tangent = chord / np.where(length > 0, length, 1.0)[:, None]
    between = np.arange(w)[None, :] < first[:, None]  # vertices strictly inside the finger
    rel = verts - starts[:, None, :]
    off = np.abs(rel[..., 0] * tangent[:, None, 1] - rel[..., 1] * tangent[:, None, 0])
    var = np.where(between, off, 0.0).sum(axis=1)
    # Left normal (Z x X in the thesis's notation); the sign is verified by ray parity below.
    left = np.column_stack([-tangent[:, 1], tangent[:, 0]])
    sel = np.flatnonzero(ok)
    return Fingers(starts[sel], ends[sel], (starts[sel] + ends[sel]) / 2, left[sel], var[sel],
                   between.sum(axis=1)[sel])


def inward_sign(fingers: Fingers, polygon: np.ndarray, delta: float, max_steps: int,
                probe: int = 8) -> tuple[float, int]:
    """Sign (+1: left of the boundary direction) of the inward grasping direction (thesis C.3).

    Step outwards from the finger midpoints on both sides of the line, δ at a time, until one
    probe is inside the contour and the other outside (ray-parity test); the inside side is the
    grasping direction. Done for the first `probe` candidates at once; the first that resolves
    decides, and the same cross product gives every other candidate's direction (the boundary is
    ordered, so one sign holds for all). Returns (sign, index of the deciding candidate or -1)."""
    m = min(probe, len(fingers.mid))
    if m == 0:
        return 1.0, -1
    k = np.arange(1, max_steps + 1) * delta  # (K,)
    mid, left = fingers.mid[:m], fingers.inward[:m]
    plus = mid[:, None, :] + k[None, :, None] * left[:, None, :]
    minus = mid[:, None, :] - k[None, :, None] * left[:, None, :]
    inside = points_in_polygon(np.vstack([plus.reshape(-1, 2), minus.reshape(-1, 2)]), polygon)
    ip = inside[: m * len(k)].reshape(m, -1)
    im = inside[m * len(k):].reshape(m, -1)
    resolved = ip != im
    for i in range(m):
        hit = np.flatnonzero(resolved[i])
        if len(hit):
            return (1.0 if ip[i, hit[0]] else -1.0), i
    return 1.0, -1


@dataclass(frozen=True)
class Contour:
    plane: MainPlane
    local: np.ndarray  # (N,3) cloud in the plane frame
    hull: np.ndarray  # (H,2) ordered concave hull, CCW
    boundary: np.ndarray  # (K,2) hull resampled at even spacing, CCW, canonical start
    steps: np.ndarray  # (S,2)
    fingers: Fingers
    inward_sign: float
    inward_probe: int


def hull_of(xy: np.ndarray, cell: float, max_points: int, ratio: float) -> np.ndarray:
    """Concave hull of the projected points after a grid downsample to at most ~max_points."""
    span = np.ptp(xy, axis=0)
    cell = max(cell, float(np.sqrt(max(span[0] * span[1], 1e-12) / max_points)))
    small = grid_downsample(xy, cell)
    return concave_hull_2d(small, ratio=ratio)


def polygon_centroid(ring: np.ndarray) -> np.ndarray:
    """Area centroid of a simple polygon (shoelace), the gravity centre of a uniform flat object."""
    x, y = ring[:, 0], ring[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cr = x * yn - xn * y
    area = cr.sum() / 2
    if abs(area) < 1e-15:
        return ring.mean(axis=0)
    return np.array([((x + xn) * cr).sum(), ((y + yn) * cr).sum()]) / (6 * area)
