"""Benchmark the convex decomposition the simulator uses for non-convex objects: how far its parts
leave the true mesh, per corpus object and method, and what it costs once (it is cached).

The grasp planners check a grasp against the true mesh, pybullet against the parts, so every
millimetre a part bulges outside the surface is a millimetre of collision the planner never saw.
Per object and method: the number of parts; the outward distance of the parts' surface
(20 000 area-weighted samples on the hulls pybullet builds; a sample inside the mesh counts 0,
one outside counts its distance to the true surface) as max and 99th percentile; the volume of
the union of the parts over the mesh volume, and the part volume outside the mesh (Monte Carlo,
200 000 points); and the decomposition's wall and CPU time. Seeded: the same meshes and settings
give the same table (times aside).

    python bench/bench_decomposition.py                     # all corpus objects, default methods
    python bench/bench_decomposition.py --objects mug u_part --method coacd:threshold=0.03
    python bench/bench_decomposition.py --objects vase --method coacd:max_convex_hull=48,max_ch_vertex=32
"""

from __future__ import annotations

import argparse
import glob
import statistics
import tempfile
import time
from pathlib import Path

from grasptool.io.atomic import write_json
from grasptool.io.meshes import load_mesh, load_sidecar
from grasptool.sim.objects import decompose, decomposition_fidelity
from grasptool.sim.protocol import load_object_physics

# the last one: the part cap that merges only the two objects with more than 64 parts (vase, teddy bear)
DEFAULT_METHODS = ["vhacd", "coacd:threshold=0.05", "coacd:threshold=0.03",
                   "coacd:threshold=0.03,max_convex_hull=64"]


def corpus_meshes(clouds: Path) -> dict[str, tuple[Path, float]]:
    """name -> (mesh path, scale), one entry per distinct mesh of the sidecars."""
    out = {}
    for s in sorted(glob.glob(str(clouds / "*.gt.json"))):
        gt = load_sidecar(s)
        path, scale = gt.mesh_path(0), float(gt.objects[0].get("mesh_scale", 1.0))
        out.setdefault(Path(path).stem, (Path(path), scale))
    return out


def parse_method(spec: str, base):
    """'coacd:threshold=0.03,seed=1' -> a Decomposition (the config's, with these fields changed)."""
    method, _, rest = spec.partition(":")
    update = {"method": method}
    for kv in filter(None, rest.split(",")):
        k, v = kv.split("=")
        cur = getattr(base, k)
        if isinstance(cur, str) or v.lower() == "none":
            update[k] = None if v.lower() == "none" else v
        else:  # an unset (None) field such as max_ch_vertex takes an int
            update[k] = (float if isinstance(cur, float) else int)(float(v))
    return base.model_validate({**base.model_dump(), **update})


def measure(name: str, path: Path, scale: float, spec: str, params, workdir: Path) -> dict:
    mesh = load_mesh(path, scale)
    row = {"object": name, "method": spec}
    if mesh.is_watertight and mesh.is_convex:  # collision_mesh uses such a mesh as one hull
        return {**row, "convex": True}
    src = workdir / f"{name}.obj"
    mesh.export(src)
    out = workdir / f"{name}_{spec.replace(':', '_').replace(',', '_')}.obj"
    t, c = time.perf_counter(), time.process_time()
    decompose(src, out, params)
    wall, cpu = time.perf_counter() - t, time.process_time() - c
    f = decomposition_fidelity(mesh, out)
    return {**row, "convex": False, "parts": f.n_parts, "outward_max_mm": round(f.outward_max * 1e3, 2),
            "outward_p99_mm": round(f.outward_p99 * 1e3, 2), "volume_ratio": round(f.volume_ratio, 3),
            "volume_outside": round(f.volume_outside, 4), "volume_missed": round(f.volume_missed, 4),
            "wall_s": round(wall, 1), "cpu_s": round(cpu, 1)}


def markdown(rows: list[dict], methods: list[str], load: str) -> str:
    lines = ["# Convex decomposition fidelity on the corpus meshes", "",
             "Outward distance of the parts' surface beyond the true mesh (what a grasp planned on the "
             "true mesh may hit in pybullet), union volume of the parts / mesh volume, part volume "
             "outside the mesh, and the one-time (cached) cost. Watertight convex meshes are used "
             f"as one hull and are exact. `python bench/bench_decomposition.py`; load average {load}.", "",
             "## Summary over the non-convex objects", "",
             "| method | objects | worst max mm | median max mm | worst p99 mm | median vol. outside | "
             "total parts | total wall s | slowest s |", "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for m in methods:
        r = [x for x in rows if x["method"] == m and not x["convex"]]
        if not r:
            continue
        mx = [x["outward_max_mm"] for x in r]
        lines.append(f"| {m} | {len(r)} | {max(mx):.2f} | {statistics.median(mx):.2f} | "
                     f"{max(x['outward_p99_mm'] for x in r):.2f} | "
                     f"{100 * statistics.median(x['volume_outside'] for x in r):.1f} % | "
                     f"{sum(x['parts'] for x in r)} | {sum(x['wall_s'] for x in r):.0f} | "
                     f"{max(x['wall_s'] for x in r):.0f} |")
    lines += ["", "## Per object", "",
              "| object | method | parts | outward max mm | outward p99 mm | volume ratio | vol. outside | "
              "vol. missed | wall s | CPU s |", "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for x in rows:
        if x["convex"]:
            if x["method"] == methods[0]:
                lines.append(f"| {x['object']} | convex: one hull | 1 | 0 | 0 | 1 | 0 | 0 | – | – |")
            continue
        lines.append(f"| {x['object']} | {x['method']} | {x['parts']} | {x['outward_max_mm']:.2f} | "
                     f"{x['outward_p99_mm']:.2f} | {x['volume_ratio']:.3f} | {100 * x['volume_outside']:.1f} % | "
                     f"{100 * x['volume_missed']:.1f} % | {x['wall_s']:.1f} | {x['cpu_s']:.1f} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--clouds", default="clouds")
    ap.add_argument("--objects", nargs="*", help="mesh names (default: every corpus mesh)")
    ap.add_argument("--method", action="append", help=f"method[:field=value,...] (default: {DEFAULT_METHODS})")
    ap.add_argument("--out", default="results/tables/decomposition.md",
                    help="the table's .md (a .json beside it); a folder (as `make bench` gives): decomposition.md in it")
    args = ap.parse_args()
    out = Path(args.out)
    if out.is_dir():
        out = out / "decomposition.md"
    out.parent.mkdir(parents=True, exist_ok=True)  # before the long run, not after it
    methods = args.method or DEFAULT_METHODS
    base = load_object_physics().decomposition
    meshes = corpus_meshes(Path(args.clouds))
    names = args.objects or sorted(meshes)
    rows = []
    with tempfile.TemporaryDirectory() as d:
        for name in names:
            for spec in methods:
                row = measure(name, *meshes[name], spec, parse_method(spec, base), Path(d))
                rows.append(row)
                print({k: v for k, v in row.items() if k != "convex"}, flush=True)
    load = " ".join(Path("/proc/loadavg").read_text().split()[:3]) if Path("/proc/loadavg").exists() else "n/a"
    text = markdown(rows, methods, load)
    out.write_text(text)
    write_json(out.with_suffix(".json"), {"benchmark": "decomposition", "methods": methods, "rows": rows})
    print(text)


if __name__ == "__main__":
    main()
