"""Benchmark motion planning: validity checks per second of the C++ sphere checker against the
Python-callable pybullet checker (the same states), and RRTConnect's time on the UR5 scenes of
thesis benchmarks 1 and 2 (Table 6.2's range 0.3125, longest valid segment fraction 0.005) as a
ratio to the thesis's MoveIt times (Table 6.3/6.4), with where the time goes; the side-by-side UR5
problem (two slots and a pillar) planned as now and as before in the same run (their ratio); and
plans per second through one in-process `Planner` against one CLI process per plan. Every solved
path is also checked by pybullet. VAMP runs beside ours only where `vamp` is importable."""

from __future__ import annotations

import os

# numpy's BLAS threads spin while idle; on a small shared machine they take CPU from the planner.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from grasptool.planning.checker import make_checker  # noqa: E402
from grasptool.planning.planners import plan_motion, resolve_states  # noqa: E402
from grasptool.planning.pybullet_check import PybulletChecker, densify  # noqa: E402
from grasptool.planning.scene import load_scene  # noqa: E402
from grasptool.robots.robot import load_robot, pose_to_matrix  # noqa: E402

# Table 6.3 (B1) and 6.4 (B2), RRTConnect mean time (s) at the 3 s and 10 s limits
THESIS_RRTCONNECT = {"thesis_b1": (0.11, 0.09), "thesis_b2": (0.09, 0.06)}
TARGET_SPEEDUP = 10.0
RANGE = 0.3125               # Table 6.2
LVSF = 0.005                 # longest valid segment fraction (planning resolution)
PYBULLET_STEP = 0.01         # joint step (rad) of the independent pybullet path check
STAGES = ("setup", "solve", "reduce_vertices", "shortcut", "final_check", "final_check_raw", "call")


def checks_per_second(robot, scene, n: int, n_py: int, seed: int = 0) -> dict:
    """C++ checks/s (wall and CPU, on random states and on the free ones among them, which cost
    the most: nothing stops the test early) against pybullet's on the first n_py states."""
    base = pose_to_matrix(scene.problem(robot.name).base)
    chk = make_checker(robot, scene, base=base)
    pb = PybulletChecker(robot, scene, base=base)
    q = np.random.default_rng(seed).uniform(robot.lower, robot.upper, size=(n, robot.dof))
    secs, valid, cpu = chk.timed_checks(q)     # C++ loop: the planner's cost per check
    free = q[chk.check_many(q)]
    free_secs, _, free_cpu = chk.timed_checks(free)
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
            "cpp_free_checks_per_s": len(free) / free_secs, "cpp_free_checks_per_cpu_s": len(free) / free_cpu,
            "pybullet_states": n_py, "pybullet_checks_per_s": n_py / py, "pybullet_checks_per_cpu_s": n_py / py_cpu,
            "ratio_cpp_to_pybullet": (n / secs) / (n_py / py), "ratio_cpu": (n / cpu) / (n_py / py_cpu),
            "cpp_batch_checks_per_s": n / batch, "cpp_python_call_checks_per_s": n_py / per_call,
            "spheres": chk.num_spheres, "sphere_groups": chk.num_groups}


def project(kind: str, pose: np.ndarray, size, p: np.ndarray) -> np.ndarray:
    """The point of a solid box / cylinder (axis local z) / sphere closest to p."""
    local = pose[:3, :3].T @ (p - pose[:3, 3])
    if kind == "box":
        local = np.clip(local, -np.asarray(size) / 2, np.asarray(size) / 2)
    elif kind == "cylinder":
        radius, length = size
        local[2] = np.clip(local[2], -length / 2, length / 2)
        rho = np.hypot(local[0], local[1])
        if rho > radius:
            local[:2] *= radius / rho
    else:
        n = np.linalg.norm(local)
        if n > size[0]:
            local *= size[0] / n
    return pose[:3, :3] @ local + pose[:3, 3]


def convex_distance(a, b, iters: int = 3000) -> float:
    """Distance between two convex solids (kind, pose, size) by alternating projections, which
    converge to the closest pair (0 when they overlap)."""
    p = a[1][:3, 3].copy()
    for _ in range(iters):
        q = project(*b, p)
        p_new = project(*a, q)
        if np.linalg.norm(p_new - p) < 1e-12:
            break
        p = p_new
    return float(np.linalg.norm(project(*b, p) - p))


