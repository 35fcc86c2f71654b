"""Meshes (OBJ/STL/PLY via trimesh) and the ground-truth sidecar written beside a rendered cloud.

Sidecar `<cloud stem>.gt.json` (schema "grasptool.scan/1"), all poses in the cloud's frame:

    cloud        file name of the cloud it describes (same folder)
    frame        the cloud's frame ("world": table top at z = 0)
    seed, noise  how it was rendered
    n_points     points in the cloud, in file order
    objects      [{id, name, mesh (path relative to the sidecar), pose: {matrix (4x4, mesh ->
                 cloud frame), position, quaternion (x, y, z, w)}, n_points, watertight}]
    table        {id: 0, kind, size, thickness, center, top_z, plane [a, b, c, d] with
                 a x + b y + c z + d = 0, n_points} or null when rendered without a table
    cameras      [{name, model, intrinsics {width, height, fx, fy, cx, cy, min_range,
                 max_range}, sensor {noise, dropout, quantization}, position, quaternion
                 (x, y, z, w; camera axes x right, y down, z forward), matrix (4x4 camera ->
                 cloud frame), n_points}] (perception.scan.scene_from_sidecar renders it again)
    labels       per point: 0 = table, k = objects[k-1]; run-length encoded in file order as
                 {"encoding": "rle", "values": [...], "lengths": [...], "legend": {...}}
    camera_index per point: index into `cameras`, run-length encoded the same way

Points are written in the camera's raster order, so the labels form long runs and the
run-length form is a few kB even for a VGA frame; `load_sidecar` decodes it to a uint8 array.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from grasptool.errors import InputError
from grasptool.io.atomic import write_text

MESH_SUFFIXES = (".obj", ".stl", ".ply", ".off", ".glb", ".gltf")
SIDECAR_SCHEMA = "grasptool.scan/1"
SIDECAR_SUFFIX = ".gt.json"


def read_obj_groups(path: Path) -> list[tuple[np.ndarray, np.ndarray]]:
    """(vertices, triangles) of every `o`/`g` group of an OBJ, each with its own vertex numbering.
    Polygons are fanned into triangles; texture and normal indices are ignored."""
    verts: list[list[float]] = []
    groups: list[list[list[int]]] = [[]]
    for line in Path(path).read_text(encoding="utf-8", errors="replace").splitlines():
        tag, _, rest = line.strip().partition(" ")
        if tag == "v":
            verts.append([float(x) for x in rest.split()[:3]])
        elif tag == "f":
            idx = [int(t.split("/")[0]) for t in rest.split()]
            idx = [i - 1 if i > 0 else len(verts) + i for i in idx]
            groups[-1] += [[idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1)]
        elif tag in ("o", "g") and groups[-1]:
            groups.append([])
    v = np.asarray(verts, float)
    out = []
    for faces in groups:
        if not faces:
            continue
        f = np.asarray(faces, np.int64)
        used, inverse = np.unique(f, return_inverse=True)
        out.append((v[used], inverse.reshape(f.shape)))
    if not out:
        raise InputError(f"{path}: the OBJ has no faces")
    return out


def load_mesh(path, scale: float = 1.0):
    """A triangle mesh from OBJ/STL/PLY (several parts are concatenated), as `trimesh.Trimesh`.

    Raises InputError for a missing, empty, unreadable or degenerate file. `scale` converts
    units (e.g. 0.001 for a mesh in millimetres)."""
    import trimesh

    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: mesh file not found")
    if path.is_dir():
        raise InputError(f"{path}: is a directory, expected a mesh file ({', '.join(MESH_SUFFIXES)})")
    suffix = path.suffix.lower()
    if suffix not in MESH_SUFFIXES:
        raise InputError(f"{path}: unsupported mesh format '{suffix or '(none)'}' (use {', '.join(MESH_SUFFIXES)})")
    try:
        if path.stat().st_size == 0:
            raise InputError(f"{path}: mesh file is empty")
        with open(path, "rb"):
            pass
    except PermissionError:
        raise InputError(f"{path}: cannot read the mesh file (permission denied)") from None
    try:
        mesh = trimesh.load(path, force="mesh", process=True)
    except InputError:
        raise
    except Exception as exc:  # trimesh raises many types for broken files
        msg = str(exc).splitlines()[0] if str(exc) else exc.__class__.__name__
        raise InputError(f"{path}: cannot read the mesh ({msg})") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise InputError(f"{path}: the mesh has no triangles")
    if not np.isfinite(mesh.vertices).all():
        raise InputError(f"{path}: the mesh has non-finite (NaN/inf) vertex coordinates")
    if not np.isfinite(scale) or scale <= 0:
        raise InputError(f"mesh scale must be a positive number, got {scale}")
    if scale != 1.0:
        mesh.apply_scale(scale)
    if float(np.max(mesh.extents)) <= 1e-9 or float(mesh.area) <= 1e-12:
        raise InputError(f"{path}: the mesh is degenerate (zero size or zero area)")
    return mesh


def mesh_info(mesh) -> dict:
    """Counts, size and whether the mesh is closed (volume only means something then)."""
    info = {
        "n_vertices": int(len(mesh.vertices)),
        "n_faces": int(len(mesh.faces)),
        "watertight": bool(mesh.is_watertight),
        "extents": [float(v) for v in mesh.extents],
    }
    if mesh.is_watertight:
        info["volume"] = float(mesh.volume)
    return info


# ---- run-length code for per-point labels -------------------------------------------------

def rle_encode(values) -> dict:
    values = np.asarray(values).ravel()
    if values.size == 0:
        return {"encoding": "rle", "values": [], "lengths": []}
    starts = np.flatnonzero(np.r_[True, values[1:] != values[:-1]])
    lengths = np.diff(np.r_[starts, values.size])
    return {"encoding": "rle", "values": values[starts].astype(int).tolist(), "lengths": lengths.astype(int).tolist()}


def rle_decode(code: dict, dtype=np.uint8) -> np.ndarray:
    if code.get("encoding") != "rle":
        raise ValueError(f"unknown label encoding {code.get('encoding')!r}")
    values = np.asarray(code["values"], dtype=np.int64)
    lengths = np.asarray(code["lengths"], dtype=np.int64)
    if values.shape != lengths.shape or (lengths < 0).any():
        raise ValueError("run-length code: values and lengths differ in size or have negative runs")
    return np.repeat(values, lengths).astype(dtype)


# ---- sidecar -----------------------------------------------------------------------------

def sidecar_path(cloud_path) -> Path:
    """`<folder>/<stem>.gt.json` for a cloud file (or the path itself if it is a sidecar)."""
    p = Path(cloud_path)
    if p.name.endswith(SIDECAR_SUFFIX):
        return p
    return p.with_name(p.stem + SIDECAR_SUFFIX)


_NUMBER_LIST = re.compile(r"\[\s*(-?[\d.eE+-]+(?:,\s*-?[\d.eE+-]+)*)\s*\]")


def write_sidecar(path, data: dict) -> None:
    """Indented JSON with lists of numbers kept on one line (readable and a few kB)."""
    text = json.dumps(data, indent=2, allow_nan=False)
    text = _NUMBER_LIST.sub(lambda m: "[" + ", ".join(v.strip() for v in m.group(1).split(",")) + "]", text)
    write_text(path, text + "\n")


@dataclass(frozen=True)
class GroundTruth:
    """A decoded sidecar. `labels[i]` is 0 for table points and k for points of objects[k-1]."""

    path: Path
    data: dict
    labels: np.ndarray
    camera_index: np.ndarray

    @property
    def n_points(self) -> int:
        return int(self.data["n_points"])

    @property
    def objects(self) -> list[dict]:
        return list(self.data["objects"])

    @property
    def object_name(self) -> str:
        return self.data["objects"][0]["name"]

    @property
    def frame(self) -> str:
        return self.data["frame"]

    @property
    def table(self) -> dict | None:
        return self.data.get("table")

    @property
    def table_plane(self) -> np.ndarray | None:
        """[a, b, c, d] of the table top (a x + b y + c z + d = 0), or None."""
        t = self.data.get("table")
        return None if t is None else np.asarray(t["plane"], dtype=np.float64)

    @property
    def cameras(self) -> list[dict]:
        return list(self.data["cameras"])

    @property
    def viewpoints(self) -> np.ndarray:
        """(K, 3) camera positions in the cloud frame (head first for a two-camera cloud)."""
        return np.array([c["position"] for c in self.data["cameras"]], dtype=np.float64).reshape(-1, 3)

    def object_mask(self, object_id: int | None = None) -> np.ndarray:
        """Points of one object (id from 1), or of any object when None."""
        if object_id is None:
            return self.labels > 0
        return self.labels == object_id

    @property
    def table_mask(self) -> np.ndarray:
        return self.labels == 0

    def object_pose(self, index: int = 0) -> np.ndarray:
        return np.asarray(self.data["objects"][index]["pose"]["matrix"], dtype=np.float64)

    def mesh_path(self, index: int = 0) -> Path:
        return (self.path.parent / self.data["objects"][index]["mesh"]).resolve()

    def mesh(self, index: int = 0, frame: str = "cloud"):
        """The object's mesh as trimesh, posed in the cloud frame (or its own with frame='mesh')."""
        mesh = load_mesh(self.mesh_path(index), float(self.data["objects"][index].get("mesh_scale", 1.0)))
        if frame == "cloud":
            mesh.apply_transform(self.object_pose(index))
        elif frame != "mesh":
            raise ValueError(f"frame must be 'cloud' or 'mesh', got {frame!r}")
        return mesh


def load_sidecar(path) -> GroundTruth:
    """Read `<cloud>.gt.json`; `path` may be the sidecar itself or the cloud it belongs to."""
    p = sidecar_path(path)
    if not p.exists():
        raise InputError(f"{p}: ground-truth sidecar not found")
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"{p}: cannot read the sidecar ({exc.__class__.__name__}: {exc})") from None
    if not isinstance(data, dict) or data.get("schema") != SIDECAR_SCHEMA:
        raise InputError(f"{p}: not a {SIDECAR_SCHEMA} sidecar")
    try:
        labels = rle_decode(data["labels"])
        cams = rle_decode(data["camera_index"])
    except (KeyError, ValueError, TypeError) as exc:
        raise InputError(f"{p}: malformed per-point labels ({exc})") from None
    n = int(data.get("n_points", -1))
    if labels.size != n or cams.size != n:
        raise InputError(f"{p}: labels cover {labels.size} points, camera index {cams.size}, cloud has {n}")
    return GroundTruth(path=p, data=data, labels=labels, camera_index=cams)
