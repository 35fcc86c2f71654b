"""Build the bundled corpus: meshes, rendered clouds with ground-truth sidecars, and a README.

    python -m grasptool.corpus.build [--out clouds] [--quick] [--config configs/corpus.yaml]
                                     [--resolution qvga|vga] [--only NAME ...]

For every object of configs/corpus.yaml it writes
    meshes/<name>.obj                       the mesh (resting on z = 0)
    <name>_table.pcd   + .gt.json           single view, object standing on the table
    <name>_notable.pcd + .gt.json           single view, the object alone
    <name>_twocam.pcd  + .gt.json           head + hand cameras merged (thesis Fig 3.17/3.18)
and README.md listing every file. Same config and seed = the same files, byte for byte.
"""

from __future__ import annotations

import argparse
import sys
import time
import zlib
from pathlib import Path
from typing import Literal

from pydantic import Field, model_validator

from grasptool.config import CONFIG_ROOT, load_model
from grasptool.corpus.objects import OBJECTS, make
from grasptool.errors import GraspToolError, InputError
from grasptool.io.atomic import write_text
from grasptool.io.meshes import load_mesh
from grasptool.perception.scan import (
    Rig, SceneObject, Table, View, load_camera, place_on_table, render, render_two_camera, write_scan,
)
from grasptool.strict_model import StrictModel

DEFAULT_CONFIG = CONFIG_ROOT / "corpus.yaml"
VARIANTS = ("table", "notable", "twocam")


class ObjectEntry(StrictModel):
    yaw_deg: float = 0.0


class CorpusConfig(StrictModel):
    seed: int = 0
    noise: bool = True
    resolution: Literal["qvga", "vga"] = "qvga"
    voxel: float = Field(0.0, ge=0, le=0.05)
    encoding: Literal["ascii", "binary", "binary_compressed"] = "binary_compressed"
    table: Table = Table()
    single: View = View()
    rig: Rig = Rig()
    twocam_table: bool = False
    quick_objects: list[str] = []
    objects: dict[str, ObjectEntry]

    @model_validator(mode="after")
    def _check(self):
        unknown = [n for n in list(self.objects) + self.quick_objects if n not in OBJECTS]
        if unknown:
            raise ValueError(f"unknown objects {unknown} (known: {', '.join(OBJECTS)})")
        missing = [n for n in self.quick_objects if n not in self.objects]
        if missing:
            raise ValueError(f"quick_objects not listed under objects: {missing}")
        return self


def _at_resolution(view: View, resolution: str) -> View:
    """The view with its bundled camera at the corpus resolution (kinect -> kinect_qvga)."""
    if resolution == "qvga" and not view.camera.endswith("_qvga") and "/" not in view.camera and not view.camera.endswith(".yaml"):
        return view.model_copy(update={"camera": view.camera + "_qvga"})
    return view


def _seed(base: int, name: str, variant: str) -> int:
    """A per-cloud seed that does not depend on the order or number of objects."""
    return zlib.crc32(f"{base}:{name}:{variant}".encode())


def _mesh_obj_text(mesh) -> str:
    from trimesh.exchange.obj import export_obj

    return export_obj(mesh, include_normals=False, include_color=False, include_texture=False,
                      digits=6, header=None)


def build(out: Path, cfg: CorpusConfig, names: list[str] | None = None, log=print) -> list[dict]:
    out = Path(out)
    single = _at_resolution(cfg.single, cfg.resolution)
    rig = Rig(head=_at_resolution(cfg.rig.head, cfg.resolution), hand=_at_resolution(cfg.rig.hand, cfg.resolution))
    single_cam = load_camera(single.camera)
    rows = []
    for name in names or list(cfg.objects):
        t0 = time.perf_counter()
        mesh_path = out / "meshes" / f"{name}.obj"
        write_text(mesh_path, _mesh_obj_text(make(name)))
        mesh = load_mesh(mesh_path)  # render exactly what the sidecar points to
        pose = place_on_table(mesh, xy=cfg.table.center, yaw_deg=cfg.objects[name].yaw_deg, top_z=cfg.table.top_z)
        obj = [SceneObject(name, mesh, pose, mesh_path=mesh_path)]
        group = OBJECTS[name][1]
        scans = {
            "table": render(obj, single_cam, single.pose(obj), table=cfg.table, noise=cfg.noise,
                            seed=_seed(cfg.seed, name, "table"), name=single.name),
            "notable": render(obj, single_cam, single.pose(obj), table=None, noise=cfg.noise,
                              seed=_seed(cfg.seed, name, "notable"), name=single.name),
            "twocam": render_two_camera(obj, rig, table=cfg.table if cfg.twocam_table else None, noise=cfg.noise,
                                        seed=_seed(cfg.seed, name, "twocam")).merged,
        }
        for variant, scan in scans.items():
            scan = scan.subsample(cfg.voxel)
            path = out / f"{name}_{variant}.pcd"
            side = write_scan(path, scan, encoding=cfg.encoding,
                              extra={"corpus": {"object": name, "group": group, "variant": variant,
                                                "resolution": cfg.resolution, "voxel": cfg.voxel}})
            rows.append({
                "file": path.name, "sidecar": side.name, "object": name, "group": group, "variant": variant,
                "n_points": len(scan), "n_object": int((scan.labels > 0).sum()),
                "n_table": int((scan.labels == 0).sum()) if scan.table is not None else 0,
                "cameras": [(c.name, c.pose.position) for c in scan.cameras],
                "bytes": path.stat().st_size + side.stat().st_size,
            })
        log(f"{name:22s} " + "  ".join(f"{r['variant']} {r['n_points']:6d}" for r in rows[-3:])
            + f"  ({time.perf_counter() - t0:.2f} s)")
    return rows


