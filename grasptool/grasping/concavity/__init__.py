"""Grasping at the concave regions of a whole object (thesis chapter 5).

`plan(cloud, gripper, cfg) -> GraspResult`:

1. mesh the full cloud (Poisson or ball pivoting), its convex hull, the free space between
   them as a constrained Delaunay tetrahedralisation, and the concavity of every point as the
   shortest distance from the hull through that space (field.py, 5.2.1);
2. the salient concave points, split into single concavities by Euclidean clusters (5.2.2);
3. per concavity: OBB and its frame (5.2.3), projection on its XOY plane, the boundary from the
   concave hulls of the concavity and of the enlarged cloud with the distance rule of Eq 5.1,
   ordered; step points (Eq 5.2 / 5.3) and chords of the hand's width (5.2.4 - 5.2.5);
4. per chord: local frame, approach poses checked for collision against the cloud, Eq 5.4 line
   fits of the two grasp sides, force balance angle β (5.2.6);
5. the best grasp of each concavity, then overall (smallest β, then deepest enclosure).

The package: this module (the config, `plan`, `analyse` and the steps of one concavity),
`field.py` (mesh, hull, free space, shortest-path distances), `regions.py` (salient concavities,
boundary, step points), `grasps.py` (pose checks, force balance, contact normals) and `views.py`
(a full cloud of a mesh from virtual cameras).
"""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field
from scipy.spatial import cKDTree

from grasptool.cloud import Cloud
from grasptool.config import CONFIG_ROOT, load_model
from grasptool.grasping.concavity import field as cfield
from grasptool.grasping.concavity import grasps as cg
from grasptool.grasping.concavity import regions as cr
from grasptool.grasping.concavity.views import ViewsConfig
from grasptool.grasp_types import Grasp, GraspResult, Gripper
from grasptool.geometry.boxes import OrientedBox, pca_box
from grasptool.geometry.clusters import euclidean_clusters
from grasptool.geometry.voxels import voxel_first
from grasptool.perception.features import concave_hull_2d, project
from grasptool.strict_model import StrictModel

ALGORITHM = "concavity"


class MeshConfig(StrictModel):
    method: Literal["poisson", "ball_pivoting"] = "poisson"
    voxel: float = Field(0.004, ge=0, description="downsample the cloud before meshing (m); 0 = off")
    poisson_depth: int = Field(6, ge=4, le=10)
    poisson_linear_fit: bool = Field(False, description="Poisson iso-vertices placed by a linear fit (a little less CPU, another mesh)")
    density_quantile: float = Field(0.0, ge=0, lt=1)
    bpa_radii: tuple[float, ...] = Field((1.5, 3.0), description="ball radii as multiples of the point spacing")
    normal_k: int = Field(20, ge=5, le=100)
    decimate: Literal["cluster", "quadric", "none"] = "cluster"
    cluster_voxel: float = Field(0.005, gt=0, description="vertex clustering voxel (m)")
    target_vertices: int = Field(3000, ge=200, le=200_000, description="quadric decimation target")


class FreeSpaceConfig(StrictModel):
    method: Literal["tetgen", "delaunay"] = "tetgen"
    tetgen_switches: str = "pYQO0"
    hull_margin: float = Field(0.003, gt=0, description="outer hull offset (m)")
    hull_max_edge: float = Field(0.03, gt=0, description="hull triangles subdivided to this edge (m)")
    sample_spacing: float = Field(0.008, ge=0, description="extra free-space nodes on a grid (m); 0 = none")
    max_sweeps: int = Field(300, ge=1)


class RegionConfig(StrictModel):
    min_concavity: float = Field(0.008, gt=0, description="salient points are at least this concave (m)")
    salient_fraction: float = Field(0.5, gt=0, le=1, description="... and at least this fraction of the maximum")
    cluster_tolerance: float = Field(0.008, gt=0, description="Euclidean cluster distance (m)")
    cluster_voxel: float = Field(0.0025, ge=0, description="clusters link one point per voxel this size (m); 0 = all")
    min_normal_dot: float = Field(0.3, ge=-1, le=1, description="neighbours link only if their normals agree this much")
    min_points: int = Field(30, ge=3)
    max_regions: int = Field(8, ge=1)
    enlarged_fraction: float = Field(0.5, gt=0, le=1, description="enlarged cloud: concavity >= this x threshold")
    enlarged_radius: float | None = Field(None, gt=0, description="... within this of the concavity (m); default = max opening")
    enlarged_voxel: float = Field(0.004, ge=0)
    hull_ratio: float = Field(0.3, gt=0, le=1, description="shapely concave_hull ratio for both hulls")
    d_threshold: float = Field(0.006, gt=0, description="Eq 5.1 boundary distance threshold (m)")


