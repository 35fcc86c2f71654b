"""Plan a joint-space motion for a robot in a scene with one of the 23 OMPL planners.

Entry point: `plan_motion(robot, scene, planner=..., ...) -> PlanResult`. Start and goal come
from the scene's problem for the robot unless given; a tool pose is turned into joint goals by
IK (several collision-free solutions become one OMPL goal set)."""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from grasptool.errors import InputError
from grasptool.isolation import ChildCrashed, run_in_child
from grasptool.planning.checker import extension, make_checker
from grasptool.planning.scene import Constraint, Scene, StateSpec
from grasptool.robots.robot import Robot, pose_to_matrix

# The study's planners, in the order of the thesis's tables (Table 6.3).
PLANNERS = (
    "SBL", "EST", "BiEST", "ProjEST", "KPIECE", "BKPIECE", "LBKPIECE", "RRT", "RRTConnect", "PDST",
    "STRIDE", "PRM", "LazyPRM", "RRTstar", "PRMstar", "LazyPRMstar", "FMT", "BFMT", "LBTRRT", "TRRT",
    "BiTRRT", "SPARS", "SPARStwo",
)


def check_planner(name: str) -> str:
    if name not in PLANNERS:
        raise InputError(f"unknown planner '{name}' (known: {', '.join(PLANNERS)})")
    return name


def planner_params(name: str) -> dict[str, str]:
    """OMPL's parameter names of a planner with their default values."""
    return dict(extension().planner_params(check_planner(name)))


def param_strings(params: dict[str, Any] | None) -> dict[str, str]:
    """YAML values -> the strings OMPL's ParamSet parses (bools as 0/1)."""
    out = {}
    for k, v in (params or {}).items():
        if isinstance(v, bool):
            out[str(k)] = "1" if v else "0"
        elif isinstance(v, float):
            out[str(k)] = repr(v)
        else:
            out[str(k)] = str(v)
    return out


@dataclass
class PlanResult:
    planner: str
    status: str
    solved: bool
    path: np.ndarray                      # (N, dof); empty when not solved
    stats: dict[str, Any] = field(default_factory=dict)
    reason: str | None = None
    start: np.ndarray | None = None
    goals: np.ndarray | None = None
    raw_path: np.ndarray | None = None    # the planner's path before simplification, if it had one


def resolve_states(robot: Robot, spec: StateSpec | np.ndarray | list, checker, *, base: np.ndarray,
                   seed: int, reference=None, max_solutions: int = 4, what: str = "goal") -> np.ndarray:
    """Joint vectors (K, dof) for a state spec: joints as given, a tool pose through IK (up to
    the spec's `ik_samples` solutions, else `max_solutions`; a start keeps one)."""
    if isinstance(spec, StateSpec):
        if spec.joints is not None:
            q = np.asarray(spec.joints, float)
        else:
            wanted = spec.ik_samples if spec.ik_samples is not None and max_solutions > 1 else max_solutions
            return pose_states(robot, pose_to_matrix(spec.pose), checker, base=base, seed=seed,
                               reference=reference, max_solutions=wanted, what=what)
    else:
        q = np.asarray(spec, float)
    if q.shape != (robot.dof,) or not np.all(np.isfinite(q)):
        raise InputError(f"{what}: expected {robot.dof} finite joint values for {robot.name} (got {np.asarray(q).tolist()})")
    return q[None, :]


def pose_states(robot: Robot, target: np.ndarray, checker, *, base: np.ndarray, seed: int, reference=None,
                max_solutions: int = 4, what: str = "goal") -> np.ndarray:
    # more restarts for larger goal sets: a restart lands on one of the arm's IK branches
    res = robot.ik(target, seed=seed, base=base, reference=reference, valid=checker.is_valid,
                   max_solutions=max_solutions, restarts=max(48, 12 * max_solutions))
    if len(res.solutions) == 0:
        from grasptool.errors import NoResultError

        raise NoResultError(f"{what} pose: no collision-free IK solution for {robot.name} after {res.attempts} attempts")
    return res.solutions


@functools.lru_cache(maxsize=64)
def _base_matrix(pose: tuple) -> np.ndarray:
    """The robot base pose as a 4x4 matrix, cached: scipy's quaternion conversion costs about a
    tenth of a millisecond, a sizeable share of a short plan."""
    m = pose_to_matrix(pose)
    m.flags.writeable = False
    return m


