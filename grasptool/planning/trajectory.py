"""Trajectory JSON (one file per plan, schema "grasptool.trajectory/1", file
grasptool/schemas/trajectory.schema.json): build, validate, write and read it. Its MCAP
drawing is grasptool.planning.trajectory_log.

Every file is validated on writing and on reading: the JSON Schema, then what a schema cannot
say (every joint row as long as joint_names, one time and one tool pose per waypoint, times
non-decreasing from 0)."""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

import jsonschema
import numpy as np

from grasptool import __version__
from grasptool.errors import InputError
from grasptool.io.atomic import write_json
from grasptool.planning.planners import PlanResult, path_length, time_parametrize
from grasptool.planning.scene import Scene
from grasptool.robots.robot import Robot, matrix_to_pose

SCHEMA_ID = "grasptool.trajectory/1"
SCHEMA_PATH = Path(__file__).resolve().parent.parent / "schemas" / "trajectory.schema.json"
# Wall-clock fields (at any depth of "stats"): the only ones that differ between two runs of a
# non-optimising planner with the same inputs and seed.
TIMING_KEYS = frozenset({"solve_time", "simplify_time", "ik_time", "total_time", "seconds", "cpu_seconds"})


@lru_cache(maxsize=1)
def schema() -> dict:
    return json.loads(SCHEMA_PATH.read_text("utf-8"))


def _shape_errors(doc: dict) -> list[str]:
    """The checks JSON Schema cannot express: lengths that must agree with each other."""
    dof = len(doc["joint_names"])
    out = []
    rows = [("start", doc["start"])] if doc["start"] is not None else []
    rows += [(f"goals/{i}", q) for i, q in enumerate(doc["goals"] or [])]
    rows += [(f"waypoints/{i}", q) for i, q in enumerate(doc["waypoints"])]
    for where, q in rows:
        if len(q) != dof:
            out.append(f"{where}: {len(q)} joint values but {dof} joint_names")
    n = len(doc["waypoints"])
    for key in ("times", "tool_poses"):
        if len(doc[key]) != n:
            out.append(f"{key}: {len(doc[key])} entries for {n} waypoints")
    times = doc["times"]
    if times and times[0] != 0:
        out.append(f"times/0: the motion starts at 0 s, not {times[0]}")
    back = [i for i in range(1, len(times)) if times[i] < times[i - 1]]
    if back:
        out.append(f"times/{back[0]}: goes back in time ({times[back[0] - 1]} -> {times[back[0]]})")
    return out


def validation_errors(doc) -> list[str]:
    """Readable violations ('where: what'), empty when the document is a valid trajectory."""
    errors = sorted(jsonschema.Draft202012Validator(schema()).iter_errors(doc),
                    key=lambda e: list(map(str, e.absolute_path)))
    out = [f"{'/'.join(str(p) for p in e.absolute_path) or '(top level)'}: {e.message}" for e in errors]
    return out or _shape_errors(doc)  # lengths only mean something once the types are right


def _clean(v):
    if isinstance(v, dict):
        return {str(k): _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    if isinstance(v, np.ndarray):
        return _clean(v.tolist())
    if isinstance(v, (np.floating, float)):
        f = float(v)
        return f if np.isfinite(f) else None
    if isinstance(v, np.integer):
        return int(v)
    return v


def trajectory_document(robot: Robot, scene: Scene, result: PlanResult, base: np.ndarray, *,
                        velocity_scale: float = 0.5, extra: dict | None = None) -> dict:
    path = result.path
    times = time_parametrize(path, robot.model.velocity, velocity_scale) if len(path) else np.zeros(0)
    tool = [matrix_to_pose(robot.tool_pose(q, base)) for q in path]
    return _clean({
        "schema": SCHEMA_ID,
        "status": "ok" if result.solved else "no_plan",
        "reason": None if result.solved else (result.reason or result.status),
        "robot": robot.name,
        "scene": scene.name,
        "planner": result.planner,
        "joint_names": robot.joint_names,
        "base": matrix_to_pose(base),
        "tool_link": robot.cfg.tool_link,
        "start": result.start,
        "goals": result.goals,
        "waypoints": path,
        "times": times,
        "tool_poses": tool,
        "velocity_scale": velocity_scale,
        "stats": {**result.stats, "path_length": path_length(path)},
        **(extra or {}),
        "version": __version__,
    })


def write_trajectory(path: str | Path, doc: dict) -> None:
    """Validate and write atomically (an invalid document is our bug: exit 1, earlier file kept)."""
    problems = validation_errors(doc)
    if problems:
        raise RuntimeError(f"trajectory JSON for {path} does not match {SCHEMA_ID}: {problems[0]}")
    write_json(path, doc)


def check_trajectory(doc, source="trajectory") -> dict:
    """`doc` when it is a valid trajectory, else an InputError naming the first problem."""
    problems = validation_errors(doc)
    if problems:
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        raise InputError(f"{source}: does not match {SCHEMA_ID}: {problems[0]}{more}")
    return doc


def read_trajectory(path: str | Path) -> dict:
    """Read and validate a trajectory JSON (InputError with the reason when it is not one)."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: {'is a directory, expected' if path.is_dir() else 'not found, expected'} "
                         "a trajectory JSON file")
    try:
        doc = json.loads(path.read_text("utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read ({getattr(exc, 'strerror', None) or exc})") from None
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: invalid JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}") from None
    if not isinstance(doc, dict) or doc.get("schema") != SCHEMA_ID:
        found = doc.get("schema") if isinstance(doc, dict) else type(doc).__name__
        raise InputError(f"{path}: not a grasptool trajectory file (schema {found!r}, expected {SCHEMA_ID!r})")
    return check_trajectory(doc, str(path))
