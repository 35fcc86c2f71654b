"""`grasptool grasp` end to end on real cluttered tables: PCL's mOSD learn set (45 labelled Kinect
scenes, camera frame, no pose; clouds/real/mosd_learn). Writes results/tables/grasp_real.md
(+ .json).

Each scene goes through what `grasptool grasp` does (grasptool.grasping.scene_plan.plan_scene:
the scene context estimated from the data, segmentation in the working frame, each algorithm on
every object, grasps touching another object dropped). There is no mesh and no physics for
these objects, so each object's best grasp is judged on the real points alone:

- one object: >= 80 % of the object cloud's points carry one mOSD object label;
- encloses: at least 10 object points between the open finger pads and none inside a finger or
  the palm (grasptool.reports.real_experiments.grasp_checks);
- clears the table: the open gripper stays above the segmented table plane along its last
  10 cm of approach;
- clear of the scene: no point of the whole input cloud outside the object (more than 1 cm above
  the table and 5 mm from the object's points) lies in the open gripper swept along those 10 cm.
  This is an independent check: it also sees what segmentation did not make an object.

    python -m grasptool.reports.grasp_real [--data clouds/real/mosd_learn] [--quick]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from grasptool import grasping
from grasptool.config import default_config_path, load_model
from grasptool.grasp_types import load_gripper
from grasptool.grasping.clearance import obstacle_hits
from grasptool.grasping.scene_plan import plan_scene
from grasptool.io.atomic import write_json, write_text
from grasptool.io.clouds import read_cloud
from grasptool.perception.segment import SegmentConfig
from grasptool.reports.real_experiments import grasp_checks
from grasptool.reports.segment_real import CATEGORIES, OBJECT_LABEL, THRESHOLD, chosen_scenes, read_labels
from grasptool.scene import resolve_scene

ALGORITHMS = ("cshape", "auto", "boundary", "pca", "random")
APPROACH = 0.10  # m of straight approach checked, as the algorithms check the table
ABOVE_TABLE = 0.01  # m: scene points lower than this are table
OFF_OBJECT = 0.005  # m: scene points this close to the object's points are the object


def scene_obstacles(points: np.ndarray, obj: np.ndarray, height: np.ndarray) -> np.ndarray:
    """The points of the scene that are neither table nor the object."""
    d, _ = cKDTree(obj).query(points, k=1, distance_upper_bound=OFF_OBJECT)
    return points[(height > ABOVE_TABLE) & ~np.isfinite(d)]


def judge_object(k: int, found, cloud, labels: np.ndarray, gripper) -> dict:
    """The record of object k of a plan_scene result: its label purity and its best grasp's checks."""
    obj, planned = found.objects[k], found.planned[k]
    _, nearest = cKDTree(cloud.points).query(obj.points, k=1)
    lab = labels[nearest]
    values, counts = np.unique(lab[lab >= OBJECT_LABEL], return_counts=True)
    purity = float(counts.max() / len(lab)) if len(values) else 0.0
    rec = {"id": k, "points": len(obj), "one_object": purity >= THRESHOLD, "purity": round(purity, 3),
           "grasps": 0 if planned is None else len(planned.result.grasps)}
    if planned is None or not planned.result.grasps:
        rec["reason"] = None if planned is None else planned.result.reason
        return rec
    best = planned.result.grasps[0]
    plane = np.r_[found.plane.normal, found.plane.offset]
    checks = grasp_checks(best, gripper, obj.points, plane, APPROACH)
    height = cloud.points @ found.plane.normal + found.plane.offset
    rest = scene_obstacles(cloud.points, obj.points, height)
    hits = int(obstacle_hits([best], gripper, rest, APPROACH)[0])
    rec.update(encloses=checks["encloses"], points_between=checks["points_between"],
               points_in_gripper=int(sum(checks["points_in_gripper"].values())), clears_table=checks["clears_table"],
               table_clearance_mm=round(checks["table_clearance_mm"], 1), scene_points_in_path=hits,
               clear_of_scene=hits == 0)
    return rec


def run_scene(path: Path, category: str, algorithm: str, gripper, seg_cfg) -> dict:
    cloud, labels = read_cloud(path), read_labels(path)
    t = time.perf_counter()
    scene = resolve_scene(cloud, seed=seg_cfg.seed)
    found = plan_scene(cloud, scene, gripper, algorithm, grasping.load_config(algorithm), seg_cfg)
    elapsed = time.perf_counter() - t
    objects = [judge_object(k, found, cloud, labels, gripper) for k, p in enumerate(found.planned) if p is not None]
    return {"scene": path.stem, "category": category, "algorithm": algorithm, "time_s": round(elapsed, 3),
            "objects": objects}


