"""The straight approach of `plan-motion --grasp` as a library function with named limits
(grasptool.planning.grasp_approach): the same plan through the library as through the CLI,
and the joint-change limit really decides."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("grasptool.planning._ompl")

from grasptool.grasp_types import Grasp, GraspResult, load_gripper  # noqa: E402
from grasptool.io.grasps import write_grasps  # noqa: E402
from grasptool.planning.checker import make_checker  # noqa: E402
from grasptool.planning.grasp_approach import STRAIGHT_APPROACH, ApproachCheck, grasp_goals, straight_approach  # noqa: E402
from grasptool.planning.motion_request import GraspGoal, plan_request  # noqa: E402
from grasptool.planning.scene import load_scene  # noqa: E402
from grasptool.robots.robot import load_robot, pose_to_matrix  # noqa: E402


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    robot, scene = load_robot("ur5"), load_scene("smoke")
    problem = scene.problem("ur5")
    base = pose_to_matrix(problem.base)
    checker = make_checker(robot, scene, base=base, constraint=problem.constraint)
    # a top grasp of something standing on the box of the smoke scene (box top at z = 0.3)
    g = Grasp.from_axes([0.5, 0.0, 0.40], [0, 1, 0], [0, 0, -1], width=0.05, score=1.0)
    path = tmp_path_factory.mktemp("approach") / "grasps.json"
    write_grasps(path, GraspResult("test", [g]), input_path=None, cloud=None, gripper=load_gripper("pr2"), config=None)
    return robot, scene, base, checker, path


def test_the_limit_is_named_and_documented():
    assert STRAIGHT_APPROACH.max_joint_change == 0.6
    assert "IK branch" in ApproachCheck.__doc__ or "branch" in ApproachCheck.__doc__


def test_pre_grasp_is_backed_off_along_the_approach(setup):
    *_, path = setup
    pre, grasp = grasp_goals(path, 0, 0.1)
    np.testing.assert_allclose(grasp[:3, 3], [0.5, 0.0, 0.40], atol=1e-9)
    np.testing.assert_allclose(pre[:3, 3], [0.5, 0.0, 0.50], atol=1e-9)  # approach is -z: 0.1 m above


def test_joint_change_limit_decides(setup):
    robot, scene, base, checker, path = setup
    planned = plan_request(robot, scene, grasp=GraspGoal(str(path), 0, 0.1), planner="RRTConnect", params={},
                           time_limit=5.0, seed=0, lvsf=0.005, simplify=True, ik_samples=4, scene_file="smoke")
    assert planned.result.solved and planned.doc["grasp"]["approach_ok"]
    pre_q, grasp_q = planned.result.path[-2], planned.result.path[-1]
    _, grasp_pose = grasp_goals(path, 0, 0.1)
    again = straight_approach(robot, checker, grasp_pose, pre_q, base=base, seed=2)
    np.testing.assert_allclose(again, grasp_q)
    change = float(np.abs(grasp_q - pre_q).max())
    assert 0 < change < STRAIGHT_APPROACH.max_joint_change
    tight = ApproachCheck(max_joint_change=change / 2)
    assert straight_approach(robot, checker, grasp_pose, pre_q, base=base, seed=2, check=tight) is None