def exact_clearance(robot, scene, base, q) -> float:
    """Smallest distance between the robot's own collision primitives (the cylinders and boxes
    the spheres cover, not the spheres) of the moving links and the scene's obstacles."""
    frames = robot.forward(q, base)
    shapes = [(p.kind, frames[i] @ p.origin, p.size) for i, prims in enumerate(robot.model.collision)
              if _moves(robot, i) for p in prims]
    obstacles = [(o.type, o.matrix, o.size if o.type == "box" else (o.radius, o.length) if o.type == "cylinder"
                  else (o.radius,)) for o in scene.obstacles]
    return min(convex_distance(a, b) for a in shapes for b in obstacles)


def _moves(robot, i: int) -> bool:
    """Whether link i moves with a joint (fixed links stand on the scene and are not checked)."""
    while i >= 0:
        if robot.model.q_index[i] >= 0:
            return True
        i = robot.model.parents[i]
    return False


def pybullet_verdict(pb, path, robot, scene, base) -> dict:
    """pybullet's check of a path at PYBULLET_STEP; for a path it rejects, its deepest penetration
    and the exact clearance of the robot's primitives at that state."""
    ok, where = pb.path_valid(path, step=PYBULLET_STEP)
    if ok:
        return {"ok": True}
    pts = densify(np.asarray(path, float), PYBULLET_STEP)
    d = [min(pb.distances(q, margin=0.01)) for q in pts]
    k = int(np.argmin(d))
    return {"ok": False, "first_bad_sample": where, "deepest_m": d[k],
            "exact_clearance_there_m": exact_clearance(robot, scene, base, pts[k])}


def percentiles(xs) -> dict:
    a = np.asarray(xs, float)
    if len(a) == 0:
        return {}
    return {"median": float(np.median(a)), "p10": float(np.percentile(a, 10)), "p25": float(np.percentile(a, 25)),
            "p75": float(np.percentile(a, 75)), "p90": float(np.percentile(a, 90)), "max": float(a.max()),
            "mean": float(a.mean())}


def rrtconnect_runs(robot, scene, runs: int, time_limit: float) -> dict:
    """`runs` seeded RRTConnect plans of the scene's problem, timed per stage (the C++ call's own
    clock) and as the Python call around it; every solved path re-checked by pybullet."""
    base = pose_to_matrix(scene.problem(robot.name).base)
    pr = scene.problem(robot.name)
    chk = make_checker(robot, scene, base=base)
    pb = PybulletChecker(robot, scene, base=base)
    start = resolve_states(robot, pr.start, chk, base=base, seed=0, max_solutions=1, what="start")
    goals = resolve_states(robot, pr.goal, chk, base=base, seed=1, reference=start[0], what="goal")
    rows = []
    for k in range(runs):
        t, c0 = time.perf_counter(), time.process_time()
        res = plan_motion(robot, scene, planner="RRTConnect", params={"range": RANGE}, time_limit=time_limit,
                          seed=k + 1, start=start, goal=goals, checker=chk, longest_valid_segment_fraction=LVSF)
        wall, cpu = time.perf_counter() - t, time.process_time() - c0
        st = res.stats
        stages = st.get("stages", {})
        row = {"seed": k + 1, "solved": res.solved, "simplified": bool(st.get("simplified")),
               "python_wall_s": wall, "python_cpu_s": cpu, "solve_s": st.get("solve_time", 0.0),
               "simplify_s": st.get("simplify_time", 0.0), "length": st.get("length"),
               "raw_length": st.get("raw_length"), "raw_states": st.get("raw_states"), "states": len(res.path),
               "stages": stages}
        if res.solved:
            row["pybullet"] = pybullet_verdict(pb, res.path, robot, scene, base)
        rows.append(row)
    pb.close()
    solved = [r for r in rows if r["solved"]]

    def stage(r, name, key="seconds"):
        return r["stages"].get(name, {}).get(key, 0)

    out = {"runs": runs, "solved": len(solved), "simplified": sum(r["simplified"] for r in solved),
           "pybullet_ok": sum(r["pybullet"]["ok"] for r in solved),
           "pybullet_rejections": [{"seed": r["seed"], **r["pybullet"]} for r in solved if not r["pybullet"]["ok"]],
           # the headline: the whole C++ call (setup, plan, simplify, dense check, conversion)
           "call_s": percentiles([stage(r, "call") for r in solved]),
           "solve_plus_simplify_s": percentiles([r["solve_s"] + r["simplify_s"] for r in solved]),
           "python_wall_s": percentiles([r["python_wall_s"] for r in solved]),
           "python_cpu_s": percentiles([r["python_cpu_s"] for r in solved]),
           "median_length": float(np.median([r["length"] for r in solved])) if solved else None,
           "median_raw_length": float(np.median([r["raw_length"] for r in solved])) if solved else None,
           "breakdown_median_ms": {s: 1e3 * float(np.median([stage(r, s) for r in solved])) for s in STAGES}
           if solved else {},
           "breakdown_median_checks": {s: int(np.median([stage(r, s, "checks") for r in solved])) for s in STAGES}
           if solved else {},
           "python_overhead_median_ms": 1e3 * float(np.median([r["python_wall_s"] - stage(r, "call") for r in solved]))
           if solved else None,
           "per_run": rows}
    return out


