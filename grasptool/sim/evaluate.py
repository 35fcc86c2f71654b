"""Grasp-success evaluation over a corpus: scan -> algorithm -> execute, per object and pose.

For every sidecar of the corpus (the object's mesh, table and camera) and `poses` seeded random
placements (yaw and a small shift on the table), the object is rendered by the virtual camera
(grasptool.perception.scan), its points are taken with the ground-truth labels (so the numbers
measure the grasp algorithm, not the segmentation), every algorithm plans on the same cloud and
its top-k grasps are executed in pybullet. The random antipodal sampler runs on the same cloud
as the baseline.

The table plane is what `grasptool segment` would hand on: segment's RANSAC plane fitted to the
whole scan (table included). Every algorithm gets it (cshape, pca, boundary, concavity, the
random baseline).
"""

from __future__ import annotations

import hashlib
import importlib
import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from grasptool.errors import InputError, NoResultError
from grasptool.grasp_types import load_gripper
from grasptool.grasping.clearance import grasp_count_key
from grasptool.io.atomic import atomic_path
from grasptool.io.meshes import load_mesh, load_sidecar
from grasptool.perception.scan import CameraPose, SceneObject, Table, load_camera, look_at, place_on_table, render
from grasptool.perception.segment import TableRemoval, ransac_plane
from grasptool.scene import SceneContext
from grasptool.sim.execute import GraspSimulator, SimObject, execute_grasps
from grasptool.sim.protocol import ObjectPhysics, Protocol, load_object_physics, load_protocol
from grasptool.sim.recording import Recorder
from grasptool.sim.rest import rest_pose

ALGORITHMS = ("cshape", "cshape-best", "cshape-gravity", "cshape-learned", "pca", "pca-move", "boundary", "boundary-top", "concavity",
              "auto",
              "random")
BASELINE = "random"
FITS = "ALL that fit the gripper"  # the aggregate row over poses where `fits_gripper` holds
# Variants: an algorithm under another config (module name, dotted-key overrides).
# cshape-best: every normal searched; of the five grasps nearest the object's centre, the best
# balanced one first (--mode best --rank gravity-sigma), beside the thesis's first-found
# grasp of plain "cshape". cshape-gravity: the most central grasp first (--rank gravity), the
# ranking cshape-best had before. cshape-learned: the 15 most central ordered by the learned model
# (--rank learned, trained on poses 0-19; docs/cshape.md).
VARIANTS = {"cshape-best": ("cshape", {"mode": "best", "rank": "gravity-sigma"}),
            "cshape-gravity": ("cshape", {"mode": "best", "rank": "gravity"}),
            "cshape-learned": ("cshape", {"mode": "best", "rank": "learned"}),
            # boundary-top: boundary grasps in the table's plane, approach straight down
            "boundary-top": ("boundary", {"main_plane": "table"}),
            # pca-move: pca with its camera move (thesis 3.2.3): when no grasp passes, the camera
            # moves as the chapter says and the object is scanned again (see `rescanner`)
            "pca-move": ("pca", {})}
RESCAN = {"pca-move", "auto"}  # handed the renderer as their `rescan` (auto passes it to pca)


@dataclass(frozen=True)
class PoseJob:
    sidecar: Path
    object_name: str
    pose_index: int
    seed: int
    algorithms: tuple[str, ...]
    gripper: str
    top_k: int
    shift: float = 0.03
    # the effective protocol / object physics as plain dicts (picklable for the worker processes);
    # None: configs/sim/protocol.yaml, configs/sim/object.yaml
    protocol: dict | None = None
    physics: dict | None = None
    log_failures: str | None = None  # folder for an MCAP log of every failed trial
    # config keys of an algorithm (by its registry name: "cshape" reaches every cshape variant),
    # as `--set cshape.learned_model=FILE` gives them; None: the configs as they are
    algorithm_sets: dict | None = None


def algorithm_module(name: str):
    """The module exposing `plan(cloud, gripper, cfg)` (from the one registry,
    grasptool.grasping.ALGORITHMS), or None when it is not available."""
    from grasptool.grasping import ALGORITHMS

    name = VARIANTS.get(name, (name, {}))[0]
    spec = ALGORITHMS.get(name)
    if spec is None:
        return None
    try:
        mod = importlib.import_module(spec.module)
    except ImportError:
        return None
    return mod if callable(getattr(mod, "plan", None)) else None


