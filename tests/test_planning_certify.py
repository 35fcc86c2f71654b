"""Certified dense segment checks (RobotChecker::segmentValid): the same verdict as checking
every grid state, on seeded segments of three arms in four scenes, far fewer states visited on
free segments; every plan on the side-by-side problem valid under the state-by-state check; and
seeds 0 and 1 planning different motions."""

from __future__ import annotations

import numpy as np
import pytest

from grasptool.planning.checker import make_checker
from grasptool.planning.planners import plan_motion, resolve_states
from grasptool.planning.scene import load_scene
from grasptool.robots.robot import load_robot, pose_to_matrix

pytest.importorskip("grasptool.planning._ompl", reason="OMPL extension not built")

STEP = 0.005


def _checker(robot_name: str, scene_name: str):
    robot, scene = load_robot(robot_name), load_scene(scene_name)
    pr = scene.problem(robot.name)
    return robot, scene, pr, make_checker(robot, scene, base=pose_to_matrix(pr.base), constraint=pr.constraint)


def _segments(robot, pr, chk, n: int, seed: int):
    """Seeded segments from valid states near the problem's start and goal (random states of a
    robot on a table are mostly in collision) in random directions, 0.05-2.5 rad long."""
    rng = np.random.default_rng(seed)
    base = pose_to_matrix(pr.base)
    ends = [resolve_states(robot, pr.start, chk, base=base, seed=0, max_solutions=1, what="start")[0],
            resolve_states(robot, pr.goal, chk, base=base, seed=1, max_solutions=1, what="goal")[0]]
    q = np.concatenate([e + rng.normal(scale=0.6, size=(400, robot.dof)) for e in ends])
    q = np.clip(q, robot.lower, robot.upper)
    q = q[chk.check_many(q)][:n]
    d = rng.normal(size=q.shape)
    d *= rng.uniform(0.05, 2.5, size=(len(q), 1)) / np.linalg.norm(d, axis=1, keepdims=True)
    return q, np.clip(q + d, robot.lower, robot.upper)


# icar_b3 keeps the gripper level (an orientation constraint): checked state by state, few free
@pytest.mark.parametrize("robot_name,scene_name,each", [("ur5", "side_by_side", 10), ("ur5", "thesis_b1", 10),
                                                        ("lwr4", "icar_b1", 10), ("jaco", "icar_b2", 10),
                                                        ("ur5", "icar_b3", 1)])
def test_certified_segment_check_gives_the_state_by_state_verdict(robot_name, scene_name, each):
    robot, _, pr, chk = _checker(robot_name, scene_name)
    a, b = _segments(robot, pr, chk, 120, seed=7)
    certified, plain = [], []
    for x, y in zip(a, b):
        certified.append(chk.segment_valid(x, y, STEP, True))
        plain.append(chk.segment_valid(x, y, STEP, False))
    assert certified == plain
    assert each <= sum(plain) <= len(plain) - each   # both verdicts occur


def test_certification_visits_far_fewer_states_on_free_segments():
    robot, _, pr, chk = _checker("ur5", "thesis_b1")
    a, b = _segments(robot, pr, chk, 120, seed=3)
    visited = {True: 0, False: 0}
    for x, y in zip(a, b):
        if not chk.segment_valid(x, y, STEP, False):
            continue
        for certify in (True, False):
            k = chk.checks
            assert chk.segment_valid(x, y, STEP, certify)
            visited[certify] += chk.checks - k
    assert visited[False] > 0
    assert visited[True] < visited[False] / 3


def test_side_by_side_plans_are_valid_under_the_state_by_state_check():
    robot, scene, pr, chk = _checker("ur5", "side_by_side")
    start, goal = np.asarray(pr.start.joints, float), np.asarray([pr.goal.joints], float)
    solved = 0
    for seed in range(12):
        res = plan_motion(robot, scene, time_limit=1.0, seed=seed, start=start, goal=goal, checker=chk)
        if res.solved:
            solved += 1
            assert chk.path_valid(res.path, STEP)
            assert np.allclose(res.path[0], start) and np.allclose(res.path[-1], goal[0])
    assert solved >= 10


@pytest.mark.parametrize("scene_name", ["side_by_side", "smoke"])
def test_seeds_0_and_1_plan_different_motions(scene_name):
    robot, scene, _, chk = _checker("ur5", scene_name)
    paths = [plan_motion(robot, scene, time_limit=1.0, seed=s, checker=chk).path for s in (0, 1, 0)]
    assert paths[0].shape != paths[1].shape or not np.array_equal(paths[0], paths[1])
    assert np.array_equal(paths[0], paths[2])   # and a seed repeats