def side_by_side(robot, runs: int, time_limit: float = 1.0) -> dict:
    """RRTConnect (OMPL's default range) on the side-by-side UR5 problem, `runs` seeds, each
    planned three times in turn: as now (dense segment checks certify stretches at once, the
    simplifier's shortcuts certified whole and not checked again), as previously (every dense grid
    state checked one by one: the simplifier the even ones, the final check the odd ones) and as
    before that (the baseline: OMPL's checks at twice the dense step, then every segment again).
    Every returned path is re-checked state by state and by pybullet."""
    scene = load_scene("side_by_side")
    base = pose_to_matrix(scene.problem(robot.name).base)
    pr = scene.problem(robot.name)
    chk = make_checker(robot, scene, base=base)
    pb = PybulletChecker(robot, scene, base=base)
    start, goal = np.asarray(pr.start.joints, float), np.asarray([pr.goal.joints], float)
    out = {}
    modes = {"now": {}, "previous": {"certify": False}, "baseline": {"dense_shortcuts": False, "certify": False}}
    rows = {mode: [] for mode in modes}
    for seed in range(runs):
        for mode, kwargs in modes.items():
            t, c0 = time.perf_counter(), time.thread_time()
            res = plan_motion(robot, scene, planner="RRTConnect", time_limit=time_limit, seed=seed, start=start,
                              goal=goal, checker=chk, **kwargs)
            wall, cpu = time.perf_counter() - t, time.thread_time() - c0
            call = res.stats.get("stages", {}).get("call", {})
            row = {"seed": seed, "solved": res.solved, "python_wall_s": wall, "python_cpu_s": cpu,
                   "call_s": call.get("seconds"), "call_cpu_s": call.get("cpu_seconds"),
                   "checks": res.stats.get("checks_total"), "simplified": res.stats.get("simplified"),
                   "length": res.stats.get("length"), "path": res.path.tolist() if res.solved else None,
                   "stages": res.stats.get("stages", {})}
            if res.solved:
                row["dense_ok"] = bool(chk.path_valid(res.path, 0.005))
                row["pybullet_ok"] = bool(pb.path_valid(res.path, step=PYBULLET_STEP)[0])
            rows[mode].append(row)
    pb.close()
    for mode, rs in rows.items():
        ok = [r for r in rs if r["solved"]]
        paths = {json.dumps(r["path"]) for r in ok}
        out[mode] = {"runs": len(rs), "solved": len(ok), "dense_ok": sum(r["dense_ok"] for r in ok),
                     "pybullet_ok": sum(r["pybullet_ok"] for r in ok), "distinct_paths": len(paths),
                     "simplified": sum(bool(r["simplified"]) for r in ok),
                     "call_s": percentiles([r["call_s"] for r in ok]),
                     "call_cpu_s": percentiles([r["call_cpu_s"] for r in ok]),
                     "python_wall_s": percentiles([r["python_wall_s"] for r in ok]),
                     "python_cpu_s": percentiles([r["python_cpu_s"] for r in ok]),
                     "checks_median": float(np.median([r["checks"] for r in ok])) if ok else None,
                     "length_median": float(np.median([r["length"] for r in ok])) if ok else None,
                     "stages_cpu_median_ms": {s: 1e3 * float(np.median([r["stages"].get(s, {}).get("cpu_seconds", 0)
                                                                         for r in ok])) for s in STAGES} if ok else {}}
    same01 = rows["now"][0]["path"] == rows["now"][1]["path"] if runs > 1 else None
    out["seeds_0_and_1_same_path"] = same01
    for other in ("previous", "baseline"):
        if out["now"]["call_cpu_s"] and out[other]["call_cpu_s"]:
            for key, field in (("call_cpu", "call_cpu_s"), ("call_wall", "call_s"), ("python_cpu", "python_cpu_s")):
                out[f"ratio_{other}_to_now_{key}"] = out[other][field]["median"] / out["now"][field]["median"]
    return out