def corpus_sidecars(corpus: Path) -> list[Path]:
    if not corpus.is_dir():
        raise InputError(f"{corpus}: corpus directory not found")
    # A folder's own sidecars are its corpus; only a folder without any is searched below, so
    # `--corpus clouds` stays the bundled corpus beside clouds/public/... (whose train and test
    # parts are corpora of their own).
    found = list(corpus.glob("*.gt.json")) or list(corpus.rglob("*.gt.json"))
    # the single view with the table first: its camera is the one the algorithms are made for
    found = sorted(found, key=lambda p: (not p.name.endswith("_table.gt.json"), p.name))
    if not found:
        raise InputError(f"{corpus}: no ground-truth sidecars (*.gt.json) in the corpus")
    # one entry per object (several clouds of one object are the same object)
    seen, out = set(), []
    for p in found:
        name = json.loads(p.read_text())["objects"][0]["name"]
        if name not in seen:
            seen.add(name)
            out.append(p)
    return out


def pose_seed(seed: int, name: str, k: int) -> list[int]:
    h = int.from_bytes(hashlib.sha256(name.encode()).digest()[:4], "little")
    return [int(seed), h, int(k)]


def noise_seed(seed: int, name: str, k: int) -> int:
    """The protocol's noise seed for pose k of object `name` (trial i then uses [this, i])."""
    digest = hashlib.sha256(f"{int(seed)}:{name}:{int(k)}".encode()).digest()
    return int.from_bytes(digest[:4], "little")


def place_object(job: PoseJob, physics=None):
    """The sidecar, the object (SceneObject) where it rests at this job's seeded pose, the table,
    the yaw and the shifted xy: what a trial of this pose stands on. `physics` (default
    configs/sim/object.yaml) drives the drop to rest."""
    gt = load_sidecar(job.sidecar)
    scale = float(gt.objects[0].get("mesh_scale", 1.0))
    mesh = load_mesh(gt.mesh_path(0), scale)
    t = gt.table or {}
    table = Table(size=tuple(t.get("size", (0.6, 0.5))), thickness=float(t.get("thickness", 0.0)),
                  center=tuple(t.get("center", (0.0, 0.0))), top_z=float(t.get("top_z", 0.0)))
    rng = np.random.default_rng(pose_seed(job.seed, job.object_name, job.pose_index))
    yaw = float(rng.uniform(0.0, 360.0))
    xy = np.asarray(table.center) + rng.uniform(-job.shift, job.shift, 2)
    T = place_on_table(mesh, xy=tuple(xy), yaw_deg=yaw, top_z=table.top_z)
    # scan the object where it comes to rest, not where it was put (it may not stand there)
    T = rest_pose(gt.mesh_path(0), scale, T, table.top_z, physics or load_object_physics())
    return gt, SceneObject(job.object_name, mesh, T, gt.mesh_path(0), scale), table, yaw, xy


def sim_object(obj, table) -> "SimObject":
    """The execute-side description of a placed SceneObject on `table`."""
    return SimObject(mesh=Path(obj.mesh_path), position=obj.pose[:3, 3].copy(),
                     quaternion=Rotation.from_matrix(obj.pose[:3, :3]).as_quat(), scale=obj.mesh_scale,
                     table_height=table.top_z, name=obj.name)


@dataclass(frozen=True)
class RenderedPose:
    """One evaluation pose as the algorithms see it and as the trials stand on it."""

    cloud: object  # grasptool.cloud.Cloud: the object's points of the scan (ground-truth labels)
    obj: object  # grasptool.perception.scan.SceneObject where it rests
    table: object  # grasptool.perception.scan.Table
    yaw: float  # deg, the seeded placement
    xy: np.ndarray  # the seeded shift on the table
    table_plane: list[float] | None  # segment's RANSAC plane of the whole scan


