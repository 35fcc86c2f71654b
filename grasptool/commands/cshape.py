"""`grasptool cshape`: C-shape configuration-space grasping (thesis chapter 6.2)."""

from __future__ import annotations

import functools
from pathlib import Path

import click
import numpy as np

from grasptool import grasping, io  # lazy packages: their modules load when first used, not at --help
from grasptool.batch import Job, expand_inputs, plan_outputs, run_batch
from grasptool.commands.common import (ConfigDefault, all_candidates_option, batch_options, finish_grasp_job,
                                       grasp_types, gripper_config_options, input_options, log_grasps,
                                       require_json_output, top_k_option, warn_if_whole_scene)
from grasptool.config import resolve_named


# colour of each rejection reason in the log: one for each name in grasptool.grasping.cshape.REASONS
# (tests/test_reason_colors.py fails when the two differ)
REASON_COLORS = {
    "ok": (0.2, 0.8, 0.3, 1.0), "overhang": (0.6, 0.3, 0.8, 1.0), "collision": (0.9, 0.2, 0.2, 1.0),
    "collision_unseen": (1.0, 0.55, 0.1, 1.0), "table": (0.5, 0.35, 0.2, 1.0), "empty": (0.6, 0.6, 0.6, 1.0),
    "too_narrow": (0.3, 0.9, 0.9, 1.0), "few_side_points": (0.8, 0.8, 0.8, 1.0), "variance": (0.95, 0.8, 0.1, 1.0),
    "unbalanced": (0.9, 0.3, 0.7, 1.0), "gripper_collision": (0.2, 0.3, 0.9, 1.0),
    "too_wide": (0.6, 0.2, 0.1, 1.0),
}


def load_config(path: str | None, overrides: dict):
    return grasping.cshape.config.load_config(path, overrides)


def _cshape_job(job: Job, gripper_ref: str, config_path: str | None, overrides: dict, read_opts) -> int:
    require_json_output(job.output)
    gripper = grasp_types.load_gripper(gripper_ref)
    cfg = load_config(config_path, overrides)
    cloud, scene = read_opts.load(job.input, seed=cfg.seed)
    warn_if_whole_scene(job.input, cloud, scene)
    planned = grasping.plan("cshape", cloud, gripper, scene, cfg)
    return finish_grasp_job(job, cloud, planned, gripper, cfg, write_log, scene=scene)


