"""One page of every benchmark: `make bench` runs the bench_*.py scripts, then this, which reads
their JSONs in results/bench/ (and the trial times of the committed evaluations) and writes
results/bench/summary.md.

Each row: the stage, the work, our time, the baseline or anchor it is measured against (in the
same run where the baseline is code: the k-NN floor, Open3D's pipeline, the naive references,
pybullet's default solver, `python -c pass`; the thesis's printed times where it is a number),
the ratio, and the load the machine had while it ran. Figures are written once here, in one
format (`12 ms`, `1.23 s`, `4.5×`), so the README can quote them and tests/test_readme_speed.py
can check that every speed figure the README quotes is on this page.

    python bench/summary.py [--out results/bench] [--results results]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
from machine import describe  # bench/machine.py (scripts run from bench/)

# What the golden tests said of an option (tests/test_concavity_golden.py: 9k-point clouds, the
# Franka hand), beside what the benchmark measures.
OPTION_NOTES = {
    "poisson depth 5": "not adopted: two golden tests fail at depth 5, a mug and a teddy-bear grasp "
                       "not antipodal on the true mesh at μ 0.6",
    "ball pivoting": "not adopted: holes let distances run through the mug's wall",
    "poisson linear fit": "not adopted: another mesh, on which the mug keeps one of its two grasps, for a few per cent",
    "TetGen on a coarser surface (cluster voxel 6.5 mm)": "not adopted: the torus's inner equator drops "
                                                          "to 13.5 mm of the analytic 15 mm",
}

# the committed evaluations whose trial times the README quotes
EVALUATIONS = {"eval": "poses 0–9", "eval-heldout": "poses 10–19", "eval-fresh": "poses 20–29"}


def secs(x: float | None, unit: str = "auto") -> str:
    """Seconds as the page writes them: ms below 1 s (one decimal below 10 ms), else s; with
    unit "s", always seconds to two decimals (trial times)."""
    if x is None or not np.isfinite(x):
        return "–"
    if unit == "s":
        return f"{x:.2f} s"
    if x < 0.01:
        return f"{1000 * x:.1f} ms"
    if x < 1:
        return f"{1000 * x:.0f} ms"
    return f"{x:.2f} s"


def ratio(x: float | None) -> str:
    return "–" if x is None or not np.isfinite(x) else f"{x:.1f}×"


def load(doc: dict) -> str:
    """The 1-minute load and, where the run recorded it (bench/machine.py), the cores other
    processes used and the hypervisor's steal while it ran."""
    v = doc.get("load_1min", doc.get("load_average_1min"))
    machine = doc.get("machine") if isinstance(doc.get("machine"), dict) else {}
    if v is None:
        v = machine.get("load_1min")
    if v is None and doc.get("load_average_before"):
        v = doc["load_average_before"][0]
    use = describe(doc.get("machine_use"))
    shown = "not recorded" if v is None else f"{v:.1f}"
    return f"{shown} ({use})" if use else shown


def _read(out: Path, name: str) -> dict | None:
    p = out / f"{name}.json"
    return json.loads(p.read_text()) if p.exists() else None


def concavity_rows(out: Path) -> list[list[str]]:
    d = _read(out, "concavity")
    if d is None:
        return []
    rows = []
    work = f"{d['objects']} full clouds of {d['points'] // 1000}k points ({', '.join(r['object'] for r in d['rows'])})"
    rows.append(["concavity, end to end (median wall)", work, secs(d["median_total_s"]),
                 "thesis: ~12 s printed (10 s concavity + 2 s analysis)", ratio(d["median_thesis_over_ours"]) + " faster",
                 load(d)])
    rows.append(["concavity, end to end (median CPU, with the TetGen child)", work, secs(d["median_cpu_s"]),
                 f"target: median ≤ {secs(d.get('target_median_s', 1.0))}, max ≤ {secs(d.get('target_max_s', 1.5))}",
                 f"max CPU {secs(d.get('max_cpu_s'))}, max wall {secs(d.get('max_total_s'))}", load(d)])
    for r in d["rows"]:
        st = r["stages_s"]
        rows.append([f"concavity, {r['object']} (wall per stage)",
                     f"{r['points']} points, {r['tetrahedra']} tetrahedra, {r['regions']} regions",
                     f"{secs(st['total'])} (CPU {secs(r['cpu_s'])})",
                     "mesh {} · hull {} · tetrahedra {} · distances {} · analysis {}".format(
                         secs(st["mesh"]), secs(st["hull"]), secs(st["tetrahedralisation"]),
                         secs(st["fast_marching"]), secs(st["analysis"])),
                     "–", load(d)])
    acc = d["torus_accuracy"]
    rows.append(["concavity distances, torus inner equator", "error against the analytic 15 mm",
                 f"{100 * acc['ours_mean_rel_error']:.3f} % error", "naive: Dijkstra on the tetrahedra's edges, "
                 f"{100 * acc['dijkstra_mean_rel_error']:.2f} % error",
                 # ours is exact to rounding there: a ratio to ~0 says nothing
                 ratio(d["naive_error_over_ours"]) + " less error" if acc["ours_mean_rel_error"] > 1e-4 else "–",
                 load(d)])
    return rows


