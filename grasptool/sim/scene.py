"""Where the object to grasp comes from: a bare mesh file, or a cloud's ground-truth sidecar
(`<cloud>.gt.json`: mesh, its pose in the cloud frame and the table top)."""

from __future__ import annotations

from pathlib import Path

from scipy.spatial.transform import Rotation

from grasptool.errors import InputError
from grasptool.io.meshes import SIDECAR_SUFFIX, load_sidecar, sidecar_path
from grasptool.sim.execute import SimObject


def sim_object(path: str | Path, object_index: int = 0) -> SimObject:
    """A mesh stands as it is (its own frame = the grasps' frame) on a table under its lowest
    point; a sidecar (or a cloud that has one) places the mesh where the cloud saw it."""
    p = Path(path)
    side = sidecar_path(p)
    if p.name.endswith(SIDECAR_SUFFIX) or (p.suffix.lower() in (".pcd", ".ply", ".npy", ".mcap") and side.exists()
                                           and not _is_mesh_ply(p)):
        gt = load_sidecar(side)
        objs = gt.objects
        if not objs:
            raise InputError(f"{side}: the sidecar lists no objects")
        if not 0 <= object_index < len(objs):
            raise InputError(f"{side}: object index {object_index} out of range (0-{len(objs) - 1})")
        T = gt.object_pose(object_index)
        table = gt.table
        return SimObject(mesh=gt.mesh_path(object_index), position=T[:3, 3].copy(),
                         quaternion=Rotation.from_matrix(T[:3, :3]).as_quat(),
                         scale=float(objs[object_index].get("mesh_scale", 1.0)),
                         table_height=None if table is None else float(table.get("top_z", 0.0)),
                         name=str(objs[object_index].get("name", "")))
    if not p.exists():
        raise InputError(f"{p}: object file not found (a mesh or a ground-truth sidecar)")
    return SimObject(mesh=p, name=p.stem)


def _is_mesh_ply(p: Path) -> bool:
    """A .ply may be a mesh or a cloud; it is a mesh when it has faces."""
    if p.suffix.lower() != ".ply" or not p.exists():
        return False
    with open(p, "rb") as f:
        head = f.read(2048)
    return b"element face" in head and b"element face 0" not in head

