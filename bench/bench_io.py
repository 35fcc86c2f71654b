"""Benchmark cloud I/O: read and write time of a 1M-point cloud (points, normals, colours; 200k
for ascii) in every format and encoding, as points/s and as a ratio to open3d's reader and writer measured in
the same run (open3d is C++; a ratio near 1 means our numpy path costs nothing extra)."""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

import numpy as np

from grasptool.cloud import Cloud
from grasptool.io.clouds import read_cloud, write_cloud

from timing import median_time  # bench/timing.py (scripts run from bench/)

FORMATS = [("pcd", "binary", {}), ("pcd", "binary_compressed", {"compressed": True}),
           ("pcd", "ascii", {"write_ascii": True}), ("ply", "binary_little_endian", {}),
           ("ply", "ascii", {"write_ascii": True})]




def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="results/bench")
    ap.add_argument("--points", type=int, default=1_000_000)
    ap.add_argument("--ascii-points", type=int, default=200_000, help="ascii is slow everywhere: a smaller cloud")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    import open3d as o3d

    def clouds(n):
        rng = np.random.default_rng(0)
        normals = rng.normal(size=(n, 3))
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        cloud = Cloud(rng.uniform(-1, 1, (n, 3)), normals=normals, colors=rng.random((n, 3)))
        pc = o3d.geometry.PointCloud()
        pc.points = o3d.utility.Vector3dVector(cloud.points)
        pc.normals = o3d.utility.Vector3dVector(cloud.normals)
        pc.colors = o3d.utility.Vector3dVector(cloud.colors)
        return cloud, pc

    rows = []
    with tempfile.TemporaryDirectory() as d:
        for ext, encoding, o3d_kwargs in FORMATS:
            ours, theirs = Path(d) / f"ours.{ext}", Path(d) / f"o3d.{ext}"
            n = args.ascii_points if encoding == "ascii" else args.points
            cloud, pc = clouds(n)
            repeat = 1 if encoding == "ascii" else args.repeat
            w_ours = median_time(lambda: write_cloud(ours, cloud, encoding=encoding), repeat)
            w_o3d = median_time(lambda: o3d.io.write_point_cloud(str(theirs), pc, **o3d_kwargs), repeat)
            r_ours = median_time(lambda: read_cloud(ours), repeat)
            r_o3d = median_time(lambda: o3d.io.read_point_cloud(str(ours)), repeat)
            rows.append({"format": ext, "encoding": encoding, "points": n, "bytes": ours.stat().st_size,
                         "read_s": r_ours, "read_points_per_s": n / r_ours, "read_ratio_to_open3d": r_ours / r_o3d,
                         "write_s": w_ours, "write_points_per_s": n / w_ours,
                         "write_ratio_to_open3d": w_ours / w_o3d})
            print(f"{ext:4s} {encoding:21s} read {r_ours:6.3f} s ({n / r_ours / 1e6:5.1f} Mpts/s, "
                  f"x{r_ours / r_o3d:4.2f} open3d)  write {w_ours:6.3f} s (x{w_ours / w_o3d:4.2f} open3d)")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "io.json").write_text(json.dumps({"benchmark": "cloud_io", "rows": rows}, indent=2) + "\n")
    print(f"wrote {out / 'io.json'}")


if __name__ == "__main__":
    main()
