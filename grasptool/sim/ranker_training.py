"""Train and cross-check the learned C-shape order (grasptool.grasping.cshape.ranker).

Data: a `grasptool evaluate --algorithm cshape-gravity --top K --no-baseline` run executes the K
most central C-shape candidates of every pose, so each executed candidate is a labelled example
(its planning metrics -> held or not). `trials_table` flattens that run into rows (written as
CSV, the training table); `fit` is a standardised L2 logistic regression (scikit-learn) over
cshape.ranker.FEATURES; `leave_one_object_out` retrains without each object in turn and picks that
object's grasp per pose, which is what the order does on an object it never saw.

    python -m grasptool.sim.ranker_training RESULTS.json|TRIALS.csv... --model MODEL.json --report DIR

Several inputs are one training set: each an evaluate results.json or the trials.csv an earlier
training wrote (so that a new collection run adds to an old one whose results.json is gone).
"""

from __future__ import annotations

import csv
import json
from collections import defaultdict
from pathlib import Path

import numpy as np

from grasptool.grasping.cshape import balanced_head_order
from grasptool.grasping.cshape.ranker import FEATURES, RankerModel, feature_matrix
from grasptool.io.atomic import write_json, write_text
from grasptool.sim.evaluate import rate_cell, wilson_interval

SOURCE = "cshape-gravity"  # the evaluation variant whose executed shortlists are the examples
REGULARISATION = 1.0  # scikit-learn's C (inverse L2 strength): its default, not tuned


def trials_table(results: dict) -> list[dict]:
    """One row per executed candidate of the SOURCE variant: object, pose, rank (gravity order),
    the features and whether the trial held."""
    rows = []
    for rec in results["records"]:
        if rec.get("algorithm") != SOURCE or rec.get("status") != "ok" or not rec.get("fits_gripper"):
            continue
        metrics = [t["grasp"]["metrics"] for t in rec["trials"]]
        if not all("height" in m for m in metrics):  # no table found: no support features
            continue
        for rank, (t, x) in enumerate(zip(rec["trials"], feature_matrix(metrics))):
            rows.append({"object": rec["object"], "pose": int(rec["pose"]), "rank": rank,
                         "success": int(bool(t["success"])), "reason": t.get("reason") or "",
                         "sigma_order": float(t["grasp"]["metrics"]["sigma"]),
                         **{f: float(v) for f, v in zip(FEATURES, x)}})
    return rows


def write_table(rows: list[dict], path: Path) -> None:
    if not rows:
        raise ValueError("no training rows")
    fields = list(rows[0])
    lines = [",".join(fields)] + [",".join(_cell(r[f]) for f in fields) for r in rows]
    write_text(path, "\n".join(lines) + "\n")


def _cell(v) -> str:
    return f"{v:.9g}" if isinstance(v, float) else str(v)


