"""Fit and cross-check auto's common scale (grasptool.grasping.auto, `rank: calibrated`).

Data: an evaluate run of auto's members as rows (cshape-learned, boundary-top, pca-move for auto's
pca with its camera move, random) on the same poses, top 1. Each pose where a member offered a
grasp is one example per member: the member's score of its first grasp -> held or not. `fit` is
a one-feature standardised L2 logistic regression per member (scikit-learn's default C = 1, not
tuned); `leave_one_object_out` refits without each object in turn and picks, on that object's
poses, the member whose first grasp has the best modelled chance, which is what auto does on an
object it never saw.

    python -m grasptool.sim.auto_training RESULTS.json [RESULTS.json ...] --model MODEL.json --report FILE.md
"""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path

import numpy as np

from grasptool.grasping.auto import CALIBRATION_SCHEMA, MEMBER_SCORE, MemberCalibration
from grasptool.io.atomic import write_json, write_text
from grasptool.sim.evaluate import rate_cell, wilson_interval

# auto member -> the evaluate row whose grasps are that member's (evaluate hands auto's pca the
# renderer for its camera move, as the pca-move row)
ROWS = {"cshape-learned": "cshape-learned", "boundary-top": "boundary-top", "pca": "pca-move", "random": "random"}
REGULARISATION = 1.0


def geometry_range(results: list[dict]) -> dict[str, list[float]]:
    """[least, greatest] of each geometry key auto recorded on the runs' poses (its row's
    `auto.geometry`): the objects the calibration has seen."""
    values = defaultdict(list)
    for doc in results:
        for rec in doc["records"]:
            for k, v in ((rec.get("auto") or {}).get("geometry") or {}).items():
                if k in ("height", "narrow_width"):
                    values[k].append(float(v))
    return {k: [min(v), max(v)] for k, v in sorted(values.items())}


def examples(results: list[dict]) -> dict[tuple[str, int], dict[str, tuple[float, int]]]:
    """(object, pose) -> member -> (score of its first grasp, held) over every run given; a
    member without a grasp on a pose is absent there."""
    row_member = {v: k for k, v in ROWS.items()}
    out: dict[tuple[str, int], dict[str, tuple[float, int]]] = defaultdict(dict)
    for doc in results:
        for rec in doc["records"]:
            member = row_member.get(rec.get("algorithm"))
            if member is None:
                continue
            pose = out[(rec["object"], int(rec["pose"]))]  # every pose counts, with a grasp or not
            if rec.get("status") != "ok" or not rec.get("trials"):
                continue
            t = rec["trials"][0]
            score = float(t["grasp"]["metrics"].get(MEMBER_SCORE.get(member, ""), t["grasp"]["score"]))
            pose[member] = (score, int(bool(t["success"])))
    return dict(out)


def fit(table: dict, members=tuple(ROWS)) -> dict[str, MemberCalibration]:
    """One calibration per member from the examples of `table` (see `examples`)."""
    from sklearn.linear_model import LogisticRegression

    out = {}
    for m in members:
        pairs = [v[m] for v in table.values() if m in v]
        if not pairs:
            raise ValueError(f"no example of member {m} (is its row {ROWS[m]} in the run?)")
        s = np.array([p[0] for p in pairs])
        y = np.array([p[1] for p in pairs])
        mean, scale = float(s.mean()), float(s.std())
        metric = MEMBER_SCORE.get(m, "score")
        if len(set(y.tolist())) < 2 or scale < 1e-12:  # nothing to separate: the rate (add-one)
            rate = (y.sum() + 1) / (len(y) + 2)
            out[m] = MemberCalibration(metric, float(np.log(rate / (1 - rate))), 0.0, mean, 1.0, len(y), int(y.sum()))
            continue
        lr = LogisticRegression(C=REGULARISATION, max_iter=5000).fit(((s - mean) / scale)[:, None], y)
        out[m] = MemberCalibration(metric, float(lr.intercept_[0]), float(lr.coef_[0, 0]), mean, scale,
                                   len(y), int(y.sum()))
    return out


