"""Clearance of grasps against the other objects of a scene.

Each algorithm plans one object cloud and checks its gripper against that cloud and the table.
On a cluttered table the neighbours matter too: an open finger that comes down through the box
beside the mug, or, when a segmentation has cut one object into parts (a mug's handle apart
from its body), through the object's own other part. `grasptool grasp` therefore drops grasps
whose open gripper, swept along its approach, holds points of any other object.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from grasptool.grasp_types import Box, Grasp, Gripper

# the config keys under which the algorithms take the number of grasps they return
COUNT_KEYS = ("top_k", "max_grasps", "n_grasps")


def swept_boxes(grasp: Grasp, gripper: Gripper, approach_distance: float) -> list[Box]:
    """The open gripper's palm and fingers swept along the straight approach, from
    `approach_distance` (m) back to the grasp pose. The boxes share the grasp's rotation, whose
    z axis is the approach, so each swept volume is again a box: longer by the distance along its
    own z and centred half of it back."""
    back = np.array([0.0, 0.0, approach_distance / 2.0])
    return [Box(b.center - grasp.approach * back[2], b.rotation, b.half_extents + back, b.name)
            for b in grasp.gripper_boxes(gripper)]


def obstacle_hits(grasps: list[Grasp], gripper: Gripper, obstacles: np.ndarray,
                  approach_distance: float = 0.10) -> np.ndarray:
    """How many points of `obstacles` (M, 3) lie inside each grasp's swept open gripper.

    Parameters
    ----------
    grasps : the grasps to check, in the obstacles' frame.
    gripper : the gripper whose palm and fingers are swept.
    obstacles : points of everything the gripper must not touch (m).
    approach_distance : how far back along the approach the sweep starts (m).

    Returns
    -------
    (len(grasps),) int array.
    """
    hits = np.zeros(len(grasps), int)
    obstacles = np.asarray(obstacles, float).reshape(-1, 3)
    if len(obstacles) == 0 or not grasps:
        return hits
    tree = cKDTree(obstacles)
    for k, g in enumerate(grasps):
        inside = []
        for box in swept_boxes(g, gripper, approach_distance):
            near = np.asarray(tree.query_ball_point(box.center, float(np.linalg.norm(box.half_extents))), int)
            if len(near):
                inside.append(near[box.contains(obstacles[near])])
        hits[k] = len(np.unique(np.concatenate(inside))) if inside else 0  # a point in two boxes counts once
    return hits


def grasp_count_key(cfg) -> str | None:
    """The key of `cfg` that sets how many grasps the algorithm returns (None: it has none)."""
    return next((k for k in COUNT_KEYS if hasattr(cfg, k)), None)


def with_more_candidates(cfg, factor: int):
    """`cfg` asking for `factor` times as many grasps (so that some survive the neighbours), and
    the number it asked for before. A search that stops at its first grasp (cshape's
    `mode: first`) searches them all (`best`): the first may well touch a neighbour."""
    update = {"mode": "best"} if getattr(cfg, "mode", None) == "first" else {}
    key = grasp_count_key(cfg)
    count = None if key is None else int(getattr(cfg, key))
    if key is not None:
        update[key] = count * factor
    return (cfg.model_copy(update=update) if update else cfg), count


def keep_clear(planned, gripper: Gripper, obstacles: np.ndarray, keep: int | None,
               approach_distance: float = 0.10):
    """`planned` (a grasping.Planned) without the grasps whose swept gripper holds obstacle
    points, at most `keep` of the rest (None: all), and what was dropped in the result's extra
    (`neighbour_clearance`). A result left with no grasp says why."""
    from dataclasses import replace

    res = planned.result
    hits = obstacle_hits(res.grasps, gripper, obstacles, approach_distance)
    clear = np.flatnonzero(hits == 0)[:keep]
    extra = dict(res.extra or {})
    extra["neighbour_clearance"] = {"checked": len(res.grasps), "blocked": int((hits > 0).sum()),
                                    "obstacle_points": int(len(obstacles))}
    reason = res.reason
    if res.grasps and not len(clear):
        reason = (f"all {len(res.grasps)} grasps found would touch a neighbouring object "
                  "(its points lie in the open gripper's path)")
    result = replace(res, grasps=[res.grasps[i] for i in clear], extra=extra, reason=reason)
    working = planned.working
    if working is not None and len(working.grasps) == len(res.grasps):
        working = replace(working, grasps=[working.grasps[i] for i in clear], extra=extra, reason=reason)
    return replace(planned, result=result, working=working)