def render_pose(job: PoseJob) -> RenderedPose:
    """The object's cloud at this job's random pose, and where the object stands."""
    gt, obj, table, yaw, xy = place_object(job)
    T = obj.pose
    cam = gt.cameras[0]
    # the sidecar's camera looked at the object's old place: aim it at the new one
    pose = CameraPose.from_matrix(cam["matrix"])
    old_T = gt.object_pose(0)
    shift = T[:3, 3] - old_T[:3, 3]
    shift[2] = 0.0
    pose = CameraPose(pose.position + shift, pose.rotation)
    scan = render([obj], load_camera(cam["model"]), pose, table=table, noise=bool(gt.data.get("noise", True)),
                  seed=pose_seed(job.seed, job.object_name, job.pose_index))
    cloud = scan.cloud.select(scan.labels > 0)
    return RenderedPose(cloud, obj, table, yaw, xy, scan_table_plane(scan.cloud, job.seed))


def rescanner(job: PoseJob, r: RenderedPose):
    """`rescan(viewpoint) -> Cloud` for pca's camera move: the object where it rests, seen by the
    sidecar's camera model from `viewpoint`, looking at the object's points' centroid (the pivot
    of the move), with the same sensor noise; the object's points (ground-truth labels)."""
    gt = load_sidecar(job.sidecar)
    cam = load_camera(gt.cameras[0]["model"])
    target = r.cloud.points.mean(axis=0)
    calls = [0]

    def rescan(viewpoint):
        calls[0] += 1
        scan = render([r.obj], cam, look_at(np.asarray(viewpoint, float), target), table=r.table,
                      noise=bool(gt.data.get("noise", True)),
                      seed=[*pose_seed(job.seed, job.object_name, job.pose_index), calls[0]])
        keep = scan.labels > 0
        if not keep.any():
            raise NoResultError("the moved camera sees nothing of the object")
        return scan.cloud.select(keep)

    return rescan


def scan_table_plane(scan_cloud, seed: int) -> list[float] | None:
    """[a, b, c, d] of the table as segmentation finds it in the whole scan (normal towards
    the camera side, i.e. up), or None when there is no plane."""
    plane = ransac_plane(scan_cloud.points, TableRemoval(), scan_cloud.viewpoint, np.random.default_rng(seed))
    if plane is None:
        return None
    return [float(v) for v in plane.normal] + [float(plane.offset)]


def algorithm_config(name: str, mod, sets: dict | None = None, top_k: int | None = None):
    """The algorithm's default config, with its variant's keys (`VARIANTS`), then the keys `sets`
    gives its registry name (`--set cshape.KEY=VALUE`), then at least `top_k` grasps asked for
    (whatever the algorithm calls that number: top_k, max_grasps)."""
    if not hasattr(mod, "load_config"):
        return None
    base, overrides = VARIANTS.get(name, (name, {}))
    cfg = mod.load_config(None, {**overrides, **(sets or {}).get(base, {})})
    key = grasp_count_key(cfg)
    if top_k is not None and key is not None and getattr(cfg, key) < top_k:  # --top k executes k grasps
        cfg = cfg.model_copy(update={key: top_k})
    return cfg


def trial_scene(cloud, table_plane: list[float] | None):
    """The scene context of an evaluation pose, the one argument through which every algorithm
    learns where the table is: the corpus's world frame, whose z is up (so it already is a
    working frame, and the algorithms run in it), the scan's camera, and the table as
    segmentation's RANSAC finds it in the whole scan. None when the scan has no plane."""
    if table_plane is None:
        return None
    return SceneContext(frame="world", viewpoint=np.asarray(cloud.viewpoint, float),
                        up=np.array([0.0, 0.0, 1.0]), table=np.asarray(table_plane, float),
                        sources={"viewpoint": "file", "up": "given", "table": "segment"})