def concavity_option_rows(out: Path) -> list[list[str]]:
    d = _read(out, "concavity_options")
    if d is None:
        return []
    by: dict[str, list[dict]] = {}
    for r in d["rows"]:
        by.setdefault(r["option"], []).append(r)
    base = statistics.median(r["cpu_s"] for r in by["default"])
    base_wall = statistics.median(r["total_s"] for r in by["default"])
    base_peaks = {r["object"]: r["peak_mm"] for r in by["default"]}
    rows = []
    for label, rs in by.items():
        med = statistics.median(r["cpu_s"] for r in rs)
        wall = statistics.median(r["total_s"] for r in rs)
        invalid = [r["object"] for r in rs if not r["grasps_valid_on_true_mesh"]]
        fallback = [r["object"] for r in rs if r["free_space"] != "tetgen"]
        peaks = ", ".join(f"{r['object']} {r['peak_mm']:.1f} (default {base_peaks[r['object']]:.1f})" for r in rs
                          if base_peaks[r["object"]] >= 5 and abs(r["peak_mm"] - base_peaks[r["object"]]) > 0.05 * base_peaks[r["object"]])
        outcome = "; ".join(x for x in (
            f"grasps failing the true-mesh checks: {', '.join(invalid)}" if invalid else "every grasp passes the true-mesh checks",
            f"TetGen failed, Delaunay fallback: {', '.join(fallback)}" if fallback else "",
            f"peak concavity (mm) moved > 5 %: {peaks}" if peaks else "",
            f"median wall {secs(wall)}, default {secs(base_wall)}") if x)
        note = OPTION_NOTES.get(label)
        rows.append([f"concavity option: {label}", f"the same {len(rs)} clouds, median CPU", secs(med),
                     f"default in the same run: {secs(base)}",
                     ratio(base / med) + f" less CPU ({outcome}{'; ' + note if note else ''})",
                     f"{statistics.median(r['load_1min'] for r in rs):.1f}"])
    return rows


def cshape_rows(out: Path) -> list[list[str]]:
    d = _read(out, "cshape")
    if d is None:
        return []
    s = d["summary"]
    n = len(d["rows"])
    pts = [r["points"] for r in d["rows"]]
    work = f"{n} Table 6.5 objects ({min(pts) / 1000:.1f}k–{max(pts) / 1000:.1f}k points)"
    thesis = statistics.median(r["thesis_time_s"] for r in d["rows"])
    rows = [["cshape --mode first (median wall)", work, secs(s["first_median_s"]),
             f"thesis Table 6.5: median {secs(thesis)} printed", ratio(s["thesis_over_ours_first_median"]) + " faster", load(d)],
            ["cshape --mode first (median CPU)", work, secs(s["first_cpu_median_s"]),
             f"k-NN floor (KD-tree + 30 neighbours of every point), same run: {secs(s.get('knn_floor_cpu_median_s'))}",
             ratio(s.get("first_over_knn_floor_cpu_median")) + " the floor", load(d)],
            ["cshape --mode first, naive reference (median CPU)", work, secs(s["first_cpu_median_s"]),
             "per-candidate Python loop with a convex hull each, same run", ratio(s["naive_over_ours_first_median"]) + " faster",
             load(d)],
            ["cshape --mode best (median wall)", work, secs(s["best_median_s"]),
             f"target ≤ {secs(d['targets_s'].get('best_median_s', 0.06))}; max {secs(s['best_max_s'])}",
             "met" if d["targets_met_wall"].get("best_median_s") else "not met", load(d)],
            ["cshape --mode best (median CPU)", work, secs(s["best_cpu_median_s"]),
             f"k-NN floor, same run: {secs(s.get('knn_floor_cpu_median_s'))}",
             ratio(s.get("best_over_knn_floor_cpu_median")) + " the floor", load(d)],
            ["cshape --mode best, naive reference (median CPU)", work, secs(s["best_cpu_median_s"]),
             "per-candidate Python loop, same run", ratio(s["naive_over_ours_best_median"]) + " faster", load(d)]]
    return rows


