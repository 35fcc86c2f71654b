"""Boundary grasping of flat objects (thesis chapter 4): `plan(cloud, gripper, cfg)`.

Finger candidates are laid along the ordered concave hull of the cloud projected to its OBB's
main plane (caging-style), every pair of them is a grasp candidate, and the pairs are filtered
by force balance, torque, grasp range, variance and operability; the feasible pair whose grasp
line passes nearest the gravity centre wins (4.3.3). The approach is along the main-plane normal,
away from the sensor.

The package: this module (the config, `plan`, the table as main plane and the grasps made of
the best pairs), `contour.py`
(the main plane, the hull and the finger candidates along it) and `pairs.py` (every pair's force
balance, torque, range, variance and operability at once).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field
from scipy.spatial.transform import Rotation

from grasptool.cloud import Cloud
from grasptool.config import default_config_path, load_model
from grasptool.geometry.timing import StageTimer
from grasptool.grasping.boundary.contour import (
    Contour,
    MainPlane,
    canonical_start,
    finger_candidates,
    hull_of,
    inward_sign,
    main_plane,
    polygon_centroid,
    resample_ring,
    step_points,
)
from grasptool.grasping.boundary.pairs import (
    CRITERIA,
    PairLimits,
    PairTable,
    evaluate_pairs,
)
from grasptool.grasp_types import Grasp, GraspResult, Gripper
from grasptool.strict_model import StrictModel

ALGORITHM = "boundary"


class BoundaryConfig(StrictModel):
    """Parameters of the boundary algorithm; configs/algorithms/boundary.yaml documents each."""

    obb: Literal["inertia", "minimal"] = "inertia"
    # obb: the thesis's main plane (the OBB's largest face, approach away from the sensor);
    # table: the table plane when table_plane is known (approach straight down; used by auto)
    main_plane: Literal["obb", "table"] = "obb"
    hull_ratio: float = Field(0.2, gt=0, le=1)
    hull_cell: float = Field(0.003, gt=0)
    hull_max_points: int = Field(1000, ge=50)
    boundary_spacing: float = Field(0.002, gt=0)
    step_radius: float = Field(0.01, gt=0)
    finger_width: float | None = Field(None, gt=0)
    direction_step: float = Field(0.002, gt=0)
    direction_max_steps: int = Field(25, ge=1)
    max_force_angle: float = Field(0.35, ge=0, le=np.pi)
    max_torque: float = Field(0.01, ge=0)
    max_variance: float = Field(0.05, ge=0)
    width_clearance: float = Field(0.006, ge=0)
    opening_extra: float = Field(0.02, ge=0)
    contact_margin: float = Field(0.003, ge=0)
    gravity_center: Literal["polygon", "points"] = "polygon"
    grasp_depth_fraction: float = Field(1.0, ge=0, le=1)
    tip_clearance: float = Field(0.003, ge=0)
    min_visible_depth: float = Field(0.01, ge=0)
    contact_band: float = Field(0.005, ge=0)
    palm_clearance: float = Field(0.005, ge=0)
    # main_plane table only: the tips' height above the table, as a fraction of the object's
    # height at the grasp (at least table_tip_clearance); see tip_depths
    table_tip_fraction: float = Field(0.3, ge=0, le=1)
    table_tip_clearance: float = Field(0.003, ge=0)
    max_grasps: int = Field(10, ge=1)
    dedupe_distance: float = Field(0.01, ge=0)
    all_candidates: bool = False
    include_rejected: bool = False
    min_points: int = Field(20, ge=3)
    # [a, b, c, d] of the table (normal up) when known: the open gripper must stay above it all
    # the way in from approach_distance back (not in the thesis)
    table_plane: tuple[float, float, float, float] | None = None
    approach_distance: float = Field(0.10, ge=0)


def load_config(path=None, overrides: dict | None = None) -> BoundaryConfig:
    return load_model(BoundaryConfig, path if path is not None else default_config_path("algorithms", ALGORITHM),
                      overrides)


def build_contour(points: np.ndarray, viewpoint: np.ndarray, gripper: Gripper, cfg: BoundaryConfig,
                  timer: StageTimer | None = None) -> Contour:
    """Stages 4.3.1 A-C: OBB, projection, hull, step points, finger candidates, directions."""
    lap = timer.lap if timer else (lambda name: None)
    if cfg.main_plane == "table" and cfg.table_plane is not None:
        plane, local = table_main_plane(points, cfg.table_plane)
    else:
        plane, local = main_plane(points, viewpoint, cfg.obb)
    lap("obb")
    xy = local[:, :2]
    hull = hull_of(xy, cfg.hull_cell, cfg.hull_max_points, cfg.hull_ratio)
    lap("hull")
    spacing = min(cfg.boundary_spacing, cfg.step_radius / 3)
    ring = canonical_start(resample_ring(hull, spacing))
    steps, segs = step_points(ring, cfg.step_radius)
    lap("step_points")
    wf = cfg.finger_width or gripper.finger_width
    fingers = finger_candidates(ring, steps, segs, wf)
    lap("finger_candidates")
    sign, probe = inward_sign(fingers, hull, cfg.direction_step, cfg.direction_max_steps)
    if sign < 0:
        fingers = type(fingers)(fingers.start, fingers.end, fingers.mid, -fingers.inward,
                                fingers.variance, fingers.n_points)
    lap("directions")
    return Contour(plane, local, hull, ring, steps, fingers, sign, probe)


def table_main_plane(points: np.ndarray, table_plane) -> tuple[MainPlane, np.ndarray]:
    """The main plane of an object on a table, taken as the table's own plane: e3 = down (the
    approach from above), e1 the footprint's long axis (2-D PCA of the points on the table, its
    sign from the third moment as `main_plane`'s), e2 = e3 x e1. `z_bottom` is the table itself,
    so a flat object's unseen side reaches down to it.

    The thesis's OBB plane is the table's for a flat object lying on it; for a small or round
    one (a 4 cm lemon, a cap seen at 40 degrees) the OBB tilts towards the camera and the
    approach with it, so the fingers come in at a slant and meet the table."""
    pts = np.asarray(points, float)
    n = np.asarray(table_plane[:3], float)
    norm = float(np.linalg.norm(n))
    n, d = n / norm, float(table_plane[3]) / norm
    e3 = -n
    seed = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    a = np.cross(n, seed)
    a /= np.linalg.norm(a)
    b = np.cross(n, a)
    centroid = pts.mean(axis=0)
    uv = (pts - centroid) @ np.c_[a, b]
    _, vecs = np.linalg.eigh(np.cov(uv.T) if len(uv) > 2 else np.eye(2))
    major = vecs[:, -1]
    e1 = a * major[0] + b * major[1]
    if (((pts - centroid) @ e1) ** 3).sum() < 0:
        e1 = -e1
    e2 = np.cross(e3, e1)
    frame = np.column_stack([e1, e2, e3])
    local = (pts - centroid) @ frame
    lo, hi = local.min(axis=0), local.max(axis=0)
    centre = (lo + hi) / 2
    origin = centroid + frame @ np.array([centre[0], centre[1], 0.0])
    local = local - np.array([centre[0], centre[1], 0.0])
    table_depth = float(centroid @ n + d)  # the table lies this far below the centroid along e3
    plane = MainPlane(origin, frame, hi - lo, float(lo[2]), max(float(hi[2]), table_depth))
    return plane, local


def limits_for(gripper: Gripper, cfg: BoundaryConfig) -> PairLimits:
    return PairLimits(
        max_force_angle=cfg.max_force_angle,
        max_torque=cfg.max_torque,
        min_opening=gripper.min_opening,
        max_opening=gripper.max_opening - cfg.width_clearance,
        max_variance=cfg.max_variance,
        hand_width=gripper.finger_width,
        finger_thickness=gripper.finger_thickness,
        open_width=gripper.max_opening,
        contact_margin=cfg.contact_margin,
    )


def gravity_centre(contour: Contour, cfg: BoundaryConfig) -> np.ndarray:
    if cfg.gravity_center == "polygon":
        return polygon_centroid(contour.hull)
    return contour.local[:, :2].mean(axis=0)


def _dedupe(order: np.ndarray, table: PairTable, distance: float, limit: int) -> list[int]:
    """Best-first greedy: skip a pair whose centre is within `distance` of a kept one with a
    closing direction within ~10° (neighbouring finger candidates give near-copies)."""
    kept: list[int] = []
    for p in order:  # over ranked grasps, stops after `limit`
        c, u = table.centre[p], table.closing[p]
        if any(np.linalg.norm(c - table.centre[q]) < distance and abs(np.dot(u, table.closing[q])) > 0.985
               for q in kept):
            continue
        kept.append(int(p))
        if len(kept) >= limit:
            break
    return kept


def _masked_percentile(values: np.ndarray, mask: np.ndarray, q: float, empty) -> np.ndarray:
    """Per row of `mask` (G,N), the q-quantile (lower) of values[mask[g]]; `empty` for empty rows."""
    n = mask.sum(axis=1)
    ranked = np.sort(np.where(mask, values[None, :], np.inf), axis=1)  # valid values first
    k = np.floor(q * np.maximum(n - 1, 0)).astype(np.int64)
    out = ranked[np.arange(len(mask)), k]
    return np.where(n > 0, out, empty)


def tip_depths(contour: Contour, centres: np.ndarray, closing: np.ndarray, widths: np.ndarray,
               gripper: Gripper, cfg: BoundaryConfig) -> tuple[np.ndarray, np.ndarray]:
    """Fingertip height along the approach axis for each grasp, from the points around it.

    `top` is the nearest point between the fingers; `far` the deepest point in the two bands
    where the fingers touch (within contact_band inside each grasp side and width_clearance past
    it): a rounded part's visible surface ends at its outline, a box's seen side wall reaches
    down to its foot. The tips go grasp_depth_fraction of the way from top to far, stay
    tip_clearance above far, and no deeper than lets the palm stay palm_clearance above every
    point under it, and no deeper than keeps the open fingers tip_clearance above a known table
    (`table_limit`). When the bands show less than min_visible_depth (sides seen straight on),
    the deepest visible point of the whole object stands in for far (a flat object's table side).
    In the table's plane (main_plane "table") the tips go instead to table_tip_fraction of the
    object's height at the grasp above the table, at least table_tip_clearance: tips stopped at
    the seen sides' depth closed over the rounded tops of 3 cm parts and missed, tips 3 mm above
    the table met it on the approach (public train objects, docs/execute.md).
    Returns (z_tip, depth below top) in plane coordinates."""
    xy, z = contour.local[:, :2], contour.local[:, 2]
    plane = contour.plane
    on_table = cfg.main_plane == "table" and cfg.table_plane is not None  # plane.z_bottom is the table
    palm_w = max(gripper.outer_width, gripper.max_opening + 2 * gripper.finger_thickness) / 2
    palm_h = (gripper.palm_height or gripper.finger_width) / 2
    z_tip = np.empty(len(centres))
    depth = np.empty(len(centres))
    step = max(1, 2_000_000 // max(len(z), 1))
    for s0 in range(0, len(centres), step):  # blocks of grasps x points bound the memory
        sl = slice(s0, s0 + step)
        rel = xy[None, :, :] - centres[sl, None, :]
        u = closing[sl]
        a = np.abs(np.einsum("gnk,gk->gn", rel, u))
        b = np.abs(rel[..., 0] * -u[:, None, 1] + rel[..., 1] * u[:, None, 0])
        half = widths[sl, None] / 2
        between = (b <= gripper.finger_width / 2) & (a <= half + cfg.width_clearance)
        sides = between & (a >= half - cfg.contact_band)
        # percentiles, not extremes: single noisy points must not set the depth
        top = _masked_percentile(z, between, 0.02, plane.z_top)
        far = _masked_percentile(z, sides, 0.98, np.nan)
        far = np.where(np.isnan(far), top, far)
        far = np.where(far - top < cfg.min_visible_depth, plane.z_bottom, far)
        under_palm = (a <= palm_w) & (b <= palm_h)
        palm_top = np.where(under_palm, z, np.inf).min(axis=1)
        palm_top = np.where(np.isfinite(palm_top), palm_top, top)
        if on_table:
            # The object rests on the table, so its unseen side reaches down to it: the tips go
            # to a fixed share of the object's height above the table (near its widest part for
            # rounded parts), never closer to the table than table_tip_clearance.
            # The open tips lead the closed ones by the fingers' swing (Gripper.tip_lead).
            lead = gripper.tip_lead(grasp_opening(widths[sl], gripper, cfg))
            lift = np.maximum(cfg.table_tip_clearance + lead, cfg.table_tip_fraction * (plane.z_bottom - top))
            far = np.full_like(top, plane.z_bottom)
            reach = far - lift
        else:
            reach = np.minimum(top + cfg.grasp_depth_fraction * (far - top), far - cfg.tip_clearance)
        tip = np.minimum.reduce([reach, palm_top + gripper.finger_depth - cfg.palm_clearance,
                                 table_limit(plane, centres[sl], closing[sl], widths[sl], gripper, cfg)])
        z_tip[sl] = np.maximum(tip, top)
        depth[sl] = z_tip[sl] - top
    return z_tip, depth


def table_limit(plane, centres: np.ndarray, closing: np.ndarray, widths: np.ndarray, gripper: Gripper,
                cfg: BoundaryConfig) -> np.ndarray:
    """Deepest tip (plane coordinate along the approach e3) at which the open fingers, which
    the executor takes Gripper.tip_lead further in, keep their lowest corner tip_clearance above
    the table; +inf without a table or for an approach that does not go down towards it."""
    out = np.full(len(centres), np.inf)
    if cfg.table_plane is None:
        return out
    n = np.asarray(cfg.table_plane[:3], float)
    norm = float(np.linalg.norm(n))
    n, d = n / norm, float(cfg.table_plane[3]) / norm
    down = float(n @ plane.axes[:, 2])  # height gained per metre along the approach (< 0: down)
    if down >= -1e-9:
        return out
    x = closing @ plane.axes[:, :2].T  # closing directions in 3-D
    y = np.cross(plane.axes[:, 2], x)
    opening = grasp_opening(widths, gripper, cfg)
    # the open fingers' lowest corner lies this much below their tips' centre line
    corner = np.abs(x @ n) * (gripper.max_opening / 2 + gripper.finger_thickness) + np.abs(y @ n) * gripper.finger_width / 2
    h0 = plane.to_3d(centres, 0.0) @ n + d  # the table's height at z = 0 above each centre
    # h0 + (z + lead) down - corner >= tip_clearance, with down < 0
    return (cfg.tip_clearance + corner - h0) / down - gripper.tip_lead(opening)


def grasp_opening(widths: np.ndarray, gripper: Gripper, cfg: BoundaryConfig) -> np.ndarray:
    """The grasps' width (the opening they need): contact width + opening_extra, capped at the
    gripper's (the range check keeps at least contact width + width_clearance)."""
    return np.minimum(np.asarray(widths, float) + max(cfg.opening_extra, cfg.width_clearance), gripper.max_opening)


def clears_table(grasp: Grasp, gripper: Gripper, cfg: BoundaryConfig) -> bool:
    """The open gripper stays above the table from approach_distance back down to where the
    executor stops it: the grasp pose plus the fingers' swing (Gripper.tip_lead) further in."""
    n = np.asarray(cfg.table_plane[:3], float)
    down = float(n @ grasp.approach) / float(np.linalg.norm(n))
    lead = float(gripper.tip_lead(grasp.width))
    return grasp.lowest_on_approach(gripper, cfg.table_plane, cfg.approach_distance) + min(0.0, lead * down) >= 0


def _grasps(table: PairTable, picks: list[int], contour: Contour, gripper: Gripper, cfg: BoundaryConfig,
            extent_scale: float) -> list[Grasp]:
    """Grasp poses in the DESIGN frame: x = closing (finger i -> j, in the main plane), z = the
    plane normal away from the sensor, origin between the fingertips at depth z_tip."""
    if not picks:
        return []
    plane = contour.plane
    p = np.asarray(picks, dtype=np.int64)
    z_tip, depth = tip_depths(contour, table.centre[p], table.closing[p], table.width[p], gripper, cfg)
    pos = plane.to_3d(table.centre[p], z_tip)
    x = table.closing[p] @ plane.axes[:, :2].T  # in-plane, so exactly orthogonal to the normal
    z = np.broadcast_to(plane.axes[:, 2], x.shape)
    rot = np.stack([x, np.cross(z, x), z], axis=2)  # columns x, y = z × x, z
    quat = Rotation.from_matrix(rot).as_quat()
    quat = np.where(quat[:, 3:4] < 0, -quat, quat)  # canonical sign, as Grasp.from_axes
    score = 1.0 / (1.0 + table.gravity_distance[p] / extent_scale)
    feasible = table.feasible[p]
    rejected = table.rejected_by() if not feasible.all() else None
    score = np.where(feasible, score, 0.0)
    opening = grasp_opening(table.width[p], gripper, cfg)
    out = []
    for n, q in enumerate(p):  # one Grasp object per output grasp
        metrics = {
            "force_angle": float(table.force_angle[q]),
            "torque": float(table.torque[q]),
            "contact_width": float(table.width[q]),
            "variance": float(table.variance[q]),
            "operability_collisions": int(table.collisions[q]),
            "operable": bool(table.passed["operability"][q]),
            "gravity_distance": float(table.gravity_distance[q]),
            "fingers": [int(table.i[q]), int(table.j[q])],
            "feasible": bool(feasible[n]),
            "tip_depth": float(depth[n]),
        }
        if rejected is not None:
            metrics["rejected_by"] = rejected[q]
        out.append(Grasp(pos[n], quat[n], float(opening[n]), float(score[n]), metrics))
    return out


def _features(contour: Contour, table: PairTable | None, gravity: np.ndarray) -> dict:
    plane, f = contour.plane, contour.fingers
    feats = {
        "obb": {"center": plane.origin + plane.axes[:, 2] * (plane.z_top + plane.z_bottom) / 2,
                "rotation": plane.axes, "extents": plane.extents},
        "main_plane": {"origin": plane.to_3d(np.zeros((1, 2)))[0], "normal": plane.axes[:, 2],
                       "axes": plane.axes},
        "projected": plane.to_3d(contour.local[:, :2]),
        "hull": plane.to_3d(contour.hull),
        "boundary": plane.to_3d(contour.boundary),
        "step_points": plane.to_3d(contour.steps),
        "finger_candidates": np.stack([plane.to_3d(f.start), plane.to_3d(f.end)], axis=1),
        "finger_directions": f.inward @ plane.axes[:, :2].T,
        "gravity_center": plane.to_3d(gravity[None, :])[0],
        "inward_rule": "ZxX" if contour.inward_sign > 0 else "XxZ",
    }
    if table is not None:
        feats["n_pairs"] = len(table.i)
    return feats


def plan(cloud: Cloud, gripper: Gripper, cfg: BoundaryConfig | None = None, *, scene=None) -> GraspResult:
    """Grasps across the boundary of the object's main plane, ranked best first.

    Thesis chapter 4: the OBB and its main plane (4.3.1 A), the projection's concave hull
    (4.3.1 B), step points at radius r (Eq 4.1) and finger candidates with their inward
    directions (4.3.1 C), then every pair against the force-balance, torque, range, variance and
    operability criteria (4.3.2 A-E, Eq 4.2), ranked by the distance to the gravity centre.
    docs/boundary.md maps each step to code.

    Parameters
    ----------
    cloud : Cloud
        The object's points (N, 3) in metres, seen from `cloud.viewpoint`.
    gripper : Gripper
        The hand: finger width (the candidates' length) and opening (the range).
    cfg : BoundaryConfig, optional
        Step radius, thresholds and `main_plane` (`obb`, the thesis's, or `table`); default
        `configs/algorithms/boundary.yaml`.
    scene : SceneContext, optional
        With a table, the open gripper stays above it (and `main_plane: table` uses its plane).

    Returns
    -------
    GraspResult
        `grasps` best first, or none with `reason` (the criterion that left no pair).

    Examples
    --------
    >>> from grasptool.grasping import boundary
    >>> from grasptool.grasp_types import load_gripper
    >>> from grasptool.io.clouds import read_cloud
    >>> result = boundary.plan(read_cloud("clouds/l_plate_notable.pcd"), load_gripper("lacquey_fetch"))
    >>> result.algorithm, len(result.grasps) > 0
    ('boundary', True)
    """
    cfg = cfg or load_config()
    if scene is not None and scene.table is not None:
        cfg = cfg.model_copy(update={"table_plane": tuple(scene.table_plane)})
    timer = StageTimer()
    pts = cloud.points
    if len(pts) < cfg.min_points:
        return GraspResult(ALGORITHM, [], timer.done(), reason=f"too few points ({len(pts)} < {cfg.min_points})")
    if np.linalg.matrix_rank(pts[:: max(1, len(pts) // 500)] - pts.mean(axis=0), tol=1e-6) < 2:
        return GraspResult(ALGORITHM, [], timer.done(), reason="the points are colinear: no main plane")
    try:
        contour = build_contour(pts, cloud.viewpoint, gripper, cfg, timer)
    except ValueError as exc:  # degenerate projection (e.g. colinear in the plane)
        return GraspResult(ALGORITHM, [], timer.done(), reason=f"no contour: {exc}")
    f = contour.fingers
    gravity = gravity_centre(contour, cfg)
    extra = {"n_step_points": len(contour.steps), "n_finger_candidates": len(f.mid)}
    if len(f.mid) < 2:
        return GraspResult(ALGORITHM, [], timer.done(), reason="fewer than two finger candidates on the boundary",
                           features=_features(contour, None, gravity), extra=extra)
    table = evaluate_pairs(f.start, f.end, f.mid, f.inward, f.variance, contour.boundary, gravity,
                           limits_for(gripper, cfg))
    timer.lap("pairs")
    passed = {}
    alive = np.ones(len(table.i), bool)
    for c in CRITERIA:  # survivors after each filter, in the thesis's order
        alive &= table.passed[c]
        passed[c] = int(alive.sum())
    extra["candidates"] = {"pairs": len(table.i), "after": passed}
    order = table.ranking()
    extent_scale = max(float(contour.plane.extents[0]) / 2, 1e-6)
    if cfg.table_plane is not None and len(order):
        clear = [clears_table(g, gripper, cfg)
                 for g in _grasps(table, [int(p) for p in order], contour, gripper, cfg, extent_scale)]
        extra["below_table"] = int(len(order) - sum(clear))
        order = order[np.asarray(clear, bool)]
    if cfg.all_candidates:  # every feasible pair, ranked, no de-duplication or cap
        picks = [int(p) for p in order]
    else:
        picks = _dedupe(order, table, cfg.dedupe_distance, cfg.max_grasps)
    grasps = _grasps(table, picks, contour, gripper, cfg, extent_scale)
    if cfg.include_rejected:
        # Pairs within the grasp range that failed a criterion, for inspection (score 0).
        rej = np.flatnonzero(table.passed["facing"] & table.passed["range"] & ~table.feasible)
        rej = rej[np.lexsort((rej, table.gravity_distance[rej]))]
        extra["rejected_candidates"] = [g.to_json() for g in
                                        _grasps(table, [int(p) for p in rej], contour, gripper, cfg, extent_scale)]
    timer.lap("gravity_ranking")
    feats = _features(contour, table, gravity)
    feats["chosen_pairs"] = np.array([[table.i[p], table.j[p]] for p in picks[: cfg.max_grasps]],
                                     dtype=np.int64).reshape(-1, 2)
    reason = None
    if not len(order):
        worst = next((c for c in CRITERIA if passed[c] == 0), "operability")
        reason = f"no pair of finger candidates passes all criteria (none left after '{worst}')"
    return GraspResult(ALGORITHM, grasps, timer.done(), reason=reason, features=feats, extra=extra)
