"""The public-objects evaluation's report: train and test rows of every algorithm side by side.

    python -m grasptool.sim.eval_public --train DIR [DIR ...] --test DIR [DIR ...] -o results/eval-public
    python -m grasptool.sim.eval_public --into results/eval RERUN [RERUN ...]   # rows run again, put in place

Each DIR is a `grasptool evaluate` output folder (results.json) on the same corpus part, poses and
seed; several folders of one part (runs of different algorithms) are merged into one
`<out>/<part>/` (results.json, success.md/.csv/.png, as `evaluate` writes them). `<out>/summary.md`
and `summary.json` give top-1 success over ALL poses and over the poses that fit the gripper for
train and test, each with its Wilson 95% interval.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from grasptool.errors import GraspToolError, InputError
from grasptool.io.atomic import write_json, write_text
from grasptool.sim.evaluate import FITS, aggregate, bar_plot, csv_table, markdown_table, rate_cell
from grasptool.sim.protocol import ObjectPhysics, Protocol

SAME_RUN_KEYS = ("corpus", "gripper", "poses", "first_pose", "top_k", "seed", "protocol", "physics")


def _run_setup(doc: dict) -> dict:
    """The keys two runs must share, the protocol and physics with today's defaults under them: a
    key added to the protocol since a run, at its default, does not make the runs differ."""
    setup = {k: doc.get(k) for k in SAME_RUN_KEYS}
    for key, model in (("protocol", Protocol), ("physics", ObjectPhysics)):
        if isinstance(setup[key], dict):
            setup[key] = {**model().model_dump(mode="json"), **setup[key]}
    return setup


def merge(folders: list[Path], order: list[str] | None = None) -> dict:
    """One evaluation document from runs of different algorithms on the same poses. A record of an
    (object, pose, algorithm) found twice keeps the first; runs that differ in corpus, poses,
    seed, top-k, protocol or physics are refused. `order`: the algorithms' order in the document
    (by default as the runs list them, the baseline last)."""
    docs = []
    for f in folders:
        p = Path(f) / "results.json"
        if not p.exists():
            raise InputError(f"{p}: not found (run grasptool evaluate first)")
        docs.append(json.loads(p.read_text(encoding="utf-8")))
    first = docs[0]
    first_setup = _run_setup(first)
    for f, d in zip(folders[1:], docs[1:]):
        setup = _run_setup(d)
        bad = [k for k in SAME_RUN_KEYS if setup[k] != first_setup[k]]
        if bad:
            raise InputError(f"{f}: not the same run set-up as {folders[0]} ({', '.join(bad)} differ)")
    algorithms, seen, records, kept = [], set(), [], []
    for d in docs:
        algorithms += [a for a in d["algorithms"] if a not in algorithms]
        kept.append(set())
        for r in d["records"]:
            key = (r["object"], r["pose"], r["algorithm"])
            if key not in seen:
                seen.add(key)
                records.append(r)
                kept[-1].add(r["algorithm"])
    # the baseline last, as evaluate lists it
    algorithms = [a for a in algorithms if a != "random"] + (["random"] if "random" in algorithms else [])
    if order:
        algorithms = [a for a in order if a in algorithms] + [a for a in algorithms if a not in order]
    objects = first["objects"]
    records.sort(key=lambda r: (objects.index(r["object"]), r["pose"], algorithms.index(r["algorithm"])))
    doc = dict(first)
    doc.update({"algorithms": algorithms, "records": records,
                "table": aggregate(records, algorithms, objects, first["top_k"]),
                # run folders by name only: where they lay is the machine's, not the result's
                # an input that is itself a merge contributes the runs it was merged from
                "merged_from": [n for f, d in zip(folders, docs) for n in (d.get("merged_from") or [Path(f).name])],
                "merged_runs": _runs(folders, docs, kept),
                "log_failures": Path(first["log_failures"]).name if first.get("log_failures") else None,
                "wall_time_s": round(sum(d.get("wall_time_s", 0.0) for d in docs), 3),
                "trials": sum(len(r.get("trials", [])) for r in records)})
    doc["trials_per_s"] = round(doc["trials"] / doc["wall_time_s"], 4) if doc["wall_time_s"] else None
    return doc


def _runs(folders: list[Path], docs: list[dict], kept: list[set]) -> list[dict]:
    """Which run each algorithm's records come from, with that run's own trial count and wall time
    (runs made at different times, on a machine more or less busy, are timed apart)."""
    runs = []
    for f, d, algs in zip(folders, docs, kept):
        for run in d.get("merged_runs") or [{"name": Path(f).name, "algorithms": d["algorithms"],
                                              "trials": d.get("trials"), "wall_time_s": d.get("wall_time_s")}]:
            mine = [a for a in run["algorithms"] if a in algs]
            if mine:
                runs.append({**run, "algorithms": mine})
    return runs


def rerun_into(runs: list[Path], folder: Path) -> dict:
    """Rows run again (`runs`, e.g. `evaluate --algorithm pca,boundary --no-baseline` on the same
    poses) put in place of theirs in the evaluation `folder`, the other rows and the folder's order
    of algorithms kept; the folder's results.json, tables and plot are rewritten."""
    committed = Path(folder) / "results.json"
    if not committed.exists():
        raise InputError(f"{committed}: not found")
    order = json.loads(committed.read_text(encoding="utf-8"))["algorithms"]
    doc = merge([*map(Path, runs), Path(folder)], order=order)
    write_part(Path(folder), doc)
    return doc


