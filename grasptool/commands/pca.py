"""`grasptool pca`: PCA-frame grasping on single-view or two-camera clouds (thesis chapter 3)."""

from __future__ import annotations

import functools
from dataclasses import replace
from pathlib import Path

import click
import numpy as np

from grasptool import grasping, io, perception  # lazy packages: their modules load when first used
from grasptool.batch import Job, expand_inputs, plan_outputs, run_batch, warn
from grasptool.commands.common import (all_candidates_option, batch_options, finish_grasp_job, grasp_types,
                                       input_options, parse_vector, top_k_option, warn_if_whole_scene)
from grasptool.config import default_config_path, load_model
from grasptool.errors import InputError
from grasptool.geometry.rotations import matrix_to_quat
from grasptool.perception.sidecar import sidecar_rescan, sidecar_table, sidecar_viewpoints


def parse_two_camera(value: str | None):
    """--two-camera: 'sidecar' (each input's own <stem>.gt.json), a sidecar path, or
    'x,y,z;x,y,z' (hand camera; head camera)."""
    if value is None:
        return None
    text = value.strip()
    if text == "sidecar":
        return "sidecar"
    if ";" in text:
        parts = [p for p in text.split(";") if p.strip()]
        if len(parts) != 2:
            raise click.BadParameter(f"--two-camera needs two viewpoints 'x,y,z;x,y,z', got {value!r}")
        return np.stack([parse_vector(p, 3, "--two-camera viewpoint") for p in parts])
    if not Path(text).exists():
        raise click.BadParameter(f"--two-camera: {text}: no such sidecar file (or give 'x,y,z;x,y,z' or 'sidecar')")
    return Path(text)


def _pca_job(job: Job, cfg, gripper, read_opts, two_camera, all_candidates: bool,
             rescan_mode: bool | None, do_segment: bool, table_plane) -> int:
    cloud, scene = read_opts.load(job.input)
    if do_segment:
        seg_cfg = load_model(perception.segment.SegmentConfig, default_config_path("algorithms", "segment"))
        seg = perception.segment.segment(cloud, seg_cfg)
        cloud = seg.objects[0]
        if table_plane is None and seg.table is not None:
            table_plane, source = np.r_[seg.table.normal, seg.table.offset], "segment"
    elif table_plane is not None:
        source = "given"
    if table_plane is None and scene.table is None:
        table_plane, source = sidecar_table(job.input), "file"
    if table_plane is not None:
        plane = np.asarray(table_plane, float)
        if scene.up is not None and plane[:3] @ scene.up < 0:
            plane = -plane
        scene = replace(scene, table=plane, up=scene.up if scene.up is not None else plane[:3],
                        sources={**scene.sources, "table": source})
    viewpoints = None
    if isinstance(two_camera, str) and two_camera == "sidecar":
        viewpoints = sidecar_viewpoints(job.input)
    elif isinstance(two_camera, Path):
        viewpoints = sidecar_viewpoints(two_camera)
    elif two_camera is not None:
        viewpoints = two_camera
    rescan = None
    if viewpoints is None and rescan_mode is not False:
        rescan = sidecar_rescan(job.input)
        if rescan is None and rescan_mode:
            raise InputError(f"{job.input}: --rescan needs a ground-truth sidecar with the object's mesh")
    warn_if_whole_scene(job.input, cloud, scene)
    planned = grasping.plan("pca", cloud, gripper, scene, cfg, viewpoints=viewpoints, all_candidates=all_candidates,
                            rescan=rescan)
    if scene.table is not None:
        planned.result.extra["table_plane"] = scene.table_plane
    planned.working.extra["features"] = grasping.pca.drawable_features(planned.working)
    return finish_grasp_job(job, cloud, planned, gripper, cfg, _write_log, scene=scene)


