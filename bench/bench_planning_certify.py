"""Certified dense segment checks against checking every grid state, on the thesis's UR5 scenes:
30 seeded RRTConnect plans of B1 and B2 (Table 6.2's range 0.3125, 3 s), each planned with
`certify=True` and `certify=False` in turn in one run; CPU medians of the Python call, the whole
C++ call and its planning part, validity checks and path length, every solved path re-checked
state by state. The ratio previous / now is the number to read on a shared machine."""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from grasptool.planning.checker import make_checker  # noqa: E402
from grasptool.planning.planners import plan_motion, resolve_states  # noqa: E402
from grasptool.planning.scene import load_scene  # noqa: E402
from grasptool.robots.robot import load_robot, pose_to_matrix  # noqa: E402

RANGE = 0.3125   # Table 6.2
MODES = {"now": {}, "previous": {"certify": False}}


def compare(robot, name: str, runs: int, time_limit: float) -> dict:
    """`runs` seeds of one scene in both modes; medians per mode and their ratios."""
    scene = load_scene(name)
    pr = scene.problem(robot.name)
    base = pose_to_matrix(pr.base)
    chk = make_checker(robot, scene, base=base)
    start = resolve_states(robot, pr.start, chk, base=base, seed=0, max_solutions=1, what="start")
    goals = resolve_states(robot, pr.goal, chk, base=base, seed=1, reference=start[0], what="goal")
    rows = {mode: [] for mode in MODES}
    for seed in range(1, runs + 1):
        for mode, kwargs in MODES.items():
            c0 = time.thread_time()
            res = plan_motion(robot, scene, params={"range": RANGE}, time_limit=time_limit, seed=seed, start=start,
                              goal=goals, checker=chk, **kwargs)
            cpu = time.thread_time() - c0
            if res.solved:
                st = res.stats["stages"]
                rows[mode].append({"python_cpu_s": cpu, "call_cpu_s": st["call"]["cpu_seconds"],
                                   "solve_cpu_s": st["solve"]["cpu_seconds"], "checks": res.stats["checks_total"],
                                   "length": res.stats["length"], "valid": bool(chk.path_valid(res.path, 0.005))})
    out = {}
    for mode, rs in rows.items():
        out[mode] = {"solved": len(rs), "valid_state_by_state": sum(r["valid"] for r in rs)}
        for key in ("python_cpu_s", "call_cpu_s", "solve_cpu_s", "checks", "length"):
            out[mode][key] = float(np.median([r[key] for r in rs])) if rs else None
    if rows["now"] and rows["previous"]:
        out["ratio_previous_to_now_call_cpu"] = out["previous"]["call_cpu_s"] / out["now"]["call_cpu_s"]
        out["ratio_previous_to_now_python_cpu"] = out["previous"]["python_cpu_s"] / out["now"]["python_cpu_s"]
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="results/bench")
    ap.add_argument("--runs", type=int, default=30)
    ap.add_argument("--time-limit", type=float, default=3.0)
    args = ap.parse_args()
    robot = load_robot("ur5")
    report = {"load_average_before": os.getloadavg(), "cpus": os.cpu_count(), "runs": args.runs}
    for name in ("thesis_b1", "thesis_b2"):
        report[name] = r = compare(robot, name, args.runs, args.time_limit)
        for mode in MODES:
            m = r[mode]
            if m["solved"]:
                print(f"{name} {mode}: {m['solved']}/{args.runs} solved, {m['valid_state_by_state']} valid state by state; "
                      f"CPU medians: Python call {m['python_cpu_s'] * 1e3:.2f} ms, C++ call {m['call_cpu_s'] * 1e3:.2f} ms "
                      f"(planning {m['solve_cpu_s'] * 1e3:.2f}); {m['checks']:.0f} checks; path {m['length']:.2f} rad")
        if "ratio_previous_to_now_call_cpu" in r:
            print(f"{name}: previous / now, C++ call {r['ratio_previous_to_now_call_cpu']:.2f}x CPU, "
                  f"Python call {r['ratio_previous_to_now_python_cpu']:.2f}x CPU")
    report["load_average_after"] = os.getloadavg()
    print(f"load average {report['load_average_before'][0]:.1f} before, {report['load_average_after'][0]:.1f} after")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "planning_certify.json").write_text(json.dumps(report, indent=2) + "\n")


if __name__ == "__main__":
    main()
