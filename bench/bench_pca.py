"""Benchmark `pca` (thesis chapter 3): single view and two cameras.

Clouds: the corpus's single-view (`*_notable`) and two-camera (`*_twocam`) clouds of the
chapter-3 objects, and dense renders at about 20k object points (VGA cameras close to the
spray bottle and the vase) for the targets. Reported: median time per cloud and stage,
points/s, the ratio to the thesis's times (single view "< 1 s"; Table 3.4: 0.515-1.653 s for
1358-19583 points), and a naive baseline run in the same process as a ratio: the same steps
written the direct way (concave hull of every point, a Python loop over scan lines and hull
edges, a boolean mask over all points and np.polyfit per candidate, one viewpoint at a time).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
from pathlib import Path

import numpy as np

from grasptool.grasping.pca import load_config, object_axes, plan, scan_params, virtual_viewpoints
from grasptool.grasp_types import load_gripper
from grasptool.io.clouds import read_cloud
from grasptool.perception.features import concave_hull_2d, pca_frame

from timing import timed  # bench/timing.py (scripts run from bench/)

THESIS_SINGLE_S = 1.0  # 3.3.2: "time spent to process a single-view partial point cloud is within one second"
# Table 3.4 (thesis text line ~826): points and seconds of the two-camera "big" clouds.
THESIS_TABLE_3_4 = {"spray_bottle": (9801, 1.068), "table_tennis_racket": (1358, 0.515), "vase": (19583, 1.653),
                    "shampoo_bottle": (7059, 0.994), "oatmeal_box": (11214, 1.198)}
TARGET_SINGLE_S = 0.020
TARGET_TWO_S = 0.100
SINGLE = ["spray_bottle", "mug", "water_bottle", "oatmeal_box", "vase", "shampoo_bottle", "table_tennis_racket"]
DENSE_N = 20000


# ---- the naive baseline ------------------------------------------------------------------------

def naive_scan(local, p, angle_tie):
    """Steps 4-7 written directly; returns (best line y, xoy angle, dz) or None."""
    xy, z = local[:, :2], local[:, 2]
    hull = concave_hull_2d(xy, p.hull_ratio)
    ys = np.arange(np.ceil(hull[:, 1].min() / p.scan_step), np.floor(hull[:, 1].max() / p.scan_step) + 1) * p.scan_step
    n = len(hull)
    left, right, steep = [], [], []
    for y in ys:  # every line against every edge, one at a time
        xs, ss = [], []
        for i in range(n):
            (x0, y0), (x1, y1) = hull[i], hull[(i + 1) % n]
            if (y0 <= y) != (y1 <= y):
                xs.append(x0 + (y - y0) * (x1 - x0) / (y1 - y0))
                ss.append(abs((x1 - x0) / (y1 - y0)))
        if xs:
            il, ir = int(np.argmin(xs)), int(np.argmax(xs))
            left.append(xs[il]), right.append(xs[ir]), steep.append(max(ss[il], ss[ir]) <= p.max_side_slope)
        else:
            left.append(np.nan), right.append(np.nan), steep.append(False)
    left, right, steep = np.array(left), np.array(right), np.array(steep)
    h = max(1, int(round(p.band_half / p.scan_step)))
    cands = []
    for i, y in enumerate(ys):
        if not np.isfinite(left[i]) or right[i] - left[i] > p.grasp_range:
            continue
        lo, hi = max(0, i - h), min(len(ys), i + h + 1)
        win = np.arange(lo, hi)
        w_ok = win[np.isfinite(left[win])]
        width = right[w_ok].max() - left[w_ok].min()
        fit = win[steep[win]]
        if len(fit) / (2 * h + 1) < p.min_band_fill or width > p.grasp_range or len(fit) < 3:
            continue
        (kl, _), res_l = np.polyfit(ys[fit], left[fit], 1, full=True)[:2]
        (kr, _), res_r = np.polyfit(ys[fit], right[fit], 1, full=True)[:2]
        rms = np.sqrt(max(float(np.sum(res_l)), float(np.sum(res_r))) / len(fit))
        angle = abs(np.arctan(kl) - np.arctan(kr))
        band = np.abs(local[:, 1] - y) <= (h + 0.5) * p.scan_step
        line_of = np.rint(local[:, 1] / p.scan_step).astype(int) - int(np.ceil(hull[:, 1].min() / p.scan_step))
        ok = band & (line_of >= 0) & (line_of < len(ys))
        lft = ok & (xy[:, 0] <= left[np.clip(line_of, 0, len(ys) - 1)] + p.side_tol)
        rgt = ok & (xy[:, 0] >= right[np.clip(line_of, 0, len(ys) - 1)] - p.side_tol)
        if not lft.any() or not rgt.any():
            continue
        dz = abs(z[lft].mean() - z[rgt].mean())
        if rms <= p.max_side_rms and angle <= p.max_xoy_angle and dz < p.zdif_max:
            cands.append((angle, abs(y), dz, y))
    if not cands:
        return None
    best_a = min(c[0] for c in cands)
    cands.sort(key=lambda c: (np.floor((c[0] - best_a) / angle_tie), round(c[1], 9), c[2], c[3]))
    return cands[0][3], cands[0][0], cands[0][2]


def naive_single(cloud, gripper, cfg):
    f = pca_frame(cloud.points)
    axes = object_axes(f.axes[:, 0], f.centroid, cloud.viewpoint)
    return naive_scan((cloud.points - f.centroid) @ axes, scan_params(cfg, gripper), cfg.angle_tie)


def naive_two(cloud, viewpoints, gripper, cfg):
    f = pca_frame(cloud.points)
    views, _ = virtual_viewpoints(f.centroid, f.axes[:, 0], viewpoints[0], viewpoints[1],
                                  np.deg2rad(cfg.two_camera.step_deg), cfg.two_camera.max_viewpoints)
    best = []
    for vp in views:
        axes = object_axes(f.axes[:, 0], f.centroid, vp, fallback=f.axes[:, 1])
        r = naive_scan((cloud.points - f.centroid) @ axes, scan_params(cfg, gripper), cfg.angle_tie)
        if r is not None:
            best.append(r)
    return min(best, key=lambda r: r[2]) if best else None


# ---- clouds ------------------------------------------------------------------------------------

def _object_only(path):
    """The object's points of a corpus cloud (ground-truth labels), its viewpoint(s)."""
    from grasptool.io.meshes import load_sidecar

    cloud = read_cloud(path)
    gt = load_sidecar(path)
    return cloud.select(gt.labels > 0), gt