def fits_gripper(mesh, pose: np.ndarray, table_z: float, gripper, clearance: float = 0.003,
                 margin: float = 0.004, samples: int = 40000) -> bool:
    """Whether the object, as it rests, has a part the gripper can close across from the side:
    some horizontal band of the finger's width, wholly above the table by `clearance`, whose
    narrowest width (over all horizontal directions) is within the opening less `margin` on each
    side. Flat-lying objects and objects wider than the hand everywhere are not what a
    two-finger side grasp is for; the evaluation reports them apart (they stay in "ALL")."""
    import trimesh
    from scipy.spatial import ConvexHull

    m = mesh.copy()
    m.apply_transform(pose)
    pts, _ = trimesh.sample.sample_surface(m, samples, seed=0)
    z = pts[:, 2] - table_z
    half = gripper.finger_width / 2
    limit = gripper.max_opening - 2 * margin
    for centre in np.arange(clearance + half, z.max() - half + 1e-9, 0.005):
        band = pts[np.abs(z - centre) <= half][:, :2]
        if len(band) < 10:
            continue
        try:
            hull = band[ConvexHull(band).vertices]
        except Exception:  # noqa: BLE001 - degenerate (collinear) band
            continue
        edges = np.diff(np.vstack([hull, hull[:1]]), axis=0)
        edges /= np.maximum(np.linalg.norm(edges, axis=1, keepdims=True), 1e-12)
        normals = np.c_[-edges[:, 1], edges[:, 0]]
        # rotating calipers: the narrowest width of a convex polygon is across one of its edges
        if float(np.ptp(hull @ normals.T, axis=0).min()) <= limit:
            return True
    return False


def run_pose(job: PoseJob) -> list[dict]:
    """Every algorithm on one object pose; one record per algorithm."""
    gripper = load_gripper(job.gripper)
    protocol = (Protocol.model_validate(job.protocol) if job.protocol is not None
                else load_protocol())
    physics = ObjectPhysics.model_validate(job.physics) if job.physics is not None else load_object_physics()
    # execution noise drawn per pose: trial i of every pose would otherwise share one offset
    protocol = protocol.model_copy(update={"seed": noise_seed(protocol.seed, job.object_name, job.pose_index)})
    base = {"object": job.object_name, "pose": job.pose_index}
    try:
        r = render_pose(job)
    except Exception as exc:  # noqa: BLE001 - a pose that cannot be rendered is reported, not fatal
        return [{**base, "algorithm": a, "status": "error", "reason": f"render: {exc}"} for a in job.algorithms]
    cloud, scene = r.cloud, trial_scene(r.cloud, r.table_plane)
    base.update({"yaw_deg": round(r.yaw, 6), "xy": [round(float(v), 6) for v in r.xy], "n_points": len(cloud),
                 "fits_gripper": fits_gripper(r.obj.mesh, r.obj.pose, r.table.top_z, gripper)})
    sim_obj = sim_object(r.obj, r.table)
    records = []
    for name in job.algorithms:
        rec = {**base, "algorithm": name}
        mod = algorithm_module(name)
        if mod is None:
            records.append({**rec, "status": "not_available"})
            continue
        t0 = time.perf_counter()
        try:
            cfg = algorithm_config(name, mod, job.algorithm_sets, job.top_k)
            kwargs = {"rescan": rescanner(job, r)} if name in RESCAN else {}
            result = mod.plan(cloud, gripper, cfg, scene=scene, **kwargs)
        except Exception as exc:  # noqa: BLE001 - one algorithm failing must not stop the others
            records.append({**rec, "status": "error", "reason": f"{exc.__class__.__name__}: {exc}",
                            "plan_s": time.perf_counter() - t0})
            continue
        plan_s = time.perf_counter() - t0
        if "auto" in result.extra:  # which member auto chose, and the geometry it chose by
            rec["auto"] = result.extra["auto"]
        grasps = list(result.grasps)[: job.top_k]
        if not grasps:
            records.append({**rec, "status": "no_grasp", "reason": result.reason, "plan_s": plan_s,
                            "trials": []})
            continue
        summary = execute_grasps(grasps, sim_obj, gripper, protocol, physics)
        trials = [t.to_json() for t in summary.trials]
        if job.log_failures:
            log_failed_trials(Path(job.log_failures), f"{job.object_name}_p{job.pose_index}_{name}", grasps,
                              trials, sim_obj, gripper, protocol, physics)
        records.append({**rec, "status": "ok", "plan_s": plan_s, "sim_s": summary.wall_time, "trials": trials})
    return records


