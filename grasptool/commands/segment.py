"""`grasptool segment`: thesis pre-processing of raw clouds into object clouds."""

from __future__ import annotations

import functools
import json
from pathlib import Path

import click
import numpy as np

from grasptool import io, perception  # lazy packages: their modules load when first used, not at --help
from grasptool.batch import Job, expand_inputs, plan_outputs, run_batch
from grasptool.commands.common import ConfigDefault, batch_options, grasp_types, input_options, parse_vector
from grasptool.config import default_config_path, load_model
from grasptool.errors import EXIT_OK, InputError, NoResultError
from grasptool.io.atomic import AtomicGroup, write_json
from grasptool.io.clouds import write_cloud
from grasptool.perception.segment_methods import METHODS


CLOUD_OUT = (".pcd", ".ply", ".npy")
SEGMENT_CONFIG = ("algorithms", "segment")  # where the options' defaults live (shown in --help)


def sidecar_of(job: Job) -> list[Path]:
    """The summary written beside the object cloud (checked before any work, needed for --skip-existing)."""
    return [job.output.with_suffix(".segment.json")]


def _earlier_outputs(job: Job) -> set[Path]:
    """The object clouds an earlier run wrote for this output (its sidecar lists them)."""
    found = {job.output} if job.output.exists() else set()
    try:
        doc = json.loads(sidecar_of(job)[0].read_text("utf-8"))
        found |= {Path(p) for p in doc.get("outputs", []) if isinstance(p, str)}
    except (OSError, ValueError, AttributeError):
        pass
    return {p for p in found if p.is_file()}


def _segment_job(job: Job, cfg: perception.segment.SegmentConfig, read_opts, write_clusters: bool) -> int:
    if job.output.suffix.lower() not in CLOUD_OUT:
        raise InputError(f"{job.output}: output format must be one of {', '.join(CLOUD_OUT)}")
    cloud, scene = read_opts.load(job.input, seed=cfg.seed)
    stem, ext = job.output.with_suffix(""), job.output.suffix
    sidecar = sidecar_of(job)[0]
    earlier = _earlier_outputs(job)
    try:
        result = perception.in_scene.segment_in_scene(cloud, scene, cfg)
    except NoResultError as exc:  # the summary still says what happened (exit 3)
        write_json(sidecar, {"schema": "grasptool.segment/1", "status": "no_result",
                             "reason": str(exc), "input": _input_info(job, cloud),
                             "config": cfg.model_dump(mode="json"), "outputs": []})
        # an object cloud from an earlier run must not sit beside a sidecar that says "no object"
        for path in earlier:
            path.unlink(missing_ok=True)
        raise
    outputs = []
    with AtomicGroup() as group:  # every cloud, the sidecar and the log replace earlier ones together
        if cfg.select == "all":
            for i, obj in enumerate(result.objects):
                path = Path(f"{stem}_{i}{ext}")
                write_cloud(group.path(path), obj)
                outputs.append(str(path))
        else:
            write_cloud(group.path(job.output), result.objects[0])
            outputs.append(str(job.output))
        if write_clusters and cfg.select != "all":
            for i, c in enumerate(result.clusters):
                path = Path(f"{stem}.cluster{i}{ext}")
                write_cloud(group.path(path), c)
                outputs.append(str(path))
        _write_summary(group.path(sidecar), job, cloud, scene, cfg, result, outputs)
        if job.log is not None:
            _write_log(group.path(job.log), result)
    for path in earlier - {Path(p) for p in outputs}:  # e.g. cluster5 of an earlier run that found six
        path.unlink(missing_ok=True)
    return EXIT_OK


def _write_summary(path: Path, job: Job, cloud, scene, cfg, result, outputs: list[str]) -> None:
    summary = {
        "schema": "grasptool.segment/1",
        "status": "ok",
        "reason": None,
        "input": _input_info(job, cloud),
        "config": cfg.model_dump(mode="json"),
        "counts": result.counts,
        "clusters": [{"n_points": len(c), "centroid": c.points.mean(axis=0).round(6).tolist()}
                     for c in result.clusters],
        "table": None if result.table is None else {
            "normal": result.table.normal.round(9).tolist(), "offset": round(result.table.offset, 9),
            "inliers": result.counts["table_inliers"]},
        "outputs": outputs,
        "timing_s": {k: round(v, 6) for k, v in result.timing_s.items()},
        "scene": (scene if result.table is None else
                  scene.with_table(result.table.normal, result.table.offset, "segment")).to_json(),
    }
    write_json(path, summary)


def _input_info(job: Job, cloud) -> dict:
    return {"path": str(job.input), "n_points": len(cloud), "frame": cloud.frame,
            "viewpoint": cloud.viewpoint.tolist(), "dropped": cloud.dropped}


def _write_log(path: Path, result) -> None:
    palette = np.array([[0.9, 0.3, 0.2], [0.2, 0.6, 0.9], [0.3, 0.8, 0.3], [0.9, 0.7, 0.1],
                        [0.7, 0.3, 0.8], [0.1, 0.8, 0.8]])
    frame = result.stages["input"].frame
    with io.mcaplog.McapLog(path) as log:
        for i, name in enumerate(("input", "distance_filter", "downsample", "table")):
            if name in result.stages:
                log.cloud(f"/segment/{name}", result.stages[name].points, frame=frame, t=float(i))
        for i, c in enumerate(result.clusters):
            colors = np.tile(palette[i % len(palette)], (len(c), 1))
            log.cloud(f"/segment/clusters/{i}", c.points, colors=colors, frame=frame, t=4.0)
        for i, o in enumerate(result.objects):
            log.cloud(f"/segment/object/{i}", o.points, frame=frame, t=5.0)
        if result.table is not None and "table" in result.stages:
            log.scene("/segment/table_plane", [plane_entity(result.table, result.stages["table"].points, frame)], t=3.0)
        log.log("info", " ".join(f"{k}={v}" for k, v in result.counts.items()), t=5.0)