def batched(robot, plans: int, processes: int) -> dict:
    """Plans per second on the smoke scene: `plans` RRTConnect plans through one `Planner`
    (the checker kept), against `processes` separate `grasptool plan-motion` processes (the
    baseline: what a script calling the CLI per plan pays)."""
    import subprocess
    import sys
    import tempfile

    from grasptool.planning import Planner

    session = Planner(robot, "smoke")
    t, c0 = time.perf_counter(), time.process_time()
    solved = sum(session.plan(seed=k, time_limit=1.0).solved for k in range(plans))
    wall, cpu = time.perf_counter() - t, time.process_time() - c0
    exe = Path(sys.executable).with_name("grasptool")
    with tempfile.TemporaryDirectory() as d:
        t = time.perf_counter()
        for k in range(processes):
            subprocess.run([str(exe), "plan-motion", "--scene", "smoke", "--seed", str(k), "-o", f"{d}/t{k}.json"],
                           check=True, capture_output=True)
        cli = (time.perf_counter() - t) / processes
    return {"plans": plans, "solved": solved, "plans_per_s": plans / wall, "plans_per_cpu_s": plans / cpu,
            "cli_processes": processes, "cli_s_per_plan": cli, "ratio_vs_cli": cli / (wall / plans)}


def vamp_note() -> str:
    try:
        import vamp  # noqa: F401
    except ImportError:
        return ("vamp is not importable here (vamp-planner builds offline only from locally supplied sources), "
                "so no VAMP run is beside ours")
    return f"vamp {getattr(vamp, '__version__', '')} is importable: its RRTConnect runs beside ours (side_by_side)"


def _position(pose) -> np.ndarray:
    """The position of VAMP's end effector pose (a 4x4 matrix in 0.6.4; (xyz, quaternion) in its docs)."""
    a = np.asarray(pose, dtype=object if isinstance(pose, tuple) else float)
    return np.asarray(pose, float)[:3, 3] if a.shape == (4, 4) else np.asarray(pose[0], float)


def _vamp_frame(robot, base: np.ndarray, vamp_ur5) -> tuple[np.ndarray, float, float]:
    """The rigid transform from our world to VAMP's UR5 world, fitted (Kabsch) on the end
    effector positions of 40 seeded joint vectors, with the one free parameter the end effector's
    offset d along our tool z axis (VAMP's end effector is its gripper's frame, ours the tcp).
    Returns (4x4, d, worst residual in m): a residual under a millimetre means the two models use
    the same joint values for the same arm pose."""
    q = np.random.default_rng(0).uniform(-np.pi, np.pi, size=(40, robot.dof))
    ours = np.array([robot.tool_pose(x, base) for x in q])
    theirs = np.array([_position(vamp_ur5.eefk(x.tolist())) for x in q])
    best = None
    for d in np.linspace(-0.3, 0.3, 601):
        p = ours[:, :3, 3] + d * ours[:, :3, 2]
        pc, tc = p.mean(0), theirs.mean(0)
        u, _, vt = np.linalg.svd((p - pc).T @ (theirs - tc))
        r = (u @ np.diag([1, 1, np.sign(np.linalg.det(u @ vt))]) @ vt).T
        err = np.linalg.norm((p - pc) @ r.T + tc - theirs, axis=1).max()
        if best is None or err < best[2]:
            t = np.eye(4)
            t[:3, :3], t[:3, 3] = r, tc - r @ pc
            best = (t, float(d), float(err))
    return best


