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

from grasptool.perception.features import concave_hulls_2d

# Reasons a scan line / candidate is not accepted (stored per candidate as a small int).
ACCEPTED = 0
OUT_OF_RANGE = 1  # the line's leftmost-rightmost distance exceeds the grasp range (step 5)
BAND_UNFIT = 2  # the finger-wide band is not fully on the object or wider than the range
NO_SIDES = 3  # too few side points / crossings to fit the two grasp sides
SIDE_CURVED = 6  # a grasp side is not a line within the band (fit residual too large)
BELOW_TABLE = 7  # the open gripper would reach below the table plane
XOY_ANGLE = 4  # angle between the fitted sides above max_xoy_angle (step 6)
XOZ_DIFF = 5  # |Z1 - Z2| >= zdif_max (step 7)
# The order in which a candidate meets the checks; the table check (pca.reject_below_table)
# comes after the scan, on the candidates every scan check accepted.
CHECK_ORDER = (OUT_OF_RANGE, BAND_UNFIT, NO_SIDES, SIDE_CURVED, XOY_ANGLE, XOZ_DIFF, BELOW_TABLE)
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


def line_crossings(hull: np.ndarray, ys: np.ndarray, with_slopes: bool = False):
    """Leftmost and rightmost x where each line y = ys[i] crosses the closed polygon `hull`
    (nan where a line misses); half-open edge rule, so a vertex on a line counts once. With
    `with_slopes`, also |dx/dy| of the crossed edges. One view of `_crossings`."""
    left, right, sl, sr = (a[0] for a in _crossings(_padded_edges([np.asarray(hull, float)]), np.asarray(ys, float)))
    return (left, right, sl, sr) if with_slopes else (left, right)


def _window_sum(a: np.ndarray, h: int) -> np.ndarray:
    """Sum of a[i-h : i+h+1] along axis 0 for every i (clipped at the ends), via one
    cumulative sum."""
    a = np.asarray(a, dtype=np.float64)
    c = np.concatenate([np.zeros((1,) + a.shape[1:]), np.cumsum(a, axis=0)])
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
    return scan_views(local[:, 1], local[:, [0]], local[:, [2]], p)[0]


def _outline_subsets(y, X, cell):
    """Per view, the points holding a row's (height `cell`) leftmost/rightmost x or a
    column's lowest/highest y: the only points that can be on the outer outline. Returns
    (point index, view index) pairs, sorted by view. Bins are anchored at the centroid."""
    n, v = X.shape
    views = np.broadcast_to(np.arange(v), (n, v))
    rows = np.floor(y / cell).astype(np.int64)
    rows -= rows.min()
    n_rows = int(rows.max()) + 1
    flat = rows[:, None] * v + views
    lo = np.full(n_rows * v, np.inf)
    hi = np.full(n_rows * v, -np.inf)
    np.minimum.at(lo, flat.ravel(), X.ravel())
    np.maximum.at(hi, flat.ravel(), X.ravel())
    keep = (X == lo[flat]) | (X == hi[flat])
    cols = np.floor(X / cell).astype(np.int64)
    cols -= cols.min(axis=0)
    n_cols = int(cols.max()) + 1
    flat = views * n_cols + cols
    yy = np.broadcast_to(y[:, None], (n, v))
    lo = np.full(n_cols * v, np.inf)
    hi = np.full(n_cols * v, -np.inf)
    np.minimum.at(lo, flat.ravel(), yy.ravel())
    np.maximum.at(hi, flat.ravel(), yy.ravel())
    keep |= (yy == lo[flat]) | (yy == hi[flat])
    vi, pi = np.nonzero(keep.T)
    return pi, vi


def _padded_edges(hulls):
    """Edges of every view's hull as (V, E) arrays x0, y0, x1, y1; padding is nan (never crosses)."""
    e = max(len(h) for h in hulls)
    out = np.full((4, len(hulls), e), np.nan)
    for k, h in enumerate(hulls):  # one short copy per view
        out[0, k, : len(h)], out[1, k, : len(h)] = h[:, 0], h[:, 1]
        out[2, k, : len(h)], out[3, k, : len(h)] = np.roll(h[:, 0], -1), np.roll(h[:, 1], -1)
    return out