def log_failed_trials(folder: Path, stem: str, grasps, trials: list[dict], sim_obj, gripper, protocol,
                      physics) -> None:
    """Write `<stem>_g<k>.mcap` (the `execute --log` recording) for every failed trial k and
    name it in the trial's record ("log").

    The failed trials are run again with the recorder on rather than recording every trial and
    deleting the successes: a trial is deterministic (a fresh world, the grasp's own index for
    the protocol's noise), so the re-run is the same trial. The extra cost falls on the failures
    only, which mostly end early (at the approach or the lift), while the trials that hold - the
    longest, with the whole hold and shake - pay no per-frame recording and no file (12 trials
    on a block, 5 failed, 30 s hold: the re-runs took 0.2-0.3 s, recording all 12 took 1.1-1.7 s
    more). Should a re-run ever end otherwise, the record says so ("log_outcome")."""
    import re


    failed = [k for k, t in enumerate(trials) if not t["success"]]
    if not failed:
        return
    folder.mkdir(parents=True, exist_ok=True)
    stem = re.sub(r"[^\w.-]+", "_", stem)
    current: list[Recorder] = []
    with GraspSimulator(sim_obj, gripper, protocol, physics, frame_callback=lambda sim, t: current[0].frame(sim, t),
                        frame_period=1.0 / Recorder.FPS) as sim:
        for k in failed:
            path = folder / f"{stem}_g{k}.mcap"
            current[:] = [Recorder(path, None, gripper)]
            try:
                again = sim.run(grasps[k], k)  # index k: the same perturbation as the first run
            finally:
                current[0].finish()
            trials[k]["log"] = path.name
            if again.success != trials[k]["success"] or again.reason != trials[k]["reason"]:
                trials[k]["log_outcome"] = again.reason or "success"


def _rate(n: int, d: int):
    return round(n / d, 4) if d else None


def wilson_interval(n: int, d: int, confidence: float = 0.95) -> list[float] | None:
    """Wilson score interval [low, high] of n successes in d trials (None without trials).
    Unlike the normal approximation it stays inside [0, 1] and is not zero-width at 0% or 100%,
    which matters with the few poses per object an evaluation has."""
    from scipy.stats import binomtest

    if not d:
        return None
    ci = binomtest(int(n), int(d)).proportion_ci(confidence_level=confidence, method="wilson")
    return [round(float(ci.low), 4), round(float(ci.high), 4)]


def _ci_key(success_col: str) -> str:
    return success_col.replace("_success", "_ci")  # top1_success -> top1_ci


def _rate_and_ci(col: str, n: int, d: int) -> dict:
    return {col: _rate(n, d), _ci_key(col): wilson_interval(n, d)}


def aggregate(records: list[dict], algorithms, objects, top_k: int) -> list[dict]:
    """One row per (algorithm, object) and an "ALL" row per algorithm.

    top1: the algorithm's best grasp held (a pose without a grasp counts as a failure);
    topk: fraction of the executed top-k grasps that held; any_k: a pose where one of them held.
    Every rate has its Wilson 95% interval beside it (top1_ci, ...: [low, high])."""
    rows = []
    for alg in algorithms:
        mine = [r for r in records if r["algorithm"] == alg]
        if mine and all(r["status"] == "not_available" for r in mine):
            rows.append({"algorithm": alg, "object": "ALL", "status": "not available"})
            continue
        for obj in list(objects) + ["ALL", FITS]:
            rs = [r for r in mine if obj == "ALL" or r["object"] == obj or (obj == FITS and r.get("fits_gripper"))]
            if not rs:
                continue
            poses = len(rs)
            top1 = sum(1 for r in rs if r.get("trials") and r["trials"][0]["success"])
            executed = [t for r in rs for t in r.get("trials", [])]
            anyk = sum(1 for r in rs if any(t["success"] for t in r.get("trials", [])))
            reasons: dict[str, int] = {}
            for t in executed:
                if t["reason"]:
                    reasons[t["reason"]] = reasons.get(t["reason"], 0) + 1
            plan = [r["plan_s"] for r in rs if "plan_s" in r]
            rows.append({
                "algorithm": alg, "object": obj, "status": "ok", "poses": poses,
                "no_grasp": sum(1 for r in rs if r["status"] == "no_grasp"),
                "errors": sum(1 for r in rs if r["status"] == "error"),
                **_rate_and_ci("top1_success", top1, poses),
                **({} if top_k == 1 else {
                    **_rate_and_ci(f"top{top_k}_success", sum(t["success"] for t in executed), len(executed)),
                    **_rate_and_ci(f"any{top_k}_success", anyk, poses)}),
                "trials": len(executed),
                "mean_plan_s": round(float(np.mean(plan)), 4) if plan else None,
                "failures": reasons,
            })
    return rows


