"""Steps 7-8 of the C-shape search and the emitted grasp's depth and width, for the C-shapes
that passed the collision screen (rows), on the object points they enclose.

Each function is one step; rows are candidates, columns their enclosed points (left-aligned,
padded, with a mask).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from grasptool.grasping.cshape.geometry import CShape, fit_lines
from grasptool.grasping.cshape.screen import R, _compiled

_INF = np.inf


def _f64(arr) -> np.ndarray:
    return np.ascontiguousarray(arr, dtype=float)


def _bools(arr) -> np.ndarray:
    return np.ascontiguousarray(arr, dtype=bool)


@dataclass(frozen=True)
class Enclosed:
    """The object points inside each C's inner cylinder (|x| <= w/2, |y| < r1, -h <= z - zc <= r1),
    in the C frame: rows = candidates, `mask` marks the real entries."""

    X: np.ndarray
    Y: np.ndarray
    Zr: np.ndarray  # height above the C centre
    mask: np.ndarray

    @property
    def count(self) -> np.ndarray:
        return self.mask.sum(axis=1)


@dataclass(frozen=True)
class Sides:
    """Steps 7-8: the two grasp sides (enclosed points within side_band of the extremes along
    the closing line), their fitted lines in XOY and what they give."""

    ymin: np.ndarray
    ymax: np.ndarray
    extent: np.ndarray  # enclosed extent along the closing line
    left: np.ndarray  # masks of the side points
    right: np.ndarray
    k_theta: np.ndarray  # slopes of the side lines
    k_xi: np.ndarray
    side_points: np.ndarray  # points on both sides
    enough_points: np.ndarray  # both sides have min_side_points
    variance: np.ndarray  # mean distance of the side points to their lines (Step 7)
    variance_sum: np.ndarray
    sigma: np.ndarray  # force balance |atan kθ| + |atan kξ| (Step 8)


@dataclass(frozen=True)
class Contacts:
    """Everything steps 7-8 give per candidate row, and the reason it fails (0: passes)."""

    enclosed: np.ndarray
    sides: Sides
    steep: np.ndarray  # a side runs back more than side_band
    round: np.ndarray  # a circle fits the enclosed cross-section
    circle_residual: np.ndarray
    extent: np.ndarray  # enclosed extent, or the circle's diameter when round
    width: np.ndarray  # opening of the emitted grasp
    contact_width: np.ndarray  # the object's extent along the closing line at the grasp depth
    y_mid: np.ndarray  # grasp centre along the closing line (C frame)
    z_grasp: np.ndarray  # grasp depth above the C centre
    reason: np.ndarray


def enclosed_points(c: CShape, points: np.ndarray, p, n, a, b, angles: np.ndarray, zc: np.ndarray) -> Enclosed:
    """The points of `points` inside the inner cylinder of each C about the normal `n` at `p`
    (C axis at `angles` from `a` towards `b`, centre `zc` above p), compacted per row.

    The compiled loop (`_kernels.c`) when it is built, else `enclosed_points_numpy`: the same
    arrays, bit for bit (tests/test_cshape_kernels.py)."""
    if _compiled is None or len(points) < 2 or len(angles) == 0:  # one point: numpy projects it another way
        return enclosed_points_numpy(c, points, p, n, a, b, angles, zc)
    h = c.tip_depth
    f64 = lambda arr: np.ascontiguousarray(arr, dtype=float)  # noqa: E731
    ca, sa, zc = f64(np.cos(angles)), f64(np.sin(angles)), f64(zc)
    pts, frame = f64(points), [f64(v) for v in (p, n, a, b)]
    params = (zc.min() - h, zc.max() + c.r1, (c.w / 2) ** 2 + c.r1**2, c.w / 2, c.r1, h)
    rows = len(angles)
    counts = np.zeros(rows, np.int64)
    empty = np.zeros((rows, 0))
    _compiled.enclosed(pts, *frame, ca, sa, zc, params, counts, empty, empty, empty, np.zeros((rows, 0), bool))
    width = max(int(counts.max(initial=0)), 1)
    X, Y, Zr, mask = np.zeros((rows, width)), np.zeros((rows, width)), np.zeros((rows, width)), np.zeros((rows, width), bool)
    _compiled.enclosed(pts, *frame, ca, sa, zc, params, counts, X, Y, Zr, mask)
    return Enclosed(X, Y, Zr, mask)


def enclosed_points_numpy(c: CShape, points: np.ndarray, p, n, a, b, angles: np.ndarray, zc: np.ndarray) -> Enclosed:
    """`enclosed_points` in numpy."""
    h = c.tip_depth
    q = points - p
    z = q @ n
    u, v = q @ a, q @ b
    near = (z >= zc.min() - h) & (z <= zc.max() + c.r1) & (u * u + v * v <= (c.w / 2) ** 2 + c.r1**2)
    u, v, z = u[near], v[near], z[near]
    ca, sa = np.cos(angles)[:, None], np.sin(angles)[:, None]
    X = ca * u + sa * v
    Y = -sa * u + ca * v
    Zr = z[None, :] - zc[:, None]
    enc = (np.abs(X) <= c.w / 2) & (np.abs(Y) < c.r1) & (Zr >= -h) & (Zr <= c.r1)
    return Enclosed(*compact(enc, X, Y, Zr))


def compact(mask, *arrays):
    """Rows of `arrays` keeping only the masked entries, left-aligned and padded to the longest
    row (the new mask marks the real ones): everything after uses only enclosed points."""
    rows, cols = np.nonzero(mask)
    counts = np.bincount(rows, minlength=mask.shape[0])
    width = max(int(counts.max(initial=0)), 1)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    slot = np.arange(len(rows)) - starts[rows]
    out = []
    for a in arrays:
        packed = np.zeros((mask.shape[0], width))
        packed[rows, slot] = a[rows, cols]
        out.append(packed)
    new_mask = np.zeros((mask.shape[0], width), bool)
    new_mask[rows, slot] = True
    return (*out, new_mask)


def side_lines(e: Enclosed, side_band: float, min_side_points: int) -> Sides:
    """Steps 7-8: the points within `side_band` of each extreme along the closing line, a line
    fitted to each in XOY, their mean distance to it and σ. Compiled (`_kernels.sides`) when
    built, else `side_lines_numpy`: the same bits."""
    if _compiled is None:
        return side_lines_numpy(e, side_band, min_side_points)
    R, W = e.mask.shape
    ymin, ymax, fits = np.empty(R), np.empty(R), np.empty((R, 8))
    left, right = np.empty((R, W), bool), np.empty((R, W), bool)
    _compiled.sides(_f64(e.X), _f64(e.Y), _bools(e.mask), float(side_band), ymin, ymax, left, right, fits)
    lines = [(fits[:, j], fits[:, j + 2], fits[:, j + 3].astype(int), fits[:, j + 3] >= min_side_points) for j in (0, 4)]
    return _sides(e, ymin, ymax, left, right, *lines)


def side_lines_numpy(e: Enclosed, side_band: float, min_side_points: int) -> Sides:
    """`side_lines` in numpy."""
    enc, Y = e.mask, e.Y
    ymin = np.where(enc, Y, _INF).min(axis=1)
    ymax = np.where(enc, Y, -_INF).max(axis=1)
    left = enc & (Y <= (ymin + side_band)[:, None])
    right = enc & (Y >= (ymax - side_band)[:, None])
    lines = []
    for side in (left, right):
        k, _, dist, n, ok = fit_lines(e.X, Y, side, min_side_points)
        lines.append((k, dist, n, ok))
    return _sides(e, ymin, ymax, left, right, *lines)


def _sides(e: Enclosed, ymin, ymax, left, right, line_l, line_r) -> Sides:
    """Sides from the extremes, the side masks and each side's line (slope, mean distance,
    point count, enough points)."""
    (k_l, v_l, n_l, ok_l), (k_r, v_r, n_r, ok_r) = line_l, line_r
    extent = np.where(e.count > 0, ymax - ymin, 0.0)
    variance = (v_l * n_l + v_r * n_r) / np.maximum(n_l + n_r, 1)
    sigma = np.abs(np.arctan(k_l)) + np.abs(np.arctan(k_r))
    return Sides(ymin, ymax, extent, left, right, k_l, k_r, n_l + n_r, ok_l & ok_r, variance,
                 v_l * n_l + v_r * n_r, sigma)


def contact_depth(e: Enclosed, s: Sides, contact_band: float, side_band: float, min_grasp_depth: float):
    """`contact_depth_numpy`, compiled (`_kernels.depth`) when built: the same bits."""
    if _compiled is None:
        return contact_depth_numpy(e, s, contact_band, side_band, min_grasp_depth)
    R = len(s.ymin)
    z_grasp, y_mid, steep = np.empty(R), np.empty(R), np.empty(R, bool)
    _compiled.depth(_f64(e.Y), _f64(e.Zr), _bools(e.mask), _bools(s.left), _bools(s.right), _f64(s.ymin), _f64(s.ymax),
                    _f64(s.extent), (float(contact_band), float(side_band), float(min_grasp_depth)), z_grasp, y_mid, steep)
    return z_grasp, y_mid, steep


def contact_depth_numpy(e: Enclosed, s: Sides, contact_band: float, side_band: float, min_grasp_depth: float):
    """Grasp depth above the C centre and whether a side runs back steeply.

    The contacts are the outermost points of each side (those within contact_band of the
    extreme, at least three). Where a side runs back steeply (its band spans more depth than
    width), the sensor has lost the grazing part and the back is unseen: the true contacts lie
    deeper, and the grasp goes half the object's width behind its front (the centre of a round
    cross-section) when that is deeper. Always at least min_grasp_depth behind the front (inside
    the surface noise)."""
    enc, Y, Zr = e.mask, e.Y, e.Zr
    with np.errstate(invalid="ignore"):  # C-shapes enclosing nothing (inf - inf) are rejected as empty
        y_mid = (s.ymin + s.ymax) / 2
    z_side = []
    for d in (np.where(enc, Y - s.ymin[:, None], _INF), np.where(enc, s.ymax[:, None] - Y, _INF)):
        third = np.partition(d, min(2, d.shape[1] - 1), axis=1)[:, min(2, d.shape[1] - 1)]
        m = d <= np.maximum(contact_band, third)[:, None]
        z_side.append((m * Zr).sum(axis=1) / np.maximum(m.sum(axis=1), 1))
    z_contacts = (z_side[0] + z_side[1]) / 2
    span = [np.where(side, Zr, -_INF).max(axis=1) - np.where(side, Zr, _INF).min(axis=1)
            for side in (s.left, s.right)]
    steep = np.maximum(span[0], span[1]) > side_band
    # the front: enclosed points about the middle, without those of a top face or rim seen
    # edge-on that run far back (kept within 2 side bands of the frontmost)
    front = enc & (np.abs(Y - y_mid[:, None]) <= side_band)
    front_max = np.where(front.any(axis=1), np.where(front, Zr, -_INF).max(axis=1),
                         np.where(enc, Zr, -_INF).max(axis=1))
    front &= Zr >= (front_max - 2 * side_band)[:, None]
    z_front = np.where(front.any(axis=1), (front * Zr).sum(axis=1) / np.maximum(front.sum(axis=1), 1), front_max)
    z_grasp = np.where(steep, np.minimum(z_contacts, z_front - s.extent / 2), z_contacts)
    return np.minimum(z_grasp, z_front - min_grasp_depth), y_mid, steep


def circle_sums(y, z, mask):
    """Per row over the masked (y, z) points: count, Σy, Σz, Σy², Σz², Σyz and Σ(y²+z²)·(y, z, 1),
    compiled (`_kernels.circle_sums`) when built, else in numpy: the same bits."""
    if _compiled is not None:
        sums = np.empty((len(mask), 9))
        _compiled.circle_sums(_f64(y), _f64(z), _bools(mask), sums)
        return tuple(sums.T)
    m = mask.astype(float)
    yy, zz = y * m, z * m
    rr = y * y + z * z
    return (m.sum(axis=1), yy.sum(axis=1), zz.sum(axis=1), (yy * y).sum(axis=1), (zz * z).sum(axis=1),
            (yy * z).sum(axis=1), (rr * yy).sum(axis=1), (rr * zz).sum(axis=1), (rr * m).sum(axis=1))


def fit_circles(y, z, mask):
    """Algebraic (Kåsa) least-squares circle per row through the masked (y, z) points:
    centre, radius and the mean distance of the points to the circle."""
    ones, sy, sz, syy, szz, syz, b0, b1, b2 = circle_sums(y, z, mask)
    b = np.stack([b0, b1, b2], axis=1)
    A = np.stack([np.stack([syy, syz, sy], 1), np.stack([syz, szz, sz], 1), np.stack([sy, sz, ones], 1)], 1)
    ok = ones >= 3
    A[~ok] = np.eye(3)
    with np.errstate(invalid="ignore"):
        try:
            sol = np.linalg.solve(A, b[..., None])[..., 0]
        except np.linalg.LinAlgError:
            sol = np.array([np.linalg.lstsq(Ai, bi, rcond=None)[0] for Ai, bi in zip(A, b)])
        cy, cz = sol[:, 0] / 2, sol[:, 1] / 2
        radius = np.sqrt(np.maximum(sol[:, 2] + cy * cy + cz * cz, 0.0))
        if _compiled is not None:
            resid = np.empty(len(ones))
            _compiled.circle_resid(_f64(y), _f64(z), _bools(mask), _f64(cy), _f64(cz), _f64(radius), resid)
        else:
            d = np.abs(np.sqrt((y - cy[:, None]) ** 2 + (z - cz[:, None]) ** 2) - radius[:, None])
            resid = (d * mask.astype(float)).sum(axis=1) / np.maximum(ones, 1)
    resid = np.where(ok & np.isfinite(resid), resid, np.inf)
    return cy, cz, radius, resid


def measure_contacts(c: CShape, cfg, gripper, e: Enclosed) -> Contacts:
    """Steps 7-8 for the rows of `e`: sides, σ and variance, the grasp depth (a round
    cross-section gives its centre and diameter directly, whatever the sensor lost at the
    grazing sides), the widths, and the first failed test of each row (0: passes)."""
    s = side_lines(e, cfg.side_band, cfg.min_side_points)
    z_grasp, y_mid, steep = contact_depth(e, s, cfg.contact_band, cfg.side_band, cfg.min_grasp_depth)
    cy, cz, radius, resid = fit_circles(e.Y, e.Zr, e.mask)
    extent = s.extent
    is_round = steep & (resid <= cfg.round_tolerance) & (radius < c.r1) & (2 * radius >= extent)
    z_grasp = np.where(is_round, cz, z_grasp)
    y_mid = np.where(is_round, cy, y_mid)
    extent = np.where(is_round, np.maximum(extent, 2 * radius), extent)
    width = np.minimum(extent + cfg.width_margin, gripper.max_opening)
    z_grasp = np.maximum(z_grasp, -c.tip_depth)  # never below the C's tips
    cw = closing_extent(e, z_grasp, extent, cfg.side_band)
    count = e.count
    reason = np.zeros(len(count), int)
    reason = np.where(count < cfg.min_enclosed, R["empty"], reason)
    reason = np.where((reason == 0) & (cw < gripper.min_opening), R["too_narrow"], reason)
    # the open fingers need width_margin of room over what they must clear (not in the thesis:
    # its C only has to hold the seen points, and the unseen side is often wider)
    reason = np.where((reason == 0) & (extent + cfg.width_margin > gripper.max_opening), R["too_wide"], reason)
    reason = np.where((reason == 0) & ~s.enough_points, R["few_side_points"], reason)
    reason = np.where((reason == 0) & (s.variance > cfg.variance_threshold), R["variance"], reason)
    reason = np.where((reason == 0) & (s.sigma > cfg.max_sigma), R["unbalanced"], reason)
    return Contacts(count, s, steep, is_round, resid, extent, width, cw, y_mid, z_grasp, reason)


def closing_extent(e: Enclosed, z_grasp: np.ndarray, extent: np.ndarray, side_band: float) -> np.ndarray:
    """The object's extent along the closing line at the grasp depth: what the fingers close on
    (must be >= min_opening); the whole enclosed extent is what the open gripper must clear."""
    band = e.mask & (np.abs(e.Zr - z_grasp[:, None]) <= side_band)
    nb = band.sum(axis=1)
    b_ext = np.where(band, e.Y, -_INF).max(axis=1) - np.where(band, e.Y, _INF).min(axis=1)
    return np.where(nb >= 2, b_ext, extent)
