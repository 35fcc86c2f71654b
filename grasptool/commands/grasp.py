"""`grasptool grasp`: a raw scene in, grasps for every object out (segment, then an algorithm).

The command a user with a sensor starts with: the cloud as the camera or the ROS driver wrote
it (camera frame, a bag with TF, or a world frame with --camera-pose / --extrinsics), the scene
context found once, `segment` (thesis 3.2.2 step 1) cutting the table and the objects, and the
chosen algorithm planning each object with the table it stands on.
"""

from __future__ import annotations

import functools
import time
from pathlib import Path

import click
import numpy as np

from grasptool import grasping, io, perception  # lazy packages: their modules load when first used
from grasptool.batch import Job, expand_inputs, plan_outputs, run_batch
from grasptool.commands.common import (batch_options, grasp_types, gripper_config_options, input_options,
                                       require_json_output)
from grasptool.commands.segment import plane_entity
from grasptool.config import default_config_path, load_model, resolve_named
from grasptool.errors import EXIT_NO_RESULT, EXIT_OK
from grasptool.io.atomic import AtomicGroup
from grasptool.perception.segment_methods import METHODS


def _grasp_job(job: Job, algorithm: str, gripper_ref: str, config_path: str | None, segment_path: str | None,
               method: str | None, read_opts, min_height: float = 0.01) -> int:
    require_json_output(job.output)
    t0 = time.perf_counter()
    gripper = grasp_types.load_gripper(gripper_ref)
    seg_cfg = load_model(perception.segment.SegmentConfig, segment_path or default_config_path("algorithms", "segment"),
                         {"select": "all", "method": method})
    cfg = grasping.load_config(algorithm, config_path)
    cloud, scene = read_opts.load(job.input, seed=seg_cfg.seed)
    read_s = time.perf_counter() - t0
    found = grasping.scene_plan.plan_scene(cloud, scene, gripper, algorithm, cfg, seg_cfg, min_height)
    timing = {"read": read_s, **found.timing_s, "total": time.perf_counter() - t0}
    sg = io.scene_grasps
    doc = sg.scene_document(algorithm=algorithm, input_path=job.input, cloud=cloud, scene=found.scene, gripper=gripper,
                            config=cfg, objects=found.records, segmentation=found.segmentation, timing_s=timing)
    with AtomicGroup() as group:  # the JSON and its log together, or neither
        sg.write_scene_grasps(group.path(job.output), doc)
        if job.log is not None:
            write_log(group.path(job.log), cloud, found.scene, found.plane, found.objects, found.planned, gripper)
    return EXIT_OK if doc["status"] == "ok" else EXIT_NO_RESULT


def write_log(path: Path, cloud, scene, plane, objects, planned, gripper, max_grippers: int = 3) -> None:
    """The scene, the table, each object in its own colour and its best grasps (the best of
    each in red), in the input's frame."""
    ml = io.mcaplog
    palette = np.array([[0.9, 0.3, 0.2], [0.2, 0.6, 0.9], [0.3, 0.8, 0.3], [0.9, 0.7, 0.1],
                        [0.7, 0.3, 0.8], [0.1, 0.8, 0.8]])
    frame = cloud.frame
    with ml.McapLog(path) as log:
        log.cloud("/grasp/input", cloud.points, frame=frame, t=0.0)
        if plane is not None:
            near = np.abs(cloud.points @ plane.normal + plane.offset) <= 0.005
            if near.sum() >= 3:
                log.scene("/grasp/table", [plane_entity(plane, cloud.points[near], frame)], t=0.5)
        for k, (obj, p) in enumerate(zip(objects, planned)):
            log.cloud(f"/grasp/objects/{k}", obj.points, colors=tuple(palette[k % len(palette)]), frame=frame, t=1.0)
            if p is None:  # not an object (see the JSON's reason)
                continue
            for j, g in enumerate(p.result.grasps[:max_grippers]):
                log.gripper(f"/grasp/objects/{k}/grasps/{j}", g, gripper, color=ml.BLUE if j else ml.RED, frame=frame,
                            t=2.0, id=f"object{k}_grasp{j}")
            label = f"object {k}: {len(p.result.grasps)} grasps" + (f" ({p.result.reason})" if p.result.reason else "")
            log.scene(f"/grasp/objects/{k}/label", [ml.entity(f"label{k}", ml.text(obj.points.mean(axis=0), label),
                                                              frame=frame)], t=2.0)
        log.log("info", f"{len(objects)} objects; up from {scene.sources.get('up')}, table from "
                        f"{scene.sources.get('table')}", t=2.0)


@click.command("grasp")
@click.argument("inputs", nargs=-1, required=True)
@batch_options
@input_options
@gripper_config_options("<algorithm>")
@click.option("--algorithm", "-a", type=click.Choice(sorted(grasping.ALGORITHMS)), default="auto", show_default=True,
              help="The algorithm that plans each object (thesis ch. 3 pca, 4 boundary, 5 concavity, 6 cshape; "
                   "random: the antipodal baseline; auto: several of them on one scale, docs/execute.md). auto "
                   "is the default: on real cluttered scenes it grasps more objects than any one of them "
                   "(results/tables/grasp_real.md).")
@click.option("--segment-config", "segment_path", type=click.Path(dir_okay=False), default=None,
              help="Segmentation YAML (default configs/algorithms/segment.yaml).")
@click.option("--method", type=click.Choice(METHODS), default=None,
              help="Segmentation's clustering method (default: the segment config's).")
@click.option("--min-height", type=click.FloatRange(min=0.0), default=0.01, show_default=True,
              help="Clusters rising less than this above the table (m) are table, not objects: not planned.")
def grasp(inputs, output, jobs, log, read_opts, gripper_ref, config_path, algorithm, segment_path, method,
          min_height):
    """Grasps for every object of a raw SCENE: the scene context (sensor pose, up, table) from the
    command line, the file or the data, then segmentation (distance filter, down-sampling, table
    removal, clusters) and the algorithm on each object with its table. Writes one JSON per scene
    (schema grasptool.scene-grasps/1) with an `objects` list; exit 3 when no object got a grasp."""
    grasp_types.load_gripper(gripper_ref)  # a bad gripper or config: one error before any input is read
    grasping.load_config(algorithm, config_path)
    gripper_path = str(resolve_named("grippers", gripper_ref))
    planned = plan_outputs(expand_inputs(inputs), output, ".grasps.json", log)
    fn = functools.partial(_grasp_job, algorithm=algorithm, gripper_ref=gripper_path, config_path=config_path,
                           segment_path=segment_path, method=method, read_opts=read_opts, min_height=min_height)
    return run_batch(planned, fn, jobs, label="grasp")
