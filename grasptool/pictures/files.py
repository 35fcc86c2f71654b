"""A picture of a grasp, scene-grasp or trajectory JSON file: the drawing behind `grasptool show`
and `make reproduce-pictures` (grasptool.reports.pictures), so both call the same function.

Grasps are drawn on their cloud with the gripper's real outline and, given the algorithm's MCAP
log, its intermediate features; a trajectory becomes a strip of robot poses among the scene's
obstacles (grasptool.pictures.draw, grasptool.pictures.draw_motion).
"""

from __future__ import annotations

import json
from pathlib import Path

from grasptool import io, pictures, planning, robots
from grasptool.config import validate
from grasptool.errors import InputError
from grasptool.grasp_types import Grasp, Gripper

SCHEMAS = ("grasptool.grasps/", "grasptool.scene-grasps/", "grasptool.trajectory/")


def load_doc(path: Path) -> dict:
    """A grasp JSON, a scene grasp JSON of `grasp` or a trajectory JSON (told apart by their
    `schema`); a scene's objects come back as one list of grasps."""
    try:
        doc = json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise InputError(f"{path}: file not found") from None
    except IsADirectoryError:
        raise InputError(f"{path}: is a directory, expected a grasp or trajectory JSON file") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not a grasp JSON file ({exc})") from None
    schema = str(doc.get("schema", "")) if isinstance(doc, dict) else ""
    if not schema.startswith(SCHEMAS):
        raise InputError(f"{path}: not a grasp or trajectory JSON file (no 'schema': 'grasptool.grasps/...', "
                         "'grasptool.scene-grasps/...' or 'grasptool.trajectory/...')")
    if schema.startswith("grasptool.scene-grasps/"):
        doc = scene_as_grasps(doc)
    if schema.startswith("grasptool.trajectory/"):
        planning.trajectory.check_trajectory(doc, str(path))  # a clear message instead of a failure while drawing
    return doc


def scene_as_grasps(doc: dict) -> dict:
    """A scene's objects drawn together: every object's grasps, best object grasps first."""
    per_object = [o["grasps"] for o in doc.get("objects", [])]
    ranked = [g for k in range(max((len(g) for g in per_object), default=0)) for g in per_object if k < len(g)
              for g in [g[k]]]
    statuses = {o["status"] for o in doc.get("objects", [])}
    reason = None if ranked else ("no object found" if not per_object else f"no object got a grasp ({statuses})")
    return {**doc, "grasps": ranked, "reason": reason, "extra": {}}


def is_trajectory(doc: dict) -> bool:
    return str(doc.get("schema", "")).startswith("grasptool.trajectory/")


def log_topic_lines(doc: dict, log_path) -> list[str]:
    """The topics of an algorithm's MCAP log, one line each, '*' before the ones drawn by default."""
    if not log_path:
        raise InputError("--feature-topics list needs --log RUN.mcap")
    available = pictures.mcap_features.log_topics(log_path)
    defaults = {t.partition("#")[0] for t in pictures.mcap_features.default_topics(str(doc.get("algorithm", "")),
                                                                                   available)}
    lines = [f"{'*' if topic in defaults else ' '} {topic}  ({schema})" for topic, schema in sorted(available.items())]
    return lines + ["* = drawn by default"]


def _cloud_of(doc: dict, json_path, cloud_path):
    """The cloud the grasps were planned on: --cloud, else the JSON's input path (also looked for
    beside the JSON); None when there is none."""
    src = cloud_path or (doc.get("input") or {}).get("path")
    if src and not cloud_path and not Path(src).exists() and (Path(json_path).parent / src).exists():
        src = str(Path(json_path).parent / src)  # a relative input path written from another folder
    cloud = io.clouds.read_cloud(Path(src)) if src else None
    frame = (doc.get("input") or {}).get("frame")
    if cloud is not None and not cloud_path and frame and cloud.frame != frame:
        raise InputError(f"{json_path}: the grasps are in frame '{frame}', the cloud {src} in '{cloud.frame}' (it "
                         f"was mapped by --camera-pose, --extrinsics or TF): give the cloud in '{frame}' with --cloud")
    return src, cloud