def vamp_side_by_side(robot, runs: int) -> dict:
    """VAMP's RRTConnect with its simplifier on the side-by-side problem in VAMP's own UR5 model
    (its spheres, its checks every 1/32 rad), the scene moved into VAMP's base frame: `runs`
    seeds (its Halton sampler skipped ahead by 1000 samples per seed). Timed by VAMP's own clocks
    and as the whole Python call (planning + simplification); every simplified path checked by
    VAMP itself and by our state-by-state dense check."""
    import vamp
    from scipy.spatial.transform import Rotation

    scene = load_scene("side_by_side")
    pr = scene.problem(robot.name)
    base = pose_to_matrix(pr.base)
    chk = make_checker(robot, scene, base=base)
    frame, tool_offset, residual = _vamp_frame(robot, base, vamp.ur5)
    out = {"frame_fit_residual_m": residual, "tool_offset_m": tool_offset}
    if residual > 1e-3:
        out["note"] = "VAMP's UR5 does not take our joint values to the same poses: not compared"
        return out
    env = vamp.Environment()
    # VAMP tests every sphere, its base's too (radius 0.08 m at the base origin), where ours skips
    # links that never move: the table the arm stands on is lowered by that radius for VAMP.
    base_sphere = 0.081
    out["table_lowered_m"] = 0.0
    for o in scene.obstacles:
        m = frame @ o.matrix
        if o.type == "box" and abs(o.matrix[2, 3] + o.size[2] / 2 - base[2, 3]) < 0.01:
            m = m.copy()
            m[2, 3] -= base_sphere
            out["table_lowered_m"] = base_sphere
        euler = Rotation.from_matrix(m[:3, :3]).as_euler("xyz").tolist()   # R = Rz Ry Rx, VAMP's order
        if o.type == "box":
            env.add_cuboid(vamp.Cuboid(m[:3, 3].tolist(), euler, (np.asarray(o.size) / 2).tolist()))
        elif o.type == "cylinder":   # VAMP has capsules: the cylinder with half-sphere caps (5 cm longer here)
            env.add_capsule(vamp.Cylinder(m[:3, 3].tolist(), euler, float(o.radius), float(o.length)))
        else:
            env.add_sphere(vamp.Sphere(m[:3, 3].tolist(), float(o.radius)))
    module, plan, plan_settings, simp_settings = vamp.configure_robot_and_planner_with_kwargs("ur5", "rrtc")
    start, goal = list(map(float, pr.start.joints)), list(map(float, pr.goal.joints))
    out["start_goal_valid_in_vamp"] = [bool(module.validate(start, env)), bool(module.validate(goal, env))]
    rows = []
    for seed in range(runs):
        sampler = module.halton()
        sampler.skip(1000 * seed)
        t, c0 = time.perf_counter(), time.thread_time()
        res = plan(start, goal, env, plan_settings, sampler)
        simple = module.simplify(res.path, env, simp_settings, sampler) if res.solved else None
        wall, cpu = time.perf_counter() - t, time.thread_time() - c0
        row = {"seed": seed, "solved": bool(res.solved), "python_wall_s": wall, "python_cpu_s": cpu,
               "planning_s": res.nanoseconds * 1e-9}
        if simple is not None:
            path = np.asarray(simple.path.numpy(), float)
            row.update(simplify_s=simple.nanoseconds * 1e-9, states=len(path),
                       vamp_valid=bool(simple.path.validate(env)), our_dense_valid=bool(chk.path_valid(path, 0.005)),
                       path=path.tolist())
        rows.append(row)
    ok = [r for r in rows if r["solved"]]
    out.update({"runs": runs, "solved": len(ok), "vamp_valid": sum(r["vamp_valid"] for r in ok),
                "our_dense_valid": sum(r["our_dense_valid"] for r in ok),
                "distinct_paths": len({json.dumps(r["path"]) for r in ok}),
                "planning_s": percentiles([r["planning_s"] for r in ok]),
                "planning_plus_simplify_s": percentiles([r["planning_s"] + r["simplify_s"] for r in ok]),
                "python_wall_s": percentiles([r["python_wall_s"] for r in ok]),
                "python_cpu_s": percentiles([r["python_cpu_s"] for r in ok])})
    return out


def ratios(name: str, r: dict) -> None:
    if not r["call_s"]:
        return
    lo, hi = min(THESIS_RRTCONNECT[name]), max(THESIS_RRTCONNECT[name])
    med, cpu = r["call_s"]["median"], r["python_cpu_s"]["median"]
    r["thesis_s"] = [lo, hi]
    r["speedup_vs_thesis"] = [lo / med, hi / med]
    r["speedup_vs_thesis_python_cpu"] = [lo / cpu, hi / cpu]
    r["meets_target"] = lo / med >= TARGET_SPEEDUP   # against the thesis's faster time


