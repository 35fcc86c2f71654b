"""Benchmark `execute`: wall time of one simulated trial in pybullet DIRECT mode with the full
protocol (30 s simulated hold + shakes), trials/s, the real-time factor, and the ratio to a
naive baseline measured in the same run (the same trial at pybullet's default solver settings,
50 iterations at 1/240 s). Target: one trial <= 2 s."""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import trimesh

from grasptool.grasping.types import Grasp, load_gripper
from grasptool.io.atomic import write_json
from grasptool.sim.execute import SimObject, execute_grasps
from grasptool.sim.protocol import load_object_physics, load_protocol

TARGET_S = 2.0
CASES = [  # (mesh, gripper, grasp)
    ("box", "robotiq_2f85", Grasp.from_axes([0, 0, 0.07], [1, 0, 0], [0, 0, -1], 0.05, 1.0)),
    ("cylinder", "franka_hand", Grasp.from_axes([0, 0, 0.075], [0, 1, 0], [1, 0, 0], 0.07, 1.0)),
    ("cylinder", "lacquey_fetch", Grasp.from_axes([0, 0, 0.12], [1, 0, 0], [0, 0, -1], 0.07, 1.0)),
]


def meshes(d: Path) -> dict:
    box = trimesh.creation.box([0.05, 0.05, 0.10])
    box.apply_translation([0, 0, 0.05])
    cyl = trimesh.creation.cylinder(radius=0.035, height=0.15, sections=48)
    cyl.apply_translation([0, 0, 0.075])
    out = {}
    for name, m in (("box", box), ("cylinder", cyl)):
        m.export(d / f"{name}.obj")
        out[name] = SimObject(mesh=d / f"{name}.obj", name=name)
    return out


def run(protocol, physics, objs, repeats: int) -> list[dict]:
    rows = []
    for mesh, grip, g in CASES:
        times, cpu, trial = [], [], None
        for _ in range(repeats):
            c0 = time.process_time()
            s = execute_grasps([g], objs[mesh], load_gripper(grip), protocol, physics)
            cpu.append(time.process_time() - c0)  # CPU time: robust to other load on a shared machine
            trial = s.trials[0]
            times.append(trial.wall_time)
        med = statistics.median(times)
        rows.append({"object": mesh, "gripper": grip, "success": trial.success, "reason": trial.reason,
                     "sim_time_s": round(trial.sim_time, 3), "wall_s": round(med, 4),
                     "cpu_s": round(statistics.median(cpu), 4),
                     "trials_per_s": round(1.0 / med, 3), "real_time_factor": round(trial.sim_time / med, 1)})
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="results/bench")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    physics = load_object_physics()
    ours = load_protocol()
    naive = ours.model_copy(update={"solver_iterations": 50, "time_step": 1.0 / 240.0})
    with tempfile.TemporaryDirectory() as d:
        objs = meshes(Path(d))
        fast = run(ours, physics, objs, args.repeats)
        slow = run(naive, physics, objs, 1)
    for f, s in zip(fast, slow):
        f["baseline_wall_s"] = s["wall_s"]
        f["speedup_vs_default_solver"] = round(s["wall_s"] / f["wall_s"], 2)
        f["ratio_to_target"] = round(f["wall_s"] / TARGET_S, 3)
    worst = max(r["wall_s"] for r in fast)
    doc = {"benchmark": "sim", "protocol": {"time_step": ours.time_step, "solver_iterations": ours.solver_iterations,
                                            "hold_time": ours.hold_time},
           "target_s": TARGET_S, "worst_trial_s": worst, "meets_target": worst <= TARGET_S, "cases": fast}
    write_json(Path(args.out) / "sim.json", doc)
    for r in fast:
        print(f"{r['object']:9s} {r['gripper']:14s} {r['wall_s']:.3f} s/trial wall, {r['cpu_s']:.3f} s CPU ({r['trials_per_s']:.2f} trials/s, "
              f"{r['real_time_factor']}x real time, {r['speedup_vs_default_solver']}x vs pybullet defaults: 1/240 s, 50 iterations) "
              f"success={r['success']}")
    print(f"worst trial {worst:.3f} s (target {TARGET_S} s)")


if __name__ == "__main__":
    main()