class CandidateConfig(StrictModel):
    step: float = Field(0.01, gt=0, description="step length r along the boundary (m)")
    hand_width_fraction: float = Field(0.8, gt=0, le=1, description="chord length = this x max opening")
    approaches: tuple[Literal["in_plane", "front", "back"], ...] = ("in_plane", "front", "back")
    planes: tuple[Literal["xy", "xz", "yz"], ...] = Field(("xy", "xz", "yz"), min_length=1,
                                                       description="OBB face pairs tried in turn")
    depth_step: float = Field(0.0075, gt=0, description="fingertip depths tried every this along the approach (m)")
    advance: float = Field(0.02, ge=0, description="... from this beyond the chord / concavity plane (m)")
    max_retreat: float = Field(0.15, ge=0, description="... back to the object's near side, at most this far (m)")
    max_step_points: int = Field(60, ge=1)


class QualityConfig(StrictModel):
    collision_margin: float = Field(0.002, ge=0, description="clearance kept around the open gripper (m)")
    min_points_between: int = Field(15, ge=1)
    check_voxel: float = Field(0.0025, ge=0, description="cloud voxelised to this for the collision checks (m)")
    screen_voxel: float = Field(0.008, ge=0, description="first, coarser screening of all poses (m); 0 = off")
    line_band: float = Field(0.003, gt=0, description="contacts: points within this of the closing line (m)")
    side_strip: float = Field(0.002, gt=0, description="grasp sides: outline sampled in strips this wide (m)")
    max_beta_deg: float = Field(25.0, gt=0, le=90, description="force balance: reject sides less parallel")
    friction_mu: float = Field(0.4, gt=0, description="contact normals within atan(mu) of the closing line")
    contact_radius: float = Field(0.004, gt=0, description="normals averaged within this of a contact (m)")
    clearance: float = Field(0.01, ge=0, description="width = contact distance + this (m)")
    support_z: float | None = Field(None, description="table height: grippers may not reach below it")
    # the table as a plane [a, b, c, d] (normal up), from the scene context; wins over support_z
    support_plane: tuple[float, float, float, float] | None = None
    approach_distance: float = Field(0.10, ge=0, description="pre-grasp distance checked against the table (m)")


class ConcavityConfig(StrictModel):
    seed: int = 0
    max_grasps: int = Field(10, ge=1)
    analysis_threads: int = Field(2, ge=1, le=64, description="concavities analysed at once (the same grasps for any count)")
    mesh: MeshConfig = MeshConfig()
    free_space: FreeSpaceConfig = FreeSpaceConfig()
    regions: RegionConfig = RegionConfig()
    candidates: CandidateConfig = CandidateConfig()
    quality: QualityConfig = QualityConfig()
    views: ViewsConfig = ViewsConfig()  # how `fuse_views` makes a full cloud from a mesh (not used by plan)


DEFAULT_CONFIG = CONFIG_ROOT / "algorithms" / "concavity.yaml"


def load_config(path: str | Path | None = None, overrides: dict | None = None) -> ConcavityConfig:
    if path is None and DEFAULT_CONFIG.exists():
        path = DEFAULT_CONFIG
    return load_model(ConcavityConfig, path, overrides)


# ------------------------------------------------------------------------------- pipeline