def read_table(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        out = []
        for r in csv.DictReader(fh):
            row = {k: r[k] for k in ("object", "reason")}
            row.update({k: int(r[k]) for k in ("pose", "rank", "success")})
            row.update({k: float(r[k]) for k in ("sigma_order", *FEATURES)})
            out.append(row)
    return out


def fit(rows: list[dict], shortlist: int, provenance: dict | None = None) -> RankerModel:
    from sklearn.linear_model import LogisticRegression

    X = np.array([[r[f] for f in FEATURES] for r in rows if r["rank"] < shortlist])
    y = np.array([r["success"] for r in rows if r["rank"] < shortlist])
    if len(set(y.tolist())) < 2:
        raise ValueError("the training trials all end the same way: nothing to learn")
    mean, scale = X.mean(axis=0), X.std(axis=0)
    scale[scale < 1e-12] = 1.0  # a constant feature carries no weight
    lr = LogisticRegression(C=REGULARISATION, max_iter=5000).fit((X - mean) / scale, y)
    prov = dict(provenance or {}) | {"examples": int(len(y)), "held": int(y.sum()), "regularisation": REGULARISATION}
    return RankerModel(FEATURES, mean, scale, lr.coef_[0].copy(), float(lr.intercept_[0]), shortlist, prov)


def _poses(rows: list[dict]) -> dict:
    by = defaultdict(list)
    for r in rows:
        by[(r["object"], r["pose"])].append(r)
    return {k: sorted(v, key=lambda r: r["rank"]) for k, v in by.items()}


def picks(group: list[dict], model: RankerModel | None, shortlist: int) -> dict:
    """Whether each order's first grasp of one pose held: gravity (the first), gravity-sigma
    (the five most central by σ, the cshape-best order), learned, and the best of the shortlist."""
    head = group[:shortlist]
    # the planner's own gravity-sigma order (shortlist 5) on table rows: on poses 0-19 it picks as
    # the cshape-best rows of results/eval* did, pose by pose (299 of 299)
    first = balanced_head_order([r["sigma_order"] for r in head], [r["gravity_arm"] for r in head], 5)[0]
    out = {"gravity": head[0]["success"], "gravity-sigma": head[first]["success"],
           "any": int(any(r["success"] for r in head))}
    if model is not None:
        p = model.score(np.array([[r[f] for f in FEATURES] for r in head]))
        out["learned"] = head[int(np.argmax(np.round(p, 9)))]["success"]  # argmax: the first of ties
    return out


def leave_one_object_out(rows: list[dict], shortlist: int) -> dict[str, dict[str, list[int]]]:
    """Per object: the first-grasp outcomes of each order over its poses, the learned one
    trained on the other objects only."""
    groups = _poses(rows)
    out: dict[str, dict[str, list[int]]] = {}
    for obj in sorted({o for o, _ in groups}):
        model = fit([r for r in rows if r["object"] != obj], shortlist)
        tally: dict[str, list[int]] = defaultdict(lambda: [0, 0])
        for (o, _), g in groups.items():
            if o != obj:
                continue
            for name, ok in picks(g, model, shortlist).items():
                tally[name][0] += ok
                tally[name][1] += 1
        out[obj] = dict(tally)
    return out


LOO_ORDERS = ("learned", "gravity-sigma", "gravity", "any")


def loo_markdown(table: dict[str, dict[str, list[int]]], groups: dict[str, list[str]] | None = None) -> str:
    """The leave-one-object-out table: a row per object, then an ALL row, and one `ALL <group>` row
    per named group of objects (the inputs a training set was merged from)."""
    names = LOO_ORDERS
    head = ("| object | " + " | ".join(f"{n} (top-1)" if n != "any" else "any of the shortlist" for n in names)
            + " |\n|---|" + "---|" * len(names) + "\n")
    lines = [f"| {obj} | " + " | ".join(f"{t[n][0]}/{t[n][1]}" for n in names) + " |" for obj, t in table.items()]
    lines.append(_total_row("ALL", table.values()))
    if groups and len(groups) > 1:
        lines += [_total_row(f"ALL {g}", [table[o] for o in objs if o in table]) for g, objs in groups.items()]
    return head + "\n".join(lines) + "\n"


def _total_row(label: str, tallies) -> str:
    total = {n: [0, 0] for n in LOO_ORDERS}
    for t in tallies:
        for n in LOO_ORDERS:
            total[n][0] += t[n][0]
            total[n][1] += t[n][1]
    cells = [f"{k}/{d} = {rate_cell(k / d, wilson_interval(k, d))}" if d else "-"
             for k, d in (total[n] for n in LOO_ORDERS)]
    return f"| {label} | " + " | ".join(cells) + " |"


def _shown(path: Path) -> str:
    """An input as the provenance names it: relative to the working directory when it lies below
    it, else its last two parts (where it lay is the machine's, not the model's)."""
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(Path(*path.parts[-2:]))


def training_rows(paths) -> tuple[list[dict], dict, dict[str, list[str]]]:
    """The training rows of every input (an evaluate results.json, or a trials.csv), the
    provenance of the whole set and the objects each input gave."""
    rows, sources, groups = [], [], {}
    for path in map(Path, paths):
        if path.suffix == ".csv":
            part, meta = read_table(path), {"table": _shown(path)}
        else:
            try:
                doc = json.loads(path.read_text())
                part = trials_table(doc)
            except (ValueError, KeyError, TypeError) as exc:
                raise ValueError(f"{path}: not an evaluate results.json ({exc.__class__.__name__}: {exc})") from None
            meta = {"results": _shown(path), "corpus": doc.get("corpus"), "gripper": doc.get("gripper"),
                    "protocol_file": doc.get("protocol_file"), "physics_file": doc.get("physics_file")}
        if not part:
            raise ValueError(f"{path}: no executed {SOURCE} trials on poses that fit the gripper "
                             f"(run evaluate --algorithm {SOURCE} --top 15)")
        poses = sorted({r["pose"] for r in part})
        groups[path.parent.name or str(path)] = sorted({r["object"] for r in part})
        sources.append(meta | {"objects": len(groups[path.parent.name or str(path)]), "rows": len(part),
                               "poses": [poses[0], poses[-1]]})
        rows += part
    prov = {"source": SOURCE, "objects": sorted({r["object"] for r in rows}), "inputs": sources}
    return rows, prov, groups


def main(argv=None) -> int:
    import click


    @click.command()
    @click.argument("results", nargs=-1, required=True, type=click.Path(exists=True, dir_okay=False))
    @click.option("--model", "model_path", type=click.Path(dir_okay=False), required=True,
                  help="Where to write the trained model (JSON).")
    @click.option("--report", type=click.Path(file_okay=False), required=True,
                  help="Folder for trials.csv (the training table) and loo.md (leave-one-object-out).")
    @click.option("--shortlist", type=click.IntRange(2), default=15, show_default=True,
                  help="Most central candidates the model re-orders (at most the run's --top).")
    def cli(results, model_path, report, shortlist):
        """Train the learned C-shape order on evaluate runs of cshape-gravity (or their tables)."""
        try:
            rows, prov, groups = training_rows(results)
        except (ValueError, KeyError, TypeError) as exc:
            raise click.UsageError(str(exc))
        out = Path(report)
        write_table(rows, out / "trials.csv")
        try:
            model = fit(rows, shortlist, prov)
        except ValueError as exc:
            raise click.UsageError(str(exc))
        write_json(Path(model_path), model.to_json())
        loo = leave_one_object_out(rows, shortlist)
        write_text(out / "loo.md", loo_markdown(loo, groups))
        click.echo(loo_markdown(loo, groups), err=True)
        return 0

    try:
        return cli.main(args=argv, standalone_mode=False) or 0
    except click.ClickException as exc:
        exc.show()
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
