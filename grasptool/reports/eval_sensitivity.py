"""Sensitivity of the grasp-success rates to the simulation's assumptions.

The variants (object mass, friction, torsional friction, finger pads, robot positioning error)
are in the config, configs/eval/sensitivity.yaml. `grasptool evaluate` runs once per variant, each
with the variant's `--set` overrides, into its own subfolder <out>/<variant>/ (results.json,
success.md, ...), as a subprocess of the real command line (its progress on the terminal).
Then one table: rows = variants, columns = algorithms, cells = top-1 success on the poses that
fit the gripper with the Wilson 95% interval; the change from the reference variant with the
poses it lost and gained (the variants execute the same grasps, so the comparison is paired);
the same on all poses; the overrides of each variant. Writes <out>/sensitivity.md and
<out>/sensitivity.json.

A variant folder whose results.json was made with the same evaluate arguments (recorded in
<out>/<variant>/variant.json) is reused; --force runs every variant again. A reused run
made at another commit says so in the table (the code may have changed its result).

    python -m grasptool.reports.eval_sensitivity --config configs/eval/sensitivity.yaml \\
        -o results/eval-sensitivity [-j 2] [--quick] [--force]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

from pydantic import Field

from grasptool.config import load_model
from grasptool.errors import ConfigError, GraspToolError, InputError
from grasptool.io.atomic import write_json, write_text
from grasptool.sim.evaluate import FITS, rate_cell
from grasptool.sim.overrides import parse_sets
from grasptool.sim.protocol import load_object_physics, load_protocol
from grasptool.strict_model import StrictModel

DEFAULT_CONFIG = "configs/eval/sensitivity.yaml"


class Variant(StrictModel):
    name: str = Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")  # also its folder name
    why: str
    set: list[str] = Field(default_factory=list)


class StudyConfig(StrictModel):
    algorithms: list[str] = Field(default_factory=lambda: ["cshape-best", "cshape", "pca"], min_length=1)
    corpus: str = "clouds"
    gripper: str = "lacquey_fetch"
    poses: int = Field(5, ge=1)
    first_pose: int = Field(0, ge=0)  # poses first_pose .. first_pose + poses - 1
    top: int = Field(3, ge=1)
    seed: int = 0
    objects: list[str] | None = None
    set: list[str] = Field(default_factory=list)  # given to every variant, before its own
    reference: str = "default"
    variants: list[Variant] = Field(min_length=1)


def load_study(path: str | Path) -> StudyConfig:
    """The study config, checked before anything runs: unique variant names, the reference among
    them, and every --set item a key the protocol or physics loader accepts (a typo in the last
    variant should not surface after an hour of the others)."""
    cfg = load_model(StudyConfig, path)
    names = [v.name for v in cfg.variants]
    if len(set(names)) != len(names):
        raise ConfigError(f"{path}: variant names must be unique (got {', '.join(names)})")
    if cfg.reference not in names:
        raise ConfigError(f"{path}: reference '{cfg.reference}' is not a variant (variants: {', '.join(names)})")
    for v in cfg.variants:
        try:
            protocol_sets, physics_sets = parse_sets([*cfg.set, *v.set])
            load_protocol(None, protocol_sets)
            load_object_physics(None, physics_sets)
        except InputError as exc:
            raise ConfigError(f"{path}: variant '{v.name}': {exc}") from None
    return cfg


def evaluate_args(cfg: StudyConfig, variant: Variant, quick: bool) -> list[str]:
    """The `grasptool evaluate` arguments of a variant, without the output folder and --jobs
    (neither changes the result: the evaluation is deterministic). They are the resume key."""
    args = ["evaluate", "--algorithm", ",".join(cfg.algorithms), "--corpus", cfg.corpus, "--gripper", cfg.gripper,
            "--poses", str(cfg.poses), "--top", str(cfg.top), "--seed", str(cfg.seed)]
    if cfg.first_pose:  # only when set: the resume key of a study from pose 0 stays as it was
        args += ["--first-pose", str(cfg.first_pose)]
    if cfg.objects:
        # --quick runs the first 3 objects, as evaluate --quick does when it picks them itself
        args += ["--objects", ",".join(cfg.objects[:3] if quick else cfg.objects)]
    if quick:
        args.append("--quick")
    for item in [*cfg.set, *variant.set]:
        args += ["--set", item]
    return args


def reusable(folder: Path, args: list[str], sets: list[str]) -> bool:
    """Whether folder holds a finished run of exactly these evaluate arguments, and its
    results.json records the overrides they ask for."""
    try:
        meta = json.loads((folder / "variant.json").read_text())
        doc = json.loads((folder / "results.json").read_text())
    except (OSError, ValueError):
        return False
    protocol_sets, physics_sets = parse_sets(sets)
    recorded = doc.get("protocol_overrides", {})
    return (meta.get("evaluate_args") == args and doc.get("physics_overrides") == physics_sets
            and all(recorded.get(k) == v for k, v in protocol_sets.items()))


def source_version() -> str:
    """The git commit of this checkout, "+changes" when grasptool/ or configs/ differ from it
    ("unknown" outside git)."""
    root = Path(__file__).resolve().parents[2]
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root, capture_output=True, text=True,
                                timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "grasptool", "configs"], cwd=root,
                               capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return (commit + ("+changes" if dirty else "")) if commit else "unknown"


def run_variant(variant: Variant, args: list[str], folder: Path, jobs: int) -> None:
    """One `grasptool evaluate` in a subprocess; its progress and summary go to the terminal."""
    (folder / "variant.json").unlink(missing_ok=True)  # a failed run must not look finished
    cmd = [sys.executable, "-m", "grasptool", *args, "-o", str(folder), "--jobs", str(jobs)]
    rc = subprocess.run(cmd).returncode
    if rc != 0:
        raise GraspToolError(f"variant '{variant.name}': grasptool evaluate exited with {rc}")
    write_json(folder / "variant.json", {"name": variant.name, "why": variant.why, "set": variant.set,
                                         "evaluate_args": args, "source": source_version()})


def top1_outcomes(doc: dict, algorithm: str, fits_only: bool) -> dict[tuple[str, int], bool]:
    """(object, pose) -> whether the algorithm's best grasp held (no grasp: False)."""
    return {(r["object"], r["pose"]): bool(r.get("trials")) and r["trials"][0]["success"]
            for r in doc["records"]
            if r["algorithm"] == algorithm and (r.get("fits_gripper") or not fits_only)}