def _k_cols(top_k: int) -> list[str]:
    return [] if top_k == 1 else [f"top{top_k}_success", f"any{top_k}_success"]


def rate_cell(rate: float | None, ci: list[float] | None) -> str:
    """ "88% (78–94)": the rate and its 95% interval in percent."""
    if rate is None:
        return "-"
    cell = f"{100 * rate:.0f}%"
    return cell if ci is None else f"{cell} ({100 * ci[0]:.0f}–{100 * ci[1]:.0f})"


def markdown_table(rows: list[dict], top_k: int) -> str:
    cols = ["algorithm", "object", "poses", "top1_success", *_k_cols(top_k), "no_grasp", "errors",
            "mean_plan_s", "failures"]
    out = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in rows:
        if r.get("status") != "ok":
            out.append(f"| {r['algorithm']} | {r['object']} | " + " | ".join(["not available"] + [""] * (len(cols) - 3)) + " |")
            continue
        cells = []
        for c in cols:
            v = r.get(c)
            if c == "failures":
                v = ", ".join(f"{k}: {n}" for k, n in sorted(v.items())) or "-"
            elif c.endswith("_success"):
                v = rate_cell(v, r.get(_ci_key(c)))
            cells.append("-" if v is None else str(v))
        out.append("| " + " | ".join(cells) + " |")
    note = "Success rates in percent with their Wilson 95% interval in brackets."
    return "\n".join(out) + "\n\n" + note + "\n"


def csv_table(rows: list[dict], top_k: int) -> str:
    import csv
    import io

    rates = ["top1_success", *_k_cols(top_k)]
    # each rate is followed by its interval: top1_success, top1_ci_low, top1_ci_high, ...
    rate_cols = [c for col in rates for c in (col, f"{_ci_key(col)}_low", f"{_ci_key(col)}_high")]
    cols = ["algorithm", "object", "status", "poses", *rate_cols, "no_grasp", "errors", "trials", "mean_plan_s"]
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        flat = dict(r)
        for col in rates:
            ci = r.get(_ci_key(col))
            flat[f"{_ci_key(col)}_low"], flat[f"{_ci_key(col)}_high"] = ci if ci else (None, None)
        w.writerow({c: ("" if flat.get(c) is None else flat.get(c)) for c in cols})
    return buf.getvalue()


def bar_plot(path: Path, rows: list[dict], objects, algorithms) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt


    algs = [a for a in algorithms if any(r["algorithm"] == a and r.get("status") == "ok" for r in rows)]
    labels = list(objects) + ["ALL", FITS]
    fig, ax = plt.subplots(figsize=(max(6.0, 0.6 * len(labels) + 2), 4.0))
    width = 0.8 / max(len(algs), 1)
    for i, alg in enumerate(algs):
        vals, err = [], []
        for obj in labels:
            r = next((r for r in rows if r["algorithm"] == alg and r["object"] == obj and r.get("status") == "ok"), None)
            v = 100 * (r["top1_success"] or 0.0) if r else 0.0
            ci = r.get("top1_ci") if r else None
            vals.append(v)
            err.append((v - 100 * ci[0], 100 * ci[1] - v) if ci else (0.0, 0.0))
        ax.bar(np.arange(len(labels)) + (i - (len(algs) - 1) / 2) * width, vals, width, label=alg,
               yerr=np.array(err).T, capsize=2, error_kw={"elinewidth": 0.8})
    ax.set_xticks(np.arange(len(labels)))
    ax.set_xticklabels(labels, rotation=30, ha="right")
    ax.set_ylabel("top-1 grasp success (%), 95% interval")
    ax.set_ylim(0, 105)
    ax.legend(fontsize=8)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=120)
    plt.close(fig)
