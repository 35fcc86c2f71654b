"""The grasp algorithms: one registry and one way to call them.

Every algorithm module exposes ``plan(cloud, gripper, cfg=None, *, scene=None) -> GraspResult``
and ``load_config(path=None, overrides=None)``; `ALGORITHMS` names them. `plan` here is the call
every command, `evaluate` and `grasp --algorithm` make: it runs the algorithm in the scene's
working frame (z up, on the table; see grasptool.scene) and maps the grasps back, so no
algorithm meets a camera frame and the same scene gives the same grasps in any frame.

To add an algorithm: write its module with `plan` and `load_config`, its config YAML under
configs/algorithms/, its tests, and add one line here.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, replace

import lazy_loader as lazy
import numpy as np

# The algorithm modules load on first use (names in __init__.pyi), so the registry costs none of
# their imports: `grasping.cshape.plan`. The grasp types live below io, in grasptool/grasp_types.py.
__getattr__, _lazy_dir, _lazy_all = lazy.attach_stub(__name__, __file__)


@dataclass(frozen=True)
class AlgorithmSpec:
    module: str
    chapter: str
    summary: str


ALGORITHMS: dict[str, AlgorithmSpec] = {
    "pca": AlgorithmSpec("grasptool.grasping.pca", "3", "PCA-frame grasps of a single view or two-camera cloud"),
    "boundary": AlgorithmSpec("grasptool.grasping.boundary", "4", "grasps across the main plane's boundary"),
    "concavity": AlgorithmSpec("grasptool.grasping.concavity", "5", "grasps at the salient concave regions"),
    "cshape": AlgorithmSpec("grasptool.grasping.cshape", "6", "C-shape configuration-space grasps"),
    "random": AlgorithmSpec("grasptool.grasping.baseline", "-", "random antipodal baseline"),
    "auto": AlgorithmSpec("grasptool.grasping.auto", "3-6", "the algorithm chosen per object from its cloud"),
}


def module(name: str):
    """The module of algorithm `name` (a clear error for an unknown one)."""
    from grasptool.errors import InputError

    spec = ALGORITHMS.get(name)
    if spec is None:
        raise InputError(f"unknown algorithm {name!r} (known: {', '.join(ALGORITHMS)})")
    return importlib.import_module(spec.module)


def load_config(name: str, path=None, overrides: dict | None = None):
    return module(name).load_config(path, overrides or {})


@dataclass
class Planned:
    """An algorithm's answer in the input's frame (`result`) and as it was computed, in the
    working frame (`working`, with `working_cloud`); `pose` is the working frame in the input
    frame (None when the algorithm ran in the input frame: no table known)."""

    result: object
    working: object
    working_cloud: object
    pose: np.ndarray | None


def to_working_frame(cloud, scene):
    """(cloud, scene, pose) in the scene's working frame; pose None when there is none."""
    from grasptool.scene import transform_cloud

    pose = None if scene is None else scene.working_frame()
    if pose is None:
        return cloud, scene, None
    inv = np.linalg.inv(pose)
    name = f"{cloud.frame}/working"
    work = transform_cloud(cloud, inv, frame=name)
    # Snapped to a nanometre: the same scene met in two frames differs here only in the last bits,
    # and some stages (Poisson meshing, TetGen, ties in rankings) turn last-bit differences into
    # other grasps. A nanometre is far below any sensor's resolution.
    work = replace(work, points=np.round(work.points, 9),
                   normals=None if work.normals is None else np.round(work.normals, 12))
    return work, scene.transformed(inv, name), pose


def map_grasps(result, pose: np.ndarray):
    """A copy of `result` with every grasp moved by the 4x4 `pose`."""
    from grasptool.grasp_types import Grasp

    r, t = pose[:3, :3], pose[:3, 3]
    moved = []
    for g in result.grasps:
        m = Grasp.from_axes(r @ g.position + t, r @ g.closing, r @ g.approach, g.width, g.score, dict(g.metrics))
        moved.append(m)
    return replace(result, grasps=moved)


def plan(name: str, cloud, gripper, scene=None, cfg=None, **kwargs) -> Planned:
    """Run algorithm `name` on `cloud` with its scene context.

    Parameters
    ----------
    name : str
        A key of `ALGORITHMS`.
    cloud : Cloud
        The object cloud (m), in any frame.
    gripper : Gripper
    scene : SceneContext, optional
        Table, up and sensor; without a table the algorithm runs in the cloud's own frame.
    cfg : the algorithm's config (default: its YAML defaults).
    **kwargs : passed to the algorithm (e.g. pca's `viewpoints`, concavity's `mesh`).

    Returns
    -------
    Planned
        `result.grasps` are in the cloud's frame, best first.
    """
    mod = module(name)
    cfg = cfg if cfg is not None else mod.load_config(None, {})
    work_cloud, work_scene, pose = to_working_frame(cloud, scene)
    if pose is not None:
        kwargs = {k: _move_arg(k, v, np.linalg.inv(pose)) for k, v in kwargs.items()}
    working = mod.plan(work_cloud, gripper, cfg, scene=work_scene, **kwargs)
    result = working if pose is None else map_grasps(working, pose)
    if pose is not None:
        result = replace(result, extra={**result.extra, "working_frame": _pose_json(pose)})
    return Planned(result, working, work_cloud, pose)


def _move_arg(key, value, transform):
    """Point-valued keyword arguments (viewpoints, obstacles) follow the cloud into the working frame."""
    if key in ("viewpoints", "obstacles") and value is not None:
        v = np.asarray(value, float)
        return v @ transform[:3, :3].T + transform[:3, 3]
    if key == "rescan" and value is not None:  # a renderer of new views, in the input's frame
        from grasptool.scene import transform_cloud

        back = np.linalg.inv(transform)

        def rescan_in_working(viewpoint, _render=value):
            seen = _render(back[:3, :3] @ np.asarray(viewpoint, float) + back[:3, 3])
            return transform_cloud(seen, transform, frame=f"{seen.frame}/working")
        return rescan_in_working
    if key == "mesh" and value is not None:
        verts, faces = value
        return np.asarray(verts, float) @ transform[:3, :3].T + transform[:3, 3], faces
    return value


def _pose_json(pose: np.ndarray) -> dict:
    from grasptool.scene import matrix_to_quat

    return {"position": [round(float(v), 9) for v in pose[:3, 3]],
            "quaternion": [round(float(v), 9) for v in matrix_to_quat(pose[:3, :3])]}
