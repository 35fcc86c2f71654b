"""`grasptool concavity`: grasps at the concave regions of a full cloud (thesis ch. 5)."""

from __future__ import annotations

import functools
from pathlib import Path

import click
import lazy_loader as lazy
import numpy as np

from grasptool import grasping, io  # lazy packages: their modules load when first used, not at --help
from grasptool.batch import CLOUD_SUFFIXES, Job, expand_inputs, plan_outputs, run_batch
from grasptool.cloud import Cloud
from grasptool.commands.common import (batch_options, finish_grasp_job, grasp_types, gripper_config_options,
                                       input_options, log_grasps, require_json_output, top_k_option,
                                       warn_if_whole_scene)
from grasptool.config import resolve_named
from grasptool.errors import InputError


trimesh = lazy.load("trimesh")  # a mesh given as INPUT is sampled
matplotlib = lazy.load("matplotlib")  # the log's concavity colours

MESH_INPUT_SUFFIXES = (".obj", ".stl", ".off", ".glb", ".gltf")


def _read_input(path: Path, read_opts, mesh_path: str | None, sample_points: int, cfg, fuse: bool):
    """(cloud, mesh or None, scene context or None). A mesh file as INPUT becomes a full cloud: its surface sampled
    (and the mesh used as the model), or with --fuse-views rendered by the ring of virtual
    cameras and merged (the model then reconstructed from that cloud). --mesh gives the model
    for a cloud input."""
    mesh, scene = None, None
    if path.suffix.lower() in MESH_INPUT_SUFFIXES:
        m = io.meshes.load_mesh(path)
        if fuse:
            cloud = grasping.concavity.views.fuse_views(m, cfg.views, seed=cfg.seed)
        else:
            pts, face = trimesh.sample.sample_surface(m, sample_points, seed=cfg.seed)
            cloud = Cloud(points=pts, normals=m.face_normals[face], frame="world", source=str(path))
            mesh = (np.asarray(m.vertices), np.asarray(m.faces))
    else:
        cloud, scene = read_opts.load(path, seed=cfg.seed)
    if mesh_path is not None:
        m = io.meshes.load_mesh(mesh_path)
        mesh = (np.asarray(m.vertices), np.asarray(m.faces))
    return cloud, mesh, scene


def _concavity_job(job: Job, gripper_ref: str, config_path: str | None, overrides: dict, read_opts,
                   mesh_path: str | None, sample_points: int, fuse: bool = False) -> int:
    require_json_output(job.output)
    gripper = grasp_types.load_gripper(gripper_ref)
    cfg = grasping.concavity.load_config(config_path, overrides)
    cloud, mesh, scene = _read_input(job.input, read_opts, mesh_path, sample_points, cfg, fuse)
    warn_if_whole_scene(job.input, cloud, scene)
    planned = grasping.plan("concavity", cloud, gripper, scene, cfg, mesh=mesh)
    return finish_grasp_job(job, cloud, planned, gripper, cfg, write_log, scene=scene)


def concavity_colors(values: np.ndarray) -> np.ndarray:
    """Blue (least concave) to red (most), as Fig 5.3 (f)."""
    v = np.asarray(values, float)
    span = float(v.max() - v.min()) if v.size else 0.0
    t = (v - v.min()) / span if span > 0 else np.zeros_like(v)
    return matplotlib.colormaps["jet"](t)[:, :3]