def _crossings(edges, ys):
    """(V, L) leftmost/rightmost crossings of lines ys with every view's hull and the |dx/dy|
    of the crossed edges; all views x lines x edges at once."""
    x0, y0, x1, y1 = (a[:, None, :] for a in edges)
    y = ys[None, :, None]
    with np.errstate(invalid="ignore", divide="ignore"):
        crosses = (y0 <= y) != (y1 <= y)
        crosses &= np.isfinite(y0)
        x_at = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
        slope = np.abs((x1 - x0) / (y1 - y0))
    xl = np.where(crosses, x_at, np.inf)
    xr = np.where(crosses, x_at, -np.inf)
    il, ir = xl.argmin(axis=2), xr.argmax(axis=2)
    left = np.take_along_axis(xl, il[..., None], 2)[..., 0]
    right = np.take_along_axis(xr, ir[..., None], 2)[..., 0]
    s = np.broadcast_to(slope, crosses.shape)
    sl = np.take_along_axis(s, il[..., None], 2)[..., 0]
    sr = np.take_along_axis(s, ir[..., None], 2)[..., 0]
    miss = ~crosses.any(axis=2)
    left[miss] = np.nan
    right[miss] = np.nan
    return left, right, sl, sr


def _binned(li, n_lines, weights=None):
    """Sum per (line, view) of `weights` (N,V) (count if None) for points on line li (N,V)."""
    v = li.shape[1]
    flat = (li * v + np.arange(v)).ravel()
    w = None if weights is None else weights.ravel()
    return np.bincount(flat, weights=w, minlength=n_lines * v).reshape(n_lines, v)


def scan_views(y: np.ndarray, X: np.ndarray, Z: np.ndarray, p: ScanParams,
               ratio: float | None = None) -> list[ScanResult | None]:
    """Steps 4-7 for V object frames that share the principal axis (the virtual viewpoints of
    3.5, or one view): `y` (N,) along the axis, `X`, `Z` (N,V) per view. Everything except
    the hulls (one batched shapely call) is computed for all views at once; arrays are
    (lines, views). Returns one ScanResult per view, None where the projection has no hull."""
    n_views = X.shape[1]
    pi, vi = _outline_subsets(y, X, p.hull_cell)
    hulls = concave_hulls_2d(np.c_[X[pi, vi], y[pi]], vi, n_views, p.hull_ratio if ratio is None else ratio)
    ok_views = [k for k, h in enumerate(hulls) if h is not None]
    if not ok_views:
        return [None] * n_views
    hull_list = [hulls[k] for k in ok_views]
    X, Z = X[:, ok_views], Z[:, ok_views]

    n_lo, ys = _scan_lines(hull_list, p.scan_step)
    if len(ys) == 0:
        return _spread([_empty(h) for h in hull_list], ok_views, n_views)
    lines = _line_crossings(hull_list, ys, p)
    sums = _line_sums(y, X, Z, n_lo, lines, p)
    band = _bands(lines, sums, p)
    status = _candidate_status(lines, band, p)
    results = [
        ScanResult(hull_list[k], ys, lines.left[:, k].copy(), lines.right[:, k].copy(), lines.zone[:, k].copy(),
                   status[:, k].copy(), band.x_center[:, k].copy(), band.width[:, k].copy(),
                   band.angle[:, k].copy(), band.side_rms[:, k].copy(), band.z1[:, k].copy(),
                   band.z2[:, k].copy(), band.dz[:, k].copy(), band.z_tip[:, k].copy())
        for k in range(len(ok_views))
    ]
    return _spread(results, ok_views, n_views)


def _scan_lines(hull_list: list[np.ndarray], dy: float) -> tuple[int, np.ndarray]:
    """Step 5: scan lines y = nΔy over the object's extent (grid anchored at the centroid);
    every view's hull spans the same y range, since the views share the axis. Returns the
    first line's n and the lines' y."""
    n_lo = int(np.ceil(min(h[:, 1].min() for h in hull_list) / dy))
    n_hi = int(np.floor(max(h[:, 1].max() for h in hull_list) / dy))
    return n_lo, np.arange(n_lo, max(n_hi, n_lo - 1) + 1) * dy


