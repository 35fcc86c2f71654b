"""Real-sensor analogues of thesis Tables 3.2 (`pca`) and 6.6 (`cshape`).

The thesis's robot experiments (an Xtion on a UR5) are not published as clouds. The same
measurements are made here on public real-sensor clouds bundled under clouds/real/: PCL's test
scenes (clouds/real/pcl_test/), GPD's tutorial spray can (clouds/real/gpd/) and labelled objects
of PCL's mOSD *learn* scenes (clouds/real/mosd_learn/, cut out by their labels). For every
object: its points, the scene context and support plane found as `grasptool grasp` finds them
(grasptool.scene.resolve_scene, then `segment` in the scene's working frame), the time of
each algorithm (cshape: `first` over 10 seeds, the thesis's 10 trials, and `best`; pca: its one
mode), the force balance of the best grasp (pca: XOY angle and XOZ ΔZ; cshape: σ), whether the
grasp encloses the object, and whether the open gripper clears the table on its approach. The
thesis's numbers for the nearest kind of object stand beside ours. Writes
results/tables/real_3_2.md, real_6_6.md (+ .json) and one picture per object and algorithm
under results/tables/real/.

    python -m grasptool.reports.real_experiments [--clouds clouds/real] [--out results/tables] [--quick]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from grasptool import grasping
from grasptool.config import default_config_path, load_model
from grasptool.grasp_types import Box, load_gripper
from grasptool.io.atomic import write_json, write_text
from grasptool.io.clouds import read_cloud
from grasptool.perception.in_scene import segment_in_scene
from grasptool.perception.segment import SegmentConfig
from grasptool.perception.segment_methods import THESIS_METHOD
from grasptool.pictures.draw import draw_grasps
from grasptool.scene import SceneContext, resolve_scene

THESIS_FILE = "shared/thesis/000_bad835ac779d772c.txt"
# Thesis Table 3.2 (lines 695-699): real-robot pca, XOY (rad) and XOZ (mm).
THESIS_3_2 = {
    "Spray bottle": (0.117, 2.635),
    "Wine glass": (0.218, 0.504),
    "Beer bottle": (0.017, 0.363),
    "Mayonnaise bottle": (0.326, 0.002),
}
# Thesis Table 6.6 (lines 1610-1618): real-robot cshape, points and time (s, 10 trials).
THESIS_6_6 = {
    "Cleaner spray bottle": (10596, 1.74),
    "Electric drill": (9929, 1.56),
    "Spray can": (7127, 0.91),
    "Elephant": (8044, 1.96),
    "Coffee jar": (4345, 0.68),
    "Teddy bear": (4857, 1.82),
    "Milk carton": (5589, 0.64),
    "Wineglass": (3503, 0.53),
    "Shampoo bottle": (5267, 0.67),
}
# Kind of object -> the nearest object of Table 3.2 and of Table 6.6 (None: no object of that kind).
NEAREST = {
    "box": (None, "Milk carton"),
    "handled bottle": ("Spray bottle", "Cleaner spray bottle"),
    "can": ("Beer bottle", "Spray can"),
    "jar": ("Mayonnaise bottle", "Coffee jar"),
    "mug": ("Mayonnaise bottle", "Coffee jar"),
    "wide round": (None, None),
}


@dataclass(frozen=True)
class RealObject:
    """One object of a real cloud. `pick` says how its points are found:
    ("near", (x, y, z)): the `segment` cluster nearest to that point of the sensor frame;
    ("label", k): mOSD labels 10k..10k+9 (the k-th labelled object of the scene);
    ("view", (x, y, z)): a fused object-only cloud seen by a camera there (hidden-point removal),
    the table at its lowest point along z."""

    name: str
    title: str
    cloud: str  # relative to the clouds/real folder
    pick: tuple
    kind: str


PCL_GPD = [
    RealObject("pcl_milk_carton", "milk carton", "pcl_test/milk_cartoon_all_small_clorox.pcd",
               ("near", (-0.06, -0.13, 0.78)), "box"),
    RealObject("pcl_clorox_bottle", "Clorox bottle", "pcl_test/milk_cartoon_all_small_clorox.pcd",
               ("near", (0.17, -0.07, 0.70)), "handled bottle"),
    RealObject("pcl_detergent_bottle", "detergent bottle", "pcl_test/milk_cartoon_all_small_clorox.pcd",
               ("near", (-0.22, -0.01, 0.65)), "handled bottle"),
    RealObject("pcl_mug", "mug (stereo)", "pcl_test/table_scene_mug_stereo_textured.pcd",
               ("near", (0.06, 0.07, 0.76)), "mug"),
    RealObject("gpd_krylon", "Krylon spray can", "gpd/krylon.pcd", ("view", (0.6, 0.0, 0.3)), "can"),
]
# mOSD learn scenes: boxes (learn10, learn16) and cylindric objects (learn33-44), named from the
# scenes' colour images.
MOSD = [
    RealObject(f"mosd_learn{scene}_{k}", f"{title} (learn{scene})", f"mosd_learn/learn{scene}.pcd", ("label", k), kind)
    for scene, k, title, kind in [
        (10, 2, "small box", "box"), (10, 3, "cereal box", "box"),
        (16, 2, "box", "box"), (16, 3, "box", "box"), (16, 4, "box", "box"),
        (33, 2, "cookie tin", "wide round"), (33, 3, "yellow pot", "wide round"), (33, 4, "bowl", "wide round"),
        (33, 5, "mug", "mug"), (33, 6, "mug", "mug"),
        (38, 2, "mug", "mug"), (38, 3, "tea caddy", "can"), (38, 4, "cookie tin", "wide round"),
        (38, 5, "yellow pot", "wide round"),
        (40, 3, "tea caddy", "can"),
        (43, 2, "crisps tube, lying", "can"), (43, 3, "cookie tin", "wide round"), (43, 4, "coffee jar", "jar"),
        (44, 3, "crisps tube", "can"), (44, 4, "mug", "mug"),
    ]
]
OBJECTS = PCL_GPD + MOSD


@dataclass
class ObjectCloud:
    """An object's points (grasptool.cloud.Cloud) with its scene context (grasptool.scene:
    sensor pose, up and the support plane [a, b, c, d], normal along up). Not a planning.Scene
    (the obstacles of a motion plan)."""

    cloud: object
    context: object

    @property
    def plane(self) -> np.ndarray:
        return self.context.table


def segmented_scene(cloud):
    """(segmentation, scene context) of a whole real scene, as `grasptool grasp` makes them: the
    context from the file or the data (grasptool.scene.resolve_scene), `segment` run in its
    working frame, and the table it finds carried into the context."""
    cfg = segment_config()
    scene = resolve_scene(cloud, seed=cfg.seed)
    seg = segment_in_scene(cloud, scene, cfg)
    if seg.table is None:
        raise ValueError(f"{cloud.source}: segment found no support plane")
    return seg, scene.with_table(seg.table.normal, seg.table.offset, "segment")


def segment_config():
    """`segment`'s defaults with the thesis's Euclidean clustering and without the
    down-sampling: the objects keep the sensor's points, as the thesis's point counts do."""
    cfg = load_model(SegmentConfig, default_config_path("algorithms", "segment"), {"method": THESIS_METHOD})
    return cfg.model_copy(update={"select": "all", "voxel_size": 0.0})


def hidden_point_view(points: np.ndarray, camera: np.ndarray) -> np.ndarray:
    """Indices of the points a camera at `camera` sees (open3d's hidden-point removal, Katz 2007)."""
    import open3d as o3d

    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    radius = 100.0 * float(np.linalg.norm(camera - points.mean(axis=0)))
    _, idx = pcd.hidden_point_removal(camera, radius)
    return np.sort(np.asarray(idx, int))


def load_object(obj: RealObject, root: Path, cache: dict) -> ObjectCloud:
    """The object's points and support plane, by its `pick`."""
    path = root / obj.cloud
    kind, arg = obj.pick
    if kind == "view":
        cloud = read_cloud(path)
        cam = np.asarray(arg, float) + cloud.points.mean(axis=0)
        seen = dataclasses.replace(cloud.select(hidden_point_view(cloud.points, cam)), viewpoint=cam,
                                   viewpoint_source="given")
        plane = np.array([0.0, 0.0, 1.0, -float(cloud.points[:, 2].min())])  # the can stands on its base
        context = SceneContext(frame=cloud.frame, viewpoint=cam, up=plane[:3], table=plane,
                               sources={"viewpoint": "given", "up": "given", "table": "given"})
        return ObjectCloud(seen, context)
    if path not in cache:
        cloud = read_cloud(path)
        cache[path] = (cloud, *segmented_scene(cloud))
    cloud, seg, context = cache[path]
    if kind == "near":
        target = np.asarray(arg, float)
        best = min(seg.clusters, key=lambda c: float(np.linalg.norm(c.points.mean(axis=0) - target)))
        return ObjectCloud(best, context)
    if kind == "label":
        from grasptool.reports.segment_real import read_labels

        labels = read_labels(path)
        return ObjectCloud(cloud.select(labels // 10 == int(arg)), context)
    raise ValueError(f"unknown pick {kind!r}")


def grasp_checks(grasp, gripper, points: np.ndarray, plane: np.ndarray, approach: float = 0.10) -> dict:
    """Cloud-based checks of one grasp (no mesh exists for real objects).

    encloses: the open gripper (max opening, as on approach) has at least 10 object points
    between its finger pads, none inside a finger or the palm, and the width is within the
    opening. clears_table: the open gripper stays above the plane all along its last
    `approach` metres (Grasp.lowest_on_approach), with the clearance in mm."""
    boxes = grasp.gripper_boxes(gripper)
    fd = gripper.finger_depth
    between = Box(grasp.position + grasp.rotation @ np.array([0.0, 0.0, -fd / 2]), grasp.rotation,
                  np.array([gripper.max_opening / 2, gripper.finger_width / 2, fd / 2]), "between")
    n_between = int(between.contains(points).sum())
    hits = {b.name: int(b.contains(points).sum()) for b in boxes}
    lowest = grasp.lowest_on_approach(gripper, plane, approach)
    return {"points_between": n_between, "points_in_gripper": hits,
            "encloses": bool(n_between >= 10 and not any(hits.values()) and grasp.width <= gripper.max_opening),
            "table_clearance_mm": 1e3 * lowest, "clears_table": bool(lowest >= 0.0)}


def _timed(fn):
    t = time.perf_counter()
    res = fn()
    return res, time.perf_counter() - t


def run_pca(scene: ObjectCloud, gripper, repeat: int):
    """pca through the algorithm registry (in the scene's working frame): ({numbers}, Planned)."""
    cfg = grasping.load_config("pca")
    runs = [_timed(lambda: grasping.plan("pca", scene.cloud, gripper, scene.context, cfg)) for _ in range(repeat)]
    planned = runs[0][0]
    res = planned.result
    row = {"status": res.status, "reason": res.reason, "time_s": float(np.median([t for _, t in runs]))}
    if res.grasps:
        g = res.grasps[0]
        row |= {"xoy_rad": g.metrics["xoy_angle"], "xoz_mm": 1e3 * g.metrics["xoz_dz"], "width_mm": 1e3 * g.width}
        row |= grasp_checks(g, gripper, scene.cloud.points, scene.plane)
    return row, planned


def run_cshape(scene: ObjectCloud, gripper, trials: int):
    """cshape through the registry: `first` with `trials` seeds, `best` (at most 3 repeats)."""
    base = grasping.load_config("cshape")

    def call(**update):
        return grasping.plan("cshape", scene.cloud, gripper, scene.context, base.model_copy(update=update))

    first = [_timed(lambda s=s: call(mode="first", seed=s)) for s in range(trials)]
    best = [_timed(lambda: call(mode="best")) for _ in range(max(1, min(trials, 3)))]
    planned = best[0][0]
    res = planned.result
    found = sum(bool(p.result.grasps) for p, _ in first)
    row = {"status": res.status, "reason": res.reason,
           "time_first_s": float(np.median([t for _, t in first])), "time_first_max_s": float(max(t for _, t in first)),
           "found_first": f"{found}/{trials}", "time_best_s": float(np.median([t for _, t in best]))}
    if res.grasps:
        g = res.grasps[0]
        row |= {"sigma": g.metrics.get("sigma"), "width_mm": 1e3 * g.width}
        row |= grasp_checks(g, gripper, scene.cloud.points, scene.plane)
    return row, planned


def picture(path: Path, planned, gripper, title: str) -> None:
    """The best grasp on the object's points in the scene's working frame (z up, on the table)."""
    from PIL import Image

    cloud = planned.working_cloud
    path.parent.mkdir(parents=True, exist_ok=True)
    draw_grasps(path, planned.working.grasps[:1], gripper, cloud_points=cloud.points, cloud_colors=cloud.colors,
                title=title, size_px=420)
    # 128 colours: a third of the bytes, the same picture to the eye (these PNGs are committed)
    Image.open(path).convert("RGB").quantize(128).save(path, optimize=True)


def run(root: Path, gripper_name: str, trials: int, repeat: int, objects=None, pictures: Path | None = None) -> list[dict]:
    gripper = load_gripper(gripper_name)
    cache: dict = {}
    rows = []
    for obj in objects or OBJECTS:
        near_3_2, near_6_6 = NEAREST[obj.kind]
        row = {"object": obj.name, "title": obj.title, "cloud": obj.cloud, "kind": obj.kind,
               "thesis_3_2": near_3_2, "thesis_6_6": near_6_6}
        if not (root / obj.cloud).exists():
            rows.append(row | {"status": "missing", "reason": f"{root / obj.cloud} not found"})
            continue
        scene = load_object(obj, root, cache)
        row |= {"points": len(scene.cloud), "scene": scene.context.to_json()}
        row["pca"], pres = run_pca(scene, gripper, repeat)
        row["cshape"], cres = run_cshape(scene, gripper, trials)
        if pictures is not None:
            for alg, planned in (("pca", pres), ("cshape", cres)):
                pic = pictures / f"{obj.name}_{alg}.png"
                res = planned.result
                picture(pic, planned, gripper, f"{obj.title}: {alg}, " + ("best grasp" if res.grasps else "no grasp"))
                row[alg]["picture"] = str(pic)
        rows.append(row)
    return rows


def _f(v, spec=".3g") -> str:
    return "—" if v is None or (isinstance(v, float) and not np.isfinite(v)) else format(v, spec)


def _yn(v) -> str:
    return "—" if v is None else ("yes" if v else "**no**")


def _pic(r: dict, alg: str, out: Path) -> str:
    p = r.get(alg, {}).get("picture")
    return f"[png]({os.path.relpath(p, out)})" if p else "—"


def _status(d: dict) -> str:
    # the reason's first clause (pca adds advice to move the camera, which no one executes here)
    return "grasp" if d.get("status") == "ok" else f"none: {str(d.get('reason') or d.get('status')).split(';')[0]}"


def _sources_note() -> list[str]:
    return [
        "Clouds: PCL's test scenes (clouds/real/pcl_test/: a Kinect-type view of a milk carton and two bottles on a "
        "carpet, a stereo view of a mug on a table), GPD's tutorial spray can (clouds/real/gpd/, a fused cloud: the "
        "view of a camera 0.6 m away, 0.3 m up, by hidden-point removal, the table assumed at the can's base) and "
        "labelled objects of PCL's mOSD *learn* scenes (clouds/real/mosd_learn/, Kinect, cut out by their labels). "
        "Object points at the sensor's resolution (no down-sampling); the scene context and support plane as "
        "`grasptool grasp` finds them (the sensor pose from the file, `segment`'s RANSAC table in the scene's working "
        "frame); every algorithm runs through the algorithm registry in that frame.",
        "Encloses: at the open gripper (max opening) ≥ 10 object points lie between the finger pads and none inside "
        "a finger or the palm. Clears table: the open gripper stays above the support plane over its last 10 cm of "
        "approach (clearance in mm). No true meshes exist for these objects, so these are checks against the seen "
        "points only; the hidden back of an object is not checked.",
    ]


def markdown_3_2(rows: list[dict], gripper: str, out: Path) -> str:
    lines = [
        "## Table 3.2 (real-sensor analogue) — `pca` on public real clouds",
        "",
        f"Ours: `grasptool.grasping.pca` (single view, no camera move: no renderer for real scenes), gripper `{gripper}`, "
        f"{len(rows)} objects. Thesis: Table 3.2 ({THESIS_FILE}, lines 695-699): an Xtion on a UR5, four real objects, "
        "XOY and XOZ of the final grasp (no points or times given; \"within one second\"); the thesis object of the "
        "nearest kind beside ours.",
        "",
        "| object | kind | points | time (ms) | XOY (rad) | XOZ ΔZ (mm) | width (mm) | encloses | clears table (mm) "
        "| outcome | thesis: nearest object | thesis XOY (rad) | thesis XOZ (mm) | picture |",
        "| --- | --- | ---: | ---: | ---: | ---: | ---: | --- | --- | --- | --- | ---: | ---: | --- |",
    ]
    for r in rows:
        p = r.get("pca", {})
        t = THESIS_3_2.get(r["thesis_3_2"] or "", (None, None))
        clear = f"{_yn(p.get('clears_table'))} ({_f(p.get('table_clearance_mm'), '.0f')})" if "clears_table" in p else "—"
        lines.append(
            f"| {r['title']} | {r['kind']} | {r.get('points', '—')} | {_f(1e3 * p['time_s'], '.0f') if 'time_s' in p else '—'} | "
            f"{_f(p.get('xoy_rad'), '.3f')} | {_f(p.get('xoz_mm'), '.2f')} | {_f(p.get('width_mm'), '.0f')} | "
            f"{_yn(p.get('encloses'))} | {clear} | {_status(p)} | {r['thesis_3_2'] or '—'} | {_f(t[0])} | {_f(t[1])} | "
            f"{_pic(r, 'pca', out)} |")
    ok = [r["pca"] for r in rows if r.get("pca", {}).get("status") == "ok"]
    lines += ["", summary_line(rows, "pca"), "",
              f"Force balance of the grasps found: median XOY {_f(_med(p.get('xoy_rad') for p in ok), '.3f')} rad "
              f"(thesis's four: {', '.join(f'{v[0]:g}' for v in THESIS_3_2.values())}), median ΔZ "
              f"{_f(_med(p.get('xoz_mm') for p in ok), '.2f')} mm (thesis: {', '.join(f'{v[1]:g}' for v in THESIS_3_2.values())}).",
              "", *[f"- {n}" for n in _sources_note()], *notes_common(rows, "pca"), ""]
    return "\n".join(lines)


def markdown_6_6(rows: list[dict], gripper: str, out: Path, trials: int) -> str:
    lines = [
        "## Table 6.6 (real-sensor analogue) — `cshape` on public real clouds",
        "",
        f"Ours: `grasptool.grasping.cshape.plan`, gripper `{gripper}`, {len(rows)} objects; `first`: median (max) of "
        f"{trials} seeds (the thesis's 10 trials), `best`: every normal scored. Wall time on this machine "
        f"({os.cpu_count()} CPUs, 1-minute load {os.getloadavg()[0]:.1f} at the end). Thesis: Table 6.6 ({THESIS_FILE}, "
        "lines 1610-1618): an Xtion on a UR5, nine real objects, points and time; the thesis object of the nearest kind "
        "beside ours.",
        "",
        "| object | kind | points | first: ms (max) | found first | best: ms | σ (best, rad) | width (mm) | encloses "
        "| clears table (mm) | outcome (best) | thesis: nearest object | thesis points | thesis time (s) | picture |",
        "| --- | --- | ---: | ---: | --- | ---: | ---: | ---: | --- | --- | --- | --- | ---: | ---: | --- |",
    ]
    for r in rows:
        c = r.get("cshape", {})
        t = THESIS_6_6.get(r["thesis_6_6"] or "", (None, None))
        clear = f"{_yn(c.get('clears_table'))} ({_f(c.get('table_clearance_mm'), '.0f')})" if "clears_table" in c else "—"
        first = (f"{1e3 * c['time_first_s']:.0f} ({1e3 * c['time_first_max_s']:.0f})" if "time_first_s" in c else "—")
        lines.append(
            f"| {r['title']} | {r['kind']} | {r.get('points', '—')} | {first} | {c.get('found_first', '—')} | "
            f"{_f(1e3 * c['time_best_s'], '.0f') if 'time_best_s' in c else '—'} | {_f(c.get('sigma'), '.3f')} | "
            f"{_f(c.get('width_mm'), '.0f')} | {_yn(c.get('encloses'))} | {clear} | {_status(c)} | "
            f"{r['thesis_6_6'] or '—'} | {t[0] if t[0] else '—'} | {_f(t[1], 'g')} | {_pic(r, 'cshape', out)} |")
    times = [r["cshape"]["time_first_s"] for r in rows if "time_first_s" in r.get("cshape", {})]
    lines += ["", summary_line(rows, "cshape"), "",
              f"Time: median {_f(1e3 * _med(times), '.0f')} ms (first) over the objects; thesis median "
              f"{np.median([v[1] for v in THESIS_6_6.values()]):.2f} s over its nine (2018 PC, its whole pipeline).",
              "", *[f"- {n}" for n in _sources_note()], *notes_common(rows, "cshape"), ""]
    return "\n".join(lines)


def _med(values):
    v = [x for x in values if x is not None]
    return float(np.median(v)) if v else None


def summary_line(rows: list[dict], alg: str) -> str:
    done = [r[alg] for r in rows if alg in r]
    ok = [d for d in done if d.get("status") == "ok"]
    return (f"Grasps on {len(ok)} of {len(done)} objects; of those, enclosing the object: "
            f"{sum(bool(d.get('encloses')) for d in ok)}, clearing the table: {sum(bool(d.get('clears_table')) for d in ok)}.")


def notes_common(rows: list[dict], alg: str) -> list[str]:
    views: dict[str, int] = {}
    for r in rows:
        base = r["title"].split(" (learn")[0]
        views[base] = views.get(base, 0) + 1
    repeated = [f"{k} {v}×" for k, v in views.items() if v > 1]
    out = ["- The thesis's objects, robot and sensor are not ours: the nearest kind is a guide to the size of the "
           "numbers, not a like-for-like comparison.",
           f"- {len(rows)} object views. Names that repeat ({', '.join(repeated) or 'none'}) are one object seen in "
           "several scenes (the cookie tin, the yellow pot, the tea caddy) or several objects of one kind (the three "
           "boxes of learn16); each view counts once."]
    wide = [r for r in rows if r["kind"] == "wide round" and alg in r]
    if wide:
        held = [r["title"] for r in wide if r[alg].get("status") == "ok"]
        out.append(f"- Wide round objects (cookie tin, yellow pot, bowl: 15-23 cm across) are wider than the gripper's "
                   f"range; the thesis had no such object. {alg} finds a grasp on {len(held)} of {len(wide)} of these views"
                   + (f" ({', '.join(held)}): on a rim or wall seen edge-on, which the seen-point check passes but "
                      "only the unseen far side could refute; look at the pictures before trusting them." if held else "."))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clouds", default="clouds/real", type=Path)
    ap.add_argument("--out", default="results/tables", type=Path)
    ap.add_argument("--gripper", default="lacquey_fetch")
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--repeat", type=int, default=5, help="pca runs per object (median time)")
    ap.add_argument("--quick", action="store_true", help="the PCL and GPD objects only, 2 trials, 1 repeat")
    ap.add_argument("--no-pictures", action="store_true")
    args = ap.parse_args(argv)
    trials, repeat = (2, 1) if args.quick else (args.trials, args.repeat)
    objects = PCL_GPD if args.quick else OBJECTS
    out = args.out
    rows = run(args.clouds, args.gripper, trials, repeat, objects, None if args.no_pictures else out / "real")
    write_text(out / "real_3_2.md", markdown_3_2(rows, args.gripper, out))
    write_text(out / "real_6_6.md", markdown_6_6(rows, args.gripper, out, trials))
    doc = {"gripper": args.gripper, "trials": trials, "repeat": repeat, "rows": rows}
    write_json(out / "real_3_2.json", {**doc, "rows": [_flat(r, "pca") for r in rows]})
    write_json(out / "real_6_6.json", {**doc, "rows": [_flat(r, "cshape") for r in rows]})
    print((out / "real_3_2.md").read_text())
    print((out / "real_6_6.md").read_text())
    return 0


def _flat(row: dict, alg: str) -> dict:
    """One table's row: the object's fields with the algorithm's results at the top level, and
    the thesis's numbers of the nearest object."""
    flat = {k: v for k, v in row.items() if k not in ("pca", "cshape")} | row.get(alg, {})
    if alg == "pca" and row["thesis_3_2"]:
        flat["thesis_xoy_rad"], flat["thesis_xoz_mm"] = THESIS_3_2[row["thesis_3_2"]]
    if alg == "cshape" and row["thesis_6_6"]:
        flat["thesis_points"], flat["thesis_time_s"] = THESIS_6_6[row["thesis_6_6"]]
    return flat


if __name__ == "__main__":
    raise SystemExit(main())
