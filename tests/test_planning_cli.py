"""`grasptool plan-motion` end to end: trajectory JSON, MCAP log, goals as joints / pose / grasp
file, exit codes."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("grasptool.planning._ompl", reason="OMPL extension not built")

from grasptool.planning.pybullet_check import PybulletChecker  # noqa: E402
from grasptool.planning.scene import load_scene  # noqa: E402
from grasptool.planning.trajectory import TIMING_KEYS, validation_errors  # noqa: E402
from grasptool.robots.robot import load_robot, matrix_to_pose, pose_to_matrix  # noqa: E402


class _Run:
    def __init__(self, code, stderr):
        self.code, self.stderr = code, stderr


@pytest.fixture
def run(capsys):
    """The CLI in this process (cheaper than a subprocess; same entry point and exit codes)."""
    from grasptool.cli import main

    def _run(*args):
        capsys.readouterr()
        with pytest.raises(SystemExit) as exc:
            main([str(a) for a in args])
        return _Run(exc.value.code, capsys.readouterr().err)

    return _run


@pytest.fixture(autouse=True)
def _every_trajectory_matches_its_schema(tmp_path):
    """Whatever a test here made plan-motion write must pass the trajectory schema."""
    yield
    for path in sorted(tmp_path.glob("*.json")):
        doc = json.loads(path.read_text())
        if doc.get("schema") == "grasptool.trajectory/1":
            assert validation_errors(doc) == [], path.name


def _without_timing(doc):
    """The document minus its wall-clock fields, which are the only ones allowed to differ."""
    if isinstance(doc, dict):
        return {k: _without_timing(v) for k, v in doc.items() if k not in TIMING_KEYS}
    if isinstance(doc, list):
        return [_without_timing(v) for v in doc]
    return doc


def _read_mcap(path):
    from mcap_protobuf.decoder import DecoderFactory
    from mcap.reader import make_reader

    with open(path, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        return [(ch.topic, msg) for _, ch, _, msg in reader.iter_decoded_messages()]


def test_plan_motion_writes_a_valid_trajectory_and_log(cli, tmp_path):
    out, log = tmp_path / "traj.json", tmp_path / "run.mcap"
    r = cli("plan-motion", "--robot", "ur5", "--scene", "configs/scenes/smoke.yaml", "--planner", "RRTConnect",
            "--time-limit", "2", "--seed", "0", "-o", out, "--log", log)
    assert r.code == 0, r.stderr
    doc = json.loads(out.read_text())
    assert doc["schema"] == "grasptool.trajectory/1" and doc["status"] == "ok" and doc["planner"] == "RRTConnect"
    assert doc["joint_names"] == [f"joint{i}" for i in range(1, 7)]
    wp = np.array(doc["waypoints"])
    scene = load_scene("smoke")
    np.testing.assert_allclose(wp[0], scene.problem("ur5").start.joints)
    np.testing.assert_allclose(wp[-1], scene.problem("ur5").goal.joints, atol=1e-6)
    times = np.array(doc["times"])
    assert len(times) == len(wp) and times[0] == 0 and np.all(np.diff(times) > 0)
    assert doc["stats"]["dense_valid"] and doc["stats"]["path_length"] > 0
    robot = load_robot("ur5")
    pb = PybulletChecker(robot, scene, base=pose_to_matrix(scene.problem("ur5").base))
    assert pb.path_valid(wp, 0.01)[0]
    pb.close()
    msgs = _read_mcap(log)
    topics = {t for t, _ in msgs}
    assert {"/planning/obstacles", "/planning/robot", "/planning/start", "/tf", "/log"} <= topics
    robot_msgs = [m for t, m in msgs if t == "/planning/robot"]
    assert len(robot_msgs) > len(wp)  # resampled for playback
    assert len(robot_msgs[0].entities[0].cylinders) > 5
    obstacles = [m for t, m in msgs if t == "/planning/obstacles"][0]
    assert {e.id for e in obstacles.entities} == {"obstacle/table", "obstacle/box"}


def test_same_seed_same_trajectory(run, tmp_path):
    docs = []
    for k in range(2):
        out = tmp_path / f"t{k}.json"
        assert run("plan-motion", "--scene", "smoke", "--planner", "KPIECE", "--seed", "5", "-o", out).code == 0
        docs.append(json.loads(out.read_text())["waypoints"])
    assert docs[0] == docs[1]


def test_rrtconnect_with_a_seed_repeats_byte_for_byte_apart_from_timing(run, tmp_path):
    # thesis B1 with Table 6.2's range: a long raw path, so the simplifier has many rounds to do
    args = ["plan-motion", "--scene", "thesis_b1", "--planner", "RRTConnect", "--param", "range=0.3125",
            "--time-limit", "10"]
    texts = {}
    for name, seed in (("a", 2), ("b", 2), ("other", 3)):
        out = tmp_path / f"{name}.json"
        assert run(*args, "--seed", seed, "-o", out).code == 0
        texts[name] = json.dumps(_without_timing(json.loads(out.read_text())), indent=2)
    docs = {k: json.loads(t) for k, t in texts.items()}
    assert docs["a"]["waypoints"] == docs["b"]["waypoints"]  # exactly, not approximately
    assert texts["a"] == texts["b"]
    assert docs["other"]["waypoints"] != docs["a"]["waypoints"]
    assert docs["other"]["stats"]["checks_total"] != docs["a"]["stats"]["checks_total"]


def test_goal_pose_is_solved_by_ik(run, tmp_path):
    robot, scene = load_robot("ur5"), load_scene("smoke")
    base = pose_to_matrix(scene.problem("ur5").base)
    target = robot.tool_pose(np.array(scene.problem("ur5").goal.joints), base)
    out = tmp_path / "pose.json"
    r = run("plan-motion", "--scene", "smoke", "--goal-pose", ",".join(f"{v:.9f}" for v in matrix_to_pose(target)),
            "-o", out)
    assert r.code == 0, r.stderr
    last = np.array(json.loads(out.read_text())["waypoints"][-1])
    reached = robot.tool_pose(last, base)
    assert np.linalg.norm(reached[:3, 3] - target[:3, 3]) < 1e-3


def test_ik_samples_sets_the_goal_region(run, tmp_path):
    """--ik-samples N keeps up to N distinct IK solutions of --goal-pose as the goal set, each
    reaching the pose."""
    robot, scene = load_robot("ur5"), load_scene("smoke")
    base = pose_to_matrix(scene.problem("ur5").base)
    target = robot.tool_pose(np.array(scene.problem("ur5").goal.joints), base)
    pose = ",".join(f"{v:.9f}" for v in matrix_to_pose(target))
    counts = {}
    for n in (1, 8):
        out = tmp_path / f"ik{n}.json"
        r = run("plan-motion", "--scene", "smoke", "--goal-pose", pose, "--ik-samples", n, "-o", out)
        assert r.code == 0, r.stderr
        goals = np.array(json.loads(out.read_text())["goals"])
        counts[n] = len(goals)
        for q in goals:
            assert np.linalg.norm(robot.tool_pose(q, base)[:3, 3] - target[:3, 3]) < 1e-3
        assert len({tuple(np.round(q, 3)) for q in goals}) == len(goals)
    assert counts[1] == 1 and 2 <= counts[8] <= 8


def test_goal_from_grasp_file(run, tmp_path):
    from grasptool.grasp_types import Grasp, GraspResult, load_gripper
    from grasptool.io.grasps import write_grasps

    robot, scene = load_robot("ur5"), load_scene("smoke")
    base = pose_to_matrix(scene.problem("ur5").base)
    # a top grasp of something standing on the box of the smoke scene (box top at z = 0.3)
    g = Grasp.from_axes([0.5, 0.0, 0.40], [0, 1, 0], [0, 0, -1], width=0.05, score=1.0)
    grasps = tmp_path / "grasps.json"
    write_grasps(grasps, GraspResult("test", [g]), input_path=None, cloud=None, gripper=load_gripper("pr2"), config=None)
    out = tmp_path / "grasp_traj.json"
    r = run("plan-motion", "--scene", "smoke", "--grasp", grasps, "--approach", "0.1", "-o", out)
    assert r.code == 0, r.stderr
    doc = json.loads(out.read_text())
    assert doc["grasp"]["approach_ok"]
    reached = robot.tool_pose(np.array(doc["waypoints"][-1]), base)
    np.testing.assert_allclose(reached[:3, 3], [0.5, 0.0, 0.40], atol=1e-3)
    np.testing.assert_allclose(reached[:3, 2], [0, 0, -1], atol=1e-2)


def test_no_plan_exits_3_and_still_writes_json(cli, tmp_path):
    out = tmp_path / "none.json"
    # goal with the gripper inside the box
    r = cli("plan-motion", "--scene", "smoke", "--goal", "0,-1.2,1.5,-1.9,-1.5708,0", "-o", out)
    assert r.code == 3
    assert len(r.stderr.strip().splitlines()) == 1 and "no plan" in r.stderr
    doc = json.loads(out.read_text())
    assert doc["status"] == "no_plan" and "goal" in doc["reason"] and doc["waypoints"] == []


@pytest.mark.parametrize("args, needle", [
    (["--planner", "RRTConect"], "unknown planner"),
    (["--param", "rnage=1"], "valid: intermediate_states, range"),
    (["--goal", "1,2,3"], "--goal"),
    (["--robot", "nao"], "unknown robot"),
])
def test_bad_input_exits_2_with_one_line(run, tmp_path, args, needle):
    r = run("plan-motion", "--scene", "smoke", *args, "-o", tmp_path / "x.json")
    assert r.code == 2, r.stderr
    assert needle in r.stderr and "Traceback" not in r.stderr
