"""`plan-motion --queries FILE.jsonl`: many start/goal pairs planned in one process with one
checker (`Planner`), one trajectory record per line of the output.

A query line is a JSON object; every key is optional:

    {"id": "pick-3", "start": [j1, ...], "goal": {"pose": [x, y, z, qx, qy, qz, qw], "ik_samples": 10},
     "planner": "RRTConnect", "params": {"range": 0.3125}, "time_limit": 1.0, "seed": 4}

`start` / `goal` are joint lists, `{"joints": [...]}` or `{"pose": [...], "ik_samples": N}`
(default: the scene's); the others default to the command line's options. Each output line is
`{"query": <0-based line index>, "id": <the query's id or null>, "trajectory": <a
grasptool.trajectory/1 document>}`, written as soon as the plan is done. Plans run in this
process (no process per plan): a crash inside OMPL ends the batch (exit 1) with the records so
far kept. Exit 3 if any query found no plan, 2 for a malformed query (before planning)."""

from __future__ import annotations

import json
import time
from pathlib import Path

import click
import numpy as np
from pydantic import ValidationError

from grasptool.errors import InputError, NoResultError
from grasptool.io.atomic import ensure_parent
from grasptool.planning.api import Planner
from grasptool.planning.planners import PlanResult, check_planner
from grasptool.planning.scene import StateSpec
from grasptool.planning.trajectory import trajectory_document, validation_errors

QUERY_KEYS = {"id", "start", "goal", "planner", "params", "time_limit", "seed"}


def read_queries(path: str | Path) -> list[dict]:
    """The query objects of a JSONL file (blank lines skipped); InputError naming the bad line."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: not found, expected a JSONL file of queries")
    out = []
    for n, line in enumerate(p.read_text("utf-8").splitlines(), 1):
        if not line.strip():
            continue
        try:
            q = json.loads(line)
        except json.JSONDecodeError as exc:
            raise InputError(f"{p}:{n}: invalid JSON ({exc.msg})") from None
        if not isinstance(q, dict):
            raise InputError(f"{p}:{n}: a query is a JSON object")
        unknown = sorted(set(q) - QUERY_KEYS)
        if unknown:
            raise InputError(f"{p}:{n}: unknown key(s) {', '.join(unknown)} (known: {', '.join(sorted(QUERY_KEYS))})")
        for key in ("start", "goal"):
            if isinstance(q.get(key), dict):
                try:
                    q[key] = StateSpec.model_validate(q[key])
                except ValidationError as exc:
                    raise InputError(f"{p}:{n}: {key}: {exc.errors()[0]['msg']}") from None
            elif q.get(key) is not None:
                v = np.asarray(q[key], float) if isinstance(q[key], list) else None
                if v is None or v.ndim != 1:
                    raise InputError(f"{p}:{n}: {key}: expected a list of joint values or an object")
                q[key] = v
        if "planner" in q:
            check_planner(q["planner"])
        out.append(q)
    if not out:
        raise InputError(f"{p}: no queries")
    return out


def plan_queries(robot_ref, scene_ref, queries_path, output, *, planner: str, params: dict, time_limit: float,
                 seed: int, lvsf: float, simplify: bool) -> int:
    if Path(output).suffix.lower() != ".jsonl":
        raise InputError(f"{output}: with --queries the output is a .jsonl file (one record per query)")
    queries = read_queries(queries_path)
    session = Planner(robot_ref, scene_ref)
    solved = 0
    t0 = time.perf_counter()
    ensure_parent(Path(output))
    # not atomic on purpose: each record is flushed as it is done, so a crash keeps the ones before
    with open(output, "w", encoding="utf-8") as fh:
        for i, q in enumerate(queries):
            name = q.get("planner", planner)
            try:
                result = session.plan(q.get("start"), q.get("goal"), planner=name, params=q.get("params", params),
                                      time_limit=float(q.get("time_limit", time_limit)), seed=int(q.get("seed", seed)),
                                      simplify=simplify, longest_valid_segment_fraction=lvsf)
            except NoResultError as exc:  # no IK solution for a pose: a record, not the end of the batch
                result = PlanResult(planner=name, status="No IK solution", solved=False,
                                    path=np.zeros((0, session.robot.dof)), stats={}, reason=str(exc))
            except InputError as exc:
                raise InputError(f"{queries_path}: query {i}: {exc}") from None
            doc = trajectory_document(session.robot, session.scene, result, session.base,
                                      extra={"scene_file": str(scene_ref), "params_given": q.get("params", params),
                                             "grasp": None})
            problems = validation_errors(doc)
            if problems:
                raise RuntimeError(f"query {i}: trajectory does not match the schema: {problems[0]}")
            fh.write(json.dumps({"query": i, "id": q.get("id"), "trajectory": doc}) + "\n")
            fh.flush()
            solved += bool(result.solved)
    secs = time.perf_counter() - t0
    click.echo(f"{len(queries)} queries, {solved} solved, in {secs:.2f} s ({len(queries) / secs:.0f} plans/s) "
               f"-> {output}", err=True)
    if solved < len(queries):
        raise NoResultError(f"{len(queries) - solved} of {len(queries)} queries found no plan; wrote {output}")
    return 0
