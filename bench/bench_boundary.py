"""Benchmark `boundary` (thesis chapter 4) on the corpus's single-view clouds of the chapter-4
objects: median time per cloud and stage, points/s, the ratio to the thesis's "< 1 s", and a
naive baseline measured in the same run (the same algorithm with the pair criteria as a Python
double loop, as the thesis describes the search) as a ratio."""

from __future__ import annotations

import argparse
import json
import os
import statistics
from pathlib import Path

import numpy as np

from grasptool.grasping.boundary import build_contour, gravity_centre, limits_for, load_config, plan
from grasptool.grasping.boundary.pairs import evaluate_pairs, evaluate_pairs_naive
from grasptool.grasp_types import load_gripper
from grasptool.io.clouds import read_cloud

from timing import timed  # bench/timing.py (scripts run from bench/)

THESIS_S = 1.0  # chapter 4: "grasping computation for the tested objects can finish within one second"
TARGET_S = 0.050
OBJECTS = ["teddy_bear", "electric_drill", "pistol", "spray_bottle", "milk_carton", "table_tennis_racket",
           "l_plate", "golden_plate", "plate", "book", "tray"]


def naive_plan(cloud, gripper, cfg):
    """The same pipeline with the double-loop pair evaluation and the same ranking."""
    c = build_contour(cloud.points, cloud.viewpoint, gripper, cfg)
    f = c.fingers
    table = evaluate_pairs_naive(f.start, f.end, f.mid, f.inward, f.variance, c.boundary,
                                 gravity_centre(c, cfg), limits_for(gripper, cfg))
    return table.ranking()




def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="results/bench")
    ap.add_argument("--corpus", default="clouds")
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--grippers", default="lacquey_fetch,pr2")
    args = ap.parse_args()
    cfg = load_config()
    files = [Path(args.corpus) / f"{n}_notable.pcd" for n in OBJECTS]
    files = [f for f in files if f.exists()]
    if not files:
        raise SystemExit(f"no chapter-4 clouds (*_notable.pcd) under {args.corpus}; run `make clouds`")
    rows = []
    for gname in args.grippers.split(","):
        gripper = load_gripper(gname)
        for f in files:
            cloud = read_cloud(f)
            stages = []

            def run():
                stages.append(plan(cloud, gripper, cfg).timing_s)

            cpu: list[float] = []
            ours = statistics.median(timed(run, args.repeat, cpu))
            res = plan(cloud, gripper, cfg)
            c = build_contour(cloud.points, cloud.viewpoint, gripper, cfg)
            fi = c.fingers
            pair_args = (fi.start, fi.end, fi.mid, fi.inward, fi.variance, c.boundary, gravity_centre(c, cfg),
                         limits_for(gripper, cfg))
            pairs_vec = statistics.median(timed(lambda: evaluate_pairs(*pair_args), args.repeat))
            pairs_naive = statistics.median(timed(lambda: evaluate_pairs_naive(*pair_args), max(1, args.repeat // 2)))
            naive = statistics.median(timed(lambda: naive_plan(cloud, gripper, cfg), max(1, args.repeat // 2)))
            # The double loop must agree with the arrays (same feasible pairs, same best).
            same = np.array_equal(evaluate_pairs(*pair_args).ranking(), evaluate_pairs_naive(*pair_args).ranking())
            med_stage = {k: statistics.median(s[k] for s in stages) for k in stages[0]}
            rows.append({
                "cloud": f.name, "gripper": gname, "points": len(cloud), "status": res.status,
                "finger_candidates": len(fi.mid), "pairs": len(fi.mid) * (len(fi.mid) - 1) // 2,
                "ours_s": ours, "ours_cpu_s": statistics.median(cpu), "stages_s": med_stage, "points_per_s": len(cloud) / ours,
                "thesis_over_ours": THESIS_S / ours, "naive_s": naive, "naive_over_ours": naive / ours,
                "pairs_vectorised_s": pairs_vec, "pairs_naive_s": pairs_naive,
                "pairs_naive_over_vectorised": pairs_naive / pairs_vec, "naive_agrees": bool(same),
            })
    med = statistics.median(r["ours_s"] for r in rows)
    summary = {
        "benchmark": "boundary",
        "clouds": len(files), "runs": len(rows), "repeat": args.repeat,
        "median_s": med, "median_cpu_s": statistics.median(r["ours_cpu_s"] for r in rows),
        "target_s": TARGET_S, "within_target": med <= TARGET_S,
        "load_average_1min": os.getloadavg()[0], "cpus": os.cpu_count(),
        "thesis_s": THESIS_S, "median_thesis_over_ours": THESIS_S / med,
        "median_points_per_s": statistics.median(r["points_per_s"] for r in rows),
        "median_naive_over_ours": statistics.median(r["naive_over_ours"] for r in rows),
        "median_pairs_naive_over_vectorised": statistics.median(r["pairs_naive_over_vectorised"] for r in rows),
        "naive_agrees_everywhere": all(r["naive_agrees"] for r in rows),
        "rows": rows,
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "boundary.json").write_text(json.dumps(summary, indent=2))
    print(f"{'cloud':32s} {'gripper':13s} {'points':>6s} {'fingers':>7s} {'ms':>7s} {'naive ms':>9s} "
          f"{'naive/ours':>10s} {'pairs x':>8s} status")
    for r in rows:
        print(f"{r['cloud']:32s} {r['gripper']:13s} {r['points']:6d} {r['finger_candidates']:7d} "
              f"{1e3 * r['ours_s']:7.1f} {1e3 * r['naive_s']:9.1f} {r['naive_over_ours']:10.1f} "
              f"{r['pairs_naive_over_vectorised']:8.1f} {r['status']}")
    print(f"median {1e3 * med:.1f} ms wall, {1e3 * summary['median_cpu_s']:.1f} ms CPU per cloud "
          f"(load average {summary['load_average_1min']:.1f} on {summary['cpus']} CPUs; target {1e3 * TARGET_S:.0f} ms wall: "
          f"{'met' if summary['within_target'] else 'NOT met'}), thesis (< {THESIS_S:.0f} s) / ours = "
          f"{summary['median_thesis_over_ours']:.0f}x, {summary['median_points_per_s'] / 1e3:.0f} k points/s, "
          f"naive / ours = {summary['median_naive_over_ours']:.1f}x (pair stage "
          f"{summary['median_pairs_naive_over_vectorised']:.0f}x), naive agrees: {summary['naive_agrees_everywhere']}")


if __name__ == "__main__":
    main()