def compute_concavity(cloud: Cloud, cfg: ConcavityConfig, timing: dict, mesh=None):
    """Concavity per cloud point (m), the field (mesh, hull, free space) and the normal of the
    mesh at each point."""
    pts = cloud.points
    t0 = time.perf_counter()
    if mesh is None:
        src, nrm = pts, cloud.normals
        if cfg.mesh.voxel > 0:
            first = voxel_first(pts, cfg.mesh.voxel)
            src = pts[first]
            nrm = None if nrm is None else nrm[first]
        mv, mf = cfield.reconstruct_mesh(src, nrm, cfg.mesh.method, poisson_depth=cfg.mesh.poisson_depth,
                                         poisson_linear_fit=cfg.mesh.poisson_linear_fit,
                                         density_quantile=cfg.mesh.density_quantile,
                                         bpa_radii_factors=cfg.mesh.bpa_radii, normal_k=cfg.mesh.normal_k,
                                         target_vertices=cfg.mesh.target_vertices, decimate=cfg.mesh.decimate,
                                         cluster_voxel=cfg.mesh.cluster_voxel)
    else:
        mv, mf = cfield.clean_mesh(np.asarray(mesh[0], float), np.asarray(mesh[1]))
    timing["mesh"] = time.perf_counter() - t0
    fs = cfg.free_space
    field = cfield.concavity_field(mv, mf, hull_margin=fs.hull_margin, hull_max_edge=fs.hull_max_edge,
                                   free_space=fs.method, tetgen_switches=fs.tetgen_switches,
                                   max_sweeps=fs.max_sweeps, sample_spacing=fs.sample_spacing,
                                   seed=cfg.seed, timing=timing)
    vals, nrm = cfield.values_at(pts, mv, mf, field.vertex_values, with_normals=True)
    return vals, field, nrm


def _stats(v: np.ndarray) -> dict:
    return {"n": int(v.size), "min": float(v.min()), "max": float(v.max()), "mean": float(v.mean()),
            "median": float(np.median(v))}


def plan(cloud: Cloud, gripper: Gripper, cfg: ConcavityConfig | None = None, *, mesh=None, scene=None) -> GraspResult:
    """Grasps across the boundaries of the salient concave regions of a whole (multi-view) cloud.

    Thesis chapter 5: the concavity of every point as its shortest distance from the outer
    convex hull through the free space (5.2.1), the salient regions (5.2.2), their OBB (5.2.3),
    the boundary of each region projected on the OBB's plane (5.2.4, Eq 5.1), chords of the
    hand's width from step points (5.2.5, Eq 5.2-5.3), then manipulability and force balance
    (5.2.6, Eq 5.4). docs/concavity.md maps each step to code.

    Parameters
    ----------
    cloud : Cloud
        The whole object (N, 3) in metres, e.g. fused from several views; normals optional (the
        reconstructed mesh's stand in).
    gripper : Gripper
        The hand whose width the chords take and whose open boxes are checked.
    cfg : ConcavityConfig, optional
        Mesh, free space, salience and grasp settings; default `configs/algorithms/concavity.yaml`.
    mesh : tuple of ((V, 3) ndarray, (F, 3) int ndarray), optional
        A surface mesh (m) that replaces the reconstruction (the `--mesh` option).
    scene : SceneContext, optional
        With a table, the open gripper stays above it at the grasp and along the approach.

    Returns
    -------
    GraspResult
        `grasps` best first, or none with `reason`; `features["concavity"]` the value (m) of
        every point; `extra["concavity"]` the regions and which free-space mesh ran.

    Examples
    --------
    >>> import numpy as np, trimesh
    >>> from grasptool.cloud import Cloud
    >>> from grasptool.grasping import concavity
    >>> from grasptool.grasp_types import load_gripper
    >>> torus = trimesh.load("clouds/meshes/torus.obj")
    >>> points, _ = trimesh.sample.sample_surface(torus, 20000, seed=0)
    >>> result = concavity.plan(Cloud(np.asarray(points)), load_gripper("lacquey_fetch"))
    >>> result.algorithm, len(result.grasps) > 0
    ('concavity', True)
    """
    cfg = cfg or load_config()
    if scene is not None and scene.table is not None:
        cfg = cfg.model_copy(update={"quality": cfg.quality.model_copy(update={"support_plane": tuple(scene.table_plane)})})
    import open3d  # noqa: F401  - loaded before the clock starts: import time is not a stage
    import tetgen  # noqa: F401

    t_all = time.perf_counter()
    timing: dict[str, float] = {}
    if len(cloud) < 50:
        return GraspResult(ALGORITHM, [], {"total": 0.0}, reason=f"too few points for a full cloud ({len(cloud)})")
    values, field, mesh_normals = compute_concavity(cloud, cfg, timing, mesh)
    if cloud.normals is None:  # the mesh's (outward) normals stand in for the cloud's
        cloud = cloud.with_points(cloud.points, normals=mesh_normals, colors=cloud.colors)

    t0 = time.perf_counter()
    result = analyse(cloud, values, gripper, cfg, mesh=(field.mesh_vertices, field.mesh_faces))
    timing["analysis"] = time.perf_counter() - t0
    timing["total"] = time.perf_counter() - t_all
    result.timing_s = timing
    result.features.update({
        "concavity": values,
        "mesh_vertices": field.mesh_vertices, "mesh_faces": field.mesh_faces,
        "mesh_concavity": field.vertex_values, "hull_vertices": field.hull_vertices,
    })
    result.extra.update({
        "concavity": {**_stats(values), "free_space": field.free.method, "n_tetrahedra": int(len(field.free.tets)),
                      "n_nodes": int(len(field.free.nodes)), "mesh_vertices": int(len(field.mesh_vertices)),
                      "sweeps": int(field.sweeps)},
    })
    if field.free.note:
        result.extra["concavity"]["free_space_note"] = field.free.note
    return result


