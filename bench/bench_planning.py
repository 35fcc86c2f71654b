"""Benchmark motion planning: validity checks per second of the C++ sphere checker against the
Python-callable pybullet checker (the same states), and RRTConnect's median planning time on the
UR5 scenes of thesis benchmarks 1 and 2, as a ratio to the thesis's MoveIt times (Table 6.3/6.4:
0.09-0.11 s for RRTConnect). VAMP is not built here (see the note in the output)."""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np

from grasptool.planning.checker import make_checker
from grasptool.planning.planners import plan_motion, resolve_states
from grasptool.planning.pybullet_check import PybulletChecker
from grasptool.planning.scene import load_scene
from grasptool.robots.robot import load_robot, pose_to_matrix

# Table 6.3 (B1) and 6.4 (B2), RRTConnect mean time (s) at the 3 s and 10 s limits
THESIS_RRTCONNECT = {"thesis_b1": (0.11, 0.09), "thesis_b2": (0.09, 0.06)}
TARGET_SPEEDUP = 10.0
VAMP_NOTE = ("vamp-planner 0.6.4 is a source distribution whose CMake downloads CPM.cmake, nigh, pdqsort, "
             "SIMDxorshift and nanobind at build time; without network access it does not build here, "
             "so no VAMP ratio is reported")


def checks_per_second(robot, scene, n: int, n_py: int, seed: int = 0) -> dict:
    base = pose_to_matrix(scene.problem(robot.name).base)
    chk = make_checker(robot, scene, base=base)
    pb = PybulletChecker(robot, scene, base=base)
    q = np.random.default_rng(seed).uniform(robot.lower, robot.upper, size=(n, robot.dof))
    c0 = time.process_time()
    secs, valid, _ = chk.timed_checks(q)       # C++ loop: the planner's cost per check
    cpu = time.process_time() - c0
    t = time.perf_counter()
    chk.check_many(q)                          # one Python call for all states
    batch = time.perf_counter() - t
    t = time.perf_counter()
    for x in q[:n_py]:                         # one Python call per state
        chk.is_valid(x)
    per_call = time.perf_counter() - t
    t, c0 = time.perf_counter(), time.process_time()
    for x in q[:n_py]:
        pb.is_valid(x)
    py, py_cpu = time.perf_counter() - t, time.process_time() - c0
    pb.close()
    return {"states": n, "valid_fraction": valid / n, "cpp_checks_per_s": n / secs, "cpp_checks_per_cpu_s": n / cpu,
            "pybullet_checks_per_cpu_s": n_py / py_cpu, "ratio_cpu": (n / cpu) / (n_py / py_cpu),
            "cpp_batch_checks_per_s": n / batch, "cpp_python_call_checks_per_s": n_py / per_call,
            "pybullet_checks_per_s": n_py / py, "ratio_cpp_to_pybullet": (n / secs) / (n_py / py)}


def rrtconnect_times(robot, scene, runs: int, time_limit: float) -> dict:
    base = pose_to_matrix(scene.problem(robot.name).base)
    pr = scene.problem(robot.name)
    chk = make_checker(robot, scene, base=base)
    start = resolve_states(robot, pr.start, chk, base=base, seed=0, max_solutions=1, what="start")
    goals = resolve_states(robot, pr.goal, chk, base=base, seed=1, reference=start[0], what="goal")
    times, cpu, solved, lengths = [], [], 0, []
    for k in range(runs):
        c0 = time.process_time()
        res = plan_motion(robot, scene, planner="RRTConnect", params={"range": 0.3125}, time_limit=time_limit,
                          seed=k + 1, start=start, goal=goals, checker=chk)
        c1 = time.process_time() - c0
        if res.solved:
            solved += 1
            cpu.append(c1)
            times.append(res.stats["solve_time"] + res.stats["simplify_time"])
            lengths.append(res.stats["length"])
    return {"runs": runs, "solved": solved, "median_s": statistics.median(times) if times else None,
            "mean_s": statistics.fmean(times) if times else None,
            "median_cpu_s": statistics.median(cpu) if cpu else None,
            "median_length": statistics.median(lengths) if lengths else None}


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="results/bench")
    ap.add_argument("--runs", type=int, default=30)
    ap.add_argument("--states", type=int, default=200_000)
    ap.add_argument("--python-states", type=int, default=2_000)
    args = ap.parse_args()
    robot = load_robot("ur5")
    import os

    report = {"checker": {}, "rrtconnect": {}, "vamp": VAMP_NOTE, "target_speedup": TARGET_SPEEDUP,
              "load_average": os.getloadavg(), "cpus": os.cpu_count(),
              "note": "wall-clock rates shrink when the machine is shared; CPU-time rates are given beside them"}
    for name in ("thesis_b1", "thesis_b2"):
        scene = load_scene(name)
        report["checker"][name] = checks_per_second(robot, scene, args.states, args.python_states)
        r = rrtconnect_times(robot, scene, args.runs, 3.0)
        lo, hi = min(THESIS_RRTCONNECT[name]), max(THESIS_RRTCONNECT[name])
        if r["median_s"]:
            r["thesis_s"] = [lo, hi]
            r["speedup_vs_thesis"] = [lo / r["median_s"], hi / r["median_s"]]
            r["speedup_vs_thesis_cpu"] = [lo / r["median_cpu_s"], hi / r["median_cpu_s"]]
            r["meets_target"] = lo / r["median_s"] >= TARGET_SPEEDUP
        report["rrtconnect"][name] = r
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "planning.json").write_text(json.dumps(report, indent=2) + "\n")
    for name, c in report["checker"].items():
        print(f"{name}: C++ checker {c['cpp_checks_per_s']:,.0f} checks/s (batch from Python "
              f"{c['cpp_batch_checks_per_s']:,.0f}/s, per Python call {c['cpp_python_call_checks_per_s']:,.0f}/s); "
              f"pybullet {c['pybullet_checks_per_s']:,.0f}/s -> {c['ratio_cpp_to_pybullet']:.0f}x; per CPU second "
              f"{c['cpp_checks_per_cpu_s']:,.0f} vs {c['pybullet_checks_per_cpu_s']:,.0f} -> {c['ratio_cpu']:.0f}x")
    for name, r in report["rrtconnect"].items():
        if r["median_s"] is None:
            print(f"{name}: RRTConnect solved none of {r['runs']} runs")
            continue
        print(f"{name}: RRTConnect median {r['median_s'] * 1e3:.1f} ms ({r['solved']}/{r['runs']} solved); thesis "
              f"{r['thesis_s'][0]:.2f}-{r['thesis_s'][1]:.2f} s -> {r['speedup_vs_thesis'][0]:.0f}-"
              f"{r['speedup_vs_thesis'][1]:.0f}x faster (target {TARGET_SPEEDUP:.0f}x); median CPU time "
              f"{r['median_cpu_s'] * 1e3:.1f} ms -> {r['speedup_vs_thesis_cpu'][0]:.0f}-{r['speedup_vs_thesis_cpu'][1]:.0f}x")
    print(f"load average {report['load_average'][0]:.1f} on {report['cpus']} CPUs")
    print(f"VAMP: {VAMP_NOTE}")


if __name__ == "__main__":
    main()
