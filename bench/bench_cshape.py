"""Benchmark of the C-shape search (thesis Table 6.5 objects) against the thesis's times and a
naive per-candidate baseline in the same run.

The nine objects are rendered like the corpus at VGA (4.6k-11.5k object points, the thesis's
4.4k-12.5k). Timed: `cshape.plan` in mode first (one run per seed) and best, and
`cshape.reference.plan_reference` (dense normals, a Python loop over candidates with a convex
hull each, as the thesis describes the steps) in both modes. Reported as ratios; the targets
(first: median <= 50 ms, max <= 150 ms; best: max <= 300 ms, median <= 60 ms) are printed as
met or not, never asserted. The k-NN floor (a KD-tree and the 30 nearest neighbours of every
point, what any normal-based search pays) is timed on the same clouds in the same run. Writes <out>/cshape.json.

    python bench/bench_cshape.py [--out results/bench] [--seeds 10] [--quick]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from machine import MachineUse  # noqa: E402  bench/machine.py (scripts run from bench/)

from grasptool.io.atomic import write_json  # noqa: E402
from grasptool.reports.table_6_5 import THESIS, measure, render_objects  # noqa: E402

TARGETS = {"first_median_s": 0.050, "first_max_s": 0.150, "best_max_s": 0.300, "best_median_s": 0.060}


def knn_floor(points: np.ndarray, repeat: int, k: int = 30) -> dict:
    """The floor any normal-based planner pays: a KD-tree of the cloud and the k nearest
    neighbours of every point (median wall and CPU seconds of `repeat` runs)."""
    from scipy.spatial import cKDTree

    walls, cpus = [], []
    for _ in range(max(1, repeat)):
        w, c = time.perf_counter(), time.process_time()
        cKDTree(points).query(points, k=k)
        walls.append(time.perf_counter() - w)
        cpus.append(time.process_time() - c)
    return {"wall_s": float(np.median(walls)), "cpu_s": float(np.median(cpus))}



def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/bench")
    ap.add_argument("--seeds", type=int, default=10, help="trials per object in mode first (thesis: 10)")
    ap.add_argument("--quick", action="store_true", help="3 objects, 3 seeds")
    args = ap.parse_args(argv)

    from grasptool.grasping.cshape.reference import plan_reference
    from grasptool.grasp_types import load_gripper

    gripper = load_gripper("lacquey_fetch")
    names = list(THESIS)[:3] if args.quick else list(THESIS)
    seeds = 3 if args.quick else args.seeds
    objects = render_objects(names)
    rows = []
    use = MachineUse().start()
    for name, (cloud, plane, _) in objects.items():
        knn = knn_floor(cloud.points, seeds)
        fast = measure(cloud, plane, gripper, seeds)
        naive = measure(cloud, plane, gripper, max(1, seeds // 5), planner=plan_reference)
        label, t_points, t_time = THESIS[name]
        row = {"object": name, "points": len(cloud), "thesis_points": t_points, "thesis_time_s": t_time,
               "knn_floor_s": knn["wall_s"], "knn_floor_cpu_s": knn["cpu_s"]}
        for mode in ("first", "best"):
            f, n = fast[mode], naive[mode]
            row[mode] = {
                "median_s": float(np.median(f["wall_s"])), "max_s": float(np.max(f["wall_s"])),
                "cpu_median_s": float(np.median(f["cpu_s"])), "cpu_max_s": float(np.max(f["cpu_s"])),
                "naive_median_s": float(np.median(n["wall_s"])), "naive_cpu_median_s": float(np.median(n["cpu_s"])),
                "found": sum(bool(r.grasps) for r in f["results"]),
            }
            row[mode]["naive_over_ours"] = row[mode]["naive_cpu_median_s"] / row[mode]["cpu_median_s"]
            row[mode]["thesis_over_ours"] = t_time / row[mode]["median_s"]
            row[mode]["ours_over_knn_floor_cpu"] = row[mode]["cpu_median_s"] / knn["cpu_s"]
            row[mode]["points_per_s"] = len(cloud) / row[mode]["median_s"]
        rows.append(row)
        print(f"{name:22s} {len(cloud):6d} pts  first {1e3 * row['first']['median_s']:7.1f} ms "
              f"(cpu {1e3 * row['first']['cpu_median_s']:6.1f}, max {1e3 * row['first']['max_s']:6.1f})  "
              f"best {1e3 * row['best']['median_s']:7.1f} ms (cpu {1e3 * row['best']['cpu_median_s']:6.1f})  "
              f"thesis {t_time:.2f} s = x{row['first']['thesis_over_ours']:.0f}  "
              f"naive/ours first x{row['first']['naive_over_ours']:.1f} best x{row['best']['naive_over_ours']:.1f}",
              flush=True)

    use.stop()

    def agg(mode, key, fn=np.median):
        return float(fn([r[mode][key] for r in rows]))

    summary = {
        "first_median_s": agg("first", "median_s"), "first_max_s": agg("first", "max_s", np.max),
        "best_median_s": agg("best", "median_s"), "best_max_s": agg("best", "max_s", np.max),
        "first_cpu_median_s": agg("first", "cpu_median_s"), "first_cpu_max_s": agg("first", "cpu_max_s", np.max),
        "best_cpu_median_s": agg("best", "cpu_median_s"), "best_cpu_max_s": agg("best", "cpu_max_s", np.max),
        "thesis_over_ours_first_median": agg("first", "thesis_over_ours"),
        "naive_over_ours_first_median": agg("first", "naive_over_ours"),
        "knn_floor_cpu_median_s": float(np.median([r["knn_floor_cpu_s"] for r in rows])),
        "first_over_knn_floor_cpu_median": agg("first", "ours_over_knn_floor_cpu"),
        "best_over_knn_floor_cpu_median": agg("best", "ours_over_knn_floor_cpu"),
        "naive_over_ours_best_median": agg("best", "naive_over_ours"),
        "points_per_s_first_median": agg("first", "points_per_s"),
        "thesis_points_per_s_median": float(np.median([r["thesis_points"] / r["thesis_time_s"] for r in rows])),
    }
    met = {k: summary[k] <= v for k, v in TARGETS.items()}
    met_cpu = {k: summary[k.replace("_s", "").replace("first_", "first_cpu_").replace("best_", "best_cpu_") + "_s"] <= v
               for k, v in TARGETS.items()}
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    doc = {"benchmark": "cshape", "rows": rows, "summary": summary, "targets_s": TARGETS,
           "targets_met_wall": met, "targets_met_cpu": met_cpu,
           "machine": {"cpus": os.cpu_count(), "load_1min": load, "python": platform.python_version(),
                       "processor": platform.processor() or platform.machine()},
           "machine_use": use.record()}
    out = Path(args.out)
    write_json(out / "cshape.json", doc)
    print(json.dumps({"summary": summary, "targets_met_wall": met, "targets_met_cpu": met_cpu,
                      "load_1min": load, "machine_use": doc["machine_use"]}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