def analyse(cloud: Cloud, values: np.ndarray, gripper: Gripper, cfg: ConcavityConfig, mesh=None) -> GraspResult:
    """Steps 5.2.2 - 5.2.6 on a cloud whose concavity is known. With the object's `mesh`
    (vertices, faces), the contacts are found by casting the closing line onto it; without, from
    the cloud's normals near the contacts."""
    rc, qc = cfg.regions, cfg.quality
    pts = cloud.points
    regions = cr.salient_regions(pts, values, rc.min_concavity, rc.salient_fraction, rc.cluster_tolerance,
                                 rc.min_points, cloud.normals, rc.min_normal_dot, rc.cluster_voxel)[: rc.max_regions]
    feats: dict = {"regions": [], "labels": np.full(len(pts), -1)}
    extra: dict = {"regions": []}
    if not regions:
        vmax = values.max(initial=0)
        if vmax < rc.min_concavity:
            reason = (f"no salient concavity (largest concavity {vmax * 1000:.1f} mm "
                      f"< min_concavity {rc.min_concavity * 1000:.1f} mm)")
        else:
            reason = f"no salient concavity of at least {rc.min_points} points"
        return GraspResult(ALGORITHM, [], reason=reason, features=feats, extra=extra)
    tree = cKDTree(pts) if mesh is None else None  # only the cloud-normal contacts (no mesh) query it
    normals = cloud.normals
    check_pts = voxel_points(pts, qc.check_voxel)
    caster = cg.ContactCaster(*mesh) if mesh is not None else None
    best: list[Grasp] = []

    def one(rid):
        idx, thr = regions[rid]
        return _analyse_region(rid, idx, pts, values, thr, normals, tree, gripper, cfg, check_pts, caster)

    for rid, (g, info, rf) in enumerate(_map_in_threads(one, range(len(regions)), cfg.analysis_threads)):
        feats["labels"][regions[rid][0]] = rid
        feats["regions"].append(rf)
        extra["regions"].append(info)
        best.extend(g)
    best.sort(key=lambda g: (g.metrics["beta_deg"], -g.metrics["depth"]))
    # one grasp per concavity first (the best of each), then the others by score
    firsts, rest, seen = [], [], set()
    for g in best:
        (rest if g.metrics["region"] in seen else firsts).append(g)
        seen.add(g.metrics["region"])
    grasps = (firsts + rest)[: cfg.max_grasps]
    reason = None
    if not grasps:
        reason = f"{len(regions)} salient concavities but no collision-free, force-balanced grasp"
    return GraspResult(ALGORITHM, grasps, reason=reason, features=feats, extra=extra)


def _map_in_threads(fn, items, threads: int) -> list:
    """[fn(i) for i in items], on up to `threads` threads, in the order of `items`. The regions'
    analyses share only read-only arrays and the mesh's ray-casting scene (built before), and
    spend much of their time in numpy, shapely and open3d calls that release the GIL (measured in
    docs/concavity.md). Threads, not processes: a process forked after open3d's thread pools have
    run can hang."""
    items = list(items)
    if threads <= 1 or len(items) <= 1:
        return [fn(i) for i in items]
    with ThreadPoolExecutor(min(threads, len(items)), thread_name_prefix="concavity") as pool:
        return list(pool.map(fn, items))