def report_lines(report: dict) -> list[str]:
    lines = []
    for name, c in report["checker"].items():
        lines.append(f"{name}: C++ checker {c['cpp_checks_per_s']:,.0f} checks/s on random states "
                     f"({c['cpp_checks_per_cpu_s']:,.0f} per CPU s; free states {c['cpp_free_checks_per_s']:,.0f}/s), "
                     f"pybullet {c['pybullet_checks_per_s']:,.0f}/s -> {c['ratio_cpp_to_pybullet']:.0f}x "
                     f"(per CPU s {c['ratio_cpu']:.0f}x); from Python: batch {c['cpp_batch_checks_per_s']:,.0f}/s, "
                     f"one call per state {c['cpp_python_call_checks_per_s']:,.0f}/s")
    for name, r in report["rrtconnect"].items():
        if not r["call_s"]:
            lines.append(f"{name}: RRTConnect solved none of {r['runs']} runs")
            continue
        c, b, k = r["call_s"], r["breakdown_median_ms"], r["breakdown_median_checks"]
        lines.append(
            f"{name}: RRTConnect {r['solved']}/{r['runs']} solved ({r['simplified']} simplified, pybullet accepts "
            f"{r['pybullet_ok']}); whole call median {c['median'] * 1e3:.1f} ms (p10 {c['p10'] * 1e3:.1f}, p25 "
            f"{c['p25'] * 1e3:.1f}, p75 {c['p75'] * 1e3:.1f}, p90 {c['p90'] * 1e3:.1f}, max {c['max'] * 1e3:.1f}); "
            f"thesis {r['thesis_s'][0]:.2f}-{r['thesis_s'][1]:.2f} s -> {r['speedup_vs_thesis'][0]:.0f}-"
            f"{r['speedup_vs_thesis'][1]:.0f}x faster (target {TARGET_SPEEDUP:.0f}x: "
            f"{'met' if r['meets_target'] else 'NOT met'})")
        lines.append(
            f"    median ms (checks): setup {b['setup']:.2f} ({k['setup']}), plan {b['solve']:.2f} ({k['solve']}), "
            f"simplify: reduce vertices {b['reduce_vertices']:.2f} ({k['reduce_vertices']}) + shortcuts "
            f"{b['shortcut']:.2f} ({k['shortcut']}), dense final check {b['final_check']:.2f} ({k['final_check']}); "
            f"solve+simplify {r['solve_plus_simplify_s']['median'] * 1e3:.1f}; Python call "
            f"{r['python_wall_s']['median'] * 1e3:.1f} (overhead {r['python_overhead_median_ms']:.2f}), its CPU "
            f"{r['python_cpu_s']['median'] * 1e3:.1f}; path {r['median_raw_length']:.2f} -> {r['median_length']:.2f} rad")
        for x in r["pybullet_rejections"]:
            lines.append(f"    pybullet rejects seed {x['seed']}: deepest penetration {-x['deepest_m'] * 1e3:.2f} mm; there "
                         f"the robot's exact primitives are {x['exact_clearance_there_m'] * 1e3:.2f} mm from the scene")
    sb = report.get("side_by_side")
    if sb:
        for mode in ("now", "previous", "baseline"):
            m = sb[mode]
            if not m["call_s"]:
                lines.append(f"side_by_side {mode}: RRTConnect solved none of {m['runs']} runs")
                continue
            lines.append(
                f"side_by_side {mode}: RRTConnect {m['solved']}/{m['runs']} solved, {m['dense_ok']} densely valid, "
                f"pybullet accepts {m['pybullet_ok']}, {m['distinct_paths']} distinct paths; whole C++ call median "
                f"{m['call_s']['median'] * 1e3:.2f} ms wall, {m['call_cpu_s']['median'] * 1e3:.2f} ms CPU (p90 "
                f"{m['call_cpu_s']['p90'] * 1e3:.2f}); Python call {m['python_wall_s']['median'] * 1e3:.2f} ms wall, "
                f"{m['python_cpu_s']['median'] * 1e3:.2f} ms CPU; {m['checks_median']:.0f} checks; stage CPU medians (ms) "
                + ", ".join(f"{k} {v:.3f}" for k, v in m["stages_cpu_median_ms"].items() if v))
        for other in ("previous", "baseline"):
            if f"ratio_{other}_to_now_call_cpu" in sb:
                lines.append(f"side_by_side: {other} / now, medians: whole C++ call {sb[f'ratio_{other}_to_now_call_cpu']:.2f}x "
                             f"CPU, {sb[f'ratio_{other}_to_now_call_wall']:.2f}x wall; Python call "
                             f"{sb[f'ratio_{other}_to_now_python_cpu']:.2f}x CPU")
        lines.append(f"side_by_side: seeds 0 and 1 give the same path: {sb['seeds_0_and_1_same_path']}")
        v = sb.get("vamp")
        if v and "runs" in v:
            now = sb["now"]
            lines.append(
                f"side_by_side VAMP: {v['solved']}/{v['runs']} solved, {v['vamp_valid']} pass VAMP's own check, "
                f"{v['our_dense_valid']} our dense check, {v['distinct_paths']} distinct; planning "
                f"{v['planning_s']['median'] * 1e3:.3f} ms, + simplification "
                f"{v['planning_plus_simplify_s']['median'] * 1e3:.3f} ms (its clocks); Python call "
                f"{v['python_wall_s']['median'] * 1e3:.3f} ms wall, {v['python_cpu_s']['median'] * 1e3:.3f} ms CPU -> "
                f"ours / VAMP: {now['python_cpu_s']['median'] / v['python_cpu_s']['median']:.1f}x CPU, "
                f"{now['python_wall_s']['median'] / v['python_wall_s']['median']:.1f}x wall")
        elif v:
            lines.append(f"side_by_side VAMP: {v.get('note')} (frame fit residual {v['frame_fit_residual_m'] * 1e3:.1f} mm)")
    b = report.get("batched")
    if b:
        lines.append(f"batched: {b['solved']}/{b['plans']} smoke plans through one Planner at {b['plans_per_s']:.0f} plans/s "
                     f"({b['plans_per_cpu_s']:.0f} per CPU s); one plan-motion process per plan: {b['cli_s_per_plan']:.2f} s "
                     f"-> {b['ratio_vs_cli']:.0f}x")
    la = report["load_average_before"], report["load_average_after"]
    lines.append(f"load average {la[0][0]:.1f} before, {la[1][0]:.1f} after, on {report['cpus']} CPUs")
    lines.append(f"VAMP: {report['vamp']}")
    return lines


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="results/bench")
    ap.add_argument("--runs", type=int, default=30)
    ap.add_argument("--time-limit", type=float, default=3.0, help="the thesis's shorter limit")
    ap.add_argument("--states", type=int, default=200_000)
    ap.add_argument("--python-states", type=int, default=2_000)
    ap.add_argument("--side-runs", type=int, default=100, help="seeds on the side-by-side problem")
    ap.add_argument("--plans", type=int, default=300, help="batched smoke plans through one Planner")
    ap.add_argument("--parts", default="thesis,side_by_side,batched",
                    help="comma-separated: thesis (checker + RRTConnect on B1/B2), side_by_side, batched")
    args = ap.parse_args()
    parts = set(args.parts.split(","))
    robot = load_robot("ur5")
    report = {"checker": {}, "rrtconnect": {}, "vamp": vamp_note(), "target_speedup": TARGET_SPEEDUP,
              "range": RANGE, "longest_valid_segment_fraction": LVSF, "time_limit": args.time_limit,
              "load_average_before": os.getloadavg(), "cpus": os.cpu_count(),
              "note": "wall-clock rates shrink when the machine is shared; CPU-time rates are given beside them"}
    if "side_by_side" in parts:
        report["side_by_side"] = side_by_side(robot, args.side_runs)
        if report["vamp"].startswith("vamp ") and "is importable" in report["vamp"]:
            report["side_by_side"]["vamp"] = vamp_side_by_side(robot, args.side_runs)
    if "batched" in parts:
        report["batched"] = batched(robot, args.plans, 3)
    for name in ("thesis_b1", "thesis_b2") if "thesis" in parts else ():
        scene = load_scene(name)
        report["checker"][name] = checks_per_second(robot, scene, args.states, args.python_states)
        r = rrtconnect_runs(robot, scene, args.runs, args.time_limit)
        ratios(name, r)
        report["rrtconnect"][name] = r
    report["load_average_after"] = os.getloadavg()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "planning.json").write_text(json.dumps(report, indent=2) + "\n")
    print("\n".join(report_lines(report)))


if __name__ == "__main__":
    main()
