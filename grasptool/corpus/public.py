"""Import public object meshes into an evaluation corpus: pybullet_data's procedurally generated
objects (`random_urdfs/NNN/NNN.urdf`, the objects of pybullet's KukaDiverseObject grasping
environment; zlib licence, bullet3).

    python -m grasptool.corpus.public [--out clouds/public/random_urdfs] [--first 0] [--count 100]
                                      [--config configs/corpus.yaml]

Only objects 000-499 can be imported: 500-999 are kept for judging and are refused before any
file of theirs is opened. The objects are split by a fixed rule on their number, decided before
anything was measured: even numbers are the train part (where algorithms are developed and
chosen), odd numbers the test part (reported once, after every choice).

For every object it writes, into `<out>/<split>/`:
    meshes/random_urdf_NNN.obj      the URDF's mesh in its own units, one `o` group per part
    random_urdf_NNN_table.pcd       the object's points of a single view of it on the table
    random_urdf_NNN_table.gt.json   the ground-truth sidecar (mesh, mesh_scale, pose, table, camera)

How the mesh is taken:
- The URDF's collision mesh and its `scale`. A uniform scale becomes the sidecar's `mesh_scale`
  (the mesh stays in the file's units); a non-uniform one is applied to the vertices.
- pybullet collides an OBJ as one convex hull per `o` group. Each group is written as the convex
  hull of its vertices: what the simulation of the source environment collides with. A group that
  is open or not convex in the file (none in 000-499 as far as the importer has seen; it counts
  them) thereby becomes closed and convex, so every part is watertight.
- The parts may overlap and need not touch: the object is the rigid union of its parts, as in the
  source environment. The simulation uses the parts as the object's convex decomposition
  (grasptool.sim.objects.own_convex_parts) and their union for the mass properties.
- The stored cloud keeps the object's points only (the table's points are 80 % of a single view's
  bytes); the sidecar still describes the table, and `grasptool evaluate` renders every pose again.
"""

from __future__ import annotations

import argparse
import sys
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from grasptool.config import load_model
from grasptool.corpus.build import DEFAULT_CONFIG, CorpusConfig, _at_resolution, _seed
from grasptool.errors import GraspToolError, InputError
from grasptool.io.atomic import write_text
from grasptool.io.meshes import load_mesh, read_obj_groups
from grasptool.perception.scan import SceneObject, load_camera, place_on_table, render, write_scan

HELD_OUT_FIRST = 500  # random_urdfs 500-999 are for judging only: never imported, read or listed
SOURCE = "pybullet_data random_urdfs (bullet3, zlib licence)"
LICENCE = "zlib"


def split_of(number: int) -> str:
    """The fixed split of the importable objects: even numbers train, odd numbers test."""
    check_number(number)
    return "train" if number % 2 == 0 else "test"


def check_number(number: int) -> None:
    """Refuse anything outside 000-499 before a file of it is touched."""
    if not 0 <= int(number) < HELD_OUT_FIRST:
        raise InputError(f"random_urdfs/{int(number):03d}: only objects 000-{HELD_OUT_FIRST - 1} may be imported "
                         f"({HELD_OUT_FIRST}-999 are held out)")


def object_name(number: int) -> str:
    return f"random_urdf_{int(number):03d}"


def random_urdfs_root() -> Path:
    import pybullet_data

    return Path(pybullet_data.getDataPath()) / "random_urdfs"


def urdf_path(number: int, root: Path | None = None) -> Path:
    check_number(number)
    return (root or random_urdfs_root()) / f"{int(number):03d}" / f"{int(number):03d}.urdf"


@dataclass(frozen=True)
class UrdfMesh:
    """The mesh a one-link URDF collides with, and the scale the URDF gives it."""

    path: Path
    scale: np.ndarray  # (3,)