@dataclass
class _Lines:
    """Each scan line's crossings of each view's hull; arrays (lines, views)."""

    ys: np.ndarray  # (L,)
    left: np.ndarray  # leftmost crossing x (nan: the line misses the hull)
    right: np.ndarray
    valid: np.ndarray  # the line crosses the hull
    side_ok: np.ndarray  # both crossings on edges steep enough for a side contact
    in_range: np.ndarray  # the crossings at most the grasp range apart
    zone: np.ndarray  # graspable-zone index, -1 outside every zone


def _line_crossings(hull_list: list[np.ndarray], ys: np.ndarray, p: ScanParams) -> _Lines:
    nv = len(hull_list)
    left, right, slope_l, slope_r = (a.T for a in _crossings(_padded_edges(hull_list), ys))  # (L,V)
    valid = np.isfinite(left)
    # A side contact needs an outline edge closer to Y than max_side_slope allows; crossings
    # on flatter edges are the object's ends (caps, corners), where a finger would slip.
    with np.errstate(invalid="ignore"):
        side_ok = valid & (slope_l <= p.max_side_slope) & (slope_r <= p.max_side_slope)
        in_range = valid & (right - left <= p.grasp_range)
    starts = in_range & ~np.vstack([np.zeros((1, nv), bool), in_range[:-1]])
    zone = np.where(in_range, np.cumsum(starts, axis=0) - 1, -1)
    return _Lines(ys, left, right, valid, side_ok, in_range, zone)


@dataclass
class _LineSums:
    """Per scan line and view: the side points' counts and depth sums, the front depth, and
    the counts and depth sums of the line's outermost points; arrays (lines, views)."""

    cnt_l: np.ndarray
    cnt_r: np.ndarray
    sum_l: np.ndarray
    sum_r: np.ndarray
    z_front: np.ndarray  # the smallest depth on the line
    cnt_e: np.ndarray
    sum_e: np.ndarray


def _line_sums(y: np.ndarray, X: np.ndarray, Z: np.ndarray, n_lo: int, lines: _Lines,
               p: ScanParams) -> _LineSums:
    """Points to their nearest line; side points lie within side_tol of that line's crossings."""
    n_lines, nv = lines.left.shape
    li = np.rint(y / p.scan_step).astype(np.int64) - n_lo
    on = (li >= 0) & (li < n_lines)
    li, X, Z = li[on], X[on], Z[on]
    LI = np.broadcast_to(li[:, None], X.shape)
    cols = np.arange(nv)[None, :]
    rows_ = li[:, None]
    use = lines.valid[li]  # (N,V): the point's line crosses this view's hull
    is_left = use & (X <= lines.left[rows_, cols] + p.side_tol)
    is_right = use & (X >= lines.right[rows_, cols] - p.side_tol)
    cnt_l = _binned(LI, n_lines, is_left.astype(float))
    cnt_r = _binned(LI, n_lines, is_right.astype(float))
    sum_l = _binned(LI, n_lines, np.where(is_left, Z, 0.0))
    sum_r = _binned(LI, n_lines, np.where(is_right, Z, 0.0))
    flat = (LI * nv + cols).ravel()
    z_front = np.full(n_lines * nv, np.inf)
    np.minimum.at(z_front, flat, Z.ravel())
    z_front = z_front.reshape(n_lines, nv)
    # Depth of each line's outermost points: where the object is widest, i.e. where the
    # fingers' closing line should pass.
    lo = np.full(n_lines * nv, np.inf)
    hi = np.full(n_lines * nv, -np.inf)
    np.minimum.at(lo, flat, X.ravel())
    np.maximum.at(hi, flat, X.ravel())
    ext = (X == lo.reshape(n_lines, nv)[li]) | (X == hi.reshape(n_lines, nv)[li])
    cnt_e = _binned(LI, n_lines, ext.astype(float))
    sum_e = _binned(LI, n_lines, np.where(ext, Z, 0.0))
    return _LineSums(cnt_l, cnt_r, sum_l, sum_r, z_front, cnt_e, sum_e)


@dataclass
class _Bands:
    """Per candidate (a finger-wide band of lines around each line) and view: what steps 6 and
    7 measure; arrays (lines, views)."""

    fill: np.ndarray  # fraction of the band's lines with side contacts
    width: np.ndarray
    x_center: np.ndarray
    angle: np.ndarray
    side_rms: np.ndarray
    n_l: np.ndarray  # side points in the band, left and right
    n_r: np.ndarray
    z1: np.ndarray
    z2: np.ndarray
    dz: np.ndarray
    z_tip: np.ndarray


