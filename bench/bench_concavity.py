"""Benchmark `concavity` (thesis chapter 5) on full clouds (20k points sampled from the corpus's
mug, torus, teddy bear, U part and box): median time per stage (mesh, hull,
tetrahedralisation, fast marching, analysis) and end to end, the ratio to the thesis's ~12 s
(10 s concavity + 2 s analysis) and to the 2 s target, and, measured in the same run, the
edge-path (Dijkstra-only) concavity as the naive baseline: its time and its error at the
torus's inner equator against the analytic distance, next to ours. CPU seconds include the
forked TetGen child. The speed targets: median <= 1 s and max <= 1.5 s at 20k points.
The mesh and free-space options are timed against the default in the same run
(concavity_options.json; `--no-options` skips them)."""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import time
from pathlib import Path

import numpy as np
import trimesh

from machine import MachineUse, describe  # bench/machine.py (scripts run from bench/)

from grasptool.cloud import Cloud
from grasptool.corpus.objects import make
from grasptool.grasping.concavity import field as cf
from grasptool.grasping.concavity import load_config, plan
from grasptool.grasp_types import load_gripper

THESIS_S = 12.0  # "the whole grasping computation ... is within 12 seconds" (10 s concavity + 2 s analysis)
THESIS_CONCAVITY_S, THESIS_ANALYSIS_S = 10.0, 2.0
TARGET_S, STRETCH_S = 2.0, 1.0
TARGET_MEDIAN_S, TARGET_MAX_S = 1.0, 1.5  # the speed issue's targets at 20k points
OBJECTS = ["mug", "torus", "teddy_bear", "u_part", "golden_box"]
STAGES = ["mesh", "hull", "tetrahedralisation", "fast_marching", "analysis", "total"]


def full_cloud(name: str, n: int, seed: int = 0) -> Cloud:
    mesh = make(name)
    pts, face = trimesh.sample.sample_surface(mesh, n, seed=seed)
    return Cloud(points=pts, normals=mesh.face_normals[face], frame="world", source=name)


def cpu_seconds() -> float:
    """CPU seconds of this process and of its finished children (TetGen runs in a forked child)."""
    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def torus_accuracy() -> dict:
    """Inner-equator concavity of a torus (R 5 cm, r 1.5 cm; analytic value r) by our solver and
    by Dijkstra on the same tetrahedra, with their times."""
    m = trimesh.creation.torus(major_radius=0.05, minor_radius=0.015, major_sections=48, minor_sections=24)
    v, f = np.asarray(m.vertices), np.asarray(m.faces)
    t = time.perf_counter()
    field = cf.concavity_field(v, f, hull_margin=0.002, hull_max_edge=0.015, sample_spacing=0.008)
    total = time.perf_counter() - t
    eq = np.abs(np.hypot(v[:, 0], v[:, 1]) - 0.035) < 1e-9
    free = field.free
    phi = cf.hull_signed_distance(free.nodes, field.hull_equations)
    t = time.perf_counter()
    cf.dijkstra_from(free.nodes, free.tets, phi <= 1e-9)
    dij_s = time.perf_counter() - t
    return {
        "analytic_m": 0.015,
        "ours_mean_rel_error": float(np.mean(np.abs(field.vertex_values[eq] - 0.015)) / 0.015),
        "dijkstra_mean_rel_error": float(np.mean(np.abs(field.dijkstra_values[eq] - 0.015)) / 0.015),
        "field_s": total, "dijkstra_s": dij_s, "sweeps": field.sweeps,
    }


# The speed options measured against the default in the same run (each a config override):
# what each saves, and what it does to the regions and grasps (the golden tests' quantities).
OPTIONS = {
    "default": {},
    "poisson depth 5": {"mesh": {"poisson_depth": 5}},
    "poisson linear fit": {"mesh": {"poisson_linear_fit": True}},
    "ball pivoting": {"mesh": {"method": "ball_pivoting"}},
    "TetGen on a coarser surface (cluster voxel 6.5 mm)": {"mesh": {"cluster_voxel": 0.0065}},
    "fewer free-space nodes (sample spacing 12 mm)": {"free_space": {"sample_spacing": 0.012}},
    "TetGen with its mesh improvement (switches pYQ, the earlier default)": {"free_space": {"tetgen_switches": "pYQ"}},
    "the concavities analysed one after the other (analysis_threads 1)": {"analysis_threads": 1},
}


def measure_options(gripper, points: int) -> list[dict]:
    """One timed run per option and object (after a warm-up of the default): CPU seconds with the
    TetGen child, wall seconds per stage, and the outcome: free space used, regions (their peak
    concavity in mm), grasps, and for the mug and teddy bear whether every grasp passes the
    golden tests' independent checks against the true mesh."""
    from grasptool.corpus.objects import make as make_mesh
    from grasptool.grasping.quality import MeshChecker

    clouds = {name: full_cloud(name, points) for name in OBJECTS}
    plan(clouds["torus"], gripper, load_config())
    rows = []
    for label, over in OPTIONS.items():
        cfg = load_config(None, over)
        for name, cloud in clouds.items():
            c = cpu_seconds()
            res = plan(cloud, gripper, cfg)
            cpu = cpu_seconds() - c
            checker = MeshChecker(make_mesh(name))
            valid = all(checker.collision(g, gripper).free and checker.antipodal(g).ok[0.6] for g in res.grasps)
            rows.append({"option": label, "override": over, "object": name, "cpu_s": cpu,
                         "total_s": res.timing_s["total"], "stages_s": res.timing_s,
                         "free_space": res.extra["concavity"]["free_space"],
                         "peak_mm": round(1000 * res.extra["concavity"]["max"], 1),
                         "regions": [round(1000 * r["concavity"]["max"], 1) for r in res.extra.get("regions", [])],
                         "grasps": len(res.grasps), "grasps_valid_on_true_mesh": valid,
                         "load_1min": os.getloadavg()[0]})
            print(f"{label:52s} {name:11s} cpu {cpu:5.2f} s  peak {rows[-1]['peak_mm']:5.1f} mm  "
                  f"regions {len(rows[-1]['regions'])}  grasps {len(res.grasps):2d}  valid {valid}  "
                  f"{rows[-1]['free_space']}", flush=True)
    return rows