def plan_motion(robot: Robot, scene: Scene, *, planner: str = "RRTConnect", params: dict[str, Any] | None = None,
                time_limit: float = 5.0, seed: int | None = 0, start=None, goal=None,
                longest_valid_segment_fraction: float = 0.005, simplify: bool = True, simplify_time: float = 1.0,
                dense_step: float = 0.005, ik_solutions: int = 4, checker=None,
                objective: str | None = None, dense_shortcuts: bool = True, certify: bool = True) -> PlanResult:
    """Plan from `start` to `goal` (joint vectors, (K, dof) goal sets, StateSpecs or None for the
    scene's problem). `seed=None` leaves OMPL's random seed alone. `objective="path_length"`
    gives OMPL a path-length optimisation objective as MoveIt does for every planner (PRM and
    LazyPRM then improve their path until the time limit instead of stopping at the first one).
    `dense_shortcuts=False` simplifies as before (OMPL's motion checks at twice `dense_step`,
    then the final dense check of every segment): the benchmark's baseline. `certify=False` checks
    every dense grid state one by one instead of certifying stretches of a segment at once (the
    same verdict; the benchmark's previous set-up)."""
    check_planner(planner)
    problem = scene.problems.get(robot.name)
    base = _base_matrix(tuple(problem.base)) if problem is not None else np.eye(4)
    constraint: Constraint | None = problem.constraint if problem is not None else None
    chk = checker if checker is not None else make_checker(robot, scene, base=base, constraint=constraint)
    ik_seed = 0 if seed is None else int(seed)
    t0 = time.perf_counter()
    if start is None or goal is None:
        if problem is None:
            raise InputError(f"scene {scene.name}: no problem for robot '{robot.name}'; give start and goal")
    start_spec = problem.start if start is None else start
    goal_spec = problem.goal if goal is None else goal
    starts = (start_spec if isinstance(start_spec, np.ndarray) and start_spec.ndim == 2 else
              resolve_states(robot, start_spec, chk, base=base, seed=ik_seed, max_solutions=1, what="start"))
    q0 = starts[0]
    goals = (goal_spec if isinstance(goal_spec, np.ndarray) and goal_spec.ndim == 2 else
             resolve_states(robot, goal_spec, chk, base=base, seed=ik_seed + 1, reference=q0,
                            max_solutions=ik_solutions, what="goal"))
    ik_time = time.perf_counter() - t0
    try:
        raw = extension().plan(chk, planner, q0, np.ascontiguousarray(goals, float), param_strings(params),
                               float(time_limit), -1 if seed is None else int(seed),
                               float(longest_valid_segment_fraction), bool(simplify), float(simplify_time),
                               float(dense_step), 1e-6, objective or "", dense_shortcuts=bool(dense_shortcuts),
                               certify=bool(certify))
    except ValueError as exc:  # unknown parameter, bad value, wrong number of joints
        raise InputError(str(exc)) from None
    stats = {k: v for k, v in raw.items() if k not in ("path", "raw_path")}
    stats["ik_time"] = ik_time
    stats["time_limit"] = float(time_limit)
    stats["seed"] = seed
    stats["longest_valid_segment_fraction"] = float(longest_valid_segment_fraction)
    path = np.asarray(raw.get("path", []), float).reshape(-1, robot.dof)
    raw_path = np.asarray(raw.get("raw_path", []), float).reshape(-1, robot.dof)
    stats["total_time"] = float(raw.get("solve_time", 0.0)) + float(raw.get("simplify_time", 0.0))
    if not raw["solved"] and len(raw_path):
        stats["raw_path"] = raw_path.tolist()  # kept for debugging a failed plan
    return PlanResult(planner=planner, status=raw["status"], solved=bool(raw["solved"]),
                      path=path if raw["solved"] else np.zeros((0, robot.dof)), stats=stats,
                      reason=raw.get("reason") or None, start=q0, goals=goals,
                      raw_path=raw_path if len(raw_path) else None)


def path_length(path: np.ndarray) -> float:
    """Sum of joint-space segment lengths (radians), OMPL's path length for a real-vector space."""
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) if len(path) > 1 else 0.0


def time_parametrize(path: np.ndarray, velocity: np.ndarray, scale: float = 0.5) -> np.ndarray:
    """Waypoint times with every joint at most `scale` x its velocity limit on every segment
    (piecewise linear, stopping at waypoints)."""
    if len(path) == 0:
        return np.zeros(0)
    seg = np.abs(np.diff(path, axis=0)) / (np.asarray(velocity, float) * scale)
    return np.concatenate([[0.0], np.cumsum(seg.max(axis=1) if len(seg) else [])])


class PlannerCrashed(RuntimeError):
    """The planner killed its process (e.g. a segfault inside OMPL)."""


def run_isolated(fn, *args, **kwargs):
    """fn(*args, **kwargs) in a forked child, so a crash inside OMPL (OMPL 1.5.2's BFMT segfaults
    on some problems) becomes a PlannerCrashed error instead of killing the caller. Errors the
    child raises are raised again here."""
    try:
        return run_in_child(fn, *args, **kwargs)
    except ChildCrashed as exc:
        raise PlannerCrashed(f"the planner process died ({exc.how})") from None
