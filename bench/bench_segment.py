"""Benchmark `segment` over the bundled table scenes: median time per cloud, points/s, and the
ratio to an Open3D baseline pipeline (segment_plane + DBSCAN) measured in the same run."""

from __future__ import annotations

import argparse
import json
import os
import statistics
from pathlib import Path

import numpy as np

from grasptool.errors import NoResultError
from grasptool.io.clouds import read_cloud
from grasptool.perception.segment import SegmentConfig, segment

from timing import median_time  # bench/timing.py (scripts run from bench/)


def open3d_baseline(cloud, cfg: SegmentConfig):
    import open3d as o3d

    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(cloud.points))
    pcd = pcd.voxel_down_sample(cfg.voxel_size)
    _, inliers = pcd.segment_plane(cfg.table.distance_threshold, 3, cfg.table.iterations)
    rest = pcd.select_by_index(inliers, invert=True)
    labels = np.asarray(rest.cluster_dbscan(cfg.cluster.tolerance, 1))
    return labels


def _segment_or_none(cloud, cfg):
    try:
        return segment(cloud, cfg)
    except NoResultError:
        return None




def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="results/bench")
    ap.add_argument("--corpus", default="clouds")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    files = sorted(Path(args.corpus).glob("*_table.pcd"))
    if not files:
        raise SystemExit(f"no table scenes (*_table.pcd) under {args.corpus}")
    cfg = SegmentConfig()
    rows = []
    for f in files:
        cloud = read_cloud(f)
        # a cloud with no object left (a plate thinner than the inlier band) is timed all the same
        ours = median_time(lambda: _segment_or_none(cloud, cfg), args.repeat)
        base = median_time(lambda: open3d_baseline(cloud, cfg), args.repeat)
        rows.append({"cloud": f.name, "points": len(cloud), "ours_s": ours, "open3d_s": base,
                     "ratio_open3d_over_ours": base / ours, "points_per_s": len(cloud) / ours})
    med = statistics.median(r["ours_s"] for r in rows)
    summary = {
        "benchmark": "segment",
        "clouds": len(rows),
        "median_s": med,
        "median_points_per_s": statistics.median(r["points_per_s"] for r in rows),
        "median_ratio_open3d_over_ours": statistics.median(r["ratio_open3d_over_ours"] for r in rows),
        "load_1min": os.getloadavg()[0], "cpus": os.cpu_count(),
        "rows": rows,
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "segment.json").write_text(json.dumps(summary, indent=2))
    print(f"{'cloud':40s} {'points':>8s} {'ours ms':>9s} {'o3d ms':>9s} {'o3d/ours':>9s}")
    for r in rows:
        print(f"{r['cloud']:40s} {r['points']:8d} {1e3 * r['ours_s']:9.1f} {1e3 * r['open3d_s']:9.1f} "
              f"{r['ratio_open3d_over_ours']:9.2f}")
    print(f"median {1e3 * med:.1f} ms per cloud, {summary['median_points_per_s'] / 1e6:.2f} M points/s, "
          f"open3d baseline / ours = {summary['median_ratio_open3d_over_ours']:.2f}")


if __name__ == "__main__":
    main()
