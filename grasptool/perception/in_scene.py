"""Segmentation in the scene's working frame (z up, on the table; grasptool.scene).

Down-sampling grids and the table search are tied to the axes of the frame they run in; run in
the working frame they give the same objects whether the cloud came in a camera's optical frame
or in a world frame, and the table is searched about the known up. Everything returned is in
the input cloud's frame again.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from grasptool.cloud import Cloud
from grasptool.perception.segment import Plane, SegmentConfig, Segmentation, segment
from grasptool.scene import SceneContext, transform_cloud


def scene_config(cloud: Cloud, scene: SceneContext, cfg: SegmentConfig) -> tuple[Cloud, SegmentConfig]:
    """The cloud seen from the scene's sensor and the table searched about the scene's up (a
    world-frame cloud with no viewpoint in its file would otherwise have its table oriented
    towards the origin, which may lie below it)."""
    if scene.sources.get("viewpoint") == "estimated":
        cloud = replace(cloud, viewpoint=scene.viewpoint)
    if scene.up is not None and cfg.table.normal_hint is None:
        cfg = cfg.model_copy(update={"table": cfg.table.model_copy(update={"normal_hint": tuple(scene.up)})})
    return cloud, cfg


def _plane_back(plane: Plane | None, pose: np.ndarray) -> Plane | None:
    return None if plane is None else plane.transformed(pose)


def segment_in_scene(cloud: Cloud, scene: SceneContext, cfg: SegmentConfig) -> Segmentation:
    """`segment` run in the scene's working frame when it has one (else in the cloud's frame,
    guided by the scene's up and sensor); objects, clusters, stages and the table come back in
    the cloud's frame.

    Raises NoResultError as `segment` does."""
    seen, cfg = scene_config(cloud, scene, cfg)
    pose = scene.working_frame()
    if pose is None or cfg.distance_filter.box is not None:  # a box is given in the cloud's own axes
        return segment(seen, cfg)
    work = transform_cloud(seen, np.linalg.inv(pose), frame=f"{cloud.frame}/working")
    cfg = cfg.model_copy(update={"table": cfg.table.model_copy(update={"normal_hint": (0.0, 0.0, 1.0)})})
    seg = segment(work, cfg)

    def back(c):
        if not isinstance(c, Cloud):
            return c
        if c is work:  # a stage that is the whole input: the caller's cloud, not a 2nd transform
            return seen
        out = transform_cloud(c, pose, frame=cloud.frame)
        return replace(out, viewpoint=seen.viewpoint, viewpoint_rotation=seen.viewpoint_rotation)

    return replace(seg, objects=[back(o) for o in seg.objects], clusters=[back(c) for c in seg.clusters],
                   table=_plane_back(seg.table, pose), stages={k: back(v) for k, v in seg.stages.items()})
