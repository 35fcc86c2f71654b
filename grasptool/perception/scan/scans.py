"""A rendered scan: the world-frame cloud with per-point labels (0 table, k object k), the camera
that saw each point and its pixel, and the ground-truth record (sidecar) written beside it;
several cameras' scans merge into one."""

from __future__ import annotations

import os
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Sequence

import numpy as np
from scipy.spatial.transform import Rotation

from grasptool.cloud import Cloud
from grasptool.io.meshes import SIDECAR_SCHEMA, mesh_info, rle_encode, sidecar_path
from grasptool.perception.scan.camera import CameraModel, CameraPose
from grasptool.perception.scan.tabletop import SceneObject, Table


@dataclass(frozen=True)
class CameraView:
    name: str
    model: CameraModel
    pose: CameraPose
    n_points: int


@dataclass(frozen=True)
class Scan:
    """A rendered cloud (world frame) with per-point labels (0 table, k object k) and the index
    of the camera that saw each point (into `cameras`)."""

    cloud: Cloud
    labels: np.ndarray
    camera_index: np.ndarray
    cameras: tuple[CameraView, ...]
    objects: tuple[SceneObject, ...]
    table: Table | None
    seed: int
    noise: bool
    pixel_index: np.ndarray  # flat pixel (row-major) of each point in its camera's image

    def __len__(self) -> int:
        return len(self.cloud)

    def select(self, idx) -> "Scan":
        idx = np.asarray(idx)
        ci = self.camera_index[idx]
        cams = tuple(replace(c, n_points=int((ci == k).sum())) for k, c in enumerate(self.cameras))
        return replace(self, cloud=self.cloud.select(idx), labels=self.labels[idx], camera_index=ci,
                       cameras=cams, pixel_index=self.pixel_index[idx])

    def subsample(self, voxel: float) -> "Scan":
        """One measured point per voxel (the first in file order), order kept: unlike centroid
        averaging this keeps points on the surface, their noise, and exact labels."""
        if voxel <= 0 or len(self) == 0:
            return self
        keys = np.floor(self.cloud.points / voxel).astype(np.int64)
        # Points of different labels never share a voxel's vote: label is part of the key.
        keys = np.column_stack([keys, self.labels.astype(np.int64)])
        _, first = np.unique(keys, axis=0, return_index=True)
        return self.select(np.sort(first))

    def sidecar(self, cloud_path, extra: dict | None = None) -> dict:
        """The ground-truth record for this scan written as `cloud_path` (see io/meshes.py)."""
        cloud_path = Path(cloud_path)
        side_dir = sidecar_path(cloud_path).parent.resolve()
        objects = []
        for k, obj in enumerate(self.objects, start=1):
            if obj.mesh_path is None:
                raise ValueError(f"object {obj.name!r} has no mesh file to refer to")
            rel = os.path.relpath(Path(obj.mesh_path).resolve(), side_dir)
            objects.append({
                "id": k,
                "name": obj.name,
                "mesh": Path(rel).as_posix(),
                "mesh_scale": obj.mesh_scale,
                "pose": _pose_dict(obj.pose),
                "n_points": int((self.labels == k).sum()),
                "watertight": mesh_info(obj.mesh)["watertight"],
            })
        table = None
        if self.table is not None:
            table = {"id": 0, **self.table.as_dict(), "n_points": int((self.labels == 0).sum())}
        legend = {"0": "table"} | {str(k): o.name for k, o in enumerate(self.objects, start=1)}
        labels = rle_encode(self.labels) | {"legend": legend}
        data = {
            "schema": SIDECAR_SCHEMA,
            "cloud": cloud_path.name,
            "frame": self.cloud.frame,
            "seed": self.seed,
            "noise": self.noise,
            "n_points": len(self),
            "objects": objects,
            "table": table,
            "cameras": [
                {"name": c.name, "model": c.model.name, "intrinsics": c.model.intrinsics_dict(),
                 "sensor": c.model.model_dump(mode="json", include={"noise", "dropout", "quantization"}),
                 "position": _r(c.pose.position), "quaternion": _r(c.pose.quaternion),
                 "matrix": [_r(row) for row in c.pose.matrix], "n_points": c.n_points}
                for c in self.cameras
            ],
            "labels": labels,
            "camera_index": rle_encode(self.camera_index),
        }
        if extra:
            data.update(extra)
        return data


@dataclass(frozen=True)
class TwoCameraScan:
    head: Scan
    hand: Scan
    merged: Scan


def _r(a, nd: int = 9) -> list[float]:
    """Rounded floats for JSON (stable text, no -0.0)."""
    return [float(v) + 0.0 for v in np.round(np.asarray(a, dtype=np.float64).ravel(), nd)]


def _pose_dict(T: np.ndarray) -> dict:
    T = np.asarray(T, dtype=np.float64)
    R = T[:3, :3]
    scale = np.cbrt(abs(np.linalg.det(R))) or 1.0
    return {"matrix": [_r(row) for row in T], "position": _r(T[:3, 3]),
            "quaternion": _r(Rotation.from_matrix(R / scale).as_quat())}


def merge_scans(scans: Sequence[Scan]) -> Scan:
    """One cloud from several cameras' scans of the same scene (already in the same world frame).
    The merged cloud's viewpoint is the first camera's; all cameras stay listed in `cameras`."""
    first = scans[0]
    offset = np.cumsum([0] + [len(s.cameras) for s in scans[:-1]])
    cloud = replace(first.cloud, points=np.concatenate([s.cloud.points for s in scans]),
                    source="scan:" + "+".join(c.name for s in scans for c in s.cameras))
    return replace(first, cloud=cloud,
                   labels=np.concatenate([s.labels for s in scans]),
                   camera_index=np.concatenate([s.camera_index + o for s, o in zip(scans, offset)]).astype(np.uint8),
                   cameras=tuple(c for s in scans for c in s.cameras),
                   pixel_index=np.concatenate([s.pixel_index for s in scans]))