def write_log(path: Path, cloud, result, gripper, max_cshapes: int = 4000, max_grippers: int = 5) -> None:
    """The input cloud, the normals, the boundary and the manmade unseen part, the table, every
    tested C-shape coloured by the reason it was rejected (one entity per reason), and the
    chosen grasps as gripper boxes."""
    ml = io.mcaplog
    frame = cloud.frame
    f = result.features
    with ml.McapLog(path) as log:
        log.cloud("/cshape/input", cloud.points, frame=frame, t=0.0)
        if "cloud" in f:
            log.cloud("/cshape/object", f["cloud"], colors=(0.3, 0.8, 0.4), frame=frame, t=0.1)
        if "normals" in f:
            p, n = f["normals"]["points"], f["normals"]["normals"]
            lines = ml.line_list(np.stack([p, p + 0.02 * n], axis=1), ml.RED, 0.001)
            log.scene("/cshape/normals", [ml.entity("normals", lines, frame=frame)], t=0.2)
        if "boundary" in f:
            log.cloud("/cshape/boundary", f["boundary"], colors=(0.9, 0.2, 0.2), frame=frame, t=0.3)
        if "unseen" in f:
            log.cloud("/cshape/unseen", f["unseen"], colors=(1.0, 0.55, 0.1), frame=frame, t=0.3)
        if "table" in f:
            n, d = np.asarray(f["table"][:3]), f["table"][3]
            centre = f["cloud"].mean(axis=0)
            centre = centre - n * (centre @ n + d)
            u = np.cross(n, np.eye(3)[int(np.argmin(np.abs(n)))])
            u /= np.linalg.norm(u)
            v = np.cross(n, u)
            sq = [centre + 0.2 * (a * u + b * v) for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
            log.scene("/cshape/table", [ml.entity("table", ml.line_strip(sq, ml.GREY, closed=True), frame=frame)],
                      t=0.3)
        cs = f.get("cshapes")  # grasping.cshape.candidates.CandidateTable
        if cs is not None and len(cs):
            poly = grasping.cshape.geometry.c_polygon(cs.shape)
            ents = []
            for code, name in enumerate(cs.reasons):
                idx = np.flatnonzero(cs.reason == code)[:max_cshapes]
                if len(idx) == 0:
                    continue
                # (candidates, polygon vertices, 3): the C in its YOZ plane at x = 0
                pts = (cs.centre[idx, None, :] + poly[None, :, 0:1] * cs.y[idx, None, :]
                       + poly[None, :, 1:2] * cs.z[idx, None, :])
                seg = np.stack([pts, np.roll(pts, -1, axis=1)], axis=2).reshape(-1, 2, 3)
                lines = ml.line_list(seg, REASON_COLORS.get(name, ml.GREY), 0.0007)
                ents.append(ml.entity(f"cshape_{name}", lines, frame=frame))
            log.scene("/cshape/candidates", ents, t=0.5)
        if result.grasps:
            g = result.grasps[0]
            label = ml.text(g.position + 0.03 * -g.approach, f"σ={g.metrics.get('sigma', 0):.3f} w={g.width:.3f}")
            log.scene("/cshape/label", [ml.entity("label", label, frame=frame)], t=1.0)
        log_grasps(log, "/cshape", result, gripper, frame, max_grippers,
                   note=f"; rejected {result.extra.get('rejected', {})}")


@click.command("cshape")
@click.argument("inputs", nargs=-1, required=True)
@batch_options
@input_options
@gripper_config_options("cshape")
@click.option("--mode", type=click.Choice(["first", "best"]), default=None, cls=ConfigDefault,
              config=("algorithms", "cshape"), key="mode",
              help="first: the thesis's random search until a normal yields a grasp; best: rank every candidate.")
@click.option("--rank", type=click.Choice(["sigma", "gravity", "gravity-sigma", "learned"]), default=None,
              cls=ConfigDefault, config=("algorithms", "cshape"), key="rank",
              help="Order of the passing candidates: sigma (the thesis's force balance), gravity (nearest "
                   "the centre first), gravity-sigma, learned (docs/cshape.md). Implies --mode best "
                   "(with --mode first it is an error: that mode takes the first candidate that passes).")
@top_k_option("top_k", config=("algorithms", "cshape"), key="top_k")
@click.option("--seed", type=int, default=None, cls=ConfigDefault, config=("algorithms", "cshape"), key="seed",
              help="Seed of the random normal order.")
@all_candidates_option(implies="--mode best: every normal is searched")
@click.option("--include-rejected", is_flag=True, default=False,
              help="Also list every tested C-shape with the reason it was rejected ('ok' when it passed) "
                   "under extra.tested_candidates.")
def cshape(inputs, output, jobs, log, read_opts, gripper_ref, config_path, mode, rank, top_k, seed,
           all_candidates, include_rejected):
    """C-shape grasping (thesis chapter 6.2): the gripper as a C-shape, configured along the
    object's normals at angles δ about each, centred by the YOZ projection, rejected when cloud
    or manmade unseen points fall inside it, then by local variance and force balance.
    Writes one grasp JSON per input; exit 3 when no C-shape passes."""
    if rank is not None or all_candidates:  # an order, or all of them, means every candidate is ranked
        if mode == "first":
            what = "--rank orders" if rank is not None else "--all-candidates lists"
            raise click.UsageError(f"{what} the candidates of --mode best; --mode first keeps the first "
                                   "candidate that passes (drop one of the two)")
        mode = "best"
    overrides = {"mode": mode, "rank": rank, "top_k": top_k, "seed": seed,
                 "all_candidates": True if all_candidates else None,
                 "include_rejected": True if include_rejected else None}
    grasp_types.load_gripper(gripper_ref)  # bad gripper or config: one error before any input is read
    load_config(config_path, overrides)
    gripper_path = str(resolve_named("grippers", gripper_ref))
    planned = plan_outputs(expand_inputs(inputs), output, ".json", log)
    fn = functools.partial(_cshape_job, gripper_ref=gripper_path, config_path=config_path,
                           overrides=overrides, read_opts=read_opts)
    return run_batch(planned, fn, jobs, label="cshape")