PLANES = {"xy": (0, 1, 2), "xz": (0, 2, 1), "yz": (1, 2, 0)}


def _analyse_region(rid, idx, pts, values, thr, normals, tree, gripper: Gripper, cfg: ConcavityConfig,
                    check_pts, caster=None):
    """5.2.3: the OBB's XOY plane first (its front and back faces are the least likely to
    collide); when no grasp survives there, the other two face pairs in turn."""
    box = pca_box(pts[idx])
    E = _enlarged_cloud(idx, pts, values, thr, normals, cfg.regions.enlarged_radius or gripper.max_opening,
                        cfg.regions)
    first = None
    for name in cfg.candidates.planes:
        p = PLANES[name]
        rot = box.rotation[:, p]
        if np.linalg.det(rot) < 0:
            rot = rot * np.array([1.0, 1.0, -1.0])
        obb = OrientedBox(box.center, rot, box.extents[list(p)])
        grasps, info, rf = _analyse_plane(rid, idx, pts, values, thr, normals, tree, gripper, cfg, check_pts,
                                          caster, obb, E)
        info["plane"] = name
        for g in grasps:
            g.metrics["plane"] = name
        if grasps:
            return grasps, info, rf
        first = first or (grasps, info, rf)
    return first


def _enlarged_cloud(idx, pts, values, thr, normals, radius: float, rc: RegionConfig) -> np.ndarray:
    """The enlarged cloud of Fig 5.8 b: the concavity grown into the less concave surface
    connected to it (normal-aware clusters of the points >= enlarged_fraction x threshold that
    contain it), within `radius` (the hand's reach) of it, downsampled. The same for every
    OBB plane of the concavity, so computed once."""
    # only points concave enough can join: the distance query is asked of those alone
    cand = np.flatnonzero(values >= rc.enlarged_fraction * thr)
    d_near, _ = cKDTree(pts[idx]).query(pts[cand], k=1, distance_upper_bound=radius)
    cand = cand[np.isfinite(d_near)]
    member = np.zeros(len(pts), bool)
    member[idx] = True
    nc = None if normals is None else normals[cand]
    parts = euclidean_clusters(pts[cand], rc.cluster_tolerance, 1, normals=nc, min_normal_dot=rc.min_normal_dot,
                               voxel=rc.cluster_voxel)
    enl = np.concatenate([cand[c] for c in parts if member[cand[c]].any()] or [idx])
    return voxel_points(pts[enl], rc.enlarged_voxel)