def _write_log(path: Path, cloud, result, gripper) -> None:
    ml = io.mcaplog
    frame = cloud.frame
    feats = result.extra.get("features", {})
    with ml.McapLog(path) as log:
        log.cloud("/pca/input", cloud.points, frame=frame, t=0.0)
        f = result.features.get("views", {}).get(result.grasps[0].metrics["viewpoint"]) \
            if "views" in result.features and result.grasps else result.features
        if "axes" in f:
            q = _quat(f["axes"])
            log.transform(frame, "pca_object", f["centroid"], q, t=0.0)
            # Scan lines from leftmost to rightmost crossing: green inside a graspable zone.
            ys, lft, rgt = np.asarray(f["scan_y"]), np.asarray(f["scan_left"]), np.asarray(f["scan_right"])
            ok = np.isfinite(lft)
            ends = np.stack([np.c_[lft, ys, 0 * ys], np.c_[rgt, ys, 0 * ys]], axis=1)[ok]
            ends = f["centroid"] + ends @ np.asarray(f["axes"]).T
            zone = np.asarray(f["zone"])[ok] >= 0
            lines = [ml.line_list(ends[m].reshape(-1, 3), rgba, 0.0008)
                     for m, rgba in ((zone, ml.GREEN), (~zone, ml.GREY)) if m.any()]
            if lines:
                log.scene("/pca/scan_lines", [ml.entity("scan_lines", *lines, frame=frame, t=1.0)], t=1.0)
        prims = []
        if "concave_hull" in feats:
            prims.append(ml.line_strip(feats["concave_hull"]["data"], ml.YELLOW, closed=True))
        if "principal_axis" in feats:
            prims.append(ml.line_strip(feats["principal_axis"]["data"], ml.RED))
        if "graspable_zone" in feats:
            log.cloud("/pca/graspable_zone", feats["graspable_zone"]["data"], colors=[0.2, 0.4, 1.0], frame=frame, t=1.0)
        for p in feats.get("virtual_viewpoints", {}).get("data", []):
            prims.append(ml.sphere(p, 0.01, ml.GREY))
        if prims:
            log.scene("/pca/features", [ml.entity("pca_features", *prims, frame=frame, t=1.0)], t=1.0)
        for k, g in enumerate(result.grasps[:10]):
            log.gripper("/pca/candidates", g, gripper, color=ml.GREY, frame=frame, t=2.0, id=f"candidate_{k}")
        if result.grasps:
            log.gripper("/pca/grasp", result.grasps[0], gripper, color=ml.GREEN, frame=frame, t=3.0, id="grasp")
        move = result.extra.get("camera_move")
        if move:
            start = np.asarray(move["from"])
            end = np.asarray(move["to"])
            log.scene("/pca/camera_move", [ml.entity("camera_move", ml.sphere(start, 0.015, ml.RED),
                                                     ml.sphere(end, 0.015, ml.GREEN),
                                                     ml.line_strip([start, move["pivot"], end], ml.BLUE),
                                                     frame=frame, t=2.0)], t=2.0)
        log.log("info", f"pca: {result.status}" + (f" ({result.reason})" if result.reason else ""), t=3.0)


def _quat(axes):
    return matrix_to_quat(np.asarray(axes))


def _say_renamed(jobs) -> None:
    """pca named its outputs <stem>.grasps.json before (the other grasp commands <stem>.json): where
    an old one lies beside a new output, say so once, so a script reading the old name is not
    left with a stale file."""
    old = [j.output.with_name(j.output.stem + ".grasps.json") for j in jobs if j.output.suffix == ".json"]
    old = [p for p in old if p.exists()]
    if old:
        warn(f"{old[0]}" + (f" and {len(old) - 1} more" if len(old) > 1 else "") + ": pca now writes "
             "<stem>.json, as the other grasp commands do (was <stem>.grasps.json); the old file is left as it is")


@click.command("pca")
@click.argument("inputs", nargs=-1, required=True)
@batch_options
@input_options
@click.option("--gripper", default="lacquey_fetch", show_default=True, help="Gripper config name or YAML path.")
@click.option("--config", "config_path", type=click.Path(), default=None,
              help="YAML config (default configs/algorithms/pca.yaml).")
@all_candidates_option()
@click.option("--two-camera", "two_camera", default=None, metavar="sidecar|SIDECAR|X,Y,Z;X,Y,Z",
              help="Input is a merged two-camera cloud (3.5); camera positions (hand; head) from each "
                   "input's sidecar ('sidecar'), a given sidecar, or two points.")
@click.option("--rescan/--no-rescan", "rescan", default=None,
              help="Camera move (3.2.3): re-render the sidecar's mesh from the new viewpoint and search "
                   "again (default: when the input has a sidecar).")
@click.option("--segment", "do_segment", is_flag=True,
              help="Run `segment` first (distance filter, table removal, largest cluster).")
@click.option("--table-plane", default=None, metavar="A,B,C,D",
              help="Table plane a x + b y + c z + d = 0 (above > 0): grasps reaching below it are "
                   "dropped (default: from --segment or the input's sidecar).")
@click.option("--scan-step", type=float, default=None, help="Δy between scan lines (m).")
@click.option("--zdif-max", type=float, default=None, help="Largest |Z1 - Z2| (m).")
@top_k_option("top_k", config=("algorithms", "pca"), key="max_grasps")
def pca(inputs, output, jobs, log, read_opts, gripper, config_path, all_candidates,
        two_camera, rescan, do_segment, table_plane, scan_step, zdif_max, top_k):
    """Grasps along the principal axis of each INPUT cloud: concave hull of the XOY projection,
    scan lines, force balance on XOY and XOZ (thesis chapter 3). Writes one grasp JSON per input;
    exit code 3 when no grasp is found (the JSON then says why and, for a single view, how to
    move the camera)."""
    grip = grasp_types.load_gripper(gripper)
    cfg = grasping.pca.load_config(config_path, {"scan_step": scan_step, "zdif_max": zdif_max, "max_grasps": top_k})
    cams = parse_two_camera(two_camera)
    paths = expand_inputs(inputs)
    planned = plan_outputs(paths, output, ".json", log)
    _say_renamed(planned)
    fn = functools.partial(_pca_job, cfg=cfg, gripper=grip, read_opts=read_opts, two_camera=cams,
                           all_candidates=all_candidates, rescan_mode=rescan, do_segment=do_segment,
                           table_plane=parse_vector(table_plane, 4, "--table-plane"))
    return run_batch(planned, fn, jobs, label="pca")
