"""Scan-line grasp search in one object frame (thesis 3.2.2, steps 4-7).

Input: the cloud in an object frame (Y = principal axis, Z = approach, away from the camera).
The XOY projection gets a concave hull; horizontal scan lines y = nΔy meet every hull edge at
once (an L×E array), giving each line's leftmost and rightmost crossing. A grasp candidate is
a band of lines as wide as the finger; its two grasp sides are fitted by least squares (Eq 3.5,
as x = k·y + b because the sides run along Y), the angle between the two lines is the XOY
force-balance measure, and the mean depths Z1, Z2 of the side points give the XOZ check.
Every per-band quantity comes from cumulative sums or 1-D min/max filters over the lines, so
nothing loops over lines, candidates or points in Python.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import maximum_filter1d, minimum_filter1d

from grasptool.perception.features import concave_hull_2d

# Reasons a scan line / candidate is not accepted (stored per candidate as a small int).
ACCEPTED = 0
OUT_OF_RANGE = 1  # the line's leftmost-rightmost distance exceeds the grasp range (step 5)
BAND_UNFIT = 2  # the finger-wide band is not fully on the object or wider than the range
NO_SIDES = 3  # too few side points / crossings to fit the two grasp sides
SIDE_CURVED = 6  # a grasp side is not a line within the band (fit residual too large)
BELOW_TABLE = 7  # the open gripper would reach below the table plane
XOY_ANGLE = 4  # angle between the fitted sides above max_xoy_angle (step 6)
XOZ_DIFF = 5  # |Z1 - Z2| >= zdif_max (step 7)
REASONS = {
    ACCEPTED: "accepted",
    OUT_OF_RANGE: "out_of_grasp_range",
    BAND_UNFIT: "band_not_on_object_or_too_wide",
    NO_SIDES: "too_few_side_points",
    SIDE_CURVED: "side_not_straight",
    BELOW_TABLE: "gripper_below_table",
    XOY_ANGLE: "xoy_angle_too_large",
    XOZ_DIFF: "xoz_height_difference_too_large",
}


@dataclass(frozen=True)
class ScanParams:
    """Everything the scan needs, in metres/radians (built from the config and the gripper)."""

    scan_step: float
    hull_ratio: float
    hull_cell: float
    side_tol: float
    band_half: float  # half the finger width along Y
    palm_half: float  # half the palm height along Y (for the palm-collision depth limit)
    min_band_fill: float
    grasp_range: float  # largest object width the open fingers clear
    min_width: float
    zdif_max: float
    max_xoy_angle: float
    max_side_rms: float
    max_side_slope: float
    grasp_depth: float
    finger_reach: float  # finger depth minus clearance: how far past the front the tips may go


@dataclass
class ScanResult:
    hull: np.ndarray  # (H,2) ordered hull of the XOY projection
    ys: np.ndarray  # (L,) scan-line y values
    left: np.ndarray  # (L,) leftmost crossing x (nan when the line misses the hull)
    right: np.ndarray  # (L,) rightmost crossing x
    zone: np.ndarray  # (L,) graspable-zone index of each line, -1 outside every zone
    # Per candidate (one per line; use `status == ACCEPTED` to pick the usable ones):
    status: np.ndarray  # (L,) int reason code
    x_center: np.ndarray
    width: np.ndarray  # object width across the band (m)
    angle: np.ndarray  # XOY angle between the two fitted sides (rad)
    side_rms: np.ndarray  # larger RMS residual of the two side fits (m)
    z1: np.ndarray
    z2: np.ndarray
    dz: np.ndarray  # |Z1 - Z2| (m)
    z_tip: np.ndarray  # fingertip depth (object-frame z) of the grasp

    @property
    def accepted(self) -> np.ndarray:
        return np.flatnonzero(self.status == ACCEPTED)


def silhouette_subset(xy: np.ndarray, cell: float) -> np.ndarray:
    """Indices of the points that can lie on the outline of the 2-D projection: per row of
    height `cell` the leftmost and rightmost point, per column the lowest and highest.

    Interior points never touch the outer outline the scan lines look for, so the hull is
    computed on a few hundred points instead of tens of thousands. Bins are anchored at the
    origin (the centroid), so mirroring the cloud mirrors the subset."""
    keep = _row_extremes(xy[:, 1], xy[:, 0], cell) | _row_extremes(xy[:, 0], xy[:, 1], cell)
    return np.flatnonzero(keep)


def _row_extremes(key: np.ndarray, val: np.ndarray, cell: float) -> np.ndarray:
    """Mask of the points holding the smallest or largest `val` of their `key` bin (O(N))."""
    rows = np.floor(key / cell).astype(np.int64)
    rows -= rows.min()
    n = int(rows.max()) + 1
    lo = np.full(n, np.inf)
    hi = np.full(n, -np.inf)
    np.minimum.at(lo, rows, val)
    np.maximum.at(hi, rows, val)
    return (val == lo[rows]) | (val == hi[rows])


def line_crossings(hull: np.ndarray, ys: np.ndarray, with_slopes: bool = False):
    """Leftmost and rightmost x where each line y = ys[i] crosses the closed polygon `hull`
    (all lines against all edges at once; nan where a line misses). Half-open edge rule, so a
    vertex on a line counts once. With `with_slopes`, also |dx/dy| of the crossed edges."""
    x0, y0 = hull[:, 0], hull[:, 1]
    x1, y1 = np.roll(x0, -1), np.roll(y0, -1)
    y = ys[:, None]
    crosses = (y0 <= y) != (y1 <= y)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_at = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
    xl = np.where(crosses, x_at, np.inf)
    xr = np.where(crosses, x_at, -np.inf)
    il, ir = xl.argmin(axis=1), xr.argmax(axis=1)
    rows = np.arange(len(ys))
    left, right = xl[rows, il], xr[rows, ir]
    miss = ~crosses.any(axis=1)
    left[miss] = np.nan
    right[miss] = np.nan
    if not with_slopes:
        return left, right
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = np.abs((x1 - x0) / (y1 - y0))
    return left, right, slope[il], slope[ir]


def _window_sum(a: np.ndarray, h: int) -> np.ndarray:
    """Sum of a[i-h : i+h+1] for every i (clipped at the ends), via one cumulative sum."""
    c = np.concatenate([[0.0], np.cumsum(a, dtype=np.float64)])
    i = np.arange(len(a))
    return c[np.minimum(i + h + 1, len(a))] - c[np.maximum(i - h, 0)]


def _side_fit(ys, xs, valid, h):
    """Least-squares line x = k·y + b over each band (Eq 3.5 with x and y swapped, since the
    sides run along Y), from windowed sums. Returns the slope k and the RMS residual (m);
    nan where fewer than 3 lines are valid."""
    v = valid.astype(float)
    yv = np.where(valid, ys, 0.0)
    xv = np.where(valid, xs, 0.0)
    n = _window_sum(v, h)
    sy, sx = _window_sum(yv, h), _window_sum(xv, h)
    syy, sxy, sxx = _window_sum(yv * yv, h), _window_sum(xv * yv, h), _window_sum(xv * xv, h)
    with np.errstate(divide="ignore", invalid="ignore"):
        cyy = syy - sy * sy / n
        cxy = sxy - sx * sy / n
        cxx = sxx - sx * sx / n
        k = cxy / cyy
        rms = np.sqrt(np.maximum(cxx - k * cxy, 0.0) / n)
    ok = (n >= 3) & (cyy > 1e-12 * np.maximum(syy, 1e-30))
    return np.where(ok, k, np.nan), np.where(ok, rms, np.nan)


def scan_view(local: np.ndarray, p: ScanParams) -> ScanResult:
    """Steps 4-7 on the cloud `local` (N,3) given in an object frame."""
    xy = local[:, :2]
    z = local[:, 2]
    hull = concave_hull_2d(xy[silhouette_subset(xy, p.hull_cell)], p.hull_ratio)

    # Step 5: scan lines y = nΔy over the hull's extent (grid anchored at the centroid).
    dy = p.scan_step
    n_lo = int(np.ceil(hull[:, 1].min() / dy))
    n_hi = int(np.floor(hull[:, 1].max() / dy))
    ys = np.arange(n_lo, max(n_hi, n_lo - 1) + 1) * dy
    n_lines = len(ys)
    left, right, slope_l, slope_r = line_crossings(hull, ys, with_slopes=True)
    valid = np.isfinite(left)
    # A side contact needs an outline edge closer to Y than max_side_slope allows; crossings
    # on flatter edges are the object's ends (caps, corners), where a finger would slip.
    with np.errstate(invalid="ignore"):
        side_ok = valid & (slope_l <= p.max_side_slope) & (slope_r <= p.max_side_slope)
    line_width = right - left
    in_range = valid & (line_width <= p.grasp_range)
    starts = in_range & ~np.r_[False, in_range[:-1]]
    zone = np.where(in_range, np.cumsum(starts) - 1, -1)

    # Points to their nearest line; side points lie within side_tol of that line's crossings.
    li = np.rint(local[:, 1] / dy).astype(np.int64) - n_lo
    on = (li >= 0) & (li < n_lines)
    li_on = li[on]
    ok_line = valid[li_on]
    li_on, x_on, z_on = li_on[ok_line], xy[on, 0][ok_line], z[on][ok_line]
    is_left = x_on <= left[li_on] + p.side_tol
    is_right = x_on >= right[li_on] - p.side_tol
    cnt_l = np.bincount(li_on[is_left], minlength=n_lines).astype(float)
    cnt_r = np.bincount(li_on[is_right], minlength=n_lines).astype(float)
    sum_l = np.bincount(li_on[is_left], weights=z_on[is_left], minlength=n_lines)
    sum_r = np.bincount(li_on[is_right], weights=z_on[is_right], minlength=n_lines)
    z_front = np.full(n_lines, np.inf)
    np.minimum.at(z_front, li_on, z_on)
    # Depth of each line's outermost points: where the object is widest, i.e. where the
    # fingers' closing line should pass.
    lo = np.full(n_lines, np.inf)
    hi = np.full(n_lines, -np.inf)
    np.minimum.at(lo, li_on, x_on)
    np.maximum.at(hi, li_on, x_on)
    ext = (x_on == lo[li_on]) | (x_on == hi[li_on])
    cnt_e = np.bincount(li_on[ext], minlength=n_lines).astype(float)
    sum_e = np.bincount(li_on[ext], weights=z_on[ext], minlength=n_lines)

    # Bands: finger-wide windows of lines around each line.
    h = max(1, int(round(p.band_half / dy)))
    hp = max(h, int(round(p.palm_half / dy)))
    size = 2 * h + 1
    fill = _window_sum(side_ok.astype(float), h) / size
    band_left = minimum_filter1d(np.where(valid, left, np.inf), size, mode="constant", cval=np.inf)
    band_right = maximum_filter1d(np.where(valid, right, -np.inf), size, mode="constant", cval=-np.inf)
    with np.errstate(invalid="ignore"):
        width = band_right - band_left
    x_center = 0.5 * (band_left + band_right)

    # Step 6: the two grasp sides as lines, their angle.
    k_l, rms_l = _side_fit(ys, left, side_ok, h)
    k_r, rms_r = _side_fit(ys, right, side_ok, h)
    angle = np.abs(np.arctan(k_l) - np.arctan(k_r))
    side_rms = np.maximum(rms_l, rms_r)

    # Step 7: mean depth of the left and right side points in the band.
    n_l, n_r = _window_sum(cnt_l, h), _window_sum(cnt_r, h)
    with np.errstate(divide="ignore", invalid="ignore"):
        z1 = _window_sum(sum_l, h) / n_l
        z2 = _window_sum(sum_r, h) / n_r
    dz = np.abs(z1 - z2)
    # Fingertips a little past the depth of the widest section, but never so deep that the
    # palm (behind the fingers) reaches the front of the object within the palm's band.
    front = minimum_filter1d(z_front, 2 * hp + 1, mode="constant", cval=np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        z_wide = _window_sum(sum_e, h) / _window_sum(cnt_e, h)
    z_tip = np.minimum(z_wide + p.grasp_depth, front + p.finger_reach)

    status = np.full(n_lines, ACCEPTED, dtype=np.int64)
    with np.errstate(invalid="ignore"):
        band_bad = (fill < p.min_band_fill) | ~(width <= p.grasp_range) | ~(width >= p.min_width)
        sides_bad = ~np.isfinite(angle) | (n_l < 1) | (n_r < 1)
        # a reason is kept only if no earlier step already rejected the candidate
        status[(status == ACCEPTED) & ~in_range] = OUT_OF_RANGE
        status[(status == ACCEPTED) & band_bad] = BAND_UNFIT
        status[(status == ACCEPTED) & sides_bad] = NO_SIDES
        status[(status == ACCEPTED) & ~(side_rms <= p.max_side_rms)] = SIDE_CURVED
        status[(status == ACCEPTED) & (angle > p.max_xoy_angle)] = XOY_ANGLE
        status[(status == ACCEPTED) & ~(dz < p.zdif_max)] = XOZ_DIFF
    return ScanResult(hull, ys, left, right, zone, status, x_center, width, angle, side_rms, z1, z2, dz, z_tip)


def rank_candidates(scan: ScanResult, angle_tie: float) -> np.ndarray:
    """Accepted candidates, best first: smallest XOY angle; angles within `angle_tie` of each
    other count as equal and then the band nearest the centroid wins (less gravity torque),
    then the smaller ΔZ."""
    idx = scan.accepted
    if len(idx) == 0:
        return idx
    a = scan.angle[idx]
    bucket = np.floor((a - a.min()) / max(angle_tie, 1e-12))
    y = scan.ys[idx]
    order = np.lexsort((y, scan.dz[idx], np.round(np.abs(y), 9), bucket))
    return idx[order]
