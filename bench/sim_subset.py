"""A fixed, seeded subset of an evaluation's trials, re-run by two code versions (or two settings)
side by side: per trial the verdict, the whole record and the CPU time (`bench_sim.py --subset`).

The trials are a fixed list, bench/sim_subset_trials.json: 200 drawn without replacement with
numpy's default_rng(0) from results/eval/results.json as committed in 7c27eca (poses 0-9 of the
bundled corpus), each with its grasp and the evaluation's verdict, so every run re-runs the same
trials whatever later evaluations write. `--draw-from RESULTS` draws a new list from another
evaluation (written beside the output as <name>_trials.json). Each trial stands where the evaluation put it (`place_object`: the
seeded pose dropped to rest) and runs as in `evaluate`: one GraspSimulator per (object, pose,
algorithm), trial k with index k (its noise), the evaluation's protocol and gripper.

The two sides are two worker processes: "baseline" runs the grasptool package of a git revision
(`git archive REV grasptool configs`, unpacked into a temporary folder put first on
PYTHONPATH), "candidate" the working tree, with the `--set`/`--pset` overrides. The parent hands
them the same groups in turn (alternating which goes first), so both run under the same load and
their CPU-time ratio is a same-run ratio. A worker's CPU time per trial is `sim.run` only; the
simulator's set-up per group (collision mesh, engine connection) is recorded apart.

    python bench/bench_sim.py --subset 200                     # baseline: BASELINE_REV, bench_sim.py
    python bench/bench_sim.py --subset 200 --baseline-rev . --pset hold_check_every=0.25
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

from machine import MachineUse  # bench/machine.py (scripts run from bench/)

ROOT = Path(__file__).resolve().parent.parent
TRIALS = Path(__file__).resolve().parent / "sim_subset_trials.json"
VERDICT = ("success", "reason", "phase")
# the record fields that are physics (wall_time is not; the grasp is the input)
PHYSICS_FIELDS = ("success", "reason", "phase", "slip_distance", "time_held", "contact_count", "contact_count_end",
                  "grip_opening", "object_lift", "sim_time")


def select_trials(doc: dict, n: int, seed: int) -> list[dict]:
    """`n` trials of the evaluation `doc`, drawn with numpy's default_rng(seed) without
    replacement, in the evaluation's order (object, pose, algorithm, k)."""
    import numpy as np

    every = [{"object": r["object"], "pose": r["pose"], "algorithm": r["algorithm"], "k": k, "grasp": t["grasp"],
              "eval_reason": t["reason"], "eval_phase": t["phase"]}
             for r in doc["records"] for k, t in enumerate(r.get("trials") or [])]
    pick = np.random.default_rng(seed).choice(len(every), size=min(n, len(every)), replace=False)
    return [every[i] for i in sorted(pick)]


def trial_list(args) -> dict:
    """The fixed list (`args.trials`), or one drawn anew from `args.draw_from`."""
    if not args.draw_from:
        doc = json.loads(Path(args.trials).read_text())
        return {**doc, "trials": doc["trials"][:args.subset]}
    ev = json.loads(Path(args.draw_from).read_text())
    return {"source": str(args.draw_from), "seed": args.subset_seed,
            "evaluation": {k: ev[k] for k in ("gripper", "seed", "top_k", "protocol")},
            "trials": select_trials(ev, args.subset, args.subset_seed)}


def groups_of(trials: list[dict]) -> list[list[dict]]:
    """The trials by (object, pose, algorithm): one simulator each, as `evaluate` has."""
    out: dict[tuple, list[dict]] = {}
    for t in trials:
        out.setdefault((t["object"], t["pose"], t["algorithm"]), []).append(t)
    return list(out.values())


# ---- the worker (runs under either version of grasptool) --------------------------------------
def _imports():
    try:
        from grasptool.grasp_types import Grasp, load_gripper
    except ImportError:  # the revision before grasp types moved
        from grasptool.grasping.types import Grasp, load_gripper
    return Grasp, load_gripper