def _bands(lines: _Lines, sums: _LineSums, p: ScanParams) -> _Bands:
    dy = p.scan_step
    valid, left, right = lines.valid, lines.left, lines.right
    h = max(1, int(round(p.band_half / dy)))
    hp = max(h, int(round(p.palm_half / dy)))
    size = 2 * h + 1
    fill = _window_sum(lines.side_ok.astype(float), h) / size
    band_left = minimum_filter1d(np.where(valid, left, np.inf), size, axis=0, mode="constant", cval=np.inf)
    band_right = maximum_filter1d(np.where(valid, right, -np.inf), size, axis=0, mode="constant", cval=-np.inf)
    with np.errstate(invalid="ignore"):
        width = band_right - band_left
        x_center = 0.5 * (band_left + band_right)

    # Step 6: the two grasp sides as lines, their angle.
    ycol = np.broadcast_to(lines.ys[:, None], left.shape)
    k_l, rms_l = _side_fit(ycol, left, lines.side_ok, h)
    k_r, rms_r = _side_fit(ycol, right, lines.side_ok, h)
    angle = np.abs(np.arctan(k_l) - np.arctan(k_r))
    side_rms = np.maximum(rms_l, rms_r)

    # Step 7: mean depth of the left and right side points in the band.
    n_l, n_r = _window_sum(sums.cnt_l, h), _window_sum(sums.cnt_r, h)
    with np.errstate(divide="ignore", invalid="ignore"):
        z1 = _window_sum(sums.sum_l, h) / n_l
        z2 = _window_sum(sums.sum_r, h) / n_r
        dz = np.abs(z1 - z2)
        z_wide = _window_sum(sums.sum_e, h) / _window_sum(sums.cnt_e, h)
    # Fingertips a little past the depth of the widest section seen. Sensors lose the grazing
    # points near the true outline, so that depth lies in front of the real widest section;
    # the fingers may go deeper, but not past half the object's width behind its front (where a
    # round section is widest), and never so deep that the palm (behind the fingers) reaches
    # the front of the object within the palm's band.
    front_band = minimum_filter1d(sums.z_front, size, axis=0, mode="constant", cval=np.inf)
    front = minimum_filter1d(sums.z_front, 2 * hp + 1, axis=0, mode="constant", cval=np.inf)
    z_tip = np.minimum(np.minimum(z_wide + p.grasp_depth, front_band + 0.5 * width), front + p.finger_reach)
    return _Bands(fill, width, x_center, angle, side_rms, n_l, n_r, z1, z2, dz, z_tip)


def _candidate_status(lines: _Lines, band: _Bands, p: ScanParams) -> np.ndarray:
    """Each candidate's reason code (ACCEPTED or the first check it fails, in the thesis's order)."""
    status = np.full(lines.left.shape, ACCEPTED, dtype=np.int64)
    with np.errstate(invalid="ignore"):
        band_bad = (band.fill < p.min_band_fill) | ~(band.width <= p.grasp_range) | ~(band.width >= p.min_width)
        sides_bad = ~np.isfinite(band.angle) | (band.n_l < 1) | (band.n_r < 1)
        # a reason is kept only if no earlier step already rejected the candidate
        for bad, code in ((~lines.in_range, OUT_OF_RANGE), (band_bad, BAND_UNFIT), (sides_bad, NO_SIDES),
                          (~(band.side_rms <= p.max_side_rms), SIDE_CURVED), (band.angle > p.max_xoy_angle, XOY_ANGLE),
                          (~(band.dz < p.zdif_max), XOZ_DIFF)):
            status[(status == ACCEPTED) & bad] = code
    return status


def _empty(hull):
    e = np.zeros(0)
    return ScanResult(hull, e, e, e, np.zeros(0, np.int64), np.zeros(0, np.int64), e, e, e, e, e, e, e, e)


def _spread(results, ok_views, n_views):
    out: list = [None] * n_views
    for k, r in zip(ok_views, results):
        out[k] = r
    return out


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
