"""Steps 4-6 of the C-shape search: the C frames about each normal, the centre height (Eq 6.9),
the collision screen (Eq 6.1 and the approach corridor) and the table test.

Most C-shapes end here (a collision), so this is the hot loop of `cshape.plan`; the frames are
built for every normal in one vectorised pass. The screen itself runs compiled (`_kernels.c`,
one normal at a time) when that is built, else in numpy (`screen_normals_numpy`, vectorised
over a few normals x angles x the obstacle points near them); both give the same bits.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from grasptool.grasping.cshape.geometry import CShape

try:  # the compiled loops (_kernels.c, built by setup.py); without them the numpy forms run
    from grasptool.grasping.cshape import _kernels as _compiled
except ImportError:  # pragma: no cover - depends on the build
    _compiled = None

# inside_cshape's default tolerance: the point that defines the centre stays out of the ring
RING_TOL = 1e-9

# Rejection reasons, in the order the tests run (codes are stored per candidate).
REASONS = ("ok", "overhang", "collision", "collision_unseen", "table", "empty", "too_narrow",
           "few_side_points", "variance", "unbalanced", "gripper_collision", "too_wide")
R = {name: i for i, name in enumerate(REASONS)}


@dataclass(frozen=True)
class Frames:
    """C frames of M normals at K angles: `a` the first C axis (the local main axis projected
    ⟂ the normal), `b` = n × a, `x` the C axes rotated about n by δ_k, `y` the closing
    directions (z = the normal)."""

    a: np.ndarray  # (M, 3)
    b: np.ndarray  # (M, 3)
    x: np.ndarray  # (M, K, 3)
    y: np.ndarray  # (M, K, 3)


@dataclass(frozen=True)
class Screen:
    """Steps 5-6 for the K C-shapes about each of M normals."""

    zc: np.ndarray  # (M, K) centre height above the normal's point along n
    coll_visible: np.ndarray  # (M, K) object points inside C_c or its approach corridor
    coll_unseen: np.ndarray  # (M, K) manmade points inside it
    reason: np.ndarray  # (M, K) 0 or overhang / collision / collision_unseen


def frames(normals: np.ndarray, axes: np.ndarray, angles: np.ndarray) -> Frames:
    """The C frames of every normal (rows of `normals`, `axes`) at `angles` (K,): x rotated about
    n from the main axis (projected ⟂ n) by δ_k. Per row the same arithmetic as one normal at a
    time, so the frames do not depend on how many normals are built together."""
    n = np.asarray(normals, float)
    a = np.asarray(axes, float)
    a = a - n * (a * n).sum(axis=1)[:, None]
    na = np.linalg.norm(a, axis=1)
    for i in np.flatnonzero(na < 1e-9):  # main axis along the normal (degenerate): any perpendicular
        a[i] = np.cross(n[i], np.eye(3)[int(np.argmin(np.abs(n[i])))])
        na[i] = np.linalg.norm(a[i])
    a = a / na[:, None]
    b = np.column_stack([n[:, 1] * a[:, 2] - n[:, 2] * a[:, 1], n[:, 2] * a[:, 0] - n[:, 0] * a[:, 2],
                         n[:, 0] * a[:, 1] - n[:, 1] * a[:, 0]])
    ca, sa = np.cos(angles)[None, :, None], np.sin(angles)[None, :, None]
    A, B = a[:, None, :], b[:, None, :]
    return Frames(a, b, ca * A + sa * B, -sa * A + ca * B)


def compiled_screen() -> bool:
    """Whether the compiled loops (`_kernels.c`) are built: `screen_normals` and, in
    `contacts`, the enclosed points, side lines, contact depth and circle sums then run them."""
    return _compiled is not None


def screen_normals(c: CShape, obstacles: np.ndarray, n_visible: int, cos: np.ndarray, sin: np.ndarray,
                   p: np.ndarray, n: np.ndarray, a: np.ndarray, b: np.ndarray) -> Screen:
    """Steps 5-6 for the C-shapes about the M normals `n` (M, 3) at `p` (C axes at the angles with
    `cos`, `sin` (K,) from `a` towards `b`): centre heights zc (M, K), collision counts of the
    visible and manmade points (obstacles[:n_visible] are the visible ones), and the first
    reason (overhang, collision, collision_unseen) or 0.

    The compiled screen (`_kernels.c`) when it is built, else `screen_normals_numpy`: the same
    values, bit for bit (tests/test_cshape_kernels.py), in a fraction of the time."""
    if _compiled is None or len(obstacles) < 2:  # one point: numpy's projection takes another path
        return screen_normals_numpy(c, obstacles, n_visible, cos, sin, p, n, a, b)
    M, K = len(p), len(cos)
    zc = np.empty((M, K))
    coll_visible, coll_unseen = np.empty((M, K), np.int64), np.empty((M, K), np.int64)
    params = (c.w / 2, c.r1, c.r2, -c.r1 - c.tip_depth, (c.w / 2) ** 2 + c.r2**2, c.r1**2, c.r2**2,
              (c.r1 + RING_TOL) ** 2)
    f64 = lambda arr: np.ascontiguousarray(arr, dtype=float)  # noqa: E731
    _compiled.screen(f64(obstacles), int(n_visible), f64(cos), f64(sin), f64(p), f64(n), f64(a), f64(b), params,
                     zc, coll_visible, coll_unseen)
    return Screen(zc, coll_visible, coll_unseen, _reasons(c, zc, coll_visible, coll_unseen))


def _reasons(c: CShape, zc: np.ndarray, coll_visible: np.ndarray, coll_unseen: np.ndarray) -> np.ndarray:
    """The first failed test of steps 5-6 per C-shape: overhang, collision, collision_unseen, or 0."""
    reason = np.where(zc > c.r1, R["overhang"], 0)
    reason = np.where((reason == 0) & (coll_visible > 0), R["collision"], reason)
    return np.where((reason == 0) & (coll_unseen > 0), R["collision_unseen"], reason)


def screen_normals_numpy(c: CShape, obstacles: np.ndarray, n_visible: int, cos: np.ndarray, sin: np.ndarray,
                         p: np.ndarray, n: np.ndarray, a: np.ndarray, b: np.ndarray) -> Screen:
    """`screen_normals` in numpy. Steps 5-6 for the C-shapes about the M normals `n` (M, 3) at `p` (C axes at the angles with
    `cos`, `sin` (K,) from `a` towards `b`): centre heights zc (M, K), collision counts of the
    visible and manmade points (obstacles[:n_visible] are the visible ones), and the first
    reason (overhang, collision, collision_unseen) or 0.

    Vectorised over normals x angles x near points, as flat pairs: a handful of normals at a
    time costs less per normal than one (fewer numpy calls), many at a time more (the (M, N)
    temporaries leave the cache). Each value is computed as for one normal alone, so the result
    does not depend on how the normals are grouped."""
    M, N, K = len(p), len(obstacles), len(cos)
    # Only points that can touch a C of a normal or block its way in: within sqrt((w/2)² + r2²)
    # of the normal line, and not below the lowest C (its centre is at least -r1 along n: the
    # normal's own point). Everything above counts: the C comes in along -n.
    q = obstacles[None] - p[:, None]
    z = np.matmul(q, n[:, :, None])[..., 0]
    u = np.matmul(q, a[:, :, None])[..., 0]
    v = np.matmul(q, b[:, :, None])[..., 0]
    near = np.flatnonzero((z >= -c.r1 - c.tip_depth) & (u * u + v * v <= (c.w / 2) ** 2 + c.r2**2))
    normal = near // N  # (normal, point) pairs, in normal order
    point = near - normal * N
    u, v, z = u.ravel()[near], v.ravel()[near], z.ravel()[near]
    X = cos[:, None] * u + sin[:, None] * v
    # Work on the slab members only (|x| <= w/2, a fifth of the points or less) as flat
    # (angle, pair) entries in angle order, so that the candidate number k·M + m never decreases
    # and per-candidate results are reduced over runs / bincount.
    flat = np.flatnonzero(np.abs(X) <= c.w / 2)
    kk = flat // len(near)
    jj = flat - kk * len(near)
    cand = kk * M + normal[jj]
    y = -sin[kk] * u[jj] + cos[kk] * v[jj]
    zz = z[jj]
    ay = np.abs(y)
    # Step 5: Zc_max (as cshape.geometry.centre_height) over the points with |y| <= r1; the
    # normal's own point bounds it below by -r1.
    inner = ay <= c.r1
    zc = np.full(K * M, -c.r1)
    if len(cand):
        f = np.where(inner, zz - np.sqrt(np.maximum(c.r1**2 - y * y, 0.0)), -np.inf)
        counts = np.bincount(cand, minlength=K * M)
        has = np.flatnonzero(counts)  # cand never decreases: one run of entries per candidate
        zc[has] = np.maximum(zc[has], np.maximum.reduceat(f, (np.cumsum(counts) - counts)[has]))
    # Step 6: a slab point inside C_c (Eq 6.1), or in the path the C swept to get there, is a
    # collision. Only points at r1 < |y| <= r2 can be: one at |y| <= r1 is never above the inner
    # circle (zc is the maximum of Eq 6.9 over them) nor below the slot, one at |y| > r2 is
    # outside the ring and the corridor; so the test runs on that band alone, where Eq 6.1
    # (cshape.geometry.inside_cshape) is the ring r1 < ρ <= r2 and the corridor
    # (in_approach_path) is everything above the outer circle.
    band = np.flatnonzero(~inner & (ay <= c.r2))
    cb, yb = cand[band], y[band]
    zr = zz[band] - zc[cb]
    rho2 = yb * yb + zr * zr
    hit = (((rho2 > (c.r1 + RING_TOL) ** 2) & (rho2 <= c.r2**2))
           | (zr > np.sqrt(np.maximum(c.r2**2 - yb * yb, 0.0))))
    is_vis = point[jj[band]] < n_visible
    by_normal = lambda arr: arr.reshape(K, M).T  # noqa: E731 - candidate k·M + m -> [m, k]
    coll_visible = by_normal(np.bincount(cb[hit & is_vis], minlength=K * M))
    coll_unseen = by_normal(np.bincount(cb[hit & ~is_vis], minlength=K * M))
    zc = by_normal(zc)
    return Screen(zc, coll_visible, coll_unseen, _reasons(c, zc, coll_visible, coll_unseen))


def below_table(c: CShape, outline: np.ndarray, table, clearance: float, p: np.ndarray, n: np.ndarray,
                x: np.ndarray, y: np.ndarray, zc: np.ndarray) -> np.ndarray:
    """(M, K) True where the C about the normal n[m] (its outline at both ends of the slab,
    centred zc[m, k] above p[m] along n[m], axes x[m, k], closing y[m, k]) comes lower than
    `clearance` above the table."""
    hy = y @ table.normal  # (M, K)
    hx = np.abs(x @ table.normal) * c.w / 2
    hn = n @ table.normal  # (M,)
    base = table.height(p)[:, None] + zc * hn[:, None]
    ring = outline[:, 0] * hy[..., None] + outline[:, 1] * hn[:, None, None]
    return base - hx + ring.min(axis=-1) < clearance
