"""Random antipodal sampler: the baseline that success rates are compared with.

Draws random point pairs of the cloud, keeps those whose normals oppose each other along the
line joining them (an antipodal pair within a friction-cone-like angle) and that fit the
gripper's opening, picks a random approach about that line, drops grasps whose open gripper
would contain cloud points, and ranks by antipodal alignment. Everything random comes from
`cfg.seed`. Exposes `plan(cloud, gripper, cfg) -> GraspResult` like every algorithm.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from pydantic import Field

from grasptool.cloud import Cloud
from grasptool.config import default_config_path, load_model
from grasptool.grasp_types import Grasp, GraspResult, Gripper
from grasptool.strict_model import StrictModel

NAME = "random"


class RandomConfig(StrictModel):
    seed: int = 0
    n_pairs: int = Field(50000, ge=1)
    max_angle_deg: float = Field(40.0, gt=0, le=90)
    normal_k: int = Field(16, ge=3)
    approach_samples: int = Field(4, ge=1)
    clearance: float = Field(0.005, ge=0)
    from_viewpoint: bool = True
    check_collision: bool = True
    n_grasps: int = Field(20, ge=1)
    # [a, b, c, d] of the table (normal up) when known: no gripper box may reach below it
    table_plane: tuple[float, float, float, float] | None = None
    approach_distance: float = Field(0.10, ge=0)  # ... from the pre-grasp this far back


def load_config(path: str | Path | None = None, overrides: dict | None = None) -> RandomConfig:
    return load_model(RandomConfig, path or default_config_path("algorithms", NAME), overrides)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)


def plan(cloud: Cloud, gripper: Gripper, cfg: RandomConfig | None = None, *, scene=None) -> GraspResult:
    """Random antipodal grasps: the baseline every algorithm is measured against (not in the
    thesis). Seeded random point pairs whose normals oppose along the line joining them (within
    `max_angle_deg`) and that fit the opening, each with a random approach about that line,
    clear of the cloud, ranked by antipodal alignment.

    Parameters
    ----------
    cloud : Cloud
        The object's points (N, 3) in metres.
    gripper : Gripper
        The hand: its opening bounds the pairs.
    cfg : RandomConfig, optional
        Number of grasps, friction cone, seed; default `configs/algorithms/random.yaml`.
    scene : SceneContext, optional
        With a table, every gripper box stays above it.

    Returns
    -------
    GraspResult
        `grasps` best aligned first, or none with `reason`.

    Examples
    --------
    >>> from grasptool.grasping import baseline
    >>> from grasptool.grasp_types import load_gripper
    >>> from grasptool.io.clouds import read_cloud
    >>> result = baseline.plan(read_cloud("clouds/mug_notable.pcd"), load_gripper("lacquey_fetch"))
    >>> result.algorithm, len(result.grasps) > 0
    ('random', True)
    """
    cfg = cfg or RandomConfig()
    if scene is not None and scene.table is not None:
        cfg = cfg.model_copy(update={"table_plane": tuple(scene.table_plane)})
    t0 = time.perf_counter()
    rng = np.random.default_rng(cfg.seed)
    pts = cloud.points
    if len(pts) < 3:
        return GraspResult(NAME, [], {"total": time.perf_counter() - t0}, reason="fewer than 3 points")
    normals = cloud.normals
    if normals is None:
        from grasptool.perception.features import estimate_normals

        normals, _ = estimate_normals(pts, cloud.viewpoint, k=cfg.normal_k)
    normals = _unit(normals)
    t_normals = time.perf_counter()

    i = rng.integers(0, len(pts), cfg.n_pairs)
    j = rng.integers(0, len(pts), cfg.n_pairs)
    d = pts[j] - pts[i]
    dist = np.linalg.norm(d, axis=1)
    width = dist + cfg.clearance
    ok = (dist > 1e-4) & (width <= gripper.max_opening) & (width >= gripper.min_opening)
    line = _unit(d)
    cos_max = np.cos(np.radians(cfg.max_angle_deg))
    # Viewpoint-oriented normals point out of the seen surface, so on an antipodal pair the
    # normal at i points away from j and the normal at j away from i.
    ci = np.einsum("ij,ij->i", -normals[i], line)
    cj = np.einsum("ij,ij->i", normals[j], line)
    ok &= (ci >= cos_max) & (cj >= cos_max)
    i, j, line, width, ci, cj = i[ok], j[ok], line[ok], width[ok], ci[ok], cj[ok]
    mid = (pts[i] + pts[j]) / 2
    score = np.minimum(ci, cj)
    t_pairs = time.perf_counter()

    # a random approach perpendicular to the closing line, `approach_samples` per pair
    reps = cfg.approach_samples
    mid, line, width, score = (np.repeat(a, reps, axis=0) for a in (mid, line, width, score))
    helper = np.where(np.abs(line[:, 2:3]) < 0.9, np.array([[0, 0, 1.0]]), np.array([[1.0, 0, 0]]))
    u = _unit(np.cross(line, helper))
    w = np.cross(line, u)
    phi = rng.uniform(0, 2 * np.pi, len(line))[:, None]
    approach = np.cos(phi) * u + np.sin(phi) * w
    if cfg.from_viewpoint:
        keep = np.einsum("ij,ij->i", approach, mid - cloud.viewpoint) > 0
        mid, line, width, score, approach = mid[keep], line[keep], width[keep], score[keep], approach[keep]
    order = np.argsort(-score, kind="stable")
    table = None if cfg.table_plane is None else np.asarray(cfg.table_plane, float)
    grasps: list[Grasp] = []
    n_checked = 0
    for k in order:
        if len(grasps) >= cfg.n_grasps:
            break
        g = Grasp.from_axes(mid[k], line[k], approach[k], float(width[k]), float(score[k]),
                            {"antipodal_cos": float(score[k])})
        n_checked += 1
        # one vectorised point-in-box test per candidate (not per point)
        boxes = g.gripper_boxes(gripper)
        if cfg.check_collision and any(b.contains(pts).any() for b in boxes):
            continue
        if table is not None and g.lowest_on_approach(gripper, table, cfg.approach_distance) < 0:
            continue
        grasps.append(g)
    t_end = time.perf_counter()
    timing = {"normals": t_normals - t0, "pairs": t_pairs - t_normals, "select": t_end - t_pairs,
              "total": t_end - t0}
    reason = None if grasps else "no antipodal pair fits the gripper"
    return GraspResult(NAME, grasps, timing, reason=reason,
                       extra={"n_antipodal_pairs": int(ok.sum()), "n_checked": n_checked})
