"""Thesis Table 3.4 reproduced: computing time of `pca` on two-camera "big" clouds.

For each object of the table (spray bottle, table-tennis racket, vase, shampoo bottle, oatmeal
box) the corpus's merged head + hand cloud (`clouds/<object>_twocam.pcd`) is planned with the
chapter-3 two-camera search (virtual viewpoints between the two cameras, Eq 3.8-3.10), the
camera positions taken from the sidecar. Reported beside the thesis's points and seconds: our
points, median time, the ratio, points per second, and the final grasp's XOY/XOZ balance (the
thesis's Table 3.3 quantities). Writes results/tables/table_3_4.md (+ .json).
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import numpy as np

from grasptool.grasp_types import load_gripper
from grasptool.grasping.pca import load_config, plan
from grasptool.io.atomic import write_json, write_text
from grasptool.perception.scan import Rig, View, render_two_camera, scene_from_sidecar
from grasptool.perception.sidecar import sidecar_viewpoints
from grasptool.reports.table_3_1 import THESIS_FILE, fmt, median_time, object_cloud

# Thesis Table 3.4 (thesis text lines 825-826): points of the big cloud and computing time (s).
THESIS = {
    "spray_bottle": ("Spray bottle", 9801, 1.068),
    "table_tennis_racket": ("Table tennis racket", 1358, 0.515),
    "vase": ("Vase", 19583, 1.653),
    "shampoo_bottle": ("Shampoo bottle", 7059, 0.994),
    "oatmeal_box": ("Oatmeal box", 11214, 1.198),
}


def thesis_size_cloud(path: Path, n: int, seed: int = 0):
    """The object of a corpus two-camera cloud rendered again by VGA head and hand cameras
    closer than the corpus's, subsampled (seeded) to `n` points (the thesis's count) where
    more are seen. Returns (cloud, (hand, head) viewpoints)."""
    scene = scene_from_sidecar(path)
    rig = Rig(head=View(name="head", camera="kinect", distance=0.62, azimuth_deg=180.0, elevation_deg=45.0),
              hand=View(name="hand", camera="xtion", distance=0.55, azimuth_deg=270.0, elevation_deg=20.0))
    two = render_two_camera(scene.objects, rig, table=scene.table, seed=seed)
    cloud = two.merged.cloud.select(two.merged.labels == 1)
    if len(cloud) > n:
        cloud = cloud.select(np.sort(np.random.default_rng(seed).choice(len(cloud), n, replace=False)))
    return cloud, np.array([two.hand.cloud.viewpoint, two.head.cloud.viewpoint])


def run(corpus: Path, gripper_name: str, repeat: int) -> list[dict]:
    cfg = load_config()
    gripper = load_gripper(gripper_name)
    rows = []
    for name, (label, t_points, t_time) in THESIS.items():
        path = corpus / f"{name}_twocam.pcd"
        row = {"object": label, "corpus": name, "cloud": str(path), "thesis_points": t_points, "thesis_time_s": t_time}
        if not path.exists():
            rows.append(row | {"status": "missing", "reason": f"{path} not found (run `make clouds`)"})
            continue
        cloud, plane, _ = object_cloud(path)
        vps = sidecar_viewpoints(path)
        res = plan(cloud, gripper, cfg, viewpoints=vps, table_plane=plane)
        t = median_time(lambda: plan(cloud, gripper, cfg, viewpoints=vps, table_plane=plane), repeat)
        row |= {"points": len(cloud), "time_s": t, "status": res.status, "reason": res.reason,
                "thesis_over_ours": t_time / t, "points_per_s": len(cloud) / t,
                "thesis_points_per_s": t_points / t_time, "n_viewpoints": res.extra["n_viewpoints"]}
        if res.grasps:
            g = res.grasps[0]
            row |= {"xoy_rad": g.metrics["xoy_angle"], "xoz_mm": 1e3 * g.metrics["xoz_dz"],
                    "viewpoint": g.metrics["viewpoint"], "width_mm": 1e3 * g.width}
        # The same object at the thesis's point count (VGA cameras, closer).
        big, big_vps = thesis_size_cloud(path, t_points)
        big_res = plan(big, gripper, cfg, viewpoints=big_vps, table_plane=plane)
        t_big = median_time(lambda: plan(big, gripper, cfg, viewpoints=big_vps, table_plane=plane), repeat)
        row["at_thesis_size"] = {"points": len(big), "time_s": t_big, "thesis_over_ours": t_time / t_big,
                                 "points_per_s": len(big) / t_big, "status": big_res.status}
        rows.append(row)
    return rows


def markdown(rows: list[dict], gripper: str, step_deg: float) -> str:
    lines = [
        "## Table 3.4 — computing time on two-camera \"big\" clouds",
        "",
        f"Ours: `grasptool.grasping.pca` two-camera mode (Δθ = {step_deg:g}°), gripper `{gripper}`, corpus "
        f"head + hand clouds (`*_twocam.pcd`); median wall time on this machine. Thesis: Table 3.4 "
        f"({THESIS_FILE}, lines 825-826).",
        "",
        "| object | ours points | thesis points | ours time (ms) | thesis time (s) | thesis / ours | "
        "ours k points/s | thesis k points/s | viewpoints | XOY (rad) | XOZ (mm) | status |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |",
    ]
    for r in rows:
        status = r["status"] if r["status"] == "ok" else f"{r['status']}: {r.get('reason') or ''}"
        lines.append(
            f"| {r['object']} ({r['corpus']}) | {r.get('points', '—')} | {r['thesis_points']} | "
            f"{fmt(1e3 * r['time_s'], '.1f') if 'time_s' in r else '—'} | {r['thesis_time_s']:g} | "
            f"{fmt(r.get('thesis_over_ours'), '.0f')} | {fmt(r.get('points_per_s', float('nan')) / 1e3, '.0f')} | "
            f"{fmt(r['thesis_points'] / r['thesis_time_s'] / 1e3, '.1f')} | {r.get('n_viewpoints', '—')} | "
            f"{fmt(r.get('xoy_rad'))} | {fmt(r.get('xoz_mm'), '.3f')} | {status} |")
    lines += [
        "",
        "At the thesis's point counts (the object rendered again by VGA head and hand cameras at "
        "0.62 m and 0.55 m, subsampled to the thesis's number of points):",
        "",
        "| object | points | thesis points | ours time (ms) | thesis time (s) | thesis / ours | ours k points/s | status |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | --- |",
    ]
    for r in rows:
        b = r.get("at_thesis_size")
        if b:
            lines.append(f"| {r['object']} | {b['points']} | {r['thesis_points']} | {1e3 * b['time_s']:.1f} | "
                         f"{r['thesis_time_s']:g} | {b['thesis_over_ours']:.0f} | {b['points_per_s'] / 1e3:.0f} | "
                         f"{b['status']} |")
    lines += [
        "",
        "The corpus clouds are rendered at QVGA and have fewer points than the thesis's, hence the "
        "second table. The thesis's time includes its ROS pipeline on a 2018 PC; ours is the grasp "
        f"search only, wall time (load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs during "
        "the run; bench/bench_pca.py also reports CPU time).",
        "",
    ]
    return "\n".join(lines)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--corpus", default="clouds")
    ap.add_argument("--out", default="results/tables")
    ap.add_argument("--gripper", default="lacquey_fetch")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    rows = run(Path(args.corpus), args.gripper, args.repeat)
    out = Path(args.out)
    write_text(out / "table_3_4.md", markdown(rows, args.gripper, load_config().two_camera.step_deg))
    write_json(out / "table_3_4.json", json.loads(json.dumps(rows, default=float)))
    print((out / "table_3_4.md").read_text())


if __name__ == "__main__":
    main()