def worker(setup: dict) -> None:
    """Read groups (JSON lines) on stdin, write each group's records and CPU times on stdout."""
    import yaml

    from grasptool.sim.evaluate import PoseJob, noise_seed, place_object, sim_object
    from grasptool.sim.execute import GraspSimulator
    from grasptool.sim.protocol import load_object_physics, load_protocol

    Grasp, load_gripper = _imports()
    doc = setup["evaluation"]
    parse = lambda kvs: {k: yaml.safe_load(v) for k, v in (kv.split("=", 1) for kv in kvs)}  # noqa: E731
    physics = load_object_physics(overrides=parse(setup["set"]))
    protocol = load_protocol(overrides={**doc["protocol"], **parse(setup["pset"])})
    gripper = load_gripper(doc["gripper"])
    placed = {}
    out = sys.stdout
    sys.stdout = sys.stderr  # the engine's chatter stays off the reply channel
    for line in sys.stdin:
        group = json.loads(line)
        first = group[0]
        key = (first["object"], first["pose"])
        if key not in placed:
            job = PoseJob(Path(setup["clouds"]) / f"{key[0]}_table.gt.json", key[0], key[1], doc["seed"], (),
                          doc["gripper"], doc["top_k"])
            _, obj, table, _, _ = place_object(job)
            placed[key] = sim_object(obj, table)
        pr = protocol.model_copy(update={"seed": noise_seed(protocol.seed, key[0], key[1])})
        c0 = time.process_time()
        with GraspSimulator(placed[key], gripper, pr, physics) as sim:
            setup_cpu = time.process_time() - c0
            rows = []
            for t in group:
                c = time.process_time()
                rec = sim.run(Grasp.from_json(t["grasp"]), t["k"]).to_json()
                rows.append({"cpu_s": time.process_time() - c, **{f: rec[f] for f in PHYSICS_FIELDS}})
        import grasptool

        out.write(json.dumps({"setup_cpu_s": setup_cpu, "trials": rows, "package": grasptool.__file__}) + "\n")
        out.flush()