def write_log(path: Path, cloud, result, gripper, max_grippers: int = 5) -> None:
    """Input cloud, mesh, hull, concavity per point (colour), salient concavities, per concavity
    its OBB, hulls, boundary, step points and chords, and the best grasps."""
    ml = io.mcaplog
    frame = cloud.frame
    f = result.features
    palette = [(0.9, 0.2, 0.2, 1), (0.2, 0.7, 0.3, 1), (0.2, 0.4, 0.9, 1), (0.9, 0.6, 0.1, 1),
               (0.6, 0.2, 0.8, 1), (0.1, 0.7, 0.8, 1), (0.8, 0.8, 0.2, 1), (0.5, 0.5, 0.5, 1)]
    with ml.McapLog(path) as log:
        log.cloud("/concavity/input", cloud.points, frame=frame, t=0.0)
        if "mesh_vertices" in f:
            surface = ml.mesh(f["mesh_vertices"], f["mesh_faces"], (0.7, 0.7, 0.7, 0.5))
            log.scene("/concavity/mesh", [ml.entity("mesh", surface, frame=frame)], t=0.1)
        if "concavity" in f:
            log.cloud("/concavity/values", cloud.points, colors=concavity_colors(f["concavity"]), frame=frame, t=0.2)
        labels = f.get("labels")
        if labels is not None and (labels >= 0).any():
            sel = labels >= 0
            cols = np.array([palette[k % len(palette)][:3] for k in labels[sel]])
            log.cloud("/concavity/salient", cloud.points[sel], colors=cols, frame=frame, t=0.3)
        ents = []
        for rf in f.get("regions", []):
            rid = rf["id"]
            col = palette[rid % len(palette)]
            o = rf["obb"]
            prims = [ml.box(grasp_types.Box(o.center, o.rotation, o.extents / 2), (col[0], col[1], col[2], 0.2))]
            if "hull_c" in rf:
                prims.append(ml.line_strip(rf["hull_c"], ml.GREEN, closed=True))
                prims.append(ml.line_strip(rf["hull_e"], ml.GREY, closed=True))
            for p in rf.get("step_points", np.zeros((0, 3))):
                prims.append(ml.sphere(p, 0.002, ml.RED))
            if len(rf.get("boundary", [])):
                prims.append(ml.line_strip(rf["boundary"], ml.YELLOW, thickness=0.001))
            if "chords" in rf and len(rf["chords"]):
                prims.append(ml.line_list(rf["chords"], (0.6, 0.2, 0.8, 1.0), 0.001))
            ents.append(ml.entity(f"concavity{rid}", *prims, frame=frame))
        if ents:
            log.scene("/concavity/regions", ents, t=0.4)
        log_grasps(log, "/concavity", result, gripper, frame, max_grippers)


@click.command("concavity")
@click.argument("inputs", nargs=-1, required=True)
@batch_options
@input_options
@gripper_config_options("concavity")
@click.option("--mesh", "mesh_path", type=click.Path(), default=None,
              help="Use this mesh (OBJ/STL/PLY) as the object's model instead of reconstructing one.")
@click.option("--sample-points", type=click.IntRange(min=100, max=2_000_000), default=20000, show_default=True,
              help="Points sampled from a mesh given as INPUT.")
@click.option("--fuse-views", "fuse", is_flag=True, default=False,
              help="A mesh INPUT is seen by the ring of virtual cameras of the config's `views` (merged, de-duplicated).")
@top_k_option("max_grasps", help="Grasps written.", config=("algorithms", "concavity"), key="max_grasps")
def concavity(inputs, output, jobs, log, read_opts, gripper_ref, config_path, mesh_path,
              sample_points, fuse, max_grasps):
    """Grasps at the salient concavities of a FULL cloud (several views fused, or a mesh given
    as INPUT) (thesis chapter 5): mesh, convex hull, free space between them tetrahedralised,
    concavity as the shortest distance from the hull through that space, salient concavities,
    their boundary, chords of the hand's width, collision and force-balance checks.
    Writes one grasp JSON per input; exit 3 when no grasp is found (e.g. a box: no concavity)."""
    overrides = {"max_grasps": max_grasps}
    grasp_types.load_gripper(gripper_ref)  # bad gripper or config: one error before any input is read
    grasping.concavity.load_config(config_path, overrides)
    if mesh_path is not None and not Path(mesh_path).exists():
        raise InputError(f"{mesh_path}: mesh file not found")
    gripper_path = str(resolve_named("grippers", gripper_ref))
    planned = plan_outputs(expand_inputs(inputs, CLOUD_SUFFIXES + MESH_INPUT_SUFFIXES), output, ".json", log)
    fn = functools.partial(_concavity_job, gripper_ref=gripper_path, config_path=config_path, overrides=overrides,
                           read_opts=read_opts, mesh_path=mesh_path, sample_points=sample_points, fuse=fuse)
    return run_batch(planned, fn, jobs, label="concavity")
