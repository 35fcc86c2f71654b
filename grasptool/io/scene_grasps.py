"""The JSON of `grasptool grasp` (schema "grasptool.scene-grasps/1"): one file per raw scene.

`input` and `scene` as in the grasp JSON; `objects` lists every object cluster `segment` found
(id, points, centroid, extents along the table's axes, status, reason, the algorithm that
planned it and its ranked grasps, in the input's frame, each grasp as in grasptool.grasps/1);
`status` is "ok" when some object got a grasp, "no_grasp" when none did, "no_object" when
segmentation found none. Validated against grasptool/schemas/scene_grasps.schema.json.
"""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

from grasptool import __version__
from grasptool.io.atomic import write_text
from grasptool.io.grasps import SCHEMA_PATH as GRASPS_SCHEMA_PATH
from grasptool.io.grasps import _plain, dumps, sha256_of

SCHEMA_ID = "grasptool.scene-grasps/1"
SCHEMA_PATH = Path(__file__).resolve().parent.parent / "schemas" / "scene_grasps.schema.json"


@lru_cache(maxsize=1)
def schema() -> dict:
    """The schema, with the grasp item and scene definitions taken from the grasp JSON's schema
    (one definition of each)."""
    doc = json.loads(SCHEMA_PATH.read_text("utf-8"))
    grasps = json.loads(GRASPS_SCHEMA_PATH.read_text("utf-8"))
    doc["$defs"] = {**grasps["$defs"], "scene": grasps["properties"]["scene"], **doc.get("$defs", {})}
    return doc


@lru_cache(maxsize=1)
def _check():
    # a fast yes/no first, jsonschema's messages only for a failing document (io/grasps.py)
    import jsonschema_rs

    return jsonschema_rs.validator_for(schema())


def validation_errors(data) -> list[str]:
    try:
        if _check().is_valid(data):
            return []
    except (ValueError, TypeError, OverflowError, RecursionError):
        pass  # a value it cannot take (an integer past 64 bits): jsonschema decides
    import jsonschema

    errs = jsonschema.Draft202012Validator(schema()).iter_errors(data)
    return [f"{'/'.join(map(str, e.absolute_path)) or '(top level)'}: {e.message}"
            for e in sorted(errs, key=lambda e: list(map(str, e.absolute_path)))]


def object_record(index: int, cloud, scene, planned=None, reason: str | None = None) -> dict:
    """One object: its size (extents along the table's axes when known, else the cloud's) and
    what the algorithm made of it."""
    pts = cloud.points
    if scene is not None and scene.table is not None:
        pose = scene.working_frame()
        local = (pts - pose[:3, 3]) @ pose[:3, :3]
        extents = local.max(axis=0) - local.min(axis=0)
    else:
        extents = pts.max(axis=0) - pts.min(axis=0)
    rec = {"id": index, "n_points": len(cloud), "centroid": pts.mean(axis=0), "extents": extents,
           "status": "no_grasp", "reason": reason, "algorithm": None, "grasps": [], "timing_s": {}, "extra": {}}
    if planned is not None:
        res = planned.result
        rec.update(status=res.status, reason=res.reason, algorithm=res.algorithm,
                   grasps=[{"rank": k, **g.to_json()} for k, g in enumerate(res.grasps, start=1)],
                   timing_s={k: round(float(v), 6) for k, v in sorted(res.timing_s.items())},
                   extra=res.extra or {})
    return _plain(rec)


def scene_document(*, algorithm: str, input_path, cloud, scene, gripper, config, objects: list[dict],
                   segmentation: dict, timing_s: dict) -> dict:
    if not objects:
        status = "no_object"
    else:
        status = "ok" if any(o["status"] == "ok" for o in objects) else "no_grasp"
    return {
        "schema": SCHEMA_ID,
        "algorithm": algorithm,
        "input": {"path": str(input_path), "sha256": sha256_of(input_path), "n_points": len(cloud),
                  "frame": cloud.frame, "dropped": _plain(dict(cloud.dropped or {}))},
        "scene": scene.to_json(),
        "gripper": _plain(gripper),
        "config": _plain(config),
        "segmentation": _plain(segmentation),
        "objects": objects,
        "status": status,
        "timing_s": {k: round(float(v), 6) for k, v in sorted(timing_s.items())},
        "version": __version__,
    }


def write_scene_grasps(path, doc: dict) -> None:
    problems = validation_errors(doc)
    if problems:  # our own bug: exit 1 with the reason
        raise RuntimeError(f"scene grasp JSON for {path} does not match its schema: {problems[0]}")
    write_text(path, dumps(doc))


__all__ = ["SCHEMA_ID", "object_record", "scene_document", "write_scene_grasps", "validation_errors"]
