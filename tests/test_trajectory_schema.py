"""Trajectory JSON (grasptool.trajectory/1): the schema is a valid draft 2020-12 schema that the
package ships, documents built by plan-motion's writer pass it, and broken ones are rejected
with a message naming the place and the problem (on writing, reading and in `show`)."""

from __future__ import annotations

import copy
import fnmatch
import json
import tomllib
from pathlib import Path

import numpy as np
import pytest

from grasptool.errors import InputError
from grasptool.planning.planners import PlanResult
from grasptool.planning.scene import load_scene
from grasptool.planning.trajectory import (SCHEMA_ID, SCHEMA_PATH, read_trajectory, schema, trajectory_document,
                                           validation_errors, write_trajectory)
from grasptool.robots.robot import load_robot, pose_to_matrix

ROOT = Path(__file__).resolve().parents[1]


def _doc(solved=True, n=3) -> dict:
    """A trajectory as plan-motion builds it: a straight joint-space path from the smoke scene's
    start to its goal (no planner needed to exercise the document's shape)."""
    robot, scene = load_robot("ur5"), load_scene("smoke")
    problem = scene.problem("ur5")
    q0, q1 = np.asarray(problem.start.joints, float), np.asarray(problem.goal.joints, float)
    path = np.linspace(q0, q1, n) if solved else np.zeros((0, robot.dof))
    result = PlanResult(planner="RRTConnect", status="Exact solution" if solved else "Timeout", solved=solved,
                        path=path, stats={"solve_time": 0.01, "seed": 0, "params": {"range": "0.3"}},
                        reason=None if solved else "no solution within the time limit", start=q0, goals=q1[None])
    extra = {"scene_file": "smoke", "params_given": {}, "grasp": None}
    return json.loads(json.dumps(trajectory_document(robot, scene, result, pose_to_matrix(problem.base), extra=extra)))


def test_schema_is_a_valid_draft_2020_12_schema():
    import jsonschema

    jsonschema.Draft202012Validator.check_schema(schema())
    assert schema()["$id"] == SCHEMA_ID


def test_the_package_data_ships_the_schema():
    patterns = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]["grasptool"]
    rel = SCHEMA_PATH.relative_to(ROOT / "grasptool").as_posix()
    assert any(fnmatch.fnmatch(rel, p) for p in patterns), (rel, patterns)


@pytest.mark.parametrize("solved", [True, False])
def test_documents_of_the_writer_are_valid(solved, tmp_path):
    doc = _doc(solved)
    assert validation_errors(doc) == []
    write_trajectory(tmp_path / "t.json", doc)
    assert read_trajectory(tmp_path / "t.json") == doc


def _drop(d, key):
    del d[key]


def _set(path, value):
    def change(d):
        *parents, last = path
        for p in parents:
            d = d[p]
        d[last] = value
    return change


@pytest.mark.parametrize("break_it, needle", [
    (lambda d: _drop(d, "waypoints"), "(top level): 'waypoints' is a required property"),
    (lambda d: _drop(d, "stats"), "'stats' is a required property"),
    (_set(["waypoints", 1, 2], "1.5"), "waypoints/1/2: '1.5' is not of type 'number'"),
    (_set(["status"], "done"), "status: 'done' is not one of ['ok', 'no_plan']"),
    (_set(["planner"], "RRTConect"), "planner: 'RRTConect' is not one of"),
    (_set(["base"], [0, 0, 0, 1]), "base: [0, 0, 0, 1] is too short"),
    (_set(["times", 0], -1.0), "times/0: -1.0 is less than the minimum of 0"),
    (_set(["stats", "path_length"], "long"), "stats/path_length: 'long' is not of type 'number'"),
    (_set(["reason"], "why not"), "reason: 'why not' is not of type 'null'"),  # ok has no reason
    (_set(["unknown_key"], 1), "Additional properties are not allowed ('unknown_key' was unexpected)"),
    # what the schema cannot say, checked in Python
    (lambda d: d["waypoints"][1].pop(), "waypoints/1: 5 joint values but 6 joint_names"),
    (lambda d: d["goals"][0].append(0.0), "goals/0: 7 joint values but 6 joint_names"),
    (lambda d: d["times"].pop(), "times: 2 entries for 3 waypoints"),
    (lambda d: d["tool_poses"].pop(), "tool_poses: 2 entries for 3 waypoints"),
    (_set(["times", 2], 0.5), "times/2: goes back in time"),
])
def test_broken_documents_are_rejected_with_a_clear_message(break_it, needle, tmp_path):
    doc = _doc()
    doc["times"][1], doc["times"][2] = 1.0, 2.0  # a known time profile for the time checks
    broken = copy.deepcopy(doc)
    break_it(broken)
    problems = validation_errors(broken)
    assert problems and needle in problems[0], problems
    # writing refuses it and keeps the earlier file
    out = tmp_path / "t.json"
    write_trajectory(out, doc)
    before = out.read_bytes()
    with pytest.raises(RuntimeError, match="does not match grasptool.trajectory/1"):
        write_trajectory(out, broken)
    assert out.read_bytes() == before
    # reading names the file and the problem
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(broken))
    with pytest.raises(InputError) as exc:
        read_trajectory(bad)
    assert str(bad) in str(exc.value) and needle in str(exc.value)


def test_not_a_trajectory_file(tmp_path):
    other = tmp_path / "grasps.json"
    other.write_text('{"schema": "grasptool.grasps/1"}')
    with pytest.raises(InputError, match="not a grasptool trajectory file"):
        read_trajectory(other)
    garbled = tmp_path / "garbled.json"
    garbled.write_text('{"schema": ')
    with pytest.raises(InputError, match="invalid JSON at line 1"):
        read_trajectory(garbled)
    with pytest.raises(InputError, match="not found"):
        read_trajectory(tmp_path / "missing.json")


def test_show_rejects_a_broken_trajectory_with_exit_2(tmp_path, capsys):
    from grasptool.cli import main

    doc = _doc()
    doc["waypoints"][1] = doc["waypoints"][1][:4]
    bad = tmp_path / "traj.json"
    bad.write_text(json.dumps(doc))
    with pytest.raises(SystemExit) as exc:
        main(["show", str(bad), "-o", str(tmp_path / "x.png")])
    err = capsys.readouterr().err
    assert exc.value.code == 2, err
    assert "waypoints/1: 4 joint values but 6 joint_names" in err and "Traceback" not in err
