"""The execution result JSON (`grasptool.execution/1`): every trial with its verdict."""

from __future__ import annotations

from collections import Counter

from grasptool import __version__
from grasptool.grasp_types import Gripper
from grasptool.sim.execute import REASONS, ExecutionSummary, SimObject
from grasptool.sim.objects import sha256_file
from grasptool.sim.protocol import ObjectPhysics, Protocol

SCHEMA_ID = "grasptool.execution/1"


def summary_json(summary: ExecutionSummary) -> dict:
    n = len(summary.trials)
    ok = sum(t.success for t in summary.trials)
    reasons = Counter(t.reason for t in summary.trials if t.reason)
    return {
        "n_trials": n,
        "n_success": ok,
        "success_rate": round(ok / n, 6) if n else 0.0,
        "reasons": {r: int(reasons.get(r, 0)) for r in REASONS},
        "wall_time_s": round(summary.wall_time, 6),
        "trials_per_s": round(summary.trials_per_second, 6),
    }


def execution_document(summary: ExecutionSummary, *, grasps_path, obj: SimObject, gripper: Gripper,
                       protocol: Protocol, physics: ObjectPhysics, mode: str = "floating",
                       algorithm: str | None = None, robot: str | None = None) -> dict:
    return {
        "schema": SCHEMA_ID,
        "grasps": None if grasps_path is None else str(grasps_path),
        "algorithm": algorithm,
        "object": {"name": obj.name, "mesh": str(obj.mesh), "sha256": sha256_file(obj.mesh),
                   "position": [round(float(v), 9) for v in obj.position],
                   "quaternion": [round(float(v), 9) for v in obj.quaternion], "scale": obj.scale,
                   "table_height": obj.table_height},
        "gripper": gripper.model_dump(),
        "mode": mode,
        "robot": robot if mode == "arm" else None,
        "protocol": protocol.model_dump(),
        "physics": physics.model_dump(mode="json"),
        "trials": [t.to_json() for t in summary.trials],
        "summary": summary_json(summary),
        "version": __version__,
    }