def rows_on_disk(out: Path, cfg: CorpusConfig) -> list[dict]:
    """Every corpus cloud in `out` (from its sidecar), in config then variant order, so the README
    stays complete when only some objects were rebuilt."""
    import json

    order = {n: i for i, n in enumerate(cfg.objects)}
    rows = []
    for side in out.glob("*.gt.json"):
        data = json.loads(side.read_text(encoding="utf-8"))
        meta = data.get("corpus")
        cloud = out / data["cloud"]
        if not meta or not cloud.exists():
            continue
        rows.append({
            "file": cloud.name, "object": meta["object"], "group": meta["group"], "variant": meta["variant"],
            "n_points": data["n_points"], "n_object": sum(o["n_points"] for o in data["objects"]),
            "n_table": data["table"]["n_points"] if data["table"] else 0,
            "cameras": [(c["name"], c["position"]) for c in data["cameras"]],
            "bytes": cloud.stat().st_size + side.stat().st_size,
        })
    rank = {v: i for i, v in enumerate(VARIANTS)}
    rows.sort(key=lambda r: (order.get(r["object"], len(order)), r["object"], rank.get(r["variant"], 9)))
    return rows


def readme(rows: list[dict], cfg: CorpusConfig, out: Path) -> str:
    mesh_bytes = sum(p.stat().st_size for p in (out / "meshes").glob("*.obj"))
    total = sum(r["bytes"] for r in rows) + mesh_bytes
    res = "320x240 (QVGA)" if cfg.resolution == "qvga" else "640x480 (VGA)"
    lines = [
        "# Bundled clouds",
        "",
        "Generated by `make clouds` (`python -m grasptool.corpus.build --out clouds`) from",
        "`configs/corpus.yaml`; do not edit by hand. Every cloud is rendered by the virtual depth",
        "camera (`grasptool scan`) from a mesh in `meshes/` and has a ground-truth sidecar",
        "`<cloud>.gt.json` (object mesh and pose, cameras, per-point labels 0 = table / 1 = object,",
        "run-length encoded; read it with `grasptool.io.meshes.load_sidecar`).",
        "",
        f"- Frame: `world`, table top at z = 0 ({cfg.table.size[0]:.2f} x {cfg.table.size[1]:.2f} m), "
        "the object standing on it at the origin.",
        f"- Cameras at {res} with sensor noise and dropout (configs/cameras/); "
        f"voxel subsampling: {'none' if cfg.voxel == 0 else f'{cfg.voxel * 1000:.1f} mm'}; base seed {cfg.seed}.",
        "- `_table`: single view with the table; `_notable`: the same view without it; `_twocam`: head",
        "  (Kinect) and hand (Xtion) clouds merged, head points first (the PCD viewpoint is the head",
        "  camera; both cameras' poses are in the sidecar, `camera_index` says which saw each point).",
        f"- {len(rows)} clouds, {len(list((out / 'meshes').glob('*.obj')))} meshes, {total / 1e6:.2f} MB in all.",
        "- Full 640x480 frames (about 4x the points, like the thesis's clouds; not committed):",
        "  `python -m grasptool.corpus.build --resolution vga --out DIR`.",
        "",
        "| file | object | group | points | object / table | viewpoint(s) (x, y, z m) | kB |",
        "| --- | --- | --- | ---: | ---: | --- | ---: |",
    ]
    for r in rows:
        vps = "; ".join(f"{n} (" + ", ".join(f"{round(v, 2) + 0.0:.2f}" for v in p) + ")" for n, p in r["cameras"])
        lines.append(f"| {r['file']} | {r['object']} | {r['group']} | {r['n_points']} | "
                     f"{r['n_object']} / {r['n_table']} | {vps} | {r['bytes'] / 1000:.0f} |")
    lines += ["", "Meshes (`meshes/*.obj`, metres, watertight):", ""]
    lines += [f"- `{p.name}` ({p.stat().st_size / 1000:.0f} kB)" for p in sorted((out / "meshes").glob("*.obj"))]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m grasptool.corpus.build", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="clouds", help="output folder (default: clouds)")
    ap.add_argument("--config", default=str(DEFAULT_CONFIG), help="corpus YAML (default: configs/corpus.yaml)")
    ap.add_argument("--quick", action="store_true", help="only the config's quick_objects (a fast subset)")
    ap.add_argument("--only", nargs="+", metavar="NAME", help="only these objects")
    ap.add_argument("--resolution", choices=("qvga", "vga"), help="override the config's camera resolution")
    args = ap.parse_args(argv)
    try:
        cfg = load_model(CorpusConfig, args.config, {"resolution": args.resolution})
        names = args.only or (cfg.quick_objects if args.quick else None)
        if names:
            bad = [n for n in names if n not in cfg.objects]
            if bad:
                raise InputError(f"objects not in {args.config}: {', '.join(bad)}")
        out = Path(args.out)
        t0 = time.perf_counter()
        rows = build(out, cfg, names)
        write_text(out / "README.md", readme(rows_on_disk(out, cfg), cfg, out))
    except GraspToolError as exc:
        print(f"grasptool.corpus.build: error: {exc}", file=sys.stderr)
        return exc.exit_code
    total = sum(r["bytes"] for r in rows)
    print(f"wrote {len(rows)} clouds + sidecars ({total / 1e6:.2f} MB) and README.md to {out} "
          f"in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
