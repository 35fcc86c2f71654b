"""`grasptool plan-motion`: a collision-free arm motion with one of the 23 OMPL planners.
Parses the options and calls grasptool.planning.motion_request (one motion) or
grasptool.planning.queries (--queries)."""

from __future__ import annotations

from pathlib import Path

import click

from grasptool import planning, robots
from grasptool.commands.common import parse_vector
from grasptool.errors import InputError, NoResultError


def _params(items) -> dict:
    out = {}
    for item in items:
        if "=" not in item:
            raise click.BadParameter(f"planner parameters are NAME=VALUE, got {item!r}", param_hint="--param")
        k, v = item.split("=", 1)
        out[k.strip()] = v.strip()
    return out


def _pose(text, name):
    return None if text is None else robots.robot.pose_to_matrix(parse_vector(text, 7, name))


@click.command("plan-motion")
@click.option("--robot", "robot_ref", default="ur5", show_default=True, help="Robot: ur5, lwr4, jaco or a YAML path.")
@click.option("--scene", "scene_ref", required=True, help="Scene YAML (configs/scenes/...) or a bundled scene name.")
@click.option("--start", "start_text", default=None, help="Start joints j1,...,jn (default: the scene's start).")
@click.option("--start-pose", "start_pose", default=None, help="Start tool pose x,y,z,qx,qy,qz,qw (solved by IK).")
@click.option("--goal", "goal_text", default=None, help="Goal joints j1,...,jn (default: the scene's goal).")
@click.option("--goal-pose", "goal_pose", default=None, help="Goal tool pose x,y,z,qx,qy,qz,qw (solved by IK).")
@click.option("--ik-samples", type=click.IntRange(min=1, max=64), default=4, show_default=True,
              help="IK solutions of --goal-pose / --grasp kept as the goal region (MoveIt samples up to 10).")
@click.option("--grasp", "grasp_path", type=click.Path(), default=None,
              help="Grasp JSON: plan to the pre-grasp pose of its best grasp, then approach it straight.")
@click.option("--grasp-index", type=click.IntRange(min=0), default=0, show_default=True, help="Which ranked grasp.")
@click.option("--approach", type=click.FloatRange(min=0.0), default=0.08, show_default=True,
              help="Pre-grasp distance along the grasp's approach axis (m).")
@click.option("--grasp-frame", "grasp_frame", default=None,
              help="Pose x,y,z,qx,qy,qz,qw of the grasp file's frame in the scene (default: the same frame).")
@click.option("--planner", default="RRTConnect", show_default=True, help="One of the 23 OMPL planners (thesis names).")
@click.option("--param", "param_items", multiple=True, help="Planner parameter NAME=VALUE (OMPL names; repeatable).")
@click.option("--time-limit", type=click.FloatRange(min=0.001), default=5.0, show_default=True, help="Seconds.")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True, help="Random seed (planner and IK).")
@click.option("--lvsf", "lvsf", type=click.FloatRange(min=1e-6, max=1.0), default=0.005, show_default=True,
              help="longest_valid_segment_fraction (motion check resolution, fraction of the space extent).")
@click.option("--no-simplify", is_flag=True, help="Keep the planner's raw path.")
@click.option("--queries", "queries_path", type=click.Path(), default=None,
              help="JSONL of start/goal pairs to plan in this process, one trajectory record per line in -o (.jsonl).")
@click.option("-o", "--output", type=click.Path(), required=True, help="Trajectory JSON (.jsonl with --queries).")
@click.option("--log", "log_path", type=click.Path(), default=None, help="MCAP log (Foxglove) of the scene and motion.")
def plan_motion(robot_ref, scene_ref, start_text, start_pose, goal_text, goal_pose, ik_samples, grasp_path, grasp_index,
                approach,
                grasp_frame, planner, param_items, time_limit, seed, lvsf, no_simplify, queries_path, output,
                log_path):
    """Plan a collision-free joint-space motion from start to goal and write it as JSON.

    Exit 3 (the JSON still written, status no_plan) when no plan is found in the time limit.
    With --queries, plan every line's start/goal pair in this process and exit 3 if any failed."""
    if queries_path is not None:
        if any(x is not None for x in (start_text, start_pose, goal_text, goal_pose, grasp_path, log_path)):
            raise click.UsageError("--queries takes the starts and goals from its file: no --start/--goal/--grasp/--log")
        return planning.queries.plan_queries(robot_ref, scene_ref, queries_path, output, planner=planner,
                                             params=_params(param_items), time_limit=time_limit, seed=seed, lvsf=lvsf,
                                             simplify=not no_simplify)
    if sum(x is not None for x in (goal_text, goal_pose, grasp_path)) > 1:
        raise click.UsageError("give at most one of --goal, --goal-pose, --grasp")
    if start_text is not None and start_pose is not None:
        raise click.UsageError("give at most one of --start, --start-pose")
    if Path(output).suffix.lower() != ".json":
        raise InputError(f"{output}: the trajectory output must be a .json file")
    planning.planners.check_planner(planner)
    robot = robots.robot.load_robot(robot_ref)
    scene = planning.scene.load_scene(scene_ref)
    mr = planning.motion_request
    grasp = None if grasp_path is None else mr.GraspGoal(
        grasp_path, grasp_index, approach, None if grasp_frame is None else parse_vector(grasp_frame, 7, "--grasp-frame"))
    params = _params(param_items)
    planned = mr.plan_request(
        robot, scene, start=parse_vector(start_text, robot.dof, "--start"), start_pose=_pose(start_pose, "--start-pose"),
        goal=parse_vector(goal_text, robot.dof, "--goal"), goal_pose=_pose(goal_pose, "--goal-pose"), grasp=grasp,
        planner=planner, params=params, time_limit=time_limit, seed=seed, lvsf=lvsf, simplify=not no_simplify,
        ik_samples=ik_samples, scene_file=str(scene_ref))
    doc = planned.doc
    planning.trajectory.write_trajectory(output, doc)
    if log_path is not None:
        planning.trajectory_log.write_trajectory_log(log_path, robot, scene, doc, planned.base, planned.goal_poses)
    if not planned.result.solved:
        raise NoResultError(f"{planner}: no plan ({doc['reason']}); wrote {output}")
    st = doc["stats"]
    click.echo(f"{planner}: {len(doc['waypoints'])} waypoints, path length {st['path_length']:.3f} rad, "
               f"solve {st.get('solve_time', 0):.3f} s -> {output}", err=True)
    return 0