def write_part(out: Path, doc: dict) -> None:
    """results.json and the tables and plot `evaluate` writes, for a merged document."""
    write_json(out / "results.json", doc, one_line=("records",))
    write_text(out / "success.md", markdown_table(doc["table"], doc["top_k"]))
    write_text(out / "success.csv", csv_table(doc["table"], doc["top_k"]))
    bar_plot(out / "success.png", doc["table"], doc["objects"], doc["algorithms"])


def summary(parts: dict[str, dict]) -> tuple[str, dict]:
    """Markdown and JSON: per algorithm, top-1 over ALL poses and over the fit poses of each part."""
    algorithms: list[str] = []
    for doc in parts.values():
        algorithms += [a for a in doc["algorithms"] if a not in algorithms]
    cols = [(part, obj) for part in parts for obj in ("ALL", FITS)]
    data: dict = {}
    head = ["algorithm"] + [f"{part}: {'all poses' if obj == 'ALL' else 'fit poses'}" for part, obj in cols]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for alg in algorithms:
        cells = [alg]
        for part, obj in cols:
            row = next((r for r in parts[part]["table"] if r["algorithm"] == alg and r["object"] == obj), None)
            if not row or row.get("status") != "ok":
                cells.append("-")
                continue
            n = round((row["top1_success"] or 0.0) * row["poses"])
            cells.append(f"{rate_cell(row['top1_success'], row.get('top1_ci'))}, {n}/{row['poses']}")
            data.setdefault(alg, {}).setdefault(part, {})["all" if obj == "ALL" else "fit"] = {
                "top1": row["top1_success"], "ci": row.get("top1_ci"), "held": n, "poses": row["poses"],
                "no_grasp": row["no_grasp"], "failures": row["failures"]}
        lines.append("| " + " | ".join(cells) + " |")
    meta = {part: {"corpus": d["corpus"], "objects": len(d["objects"]), "poses": d["poses"],
                   "first_pose": d["first_pose"], "top_k": d["top_k"], "seed": d["seed"], "trials": d["trials"]}
            for part, d in parts.items()}
    text = ("Top-1 grasp success (the best-ranked grasp held; a pose without a grasp is a failure), "
            "Wilson 95% interval in brackets, then held/poses.\n\n" + "\n".join(lines) + "\n\n"
            + "\n".join(f"- {part}: `{m['corpus']}`, {m['objects']} objects x {m['poses']} poses "
                        f"(from pose {m['first_pose']}), top {m['top_k']}, seed {m['seed']}, {m['trials']} trials"
                        for part, m in meta.items()) + "\n")
    return text, {"schema": "grasptool.eval-public/1", "parts": meta, "top1": data}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m grasptool.sim.eval_public", description=__doc__.splitlines()[0])
    ap.add_argument("--train", nargs="+", metavar="DIR", help="evaluate folders of the train part")
    ap.add_argument("--test", nargs="*", default=[], metavar="DIR", help="evaluate folders of the test part")
    ap.add_argument("-o", "--out", help="report folder")
    ap.add_argument("--into", metavar="DIR", help="instead: put the rows of the RUN folders in place of theirs in "
                                                  "the evaluation DIR (rows run again)")
    ap.add_argument("runs", nargs="*", metavar="RUN", help="with --into: evaluate folders of the rows run again")
    args = ap.parse_args(argv)
    if args.into:
        if not args.runs or args.train:
            ap.error("--into DIR takes the re-run folders as arguments, and no --train")
        try:
            doc = rerun_into([Path(r) for r in args.runs], Path(args.into))
        except GraspToolError as exc:
            print(f"grasptool.sim.eval_public: error: {exc}", file=sys.stderr)
            return exc.exit_code
        print(f"{args.into}: {len(doc['records'])} records, runs {', '.join(r['name'] for r in doc['merged_runs'])}")
        return 0
    if not args.train or not args.out:
        ap.error("--train DIR ... and -o OUT are required (or --into DIR RUN ...)")
    out = Path(args.out)
    try:
        parts = {"train": merge([Path(f) for f in args.train])}
        if args.test:
            parts["test"] = merge([Path(f) for f in args.test])
        for part, doc in parts.items():
            write_part(out / part, doc)
        text, data = summary(parts)
        write_text(out / "summary.md", text)
        write_json(out / "summary.json", data)
    except GraspToolError as exc:
        print(f"grasptool.sim.eval_public: error: {exc}", file=sys.stderr)
        return exc.exit_code
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