def segment_rows(out: Path) -> list[list[str]]:
    d = _read(out, "segment")
    if d is None:
        return []
    pts = statistics.median(r["points"] for r in d["rows"])
    base = statistics.median(r["open3d_s"] for r in d["rows"])
    return [["segment (median wall)", f"{d['clouds']} bundled table scenes (median {pts / 1000:.0f}k points)",
             secs(d["median_s"]), f"Open3D segment_plane + DBSCAN, same run: {secs(base)}",
             ratio(d["median_ratio_open3d_over_ours"]) + " (Open3D / ours)", load(d)]]


def sim_rows(out: Path) -> list[list[str]]:
    d = _read(out, "sim")
    if d is None:
        return []
    rows = []
    for r in d["cases"]:
        rows.append([f"execute, one trial ({r['object']}, {r['gripper']})",
                     f"full protocol, {d['protocol']['hold_time']:.0f} s hold, DIRECT mode",
                     f"{secs(r['wall_s'])} wall, {secs(r['cpu_s'])} CPU ({r['trials_per_s']:.1f} trials/s)",
                     f"pybullet's default solver (1/240 s, 50 iterations), same run: {secs(r['baseline_wall_s'])}",
                     ratio(r["speedup_vs_default_solver"]) + " faster", load(d)])
    return rows


def sim_subset_rows(out: Path) -> list[list[str]]:
    """The seeded trial subset (bench_sim.py --subset): the trial's code against the code before
    the speed-up, both run side by side; then each opt-in option against the default."""
    rows = []
    main = _read(out, "sim_subset")
    if main is not None:
        b, c = main["cpu"]["baseline"], main["cpu"]["candidate"]
        work = (f"{main['subset']} fixed trials ({main.get('trials_from', 'an evaluation')}, seed {main['seed']}), "
                f"{len(main['objects'])} objects")
        rows.append(["evaluate, one trial (median CPU; p99)", work,
                     f"{secs(c['median_cpu_s'])}; p99 {secs(c['p99_cpu_s'])}",
                     f"the code of {main['baseline_rev']} (before the speed-up), same run: {secs(b['median_cpu_s'])}; "
                     f"p99 {secs(b['p99_cpu_s'])}",
                     f"{ratio(main['median_cpu_s_ratio'])} faster (median); "
                     f"{len(main['verdicts_changed'])} of {main['subset']} verdicts changed, "
                     f"{main['records_identical']} records identical", load(main)])
    for p in sorted(out.glob("sim_subset_*.json")):
        d = json.loads(p.read_text())
        option = ", ".join(d["protocol_overrides"] + d["physics_overrides"])
        c = d["cpu"]["candidate"]
        rows.append([f"evaluate, opt-in `{option}` (median CPU)", f"the same {d['subset']} trials",
                     f"{secs(c['median_cpu_s'])}; p99 {secs(c['p99_cpu_s'])}",
                     f"the default, same run: {secs(d['cpu']['baseline']['median_cpu_s'])}",
                     f"{ratio(d['median_cpu_s_ratio'])} faster (median); "
                     f"{len(d['verdicts_changed'])} of {d['subset']} verdicts changed", load(d)])
    return rows


def startup_rows(out: Path) -> list[list[str]]:
    d = _read(out, "startup")
    if d is None:
        return []
    base = d["median_s"]["python -c pass"]
    cpu = d.get("median_cpu_s", {})
    rows = []
    for call in ("grasptool --help", "grasptool cshape --help", "grasptool cshape one.pcd -o g.json"):
        if call not in d["median_s"]:
            continue
        ours = secs(d["median_s"][call]) + (f" wall, {secs(cpu[call])} CPU" if call in cpu else "")
        rows.append([f"start-up: `{call}` (median)", "whole CLI call", ours,
                     f"`python -c pass`, interleaved: {secs(base)}", ratio(d["median_s"][call] / base), load(d)])
    return rows