def plane_entity(plane, inliers: np.ndarray, frame: str):
    """The table plane as a thin box spanning its inliers (for Foxglove's 3-D panel)."""
    z = plane.normal
    x = np.cross(z, [1.0, 0, 0] if abs(z[0]) < 0.9 else [0, 1.0, 0])
    x /= np.linalg.norm(x)
    rot = np.column_stack([x, np.cross(z, x), z])
    local = (inliers - inliers.mean(axis=0)) @ rot
    lo, hi = local.min(axis=0), local.max(axis=0)
    centre = inliers.mean(axis=0) + rot @ np.r_[(lo[:2] + hi[:2]) / 2, 0.0]
    half = np.r_[(hi[:2] - lo[:2]) / 2, 0.001]
    slab = io.mcaplog.box(grasp_types.Box(centre, rot, half, "table"), rgba=(0.6, 0.5, 0.4, 0.4))
    return io.mcaplog.entity("table", slab, frame=frame)


@click.command("segment")
@click.argument("inputs", nargs=-1, required=True)
@batch_options
@input_options
@click.option("--config", "config_path", type=click.Path(), default=None,
              help="YAML config (default configs/algorithms/segment.yaml).")
@click.option("--min-distance", type=float, default=None,
              cls=ConfigDefault, config=SEGMENT_CONFIG, key="distance_filter.min_distance",
              help="Distance filter: nearest kept (m).")
@click.option("--max-distance", type=float, default=None,
              cls=ConfigDefault, config=SEGMENT_CONFIG, key="distance_filter.max_distance",
              help="Distance filter: farthest kept (m).")
@click.option("--voxel-size", type=float, default=None,
              cls=ConfigDefault, config=SEGMENT_CONFIG, key="voxel_size",
              help="Down-sampling voxel (m); 0 = off.")
@click.option("--table/--no-table", "table", default=None,
              cls=ConfigDefault, config=SEGMENT_CONFIG, key="table.enabled",
              help="RANSAC table-plane removal.")
@click.option("--plane-threshold", type=float, default=None,
              cls=ConfigDefault, config=SEGMENT_CONFIG, key="table.distance_threshold",
              help="RANSAC inlier distance (m).")
@click.option("--normal-hint", default=None, metavar="X,Y,Z",
              cls=ConfigDefault, config=SEGMENT_CONFIG, key="table.normal_hint",
              help="Expected table normal.")
@click.option("--method", type=click.Choice(METHODS), default=None,
              cls=ConfigDefault, config=SEGMENT_CONFIG, key="method",
              help="Clustering: lccp (locally convex patches: keeps touching and stacked objects apart), "
                   "euclidean (the thesis's: keeps a lone non-convex object whole) or region_growing "
                   "(normal smoothness).")
@click.option("--cluster-tolerance", type=float, default=None,
              cls=ConfigDefault, config=SEGMENT_CONFIG, key="cluster.tolerance",
              help="Euclidean cluster gap (m).")
@click.option("--min-cluster-points", type=int, default=None,
              cls=ConfigDefault, config=SEGMENT_CONFIG, key="cluster.min_points",
              help="Smallest cluster kept.")
@click.option("--select", type=click.Choice(["largest", "nearest", "all"]), default=None,
              cls=ConfigDefault, config=SEGMENT_CONFIG, key="select",
              help="Which cluster(s) to write.")
@click.option("--write-clusters", is_flag=True, help="Also write every cluster beside the output.")
@click.option("--seed", type=int, default=None,
              cls=ConfigDefault, config=SEGMENT_CONFIG, key="seed",
              help="RANSAC seed.")
def segment(inputs, output, jobs, log, read_opts, config_path, min_distance, max_distance,
            voxel_size, table, plane_threshold, normal_hint, method, cluster_tolerance, min_cluster_points,
            select, write_clusters, seed):
    """Distance filter, voxel down-sampling, RANSAC table removal and clustering into objects
    (thesis 3.2.2 step 1; --method). Writes the object cloud(s) and OUT.segment.json with counts
    and timings."""
    hint = parse_vector(normal_hint, 3, "--normal-hint")
    if hint is not None and not np.linalg.norm(hint) > 1e-12:
        raise click.BadParameter(f"{normal_hint!r}: the table normal must not be zero", param_hint="--normal-hint")
    cfg = load_model(perception.segment.SegmentConfig, config_path or default_config_path("algorithms", "segment"), {
        "distance_filter.min_distance": min_distance,
        "distance_filter.max_distance": max_distance,
        "voxel_size": voxel_size,
        "table.enabled": table,
        "table.distance_threshold": plane_threshold,
        "table.normal_hint": None if hint is None else hint.tolist(),
        "method": method,
        "cluster.tolerance": cluster_tolerance,
        "cluster.min_points": min_cluster_points,
        "select": select,
        "seed": seed,
    })
    near, far = cfg.distance_filter.min_distance, cfg.distance_filter.max_distance
    if near is not None and far is not None and near >= far:
        raise click.UsageError(f"the distance filter keeps nothing: min distance {near:g} m is not below "
                               f"max distance {far:g} m (--min-distance / --max-distance or the config)")
    paths = expand_inputs(inputs)
    out_suffix = Path(output).suffix.lower() if output and Path(output).suffix else ".pcd"
    planned = plan_outputs(paths, output, out_suffix, log)
    fn = functools.partial(_segment_job, cfg=cfg, read_opts=read_opts, write_clusters=write_clusters)
    return run_batch(planned, fn, jobs, label="segment", outputs_of=sidecar_of)
