"""Grasps for every object of a raw scene (`grasptool grasp`): segmentation in the scene's
working frame, then the algorithm on each object with the table it stands on.

Clusters that rise less than `min_height` above the table are what segmentation left of the
table (a warped edge, a patch past the RANSAC band): reported, not planned. With anything else
standing on the table (the other objects, and points segmentation made no object of) each
algorithm is asked for more grasps, and those whose open gripper would touch it along the
approach are dropped (grasptool.grasping.clearance).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from grasptool import grasping
from grasptool.errors import NoResultError
from grasptool.grasping.clearance import keep_clear, with_more_candidates
from grasptool.io.scene_grasps import object_record
from grasptool.perception.in_scene import segment_in_scene

# on a table with several objects each algorithm is asked for this many times its grasps, so that
# enough stay once those touching a neighbour are dropped
NEIGHBOUR_CANDIDATES = 4


@dataclass
class SceneGrasps:
    """What `plan_scene` found: the scene (with the segmented table), the table plane, the object
    clouds, per object its grasptool.grasping.Planned (None when it is table) and its JSON
    record, what segmentation said, and the time of each stage (s)."""

    scene: object
    plane: object
    objects: list
    planned: list
    records: list
    segmentation: dict
    timing_s: dict = field(default_factory=dict)


def plan_scene(cloud, scene, gripper, algorithm: str, cfg, seg_cfg, min_height: float = 0.01) -> SceneGrasps:
    """Segment `cloud` and plan algorithm `algorithm` (config `cfg`) on every object.

    Parameters
    ----------
    cloud : Cloud
        The whole scene, in its input frame.
    scene : SceneContext
        Its context (sensor, up, table); the segmented table replaces the table it gives.
    gripper : Gripper
    algorithm : a key of grasptool.grasping.ALGORITHMS.
    cfg : the algorithm's config.
    seg_cfg : SegmentConfig (select all clusters).
    min_height : clusters rising less than this above the table (m) are table, not objects.
    """
    timing = {}
    t = time.perf_counter()
    try:
        seg = segment_in_scene(cloud, scene, seg_cfg)
        objects, plane = seg.objects, seg.table
        seg_info = {"method": seg_cfg.method, "counts": seg.counts, "timing_s": seg.timing_s}
    except NoResultError as exc:
        objects, plane = [], None
        seg_info = {"method": seg_cfg.method, "reason": str(exc)}
    timing["segment"] = time.perf_counter() - t
    if plane is not None:
        scene = scene.with_table(plane.normal, plane.offset, "segment")
    t = time.perf_counter()
    planned, records = _plan_objects(objects, scene, gripper, algorithm, cfg, min_height,
                                     _standing_points(seg if objects else None, scene, min_height))
    timing["grasp"] = time.perf_counter() - t
    return SceneGrasps(scene, plane, objects, planned, records, seg_info, timing)


def _standing_points(seg, scene, min_height: float) -> np.ndarray:
    """Every down-sampled scene point standing at least `min_height` above the table: the
    objects, and what segmentation made no object of (clusters under min_points, stray points),
    which a gripper must not run into either. Without a table: the objects' points."""
    if seg is None:
        return np.zeros((0, 3))
    if scene.table is None:
        return np.concatenate([o.points for o in seg.objects])
    pts = seg.stages["downsample"].points
    return pts[scene.height(pts) >= min_height]


def _obstacles(standing: np.ndarray, obj: np.ndarray) -> np.ndarray:
    """`standing` without the object's own points (they are the same points, so 1 mm tells them)."""
    if len(standing) == 0:
        return standing
    d, _ = cKDTree(obj).query(standing, k=1, distance_upper_bound=1e-3)
    return standing[~np.isfinite(d)]


def _takes_obstacles(algorithm: str) -> bool:
    """Whether the algorithm's plan takes an `obstacles` argument."""
    import inspect

    return "obstacles" in inspect.signature(grasping.module(algorithm).plan).parameters


def _plan_objects(objects, scene, gripper, algorithm, cfg, min_height, standing):
    """(Planned or None per object, JSON record per object)."""
    heights = [None if scene.table is None else float(scene.height(o.points).max()) for o in objects]
    real = [h is None or h >= min_height for h in heights]
    planned_all, records = [], []
    for k, obj in enumerate(objects):
        if not real[k]:
            planned_all.append(None)
            records.append(object_record(k, obj, scene, reason=f"rises only {1000 * heights[k]:.0f} mm above "
                                         f"the table (< {1000 * min_height:.0f} mm): table, not an object"))
            continue
        others = _obstacles(standing, obj.points)
        # with anything else on the table, ask for more grasps: those that would touch it are dropped
        plan_cfg, wanted = with_more_candidates(cfg, NEIGHBOUR_CANDIDATES) if len(others) else (cfg, None)
        # an algorithm that takes the obstacles (cshape) searches around them; for every one, the
        # grasps that still touch them are dropped
        extra = {"obstacles": others} if len(others) and _takes_obstacles(algorithm) else {}
        planned = grasping.plan(algorithm, obj, gripper, scene, plan_cfg, **extra)
        if len(others):
            planned = keep_clear(planned, gripper, others, wanted, getattr(cfg, "approach_distance", 0.10))
        planned_all.append(planned)
        records.append(object_record(k, obj, scene, planned))
    return planned_all, records