def planning_rows(out: Path) -> list[list[str]]:
    d = _read(out, "planning")
    if d is None:
        return []
    rows = []
    for name, c in (d.get("checker") or {}).items():
        rows.append([f"collision checks, UR5 {name.replace('thesis_', 'benchmark ')}", "random states",
                     f"{c['cpp_checks_per_s']:,.0f} checks/s (C++ spheres)",
                     f"pybullet's checker, same run: {c['pybullet_checks_per_s']:,.0f} checks/s",
                     ratio(c["ratio_cpp_to_pybullet"]), load(d)])
    for name, r in (d.get("rrtconnect") or {}).items():
        if not r.get("call_s"):
            continue
        lo, hi = r["thesis_s"]
        rows.append([f"RRTConnect, UR5 {name.replace('thesis_', 'benchmark ')} (median whole call)",
                     f"{r['solved']} of {r['runs']} solved, Table 6.2's range", secs(r["call_s"]["median"]),
                     f"thesis Tables 6.3/6.4: {secs(lo)}–{secs(hi)} printed",
                     f"{ratio(r['speedup_vs_thesis'][0])}–{ratio(r['speedup_vs_thesis'][1])} faster", load(d)])
    b = d.get("batched") or {}
    if b:
        rows.append(["motion planning, many plans in one process", f"{b['plans']} smoke-scene plans",
                     f"{b['plans_per_cpu_s']:.0f} plans per CPU second ({b['plans_per_s']:.0f} per wall second)",
                     f"one CLI process per plan: {secs(b['cli_s_per_plan'])} each", ratio(b["ratio_vs_cli"]) + " faster",
                     load(d)])
    return rows


def trial_time_rows(results: Path) -> list[list[str]]:
    """Trial times of the committed evaluations (the trials that ran the whole protocol: those
    that reached the hold's shakes or the end), one row per run an evaluation was merged from."""
    rows = []
    for folder, poses in EVALUATIONS.items():
        p = results / folder / "results.json"
        if not p.exists():
            continue
        d = json.loads(p.read_text())
        runs = d.get("merged_runs") or [{"name": folder, "algorithms": d["algorithms"], "trials": d.get("trials"),
                                         "wall_time_s": d.get("wall_time_s")}]
        for run in runs:
            name = folder if len(runs) == 1 else f"{folder}, run {run['name']}: {', '.join(run['algorithms'])}"
            rows += _run_rows(d, run, name, poses)
    return rows


def _run_rows(d: dict, run: dict, name: str, poses: str) -> list[list[str]]:
    algs = set(run["algorithms"])
    w = np.array([t["wall_time"] for r in d["records"] if r["algorithm"] in algs for t in r["trials"]
                  if t["phase"] in ("end", "shake")])
    if not len(w):
        return []
    rows = [[f"evaluate, trial ({name}, committed)", f"{len(w)} full-protocol trials, {poses}, CoACD parts",
             f"median {secs(float(np.median(w)), 's')}, 95th percentile "
             f"{secs(float(np.percentile(w, 95)), 's')}, max {secs(float(w.max()), 's')}",
             "target: ≤ 2 s per trial; speed issue: median ≤ 300 ms",
             f"{int((w > 2).sum())} of {len(w)} above 2 s", "2 busy cores (as the run recorded)"]]
    if run.get("wall_time_s") and run.get("trials"):
        rows.append([f"evaluate, whole run ({name}, committed)", f"{run['trials']} trials",
                     f"{run['wall_time_s']:.0f} s ({run['trials'] / run['wall_time_s']:.1f} trials/s)", "–", "–",
                     "2 busy cores (as the run recorded)"])
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/bench")
    ap.add_argument("--results", default="results")
    args = ap.parse_args(argv)
    out = Path(args.out)
    sections = [
        ("Grasp planning", concavity_rows(out) + concavity_option_rows(out) + cshape_rows(out)),
        ("Pre-processing", segment_rows(out)),
        ("Simulation", sim_rows(out) + sim_subset_rows(out) + trial_time_rows(Path(args.results))),
        ("Motion planning", planning_rows(out)),
        ("Start-up", startup_rows(out)),
    ]
    expected = ["concavity", "concavity_options", "cshape", "segment", "sim", "startup", "planning"]
    missing = [n for n in expected if not (out / f"{n}.json").exists()]
    lines = ["# Benchmarks", "",
             f"Written by `make bench` (bench/summary.py) on {datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC from the JSONs "
             "beside this page and the committed evaluations' trial times.",
             f"Machine: {os.cpu_count()} CPUs, {platform.processor() or platform.machine()}, Python "
             f"{platform.python_version()}; load average while this page was written: {os.getloadavg()[0]:.1f}. "
             "Each row gives the load its benchmark recorded. On a shared machine wall times grow with the load; "
             "CPU times and ratios measured in the same run are what to compare.", ""]
    if missing:
        lines += [f"Not in this run: {', '.join(missing)}.", ""]
    for title, rows in sections:
        if not rows:
            continue
        lines += [f"## {title}", "", "| stage | work | ours | baseline or anchor | ratio | load |",
                  "|---|---|---|---|---|---|"]
        lines += ["| " + " | ".join(r) + " |" for r in rows]
        lines.append("")
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.md").write_text("\n".join(lines))
    print(f"-> {out / 'summary.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