def dense_clouds(corpus: Path, n: int, seed: int = 0):
    """~n-point single-view and two-camera clouds of the corpus meshes: the single view from a
    depth camera of twice the Xtion's resolution (1280x960), the two cameras at VGA and closer
    than the corpus's; subsampled (seeded) to exactly n points where more."""
    from grasptool.io.meshes import load_mesh, load_sidecar
    from grasptool.perception.scan import Rig, SceneObject, View, load_camera, orbit_pose, render, render_two_camera, scene_center

    cam = load_camera("xtion")
    hires = cam.model_copy(update={"name": "xtion_x2", "width": 2 * cam.width, "height": 2 * cam.height,
                                   "fx": 2 * cam.fx, "fy": 2 * cam.fy, "cx": 2 * cam.cx, "cy": 2 * cam.cy})
    out = []
    for name in ("spray_bottle", "vase"):
        gt = load_sidecar(corpus / f"{name}_twocam.pcd")
        o = gt.objects[0]
        obj = SceneObject(name, load_mesh(gt.mesh_path(0), scale=float(o.get("mesh_scale", 1.0))), gt.object_pose(0))
        rng = np.random.default_rng(seed)
        single = render([obj], hires, orbit_pose(scene_center([obj]), 0.55, 180.0, 30.0), table=None, seed=seed)
        rig = Rig(head=View(name="head", camera="kinect", distance=0.62, azimuth_deg=180.0, elevation_deg=45.0),
                  hand=View(name="hand", camera="xtion", distance=0.55, azimuth_deg=270.0, elevation_deg=20.0))
        two = render_two_camera([obj], rig, table=None, seed=seed)
        pick = lambda c: c if len(c) <= n else c.select(np.sort(rng.choice(len(c), n, replace=False)))  # noqa: E731
        vps = np.array([two.hand.cloud.viewpoint, two.head.cloud.viewpoint])
        out.append((f"{name}_dense", pick(single.cloud), pick(two.merged.cloud), vps))
    return out