# ---- the parent --------------------------------------------------------------------------------
class Side:
    """One worker process: the package of `rev` ("." = the working tree) with `sets`/`psets`."""

    def __init__(self, name: str, rev: str, setup: dict, tmp: Path):
        env = dict(os.environ)
        self.name, self.rev = name, rev
        if rev != ".":
            src = tmp / name
            src.mkdir()
            tar = subprocess.run(["git", "-C", str(ROOT), "archive", rev, "grasptool", "configs"], check=True,
                                 capture_output=True).stdout
            with tarfile.open(fileobj=__import__("io").BytesIO(tar)) as tf:
                tf.extractall(src)
            env["PYTHONPATH"] = os.pathsep.join([str(src), env.get("PYTHONPATH", "")])
        setup_file = tmp / f"{name}.json"
        setup_file.write_text(json.dumps(setup))
        self.proc = subprocess.Popen([sys.executable, __file__, "--worker", str(setup_file)], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, env=env, text=True, cwd=str(ROOT))

    def run(self, group: list[dict]) -> dict:
        self.proc.stdin.write(json.dumps(group) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError(f"{self.name} worker ({self.rev}) ended early")
        return json.loads(line)

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait()


def _stats(cpu: list[float]) -> dict:
    import numpy as np

    a = np.asarray(cpu)
    return {"median_cpu_s": round(float(np.median(a)), 4), "p99_cpu_s": round(float(np.percentile(a, 99)), 4),
            "mean_cpu_s": round(float(a.mean()), 4), "max_cpu_s": round(float(a.max()), 4),
            "over_2s": int((a > 2).sum()), "total_cpu_s": round(float(a.sum()), 2)}


def run_subset(args) -> dict:
    """Both sides over the subset; the JSON document of bench_sim.py --subset."""
    listed = trial_list(args)
    if args.draw_from:
        from grasptool.io.atomic import write_json

        write_json(Path(args.out) / f"{args.name}_trials.json", listed, one_line=("trials",))
    trials = [dict(t) for t in listed["trials"]]
    base = {"evaluation": listed["evaluation"], "clouds": str(Path(args.clouds).resolve()), "set": [], "pset": []}
    cand = {**base, "set": args.set, "pset": args.pset}
    load0 = os.getloadavg()
    use = MachineUse().start()
    with tempfile.TemporaryDirectory(prefix="sim-subset-") as d:
        sides = [Side("baseline", args.baseline_rev, base, Path(d)), Side("candidate", ".", cand, Path(d))]
        setup_cpu = {"baseline": 0.0, "candidate": 0.0}
        loads = []
        try:
            groups = groups_of(trials)
            for i, group in enumerate(groups):
                order = sides if i % 2 == 0 else sides[::-1]
                for side in order:
                    res = side.run(group)
                    side.package = res["package"]
                    setup_cpu[side.name] += res["setup_cpu_s"]
                    for t, r in zip(group, res["trials"]):
                        t[side.name] = r
                loads.append(os.getloadavg()[0])
                done = sum(len(g) for g in groups[:i + 1])
                if i % 10 == 9:
                    print(f"  {done} of {len(trials)} trials", file=sys.stderr, flush=True)
        finally:
            for s in sides:
                s.close()
            use.stop()  # after the workers are waited for, so their CPU counts as ours
    for s in sides:  # the baseline really ran the revision's package, not the working tree's
        assert (Path(s.package).resolve().is_relative_to(ROOT)) == (s.rev == "."), (s.name, s.package)
    return summarise(args, listed, trials, setup_cpu, load0, loads, use.record(),
                     {s.name: "working tree" if s.rev == "." else f"git archive {s.rev}" for s in sides})


def summarise(args, listed: dict, trials: list[dict], setup_cpu: dict, load0, loads: list[float],
              machine_use: dict, packages: dict) -> dict:
    changed = [{k: t[k] for k in ("object", "pose", "algorithm", "k")} |
               {"baseline": [t["baseline"][f] for f in VERDICT], "candidate": [t["candidate"][f] for f in VERDICT]}
               for t in trials if any(t["baseline"][f] != t["candidate"][f] for f in VERDICT)]
    identical = sum(all(t["baseline"][f] == t["candidate"][f] for f in PHYSICS_FIELDS) for t in trials)
    stats = {s: _stats([t[s]["cpu_s"] for t in trials]) for s in ("baseline", "candidate")}
    for s in stats:
        stats[s]["setup_cpu_s"] = round(setup_cpu[s], 2)
        stats[s]["cpu_per_trial_with_setup_s"] = round((stats[s]["total_cpu_s"] + setup_cpu[s]) / len(trials), 4)
    ratios = {f"{k}_ratio": round(stats["baseline"][k] / max(stats["candidate"][k], 1e-9), 3)
              for k in ("median_cpu_s", "p99_cpu_s", "mean_cpu_s", "cpu_per_trial_with_setup_s")}
    objs = sorted({t["object"] for t in trials})
    for t in trials:  # the grasp is the evaluation's (object, pose, algorithm, k): not written again
        t.pop("grasp", None)
        for side in ("baseline", "candidate"):
            t[side]["cpu_s"] = round(t[side]["cpu_s"], 4)
    return {"benchmark": "sim_subset", "trials_from": listed["source"], "subset": len(trials), "seed": listed["seed"],
            "objects": {o: sum(t["object"] == o for t in trials) for o in objs},
            "baseline_rev": args.baseline_rev, "candidate": "working tree", "physics_overrides": args.set,
            "protocol_overrides": args.pset, "packages": packages, "cpu": stats, **ratios,
            "verdicts_changed": changed, "records_identical": identical,
            "eval_verdicts_differ": sum((t["baseline"]["reason"], t["baseline"]["phase"]) !=
                                        (t["eval_reason"], t["eval_phase"]) for t in trials),
            "load_1min": load0[0], "load_1min_during": [round(min(loads), 2), round(statistics.median(loads), 2),
                                                        round(max(loads), 2)],
            "cpus": os.cpu_count(), "machine_use": machine_use, "trials": trials}


def report(d: dict) -> None:
    b, c = d["cpu"]["baseline"], d["cpu"]["candidate"]
    print(f"{d['subset']} trials, {len(d['objects'])} objects; baseline {d['baseline_rev']}, candidate "
          f"{d['candidate']} {d['physics_overrides'] + d['protocol_overrides']}")
    for name, s in (("baseline", b), ("candidate", c)):
        print(f"  {name:9s} CPU per trial: median {s['median_cpu_s']:.3f} s, p99 {s['p99_cpu_s']:.3f} s, "
              f"max {s['max_cpu_s']:.3f} s, {s['over_2s']} over 2 s; set-up {s['setup_cpu_s']:.1f} s in all")
    print(f"  ratio baseline/candidate: median {d['median_cpu_s_ratio']}x, p99 {d['p99_cpu_s_ratio']}x, "
          f"with set-up {d['cpu_per_trial_with_setup_s_ratio']}x; load {d['load_1min']:.1f} "
          f"(during {d['load_1min_during']})")
    print(f"  verdicts changed: {len(d['verdicts_changed'])}; records identical: {d['records_identical']} of "
          f"{d['subset']}")
    for ch in d["verdicts_changed"]:
        print(f"    {ch}")


if __name__ == "__main__" and len(sys.argv) == 3 and sys.argv[1] == "--worker":
    worker(json.loads(Path(sys.argv[2]).read_text()))