def _analyse_plane(rid, idx, pts, values, thr, normals, tree, gripper: Gripper, cfg: ConcavityConfig,
                   check_pts, caster, obb, E):
    rc, cc = cfg.regions, cfg.candidates
    P = pts[idx]
    v = values[idx]
    info = {"id": rid, "n_points": int(len(idx)), "threshold": float(thr), "concavity": _stats(v), "centroid": P.mean(axis=0).tolist(),
            "n_boundary": 0, "n_step_points": 0, "n_candidates": 0, "n_feasible": 0}
    rf: dict = {"id": rid, "indices": idx}
    axes = obb.rotation
    info["obb"] = {"center": obb.center.tolist(), "extents": obb.extents.tolist(), "rotation": axes.tolist()}
    rf["obb"] = obb
    local = project(P, obb.center, axes)
    xy = local[:, :2]
    z0 = float(np.median(local[:, 2]))
    exy = project(E, obb.center, axes)[:, :2]
    try:
        hull_c = concave_hull_2d(xy, rc.hull_ratio)
        hull_e = concave_hull_2d(np.vstack([exy, xy]), rc.hull_ratio)
    except ValueError:
        info["reason"] = "degenerate projection"
        return [], info, rf
    on_b = cr.boundary_points(hull_c, hull_e, rc.d_threshold)
    bxy = hull_c[on_b]
    info["n_boundary"] = int(len(bxy))
    rf.update(hull_c=_lift(hull_c, z0, obb), hull_e=_lift(hull_e, z0, obb))
    if len(bxy) < 2:
        info["reason"] = "no boundary points"
        rf["boundary"] = _lift(bxy, z0, obb)
        return [], info, rf
    chain = bxy[cr.order_boundary(bxy)]
    rf["boundary"] = _lift(chain, z0, obb)
    w = cc.hand_width_fraction * gripper.max_opening
    steps = cr.step_points(chain, cc.step, None, cc.max_step_points)
    info["n_step_points"] = int(len(steps))
    rf["step_points"] = _lift(steps, z0, obb)
    # thesis chords: from a step point to where the circle of the hand's width cuts the
    # boundary further on (none once the rest of the boundary is within the hand's width)
    P2, Q2, kind = [], [], []
    for p in steps:
        start = int(np.argmin(np.linalg.norm(chain - p, axis=1)))
        q, _ = cr.circle_hit(p, np.vstack([p, chain[start + 1:]]), w)
        if q is not None:
            P2.append(p)
            Q2.append(q)
            kind.append("chord")
    # across the boundary at every step point: closing along the boundary's normal, so one
    # finger goes into the concavity and one stays outside (rims, handles, a ring's tube)
    nrm2 = cr.chain_normals(chain, steps)
    P2.extend(steps - nrm2 * w / 2)
    Q2.extend(steps + nrm2 * w / 2)
    kind.extend(["across"] * len(steps))
    info["n_candidates"] = len(P2)
    Pc = _lift(np.array(P2), z0, obb)
    Qc = _lift(np.array(Q2), z0, obb)
    rf["chords"] = np.stack([Pc, Qc], axis=1)
    centre = _lift(xy.mean(axis=0)[None], z0, obb)[0]
    x, zin = cg.chord_frames(Pc, Qc, centre, axes[:, 2])
    mid = (Pc + Qc) / 2
    grasps = _evaluate(rid, mid, x, zin, obb, np.array(kind), pts, normals, tree, gripper, cfg,
                       check_pts, caster)
    info["n_feasible"] = len(grasps)
    if not grasps:
        info["reason"] = "no candidate passed the collision and force-balance checks"
    else:
        b = min(grasps, key=lambda g: (g.metrics["beta_deg"], -g.metrics["depth"]))
        info["best"] = {"beta_deg": b.metrics["beta_deg"], "sigma_deg": b.metrics["sigma_deg"],
                        "width": b.width, "position": b.position.tolist()}
    return grasps, info, rf


def voxel_points(points: np.ndarray, voxel: float) -> np.ndarray:
    """One point per voxel (the first in order): keeps surface points, deterministic."""
    return points[voxel_first(points, voxel)]


def _lift(xy: np.ndarray, z0: float, obb) -> np.ndarray:
    xy = np.asarray(xy, float).reshape(-1, 2)
    local = np.column_stack([xy, np.full(len(xy), z0)])
    return obb.center + local @ obb.rotation.T


@dataclass
class _Candidates:
    """Every approach pose of every chord: pose k is chord `chord[k]` approached along
    `approach[k]` (in_plane / front / back) with its fingertips `depth[k]` along it."""
    pose: cg.Pose
    chord: np.ndarray
    approach: list
    depth: np.ndarray


@dataclass
class _Feasible:
    """The poses that pass the collision checks, centred on their contacts (`pose`, with the
    check `chk` of those centred poses); `rows` are the candidates they came from, `ok` those
    whose width fits the gripper and that hold enough points."""
    pose: cg.Pose
    chk: cg.PoseCheck
    rows: np.ndarray
    width: np.ndarray
    ok: np.ndarray