def urdf_mesh(path: Path) -> UrdfMesh:
    """The collision mesh (else the visual mesh) of a URDF's first link, with its `scale`."""
    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise InputError(f"{path}: cannot read the URDF ({exc})") from None
    for tag in ("collision", "visual"):
        mesh = root.find(f"./link/{tag}/geometry/mesh")
        if mesh is not None and mesh.get("filename"):
            scale = np.array([float(v) for v in (mesh.get("scale") or "1 1 1").split()], float)
            if scale.shape != (3,) or not np.all(scale > 0):
                raise InputError(f"{path}: mesh scale {mesh.get('scale')!r} is not three positive numbers")
            return UrdfMesh(path.parent / mesh.get("filename"), scale)
    raise InputError(f"{path}: the URDF's link has no mesh geometry")


@dataclass(frozen=True)
class ImportedMesh:
    parts: list  # trimesh.Trimesh, closed and convex, in the file's units (times a non-uniform scale)
    mesh_scale: float  # the uniform scale left to the sidecar
    replaced: int  # groups that were open or not convex in the file and became their hull


def convex_parts(obj_path: Path, scale: np.ndarray) -> ImportedMesh:
    """The OBJ's groups as convex hulls (what pybullet collides with), with the URDF's scale."""
    import trimesh


    uniform = bool(np.allclose(scale, scale[0]))
    stretch = np.ones(3) if uniform else np.asarray(scale, float)
    parts, replaced = [], 0
    for v, f in read_obj_groups(obj_path):
        part = trimesh.Trimesh(v * stretch, f, process=True)
        if not (part.is_watertight and part.is_convex):
            replaced += 1
        hull = trimesh.convex.convex_hull(v * stretch)
        if hull.volume <= 0:  # a flat or degenerate group: nothing a hull could collide with
            continue
        parts.append(hull)
    if not parts:
        raise InputError(f"{obj_path}: no group of the mesh encloses a volume")
    return ImportedMesh(parts, float(scale[0]) if uniform else 1.0, replaced)


def parts_obj_text(parts) -> str:
    """One `o part<i>` group per part (1-based indices across the file), 6 significant digits."""
    lines, base = [], 1
    for i, p in enumerate(parts):
        lines.append(f"o part{i}")
        lines += [f"v {x:.6g} {y:.6g} {z:.6g}" for x, y, z in np.asarray(p.vertices)]
        lines += [f"f {a + base} {b + base} {c + base}" for a, b, c in np.asarray(p.faces)]
        base += len(p.vertices)
    return "\n".join(lines) + "\n"


def import_object(number: int, out: Path, cfg, root: Path | None = None) -> dict:
    """Write one object's mesh, single-view cloud and sidecar into `out/<split>/`; its row."""
    split = split_of(number)  # refuses 500-999 before any path of theirs is built
    src = urdf_mesh(urdf_path(number, root))
    imported = convex_parts(src.path, src.scale)
    name = object_name(number)
    folder = Path(out) / split
    mesh_path = folder / "meshes" / f"{name}.obj"
    write_text(mesh_path, parts_obj_text(imported.parts))
    mesh = load_mesh(mesh_path, imported.mesh_scale)  # render exactly what the sidecar points to
    pose = place_on_table(mesh, xy=cfg.table.center, yaw_deg=0.0, top_z=cfg.table.top_z)
    obj = [SceneObject(name, mesh, pose, mesh_path=mesh_path, mesh_scale=imported.mesh_scale)]
    view = _at_resolution(cfg.single, cfg.resolution)
    scan = render(obj, load_camera(view.camera), view.pose(obj), table=cfg.table, noise=cfg.noise,
                  seed=_seed(cfg.seed, name, "table"), name=view.name)
    scan = scan.select(np.flatnonzero(scan.labels > 0))  # the object's points; the table stays described
    cloud = folder / f"{name}_table.pcd"
    meta = {"corpus": {"object": name, "group": f"random_urdfs-{split}", "variant": "table",
                       "resolution": cfg.resolution, "voxel": 0.0, "split": split,
                       "source": {"set": "pybullet_data/random_urdfs", "number": int(number),
                                  "urdf": f"random_urdfs/{int(number):03d}/{int(number):03d}.urdf",
                                  "urdf_scale": [float(s) for s in src.scale], "licence": LICENCE,
                                  "parts": len(imported.parts), "parts_made_convex": imported.replaced}}}
    side = write_scan(cloud, scan, encoding=cfg.encoding, extra=meta)
    ext = np.asarray(mesh.extents, float)
    return {"object": name, "number": int(number), "split": split, "parts": len(imported.parts),
            "replaced": imported.replaced, "extents_m": [round(float(e), 4) for e in ext],
            "n_points": len(scan), "bytes": cloud.stat().st_size + side.stat().st_size + mesh_path.stat().st_size}


