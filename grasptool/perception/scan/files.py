"""A scan on disk: the cloud and its `<stem>.gt.json` sidecar (grasptool.io.meshes), and the
scene a sidecar describes rebuilt, ready to render again."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from grasptool.errors import NoResultError
from grasptool.io.clouds import write_cloud
from grasptool.io.meshes import GroundTruth, load_mesh, load_sidecar, sidecar_path, write_sidecar
from grasptool.perception.scan.camera import CameraModel, CameraPose, load_camera
from grasptool.perception.scan.scans import Scan
from grasptool.perception.scan.tabletop import SceneObject, Table


def write_scan(cloud_path, scan: Scan, *, encoding: str | None = None, extra: dict | None = None) -> Path:
    """Write the cloud (format by extension) and its `<stem>.gt.json` sidecar; returns the
    sidecar's path. An empty scan is a NoResultError (nothing was seen)."""
    if len(scan) == 0:
        raise NoResultError("the camera sees nothing of the scene (check the camera pose and range)")
    cloud_path = Path(cloud_path)
    side = sidecar_path(cloud_path)
    data = scan.sidecar(cloud_path, extra)  # built first: a bad object fails before any write
    write_cloud(cloud_path, scan.cloud, encoding=encoding) if encoding else write_cloud(cloud_path, scan.cloud)
    write_sidecar(side, data)
    return side


@dataclass(frozen=True)
class SidecarScene:
    """What a sidecar describes, ready to render again: objects, table, cameras (name, model, pose)."""

    objects: list[SceneObject]
    table: Table | None
    cameras: list[tuple[str, CameraModel, CameraPose]]
    seed: int
    noise: bool


def scene_from_sidecar(path_or_gt) -> SidecarScene:
    """Rebuild the scanned scene of a cloud's sidecar (path of either, or a loaded GroundTruth).
    Camera models come from the sidecar itself, so a custom camera YAML is not needed again."""
    gt = path_or_gt if isinstance(path_or_gt, GroundTruth) else load_sidecar(path_or_gt)
    objects = []
    for i, o in enumerate(gt.objects):
        scale = float(o.get("mesh_scale", 1.0))
        objects.append(SceneObject(o["name"], load_mesh(gt.mesh_path(i), scale=scale), gt.object_pose(i),
                                   mesh_path=gt.mesh_path(i), mesh_scale=scale))
    table = None
    if gt.table is not None:
        t = gt.table
        table = Table(size=tuple(t["size"]), thickness=t["thickness"], center=tuple(t["center"]), top_z=t["top_z"])
    cameras = []
    for c in gt.cameras:
        if "sensor" in c:
            model = CameraModel(name=c["model"], **c["intrinsics"], **c["sensor"])
        else:
            model = load_camera(c["model"])
        cameras.append((c["name"], model, CameraPose.from_matrix(c["matrix"])))
    return SidecarScene(objects, table, cameras, int(gt.data.get("seed", 0)), bool(gt.data.get("noise", True)))
