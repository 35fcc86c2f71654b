"""PCA-frame grasping (thesis chapter 3): single view (3.2), camera move (3.2.3), two cameras (3.5).

Entry point: `plan(cloud, gripper, cfg) -> GraspResult`. The package: this module (the object
frame, the two-camera search, the grasps), `scan.py` (the scan-line search of steps 4-7) and
`move.py` (the camera move of 3.2.3).

Object frame (Eq 3.3): origin at the centroid (Eq 3.1), Y = principal axis (Eq 3.2), X = OcPs ×
OcPp (camera position × a point on the axis, both from the centroid), Z = X × Y. The thesis
writes Z = Y × X; X × Y keeps the frame right-handed and makes Z point from the camera towards
the object, which is the approach direction. The cloud goes to this frame and
`scan.scan_view` does steps 4-7. Grasps come out in the grasp frame of DESIGN.md: x =
object X (closing), z = object Z (approach), origin between the fingertips.

Two cameras (3.5): head and hand clouds are merged into one "big" cloud; virtual viewpoints
turn about the principal axis from the hand camera to the head camera in steps of Δθ; each
gives a virtual object frame (Eq 3.8) and its best XOY grasp; the final grasp is the one with
the smallest ΔZ (Eq 3.9-3.10).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
from pydantic import Field

from grasptool.cloud import Cloud
from grasptool.config import default_config_path, load_model
from grasptool.errors import GraspToolError, InputError
from grasptool.geometry.timing import StageTimer
from grasptool.grasping.pca import scan as pca_scan
from grasptool.grasping.pca.move import camera_move
from grasptool.grasp_types import Grasp, GraspResult, Gripper
from grasptool.perception.features import pca_frame
from grasptool.strict_model import StrictModel

ALGORITHM = "pca"


class TwoCameraConfig(StrictModel):
    step_deg: float = Field(10.0, gt=0, le=90, description="Δθ between virtual viewpoints (degrees)")
    max_viewpoints: int = Field(73, ge=2, le=721, description="cap on the number of virtual viewpoints")


class ExceptionConfig(StrictModel):
    enabled: bool = True
    max_moves: int = Field(1, ge=0, le=5, description="camera moves tried when a re-scan is available")
    plane_tol: float = Field(0.004, gt=0, description="RANSAC inlier distance for the main plane (m)")
    ransac_iterations: int = Field(100, ge=10, le=5000)


class PcaConfig(StrictModel):
    scan_step: float = Field(0.002, gt=0, le=0.05, description="Δy between scan lines (m)")
    hull_ratio: float = Field(0.3, gt=0, le=1, description="shapely concave-hull ratio (1 = convex)")
    hull_cell: float = Field(0.002, gt=0, le=0.02, description="row/column bin for the outline subset (m)")
    side_tol: float = Field(0.004, gt=0, le=0.05, description="strip inside the outline holding the side points (m)")
    band_width: float | None = Field(None, gt=0, description="grasp band along Y; default the finger width (m)")
    min_band_fill: float = Field(0.8, gt=0, le=1, description="fraction of the band's lines on the object")
    clearance: float = Field(0.003, ge=0, le=0.05, description="free space each side of the object when the fingers open (m)")
    zdif_max: float = Field(0.005, gt=0, description="Zdif_max: largest |Z1 - Z2| (m)")
    max_xoy_angle: float = Field(0.9, gt=0, le=np.pi, description="largest angle between the fitted sides (rad)")
    max_side_rms: float = Field(0.0015, gt=0, description="largest RMS residual of a side's line fit (m)")
    max_side_slope: float = Field(1.0, gt=0, description="|dx/dy| limit of an outline edge that counts as a grasp side")
    angle_tie: float = Field(0.005, ge=0, description="XOY angles this close rank equal; then nearest the centroid wins (rad)")
    grasp_depth: float = Field(0.015, ge=0, le=0.1, description="fingertips this far past the widest section seen (m)")
    max_grasps: int = Field(10, ge=1, le=1000, description="grasps written (all with --all-candidates)")
    min_points: int = Field(20, ge=3, description="fewer points: no principal axis")
    upward_views: bool = Field(False, description="ours: with a table, when the camera's frame leaves no grasp, "
                                                  "virtual frames turned about the axis towards overhead")
    upward_step_deg: float = Field(10.0, gt=0, le=90, description="turn between neighbouring upward views (degrees)")
    seed: int = 0
    two_camera: TwoCameraConfig = TwoCameraConfig()
    exception: ExceptionConfig = ExceptionConfig()


def load_config(path: str | Path | None = None, overrides: dict | None = None) -> PcaConfig:
    return load_model(PcaConfig, path if path is not None else default_config_path("algorithms", "pca"), overrides)


def scan_params(cfg: PcaConfig, gripper: Gripper) -> pca_scan.ScanParams:
    band = cfg.band_width or gripper.finger_width
    return pca_scan.ScanParams(
        scan_step=cfg.scan_step,
        hull_ratio=cfg.hull_ratio,
        hull_cell=cfg.hull_cell,
        side_tol=cfg.side_tol,
        band_half=band / 2,
        palm_half=max(gripper.palm_height or gripper.finger_width, band) / 2,
        min_band_fill=cfg.min_band_fill,
        grasp_range=gripper.max_opening - 2 * cfg.clearance,
        min_width=gripper.min_opening,
        zdif_max=cfg.zdif_max,
        max_xoy_angle=cfg.max_xoy_angle,
        max_side_rms=cfg.max_side_rms,
        max_side_slope=cfg.max_side_slope,
        grasp_depth=cfg.grasp_depth,
        finger_reach=gripper.finger_depth - cfg.clearance,
    )


def object_axes(y_axis: np.ndarray, centroid: np.ndarray, viewpoint: np.ndarray,
                fallback: np.ndarray | None = None) -> np.ndarray | None:
    """Columns X, Y, Z of the (virtual) object frame, Eq 3.3 / 3.8; None if the camera looks
    straight along the principal axis and there is no fallback axis."""
    y = y_axis / np.linalg.norm(y_axis)
    x = np.cross(viewpoint - centroid, y)
    nx = np.linalg.norm(x)
    if nx < 1e-9 * max(np.linalg.norm(viewpoint - centroid), 1e-9):
        if fallback is None:
            return None
        x = fallback - np.dot(fallback, y) * y
        nx = np.linalg.norm(x)
    x = x / nx
    z = np.cross(x, y)
    return np.column_stack([x, y, z])


def _grasps_from_scan(scan, order, axes, centroid, viewpoint_index, margin: float) -> list[Grasp]:
    """Grasps for the candidates `order`; the width is the opening needed: the object's width
    across the band plus `margin` (half the clearance on each side)."""
    grasps = []
    quat = None
    positions = _positions(scan, order, axes, centroid)
    for i, pos in zip(order, positions):
        metrics = {
            "xoy_angle": float(scan.angle[i]),
            "xoz_dz": float(scan.dz[i]),
            "side_rms": float(scan.side_rms[i]),
            "z1": float(scan.z1[i]),
            "z2": float(scan.z2[i]),
            "zone": int(scan.zone[i]),
            "line": int(i),
            "y": float(scan.ys[i]),
            "viewpoint": int(viewpoint_index),
            "object_width": float(scan.width[i]),
        }
        width, score = float(scan.width[i] + margin), float(np.cos(scan.angle[i]))
        if quat is None:  # every candidate of one view shares the object frame's orientation
            g = Grasp.from_axes(pos, axes[:, 0], axes[:, 2], width, score, metrics)
            quat = g.quaternion
        else:
            g = Grasp(pos, quat.copy(), width, score, metrics)
        grasps.append(g)
    return grasps


def _positions(scan, idx, axes, centroid) -> np.ndarray:
    local = np.c_[scan.x_center[idx], scan.ys[idx], scan.z_tip[idx]]
    return centroid + local @ axes.T


def reject_below_table(scan, axes, centroid, gripper: Gripper, table_plane, approach_distance: float = 0.10,
                       margin: float = 0.0) -> None:
    """Mark accepted candidates whose open gripper (palm and finger boxes) would reach below
    the table plane [a, b, c, d] (a x + b y + c z + d >= 0 above) at the grasp or on the way in
    from `approach_distance` back, counting the fingers' swing: the hand goes in
    Gripper.tip_lead(width) past the grasp pose (width = object width + `margin`, as the grasp's).
    All candidates of one view share the orientation, so the lowest box corner is one offset
    for all."""
    if table_plane is None:
        return
    idx = scan.accepted
    if len(idx) == 0:
        return
    plane = np.asarray(table_plane, float)
    norm = np.linalg.norm(plane[:3])
    n, d = plane[:3] / norm, plane[3] / norm
    probe = Grasp.from_axes(np.zeros(3), axes[:, 0], axes[:, 2], gripper.max_opening, 0.0)
    lowest = probe.lowest_on_approach(gripper, np.r_[n, 0.0], approach_distance)
    lead = gripper.tip_lead(scan.width[idx] + margin) * min(0.0, float(n @ probe.approach))
    height = _positions(scan, idx, axes, centroid) @ n + d + lowest + lead
    scan.status[idx[height < 0]] = pca_scan.BELOW_TABLE


def _scan_features(scan, axes, centroid) -> dict:
    return {
        "hull_xy": scan.hull,
        "scan_y": scan.ys,
        "scan_left": scan.left,
        "scan_right": scan.right,
        "zone": scan.zone,
        "status": scan.status,
        "axes": axes,
        "centroid": centroid,
    }


def _check_cloud(cloud: Cloud, cfg: PcaConfig) -> str | None:
    if len(cloud) < cfg.min_points:
        return f"only {len(cloud)} points (need {cfg.min_points}) to find a principal axis"
    return None


def plan_single(cloud: Cloud, gripper: Gripper, cfg: PcaConfig, *, all_candidates: bool = False,
                rescan: Callable[[np.ndarray], Cloud] | None = None, table_plane=None,
                _move: int = 0) -> GraspResult:
    """Single view (3.2.2), with the camera move of 3.2.3 when nothing is found. `rescan`, when
    given, returns the cloud seen from a new viewpoint (e.g. a renderer of a known mesh); then
    the search is repeated there, up to cfg.exception.max_moves times."""
    timer = StageTimer()
    bad = _check_cloud(cloud, cfg)
    if bad:
        return GraspResult(ALGORITHM, [], {"total": 0.0}, reason=bad)
    pts = cloud.points
    frame = pca_frame(pts)
    c = frame.centroid
    timer.lap("pca")
    axes = object_axes(frame.axes[:, 0], c, cloud.viewpoint)
    if axes is None or frame.eigenvalues[0] <= 0:
        return GraspResult(ALGORITHM, [], {"total": 0.0},
                           reason="the camera looks along the principal axis: no object frame (3.2.2)")
    local = (pts - c) @ axes
    timer.lap("frame")
    params = scan_params(cfg, gripper)
    scan = pca_scan.scan_views(local[:, 1], local[:, [0]], local[:, [2]], params)[0]
    if scan is None:  # colinear projection
        return GraspResult(ALGORITHM, [], {"total": timer.done()["total"]},
                           reason="no outline: the projected points are colinear")
    reject_below_table(scan, axes, c, gripper, table_plane, margin=cfg.clearance)
    upward = None
    if cfg.upward_views and table_plane is not None and not len(scan.accepted):
        upward = upward_view(pts, frame, cloud.viewpoint, table_plane, params, gripper, cfg)
        if upward is not None:
            scan, axes, upward = upward
    timer.lap("scan")
    order = pca_scan.rank_candidates(scan, cfg.angle_tie)
    if not all_candidates:
        order = order[: cfg.max_grasps]
    grasps = _grasps_from_scan(scan, order, axes, c, _move, cfg.clearance)
    for g in grasps if upward else ():
        g.metrics["upward_turn_deg"] = upward["turn_deg"]
    timer.lap("select")
    features = _scan_features(scan, axes, c)
    extra: dict = {"mode": "single_view", "viewpoint": cloud.viewpoint.tolist(),
                   "n_zones": int(scan.zone.max() + 1) if len(scan.zone) else 0,
                   "n_accepted": len(scan.accepted),
                   "rejected": _reject_counts(scan)} | ({"upward_view": upward} if upward else {})
    reason = None
    if not grasps:
        reason = _no_grasp_reason(scan)
        if cfg.exception.enabled:
            move = camera_move(pts, cloud.viewpoint, c, axes[:, 1], params.grasp_range,
                               cfg.exception.plane_tol, cfg.exception.ransac_iterations, cfg.seed)
            timer.lap("exception")
            if move is not None:
                move["rescanned"] = False
                extra["camera_move"] = move
                new_cloud = None
                if rescan is not None and _move < cfg.exception.max_moves:
                    try:
                        new_cloud = rescan(np.asarray(move["to"]))
                    except GraspToolError as exc:  # e.g. the moved camera sees nothing
                        move["rescan_error"] = str(exc)
                    timer.lap("rescan")
                if new_cloud is not None:
                    sub = plan_single(new_cloud, gripper, cfg, all_candidates=all_candidates,
                                      rescan=rescan, table_plane=table_plane, _move=_move + 1)
                    move["rescanned"] = True
                    move["result"] = sub.status
                    timing = dict(timer.stages)
                    for k, v in sub.timing_s.items():
                        if k != "total":
                            timing[f"move{_move + 1}_{k}"] = v
                    timing["total"] = sum(timing.values())
                    sub_extra = dict(sub.extra)
                    sub_extra["camera_move"] = move | ({"next": sub.extra["camera_move"]}
                                                       if "camera_move" in sub.extra else {})
                    return GraspResult(ALGORITHM, sub.grasps, timing, sub.reason,
                                       sub.features | {"first_view": features}, sub_extra)
                reason += "; move the camera as given in camera_move and scan again"
    return GraspResult(ALGORITHM, grasps, timer.done(), reason, features, extra)


def upward_view(points: np.ndarray, frame, viewpoint: np.ndarray, table_plane, params: pca_scan.ScanParams,
                gripper: Gripper, cfg: PcaConfig):
    """The first upward virtual view with a grasp (ours, `cfg.upward_views`).

    The camera's object frame (Eq 3.3) closes the fingers across the viewing ray; a table
    camera looking down at about 40° tilts that closing line as much, and the lower open finger
    of a side grasp of an object lying on the table goes below it. The thesis turns viewpoints
    about the principal axis to build virtual object frames (3.5, Eq 3.8) between two cameras;
    here they turn from the camera towards overhead (the table's normal through the centroid,
    at the camera's distance) in steps of `cfg.upward_step_deg`, the same points are scanned in
    each frame (steps 4-7, all frames in one call) and the table check applied. The first
    frame after the camera's own that keeps a grasp wins: the smallest turn.

    Parameters
    ----------
    points : (N, 3) ndarray
        The single-view cloud (m).
    frame : PCAFrame
        Its centroid and principal axes (`geometry.boxes.pca_frame`).
    viewpoint : (3,) ndarray
        The camera position.
    table_plane : sequence of 4 floats
        [a, b, c, d] of the table, normal up.
    params : ScanParams
        The scan's settings (`scan_params`).
    gripper : Gripper
        For the table check.
    cfg : PcaConfig
        `upward_step_deg`, `clearance`.

    Returns
    -------
    tuple or None
        (scan, axes, info) of the chosen view, info a JSON-ready dict (index, turn in degrees,
        viewpoint); None when no upward view keeps a grasp.
    """
    c, y = frame.centroid, frame.axes[:, 0] / np.linalg.norm(frame.axes[:, 0])
    up = np.asarray(table_plane[:3], float)
    up = up / np.linalg.norm(up)
    step = np.deg2rad(cfg.upward_step_deg)
    views, span = virtual_viewpoints(c, y, viewpoint, c + up * np.linalg.norm(viewpoint - c), step, 721)
    views = views[1:]  # the first is the camera, already scanned
    all_axes = [object_axes(y, c, vp, fallback=frame.axes[:, 1]) for vp in views]
    if not all_axes:
        return None
    centred = points - c
    X = centred @ np.stack([a[:, 0] for a in all_axes], axis=1)
    Z = centred @ np.stack([a[:, 2] for a in all_axes], axis=1)
    for k, (scan, axes) in enumerate(zip(pca_scan.scan_views(centred @ y, X, Z, params), all_axes)):
        if scan is None:
            continue
        reject_below_table(scan, axes, c, gripper, table_plane, margin=cfg.clearance)
        if len(scan.accepted):
            turn = np.sign(span) * min((k + 1) * step, abs(span))
            return scan, axes, {"index": k + 1, "turn_deg": float(np.degrees(turn)),
                                "span_deg": float(np.degrees(span)), "viewpoint": views[k].tolist()}
    return None


def _reject_counts(scan) -> dict:
    codes, counts = np.unique(scan.status, return_counts=True)
    return {pca_scan.REASONS[int(k)]: int(n) for k, n in zip(codes, counts) if k != pca_scan.ACCEPTED}


def _no_grasp_reason(scan) -> str:
    if len(scan.status) == 0:
        return "the object is shorter than one scan step"
    if not (scan.zone >= 0).any():
        return "no graspable zone: the object is wider than the grasp range on every scan line (step 5)"
    counts = _reject_counts(scan)
    worst = max(counts, key=counts.get)
    # The most common reason is mostly the object's ends (a finger-wide band there runs off the
    # object); the check that refused the candidates which passed every earlier one is the
    # one that decided.
    last = max((int(k) for k in np.unique(scan.status) if k != pca_scan.ACCEPTED), key=pca_scan.CHECK_ORDER.index)
    name = pca_scan.REASONS[last]
    return f"no grasp passed the checks (most candidates: {worst}; last check reached: {name}, {counts[name]} candidates)"


def virtual_viewpoints(centroid: np.ndarray, y_axis: np.ndarray, start: np.ndarray, end: np.ndarray,
                       step: float, cap: int) -> tuple[np.ndarray, float]:
    """Viewpoints q_θi = q_θ0 + iΔθ turning about the principal axis through the centroid from
    `start` (hand camera) to `end` (head camera), both ends included. Returns (V,3), span (rad)."""
    from scipy.spatial.transform import Rotation

    y = y_axis / np.linalg.norm(y_axis)
    a, b = start - centroid, end - centroid
    a_p, b_p = a - np.dot(a, y) * y, b - np.dot(b, y) * y
    span = float(np.arctan2(np.dot(np.cross(a_p, b_p), y), np.dot(a_p, b_p)))
    n = int(min(cap - 1, np.floor(abs(span) / step + 1e-9)))
    thetas = np.sign(span) * step * np.arange(n + 1)
    if abs(abs(span) - abs(thetas[-1])) > 1e-9 and len(thetas) < cap:
        thetas = np.r_[thetas, span]
    # Keep each viewpoint's height along the axis and distance, interpolating between the ends.
    frac = np.divide(thetas, span, out=np.zeros_like(thetas), where=abs(span) > 1e-12)
    rots = Rotation.from_rotvec(thetas[:, None] * y[None, :])
    r_a, r_b = np.linalg.norm(a_p), np.linalg.norm(b_p)
    radial = rots.apply(np.tile(a_p / max(r_a, 1e-12), (len(thetas), 1)))
    radius = (1 - frac) * r_a + frac * r_b
    height = (1 - frac) * np.dot(a, y) + frac * np.dot(b, y)
    return centroid + radial * radius[:, None] + height[:, None] * y, span


def merge_clouds(clouds: Sequence[Cloud]) -> tuple[Cloud, np.ndarray]:
    """The "big" cloud of 3.5.1: clouds already in one frame, stacked; returns it and the
    cameras' viewpoints (K,3) in input order."""
    if not clouds:
        raise InputError("no clouds to merge")
    frames = {c.frame for c in clouds}
    if len(frames) > 1:
        raise InputError(f"clouds to merge are in different frames: {sorted(frames)}")
    pts = np.vstack([c.points for c in clouds])
    vps = np.stack([c.viewpoint for c in clouds])
    return Cloud(points=pts, frame=clouds[0].frame, viewpoint=vps.mean(axis=0),
                 source="+".join(str(c.source) for c in clouds)), vps


def plan_two_camera(cloud: Cloud, viewpoints: np.ndarray, gripper: Gripper, cfg: PcaConfig, *,
                    all_candidates: bool = False, table_plane=None) -> GraspResult:
    """3.5: `cloud` is the merged big cloud, `viewpoints` the hand (q_θ0) and head (q_θ1)
    camera positions in its frame."""
    timer = StageTimer()
    bad = _check_cloud(cloud, cfg)
    if bad:
        return GraspResult(ALGORITHM, [], {"total": 0.0}, reason=bad)
    vps = np.asarray(viewpoints, float).reshape(-1, 3)
    if len(vps) < 2:
        raise InputError("two-camera mode needs two viewpoints (hand, head)")
    pts = cloud.points
    frame = pca_frame(pts)
    c, y = frame.centroid, frame.axes[:, 0]
    timer.lap("pca")
    views, span = virtual_viewpoints(c, y, vps[0], vps[1], np.deg2rad(cfg.two_camera.step_deg),
                                     cfg.two_camera.max_viewpoints)
    timer.lap("viewpoints")
    params = scan_params(cfg, gripper)
    centred = pts - c
    all_axes = [object_axes(y, c, vp, fallback=frame.axes[:, 1]) for vp in views]
    # All VOCSs share Y, so y is common and one batched scan handles every viewpoint.
    y_loc = centred @ (y / np.linalg.norm(y))
    X = centred @ np.stack([a[:, 0] for a in all_axes], axis=1)
    Z = centred @ np.stack([a[:, 2] for a in all_axes], axis=1)
    view_scans = pca_scan.scan_views(y_loc, X, Z, params)
    best: list[tuple[int, object, np.ndarray, np.ndarray]] = []  # (viewpoint, scan, axes, ranking)
    per_view: list = []
    scans = []
    for v, (scan, axes) in enumerate(zip(view_scans, all_axes)):
        if scan is None:
            per_view.append(None)
            continue
        reject_below_table(scan, axes, c, gripper, table_plane, margin=cfg.clearance)
        scans.append((v, scan, axes))
        order = pca_scan.rank_candidates(scan, cfg.angle_tie)
        per_view.append(float(scan.angle[order[0]]) if len(order) else None)
        if len(order):
            best.append((v, scan, axes, order))
    timer.lap("scan")
    # Eq 3.10: among the best XOY grasps g_h of the viewpoints, the smallest ΔZ first.
    best.sort(key=lambda t: (round(float(t[1].dz[t[3][0]]), 12), float(t[1].angle[t[3][0]]), t[0]))
    grasps: list[Grasp] = []
    for v, scan, axes, order in best:
        pick = order if all_candidates else order[:1]
        grasps.extend(_grasps_from_scan(scan, pick, axes, c, v, cfg.clearance))
    if all_candidates:
        grasps.sort(key=lambda g: (g.metrics["xoz_dz"], g.metrics["xoy_angle"], g.metrics["viewpoint"]))
    else:
        grasps = grasps[: cfg.max_grasps]
    for g in grasps:  # rank by ΔZ: score 1 at ΔZ = 0, 0.5 at Zdif_max
        g.score = float(1.0 / (1.0 + g.metrics["xoz_dz"] / cfg.zdif_max))
    timer.lap("select")
    per_view_dz: list = [None] * len(views)
    for v, scan, _, order in best:
        per_view_dz[v] = float(scan.dz[order[0]])
    features = {
        "viewpoints": views,
        "centroid": c,
        "principal_axis": y,
        "views": {v: _scan_features(s, a, c) for v, s, a in scans},
    }
    extra = {
        "mode": "two_camera",
        "camera_viewpoints": vps[:2].tolist(),
        "span_rad": span,
        "n_viewpoints": len(views),
        "best_xoy_per_viewpoint": per_view,
        "dz_per_viewpoint": per_view_dz,
    }
    reason = None if grasps else "no grasp at any virtual viewpoint between the two cameras"
    return GraspResult(ALGORITHM, grasps, timer.done(), reason, features, extra)


def plan(cloud: Cloud, gripper: Gripper, cfg: PcaConfig | None = None, *,
         viewpoints: np.ndarray | None = None, all_candidates: bool = False,
         rescan: Callable[[np.ndarray], Cloud] | None = None, table_plane=None, scene=None) -> GraspResult:
    """PCA-frame grasps for `cloud`, ranked best first.

    Thesis chapter 3: the object frame from PCA (3.2.1, Eq 3.1-3.3), scan lines across the
    principal axis and their crossings with the concave hull (3.2.2), the XOY balance of the two
    grasp sides (Eq 3.5) and their XOZ depth difference below Zdif_max; when no grasp passes,
    the camera move of the exceptional case (3.2.3, Eq 3.6), carried out by `rescan`. With two
    cameras, the big cloud and its virtual viewpoints (3.5, Eq 3.8-3.10). docs/pca.md maps each
    step to code.

    Parameters
    ----------
    cloud : Cloud
        The object's points (N, 3) in metres. Single view: seen from `cloud.viewpoint`.
    gripper : Gripper
        The hand: its opening bounds the band's width, its finger width the band.
    cfg : PcaConfig, optional
        Scan and balance settings; default `configs/algorithms/pca.yaml`.
    viewpoints : (2, 3) ndarray, optional
        Hand and head camera positions (m): `cloud` is then a two-camera big cloud (3.5).
    all_candidates : bool
        Return every ranked candidate, not only the first `cfg.max_grasps`.
    rescan : callable, optional
        `rescan(viewpoint) -> Cloud`: the object seen from a moved camera (3.2.3); without it the
        move is only reported (`extra["camera_move"]`).
    table_plane : sequence of 4 floats, optional
        [a, b, c, d] of the table (unit normal up); `scene`'s table wins when both are given.
    scene : SceneContext, optional
        The table; grasps whose gripper would reach below it are dropped.

    Returns
    -------
    GraspResult
        `grasps` best first, or none with `reason` (and the camera move to make, if any).

    Examples
    --------
    >>> from grasptool.grasping import pca
    >>> from grasptool.grasp_types import load_gripper
    >>> from grasptool.io.clouds import read_cloud
    >>> result = pca.plan(read_cloud("clouds/golden_box_notable.pcd"), load_gripper("lacquey_fetch"))
    >>> result.algorithm, len(result.grasps) > 0
    ('pca', True)
    """
    cfg = cfg or PcaConfig()
    if scene is not None and scene.table is not None:
        table_plane = scene.table_plane
    if viewpoints is not None:
        return plan_two_camera(cloud, viewpoints, gripper, cfg, all_candidates=all_candidates,
                               table_plane=table_plane)
    return plan_single(cloud, gripper, cfg, all_candidates=all_candidates, rescan=rescan,
                       table_plane=table_plane)


def _world(axes, centroid, local):
    return centroid + np.asarray(local, float) @ axes.T


def drawable_features(result: GraspResult) -> dict:
    """The result's geometry in the cloud frame in the shape `grasptool show` draws
    ({name: {"type": "points" | "polyline" | "polygon", "data": [[x, y, z], ...]}})."""
    f = result.features
    if "views" in f:  # two cameras: the view of the best grasp, and the virtual viewpoints
        out = {"virtual_viewpoints": {"type": "points", "data": np.asarray(f["viewpoints"]).tolist()}}
        if result.grasps and result.grasps[0].metrics["viewpoint"] in f["views"]:
            out |= drawable_features(GraspResult(result.algorithm, [], features=f["views"][result.grasps[0].metrics["viewpoint"]]))
        return out
    if "axes" not in f:
        return {}
    axes, c = f["axes"], f["centroid"]
    hull = f["hull_xy"]
    out = {"concave_hull": {"type": "polygon", "data": _world(axes, c, np.c_[hull, np.zeros(len(hull))]).tolist()}}
    ys = np.asarray(f["scan_y"])
    if len(ys):
        out["principal_axis"] = {"type": "polyline",
                                 "data": _world(axes, c, [[0, ys.min(), 0], [0, ys.max(), 0]]).tolist()}
        z = np.asarray(f["zone"]) >= 0
        zone_pts = np.r_[np.c_[f["scan_left"][z], ys[z]], np.c_[f["scan_right"][z], ys[z]]]
        if len(zone_pts):
            out["graspable_zone"] = {"type": "points",
                                     "data": _world(axes, c, np.c_[zone_pts, np.zeros(len(zone_pts))]).tolist()}
    return out