def summarise(doc: dict, reference: dict, algorithm: str, row_name: str) -> dict | None:
    """One cell: the evaluate row's top-1 rate and interval, its poses, and the poses lost and
    gained against the reference run (None when the algorithm has no such row)."""
    mine_rows = [r for r in doc["table"] if r["algorithm"] == algorithm]
    if any(r.get("status") != "ok" for r in mine_rows):
        return {"status": "not available"}
    row = next((r for r in mine_rows if r["object"] == row_name), None)
    if row is None:  # e.g. no pose fits the gripper
        return None
    fits_only = row_name == FITS
    mine, ref = top1_outcomes(doc, algorithm, fits_only), top1_outcomes(reference, algorithm, fits_only)
    shared = mine.keys() & ref.keys()
    return {"status": "ok", "poses": row["poses"], "held": sum(mine.values()), "top1_success": row["top1_success"],
            "top1_ci": row.get("top1_ci"),
            "lost": sum(1 for k in shared if ref[k] and not mine[k]),
            "gained": sum(1 for k in shared if mine[k] and not ref[k])}


def cell(c: dict | None) -> str:
    if c is None:
        return "-"
    if c["status"] != "ok":
        return c["status"]
    return rate_cell(c["top1_success"], c["top1_ci"])


def change_cell(c: dict | None, ref: dict | None) -> str:
    """ "−8 (7 lost, 1 gained)": percentage points against the reference, and the poses behind it."""
    if not c or not ref or c["status"] != "ok" or ref["status"] != "ok":
        return "-"
    pp = round(100 * (c["top1_success"] or 0.0)) - round(100 * (ref["top1_success"] or 0.0))
    sign = "+" if pp > 0 else ("−" if pp < 0 else "±")
    return f"{sign}{abs(pp)} ({c['lost']} lost, {c['gained']} gained)"


def rate_table(rows: list[dict], algorithms: list[str], key: str) -> list[str]:
    out = ["| variant | poses | " + " | ".join(algorithms) + " |", "|---|---:|" + "---|" * len(algorithms)]
    for r in rows:
        poses = next((c["poses"] for c in r[key].values() if c and c.get("status") == "ok"), "-")
        out.append(f"| {r['name']} | {poses} | " + " | ".join(cell(r[key].get(a)) for a in algorithms) + " |")
    return out


def change_table(rows: list[dict], algorithms: list[str], key: str, reference: str) -> list[str]:
    ref = next(r for r in rows if r["name"] == reference)
    out = ["| variant | " + " | ".join(algorithms) + " |", "|---|" + "---|" * len(algorithms)]
    for r in rows:
        if r["name"] != reference:
            out.append(f"| {r['name']} | " + " | ".join(change_cell(r[key].get(a), ref[key].get(a))
                                                        for a in algorithms) + " |")
    return out


