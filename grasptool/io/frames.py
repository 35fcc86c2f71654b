"""Camera poses, extrinsics files and units: how a cloud as a sensor wrote it reaches metres in
the frame the grasps are wanted in.

Thesis chapter 3, step 2, transforms the cloud from the camera frame to the world frame with the
robot's kinematics; section 3.5.1 registers two cameras with T_head and T_hand. Here that is
`--camera-pose x,y,z,qx,qy,qz,qw` or `--extrinsics FILE`: the pose of the cloud's frame in the
world. Real drivers write clouds in the camera's *optical* frame (z forward, y down); a pose
given for the camera's *body* frame (ROS camera_link: x forward, z up) is composed with the
fixed body-to-optical rotation when `convention="body"`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from grasptool.cloud import Cloud
from grasptool.errors import InputError
from grasptool.scene import matrix_to_quat, quat_to_matrix, rigid, transform_cloud

# points in the optical frame -> the body frame (REP 103: optical z = body x, optical x = -body y)
BODY_FROM_OPTICAL = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
WORLD_UP = np.array([0.0, 0.0, 1.0])


def pose_matrix(values, name: str = "--camera-pose") -> np.ndarray:
    """x,y,z,qx,qy,qz,qw (7 numbers) -> 4x4 pose; a clear error for anything else."""
    v = np.asarray(values, float).reshape(-1)
    if v.shape != (7,) or not np.isfinite(v).all():
        raise InputError(f"{name} needs 7 finite numbers x,y,z,qx,qy,qz,qw")
    q = v[3:]
    if abs(np.linalg.norm(q) - 1.0) > 1e-3:
        raise InputError(f"{name}: the quaternion (qx, qy, qz, qw) must have unit length, has {np.linalg.norm(q):.4f}")
    return rigid(quat_to_matrix(q), v[:3])


def _check_rigid(t: np.ndarray, source: str) -> np.ndarray:
    if t.shape != (4, 4) or not np.isfinite(t).all():
        raise InputError(f"{source}: the extrinsics must be a 4x4 matrix of finite numbers")
    r = t[:3, :3]
    if np.abs(r @ r.T - np.eye(3)).max() > 1e-4 or np.linalg.det(r) < 0:
        raise InputError(f"{source}: the extrinsics' rotation part is not a rotation (orthonormal, det +1)")
    if np.abs(t[3] - [0, 0, 0, 1]).max() > 1e-9:
        raise InputError(f"{source}: the extrinsics' last row must be 0 0 0 1")
    return t


def read_extrinsics(path) -> np.ndarray:
    """A camera->world transform from a file: a 4x4 matrix as text (16 numbers, rows) or .npy,
    or YAML with `matrix: [[...], ...]` or `translation: [x, y, z]` + `rotation: [qx, qy, qz, qw]`
    (also accepted: `position` / `orientation`, the keys of a ROS Pose)."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: extrinsics file not found")
    if path.suffix.lower() == ".npy":
        try:
            return _check_rigid(np.load(path, allow_pickle=False).astype(float), str(path))
        except ValueError as exc:
            raise InputError(f"{path}: cannot read the matrix ({exc})") from None
    text = path.read_text("utf-8", errors="replace")
    if path.suffix.lower() in (".yaml", ".yml", ".json"):
        import yaml

        try:
            doc = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise InputError(f"{path}: invalid YAML ({str(exc).splitlines()[0]})") from None
        if isinstance(doc, dict) and "matrix" in doc:
            return _check_rigid(np.asarray(doc["matrix"], float), str(path))
        if isinstance(doc, dict):
            t = doc.get("translation", doc.get("position"))
            q = doc.get("rotation", doc.get("orientation"))
            if isinstance(t, dict):
                t = [t.get(k, 0.0) for k in "xyz"]
            if isinstance(q, dict):
                q = [q.get(k, 0.0) for k in "xyzw"]
            if t is not None and q is not None:
                return pose_matrix(list(t) + list(q), str(path))
        raise InputError(f"{path}: expected `matrix` (4x4) or `translation` + `rotation` (x, y, z, w)")
    try:
        vals = [float(v) for v in text.replace(",", " ").split()]
    except ValueError:
        raise InputError(f"{path}: expected 16 numbers (a 4x4 matrix, row by row)") from None
    if len(vals) != 16:
        raise InputError(f"{path}: expected 16 numbers (a 4x4 matrix, row by row), found {len(vals)}")
    return _check_rigid(np.array(vals).reshape(4, 4), str(path))


def camera_to_world(cloud: Cloud, pose: np.ndarray, convention: str = "optical", source: str = "extrinsics",
                    frame: str = "world") -> Cloud:
    """Map a camera-frame cloud into the world with the camera's pose there.

    The sensor is at the camera frame's origin looking along its optical z axis, whatever the
    file said; up is the world's +z (REP 103)."""
    if convention == "body":
        pose = pose @ rigid(BODY_FROM_OPTICAL, np.zeros(3))
    elif convention != "optical":
        raise InputError(f"camera convention must be 'optical' or 'body', got {convention!r}")
    from dataclasses import replace

    cam = replace(cloud, viewpoint=np.zeros(3), viewpoint_rotation=np.array([0.0, 0.0, 0.0, 1.0]))
    out = transform_cloud(cam, pose, frame=frame)
    return replace(out, viewpoint_source=source, frame_up=WORLD_UP.copy(), frame_up_source=source)


def scale_cloud(cloud: Cloud, factor: float) -> Cloud:
    """Points and viewpoint times `factor` (e.g. 0.001 for a cloud in millimetres)."""
    from dataclasses import replace

    if not np.isfinite(factor) or factor <= 0:
        raise InputError(f"--scale must be a positive number, got {factor}")
    return replace(cloud, points=cloud.points * factor, viewpoint=cloud.viewpoint * factor, scale=factor)


def check_units(cloud: Cloud) -> None:
    """Exit 2 with a hint when a sensor cloud's size and spacing say millimetres: at least 1000
    points over an extent of 30 or more in the file's numbers, with neighbours more than 0.5
    apart: far too sparse for a depth sensor in metres, ordinary for one in millimetres."""
    if len(cloud) < 1000:  # a sensor's cloud has thousands of points; a handful says nothing
        return
    pts = cloud.points
    with np.errstate(all="ignore"):  # coordinates near the float limits: no extent to judge by
        extent = float(np.linalg.norm(np.percentile(pts, 99, axis=0) - np.percentile(pts, 1, axis=0)))
    if not np.isfinite(extent) or extent < 30.0:
        return
    from grasptool.geometry.neighbours import KDTree

    sample = pts[np.random.default_rng(0).choice(len(pts), min(len(pts), 2000), replace=False)]
    d, _ = KDTree(sample).query(sample, k=2)
    spacing = float(np.median(d[:, 1]) * np.sqrt(len(sample) / len(pts)))
    if spacing > 0.5:
        raise InputError(f"{cloud.source or 'cloud'}: looks like millimetres: pass --scale 0.001 (extent "
                         f"{extent:.0f} and point spacing {spacing:.2f} in the file's units; --scale 1 if it "
                         f"is in metres)")


__all__ = ["pose_matrix", "read_extrinsics", "camera_to_world", "scale_cloud", "check_units",
           "matrix_to_quat", "BODY_FROM_OPTICAL"]
