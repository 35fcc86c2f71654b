"""Pre-processing of thesis section 3.2.2 step 1: distance (pass-through) filter, voxel
down-sampling, RANSAC table-plane removal, clustering and object selection.

Clustering is locally convex connected patches over supervoxels (`lccp`, perception/lccp.py,
the default: it keeps touching and stacked objects apart), the thesis's Euclidean clustering
(`method: euclidean`), or region growing with a normal-smoothness constraint
(`region_growing`, perception/region_growing.py).

`segment(cloud, cfg)` returns a `Segmentation` with the chosen object cloud(s), every cluster,
the table plane, counts and per-stage timings. Pure computation: no files.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from pydantic import Field
from scipy.spatial import cKDTree

from grasptool.cloud import Cloud
from grasptool.strict_model import StrictModel
from grasptool.errors import NoResultError
from grasptool.geometry import clusters as geometry_clusters
from grasptool.geometry.planes import Plane, PlaneFit, fit_plane_ransac
from grasptool.geometry.voxels import voxel_downsample, voxel_keys  # noqa: F401 - also named here
from grasptool.perception.features import estimate_normals
from grasptool.perception.lccp import LCCPConfig, lccp_labels
from grasptool.perception.region_growing import RegionGrowingConfig, region_growing_labels



class DistanceFilter(StrictModel):
    enabled: bool = True
    center: Literal["viewpoint", "origin"] = "viewpoint"
    min_distance: float = Field(0.0, ge=0)
    max_distance: float = Field(2.0, gt=0)
    # optional pass-through box in the cloud frame: [[xmin, ymin, zmin], [xmax, ymax, zmax]]
    box: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None


class TableRemoval(StrictModel):
    enabled: bool = True
    distance_threshold: float = Field(0.004, gt=0, description="inlier distance to the plane (m)")
    iterations: int = Field(400, ge=1, le=100000)
    # Expected table normal in the cloud frame (e.g. [0,0,1] for a world frame with z up);
    # null = the largest plane. Planes tilted more than max_tilt_deg from it are ignored.
    normal_hint: tuple[float, float, float] | None = None
    max_tilt_deg: float = Field(25.0, gt=0, le=90)
    min_inlier_fraction: float = Field(0.05, ge=0, le=1, description="smaller planes are not a table")
    # also drop points on the far side of the table (seen through it / below it)
    remove_below: bool = True
    score_points: int = Field(4000, ge=100, description="points used to score RANSAC hypotheses")


class Clustering(StrictModel):
    enabled: bool = True
    tolerance: float = Field(0.015, gt=0, description="max gap between points of one cluster (m)")
    min_points: int = Field(30, ge=1)
    max_points: int | None = Field(None, ge=1)


class SegmentConfig(StrictModel):
    distance_filter: DistanceFilter = DistanceFilter()
    voxel_size: float = Field(0.004, ge=0, description="0 disables down-sampling")
    table: TableRemoval = TableRemoval()
    cluster: Clustering = Clustering()
    # how the points above the table are split into objects (see the module docstring)
    method: Literal["euclidean", "region_growing", "lccp"] = "lccp"
    region_growing: RegionGrowingConfig = RegionGrowingConfig()
    lccp: LCCPConfig = LCCPConfig()
    select: Literal["largest", "nearest", "all"] = "largest"
    seed: int = 0


@dataclass
class Segmentation:
    objects: list[Cloud]  # selected cluster(s), best first
    clusters: list[Cloud]  # every cluster, largest first
    table: Plane | None  # normal towards the sensor's side; its inlier count is counts['table_inliers']
    counts: dict = field(default_factory=dict)
    timing_s: dict = field(default_factory=dict)
    stages: dict = field(default_factory=dict)  # intermediate clouds for the log


def distance_filter(cloud: Cloud, cfg: DistanceFilter) -> np.ndarray:
    """Boolean mask of points within reach (thesis: remove points out of the arm's reach)."""
    pts = cloud.points
    keep = np.ones(len(pts), bool)
    if not cfg.enabled:
        return keep
    centre = cloud.viewpoint if cfg.center == "viewpoint" else np.zeros(3)
    # squared distance accumulated axis by axis: no (N, 3) temporary on large clouds
    d2 = np.zeros(len(pts))
    for j in range(3):
        d2 += (pts[:, j] - centre[j]) ** 2
    keep &= (d2 >= cfg.min_distance ** 2) & (d2 <= cfg.max_distance ** 2)
    if cfg.box is not None:
        for j in range(3):
            keep &= (pts[:, j] >= cfg.box[0][j]) & (pts[:, j] <= cfg.box[1][j])
    return keep


def ransac_plane(points: np.ndarray, cfg: TableRemoval, viewpoint: np.ndarray,
                 rng: np.random.Generator) -> Plane | None:
    """The table: the largest plane by RANSAC with the table-removal settings (adaptive,
    scored on `score_points` points, tilted at most `max_tilt_deg` from `normal_hint`), refined by
    least squares on its inliers, its normal towards `viewpoint`; None without one."""
    fit = _table_fit(points, cfg, viewpoint, rng)
    return None if fit is None else fit.plane


def _table_fit(points: np.ndarray, cfg: TableRemoval, viewpoint: np.ndarray,
               rng: np.random.Generator) -> PlaneFit | None:
    return fit_plane_ransac(points, cfg.distance_threshold, cfg.iterations, rng,
                            score_points=cfg.score_points, towards=viewpoint,
                            normal_hint=cfg.normal_hint, max_tilt_deg=cfg.max_tilt_deg)


def euclidean_clusters(points: np.ndarray, cfg: Clustering) -> list[np.ndarray]:
    """Connected components of the graph linking points closer than `tolerance` (PCL's
    Euclidean cluster extraction, grasptool.geometry.clusters), largest first (ties: smallest
    point index first); clusters outside [min, max] points dropped."""
    return geometry_clusters.euclidean_clusters(points, cfg.tolerance, cfg.min_points, cfg.max_points)


def groups_from_labels(labels: np.ndarray, cfg: Clustering) -> list[np.ndarray]:
    """Point indices of each label (label -1 = no group), largest first with ties broken by the
    smallest point index (deterministic); groups outside [min, max] points dropped."""
    n = len(labels)
    keep = labels >= 0
    if not keep.any():
        return []
    sizes = np.bincount(labels[keep])
    ok = sizes >= cfg.min_points
    if cfg.max_points is not None:
        ok &= sizes <= cfg.max_points
    first_index = np.full(len(sizes), n)
    np.minimum.at(first_index, labels[keep], np.flatnonzero(keep))
    order = [lab for lab in np.lexsort((first_index, -sizes)) if ok[lab]]
    # one stable sort instead of a scan of all points per group
    by_label = np.argsort(np.where(keep, labels, len(sizes)), kind="stable")
    bounds = np.r_[0, np.cumsum(sizes)]
    return [by_label[bounds[lab]:bounds[lab + 1]] for lab in order]


def cluster_groups(cloud: Cloud, cfg: SegmentConfig) -> list[np.ndarray]:
    """Split the points above the table into object groups with the configured method."""
    pts = cloud.points
    if cfg.method == "euclidean" or len(pts) < 3:
        return euclidean_clusters(pts, cfg.cluster)
    section = cfg.region_growing if cfg.method == "region_growing" else cfg.lccp
    normals, curvature = estimate_normals(pts, cloud.viewpoint, k=section.normal_neighbours)
    if cfg.method == "region_growing":
        labels = region_growing_labels(pts, normals, curvature, cfg.region_growing)
    else:
        labels = lccp_labels(pts, normals, cfg.lccp)
    return groups_from_labels(labels, cfg.cluster)


def segment(cloud: Cloud, cfg: SegmentConfig) -> Segmentation:
    rng = np.random.default_rng(cfg.seed)
    timing: dict[str, float] = {}
    counts: dict[str, int] = {"input": len(cloud)}
    stages: dict[str, Cloud] = {"input": cloud}

    t = time.perf_counter()
    in_reach = distance_filter(cloud, cfg.distance_filter)
    current = cloud if in_reach.all() else cloud.select(in_reach)  # no copy when all are kept
    timing["distance_filter"] = time.perf_counter() - t
    counts["after_distance_filter"] = len(current)
    stages["distance_filter"] = current
    if len(current) == 0:
        raise NoResultError("no points left after the distance filter "
                            f"({cfg.distance_filter.min_distance}-{cfg.distance_filter.max_distance} m "
                            f"from the {cfg.distance_filter.center})")

    t = time.perf_counter()
    current = current.select(voxel_downsample(current.points, cfg.voxel_size))
    timing["voxel_downsample"] = time.perf_counter() - t
    counts["after_downsample"] = len(current)
    stages["downsample"] = current

    plane = None
    t = time.perf_counter()
    if cfg.table.enabled:
        fit = _table_fit(current.points, cfg.table, current.viewpoint, rng)
        plane = None if fit is None else fit.plane
        # the table's size: its points within the threshold of the refitted plane
        inliers = 0 if plane is None else int((plane.distance(current.points) <= cfg.table.distance_threshold).sum())
        if plane is not None and inliers >= cfg.table.min_inlier_fraction * len(current):
            sd = plane.signed_distance(current.points)
            off_table = sd > cfg.table.distance_threshold
            if not cfg.table.remove_below:
                off_table |= sd < -cfg.table.distance_threshold
            stages["table"] = current.select(np.abs(sd) <= cfg.table.distance_threshold)
            current = current.select(off_table)
        else:
            plane = None
    timing["table_removal"] = time.perf_counter() - t
    counts["table_inliers"] = 0 if plane is None else inliers
    counts["after_table_removal"] = len(current)

    t = time.perf_counter()
    if cfg.cluster.enabled:
        groups = cluster_groups(current, cfg)
    else:
        groups = [np.arange(len(current))] if len(current) else []
    clusters = [current.select(g) for g in groups]
    timing["clustering"] = time.perf_counter() - t
    counts["clusters"] = len(clusters)
    if not clusters:
        raise NoResultError(f"no object cluster found (after table removal {len(current)} points; "
                            f"min_points={cfg.cluster.min_points}, tolerance={cfg.cluster.tolerance} m)")

    if cfg.select == "largest":
        objects = clusters[:1]
    elif cfg.select == "nearest":
        dist = [np.linalg.norm(c.points.mean(axis=0) - cloud.viewpoint) for c in clusters]
        objects = [clusters[int(np.argmin(dist))]]
    else:
        objects = clusters
    counts["selected_points"] = int(sum(len(o) for o in objects))
    timing["total"] = float(sum(timing.values()))
    return Segmentation(objects, clusters, plane, counts, timing, stages)


def label_scores(result_points: np.ndarray, input_points: np.ndarray, is_object: np.ndarray,
                 radius: float) -> dict:
    """Score a segmentation against ground-truth labels of the input points.

    object_kept: fraction of ground-truth object points with an output point within `radius`
    (down-sampling keeps one point per voxel, so compare by proximity, not identity);
    table_fraction: fraction of output points whose nearest input point is not object."""
    is_object = np.asarray(is_object, bool)
    out_tree = cKDTree(result_points)
    d, _ = out_tree.query(input_points[is_object], k=1, distance_upper_bound=radius)
    kept = float(np.mean(np.isfinite(d))) if is_object.any() else 1.0
    _, nearest = cKDTree(input_points).query(result_points, k=1)
    contamination = float(np.mean(~is_object[nearest])) if len(result_points) else 0.0
    return {"object_kept": kept, "table_fraction": contamination}
