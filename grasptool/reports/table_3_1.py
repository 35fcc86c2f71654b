"""Thesis Table 3.1 reproduced: force balance of the `pca` grasp on single-view clouds.

For each object of the table (spray bottle, cup, water bottle, oatmeal box) the corpus's
single view with the table (`clouds/<object>_table.pcd`) is planned with the chapter-3
algorithm and the Lacquey Fetch gripper. The object's points are taken from the scan's
ground-truth labels (or, with --segment, from `segment`), so the table compares the grasping
and not the segmentation; the table plane comes from the sidecar. When no grasp is found at
the first viewpoint, the camera move of 3.2.3 is executed by re-rendering the object's mesh
from the new viewpoint, as the thesis's robot would move its camera. Writes
results/tables/table_3_1.md (+ .json with every number).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np

from grasptool.grasp_types import load_gripper
from grasptool.grasping.pca import load_config, plan
from grasptool.io.atomic import write_json, write_text
from grasptool.io.clouds import read_cloud
from grasptool.io.meshes import load_sidecar
from grasptool.perception.sidecar import sidecar_rescan

THESIS_FILE = "shared/thesis/000_bad835ac779d772c.txt"
# Thesis Table 3.1 (thesis text lines 672-674): XOY in radians, XOZ in millimetres.
THESIS = {
    "spray_bottle": ("Spray bottle", 0.108467, 2.185),
    "cup": ("Cup", 0.797198, 0.4709),
    "water_bottle": ("Water bottle", 0.0446418, 0.01),
    "oatmeal_box": ("Oatmeal box", 0.000365332, 1.56499),
}
# The corpus has no object called "cup": its cup with a handle is the mug.
CORPUS_NAME = {"cup": "mug"}


def object_cloud(path: Path, use_segment: bool = False):
    """(object cloud, table plane or None, sidecar) of a corpus cloud."""
    cloud = read_cloud(path)
    gt = load_sidecar(path)
    if use_segment:
        from grasptool.config import default_config_path, load_model
        from grasptool.perception.segment import SegmentConfig, segment
        from grasptool.perception.segment_methods import THESIS_METHOD

        # the thesis's pipeline, with its Euclidean clustering
        seg = segment(cloud, load_model(SegmentConfig, default_config_path("algorithms", "segment"),
                                        {"method": THESIS_METHOD}))
        plane = None if seg.table is None else np.r_[seg.table.normal, seg.table.offset]
        return seg.objects[0], plane if plane is not None else gt.table_plane, gt
    return cloud.select(gt.labels > 0), gt.table_plane, gt


def median_time(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def fmt(v, spec: str = ".4g") -> str:
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "—"
    return format(v, spec)


def run(corpus: Path, gripper_name: str, use_segment: bool, repeat: int) -> list[dict]:
    cfg = load_config()
    gripper = load_gripper(gripper_name)
    rows = []
    for key, (label, t_xoy, t_xoz) in THESIS.items():
        name = CORPUS_NAME.get(key, key)
        path = corpus / f"{name}_table.pcd"
        row = {"object": label, "corpus": name, "cloud": str(path), "thesis_xoy_rad": t_xoy, "thesis_xoz_mm": t_xoz}
        if not path.exists():
            rows.append(row | {"status": "missing", "reason": f"{path} not found (run `make clouds`)"})
            continue
        cloud, plane, gt = object_cloud(path, use_segment)
        rescan = sidecar_rescan(path)
        res = plan(cloud, gripper, cfg, rescan=rescan, table_plane=plane)
        # Time the search at the first viewpoint (a camera move would add the renderer's time).
        t = median_time(lambda: plan(cloud, gripper, cfg, table_plane=plane), repeat)
        row |= {"points": len(cloud), "status": res.status, "reason": res.reason, "time_s": t,
                "extent_mm": sorted((1e3 * gt.mesh(frame="mesh").extents).round(1).tolist(), reverse=True),
                "grasp_range_mm": 1e3 * (gripper.max_opening - 2 * cfg.clearance)}
        move = res.extra.get("camera_move")
        if move:
            row["camera_move"] = {"case": move["case"], "beta_deg": float(np.degrees(move["beta"])),
                                  "rescanned": move["rescanned"]}
        if res.grasps:
            g = res.grasps[0]
            row |= {"xoy_rad": g.metrics["xoy_angle"], "xoz_mm": 1e3 * g.metrics["xoz_dz"],
                    "width_mm": 1e3 * g.width, "viewpoint": g.metrics["viewpoint"]}
        rows.append(row)
    return rows


def markdown(rows: list[dict], gripper: str, use_segment: bool) -> str:
    lines = [
        "## Table 3.1 — force balance of the single-view `pca` grasp",
        "",
        f"Ours: `grasptool.grasping.pca`, gripper `{gripper}`, corpus single views with the table "
        f"(`*_table.pcd`), object points from {'`segment`' if use_segment else 'the ground-truth labels'}. "
        f"Thesis: Table 3.1 ({THESIS_FILE}, lines 672-674).",
        "",
        "| object | points | ours XOY (rad) | thesis XOY (rad) | ours XOZ (mm) | thesis XOZ (mm) | width (mm) | "
        "camera move | time (ms) | status |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | --- | ---: | --- |",
    ]
    for r in rows:
        mv = r.get("camera_move")
        mv_s = "—" if not mv else f"{mv['case']} β={mv['beta_deg']:.0f}°" + (" (re-scanned)" if mv["rescanned"] else "")
        status = r["status"] if r["status"] == "ok" else f"{r['status']}: {r.get('reason') or ''}"
        lines.append(
            f"| {r['object']} ({r['corpus']}) | {r.get('points', '—')} | {fmt(r.get('xoy_rad'))} | {fmt(r['thesis_xoy_rad'], 'g')} | "
            f"{fmt(r.get('xoz_mm'), '.3f')} | {fmt(r['thesis_xoz_mm'], 'g')} | {fmt(r.get('width_mm'), '.1f')} | {mv_s} | "
            f"{fmt(1e3 * r['time_s'], '.1f') if 'time_s' in r else '—'} | {status} |")
    lines += [
        "",
        "XOY: angle between the two fitted grasp sides (Eq 3.5), smaller is better. XOZ: |Z1 − Z2| of "
        "the two sides' mean depths. The thesis's meshes, camera poses and gripper size are not "
        "published, so the values are comparable in kind (near 0 for parallel sides, large for the "
        "tapered cup) rather than digit by digit. Time: median wall time of the search at the first "
        f"viewpoint (load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs during the run).",
        "",
    ]
    for r in rows:
        if r.get("extent_mm"):
            lines.append(f"- {r['object']}: mesh extents {' × '.join(f'{e:.0f}' for e in r['extent_mm'])} mm; "
                         f"grasp range of `{gripper}` {r['grasp_range_mm']:.0f} mm.")
    lines.append("")
    return "\n".join(lines)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--corpus", default="clouds")
    ap.add_argument("--out", default="results/tables")
    ap.add_argument("--gripper", default="lacquey_fetch")
    ap.add_argument("--segment", action="store_true", help="object points from `segment` instead of the labels")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    rows = run(Path(args.corpus), args.gripper, args.segment, args.repeat)
    out = Path(args.out)
    write_text(out / "table_3_1.md", markdown(rows, args.gripper, args.segment))
    write_json(out / "table_3_1.json", json.loads(json.dumps(rows, default=float)))
    print((out / "table_3_1.md").read_text())


if __name__ == "__main__":
    main()