def pick(pose: dict[str, tuple[float, int]], model: dict[str, MemberCalibration], members) -> str | None:
    """The member whose first grasp has the best modelled chance (ties: the first in `members`)."""
    best, name = -1.0, None
    for m in members:
        if m in pose:
            p = round(float(model[m].probability(pose[m][0])), 9)
            if p > best:
                best, name = p, m
    return name


def leave_one_object_out(table: dict, members=tuple(ROWS)) -> dict[str, list[int]]:
    """Per object: [held, poses] of auto's pick with the model fitted on the other objects,
    next to each member alone and the best member of each pose ("any")."""
    objects = sorted({o for o, _ in table})
    out = {}
    for obj in objects:
        model = fit({k: v for k, v in table.items() if k[0] != obj}, members)
        tally = defaultdict(lambda: [0, 0])
        for (o, _), pose in table.items():
            if o != obj:
                continue
            m = pick(pose, model, members)
            tally["calibrated"][0] += pose[m][1] if m else 0
            for name in members:
                tally[name][0] += pose[name][1] if name in pose else 0
            tally["any"][0] += int(any(v[1] for v in pose.values()))
            for name in ("calibrated", *members, "any"):
                tally[name][1] += 1
        out[obj] = dict(tally)
    return out


def loo_markdown(loo: dict, members=tuple(ROWS)) -> str:
    names = ("calibrated", *members, "any")
    total = {n: [0, 0] for n in names}
    for t in loo.values():
        for n in names:
            total[n][0] += t[n][0]
            total[n][1] += t[n][1]
    head = ("Top-1 on every pose of the run (a pose without a grasp is a failure); `calibrated` is auto's "
            "pick with the calibration fitted without the object (leave-one-object-out); a member alone "
            "is its row; `any`: some member's first grasp held.\n\n| | " + " | ".join(names)
            + " |\n|---|" + "---|" * len(names) + "\n")
    cells = [f"{k}/{d} = {rate_cell(k / d, wilson_interval(k, d))}" if d else "-" for k, d in (total[n] for n in names)]
    return head + "| ALL | " + " | ".join(cells) + " |\n"


def main(argv=None) -> int:
    import click


    @click.command()
    @click.argument("results", nargs=-1, required=True, type=click.Path(exists=True, dir_okay=False))
    @click.option("--model", "model_path", type=click.Path(dir_okay=False), required=True,
                  help="Where to write the calibration (JSON).")
    @click.option("--report", type=click.Path(dir_okay=False), required=True,
                  help="Markdown file for the leave-one-object-out check.")
    def cli(results, model_path, report):
        """Fit auto's calibration on evaluate runs of its members (the train part only)."""
        docs = []
        for path in results:
            try:
                docs.append(json.loads(Path(path).read_text()))
                docs[-1]["records"]
            except (ValueError, KeyError, TypeError) as exc:
                raise click.UsageError(f"{path}: not an evaluate results.json ({exc.__class__.__name__}: {exc})")
        table = examples(docs)
        try:
            model = fit(table)
        except ValueError as exc:
            raise click.UsageError(str(exc))
        prov = {"source": sorted({d.get("corpus", "") for d in docs}), "rows": ROWS,
                "objects": len({o for o, _ in table}), "poses": len(table),
                "regularisation": REGULARISATION, "gripper": sorted({str(d.get("gripper")) for d in docs}),
                "range": geometry_range(docs)}
        if not prov["range"]:
            raise click.UsageError("no auto row in the runs: its geometry sets the calibration's range")
        write_json(Path(model_path), {"schema": CALIBRATION_SCHEMA,
                                      "members": {k: v.to_json() for k, v in model.items()}, "provenance": prov})
        text = loo_markdown(leave_one_object_out(table))
        write_text(Path(report), text)
        click.echo(text, err=True)
        return 0

    try:
        return cli.main(args=argv, standalone_mode=False) or 0
    except click.ClickException as exc:
        exc.show()
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