def _agree(ours, naive) -> bool | None:
    if naive is None or not ours.grasps:
        return bool((naive is None) == (not ours.grasps))
    g = ours.grasps[0].metrics
    return bool(abs(g["y"] - naive[0]) <= 0.0021 and abs(g["xoy_angle"] - naive[1]) < 0.01)


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="results/bench")
    ap.add_argument("--corpus", default="clouds")
    ap.add_argument("--repeat", type=int, default=9)
    ap.add_argument("--gripper", default="lacquey_fetch")
    args = ap.parse_args()
    corpus = Path(args.corpus)
    cfg = load_config()
    gripper = load_gripper(args.gripper)
    rows = []

    def bench(label, mode, cloud, vps, thesis):
        run = (lambda: plan(cloud, gripper, cfg)) if vps is None else (lambda: plan(cloud, gripper, cfg, viewpoints=vps))
        stages, cpu = [], []
        times = timed(lambda: stages.append(run().timing_s), args.repeat, cpu)
        res = run()
        ours = statistics.median(times)
        nv = (lambda: naive_single(cloud, gripper, cfg)) if vps is None else (lambda: naive_two(cloud, vps, gripper, cfg))
        naive = statistics.median(timed(nv, max(1, args.repeat // 3)))
        rows.append({
            "cloud": label, "mode": mode, "points": len(cloud), "status": res.status,
            "ours_s": ours, "ours_cpu_s": statistics.median(cpu), "stages_s": {k: statistics.median(s.get(k, 0.0) for s in stages) for k in stages[0]},
            "points_per_s": len(cloud) / ours, "thesis_s": thesis, "thesis_over_ours": thesis / ours,
            "naive_s": naive, "naive_over_ours": naive / ours, "naive_agrees": _agree(res, nv()),
        })

    # Single views without the camera move (a re-scan would time the renderer, not pca).
    for name in SINGLE:
        f = corpus / f"{name}_notable.pcd"
        if f.exists():
            cloud, _ = _object_only(f)
            bench(f.name, "single", cloud, None, THESIS_SINGLE_S)
    for name in SINGLE:
        f = corpus / f"{name}_twocam.pcd"
        if f.exists():
            cloud, gt = _object_only(f)
            cams = {c["name"]: c["position"] for c in gt.cameras}
            vps = np.array([cams.get("hand", gt.viewpoints[-1]), cams.get("head", gt.viewpoints[0])], float)
            thesis = THESIS_TABLE_3_4.get(name, (None, None))[1]
            bench(f.name, "two_camera", cloud, vps, thesis if thesis else THESIS_TABLE_3_4["vase"][1])
    for label, single, two, vps in dense_clouds(corpus, DENSE_N):
        bench(label, "single", single, None, THESIS_SINGLE_S)
        bench(label, "two_camera", two, vps, THESIS_TABLE_3_4["vase"][1])  # thesis: 19583 points in 1.653 s

    def med(mode, key, dense=None):
        sel = [r[key] for r in rows if r["mode"] == mode and (dense is None or r["cloud"].endswith("_dense") == dense)]
        return statistics.median(sel) if sel else None

    thesis_pps = statistics.median(p / t for p, t in THESIS_TABLE_3_4.values())
    summary = {
        "benchmark": "pca", "gripper": args.gripper, "repeat": args.repeat, "dense_points": DENSE_N,
        "load_average_1min": os.getloadavg()[0], "cpus": os.cpu_count(),
        "single_median_s": med("single", "ours_s"), "single_dense_median_s": med("single", "ours_s", True),
        "single_dense_median_cpu_s": med("single", "ours_cpu_s", True),
        "two_camera_median_s": med("two_camera", "ours_s"), "two_camera_dense_median_s": med("two_camera", "ours_s", True),
        "two_camera_dense_median_cpu_s": med("two_camera", "ours_cpu_s", True),
        "target_single_s": TARGET_SINGLE_S, "target_two_camera_s": TARGET_TWO_S,
        "single_thesis_over_ours": med("single", "thesis_over_ours"),
        "two_camera_thesis_over_ours": med("two_camera", "thesis_over_ours"),
        "thesis_points_per_s_table_3_4": thesis_pps,
        "two_camera_points_per_s": med("two_camera", "points_per_s"),
        "single_naive_over_ours": med("single", "naive_over_ours"),
        "two_camera_naive_over_ours": med("two_camera", "naive_over_ours"),
        "naive_agrees": [r["cloud"] + ":" + r["mode"] for r in rows if not r["naive_agrees"]] or "all",
        "rows": rows,
    }
    summary["single_within_target"] = summary["single_dense_median_s"] <= TARGET_SINGLE_S
    summary["two_camera_within_target"] = summary["two_camera_dense_median_s"] <= TARGET_TWO_S
    summary["single_within_target_cpu"] = summary["single_dense_median_cpu_s"] <= TARGET_SINGLE_S
    summary["two_camera_within_target_cpu"] = summary["two_camera_dense_median_cpu_s"] <= TARGET_TWO_S
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "pca.json").write_text(json.dumps(summary, indent=2))
    print(f"{'cloud':34s} {'mode':10s} {'points':>6s} {'ms':>7s} {'cpu ms':>7s} {'naive ms':>9s} {'naive/ours':>10s} "
          f"{'thesis/ours':>11s} {'kpts/s':>7s} agree status")
    for r in rows:
        print(f"{r['cloud']:34s} {r['mode']:10s} {r['points']:6d} {1e3 * r['ours_s']:7.1f} {1e3 * r['ours_cpu_s']:7.1f} {1e3 * r['naive_s']:9.1f} "
              f"{r['naive_over_ours']:10.1f} {r['thesis_over_ours']:11.0f} {r['points_per_s'] / 1e3:7.0f} "
              f"{str(r['naive_agrees']):5s} {r['status']}")
    s = summary
    met = lambda ok: "met" if ok else "NOT met"  # noqa: E731
    print(f"load average {s['load_average_1min']:.1f} on {s['cpus']} CPUs")
    print(f"single view at {DENSE_N // 1000}k points: median {1e3 * s['single_dense_median_s']:.1f} ms wall "
          f"({met(s['single_within_target'])}), {1e3 * s['single_dense_median_cpu_s']:.1f} ms CPU "
          f"({met(s['single_within_target_cpu'])}), target {1e3 * TARGET_SINGLE_S:.0f} ms; two cameras: "
          f"{1e3 * s['two_camera_dense_median_s']:.1f} ms wall ({met(s['two_camera_within_target'])}), "
          f"{1e3 * s['two_camera_dense_median_cpu_s']:.1f} ms CPU ({met(s['two_camera_within_target_cpu'])}), "
          f"target {1e3 * TARGET_TWO_S:.0f} ms")
    print(f"thesis / ours: single {s['single_thesis_over_ours']:.0f}x, two-camera {s['two_camera_thesis_over_ours']:.0f}x; "
          f"points/s two-camera {s['two_camera_points_per_s'] / 1e3:.0f}k (thesis Table 3.4 {thesis_pps / 1e3:.1f}k); "
          f"naive / ours: single {s['single_naive_over_ours']:.1f}x, two-camera {s['two_camera_naive_over_ours']:.1f}x; "
          f"naive disagrees on: {s['naive_agrees']}")


if __name__ == "__main__":
    main()