def markdown(study: dict) -> str:
    cfg, rows, algs, ref = study["config"], study["variants"], study["algorithms"], study["reference"]
    size = ("`--quick` (at most 3 objects and 2 poses, top 1, 5 s hold)" if study["quick"]
            else f"{cfg['poses']} poses per object (from pose {cfg.get('first_pose', 0)}), top {cfg['top']}")
    what = (f"algorithms {', '.join(cfg['algorithms'])} (and the random baseline), corpus `{cfg['corpus']}`, "
            f"gripper `{cfg['gripper']}`, {size}, seed {cfg['seed']}")
    if cfg["objects"]:
        what += f", objects {', '.join(cfg['objects'])}"
    if cfg["set"]:
        what += ", every variant with " + ", ".join(f"`--set {s}`" for s in cfg["set"])
    lines = [
        "# Sensitivity of grasp success to the simulation's assumptions", "",
        f"`grasptool evaluate` once per variant of `{study['config_file']}`: {what}. The variants plan on "
        "the same clouds (the resting-pose drop before the scan keeps the default physics), so they "
        "execute the same grasps and only the trials differ: read a change against the poses it "
        "lost and gained, which the intervals of two independent samples would overstate.", "",
        f"## Top-1 success on the poses that fit the gripper (evaluate's \"{FITS}\" row)", "",
        *rate_table(rows, algs, "fits"), "",
        "Percent of poses whose best grasp held, Wilson 95% interval in brackets.", "",
        f"## Change from `{ref}`, poses that fit the gripper", "",
        *change_table(rows, algs, "fits", ref), "",
        "Percentage points, and the poses whose best grasp held in one run and not in the other.", "",
        "## Top-1 success on all poses", "",
        *rate_table(rows, algs, "all"), "",
        f"## Change from `{ref}`, all poses", "",
        *change_table(rows, algs, "all", ref), "",
        "## The variants", "",
        "| variant | overrides | why | trials | wall s | this run |", "|---|---|---|---:|---:|---|",
    ]
    for r in rows:
        sets = ", ".join(f"`{s}`" for s in r["set"]) or "(none)"
        run = "ran"
        if r["reused"]:
            run = "reused" if r["source"] == study["source"] else f"reused, made at {r['source']}"
        lines.append(f"| {r['name']} | {sets} | {r['why']} | {r['trials']} | {r['wall_time_s']:.0f} | {run} |")
    lines += ["", "Each variant's tables, plot and every trial are in its folder (`<variant>/success.md`, "
              "`<variant>/results.json`)."]
    return "\n".join(lines) + "\n"


def run_study(cfg: StudyConfig, config_file: str, out: Path, jobs: int, quick: bool, force: bool) -> dict:
    rows = []
    docs: dict[str, dict] = {}
    n = len(cfg.variants)
    source = source_version()
    for i, v in enumerate(cfg.variants, 1):
        folder = out / v.name
        args = evaluate_args(cfg, v, quick)
        reused = not force and reusable(folder, args, [*cfg.set, *v.set])
        shown = " ".join(v.set) or "(no overrides)"
        print(f"[{i}/{n}] {v.name}: {shown} -> {folder}/" + (" (reused)" if reused else ""), file=sys.stderr,
              flush=True)
        if not reused:
            t0 = time.perf_counter()
            run_variant(v, args, folder, jobs)
            print(f"[{i}/{n}] {v.name}: {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
        docs[v.name] = json.loads((folder / "results.json").read_text())
        made_at = json.loads((folder / "variant.json").read_text()).get("source", "unknown")
        if reused and made_at != source:
            print(f"[{i}/{n}] {v.name}: reused a run made at {made_at} (now {source}); --force runs it again",
                  file=sys.stderr, flush=True)
        rows.append({"name": v.name, "why": v.why, "set": v.set, "folder": v.name, "reused": reused,
                     "source": made_at,
                     "trials": docs[v.name]["trials"], "wall_time_s": docs[v.name]["wall_time_s"]})
    reference = docs[cfg.reference]
    algorithms = list(reference["algorithms"])
    for r in rows:
        doc = docs[r["name"]]
        r["fits"] = {a: summarise(doc, reference, a, FITS) for a in algorithms}
        r["all"] = {a: summarise(doc, reference, a, "ALL") for a in algorithms}
    return {"schema": "grasptool.eval-sensitivity/1", "config_file": config_file, "config": cfg.model_dump(mode="json"),
            "quick": quick, "source": source, "reference": cfg.reference, "algorithms": algorithms, "variants": rows}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default=DEFAULT_CONFIG)
    ap.add_argument("-o", "--out", default="results/eval-sensitivity", type=Path)
    ap.add_argument("-j", "--jobs", type=int, default=1, help="processes of each evaluate run")
    ap.add_argument("--quick", action="store_true", help="evaluate --quick per variant (3 objects, 2 poses, top 1)")
    ap.add_argument("--force", action="store_true", help="run every variant again, even one already done")
    args = ap.parse_args(argv)
    try:
        cfg = load_study(args.config)
        study = run_study(cfg, str(args.config), args.out, max(1, args.jobs), args.quick, args.force)
    except GraspToolError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return exc.exit_code
    write_json(args.out / "sensitivity.json", study)
    write_text(args.out / "sensitivity.md", markdown(study))
    print((args.out / "sensitivity.md").read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