def summarise(rows: list[dict]) -> dict:
    objs = [o for r in rows for o in r["objects"]]
    judged = [o for o in objs if o["grasps"]]

    def count(key):
        return sum(bool(o.get(key)) for o in judged)

    return {"scenes": len(rows), "objects": len(objs), "one_object": sum(o["one_object"] for o in objs),
            "with_grasp": len(judged), "encloses": count("encloses"), "clears_table": count("clears_table"),
            "clear_of_scene": count("clear_of_scene"),
            "all_checks": sum(bool(o["encloses"] and o["clears_table"] and o["clear_of_scene"]) for o in judged),
            "time_s": float(np.median([r["time_s"] for r in rows])) if rows else float("nan")}


def _pct(n: int, d: int) -> str:
    return f"{n}/{d} ({100 * n / d:.0f} %)" if d else "-"


def markdown(by_alg: dict[str, list[dict]], seg_method: str, gripper: str) -> str:
    lines = ["# `grasptool grasp` on real cluttered tables (PCL mOSD learn set)", "",
             "Each labelled Kinect scene of `clouds/real/mosd_learn` (camera frame, no pose) through "
             f"`grasptool grasp --algorithm A` (segmentation `{seg_method}`, gripper `{gripper}`). Objects: the "
             "clusters rising >= 1 cm above the table. One object: >= 80 % of its points carry one mOSD object "
             "label. The best grasp of each object is judged on the real points (no mesh, no physics): encloses "
             "(>= 10 object points between the open pads, none in a finger or the palm), clears the table along "
             "the last 10 cm of approach, and clear of the scene (no other point of the input cloud, table "
             "excepted, in the open gripper swept along those 10 cm). Time: median per scene, scene estimate "
             "to the last grasp, reading excluded. `make reproduce-grasp-real`; grasptool/reports/grasp_real.py.",
             "", "| algorithm | category | scenes | objects | one object | with a grasp | encloses | clears table "
             "| clear of scene | all three | s/scene |", "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for alg, rows in by_alg.items():
        groups = [(name, [r for r in rows if r["category"] == name]) for name, _ in CATEGORIES]
        for name, part in [*groups, ("**all**", rows)]:
            if not part:
                continue
            s = summarise(part)
            g = s["with_grasp"]
            lines.append(f"| {alg} | {name} | {s['scenes']} | {s['objects']} | {_pct(s['one_object'], s['objects'])} "
                         f"| {_pct(g, s['objects'])} | {_pct(s['encloses'], g)} | {_pct(s['clears_table'], g)} "
                         f"| {_pct(s['clear_of_scene'], g)} | {_pct(s['all_checks'], g)} | {s['time_s']:.2f} |")
    lines += ["", "Percentages of the checks are of the objects with a grasp. Objects that are more than one "
              "labelled object (touching objects that segmentation did not separate) or a part of one are "
              "still planned, as a user's run would plan them."]
    return "\n".join(lines) + "\n"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default="clouds/real/mosd_learn")
    ap.add_argument("--algorithms", default=",".join(ALGORITHMS))
    ap.add_argument("--gripper", default="lacquey_fetch")
    ap.add_argument("--scenes", default=None, help="comma-separated learn indices (default: all)")
    ap.add_argument("--quick", action="store_true", help="the first scene of each category only")
    ap.add_argument("--out", default="results/tables/grasp_real.md")
    args = ap.parse_args(argv)
    scenes = chosen_scenes(Path(args.data), args.scenes, args.quick)
    gripper = load_gripper(args.gripper)
    seg_cfg = load_model(SegmentConfig, default_config_path("algorithms", "segment"), {"select": "all"})
    by_alg = {}
    for alg in args.algorithms.split(","):
        by_alg[alg] = [run_scene(p, c, alg, gripper, seg_cfg) for p, c in scenes]
        s = summarise(by_alg[alg])
        print(f"{alg}: {s['with_grasp']}/{s['objects']} objects with a grasp, all checks {s['all_checks']}, "
              f"{s['time_s']:.2f} s/scene", flush=True)
    out = Path(args.out)
    write_text(out, markdown(by_alg, seg_cfg.method, args.gripper))
    write_json(out.with_suffix(".json"), {"segmentation": seg_cfg.method, "gripper": args.gripper, "rows": by_alg})


if __name__ == "__main__":
    main()