def _evaluate(rid, mid, x, zin, obb, chord_kind, pts, normals, tree, gripper: Gripper,
              cfg: ConcavityConfig, check_pts: np.ndarray, caster=None) -> list[Grasp]:
    """All approach poses of all chords, checked on `check_pts` (the voxelised cloud); the
    feasible ones become grasps (5.2.6: manipulability, then force balance)."""
    qc = cfg.quality
    cands = _approach_poses(mid, x, zin, obb, check_pts, gripper, cfg.candidates)
    feas = _collision_free(cands.pose, check_pts, gripper, qc)
    if feas is None:
        return []
    js = np.flatnonzero(feas.ok)
    # fingertips end half the contact band back (see _grasp_rows): judge the contacts there
    tips = feas.pose.origin[js] - feas.pose.z[js] * (qc.line_band / 2)
    keep, angs = _contacts_within_cone(tips, feas, js, pts, normals, tree, caster, qc)
    rows = _grasp_rows(rid, cands, feas, js, tips, keep, angs, chord_kind, gripper, qc)
    kept = _dedupe(rows)
    # the rotations of all kept grasps in one conversion (the same values as one by one)
    grasps = Grasp.many_from_axes(*zip(*[r[:5] for r in kept])) if kept else []
    for g, r in zip(grasps, kept):
        g.metrics.update(r[5])
    return grasps


def _approach_poses(mid, x, zin, obb, check_pts, gripper: Gripper, cc: CandidateConfig) -> _Candidates:
    """Per approach (the chord's in-plane perpendicular `zin`, or through the OBB's front / back
    face), fingertip lines every `depth_step` from `advance` beyond the chord / concavity plane
    back as far as the object reaches towards the gripper (a rim above a deep inside)."""
    K = len(mid)
    normal = obb.rotation[:, 2]
    origins, xs, zs, kinds, depth = [], [], [], [], []
    for kind in cc.approaches:
        if kind == "in_plane":
            a = zin
        else:
            a = np.tile(normal if kind == "front" else -normal, (K, 1))
        am = a.mean(axis=0)
        am /= max(np.linalg.norm(am), 1e-12)
        reach = -((check_pts - mid.mean(axis=0)) @ am).min(initial=0.0)
        half_extent = float(np.abs(obb.rotation.T @ am) @ obb.extents / 2)  # the OBB's half size along am
        back = float(np.clip(min(reach, half_extent + gripper.finger_depth), 0.0, cc.max_retreat))
        for s in np.arange(-back, cc.advance + 1e-9, cc.depth_step):
            origins.append(mid + a * s)
            xs.append(x)
            zs.append(a)
            kinds.extend([kind] * K)
            depth.append(np.full(K, s))
    pose = cg.Pose(np.vstack(origins), np.vstack(xs), np.vstack(zs))
    return _Candidates(pose, np.tile(np.arange(K), len(depth)), kinds, np.concatenate(depth))


def _collision_free(pose: cg.Pose, check_pts: np.ndarray, gripper: Gripper, qc: QualityConfig) -> _Feasible | None:
    """Screen every pose on a coarse cloud (a point per coarse voxel stands for its neighbours,
    so the margin grows by the voxel's half diagonal), centre the survivors' fingers on their
    contacts and check those poses again on the whole voxelised cloud. None when no pose is free."""
    band = qc.line_band
    coarse = voxel_points(check_pts, qc.screen_voxel) if qc.screen_voxel > 0 else check_pts
    grow = 0.87 * qc.screen_voxel if qc.screen_voxel > 0 else 0.0
    chk = cg.check_poses(coarse, pose, gripper, max(qc.collision_margin, 0.0) + grow, band + grow, prescreen=8)
    cand = np.flatnonzero((chk.collisions == 0) & np.isfinite(chk.left) & (chk.n_between >= 1))
    if cand.size == 0:
        return None
    shift = (chk.left[cand] + chk.right[cand]) / 2
    pose2 = cg.Pose(pose.origin[cand] + pose.x[cand] * shift[:, None], pose.x[cand], pose.z[cand])
    chk2 = cg.check_poses(check_pts, pose2, gripper, qc.collision_margin, band, between=True)
    good = (chk2.collisions == 0) & np.isfinite(chk2.left) & (chk2.n_between >= qc.min_points_between)
    width = chk2.right - chk2.left + qc.clearance
    good &= (width >= gripper.min_opening) & (width <= gripper.max_opening)
    return _Feasible(pose2, chk2, cand, width, good)


