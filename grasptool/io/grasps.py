"""The grasp JSON (schema "grasptool.grasps/1", file grasptool/schemas/grasps.schema.json).

One file per input: algorithm, input (path, sha256, n_points, frame, viewpoint, dropped), gripper and
config as used, ranked grasps (best first, "rank" from 1), timing_s (+ "total"), status,
reason, extra and version. Dict keys below the top level are sorted and floats are written in
Python's shortest round-trip form, so the same inputs give the same bytes apart from timing_s.
Every file is validated against the schema on writing and on reading.
"""

from __future__ import annotations

import hashlib
import json
import math
from functools import lru_cache
from pathlib import Path

import numpy as np

from grasptool import __version__
from grasptool.errors import InputError
from grasptool.grasp_types import Grasp
from grasptool.io.atomic import write_text

SCHEMA_ID = "grasptool.grasps/1"
SCHEMA_PATH = Path(__file__).resolve().parent.parent / "schemas" / "grasps.schema.json"


@lru_cache(maxsize=1)
def schema() -> dict:
    return json.loads(SCHEMA_PATH.read_text("utf-8"))


def _validator():
    import jsonschema

    return jsonschema.Draft202012Validator(schema())


@lru_cache(maxsize=1)
def _check():
    # jsonschema-rs says whether a document is valid and imports in a few ms; jsonschema (the
    # readable messages users see) takes ~50 ms to import, so it is loaded only for a document
    # that fails. tests/test_io_schema_check.py holds the two to the same verdicts.
    import jsonschema_rs

    return jsonschema_rs.validator_for(schema())


def validation_errors(data) -> list[str]:
    """Readable schema violations ('where: what'), empty when valid."""
    try:
        if _check().is_valid(data):
            return []
    except (ValueError, TypeError, OverflowError, RecursionError):
        pass  # a value it cannot take (an integer past 64 bits): jsonschema decides
    out = []
    for err in sorted(_validator().iter_errors(data), key=lambda e: list(map(str, e.absolute_path))):
        where = "/".join(str(p) for p in err.absolute_path) or "(top level)"
        out.append(f"{where}: {err.message}")
    return out


def sha256_of(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _plain(v):
    """JSON-ready value: numpy -> Python, non-finite floats -> null, dict keys sorted."""
    if isinstance(v, dict):
        return {str(k): _plain(v[k]) for k in sorted(v, key=str)}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, np.ndarray):
        return _plain(v.tolist())
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        f = float(v)
        return f if math.isfinite(f) else None
    if isinstance(v, Path):
        return str(v)
    if hasattr(v, "model_dump"):
        return _plain(v.model_dump(mode="json"))
    return v


def grasps_document(result, *, input_path, cloud, gripper, config, scene=None) -> dict:
    """The grasp JSON as a dict (see the module docstring)."""
    grasps = []
    for rank, g in enumerate(result.grasps, start=1):
        grasps.append(_plain({"rank": rank, **g.to_json()}))
    timing = {k: round(float(v), 6) for k, v in sorted((result.timing_s or {}).items())}
    if "total" not in timing:
        timing["total"] = round(sum(timing.values()), 6)
    return {
        "schema": SCHEMA_ID,
        "algorithm": result.algorithm,
        "input": {
            "path": None if input_path is None else str(input_path),
            "sha256": None if input_path is None else sha256_of(input_path),
            "n_points": 0 if cloud is None else len(cloud),
            "frame": "camera" if cloud is None else cloud.frame,
            "viewpoint": [0.0, 0.0, 0.0] if cloud is None else _plain(cloud.viewpoint),
            # points the reader dropped (NaN/inf rows): n_points counts only the ones kept
            "dropped": {} if cloud is None else _plain(dict(getattr(cloud, "dropped", None) or {})),
        },
        "gripper": _plain(gripper),
        "config": None if config is None else _plain(config),
        "grasps": grasps,
        "timing_s": timing,
        "status": result.status,
        "reason": result.reason,
        "extra": _plain(result.extra or {}),
        "scene": None if scene is None else scene.to_json(),
        "version": __version__,
    }


def dumps(doc: dict) -> str:
    return json.dumps(doc, indent=2, allow_nan=False, ensure_ascii=False) + "\n"


def write_grasps(path, result, *, input_path, cloud, gripper, config, scene=None) -> dict:
    """Validate and write the grasp JSON atomically; returns the document."""
    doc = grasps_document(result, input_path=input_path, cloud=cloud, gripper=gripper, config=config, scene=scene)
    problems = validation_errors(doc)
    if problems:  # our own bug, not the user's: exit 1 with the reason
        raise RuntimeError(f"grasp JSON for {path} does not match its schema: {problems[0]}")
    write_text(path, dumps(doc))
    return doc


def read_grasps(path) -> tuple[dict, list[Grasp]]:
    """Read and validate a grasp JSON; returns (document, grasps in rank order)."""
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: file not found")
    if path.is_dir():
        raise InputError(f"{path}: is a directory, expected a grasp JSON file")
    try:
        text = path.read_text("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read ({getattr(exc, 'strerror', None) or exc})") from None
    if not text.strip():
        raise InputError(f"{path}: file is empty")
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: invalid JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}") from None
    if not isinstance(doc, dict) or doc.get("schema") != SCHEMA_ID:
        found = doc.get("schema") if isinstance(doc, dict) else type(doc).__name__
        raise InputError(f"{path}: not a grasptool grasp file (schema {found!r}, expected {SCHEMA_ID!r})")
    problems = validation_errors(doc)
    if problems:
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        raise InputError(f"{path}: does not match {SCHEMA_ID}: {problems[0]}{more}")
    grasps = [
        Grasp.from_json({**g, "score": float("nan") if g["score"] is None else g["score"]})
        for g in sorted(doc["grasps"], key=lambda g: g["rank"])
    ]
    return doc, grasps


__all__ = ["write_grasps", "read_grasps", "grasps_document", "validation_errors", "schema", "SCHEMA_ID", "sha256_of"]