def readme(rows: list[dict]) -> str:
    """The corpus README: source, licence, split rule and one line per object."""
    total = sum(r["bytes"] for r in rows)
    numbers = [r["number"] for r in rows]
    lines = [
        f"# Public objects: pybullet_data random_urdfs {min(numbers):03d}-{max(numbers):03d}",
        "",
        "Generated by `make clouds-public` (`python -m grasptool.corpus.public`); do not edit by hand.",
        "",
        "- Source: the procedurally generated objects of `pybullet_data` (`random_urdfs/NNN/NNN.urdf`",
        "  and its OBJ), the objects of pybullet's KukaDiverseObject grasping environment, from the",
        "  bullet3 repository (https://github.com/bulletphysics/bullet3), shipped in the `pybullet`",
        "  wheel. Licence: zlib (bullet3's LICENSE.txt), which permits redistribution of altered",
        "  copies when marked as such: the meshes here are altered (each part replaced by its",
        "  convex hull, 6 significant digits).",
        "- Only objects 000-499 may be imported. 500-999 are held out for judging; the importer",
        "  refuses them before opening any of their files.",
        "- Split, fixed before anything was measured: even numbers are `train/` (develop and choose",
        "  there), odd numbers `test/` (reported once, after every choice was frozen).",
        "- Each mesh is the URDF's OBJ, one `o` group per convex part, in the OBJ's units; the URDF's",
        "  scale (0.015 for all of these) is the sidecar's `mesh_scale`. The object is the rigid union",
        "  of its parts, which may overlap or stand apart, as in the source environment. pybullet",
        "  collides an OBJ group as its convex hull, so every part is written as its hull: every part",
        "  is closed (watertight) and convex; the `made convex` column counts the parts that were not",
        "  in the file.",
        "- Each `_table` sidecar describes the single view of `configs/corpus.yaml` (table 0.40 x",
        "  0.30 m at z = 0, Kinect at 320x240, 0.75 m, 40 degrees up); the `.pcd` keeps the object's",
        "  points only. `grasptool evaluate --corpus clouds/public/random_urdfs/train` renders every",
        "  pose again from the sidecar.",
        f"- {len(rows)} objects, {total / 1e6:.2f} MB in all.",
        "",
        "| object | split | parts | made convex | extents x, y, z (cm) | points |",
        "| --- | --- | ---: | ---: | --- | ---: |",
    ]
    for r in rows:
        ext = ", ".join(f"{100 * e:.1f}" for e in r["extents_m"])
        lines.append(f"| {r['object']} | {r['split']} | {r['parts']} | {r['replaced']} | {ext} | {r['n_points']} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m grasptool.corpus.public", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="clouds/public/random_urdfs", help="output folder")
    ap.add_argument("--first", type=int, default=0, help="first object number (default 0)")
    ap.add_argument("--count", type=int, default=100, help="objects first .. first+count-1 (default 100)")
    ap.add_argument("--config", default=str(DEFAULT_CONFIG), help="corpus YAML: table, camera, seed, noise")
    args = ap.parse_args(argv)
    try:
        numbers = list(range(args.first, args.first + args.count))
        if not numbers:
            raise InputError("--count must be at least 1")
        for n in (numbers[0], numbers[-1]):
            check_number(n)
        cfg = load_model(CorpusConfig, args.config, {})
        t0 = time.perf_counter()
        rows = []
        for n in numbers:
            rows.append(import_object(n, Path(args.out), cfg))
            r = rows[-1]
            print(f"{r['object']} {r['split']:5s} parts {r['parts']:3d} points {r['n_points']:5d}")
        write_text(Path(args.out) / "README.md", readme(rows))
    except GraspToolError as exc:
        print(f"grasptool.corpus.public: error: {exc}", file=sys.stderr)
        return exc.exit_code
    print(f"imported {len(rows)} objects into {args.out} in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
