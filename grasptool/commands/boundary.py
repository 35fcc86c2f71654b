"""`grasptool boundary`: grasps of flat objects from their main-plane boundary (thesis ch. 4)."""

from __future__ import annotations

import functools
from pathlib import Path

import click
import numpy as np

from grasptool import grasping, io  # lazy packages: their modules load when first used, not at --help
from grasptool.batch import Job, expand_inputs, plan_outputs, run_batch
from grasptool.commands.common import (all_candidates_option, batch_options, finish_grasp_job, grasp_types,
                                       gripper_config_options, input_options, log_grasps, require_json_output,
                                       top_k_option, warn_if_whole_scene)
from grasptool.config import resolve_named


def _boundary_job(job: Job, gripper_ref: str, config_path: str | None, overrides: dict, read_opts) -> int:
    require_json_output(job.output)
    gripper = grasp_types.load_gripper(gripper_ref)
    cfg = grasping.boundary.load_config(config_path, overrides)
    cloud, scene = read_opts.load(job.input)
    warn_if_whole_scene(job.input, cloud, scene)
    planned = grasping.plan("boundary", cloud, gripper, scene, cfg)
    return finish_grasp_job(job, cloud, planned, gripper, cfg, write_log, scene=scene)


def write_log(path: Path, cloud, result, gripper, max_grippers: int = 5) -> None:
    """Input cloud, the chapter-4 features (OBB, main plane, hull, step points, finger
    candidates with their grasping directions, gravity centre) and the best grasps."""
    ml = io.mcaplog
    frame = cloud.frame
    f = result.features
    with ml.McapLog(path) as log:
        log.cloud("/boundary/input", cloud.points, frame=frame, t=0.0)
        if "obb" in f:
            o = f["obb"]
            ax, ext = np.asarray(o["rotation"]), np.asarray(o["extents"])
            obb = grasp_types.Box(np.asarray(o["center"]), ax, ext / 2)
            ents = [ml.entity("obb", ml.box(obb, (0.6, 0.6, 0.6, 0.25)), frame=frame)]
            c0 = np.asarray(f["main_plane"]["origin"])
            corners = [c0 + ax[:, 0] * sx * ext[0] / 2 + ax[:, 1] * sy * ext[1] / 2
                       for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
            ents.append(ml.entity("main_plane", ml.line_strip(corners, ml.GREY, closed=True), frame=frame))
            log.scene("/boundary/obb", ents, t=0.1)
            log.cloud("/boundary/projected", f["projected"], colors=(0.4, 0.6, 1.0), frame=frame, t=0.2)
            hull = ml.line_strip(f["hull"], ml.GREEN, closed=True)
            log.scene("/boundary/hull", [ml.entity("hull", hull, frame=frame)], t=0.3)
            steps = [ml.sphere(p, 0.002, ml.RED) for p in f["step_points"]]
            log.scene("/boundary/step_points", [ml.entity("step_points", *steps, frame=frame)], t=0.4)
            fc = np.asarray(f["finger_candidates"])
            if len(fc):
                mids = fc.mean(axis=1)
                dirs = np.stack([mids, mids + 0.01 * np.asarray(f["finger_directions"])], axis=1)
                log.scene("/boundary/finger_candidates", [
                    ml.entity("fingers", ml.line_list(fc, (0.6, 0.2, 0.8, 1.0), 0.003), frame=frame),
                    ml.entity("directions", ml.line_list(dirs, ml.BLUE, 0.001), frame=frame)], t=0.5)
            gravity = ml.sphere(f["gravity_center"], 0.004, ml.YELLOW)
            log.scene("/boundary/gravity_center", [ml.entity("gravity", gravity, frame=frame)], t=0.6)
        log_grasps(log, "/boundary", result, gripper, frame, max_grippers)


@click.command("boundary")
@click.argument("inputs", nargs=-1, required=True)
@batch_options
@input_options
@gripper_config_options("boundary")
@all_candidates_option()
@click.option("--include-rejected", is_flag=True, default=False,
              help="Also list the candidates within the grasp range that failed a criterion (extra.rejected_candidates).")
@click.option("--step-radius", type=float, default=None, help="r of Eq 4.1: spacing of the finger candidates (m).")
@top_k_option("max_grasps", help="Grasps written (after de-duplication).", config=("algorithms", "boundary"),
              key="max_grasps")
def boundary(inputs, output, jobs, log, read_opts, gripper_ref, config_path, all_candidates,
             include_rejected, step_radius, max_grasps):
    """Grasps for flat objects from the boundary of their main plane (thesis chapter 4): finger
    candidates along the concave hull, pairs filtered by force balance, torque, grasp range,
    variance and operability, ranked by the distance of the gravity centre to the grasp line.
    Writes one grasp JSON per input; exit 3 when no pair passes."""
    overrides = {"all_candidates": True if all_candidates else None,
                 "include_rejected": True if include_rejected else None, "step_radius": step_radius,
                 "max_grasps": max_grasps}
    grasp_types.load_gripper(gripper_ref)  # bad gripper or config: one error before any input is read
    grasping.boundary.load_config(config_path, overrides)
    gripper_path = str(resolve_named("grippers", gripper_ref))
    planned = plan_outputs(expand_inputs(inputs), output, ".json", log)
    fn = functools.partial(_boundary_job, gripper_ref=gripper_path, config_path=config_path,
                           overrides=overrides, read_opts=read_opts)
    return run_batch(planned, fn, jobs, label="boundary")
