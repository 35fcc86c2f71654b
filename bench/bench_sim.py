"""Benchmark `execute`: wall time of one simulated trial in pybullet DIRECT mode with the full
protocol (30 s simulated hold + shakes), trials/s, the real-time factor, and the ratio to a
naive baseline measured in the same run (the same trial at pybullet's default solver settings,
50 iterations at 1/240 s). Target: one trial <= 2 s.

`--corpus OBJECT ...` instead re-runs every full-protocol trial of those corpus objects in an
evaluation's results.json (same grasps, same object poses: the evaluation's placement, dropped to
rest again; same protocol and gripper) and reports each trial's CPU time over that of the convex
box trial, run every 10 trials in the same process (the machine may be shared), with the contact
points held at the end. `--set KEY=VALUE` changes the object physics (dotted for nested keys,
e.g. decomposition.max_convex_hull=64) to compare decompositions on the same trials:

    python bench/bench_sim.py --corpus vase teddy_bear wine_glass --set decomposition.max_convex_hull=64

`--subset N` re-runs N trials of a fixed, seeded list (bench/sim_subset_trials.json: 200 trials
of results/eval, all objects, every phase a trial ends in) twice side by side, by the code of `--baseline-rev` and by the working tree with the `--set` /
`--pset` (protocol) overrides, and writes per trial the verdict, the record and the CPU time of
both, and the verdicts that changed (bench/sim_subset.py), into `--out`/`--name`.json:

    python bench/bench_sim.py --subset 200                     # the code before the speed-up
    python bench/bench_sim.py --subset 200 --baseline-rev . --pset hold_check_every=0.25 \
        --name sim_subset_hold_check                           # an opt-in option against the default
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

import trimesh

from grasptool.grasp_types import Grasp, load_gripper
from grasptool.io.atomic import write_json
from grasptool.sim.execute import GraspSimulator, SimObject, execute_grasps
from grasptool.sim.protocol import load_object_physics, load_protocol

TARGET_S = 2.0
BASELINE_REV = "2026b42"  # the simulation before the speed-up of issue 21 (--subset's baseline side)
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


def cpu_trial(obj: SimObject, grasp: Grasp, gripper, protocol, physics):
    """One trial and its CPU time (the world's set-up included, the mesh loading not)."""
    with GraspSimulator(obj, gripper, protocol, physics) as sim:
        c0 = time.process_time()
        trial = sim.run(grasp, 0)
        return trial, time.process_time() - c0


def corpus_trials(results: Path, objects: list[str], clouds: Path) -> tuple[list[dict], dict]:
    """The full-protocol trials of `objects` in an evaluation (and the evaluation), each object
    placed as the evaluation placed it (grasptool.sim.evaluate.place_object: the seeded pose,
    dropped to rest with the default physics, as the evaluation does), so every `--set` variant
    runs the same poses."""
    import json

    from grasptool.sim.evaluate import PoseJob, place_object, sim_object

    doc = json.loads(results.read_text())
    poses, out = {}, []
    for r in doc["records"]:
        if r["object"] not in objects:
            continue
        for k, t in enumerate(r.get("trials") or []):
            if t["phase"] != "end":
                continue
            key = (r["object"], r["pose"])
            if key not in poses:
                job = PoseJob(clouds / f"{r['object']}_table.gt.json", r["object"], r["pose"], doc["seed"], (),
                              doc["gripper"], doc["top_k"])
                _, obj, table, _, _ = place_object(job)
                poses[key] = sim_object(obj, table)
            out.append({"object": r["object"], "pose": r["pose"], "algorithm": r["algorithm"], "k": k,
                        "sim_object": poses[key], "grasp": Grasp.from_json(t["grasp"]),
                        "eval_wall_s": t["wall_time"]})
    return out, doc


def run_corpus(args) -> None:
    import yaml

    from grasptool.sim.evaluate import noise_seed
    from grasptool.sim.objects import collision_mesh

    overrides = {k: yaml.safe_load(v) for k, v in (kv.split("=", 1) for kv in args.set)}
    physics = load_object_physics(overrides=overrides)
    cases, doc = corpus_trials(Path(args.results), args.corpus, Path(args.clouds))
    cases = cases[::args.every]
    protocol = load_protocol(overrides=doc.get("protocol"))
    gripper = load_gripper(doc["gripper"])
    with tempfile.TemporaryDirectory() as d:
        box = meshes(Path(d))["box"]
        _, box_grip, box_grasp = CASES[0]
        first = {c["object"]: c["sim_object"] for c in reversed(cases)}
        parts = {n: collision_mesh(first[n].mesh, physics, first[n].scale).n_parts for n in args.corpus}
        boxes, rows = [], []
        for i, c in enumerate(cases):
            if i % 10 == 0:
                boxes.append(cpu_trial(box, box_grasp, load_gripper(box_grip), protocol, physics)[1])
            pr = protocol.model_copy(update={"seed": noise_seed(protocol.seed, c["object"], c["pose"])})
            t, cpu = cpu_trial(c["sim_object"], c["grasp"], gripper, pr, physics)
            rows.append({"object": c["object"], "pose": c["pose"], "algorithm": c["algorithm"], "k": c["k"],
                         "cpu_s": round(cpu, 4), "wall_s": round(t.wall_time, 4), "success": t.success,
                         "reason": t.reason, "end_contacts": t.contact_count_end, "eval_wall_s": c["eval_wall_s"]})
    box_s = statistics.median(boxes)
    summary = {}
    for n in args.corpus:
        r = [x for x in rows if x["object"] == n]
        q = sorted(x["cpu_s"] / box_s for x in r)
        summary[n] = {"parts": parts[n], "trials": len(r), "held": sum(x["success"] for x in r),
                      "mean_ratio": round(statistics.fmean(q), 3),
                      "sem_ratio": round(statistics.stdev(q) / len(q) ** 0.5, 3) if len(q) > 1 else None,
                      "median_ratio": round(statistics.median(q), 3), "max_ratio": round(q[-1], 3),
                      "max_end_contacts": max(x["end_contacts"] for x in r)}
        s = summary[n]
        print(f"{n:14s} {s['parts']:4d} parts  {s['trials']} trials ({s['held']} held): CPU / box trial mean "
              f"{s['mean_ratio']:.2f} ± {s['sem_ratio']}, median {s['median_ratio']:.2f}, "
              f"max {s['max_ratio']:.2f}; "
              f"up to {s['max_end_contacts']} contact points held")
    print(f"box trial {box_s:.3f} s CPU (median of {len(boxes)})")
    write_json(Path(args.out) / "sim_corpus.json", {"benchmark": "sim_corpus", "results": args.results,
                                                   "physics_overrides": args.set, "box_cpu_s": box_s,
                                                   "box_cpu_runs": boxes, "objects": summary, "trials": rows})


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="results/bench")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--corpus", nargs="+", metavar="OBJECT", help="re-run these objects' evaluation trials")
    ap.add_argument("--results", default="results/eval/results.json", help="the evaluation (with --corpus)")
    ap.add_argument("--clouds", default="clouds", help="the corpus sidecars (with --corpus)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="object physics override")
    ap.add_argument("--every", type=int, default=1, help="every n-th trial only (with --corpus)")
    ap.add_argument("--subset", type=int, metavar="N", help="re-run N trials of the fixed list by two versions")
    ap.add_argument("--trials", default=str(Path(__file__).resolve().parent / "sim_subset_trials.json"),
                    help="the fixed trial list of --subset")
    ap.add_argument("--draw-from", metavar="RESULTS", help="draw --subset N trials anew from this evaluation")
    ap.add_argument("--subset-seed", type=int, default=0, help="the seed of --draw-from")
    ap.add_argument("--baseline-rev", default=BASELINE_REV,
                    help="git revision of the baseline side of --subset ('.': the working tree)")
    ap.add_argument("--pset", action="append", default=[], metavar="KEY=VALUE",
                    help="protocol override of the candidate side (with --subset; --set: its object physics)")
    ap.add_argument("--name", default="sim_subset", help="the JSON's name in --out (with --subset)")
    args = ap.parse_args()
    if args.subset:
        import sim_subset

        doc = sim_subset.run_subset(args)
        write_json(Path(args.out) / f"{args.name}.json", doc, one_line=("trials",))
        sim_subset.report(doc)
        return
    if args.corpus:
        run_corpus(args)
        return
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
           "target_s": TARGET_S, "worst_trial_s": worst, "meets_target": worst <= TARGET_S,
           "load_1min": os.getloadavg()[0], "cpus": os.cpu_count(), "cases": fast}
    write_json(Path(args.out) / "sim.json", doc)
    for r in fast:
        print(f"{r['object']:9s} {r['gripper']:14s} {r['wall_s']:.3f} s/trial wall, {r['cpu_s']:.3f} s CPU ({r['trials_per_s']:.2f} trials/s, "
              f"{r['real_time_factor']}x real time, {r['speedup_vs_default_solver']}x vs pybullet defaults: 1/240 s, 50 iterations) "
              f"success={r['success']}")
    print(f"worst trial {worst:.3f} s (target {TARGET_S} s)")


if __name__ == "__main__":
    main()