def _feature_layers(doc: dict, log_path, topics: list[str]):
    """(layers from the log, features from the JSON): the log supersedes the JSON's features, and
    its default topics adapt to what the run logged."""
    if not log_path:
        return None, (doc.get("extra") or {}).get("features")
    mf = pictures.mcap_features
    chosen = topics or mf.default_topics(str(doc.get("algorithm", "")), mf.log_topics(log_path))
    frame = (doc.get("input") or {}).get("frame") or "world"
    return mf.read_layers(log_path, chosen, frame=frame, strict=bool(topics)), None


def draw_grasp_doc(doc: dict, json_path, output, *, cloud_path=None, top_k: int = 3, view: str = "iso",
                   size_px: int = 900, log_path=None, topics: list[str] | None = None) -> None:
    """The `top_k` best grasps of a grasp document drawn on their cloud into the PNG `output`
    (written atomically), with the algorithm's features from `log_path` (an MCAP log) when given."""
    gripper = validate(Gripper, doc.get("gripper"), f"{json_path}: gripper")
    grasps = [Grasp.from_json(g) for g in doc.get("grasps", [])[:top_k]]
    src, cloud = _cloud_of(doc, json_path, cloud_path)
    if cloud is None and not grasps:
        raise InputError(f"{json_path}: no grasps and no cloud to draw")
    layers, features = _feature_layers(doc, log_path, list(topics or []))
    title = f"{doc.get('algorithm', '?')} · {Path(src).name if src else ''} · {doc.get('status')}"
    if not grasps:
        title += f" ({doc.get('reason')})"
    with io.atomic.atomic_path(output) as tmp:
        pictures.draw.draw_grasps(tmp, grasps, gripper, None if cloud is None else cloud.points,
                                 None if cloud is None else cloud.colors, features, view=view, title=title,
                                 size_px=size_px, layers=layers)


def draw_trajectory_doc(doc: dict, json_path, output, *, scene_name=None, n_poses: int = 5, view: str = "iso",
                        size_px: int = 900) -> None:
    """A strip of `n_poses` robot poses along a trajectory document, among its scene's obstacles
    (`scene_name`: a scene YAML or bundled name; default the trajectory's own), into the PNG `output`."""
    scene_name = scene_name or doc.get("scene_file") or doc.get("scene")
    if not scene_name:
        raise InputError(f"{json_path}: no scene in the trajectory; give --scene")
    if not doc.get("robot"):
        raise InputError(f"{json_path}: trajectory names no robot")
    robot, scene = robots.robot.load_robot(doc["robot"]), planning.scene.load_scene(scene_name)
    wp = doc.get("waypoints") or []
    if wp and any(len(q) != robot.dof for q in wp):
        raise InputError(f"{json_path}: waypoints need {robot.dof} joint values for {robot.name}")
    with io.atomic.atomic_path(output) as tmp:
        pictures.draw_motion.draw_trajectory(tmp, doc, robot, scene, n_poses=n_poses, view=view,
                                            panel_px=max(200, 2 * size_px // max(n_poses, 1)))


def draw_file(json_path, output, *, cloud_path=None, top_k: int = 3, view: str = "iso", size_px: int = 900,
              log_path=None, topics: list[str] | None = None, scene_name=None, n_poses: int = 5) -> None:
    """A PNG of any of the three JSON kinds: grasps (with `cloud_path`, `top_k`, `log_path`,
    `topics`) or a trajectory (with `scene_name`, `n_poses`). InputError for a bad file."""
    doc = load_doc(Path(json_path))
    if not str(output).lower().endswith(".png"):
        raise InputError(f"{output}: output must be a .png file")
    if is_trajectory(doc):
        draw_trajectory_doc(doc, json_path, output, scene_name=scene_name, n_poses=n_poses, view=view,
                            size_px=size_px)
    else:
        draw_grasp_doc(doc, json_path, output, cloud_path=cloud_path, top_k=top_k, view=view, size_px=size_px,
                       log_path=log_path, topics=topics)
