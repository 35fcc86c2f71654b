"""One motion as `grasptool plan-motion` asks for it: start and goal given as joints, tool
poses (solved by IK) or a grasp (its pre-grasp pose, then the straight approach), planned in a
child process so a crash inside OMPL still gives a trajectory document, with the reason."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from grasptool.errors import InputError, NoResultError
from grasptool.planning.checker import make_checker
from grasptool.planning.grasp_approach import grasp_goals, straight_approach
from grasptool.planning.planners import PlanResult, PlannerCrashed, plan_motion, pose_states, run_isolated
from grasptool.planning.trajectory import trajectory_document
from grasptool.robots.robot import pose_to_matrix


@dataclass(frozen=True)
class GraspGoal:
    """Plan to grasp `index` of the grasp JSON `path`: `approach` m before it, then straight in.
    `frame_pose` (x, y, z, qx, qy, qz, qw) places the file's frame in the scene."""

    path: str
    index: int = 0
    approach: float = 0.08
    frame_pose: np.ndarray | None = None


@dataclass
class PlannedMotion:
    """The trajectory document of a request, with the plan and the goal poses it aimed at (for the log)."""

    doc: dict
    result: PlanResult
    base: np.ndarray
    goal_poses: list


def _first(start):
    """The one start state of `start` (joints, or the first of several IK solutions)."""
    return start[0] if isinstance(start, np.ndarray) and start.ndim == 2 else start


def _failed(planner, status, reason, start, problem, dof, goals=None) -> PlanResult:
    q0 = _first(start)
    if q0 is None and problem is not None and problem.start.joints is not None:
        q0 = np.asarray(problem.start.joints, float)
    return PlanResult(planner=planner, status=status, solved=False, path=np.zeros((0, dof)), stats={},
                      reason=reason, start=q0, goals=goals)


def plan_request(robot, scene, *, start=None, start_pose=None, goal=None, goal_pose=None,
                 grasp: GraspGoal | None = None, planner: str, params: dict, time_limit: float, seed: int,
                 lvsf: float, simplify: bool, ik_samples: int, scene_file: str) -> PlannedMotion:
    """Plan one motion of `robot` in `scene` and build its trajectory document.

    Parameters
    ----------
    start, goal : (dof,) joints, or None (the scene's problem gives them).
    start_pose, goal_pose : 4x4 tool poses in the world, solved by IK (instead of joints).
    grasp : plan to a grasp's pre-grasp pose and approach it straight (instead of a goal).
    planner, params, time_limit, seed, lvsf, simplify : the OMPL planner and its settings.
    ik_samples : IK solutions of a goal pose kept as the goal region.
    scene_file : the scene as the user named it (written into the document).

    Returns
    -------
    PlannedMotion
        Unsolved plans (no IK solution, planner crash, blocked approach) come back with
        `result.solved` False and the reason; only bad input raises.
    """
    problem = scene.problems.get(robot.name)
    base = pose_to_matrix(problem.base) if problem is not None else np.eye(4)
    constraint = problem.constraint if problem is not None else None
    checker = make_checker(robot, scene, base=base, constraint=constraint)
    if problem is None and (start is None and start_pose is None or goal is None and goal_pose is None and grasp is None):
        raise InputError(f"scene {scene.name}: no problem for robot '{robot.name}'; give a start and a goal")
    if start is None and start_pose is not None:
        start = pose_states(robot, start_pose, checker, base=base, seed=seed, max_solutions=1, what="start")
    goal_poses, final = [], None
    if goal is None and goal_pose is not None:
        goal_poses.append(goal_pose)
        goal = goal_pose
    elif goal is None and grasp is not None:
        pre, final = grasp_goals(grasp.path, grasp.index, grasp.approach, grasp.frame_pose)
        goal_poses += [pre, final]
        goal = pre
    try:
        if isinstance(goal, np.ndarray) and goal.shape == (4, 4):
            goal = pose_states(robot, goal, checker, base=base, seed=seed + 1, reference=_first(start),
                               max_solutions=ik_samples)
        try:  # in a child process: a crash inside OMPL must not lose the JSON
            result: PlanResult = run_isolated(
                plan_motion, robot, scene, planner=planner, params=params, time_limit=time_limit, seed=seed,
                start=start, goal=goal, longest_valid_segment_fraction=lvsf, simplify=simplify, checker=checker)
        except PlannerCrashed as exc:
            result = _failed(planner, "Crash", f"{planner} crashed: {exc}", start, problem, robot.dof,
                             goals=goal if isinstance(goal, np.ndarray) else None)
    except NoResultError as exc:  # no IK solution: still a document, then exit 3
        result = _failed(planner, "No IK solution", str(exc), start, problem, robot.dof)
    extra = {"scene_file": scene_file, "params_given": params, "grasp": None}
    if final is not None and result.solved:
        q = straight_approach(robot, checker, final, result.path[-1], base=base, seed=seed + 2)
        extra["grasp"] = {"file": str(grasp.path), "index": grasp.index, "approach_distance": grasp.approach,
                          "approach_ok": q is not None}
        if q is not None:
            result.path = np.vstack([result.path, q])
        else:
            result.solved = False
            result.reason = "the straight approach from the pre-grasp pose to the grasp is blocked or unreachable"
    return PlannedMotion(trajectory_document(robot, scene, result, base, extra=extra), result, base, goal_poses)
