"""Fast C-shape grasping for unknown objects (thesis chapter 6.2, steps 2-8).

`plan(cloud, gripper, cfg)`:
  step 2-3  normals by local PCA towards the viewpoint (Eq 6.5), at a KD-tree down-sampled set
            of points (the nearest cloud point to each voxel centre), with their local main axis;
  step 4    the manmade unseen part (Eq 6.8, cshape/unseen.py); per normal, C-shapes rotated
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

The package: this module (`plan`, `prepare`, the search loop, the gripper-box check and the
ranking), `config.py` (CShapeConfig, load_config), `table.py` (the support plane), `unseen.py`
(the manmade unseen part), `geometry.py` (the C of Eq 6.1-6.4 and Eq 6.9), `screen.py` (steps
4-6 per normal), `contacts.py` (steps 7-8), `candidates.py` (the typed table of every tested
C-shape), `ranker.py` (the learned order), `reference.py` (the literal per-candidate search,
the benchmark's baseline) and `_kernels.c` (the loops of the screen and of steps 7-8 compiled,
built by setup.py; numpy's results bit for bit, the numpy forms run when it is not built).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from grasptool.cloud import Cloud
from grasptool.errors import InputError
from grasptool.geometry.neighbours import KDTree
from grasptool.geometry.rotations import quat_to_matrix
from grasptool.grasping.cshape.config import CShapeConfig, load_config  # noqa: F401 - the algorithm's config entry point
from grasptool.grasping.cshape.candidates import CandidateTable
from grasptool.grasping.cshape.contacts import enclosed_points, measure_contacts
from grasptool.grasping.cshape.geometry import CShape, outline
from grasptool.grasping.cshape.screen import REASONS, R, below_table, compiled_screen, frames, screen_normals
from grasptool.grasping.cshape.table import SupportPlane, find_table
from grasptool.grasping.cshape.unseen import manmade_unseen, view_basis
from grasptool.grasping.cshape.ranker import load_model, reorder
from grasptool.grasping.pinch_statics import pinch_levers
from grasptool.grasp_types import Grasp, GraspResult, Gripper
from grasptool.perception.features import local_pca
from grasptool.geometry.voxels import voxel_downsample

ALGORITHM = "cshape"
# normals screened together by the numpy screen (cshape.screen.screen_normals_numpy): 4 measured
# fastest (0.8-0.9x the CPU of one at a time; 8 about even, 16 and more slower); the result does not
# depend on it. Mode first screens this many at a time with either screen.
SCREEN_CHUNK = 4

__all__ = ["plan", "check_config", "CShapeConfig", "CShape", "REASONS", "downsampled_normals", "voxel_representatives",
           "SearchSetup", "CandidateTable", "prepare", "evaluate_normal"]


@dataclass
class SearchSetup:
    """Everything the per-normal search needs, computed once per cloud."""

    c: CShape
    gripper: Gripper
    cfg: CShapeConfig
    points: np.ndarray  # object points (table removed)
    tree: KDTree  # over `points`
    geometry: np.ndarray  # object points for steps 7-8 (one per geometry_voxel)
    obstacles: np.ndarray  # collision cloud: down-sampled object points, then manmade points
    n_visible: int  # obstacles[:n_visible] are object points
    table: SupportPlane | None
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
                        tree: KDTree | None = None, axis_k: int = 64, grid_points: np.ndarray | None = None,
                        sign_ref: np.ndarray | None = None):
    """Steps 2-3: indices of the down-sampled points, their normals (towards the viewpoint) and
    local main axes. The thesis computes every normal and then looks up the one of the nearest
    cloud point to each down-sampled point; computing the normal only at those points gives the
    same normals for a fraction of the work."""
    tree = tree or KDTree(points)
    sel = voxel_representatives(points if grid_points is None else grid_points, voxel)
    k = int(min(k, len(points)))
    ka = int(min(axis_k, len(points)))
    # one query for both neighbourhoods: the k nearest are the first k of the ka nearest (sorted)
    _, nb = tree.query(points[sel], k=max(k, ka))
    nb = nb.reshape(len(sel), max(k, ka))
    _, vecs = local_pca(points, np.ascontiguousarray(nb[:, :k]))
    normals = vecs[:, :, 0]
    flip = np.einsum("ij,ij->i", normals, viewpoint - points[sel]) < 0
    normals[flip] *= -1
    # The first C axis: the principal axis of a wider neighbourhood (the local shape, not the
    # sensor's sampling pattern that dominates a 16-point neighbourhood).
    _, avecs = local_pca(points, np.ascontiguousarray(nb[:, :ka]))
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
    tree = KDTree(points)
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
    setup = SearchSetup(c, gripper, cfg, points, tree, geometry, obstacles, len(visible),
                        table, angles, np.cos(angles), np.sin(angles), outline(c))
    timing["collision_cloud"] = time.perf_counter() - t
    return setup, (sel, normals, axes), None


def evaluate_normal(setup: SearchSetup, p: np.ndarray, n: np.ndarray, a: np.ndarray,
                    normal_index: int = -1) -> CandidateTable:
    """Steps 4-8 for every C-shape about one normal (its rows of the candidate table, grasps
    emitted and their gripper boxes checked), vectorised over the angles."""
    table = CandidateTable.allocate(setup.c, setup.angles, p[None], n[None], frames(n[None], a[None], setup.angles),
                                    np.array([normal_index]))
    search_normals(setup, table, np.array([0]))
    return table


def search(setup: SearchSetup, sel: np.ndarray, normals: np.ndarray, axes: np.ndarray,
           order: np.ndarray, first: bool) -> CandidateTable:
    """The candidates of the normals in `order`; with `first`, one normal at a time until one
    yields a grasp (the thesis's search), else all of them together."""
    table = CandidateTable.allocate(setup.c, setup.angles, setup.points[sel[order]], normals[order],
                                    frames(normals[order], axes[order], setup.angles), order)
    if not first:
        search_normals(setup, table, np.arange(len(order)))
        return table
    # screened a few at a time (cheaper per normal), finished one at a time up to the first grasp;
    # the rows of the normals screened past it are dropped
    for start in range(0, len(order), SCREEN_CHUNK):
        chunk = np.arange(start, min(start + SCREEN_CHUNK, len(order)))
        screen_rows(setup, table, chunk)
        for m in chunk:
            if finish_rows(setup, table, np.array([m])):
                return table.head(m + 1)
    return table


def search_normals(setup: SearchSetup, table: CandidateTable, ms: np.ndarray) -> int:
    """Fill the rows of the normals `ms` (indices into the table's normals): steps 5-6 per normal,
    the table test, steps 7-8 for the C-shapes that pass, then their grasps and gripper boxes.
    Returns the number of grasps found."""
    screen_rows(setup, table, ms)
    return finish_rows(setup, table, ms)


def screen_rows(setup: SearchSetup, table: CandidateTable, ms: np.ndarray) -> None:
    """Steps 5-6 (centre, collisions) of the normals `ms`, one normal at a time, then the table
    test for all of them: their zc, collision counts, centres and reasons."""
    c, cfg = setup.c, setup.cfg
    K = len(setup.angles)
    size = max(len(ms), 1) if compiled_screen() else SCREEN_CHUNK  # the compiled screen: all in one call
    for chunk in np.array_split(ms, -(-len(ms) // size)):
        s = screen_normals(c, setup.obstacles, setup.n_visible, setup.cos, setup.sin, table.points[chunk],
                           table.normals[chunk], table.frames.a[chunk], table.frames.b[chunk])
        rows = (chunk[:, None] * K + np.arange(K)).ravel()
        table.zc[rows], table.reason[rows] = s.zc.ravel(), s.reason.ravel()
        table.coll_visible[rows], table.coll_unseen[rows] = s.coll_visible.ravel(), s.coll_unseen.ravel()
    zc = table.zc.reshape(-1, K)[ms]
    if setup.table is not None:
        low = below_table(c, setup.outline, setup.table, cfg.table.clearance, table.points[ms], table.normals[ms],
                          table.frames.x[ms], table.frames.y[ms], zc)
        reason = table.reason.reshape(-1, K)  # a view: rows by normal
        reason[ms] = np.where((reason[ms] == 0) & low, R["table"], reason[ms])
    table.centre.reshape(-1, K, 3)[ms] = table.points[ms, None, :] + zc[:, :, None] * table.normals[ms, None, :]


def finish_rows(setup: SearchSetup, table: CandidateTable, ms: np.ndarray) -> int:
    """Steps 7-8 for the screened C-shapes of the normals `ms` that passed, then their grasps and
    gripper boxes. Returns the number of grasps found."""
    K = len(setup.angles)
    for m in ms:
        alive = np.flatnonzero(table.reason[m * K:(m + 1) * K] == 0)
        if len(alive):
            grasp_geometry(setup, table, m, alive)
    return emit_grasps(setup, table, np.concatenate([np.arange(m * K, (m + 1) * K) for m in ms]))


def grasp_geometry(setup: SearchSetup, table: CandidateTable, m: int, alive: np.ndarray) -> None:
    """Steps 7-8 and the emitted pose for the C-shapes `alive` (angle indices) of normal m, on
    the object cloud (one point per geometry_voxel): their columns and reasons."""
    c, K = setup.c, len(setup.angles)
    p, n = table.points[m], table.normals[m]
    zc = table.zc[m * K + alive]
    e = enclosed_points(c, setup.geometry, p, n, table.frames.a[m], table.frames.b[m], setup.angles[alive], zc)
    ct = measure_contacts(c, setup.cfg, setup.gripper, e)
    rows = m * K + alive
    z_grasp = zc + ct.z_grasp
    table.position[rows] = p + ct.y_mid[:, None] * table.frames.y[m][alive] + z_grasp[:, None] * n
    sd = ct.sides
    for name, val in (("width", ct.width), ("sigma", sd.sigma), ("variance", sd.variance),
                      ("variance_sum", sd.variance_sum), ("k_theta", sd.k_theta), ("k_xi", sd.k_xi),
                      ("enclosed", ct.enclosed), ("side_points", sd.side_points),
                      ("contact_width", ct.contact_width), ("extent", ct.extent), ("round", ct.round),
                      ("circle_residual", ct.circle_residual), ("steep", ct.steep)):
        table[name][rows] = val
    table.reason[rows] = ct.reason


def emit_grasps(setup: SearchSetup, table: CandidateTable, rows: np.ndarray) -> int:
    """The grasps of those `rows` that passed steps 5-8, their gripper boxes checked
    (`check_gripper_boxes`): a blocked one becomes `gripper_collision`, the others go into
    `table.grasps`. One rotation conversion and one tree query per box for all of them.
    Returns the number of grasps."""
    rows = rows[table.reason[rows] == 0]
    if len(rows) == 0:
        return 0
    made = Grasp.many_from_axes(table.position[rows], table.y[rows], -table.z[rows], table.width[rows],
                                1.0 - table.sigma[rows] / np.pi)
    blocked = _boxes_blocked(made, setup) if setup.cfg.check_gripper_boxes else np.zeros(len(rows), bool)
    table.reason[rows[blocked]] = R["gripper_collision"]
    table.grasps.update({int(r): g for r, g, bl in zip(rows, made, blocked) if not bl})
    return int((~blocked).sum())


def _boxes_blocked(grasps: list[Grasp], scene: SearchSetup) -> np.ndarray:
    """Per grasp: the gripper's palm and fingers (open, on approach) hold a cloud or manmade
    point, or do not stay above the table all the way in from `approach_distance` back.
    The rotations are converted in one call, then each box is tested exactly against the
    obstacle points in its bounds."""
    out = np.zeros(len(grasps), bool)
    if not grasps:
        return out
    rots = quat_to_matrix(np.array([g.quaternion for g in grasps]))
    boxes = [g.gripper_boxes(scene.gripper, rotation=rot) for g, rot in zip(grasps, rots)]
    out |= _boxes_hold_any(boxes, rots, scene.obstacles)
    if scene.table is not None:
        free = np.flatnonzero(~out)
        out[free] = _lowest_on_approach(boxes, rots, free, scene.table, scene.cfg.approach_distance) < scene.cfg.table.clearance
    if len(scene.neighbours) and not out.all():
        from grasptool.grasping.clearance import obstacle_hits

        free = np.flatnonzero(~out)
        hits = obstacle_hits([grasps[j] for j in free], scene.gripper, scene.neighbours, scene.cfg.approach_distance)
        out[free[hits > 0]] = True
    return out


def _boxes_hold_any(boxes: list[list], rots: np.ndarray, obstacles: np.ndarray) -> np.ndarray:
    """Per grasp j: one of its boxes (`boxes[j]`, rotation rots[j]) holds an obstacle point
    (`types.Box.contains`). Only the points in a box's axis-aligned bounds (a hair wider: every
    point the exact test keeps is among them) are tested: the obstacles sorted along x, y and z
    give the bounds' slab along each axis as one slice, and the thinnest slab is filtered."""
    order = [np.argsort(obstacles[:, d], kind="stable") for d in range(3)]
    by_axis = [obstacles[o] for o in order]
    out = np.zeros(len(boxes), bool)
    for b in range(len(boxes[0])):
        half = boxes[0][b].half_extents
        centres = np.array([bx[b].center for bx in boxes])
        reach = np.abs(rots) @ half + 1e-9  # (G, 3) half sizes of the boxes' bounds
        lo, hi = centres - reach, centres + reach
        start = np.stack([np.searchsorted(by_axis[d][:, d], lo[:, d]) for d in range(3)], axis=1)
        stop = np.stack([np.searchsorted(by_axis[d][:, d], hi[:, d], side="right") for d in range(3)], axis=1)
        axis = np.argmin(stop - start, axis=1)
        for j in np.flatnonzero(~out & (stop[np.arange(len(boxes)), axis] > start[np.arange(len(boxes)), axis])):
            d = axis[j]
            pts = by_axis[d][start[j, d]:stop[j, d]]
            pts = pts[np.all((pts >= lo[j]) & (pts <= hi[j]), axis=1)]
            out[j] = len(pts) > 0 and bool(boxes[j][b].contains(pts).any())
    return out


def _lowest_on_approach(boxes: list[list], rots: np.ndarray, which: np.ndarray, table: SupportPlane,
                        distance: float) -> np.ndarray:
    """`types.lowest_on_approach` of the grasps `which`: the least height above the table of
    their open gripper's box corners on the way in from `distance` back."""
    if len(which) == 0:
        return np.zeros(0)
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
    half = np.array([bx.half_extents for bx in boxes[0]])  # (B, 3): the same boxes for every grasp
    centres = np.array([[bx.center for bx in boxes[j]] for j in which])  # (G, B, 3)
    R = rots[which]
    corners = centres[:, :, None, :] + np.einsum("bci,gki->gbck", signs[None] * half[:, None, :], R)
    lowest = (corners @ table.normal).min(axis=(1, 2)) + table.offset
    return lowest + np.minimum(0.0, -distance * (R[:, :, 2] @ table.normal))


def check_config(cfg: CShapeConfig) -> None:
    """Fail now (ConfigError) on a file the config names that `plan` would read only later: the
    learned order's model, when `rank` is learned. A batch (evaluate) calls this before its
    first trial."""
    if cfg.rank == "learned":
        load_model(cfg.learned_model)


def plan(cloud: Cloud, gripper: Gripper, cfg: CShapeConfig | None = None, *, scene=None,
         obstacles: np.ndarray | None = None) -> GraspResult:
    """C-shape grasps for a (segmented) single-view object cloud, ranked best first.

    Thesis chapter 6 (6.3, steps 1-7): normals by local PCA (Eq 6.5), C-shapes about each
    down-sampled normal at k·δ (Fig 6.7-6.8), the manmade unseen part behind the object (Eq 6.8),
    the C's centre height (Eq 6.9), the collision test of the C against the cloud and the unseen
    part, then the grasp sides' local variance (step 7). docs/cshape.md maps each step to code.

    Parameters
    ----------
    cloud : Cloud
        The object's points (N, 3) in metres, seen from `cloud.viewpoint`; z up when a table
        is known (`grasping.plan` hands it the scene's working frame).
    gripper : Gripper
        The hand: its opening, finger and palm sizes (m) give the C (r1, r2, w).
    cfg : CShapeConfig, optional
        The search (`mode` first or best, `rank`, `top_k`, `seed`, ...); default: the model's
        defaults, which `configs/algorithms/cshape.yaml` repeats.
    scene : SceneContext, optional
        The table and up when known; the config's `table` section then only says how far to keep
        off it.
    obstacles : (M, 3) ndarray, optional
        Points of other objects beside it (m); a candidate whose open gripper, swept along its
        approach, holds any of them is passed over like one that hits the object.

    Returns
    -------
    GraspResult
        `grasps` best first (`Grasp`: position in m, x closing, z approach, `width` in m, the
        C-shape's metrics), or none with `reason`; `timing_s` per stage; `features` the normals,
        C-shapes and unseen points for pictures and logs.

    Examples
    --------
    >>> from grasptool.grasping import cshape
    >>> from grasptool.grasp_types import load_gripper
    >>> from grasptool.io.clouds import read_cloud
    >>> fetch = load_gripper("lacquey_fetch")
    >>> result = cshape.plan(read_cloud("clouds/mug_notable.pcd"), fetch)
    >>> result.algorithm, len(result.grasps) > 0, result.grasps[0].width <= fetch.max_opening
    ('cshape', True, True)
    """
    cfg = with_scene(cfg or CShapeConfig(), scene)
    t_all = time.perf_counter()
    timing: dict[str, float] = {}
    features: dict = {}
    if len(cloud) == 0:
        raise InputError("empty cloud")
    setup, normals, why = prepare(cloud, gripper, cfg, timing, features)
    if setup is None:
        timing["total"] = time.perf_counter() - t_all
        return GraspResult(ALGORITHM, [], timing, why, features)
    if obstacles is not None and len(obstacles):
        setup = replace(setup, neighbours=np.asarray(obstacles, float).reshape(-1, 3))
    sel, nrm, axes = normals

    t = time.perf_counter()
    order = np.random.default_rng(cfg.seed).permutation(len(sel)) if cfg.mode == "first" else np.arange(len(sel))
    if cfg.max_normals is not None:
        order = order[: cfg.max_normals]
    table = search(setup, sel, nrm, axes, order, first=cfg.mode == "first")
    found = passed_candidates(table, sel, len(setup.angles))
    timing["search"] = time.perf_counter() - t

    found = rank_candidates(found, setup, cfg)
    grasps = [f[4] for f in (found if cfg.all_candidates else found[: cfg.top_k])]
    features["cshapes"] = table
    features["grasps"] = grasps
    tested = len(table) // len(setup.angles)
    extra = result_extra(setup, table, len(sel), tested, len(found))
    timing["total"] = time.perf_counter() - t_all
    reason = None if grasps else f"no collision-free, balanced C-shape over {tested} normals"
    return GraspResult(ALGORITHM, grasps, timing, reason, features, extra)


def passed_candidates(table: CandidateTable, sel: np.ndarray, n_angles: int) -> list[tuple]:
    """(σ, variance, normal rank, angle index, grasp) of every candidate that passed, in search
    order, each grasp given its metrics."""
    found = []
    for row in sorted(table.grasps):
        rank, k = divmod(row, n_angles)
        g = table.grasps[row]
        g.metrics = table.grasp_metrics(row, rank, int(sel[table.normal_index[row]]))
        found.append((float(table.sigma[row]), float(table.variance[row]), rank, k, g))
    return found


def rank_candidates(found: list[tuple], setup: SearchSetup, cfg: CShapeConfig) -> list[tuple]:
    """The passed candidates best first: by σ, then variance (rounded so float noise cannot
    reorder equal candidates), then search order; or by the gravity arm first (rank gravity,
    gravity-sigma, learned; their metrics are added to the grasps)."""
    if cfg.rank not in ("gravity", "gravity-sigma", "learned"):
        return sorted(found, key=lambda f: (round(f[0], 9), round(f[1], 12), f[2], f[3]))
    centre = setup.obstacles.mean(axis=0)  # visible and manmade points: the whole object's estimate
    top = None if setup.table is None else float(setup.table.height(setup.points).max())
    for f in found:
        f[4].metrics["gravity_arm"] = gravity_arm(f[4], centre)
        if setup.table is not None:
            f[4].metrics.update(support_metrics(f[4], centre, setup.table, top))
    found = sorted(found, key=lambda f: (round(f[4].metrics["gravity_arm"], 6), round(f[0], 9), f[2], f[3]))
    if cfg.rank == "gravity-sigma":
        found = central_then_balanced(found, cfg.gravity_shortlist)
    if cfg.rank == "learned" and setup.table is not None:  # its features need the table
        order = reorder([f[4].metrics for f in found], load_model(cfg.learned_model))
        found = [found[i] for i in order]
    return found


def result_extra(setup: SearchSetup, table: CandidateTable, normals: int, tested: int, passed: int) -> dict:
    """The result's `extra`: counts of candidates per rejection reason, normals tested, the C's
    sizes, the table used, the numbers of object and manmade points (and the tested list and
    the order used when asked for)."""
    cfg = setup.cfg
    counts = table.counts()
    extra = {"normals": int(normals), "normals_tested": tested, "candidates": len(table),
             "rejected": {k: v for k, v in counts.items() if k != "ok"}, "passed": passed,
             "c_shape": {"w": setup.c.w, "r1": setup.c.r1, "r2": setup.c.r2},
             "table": None if setup.table is None else {"plane": setup.table.as_list(), "source": setup.table.source,
                                                          "removed_points": setup.table.removed},
             "points": int(len(setup.points)), "unseen_points": int(len(setup.obstacles) - setup.n_visible)}
    if cfg.rank == "learned":
        # said in the JSON, not silent: without a table the learned order has no features
        extra["rank_used"] = "learned" if setup.table is not None else "gravity"
        if setup.table is None:
            extra["rank_note"] = "rank learned needs the table; no table known, so the gravity order was used"
    if cfg.include_rejected:
        extra["tested_candidates"] = table.rejected_rows()
    return extra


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


def support_metrics(grasp: Grasp, centre: np.ndarray, table: SupportPlane, object_height: float) -> dict:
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
