"""Fast C-shape grasping for unknown objects (thesis chapter 6.2, steps 2-8).

`plan(cloud, gripper, cfg)`:
  step 2-3  normals by local PCA towards the viewpoint (Eq 6.5), at a KD-tree down-sampled set
            of points (the nearest cloud point to each voxel centre), with their local main axis;
  step 4    the manmade unseen part (Eq 6.8, cshape_unseen.py); per normal, C-shapes rotated
            about the normal by k·δ, the first C axis along the local principal axis;
  step 5    C centre from the YOZ projection (Eq 6.9);
  step 6    collision: no cloud or manmade point of the slab |x| <= w/2 inside C_c (Eq 6.1),
            no C-shape corner below the table;
  step 7    local variance of the two grasp sides below a threshold;
  step 8    force balance σ = |atan kθ| + |atan kξ| (smaller = sides more parallel, see
            docs/cshape.md on the thesis's wording), then the gripper's palm/finger boxes at the
            emitted pose must be free of cloud, manmade points and table.
mode "first": normals in a seeded random order until one yields a grasp (the thesis's search);
mode "best": every normal, all passing candidates ranked by σ (rank "sigma"), by the lever of
the object's weight about the closing line (rank "gravity", not in the thesis), or by σ among
the `gravity_shortlist` most central (rank "gravity-sigma", not in the thesis).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from grasptool.cloud import Cloud
from grasptool.errors import InputError
from grasptool.grasping.cshape_config import CShapeConfig, load_config  # noqa: F401 - the algorithm's config entry point
from grasptool.grasping.cshape_geometry import CShape, fit_lines, in_approach_path, inside_cshape, outline
from grasptool.grasping.cshape_table import Table, find_table
from grasptool.grasping.cshape_unseen import manmade_unseen, view_basis
from grasptool.grasping.cshape_ranker import load_model, reorder
from grasptool.grasping.pinch_statics import pinch_levers
from grasptool.grasping.types import Grasp, GraspResult, Gripper, lowest_on_approach
from grasptool.perception.features import local_pca
from grasptool.geometry.voxels import voxel_downsample

ALGORITHM = "cshape"

# Rejection reasons, in the order the tests run (codes are stored per candidate).
REASONS = ("ok", "overhang", "collision", "collision_unseen", "table", "empty", "too_narrow",
           "few_side_points", "variance", "unbalanced", "gripper_collision", "too_wide")
R = {name: i for i, name in enumerate(REASONS)}

__all__ = ["plan", "CShapeConfig", "CShape", "REASONS", "downsampled_normals", "voxel_representatives",
           "Scene", "prepare", "evaluate_normal"]


@dataclass
class Scene:
    """Everything the per-normal search needs, computed once per cloud."""

    c: CShape
    gripper: Gripper
    cfg: CShapeConfig
    points: np.ndarray  # object points (table removed)
    tree: cKDTree  # over `points`
    geometry: np.ndarray  # object points for steps 7-8 (one per geometry_voxel)
    obstacles: np.ndarray  # collision cloud: down-sampled object points, then manmade points
    n_visible: int  # obstacles[:n_visible] are object points
    obstacle_tree: cKDTree
    table: Table | None
    angles: np.ndarray  # (K,) δ multiples
    cos: np.ndarray  # cos/sin of the angles
    sin: np.ndarray
    outline: np.ndarray  # (P, 2) C outline (y, z) about its centre
    # points of other objects of the scene (grasptool grasp): the open gripper, swept along its
    # approach, must hold none of them
    neighbours: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))


def voxel_representatives(points: np.ndarray, voxel: float) -> np.ndarray:
    """Sorted indices of one point per voxel, the one nearest its voxel's centroid (step 3:
    the nearest cloud point to each down-sampled point); ties are invariant under rigid motion."""
    return voxel_downsample(points, voxel)


def downsampled_normals(points: np.ndarray, viewpoint: np.ndarray, voxel: float, k: int,
                        tree: cKDTree | None = None, axis_k: int = 64, grid_points: np.ndarray | None = None,
                        sign_ref: np.ndarray | None = None):
    """Steps 2-3: indices of the down-sampled points, their normals (towards the viewpoint) and
    local main axes. The thesis computes every normal and then looks up the one of the nearest
    cloud point to each down-sampled point; computing the normal only at those points gives the
    same normals for a fraction of the work."""
    tree = tree or cKDTree(points)
    sel = voxel_representatives(points if grid_points is None else grid_points, voxel)
    k = int(min(k, len(points)))
    _, nb = tree.query(points[sel], k=k)
    _, vecs = local_pca(points, nb.reshape(len(sel), k))
    normals = vecs[:, :, 0]
    flip = np.einsum("ij,ij->i", normals, viewpoint - points[sel]) < 0
    normals[flip] *= -1
    # The first C axis: the principal axis of a wider neighbourhood (the local shape, not the
    # sensor's sampling pattern that dominates a 16-point neighbourhood).
    ka = int(min(axis_k, len(points)))
    _, nb = tree.query(points[sel], k=ka)
    _, avecs = local_pca(points, nb.reshape(len(sel), ka))
    axes = avecs[:, :, 2]
    if sign_ref is not None:  # eigenvector signs are arbitrary: fix them by a frame that moves
        axes[axes @ sign_ref < 0] *= -1  # with the cloud
    return sel, normals, axes


def prepare(cloud: Cloud, gripper: Gripper, cfg: CShapeConfig, timing: dict, features: dict):
    """Table, normals, manmade part and collision cloud (stages timed into `timing`)."""
    rng = np.random.default_rng(cfg.seed)
    t = time.perf_counter()
    table, keep = find_table(cloud.points, cloud.viewpoint, cloud.frame, cfg.table, rng)
    points = cloud.points[keep]
    timing["table"] = time.perf_counter() - t
    if len(points) < max(cfg.normal_k, cfg.min_enclosed):
        return None, None, f"too few object points ({len(points)}) for the C-shape search"
    features["cloud"] = points
    if table is not None:
        features["table"] = table.as_list()

    t = time.perf_counter()
    tree = cKDTree(points)
    # voxel grids are laid out in a frame that moves with the cloud and the viewpoint
    basis = view_basis(points, cloud.viewpoint)
    local = (points - points.mean(axis=0)) @ basis.T
    sel, normals, axes = downsampled_normals(points, cloud.viewpoint, cfg.normal_voxel, cfg.normal_k, tree,
                                              cfg.axis_k, local, basis[0] + 0.5 * basis[1])
    timing["normals"] = time.perf_counter() - t
    features["normals"] = {"points": points[sel], "normals": normals}

    t = time.perf_counter()
    if cfg.unseen.enabled:
        extent = float(np.max(np.ptp(points, axis=0)))
        depth = cfg.unseen.depth if cfg.unseen.depth is not None else min(extent, cfg.unseen.max_depth)
        unseen = manmade_unseen(points, cloud.viewpoint, cfg.unseen.pixel, depth, cfg.unseen.step)
        manmade = unseen.points
        if table is not None and len(manmade):  # the table is solid: nothing hidden below it
            manmade = manmade[table.height(manmade) > 0]
        features["unseen"] = manmade
        features["boundary"] = points[unseen.boundary]
    else:
        manmade = np.zeros((0, 3))
    timing["unseen"] = time.perf_counter() - t

    t = time.perf_counter()
    visible = points[voxel_representatives(local, cfg.collision_voxel)]
    obstacles = np.vstack([visible, manmade])
    c = CShape.from_gripper(gripper)
    # The C is symmetric under a half turn about the normal: angles in [0, π) suffice.
    k_angles = max(1, int(round(np.pi / np.radians(cfg.delta_deg))))
    angles = np.arange(k_angles) * np.radians(cfg.delta_deg)
    geometry = points[voxel_representatives(local, cfg.geometry_voxel)]
    scene = Scene(c, gripper, cfg, points, tree, geometry, obstacles, len(visible), cKDTree(obstacles), table,
                  angles, np.cos(angles), np.sin(angles), outline(c))
    timing["collision_cloud"] = time.perf_counter() - t
    return scene, (sel, normals, axes), None


def _cross(p, q):
    """3-vector cross product (np.cross is slow for single vectors)."""
    return np.array([p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0]])


def _frame(n: np.ndarray, a: np.ndarray, angles: np.ndarray):
    """C axes per angle: x rotated about n from the main axis a (projected ⟂ n) by δ_k."""
    a = a - n * np.dot(a, n)
    na = np.linalg.norm(a)
    if na < 1e-9:  # main axis along the normal (degenerate): any perpendicular
        a = np.cross(n, np.eye(3)[int(np.argmin(np.abs(n)))])
        na = np.linalg.norm(a)
    a = a / na
    b = _cross(n, a)
    ca, sa = np.cos(angles)[:, None], np.sin(angles)[:, None]
    return a, b, ca * a + sa * b, -sa * a + ca * b  # a, b, x_k (K,3), y_k (K,3)


def evaluate_normal(scene: Scene, p: np.ndarray, n: np.ndarray, a: np.ndarray) -> dict:
    """Steps 4-8 for every C-shape about one normal, vectorised over angles x points.

    Returns per-angle arrays: reason code, centre height zc, closing/axis directions, and for
    passing ones the grasp position, width, σ, variance and counts."""
    c, cfg = scene.c, scene.cfg
    K = len(scene.angles)
    a, b, xk, yk = _frame(n, a, scene.angles)
    out = {"reason": np.zeros(K, int), "zc": np.full(K, np.nan), "x": xk, "y": yk, "n": n, "p": p,
           "delta": scene.angles.copy(), "coll_visible": np.zeros(K, int),
           "coll_unseen": np.zeros(K, int)}

    # Only points that can touch a C of this normal or block its way in: within
    # sqrt((w/2)² + r2²) of the normal line, and not below the lowest C (its centre is at least
    # -r1 along n: the normal's own point). Everything above counts: the C comes in along -n.
    q = scene.obstacles - p
    z = q @ n
    u, v = q @ a, q @ b
    near = (z >= -c.r1 - c.tip_depth) & (u * u + v * v <= (c.w / 2) ** 2 + c.r2**2)
    idx = np.flatnonzero(near)
    u, v, z = u[idx], v[idx], z[idx]
    X = scene.cos[:, None] * u + scene.sin[:, None] * v
    # Work on the slab members only (|x| <= w/2, a fifth of the points or less), as flat
    # (angle, point) pairs; per-angle results are reduced with ufunc.at / bincount.
    kk, jj = np.nonzero(np.abs(X) <= c.w / 2)
    y = -scene.sin[kk] * u[jj] + scene.cos[kk] * v[jj]
    zz = z[jj]
    # Step 5: Zc_max (as cshape_geometry.centre_height); the normal's own point bounds it below
    # by -r1.
    f = np.where(np.abs(y) <= c.r1, zz - np.sqrt(np.maximum(c.r1**2 - y * y, 0.0)), -np.inf)
    zc = np.full(K, -c.r1)
    np.maximum.at(zc, kk, f)
    out["zc"] = zc
    reason = np.where(zc > c.r1, R["overhang"], 0)

    # Step 6: any slab point inside C_c (Eq 6.1), or in the path the C swept to get there, is a
    # collision.
    hit = inside_cshape(y, zz, np.zeros_like(y), c, zc[kk]) | in_approach_path(y, zz, np.zeros_like(y), c, zc[kk])
    is_vis = idx[jj] < scene.n_visible
    out["coll_visible"] = np.bincount(kk[hit & is_vis], minlength=K)
    out["coll_unseen"] = np.bincount(kk[hit & ~is_vis], minlength=K)
    reason = np.where((reason == 0) & (out["coll_visible"] > 0), R["collision"], reason)
    reason = np.where((reason == 0) & (out["coll_unseen"] > 0), R["collision_unseen"], reason)

    if scene.table is not None:
        # lowest point of the C (its outline at both ends of the slab) above the table
        ol = scene.outline  # (P, 2): y, z about the centre
        hy = yk @ scene.table.normal  # (K,)
        hx = np.abs(xk @ scene.table.normal) * c.w / 2
        hn = float(n @ scene.table.normal)
        base = scene.table.height(p[None])[0] + zc * hn
        low = base - hx + (ol[:, 0][None, :] * hy[:, None] + ol[:, 1][None, :] * hn).min(axis=1)
        reason = np.where((reason == 0) & (low < cfg.table.clearance), R["table"], reason)

    alive = np.flatnonzero(reason == 0)
    out["reason"] = reason
    if len(alive):
        _grasp_geometry(scene, out, alive, p, n, a, b)
    return out


def _grasp_geometry(scene: Scene, out: dict, alive: np.ndarray, p, n, a, b):
    """Steps 7-8 and the emitted pose, on the object cloud (one point per geometry_voxel), for
    the collision-free angles."""
    c, cfg, g = scene.c, scene.cfg, scene.gripper
    h = c.tip_depth
    ang = scene.angles[alive]
    zc = out["zc"][alive]
    q = scene.geometry - p
    z = q @ n
    u, v = q @ a, q @ b
    near = (z >= zc.min() - h) & (z <= zc.max() + c.r1) & (u * u + v * v <= (c.w / 2) ** 2 + c.r1**2)
    u, v, z = u[near], v[near], z[near]
    ca, sa = np.cos(ang)[:, None], np.sin(ang)[:, None]
    X = ca * u + sa * v
    Y = -sa * u + ca * v
    Zr = z[None, :] - zc[:, None]  # height above the C centre
    enc = (np.abs(X) <= c.w / 2) & (np.abs(Y) < c.r1) & (Zr >= -h) & (Zr <= c.r1)
    X, Y, Zr, enc = _compact(enc, X, Y, Zr)
    count = enc.sum(axis=1)
    inf = np.inf
    ymin = np.where(enc, Y, inf).min(axis=1)
    ymax = np.where(enc, Y, -inf).max(axis=1)
    extent = np.where(count > 0, ymax - ymin, 0.0)
    width = np.minimum(extent + cfg.width_margin, g.max_opening)
    left = enc & (Y <= (ymin + cfg.side_band)[:, None])
    right = enc & (Y >= (ymax - cfg.side_band)[:, None])
    k_l, _, v_l, n_l, ok_l = fit_lines(X, Y, left, cfg.min_side_points)
    k_r, _, v_r, n_r, ok_r = fit_lines(X, Y, right, cfg.min_side_points)
    variance = (v_l * n_l + v_r * n_r) / np.maximum(n_l + n_r, 1)
    sigma = np.abs(np.arctan(k_l)) + np.abs(np.arctan(k_r))

    # Grasp depth. The contacts are the outermost points of each side (those within
    # contact_band of the extreme, at least three). Where a side runs back steeply (its band
    # spans more depth than width), the sensor has lost the grazing part and the back is unseen:
    # the true contacts lie deeper, and the grasp goes half the object's width behind its front
    # (the centre of a round cross-section) when that is deeper. Always at least min_grasp_depth
    # behind the front (inside the surface noise), never below the C's tips.
    with np.errstate(invalid="ignore"):  # C-shapes enclosing nothing (inf - inf) are rejected as empty below
        y_mid = (ymin + ymax) / 2
    d_l = np.where(enc, Y - ymin[:, None], inf)
    d_r = np.where(enc, ymax[:, None] - Y, inf)
    z_side = []
    for d in (d_l, d_r):
        third = np.partition(d, min(2, d.shape[1] - 1), axis=1)[:, min(2, d.shape[1] - 1)]
        m = d <= np.maximum(cfg.contact_band, third)[:, None]
        z_side.append((m * Zr).sum(axis=1) / np.maximum(m.sum(axis=1), 1))
    z_contacts = (z_side[0] + z_side[1]) / 2
    span = []
    for side in (left, right):
        span.append(np.where(side, Zr, -inf).max(axis=1) - np.where(side, Zr, inf).min(axis=1))
    steep = np.maximum(span[0], span[1]) > cfg.side_band
    # the front: enclosed points about the middle, without those of a top face or rim seen
    # edge-on that run far back (kept within 2 side bands of the frontmost)
    front = enc & (np.abs(Y - y_mid[:, None]) <= cfg.side_band)
    front_max = np.where(front.any(axis=1), np.where(front, Zr, -inf).max(axis=1), np.where(enc, Zr, -inf).max(axis=1))
    front &= Zr >= (front_max - 2 * cfg.side_band)[:, None]
    z_front = np.where(front.any(axis=1), (front * Zr).sum(axis=1) / np.maximum(front.sum(axis=1), 1), front_max)
    z_grasp = np.where(steep, np.minimum(z_contacts, z_front - extent / 2), z_contacts)
    z_grasp = np.minimum(z_grasp, z_front - cfg.min_grasp_depth)
    # A round cross-section (a circle fits the enclosed points in YOZ within round_tolerance)
    # gives its centre and diameter directly, whatever the sensor lost at the grazing sides.
    cy, cz, radius, resid = _fit_circles(Y, Zr, enc)
    is_round = steep & (resid <= cfg.round_tolerance) & (radius < c.r1) & (2 * radius >= extent)
    z_grasp = np.where(is_round, cz, z_grasp)
    y_mid = np.where(is_round, cy, y_mid)
    extent = np.where(is_round, np.maximum(extent, 2 * radius), extent)
    width = np.minimum(extent + cfg.width_margin, g.max_opening)
    z_grasp = np.maximum(z_grasp, -h)
    # The object's extent along the closing line at the grasp depth: what the fingers close on
    # (must be >= min_opening); the whole enclosed extent is what the open gripper must clear.
    band = enc & (np.abs(Zr - z_grasp[:, None]) <= cfg.side_band)
    nb = band.sum(axis=1)
    b_ext = np.where(band, Y, -inf).max(axis=1) - np.where(band, Y, inf).min(axis=1)
    contact_width = np.where(nb >= 2, b_ext, extent)
    z_grasp = zc + z_grasp

    reason = np.zeros(len(alive), int)
    reason = np.where(count < cfg.min_enclosed, R["empty"], reason)
    reason = np.where((reason == 0) & (contact_width < g.min_opening), R["too_narrow"], reason)
    # the open fingers need width_margin of room over what they must clear (not in the thesis:
    # its C only has to hold the seen points, and the unseen side is often wider)
    reason = np.where((reason == 0) & (extent + cfg.width_margin > g.max_opening), R["too_wide"], reason)
    reason = np.where((reason == 0) & ~(ok_l & ok_r), R["few_side_points"], reason)
    reason = np.where((reason == 0) & (variance > cfg.variance_threshold), R["variance"], reason)
    reason = np.where((reason == 0) & (sigma > cfg.max_sigma), R["unbalanced"], reason)

    yk = out["y"][alive]
    pos = p + y_mid[:, None] * yk + z_grasp[:, None] * n
    grasps: list[Grasp | None] = [None] * len(alive)
    ok = np.flatnonzero(reason == 0)  # few survivors per normal
    made = Grasp.many_from_axes(pos[ok], yk[ok], np.broadcast_to(-n, (len(ok), 3)), width[ok],
                                1.0 - sigma[ok] / np.pi)
    blocked = _boxes_blocked(made, scene) if cfg.check_gripper_boxes else np.zeros(len(ok), bool)
    for j, gr, bl in zip(ok, made, blocked):
        if bl:
            reason[j] = R["gripper_collision"]
        else:
            grasps[j] = gr

    for key, val in (("width", width), ("sigma", sigma), ("variance", variance),
                     ("variance_sum", v_l * n_l + v_r * n_r), ("k_theta", k_l), ("k_xi", k_r),
                     ("enclosed", count), ("side_points", n_l + n_r), ("position", pos),
                     ("contact_width", contact_width), ("extent", extent), ("round", is_round.astype(float)),
                     ("circle_residual", resid), ("steep", steep.astype(float))):
        full = np.full((len(scene.angles),) + np.shape(val)[1:], np.nan)
        full[alive] = val
        out[key] = full
    out["reason"][alive] = reason
    out["grasps"] = {int(alive[j]): gr for j, gr in enumerate(grasps) if gr is not None}


def _compact(mask, *arrays):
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


def _fit_circles(y, z, mask):
    """Algebraic (Kåsa) least-squares circle per row through the masked (y, z) points:
    centre, radius and the mean distance of the points to the circle."""
    m = mask.astype(float)
    ones = m.sum(axis=1)
    yy, zz = y * m, z * m
    sy, sz = yy.sum(axis=1), zz.sum(axis=1)
    syy, szz, syz = (yy * y).sum(axis=1), (zz * z).sum(axis=1), (yy * z).sum(axis=1)
    rr = y * y + z * z
    b = np.stack([(rr * yy).sum(axis=1), (rr * zz).sum(axis=1), (rr * m).sum(axis=1)], axis=1)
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
        d = np.abs(np.sqrt((y - cy[:, None]) ** 2 + (z - cz[:, None]) ** 2) - radius[:, None])
        resid = (d * m).sum(axis=1) / np.maximum(ones, 1)
    resid = np.where(ok & np.isfinite(resid), resid, np.inf)
    return cy, cz, radius, resid


def _boxes_blocked(grasps: list[Grasp], scene: Scene) -> np.ndarray:
    """Per grasp: the gripper's palm and fingers (open, on approach) hold a cloud or manmade
    point, or do not stay above the table all the way in from `approach_distance` back.
    The rotations are converted in one call and each box's nearby obstacles found in one tree
    query for all grasps, then each box is tested exactly."""
    out = np.zeros(len(grasps), bool)
    if not grasps:
        return out
    rots = Rotation.from_quat(np.array([g.quaternion for g in grasps])).as_matrix()
    boxes = [g.gripper_boxes(scene.gripper, rotation=rot) for g, rot in zip(grasps, rots)]
    for b in range(len(boxes[0])):
        r = float(np.linalg.norm(boxes[0][b].half_extents))
        near = scene.obstacle_tree.query_ball_point(np.array([bx[b].center for bx in boxes]), r)
        for j, idx in enumerate(near):
            if idx and not out[j] and boxes[j][b].contains(scene.obstacles[np.asarray(idx)]).any():
                out[j] = True
    if scene.table is not None:
        plane = np.r_[scene.table.normal, scene.table.offset]
        for j in np.flatnonzero(~out):
            out[j] = (lowest_on_approach(boxes[j], rots[j][:, 2], plane, scene.cfg.approach_distance)
                      < scene.cfg.table.clearance)
    if len(scene.neighbours) and not out.all():
        from grasptool.grasping.clearance import obstacle_hits

        free = np.flatnonzero(~out)
        hits = obstacle_hits([grasps[j] for j in free], scene.gripper, scene.neighbours, scene.cfg.approach_distance)
        out[free[hits > 0]] = True
    return out


def plan(cloud: Cloud, gripper: Gripper, cfg: CShapeConfig | None = None, *, scene=None,
         obstacles: np.ndarray | None = None) -> GraspResult:
    """C-shape grasps for a (segmented) single-view object cloud, ranked best first.

    `scene` (grasptool.scene.SceneContext) gives the table and up when known; the config's
    `table` section then only says how far to keep off it. `obstacles` (M, 3): points of other
    objects beside it; a candidate whose open gripper, swept along its approach, holds any of
    them is passed over like one that hits the object (`check_gripper_boxes`)."""
    cfg = with_scene(cfg or CShapeConfig(), scene)
    t_all = time.perf_counter()
    timing: dict[str, float] = {}
    features: dict = {}
    if len(cloud) == 0:
        raise InputError("empty cloud")
    scene, normals, why = prepare(cloud, gripper, cfg, timing, features)
    if scene is None:
        timing["total"] = time.perf_counter() - t_all
        return GraspResult(ALGORITHM, [], timing, why, features)
    if obstacles is not None and len(obstacles):
        scene = replace(scene, neighbours=np.asarray(obstacles, float).reshape(-1, 3))
    sel, nrm, axes = normals

    t = time.perf_counter()
    m = len(sel)
    if cfg.mode == "first":
        order = np.random.default_rng(cfg.seed).permutation(m)
    else:
        order = np.arange(m)
    if cfg.max_normals is not None:
        order = order[: cfg.max_normals]
    found: list[tuple] = []  # (sigma, variance, normal rank, angle, grasp)
    log_rows = []
    tested = 0
    for rank, i in enumerate(order):
        res = evaluate_normal(scene, scene.points[sel[i]], nrm[i], axes[i])
        tested += 1
        log_rows.append((int(i), res))
        for k, gr in res.get("grasps", {}).items():
            gr.metrics = {
                "sigma": float(res["sigma"][k]), "variance": float(res["variance"][k]),
                "variance_sum": float(res["variance_sum"][k]), "delta": float(res["delta"][k]),
                "delta_deg": float(np.degrees(res["delta"][k])), "normal_index": int(i),
                "normal_rank": int(rank), "point_index": int(sel[i]), "zc": float(res["zc"][k]),
                "k_theta": float(res["k_theta"][k]), "k_xi": float(res["k_xi"][k]),
                "enclosed_points": int(res["enclosed"][k]), "side_points": int(res["side_points"][k]),
                "extent": float(res["extent"][k]), "contact_width": float(res["contact_width"][k]),
                "round": bool(res["round"][k]), "circle_residual": float(res["circle_residual"][k]),
                "collisions_visible": int(res["coll_visible"][k]),
                "collisions_unseen": int(res["coll_unseen"][k]),
            }
            found.append((float(res["sigma"][k]), float(res["variance"][k]), rank, k, gr))
        if cfg.mode == "first" and found:
            break
    timing["search"] = time.perf_counter() - t

    # rank by σ, then variance (rounded so float noise cannot reorder equal candidates), then
    # search order; or by the gravity arm first
    if cfg.rank in ("gravity", "gravity-sigma", "learned"):
        centre = scene.obstacles.mean(axis=0)  # visible and manmade points: the whole object's estimate
        top = None if scene.table is None else float(scene.table.height(scene.points).max())
        for f in found:
            f[4].metrics["gravity_arm"] = gravity_arm(f[4], centre)
            if scene.table is not None:
                f[4].metrics.update(support_metrics(f[4], centre, scene.table, top))
        found.sort(key=lambda f: (round(f[4].metrics["gravity_arm"], 6), round(f[0], 9), f[2], f[3]))
        if cfg.rank == "gravity-sigma":
            found = central_then_balanced(found, cfg.gravity_shortlist)
        if cfg.rank == "learned" and scene.table is not None:  # its features need the table
            order = reorder([f[4].metrics for f in found], load_model(cfg.learned_model))
            found = [found[i] for i in order]
    else:
        found.sort(key=lambda f: (round(f[0], 9), round(f[1], 12), f[2], f[3]))
    grasps = [f[4] for f in (found if cfg.all_candidates else found[: cfg.top_k])]
    features["cshapes"] = _candidate_table(log_rows, scene)
    counts = {name: int((features["cshapes"]["reason"] == i).sum()) for i, name in enumerate(REASONS)}
    extra = {"normals": int(m), "normals_tested": tested, "candidates": int(len(features["cshapes"]["reason"])),
             "rejected": {k: v for k, v in counts.items() if k != "ok"}, "passed": len(found),
             "c_shape": {"w": scene.c.w, "r1": scene.c.r1, "r2": scene.c.r2},
             "table": None if scene.table is None else {"plane": scene.table.as_list(), "source": scene.table.source,
                                                          "removed_points": scene.table.removed},
             "points": int(len(scene.points)), "unseen_points": int(len(scene.obstacles) - scene.n_visible)}
    if cfg.rank == "learned":
        # said in the JSON, not silent: without a table the learned order has no features
        extra["rank_used"] = "learned" if scene.table is not None else "gravity"
        if scene.table is None:
            extra["rank_note"] = "rank learned needs the table; no table known, so the gravity order was used"
    if cfg.include_rejected:
        cs = features["cshapes"]
        extra["tested_candidates"] = {
            "fields": ["normal_index", "delta_deg", "reason", "zc"],
            "rows": [[int(i), round(float(np.degrees(d)), 6), REASONS[int(r)], round(float(z), 6)]
                     for i, d, r, z in zip(cs["normal_index"], cs["delta"], cs["reason"], cs["zc"])]}
    features["grasps"] = grasps
    timing["total"] = time.perf_counter() - t_all
    reason = None if grasps else f"no collision-free, balanced C-shape over {tested} normals"
    return GraspResult(ALGORITHM, grasps, timing, reason, features, extra)


def central_then_balanced(found: list[tuple], shortlist: int) -> list[tuple]:
    """Candidates sorted by gravity arm, with the `shortlist` most central ones re-ordered by
    force balance σ: among closing lines that all pass near the centre estimate (itself only good
    to a few centimetres), the pinch with the most parallel sides holds best (docs/cshape.md)."""
    order = balanced_head_order([f[0] for f in found], [f[4].metrics["gravity_arm"] for f in found], shortlist)
    return [found[i] for i in order]


def balanced_head_order(sigma: list[float], arm: list[float], shortlist: int) -> list[int]:
    """The gravity-sigma order of candidates given in gravity order: indices of the first
    `shortlist` by σ (then arm, then gravity order), then the rest as they are."""
    head = sorted(range(min(shortlist, len(sigma))), key=lambda i: (round(sigma[i], 9), round(arm[i], 6), i))
    return head + list(range(len(head), len(sigma)))


def support_metrics(grasp: Grasp, centre: np.ndarray, table: Table, object_height: float) -> dict:
    """Where the grasp holds the object against its weight (the table's normal is up): the
    levers of the weight about and across the closing line (pinch_statics), the grasp's height
    above the table beside the object's (its highest point's), and how the closing line and the
    approach lie to the vertical."""
    up = table.normal
    levers = pinch_levers(grasp.position, grasp.closing, centre, up)
    height = float(table.height(grasp.position[None])[0])
    return {**levers, "height": height, "object_height": object_height,
            "closing_up": abs(float(grasp.closing @ up)), "approach_up": float(grasp.approach @ up)}


def gravity_arm(grasp: Grasp, centre: np.ndarray) -> float:
    """Distance (m) from `centre` to the grasp's closing line: the lever of the object's weight
    about the axis a two-finger pinch can turn on."""
    d = np.asarray(centre, float) - grasp.position
    return float(np.linalg.norm(d - np.dot(d, grasp.closing) * grasp.closing))


def _candidate_table(rows, scene: Scene) -> dict:
    """Every tested C-shape (centre, axes, reason) as flat arrays for the log."""
    if not rows:
        return {"centre": np.zeros((0, 3)), "x": np.zeros((0, 3)), "y": np.zeros((0, 3)),
                "z": np.zeros((0, 3)), "reason": np.zeros(0, int), "normal_index": np.zeros(0, int),
                "delta": np.zeros(0), "zc": np.zeros(0), "reasons": list(REASONS), "r1": scene.c.r1,
                "r2": scene.c.r2, "w": scene.c.w}
    cen, xs, ys, zs, rs, ni, ds, zcs = [], [], [], [], [], [], [], []
    for i, res in rows:
        K = len(res["reason"])
        ds.append(res["delta"])
        zcs.append(res["zc"])
        cen.append(res["p"] + res["zc"][:, None] * res["n"])
        xs.append(res["x"])
        ys.append(res["y"])
        zs.append(np.broadcast_to(res["n"], (K, 3)))
        rs.append(res["reason"])
        ni.append(np.full(K, i))
    return {"centre": np.vstack(cen), "x": np.vstack(xs), "y": np.vstack(ys), "z": np.vstack(zs),
            "reason": np.concatenate(rs), "normal_index": np.concatenate(ni), "delta": np.concatenate(ds),
            "zc": np.concatenate(zcs),
            "reasons": list(REASONS), "r1": scene.c.r1, "r2": scene.c.r2, "w": scene.c.w}


def with_scene(cfg: CShapeConfig, scene) -> CShapeConfig:
    """The config told where the table and up are, from the scene context."""
    if scene is None or (scene.table is None and scene.up is None):
        return cfg
    update = {"up": tuple(float(v) for v in scene.up)} if scene.up is not None else {}
    # a table estimated from this very cloud is in it: the search's own RANSAC finds it again and
    # takes its points out; a table from segment or the command line is used as it is
    if scene.table is not None and scene.sources.get("table") != "estimated":
        update |= {"mode": "plane", "plane": tuple(scene.table_plane)}
    return cfg.model_copy(update={"table": cfg.table.model_copy(update=update)})
