"""`grasptool execute`: run grasps of a grasp JSON in pybullet and report whether they held."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import click

from grasptool import io, robots, sim  # lazy packages: pybullet and the planner load when first used
from grasptool.commands.common import grasp_types, top_k_option
from grasptool.config import validate
from grasptool.errors import InputError, NoResultError
from grasptool.io.atomic import write_json


ARM_UNAVAILABLE = "arm mode needs grasptool.planning (not available)"


@click.command("execute")
@click.argument("grasps_json", type=click.Path(dir_okay=False))
@click.option("--object", "object_path", required=True, type=click.Path(),
              help="The object: a mesh (its frame = the grasps' frame) or a cloud's ground-truth sidecar.")
@click.option("--gripper", "gripper_name", default=None,
              help="Gripper config name or YAML (default: the gripper stored in the grasp JSON).")
@click.option("--robot", default="ur5", show_default=True, help="Arm for --mode arm.")
@click.option("--mode", type=click.Choice(["floating", "arm"]), default="floating", show_default=True,
              help="floating: the gripper alone moves; arm: the robot reaches the pre-grasp first.")
@top_k_option("top_k", help="Execute only the K best grasps (default: all).")
@click.option("--protocol", "protocol_path", type=click.Path(dir_okay=False), default=None,
              help="Protocol YAML (default configs/sim/protocol.yaml).")
@click.option("--physics", "physics_path", type=click.Path(dir_okay=False), default=None,
              help="Object physics YAML (default configs/sim/object.yaml).")
@click.option("--hold", "hold_time", type=click.FloatRange(min=0), default=None,
              help="Override the protocol's hold time (simulated seconds).")
@click.option("--seed", type=int, default=None, help="Override the protocol's noise seed.")
@click.option("--gui", is_flag=True, help="Open the pybullet window and run in real time.")
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False), help="Result JSON to write.")
@click.option("--log", "log_path", type=click.Path(dir_okay=False), default=None,
              help="MCAP log of the object and gripper poses (Foxglove).")
@click.option("--video", "video_path", type=click.Path(dir_okay=False), default=None,
              help="MP4 of the trials (needs imageio-ffmpeg).")
def execute(grasps_json, object_path, gripper_name, robot, mode, top_k, protocol_path, physics_path,
            hold_time, seed, gui, output, log_path, video_path):
    """Execute the grasps of GRASPS_JSON on the object in pybullet (DIRECT unless --gui): pre-grasp,
    approach, close with the gripper's force limit, lift, hold, shake. Writes every trial with
    "success" and its failure reason. --mode arm: the robot reaches the pre-grasp along an OMPL
    plan and carries the gripper through the rest. Exit 0 if a grasp held, 3 if none did."""
    robot_model = None
    if mode == "arm":
        if importlib.util.find_spec("grasptool.planning.planners") is None:  # the arm needs the planner
            raise InputError(ARM_UNAVAILABLE)
        robot_model = robots.robot.load_robot(robot)
    doc, grasps = io.grasps.read_grasps(grasps_json)
    if gripper_name:
        gripper = grasp_types.load_gripper(gripper_name)
    elif doc.get("gripper"):
        gripper = validate(grasp_types.Gripper, doc["gripper"], f"{grasps_json}: gripper")
    else:
        raise InputError(f"{grasps_json}: no gripper stored; give --gripper")
    protocol = sim.protocol.load_protocol(protocol_path, {"hold_time": hold_time, "seed": seed})
    physics = sim.protocol.load_object_physics(physics_path)
    obj = sim.scene.sim_object(object_path)
    if top_k:
        grasps = grasps[:top_k]
    recorder = sim.recording.Recorder(log_path, video_path, gripper) if (log_path or video_path) else None
    summary = sim.execute.execute_grasps(grasps, obj, gripper, protocol, physics, gui=gui,
                             frame_callback=recorder.frame if recorder else None,
                             frame_period=recorder.period if recorder else 0.1, robot=robot_model)
    result = sim.report.execution_document(summary, grasps_path=Path(grasps_json), obj=obj, gripper=gripper,
                                protocol=protocol, physics=physics, mode=mode, algorithm=doc.get("algorithm"),
                                robot=robot_model.name if robot_model else None)
    write_json(output, result)
    if recorder:
        recorder.finish()
    s = result["summary"]
    click.echo(f"{s['n_success']}/{s['n_trials']} grasps held ({s['trials_per_s']:.2f} trials/s) -> {output}",
               err=True)
    if not grasps:
        raise NoResultError(f"{grasps_json}: no grasps to execute (status {doc.get('status')!r})")
    if s["n_success"] == 0:
        raise NoResultError(f"none of the {s['n_trials']} grasps held")
    return 0
