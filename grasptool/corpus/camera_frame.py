"""The bundled single-view scenes as their camera wrote them: in the camera's optical frame.

`clouds/*_table.pcd` are rendered in a world frame with the table at z = 0. A depth camera or a
ROS driver writes the same scene in its optical frame (z forward, y down), with no idea where
up is. This writes each of them so (`<name>_cam.pcd`, VIEWPOINT the identity: the sensor is the
frame's origin, as PCD defines it) beside the camera's pose in the world as an extrinsics file
(`<name>_cam.extrinsics.yaml`, for `--extrinsics`), byte for byte the same every run.

    python -m grasptool.corpus.camera_frame --corpus clouds --out clouds/camera
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

import numpy as np

from grasptool.cloud import Cloud
from grasptool.io.clouds import read_cloud, write_cloud
from grasptool.scene import matrix_to_quat, quat_to_matrix, rigid, transform_cloud


def camera_pose(world: Cloud) -> np.ndarray:
    """The camera's optical frame in the world, from the world cloud's PCD VIEWPOINT."""
    return rigid(quat_to_matrix(world.viewpoint_rotation), world.viewpoint)


def to_camera_frame(world: Cloud, frame: str = "camera_optical") -> Cloud:
    """The cloud in its camera's optical frame, the sensor at the origin."""
    cam = transform_cloud(world, np.linalg.inv(camera_pose(world)), frame=frame)
    return replace(cam, viewpoint=np.zeros(3), viewpoint_rotation=np.array([0.0, 0.0, 0.0, 1.0]),
                   viewpoint_source="default")


def extrinsics_yaml(pose: np.ndarray, source: str) -> str:
    t = [round(float(v), 12) for v in pose[:3, 3]]
    q = [round(float(v), 12) for v in matrix_to_quat(pose[:3, :3])]
    return (f"# camera_optical -> world for {source} (grasptool --extrinsics)\n"
            f"translation: [{', '.join(map(repr, t))}]\nrotation: [{', '.join(map(repr, q))}]  # x, y, z, w\n")


def write_camera_frame_corpus(corpus: Path, out: Path) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for src in sorted(corpus.glob("*_table.pcd")):
        world = read_cloud(src)
        target = out / f"{src.stem}_cam.pcd"
        write_cloud(target, to_camera_frame(world))
        target.with_name(f"{src.stem}_cam.extrinsics.yaml").write_text(
            extrinsics_yaml(camera_pose(world), src.name))
        written.append(target)
    return written


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--corpus", type=Path, default=Path("clouds"))
    ap.add_argument("--out", type=Path, default=Path("clouds/camera"))
    args = ap.parse_args(argv)
    for p in write_camera_frame_corpus(args.corpus, args.out):
        print(p)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