def _contacts_within_cone(tips, feas: _Feasible, js, pts, normals, tree, caster, qc: QualityConfig):
    """The contact normals of the poses `js` at once, and which poses have both within the
    friction cone atan(mu) of the closing line: cast onto the mesh (`caster`), else from the
    cloud's normals near the contacts (a pose without normals there is kept). Each later test
    only drops poses, so their order does not change which survive."""
    X = feas.pose.x[js]
    cone = np.arctan(qc.friction_mu)
    if caster is not None:
        angs = caster.angles(tips, X, feas.width[js])
        return np.isfinite(angs).all(axis=1) & ~np.any(angs > cone, axis=1), angs
    chk = feas.chk
    contacts = np.stack([tips + X * chk.left[js, None], tips + X * chk.right[js, None]], axis=1)
    angs = cg.contact_normal_angles(pts, normals, tree, contacts, X, qc.contact_radius)
    return ~(np.isfinite(angs).all(axis=1) & np.any(angs > cone, axis=1)), angs


def _grasp_rows(rid, cands: _Candidates, feas: _Feasible, js, tips, keep, angs, chord_kind,
                gripper: Gripper, qc: QualityConfig) -> list[tuple]:
    """(position, closing, approach, width, score, metrics) of every kept pose whose two sides
    are parallel enough (Eq 5.4 force balance, β <= max_beta_deg) and whose open gripper stays
    above the table."""
    support = _support_plane(qc)
    max_beta = np.radians(qc.max_beta_deg)
    chk, pose = feas.chk, feas.pose
    rows = []
    for i in np.flatnonzero(keep):
        j = js[i]
        k = feas.rows[j]
        fit = cg.force_balance_sides(chk.between_xy[j], qc.side_strip)
        if fit is None or fit.beta > max_beta:
            continue
        if support is not None and not _above_support(pose.origin[j], pose.x[j], pose.z[j], gripper, support,
                                                      qc.approach_distance):
            continue
        metrics = {
            "region": int(rid), "approach": cands.approach[k], "candidate": str(chord_kind[cands.chord[k]]),
            "chord": int(cands.chord[k]), "depth": float(cands.depth[k]),
            "beta_deg": float(np.degrees(fit.beta)), "sigma_deg": float(np.degrees(fit.sigma)),
            "k_left": fit.k_left, "k_right": fit.k_right, "n_between": int(len(chk.between_xy[j])),
            "contact_angles_deg": [float(a) for a in np.degrees(angs[i])],
            "contact_width": float(chk.right[j] - chk.left[j]),
        }
        score = float(1.0 - fit.beta / (np.pi / 2))
        # the contacts were found up to line_band behind the fingertips: pull the tips back into
        # that band so the closing line runs through material, not along an edge (the retreat
        # only moves the fingers into the palm's checked-free volume)
        rows.append((tips[i], pose.x[j], pose.z[j], float(feas.width[j]), score, metrics))
    return rows


def _support_plane(qc) -> tuple | None:
    """The table as [a, b, c, d]: the scene's plane, else the legacy height of a z-up frame."""
    if qc.support_plane is not None:
        return qc.support_plane
    return None if qc.support_z is None else (0.0, 0.0, 1.0, -float(qc.support_z))


def _above_support(o, X, Z, gripper: Gripper, plane, approach_distance: float = 0.0) -> bool:
    """The open gripper stays above the table at the grasp and on its way in."""
    g = Grasp.from_axes(o, X, Z, gripper.max_opening, 0.0)
    return g.lowest_on_approach(gripper, plane, approach_distance) >= 0


def _dedupe(rows: list[tuple], pos_tol: float = 0.004, cos_tol: float = 0.98, keep: int = 30) -> list[tuple]:
    """Keep the best of near-identical grasps (same chord from a neighbouring depth/step), at
    most `keep` per concavity. Rows are (position, closing, approach, width, score, metrics),
    so only the kept ones become Grasps (building one costs more than judging it)."""
    rows = sorted(rows, key=lambda r: (r[5]["beta_deg"], -r[5]["depth"]))
    kept: list[tuple] = []
    axes: list[tuple] = []
    for r in rows:
        if len(kept) >= keep:
            break
        p, x, z = r[0], _unit(r[1]), _unit(r[2] - _unit(r[1]) * float(np.dot(r[2], _unit(r[1]))))
        if any(np.linalg.norm(p - q) < pos_tol and abs(x @ xq) > cos_tol and z @ zq > cos_tol
               for q, xq, zq in axes):
            continue
        kept.append(r)
        axes.append((p, x, z))
    return kept


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)