def measure_objects(args, cfg, gripper) -> list[dict]:
    """Median stage times and CPU of `args.repeat` runs on each object's full cloud."""
    rows = []
    for name in OBJECTS:
        cloud = full_cloud(name, args.points)
        plan(cloud, gripper, cfg)  # warm-up: imports, caches
        runs, cpu = [], []
        for _ in range(args.repeat):
            c = cpu_seconds()
            res = plan(cloud, gripper, cfg)
            cpu.append(cpu_seconds() - c)
            runs.append(res.timing_s)
        med = {k: statistics.median(r[k] for r in runs) for k in STAGES}
        concavity_s = sum(med[k] for k in ("mesh", "hull", "tetrahedralisation", "fast_marching"))
        rows.append({
            "object": name, "points": len(cloud), "status": res.status, "grasps": len(res.grasps),
            "regions": len(res.extra.get("regions", [])), "free_space": res.extra["concavity"]["free_space"],
            "tetrahedra": res.extra["concavity"]["n_tetrahedra"], "stages_s": med, "cpu_s": statistics.median(cpu),
            "concavity_s": concavity_s, "thesis_over_ours": THESIS_S / med["total"],
            "thesis_concavity_over_ours": THESIS_CONCAVITY_S / concavity_s,
            "thesis_analysis_over_ours": THESIS_ANALYSIS_S / max(med["analysis"], 1e-9),
            "within_target": med["total"] <= TARGET_S, "within_stretch": med["total"] <= STRETCH_S,
        })
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="results/bench")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--points", type=int, default=20000)
    ap.add_argument("--gripper", default="lacquey_fetch")
    ap.add_argument("--no-options", dest="options", action="store_false",
                    help="skip timing the speed options (config overrides) against the default (concavity_options.json)")
    args = ap.parse_args()
    cfg = load_config()
    gripper = load_gripper(args.gripper)
    if args.options:
        opts = measure_options(gripper, args.points)
        Path(args.out).mkdir(parents=True, exist_ok=True)
        (Path(args.out) / "concavity_options.json").write_text(json.dumps(
            {"benchmark": "concavity_options", "points": args.points, "gripper": args.gripper,
             "cpus": os.cpu_count(), "rows": opts}, indent=2))
    with MachineUse() as use:
        rows = measure_objects(args, cfg, gripper)
    acc = torus_accuracy()
    med_total = statistics.median(r["stages_s"]["total"] for r in rows)
    summary = {
        "benchmark": "concavity", "objects": len(rows), "repeat": args.repeat, "points": args.points,
        "gripper": args.gripper, "median_total_s": med_total,
        "median_cpu_s": statistics.median(r["cpu_s"] for r in rows),
        "target_s": TARGET_S, "stretch_s": STRETCH_S, "within_target": med_total <= TARGET_S,
        "max_total_s": max(r["stages_s"]["total"] for r in rows), "max_cpu_s": max(r["cpu_s"] for r in rows),
        "target_median_s": TARGET_MEDIAN_S, "target_max_s": TARGET_MAX_S,
        "thesis_s": THESIS_S, "median_thesis_over_ours": THESIS_S / med_total,
        "load_average_1min": os.getloadavg()[0], "cpus": os.cpu_count(), "machine_use": use.record(),
        "torus_accuracy": acc,
        "naive_baseline": "Dijkstra on the tetrahedra's edges (no eikonal relaxation)",
        # ours is exact to rounding at the equator; the ratio is capped so it stays a number
        "naive_error_over_ours": acc["dijkstra_mean_rel_error"] / max(acc["ours_mean_rel_error"], 1e-4),
        "rows": rows,
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "concavity.json").write_text(json.dumps(summary, indent=2))
    head = " ".join(f"{s[:9]:>9s}" for s in STAGES)
    print(f"{'object':11s} {'pts':>6s} {head} {'cpu':>6s} {'12s/ours':>8s} regions grasps free-space")
    for r in rows:
        st = " ".join(f"{r['stages_s'][s]:9.3f}" for s in STAGES)
        print(f"{r['object']:11s} {r['points']:6d} {st} {r['cpu_s']:6.2f} {r['thesis_over_ours']:8.1f} "
              f"{r['regions']:7d} {r['grasps']:6d} {r['free_space']}")
    print(f"median end to end {med_total:.2f} s wall, {summary['median_cpu_s']:.2f} s CPU (load average "
          f"{summary['load_average_1min']:.1f} on {summary['cpus']} CPUs); target {TARGET_S:.0f} s: "
          f"{'met' if summary['within_target'] else 'NOT met'}; thesis 12 s / ours = {summary['median_thesis_over_ours']:.1f}x")
    print(f"machine during the run: {describe(summary['machine_use'])}")
    print(f"torus inner equator vs analytic: ours {100 * acc['ours_mean_rel_error']:.3f} % "
          f"({acc['sweeps']} sweeps), Dijkstra edge paths {100 * acc['dijkstra_mean_rel_error']:.2f} % "
          f"(Dijkstra alone {1e3 * acc['dijkstra_s']:.1f} ms, our whole field {1e3 * acc['field_s']:.0f} ms)")


if __name__ == "__main__":
    main()
