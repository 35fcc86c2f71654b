"""Thesis Table 6.5 reproduced: computing time of the C-shape search on the nine simulated objects.

The thesis (section 6.4) renders each object on a table, takes the single-view partial cloud of
4.4k-12.5k points and reports the average of 10 trials on a 2-core 2.9 GHz PC. Here each of the
nine corpus objects is rendered the same way as the bundled corpus (grasptool.corpus.build:
same pose, table and camera placement, seeded noise) but with the full-resolution Kinect (VGA,
so the clouds have the thesis's sizes); the object points (the sidecar's labels: the thesis's
step 1) are planned by `cshape.plan` in --mode first with 10 seeds (10 trials with different
random normal orders) and once in --mode best. Reported beside the thesis's points and seconds:
our points, median and max wall time, CPU time, the ratio, points per second, the top grasp's σ
and the independent checks against the true mesh. Writes results/tables/table_6_5.md (+ .json).

    python -m grasptool.reports.table_6_5 [--out results/tables] [--trials 10] [--gripper lacquey_fetch]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from grasptool.config import load_model
from grasptool.corpus.build import DEFAULT_CONFIG, CorpusConfig, _seed
from grasptool.corpus.objects import make
from grasptool.grasp_types import load_gripper
from grasptool.grasping.cshape import plan
from grasptool.grasping.cshape.config import CShapeConfig
from grasptool.grasping.quality import MeshChecker, check_grasps
from grasptool.io.atomic import write_json, write_text
from grasptool.perception.scan import SceneObject, load_camera, place_on_table, render

THESIS_FILE = "shared/thesis/000_bad835ac779d772c.txt"
# Thesis Table 6.5 (thesis text lines 1595, 1599-1600): name in the thesis, points, time (s).
THESIS = {
    "spray_bottle": ("Cleaner spray bottle", 8154, 1.95),
    "pistol": ("Pistol", 4394, 0.89),
    "electric_drill": ("Electric drill", 7678, 1.83),
    "table_tennis_racket": ("Table tennis racket", 6384, 1.31),
    "water_bottle": ("Water bottle", 7270, 0.87),
    "telephone_handset": ("Telephone horn", 12458, 1.86),
    "milk_carton": ("Milk carton", 4710, 0.73),
    "kinect": ("Kinect", 4965, 0.92),
    "shampoo_bottle": ("Shampoo bottle", 5274, 0.58),
}


def render_objects(names=None, camera: str = "kinect"):
    """{name: (object cloud, table plane [a,b,c,d], posed mesh)} rendered like the corpus's
    `<name>_table.pcd` but with `camera` (full-resolution Kinect by default)."""
    cfg = load_model(CorpusConfig, DEFAULT_CONFIG)
    view = cfg.single.model_copy(update={"camera": camera})
    cam = load_camera(view.camera)
    out = {}
    for name in names or list(THESIS):
        mesh = make(name)
        pose = place_on_table(mesh, xy=cfg.table.center, yaw_deg=cfg.objects[name].yaw_deg, top_z=cfg.table.top_z)
        obj = [SceneObject(name, mesh, pose)]
        scan = render(obj, cam, view.pose(obj), table=cfg.table, noise=cfg.noise, seed=_seed(cfg.seed, name, "table"))
        out[name] = (scan.cloud.select(scan.labels > 0), np.asarray(cfg.table.plane, float), obj[0].posed_mesh())
    return out


def timed(fn):
    w, c = time.perf_counter(), time.process_time()
    res = fn()
    return res, time.perf_counter() - w, time.process_time() - c


def measure(cloud, plane, gripper, trials: int = 10, modes=("first", "best"), planner=None) -> dict:
    """Wall and CPU seconds of `planner` (default cshape.plan) per mode: `trials` seeds in
    mode first (the thesis's 10 trials), the same number of repeats in mode best."""
    planner = planner or plan
    table = {"mode": "plane", "plane": tuple(float(v) for v in plane)}
    out = {}
    for mode in modes:
        walls, cpus, results = [], [], []
        for s in range(trials):
            cfg = CShapeConfig(mode=mode, seed=s if mode == "first" else 0, table=table)
            res, w, c = timed(lambda: planner(cloud, gripper, cfg))
            walls.append(w)
            cpus.append(c)
            results.append(res)
        out[mode] = {"wall_s": walls, "cpu_s": cpus, "results": results}
    return out


def run(gripper_name: str, trials: int) -> list[dict]:
    gripper = load_gripper(gripper_name)
    rows = []
    for name, (cloud, plane, mesh) in render_objects().items():
        label, t_points, t_time = THESIS[name]
        m = measure(cloud, plane, gripper, trials)
        checker = MeshChecker(mesh, plane)
        row = {"object": label, "corpus": name, "thesis_points": t_points, "thesis_time_s": t_time,
               "points": len(cloud)}
        for mode in ("first", "best"):
            mm = m[mode]
            wall = float(np.median(mm["wall_s"]))
            found = [r for r in mm["results"] if r.grasps]
            row[mode] = {"median_s": wall, "max_s": float(np.max(mm["wall_s"])),
                         "cpu_median_s": float(np.median(mm["cpu_s"])), "found": f"{len(found)}/{len(mm['results'])}",
                         "thesis_over_ours": t_time / wall, "points_per_s": len(cloud) / wall,
                         "normals_tested": float(np.mean([r.extra.get("normals_tested", 0) for r in mm["results"]]))}
            if found:
                top = [r.grasps[0] for r in found]
                checks = check_grasps(top, checker, gripper)
                row[mode] |= {"sigma_median": float(np.median([g.metrics["sigma"] for g in top])),
                              "width_mm_median": 1e3 * float(np.median([g.width for g in top])),
                              "collision_free": f"{sum(c['collision_free'] for c in checks)}/{len(checks)}",
                              "antipodal_0.4": f"{sum(c['antipodal']['0.4'] for c in checks)}/{len(checks)}"}
            else:
                row[mode]["reason"] = mm["results"][0].reason
        rows.append(row)
    return rows


def _f(v, spec=".3g"):
    return "—" if v is None or (isinstance(v, float) and not np.isfinite(v)) else format(v, spec)


def markdown(rows: list[dict], gripper: str, trials: int) -> str:
    first = [r["first"]["median_s"] for r in rows]
    best = [r["best"]["median_s"] for r in rows]
    lines = [
        "## Table 6.5 — C-shape grasping: computing time on the simulated objects",
        "",
        f"Ours: `grasptool.grasping.cshape.plan`, gripper `{gripper}`, the nine corpus objects rendered on the "
        f"table by the virtual Kinect at VGA (corpus poses and seeds), object points by label. "
        f"`first`: the thesis's random search, median of {trials} seeds; `best`: every normal scored, median of "
        f"{trials} runs. Wall time on this machine (CPU time in brackets). Thesis: Table 6.5 ({THESIS_FILE}, "
        f"lines 1595 and 1599-1600), average of 10 trials, 2 cores at 2.9 GHz.",
        "",
        "| object | ours points | thesis points | first: median ms (cpu) | first: max ms | best: median ms (cpu) "
        "| thesis s | thesis / ours (first) | ours k points/s | thesis k points/s | found first / best | "
        "top σ (rad) | width (mm) | mesh-collision-free | antipodal μ=0.4 |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- | ---: | ---: | --- | --- |",
    ]
    for r in rows:
        f, b = r["first"], r["best"]
        lines.append(
            f"| {r['object']} ({r['corpus']}) | {r['points']} | {r['thesis_points']} | "
            f"{1e3 * f['median_s']:.1f} ({1e3 * f['cpu_median_s']:.1f}) | {1e3 * f['max_s']:.1f} | "
            f"{1e3 * b['median_s']:.1f} ({1e3 * b['cpu_median_s']:.1f}) | {r['thesis_time_s']:g} | "
            f"{f['thesis_over_ours']:.0f} | {f['points_per_s'] / 1e3:.0f} | "
            f"{r['thesis_points'] / r['thesis_time_s'] / 1e3:.1f} | {f['found']} / {b['found']} | "
            f"{_f(b.get('sigma_median'))} | {_f(b.get('width_mm_median'), '.0f')} | "
            f"{f.get('collision_free', '—')} / {b.get('collision_free', '—')} | "
            f"{f.get('antipodal_0.4', '—')} / {b.get('antipodal_0.4', '—')} |")
    import os

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    lines += [
        "",
        f"Machine: {os.cpu_count()} CPUs, 1-minute load {load:.1f} when the table was written (wall times grow "
        f"with the load; the CPU times in brackets much less).",
        "",
        f"Median over objects: first {1e3 * np.median(first):.1f} ms (max {1e3 * max(r['first']['max_s'] for r in rows):.1f} ms), "
        f"best {1e3 * np.median(best):.1f} ms (max {1e3 * max(r['best']['max_s'] for r in rows):.1f} ms); "
        f"thesis median {np.median([r['thesis_time_s'] for r in rows]):.2f} s.",
        "",
        "Objects that lie flat on the table (the pistol on its side, the racket, 2.5-3 cm thick) have no "
        "C-shape grasp here: the C's horns (sqrt(r2² - r1²) below its centre) would go through the table, "
        "which we never allow; the thesis does not say how these objects stood. The time of a search that "
        "finds nothing is the time to test every normal.",
    ]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/tables")
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--gripper", default="lacquey_fetch")
    args = ap.parse_args(argv)
    rows = run(args.gripper, args.trials)
    out = Path(args.out)
    write_text(out / "table_6_5.md", markdown(rows, args.gripper, args.trials))
    write_json(out / "table_6_5.json", {"rows": rows, "gripper": args.gripper, "trials": args.trials})
    print((out / "table_6_5.md").read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
