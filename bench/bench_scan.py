"""Benchmark the virtual depth camera: median time of a 640x480 Kinect frame (object on a table,
noise on) over the corpus meshes, rays/s, the ratio to a real sensor's frame period (30 Hz),
the cost of the sensor model over bare ray casting, and the speed-up of casting the frame in one
batch over a naive loop casting it one image row at a time, all measured in the same run."""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

import numpy as np

from grasptool.io.meshes import load_mesh
from grasptool.perception.scan import SceneObject, Table, load_camera, orbit_pose, place_on_table, render, scene_center
from grasptool.perception.scan.renderer import _raycasting_scene

from timing import median_time  # bench/timing.py (scripts run from bench/)

SENSOR_PERIOD_S = 1 / 30  # Kinect / Xtion depth stream at 30 Hz


def _rays(camera, pose):
    import open3d as o3d

    return o3d.t.geometry.RaycastingScene.create_rays_pinhole(
        o3d.core.Tensor(camera.intrinsic_matrix), o3d.core.Tensor(pose.extrinsic), camera.width, camera.height)


def bare_cast(scene, camera, pose) -> int:
    """The floor: one batch of the frame's rays, no sensor model, no points built."""
    return int(np.isfinite(scene.cast_rays(_rays(camera, pose))["t_hit"].numpy()).sum())


def row_by_row(scene, camera, pose) -> int:
    """Naive baseline: the same rays cast one image row at a time."""
    import open3d as o3d

    hits = 0
    for row in _rays(camera, pose).numpy():
        t = scene.cast_rays(o3d.core.Tensor(np.ascontiguousarray(row)))["t_hit"].numpy()
        hits += int(np.isfinite(t).sum())
    return hits




def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="results/bench")
    ap.add_argument("--corpus", default="clouds")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    meshes = sorted(Path(args.corpus, "meshes").glob("*.obj"))
    if not meshes:
        raise SystemExit(f"no meshes under {args.corpus}/meshes (run make clouds)")
    cam = load_camera("kinect")
    table = Table()
    rows = []
    for path in meshes:
        m = load_mesh(path)
        obj = [SceneObject(path.stem, m, place_on_table(m))]
        pose = orbit_pose(scene_center(obj), 0.8, 180, 35)
        ours = median_time(lambda: render(obj, cam, pose, table=table, noise=True, seed=0), args.repeat)
        built = _raycasting_scene(obj, table)[0]
        bare = median_time(lambda: bare_cast(built, cam, pose), args.repeat)
        base = median_time(lambda: row_by_row(built, cam, pose), max(1, args.repeat // 2))
        rows.append({"mesh": path.stem, "faces": int(len(m.faces)), "render_s": ours, "bare_cast_s": bare,
                     "row_by_row_s": base})
    med = statistics.median(r["render_s"] for r in rows)
    med_bare = statistics.median(r["bare_cast_s"] for r in rows)
    med_base = statistics.median(r["row_by_row_s"] for r in rows)
    summary = {
        "camera": "kinect 640x480", "meshes": len(rows),
        "median_frame_s": med, "rays_per_s": cam.width * cam.height / med,
        "ratio_to_sensor_period": med / SENSOR_PERIOD_S,
        "ratio_to_bare_cast": med / med_bare,
        "batch_speedup_over_row_by_row": med_base / med_bare,
        "rows": rows,
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "scan.json").write_text(json.dumps(summary, indent=2) + "\n")
    print(f"scan: median {med * 1000:.1f} ms per 640x480 frame ({summary['rays_per_s'] / 1e6:.1f} M rays/s), "
          f"{summary['ratio_to_sensor_period']:.2f}x a 30 Hz frame period, "
          f"{summary['ratio_to_bare_cast']:.2f}x bare ray casting, "
          f"one batch casts {summary['batch_speedup_over_row_by_row']:.1f}x faster than row by row -> {out / 'scan.json'}")


if __name__ == "__main__":
    main()
