"""In-process planning of many motions for one robot in one scene.

    from grasptool.planning import Planner

    planner = Planner("ur5", "smoke")            # builds the C++ checker once
    result = planner.plan(goal=[0.9, -1.2, 1.5, -1.9, -1.5708, 0.0], seed=3)
    result.solved, result.path, result.stats["stages"]["call"]["cpu_seconds"]

Each `plan` call pays only for planning (no process start, no YAML, no checker build): on the
smoke scene about 400 RRTConnect plans per CPU second (`bench/bench_planning.py`).

Statistics (`PlanResult.stats`; OMPL's names where it has them):

- `status` OMPL's status string ("Exact solution", "Approximate solution", "Timeout", ...);
  `exact` whether OMPL reported an exact solution; `solved` exact and the final path passed
  the dense check.
- `reason` why not solved (None when solved); `note` what happened to the path on the way
  (e.g. "simplified path failed re-validation; raw path kept").
- `solve_time` seconds inside OMPL's `solve()` (wall); `simplify_time` seconds of path
  simplification (wall); `total_time` their sum; `ik_time` seconds spent on IK of pose
  starts/goals (Python); `time_limit`, `seed`, `longest_valid_segment_fraction` as given.
- `checks_solve` validity checks during planning; `checks_total` during the whole call.
- `graph_states`, `graph_motions` vertices and edges of the planner's data structure
  (PlannerData: only vertices with an edge); `progress` OMPL's progress counters at the end,
  e.g. `"milestone count INTEGER"` of the roadmap planners.
- `params` every OMPL parameter of the planner as it ran (strings).
- `raw_states`, `raw_length` waypoints and joint-space length (rad) of the planner's path
  before simplification; `raw_path` that path itself (only in failed plans, for debugging);
  `approximate_difference` distance to the goal of an approximate solution.
- `simplified` whether the simplified path was kept; `dense_valid` whether the final path
  passed the dense check (every state at 0.005 rad steps valid); `length` its joint-space
  length (rad); `smoothness` OMPL's smoothness of it.
- `stages` per stage (`setup`, of which `setup_space` is the state space; `solve`; `report`,
  the planner's statistics; `reduce_vertices`, `shortcut`, `final_check`, `final_check_raw`;
  `result`, the paths into the result; `call` = the whole C++ call): `seconds` (wall),
  `cpu_seconds` (this thread's CPU time, what the code costs on a shared machine) and `checks`
  (states whose forward kinematics were computed: checked one by one, or the middle state of a
  stretch of a dense segment being certified).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from grasptool.planning.checker import make_checker
from grasptool.planning.planners import PlanResult, check_planner, plan_motion
from grasptool.planning.scene import Scene, StateSpec, load_scene
from grasptool.robots.robot import Robot, load_robot, pose_to_matrix


class Planner:
    """A robot in a scene with its validity checker, planning one motion per `plan` call.

    Parameters
    ----------
    robot : Robot or str
        A loaded robot or its name / YAML path (`ur5`, `lwr4`, `jaco`).
    scene : Scene or str
        A loaded scene or its name / YAML path; its problem for the robot (if any) gives the
        base pose, the orientation constraint and the default start and goal.
    """

    def __init__(self, robot: Robot | str | Path, scene: Scene | str | Path):
        self.robot = robot if isinstance(robot, Robot) else load_robot(robot)
        self.scene = scene if isinstance(scene, Scene) else load_scene(scene)
        problem = self.scene.problems.get(self.robot.name)
        self.base = pose_to_matrix(problem.base) if problem is not None else np.eye(4)
        self.constraint = problem.constraint if problem is not None else None
        self.checker = make_checker(self.robot, self.scene, base=self.base, constraint=self.constraint)

    def plan(self, start=None, goal=None, *, planner: str = "RRTConnect", params: dict | None = None,
             time_limit: float = 5.0, seed: int | None = 0, simplify: bool = True,
             objective: str | None = None, longest_valid_segment_fraction: float = 0.005,
             dense_step: float = 0.005) -> PlanResult:
        """Plan from `start` to `goal`.

        Parameters
        ----------
        start, goal : array-like, StateSpec, dict or None
            Joint values, a (K, dof) goal set, a `StateSpec` / dict (`{"joints": [...]}` or
            `{"pose": [x, y, z, qx, qy, qz, qw], "ik_samples": N}`), or None for the scene's.
        planner, params, time_limit, seed, simplify, objective, longest_valid_segment_fraction, dense_step
            As in `grasptool.planning.planners.plan_motion`.

        Returns
        -------
        PlanResult
            `solved`, `path` (N, dof) (empty when not solved), `stats` (see the module
            docstring), `reason`, `start`, `goals` and, for a failed plan, `raw_path`.
        """
        check_planner(planner)
        return plan_motion(self.robot, self.scene, planner=planner, params=params, time_limit=time_limit, seed=seed,
                           start=_spec(start), goal=_spec(goal), simplify=simplify, objective=objective,
                           longest_valid_segment_fraction=longest_valid_segment_fraction, dense_step=dense_step,
                           checker=self.checker)

    def is_valid(self, q) -> bool:
        """Whether joint state `q` is within the limits, collision-free and meets the constraint."""
        return bool(self.checker.is_valid(np.asarray(q, float)))

    def path_valid(self, path, step: float = 0.005) -> bool:
        """Whether every state at joint steps of at most `step` (rad) along the polyline is valid."""
        return bool(self.checker.path_valid(np.ascontiguousarray(path, float), float(step)))


def _spec(x):
    """dicts -> StateSpec; arrays and None pass through."""
    if isinstance(x, dict):
        return StateSpec.model_validate(x)
    if x is None or isinstance(x, StateSpec):
        return x
    return np.asarray(x, float)
