"""A literal, per-candidate version of the C-shape search: the baseline that `bench_cshape.py`
times against `cshape.plan`, and the cross-check that the vectorised search computes the same
centres and rejections.

It follows the thesis's steps as written: normals for every point of the cloud (step 2), then
the normal of the nearest point to each down-sampled point (step 3); for each normal and each
angle δ_k a Python loop body that takes the slab, builds the convex hull of its YOZ projection
and the r1 circles of Eq 6.9 (step 5), and tests the points against C_c (step 6). The steps
after the collision test are shared with `cshape` (they run on the few survivors).
"""

from __future__ import annotations

import time

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from grasptool.cloud import Cloud
from grasptool.grasping import cshape as C
from grasptool.grasping.cshape.config import CShapeConfig
from grasptool.grasping.cshape.geometry import in_approach_path, inside_cshape
from grasptool.grasping.cshape.screen import frames
from grasptool.grasp_types import GraspResult, Gripper
from grasptool.perception.features import estimate_normals


def hull_centre(y: np.ndarray, z: np.ndarray, r1: float) -> float:
    """Eq 6.9 over the convex hull vertices of the YOZ projection with |y| <= r1."""
    pts = np.column_stack([y, z])
    try:
        verts = pts[ConvexHull(pts).vertices] if len(pts) >= 3 else pts
    except QhullError:  # colinear projection: every point is on the hull
        verts = pts
    verts = verts[np.abs(verts[:, 0]) <= r1]
    if len(verts) == 0:
        return -np.inf
    return float(np.max(verts[:, 1] - np.sqrt(r1**2 - verts[:, 0] ** 2)))


def evaluate_normal_loop(setup: C.SearchSetup, p, n, a) -> C.CandidateTable:
    """`cshape.evaluate_normal` one candidate at a time (same outputs)."""
    c, cfg = setup.c, setup.cfg
    K = len(setup.angles)
    fr = frames(n[None], a[None], setup.angles)
    xk, yk = fr.x[0], fr.y[0]
    table = C.CandidateTable.allocate(c, setup.angles, p[None], n[None], fr, np.array([-1]))
    reason, zcs, coll_visible, coll_unseen = table.reason, table.zc, table.coll_visible, table.coll_unseen
    q = setup.obstacles - p
    is_vis = np.arange(len(q)) < setup.n_visible
    for k in range(K):
        X, Y, Z = q @ xk[k], q @ yk[k], q @ n
        slab = np.abs(X) <= c.w / 2
        # points whose hull vertex could matter: the slab of this candidate
        zc = hull_centre(Y[slab & (np.abs(Y) <= c.r1)], Z[slab & (np.abs(Y) <= c.r1)], c.r1) if slab.any() else -np.inf
        zc = max(zc, -c.r1)
        zcs[k] = zc
        if zc > c.r1:
            reason[k] = C.R["overhang"]
            continue
        hit = slab & (inside_cshape(Y, Z, X, c, zc) | in_approach_path(Y, Z, X, c, zc))
        coll_visible[k] = int((hit & is_vis).sum())
        coll_unseen[k] = int((hit & ~is_vis).sum())
        if coll_visible[k]:
            reason[k] = C.R["collision"]
        elif coll_unseen[k]:
            reason[k] = C.R["collision_unseen"]
        elif setup.table is not None:
            ol = setup.outline
            world = [p + sx * c.w / 2 * xk[k] + (zc + oz) * n + oy * yk[k] for sx in (-1, 1) for oy, oz in ol]
            if setup.table.height(np.array(world)).min() < cfg.table.clearance:
                reason[k] = C.R["table"]
    table.centre[:] = p + zcs[:, None] * n
    C.finish_rows(setup, table, np.array([0]))
    return table


def plan_reference(cloud: Cloud, gripper: Gripper, cfg: CShapeConfig | None = None) -> GraspResult:
    """`cshape.plan` with dense normals and the per-candidate loop (mode "best" only ranks
    the same way; "first" stops at the same normal)."""
    cfg = cfg or CShapeConfig()
    t0 = time.perf_counter()
    timing: dict = {}
    scene, normals, why = C.prepare(cloud, gripper, cfg, timing, {})
    if scene is None:
        return GraspResult(C.ALGORITHM, [], timing, why)
    sel, nrm, axes = normals
    t = time.perf_counter()
    dense, _ = estimate_normals(scene.points, cloud.viewpoint, cfg.normal_k, scene.tree)  # step 2 as written
    _, nearest = scene.tree.query(scene.points[sel])  # step 3: the nearest point's normal
    nrm = dense[nearest]
    timing["normals"] += time.perf_counter() - t
    t = time.perf_counter()
    order = np.random.default_rng(cfg.seed).permutation(len(sel)) if cfg.mode == "first" else np.arange(len(sel))
    if cfg.max_normals is not None:
        order = order[: cfg.max_normals]
    found = []
    for rank, i in enumerate(order):
        res = evaluate_normal_loop(scene, scene.points[sel[i]], nrm[i], axes[i])
        for k, g in sorted(res.grasps.items()):
            g.metrics = {"sigma": float(res.sigma[k]), "normal_index": int(i), "delta": float(res.delta[k])}
            found.append((round(float(res.sigma[k]), 9), round(float(res.variance[k]), 12), rank, k, g))
        if cfg.mode == "first" and found:
            break
    timing["search"] = time.perf_counter() - t
    found.sort(key=lambda f: f[:4])
    timing["total"] = time.perf_counter() - t0
    grasps = [f[4] for f in found[: cfg.top_k]]
    return GraspResult(C.ALGORITHM, grasps, timing, None if grasps else "no grasp")
