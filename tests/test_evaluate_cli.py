"""`grasptool evaluate`: confidence intervals, --objects, --protocol/--physics/--set, --log-failures
(real CLI in a subprocess on a tiny corpus, real pybullet trials)."""

from __future__ import annotations

import dataclasses
import faulthandler
import json
import os
import re
import signal

import pytest
import trimesh
import yaml
from scipy.stats import binomtest
from test_execute_cli import _block_corpus

from grasptool.config import default_config_path
from grasptool.sim.evaluate import aggregate, csv_table, markdown_table, wilson_interval

FAST = ("--hold", "0.5", "--gripper", "robotiq_2f85")


@pytest.fixture(scope="module")
def corpus(tmp_path_factory):
    """The block of test_execute_cli's evaluate tests and a 6 cm can beside it (two objects)."""
    from grasptool.perception.scan import SceneObject, Table, View, place_on_table, render_view, write_scan

    corpus = _block_corpus(tmp_path_factory.mktemp("ev"))
    can = trimesh.creation.cylinder(radius=0.03, height=0.10, sections=32)
    can.export(corpus / "can.obj")
    obj = SceneObject("can", can, place_on_table(can), corpus / "can.obj", 1.0)
    write_scan(corpus / "can.pcd", render_view([obj], View(camera="kinect_qvga"), table=Table(), seed=0))
    return corpus


def _records(successes: list[bool], alg: str = "a", obj: str = "o") -> list[dict]:
    return [{"algorithm": alg, "object": obj, "pose": k, "status": "ok", "fits_gripper": True, "plan_s": 0.01,
             "trials": [{"success": s, "reason": None if s else "missed"}]} for k, s in enumerate(successes)]


def _all_row(rows):
    return next(r for r in rows if r["object"] == "ALL")


# ---- intervals (no simulation) -----------------------------------------------------------------
def test_wilson_interval_matches_scipy_and_holds_the_rate():
    for n, d in [(0, 5), (3, 5), (5, 5), (8, 10), (88, 100)]:
        ci = binomtest(n, d).proportion_ci(confidence_level=0.95, method="wilson")
        lo, hi = wilson_interval(n, d)
        assert lo == pytest.approx(ci.low, abs=1e-4) and hi == pytest.approx(ci.high, abs=1e-4)
        assert lo <= n / d <= hi
    assert wilson_interval(0, 0) is None


def test_aggregate_interval_contains_the_rate_and_narrows_with_more_poses():
    few = _all_row(aggregate(_records([True] * 4 + [False]), ["a"], ["o"], 1))
    many = _all_row(aggregate(_records(([True] * 4 + [False]) * 10), ["a"], ["o"], 1))
    for row in (few, many):
        lo, hi = row["top1_ci"]
        assert row["top1_success"] == 0.8 and lo < 0.8 < hi
    assert many["top1_ci"][1] - many["top1_ci"][0] < 0.5 * (few["top1_ci"][1] - few["top1_ci"][0])
    assert few["top1_ci"][0] < many["top1_ci"][0] and many["top1_ci"][1] < few["top1_ci"][1]


def test_table_cells_and_csv_columns_carry_the_interval():
    recs = _records([True] * 8 + [False] * 2)
    for r in recs:  # three grasps per pose: the first as above, then one held and one missed
        r["trials"] += [{"success": True, "reason": None}, {"success": False, "reason": "missed"}]
    rows = aggregate(recs, ["a"], ["o"], 3)
    md = markdown_table(rows, 3)
    # 8 of 10 poses: Wilson 49-94 %; 18 of 30 grasps: 42-75 %; any of 3: 10 of 10, 72-100 %
    assert "| a | ALL | 10 | 80% (49–94) | 60% (42–75) | 100% (72–100) |" in md
    assert md.splitlines()[0].startswith("| algorithm | object | poses | top1_success | top3_success | any3_success |")
    header, *lines = csv_table(rows, 3).splitlines()
    cols = header.split(",")
    for name in ("top1_success", "top1_ci_low", "top1_ci_high", "top3_ci_low", "any3_ci_high", "trials"):
        assert name in cols
    row = dict(zip(cols, lines[1].split(",")))
    assert row["object"] == "ALL" and float(row["top1_ci_low"]) == pytest.approx(0.4902, abs=1e-4)
    assert float(row["top1_ci_high"]) == pytest.approx(0.9433, abs=1e-4)


def test_a_pose_without_trials_has_no_interval():
    rows = aggregate([{"algorithm": "a", "object": "o", "pose": 0, "status": "no_grasp", "trials": []}],
                     ["a"], ["o"], 3)
    row = _all_row(rows)
    assert row["top1_success"] == 0.0 and row["top1_ci"] == wilson_interval(0, 1)
    assert row["top3_success"] is None and row["top3_ci"] is None
    assert re.search(r"\| 0% \(0–\d+\) \| - \|", markdown_table(rows, 3))


# ---- the CLI -------------------------------------------------------------------------------------
def test_objects_runs_only_the_named_ones_and_lists_the_known(cli, corpus, tmp_path):
    out = tmp_path / "eval"
    r = cli("evaluate", "--algorithm", "cshape-best", "--no-baseline", "--corpus", corpus, "-o", out,
            "--objects", "can", "--poses", "1", "--top", "1", *FAST)
    assert r.code == 0, r.stderr
    doc = json.loads((out / "results.json").read_text())
    assert doc["objects"] == ["can"]
    assert {rec["object"] for rec in doc["records"]} == {"can"}
    assert "block" not in (out / "success.md").read_text()
    top1 = _all_row(doc["table"])
    assert top1["top1_ci"][0] <= top1["top1_success"] <= top1["top1_ci"][1]

    r = cli("evaluate", "--algorithm", "cshape-best", "--corpus", corpus, "-o", tmp_path / "bad",
            "--objects", "can,mug")
    assert r.code == 2, r.stderr
    assert "mug" in r.stderr and "block" in r.stderr and "can" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "bad").exists()


def test_physics_file_reaches_the_trials_and_is_recorded(cli, corpus, tmp_path):
    base = ("evaluate", "--algorithm", "cshape-best", "--no-baseline", "--corpus", corpus, "--objects", "block",
            "--poses", "1", "--top", "1", *FAST)
    r = cli(*base, "-o", tmp_path / "default")
    assert r.code == 0, r.stderr
    held = json.loads((tmp_path / "default" / "results.json").read_text())
    assert held["physics"]["lateral_friction"] == 0.8  # configs/sim/object.yaml
    assert held["records"][0]["trials"][0]["success"], held["records"][0]["trials"][0]

    physics = yaml.safe_load(default_config_path("sim", "object").read_text())
    physics["lateral_friction"] = 0.005  # the same grasp on an object as slippery as ice
    (tmp_path / "ice.yaml").write_text(yaml.safe_dump(physics))
    r = cli(*base, "-o", tmp_path / "ice", "--physics", tmp_path / "ice.yaml", "--set", "protocol.hold_time=0.25")
    assert r.code == 0, r.stderr
    doc = json.loads((tmp_path / "ice" / "results.json").read_text())
    assert doc["physics"]["lateral_friction"] == 0.005 and doc["physics_file"] == str(tmp_path / "ice.yaml")
    assert doc["protocol"]["hold_time"] == 0.5  # --hold is applied after --set
    trial = doc["records"][0]["trials"][0]
    assert trial["grasp"] == held["records"][0]["trials"][0]["grasp"]  # the same grasp ...
    assert not trial["success"] and trial["reason"]  # ... does not hold
    assert "0% (0–" in (tmp_path / "ice" / "success.md").read_text()

    r = cli(*base, "-o", tmp_path / "x", "--set", "physics.friction=0.1")
    assert r.code == 2 and "lateral_friction" in r.stderr  # the loader lists the allowed keys
    r = cli(*base, "-o", tmp_path / "x", "--set", "hold_time=1")
    assert r.code == 2 and "protocol.KEY=VALUE" in r.stderr


def test_log_failures_writes_a_readable_mcap_per_failed_trial_only(cli, corpus, tmp_path):
    from mcap.reader import make_reader

    out, logs = tmp_path / "eval", tmp_path / "failures"
    r = cli("evaluate", "--algorithm", "random", "--corpus", corpus, "-o", out, "--objects", "block",
            "--poses", "2", "--top", "3", "--log-failures", logs, *FAST)
    assert r.code == 0, r.stderr
    doc = json.loads((out / "results.json").read_text())
    trials = [(rec, t) for rec in doc["records"] for t in rec["trials"]]
    failed = {f"block_p{rec['pose']}_random_g{t['index']}.mcap": t for rec, t in trials if not t["success"]}
    assert failed and len(failed) < len(trials)  # the random baseline: some held, some did not
    assert {p.name for p in logs.iterdir()} == set(failed)
    for rec, t in trials:
        assert t.get("log") == (None if t["success"] else f"block_p{rec['pose']}_random_g{t['index']}.mcap")
        assert "log_outcome" not in t  # the re-run with the recorder on ended as the trial did
    for name, t in failed.items():
        with open(logs / name, "rb") as fh:
            reader = make_reader(fh)
            topics = {c.topic for c in reader.get_summary().channels.values()}
            times = [m.log_time for _, _, m in reader.iter_messages(topics=["/tf"])]
        assert {"/tf", "/scene"} <= topics
        # the log is this trial: its clock runs as long as the trial did (20 frames a second)
        assert abs(max(times) / 1e9 - t["sim_time"]) < 0.1, (name, max(times) / 1e9, t["sim_time"])

    r = cli("evaluate", "--algorithm", "cshape-best", "--no-baseline", "--corpus", corpus, "-o", tmp_path / "plain",
            "--objects", "block", "--poses", "1", "--top", "1", *FAST)
    assert r.code == 0, r.stderr
    plain = json.loads((tmp_path / "plain" / "results.json").read_text())
    assert plain["log_failures"] is None
    assert all("log" not in t for rec in plain["records"] for t in rec["trials"])


def test_first_pose_runs_the_later_poses_of_a_longer_run(cli, corpus, tmp_path):
    """Pose k is the same placement in every run: --first-pose 1 --poses 1 repeats pose 1 of a
    2-pose run (a held-out split can be run on its own)."""
    def run(out, *extra):
        r = cli("evaluate", "--algorithm", "cshape-best", "--no-baseline", "--corpus", corpus, "-o", out,
                "--objects", "can", "--top", "1", *FAST, *extra)
        assert r.code == 0, r.stderr
        return json.loads((out / "results.json").read_text())

    both = run(tmp_path / "both", "--poses", "2")
    later = run(tmp_path / "later", "--poses", "1", "--first-pose", "1")
    assert later["first_pose"] == 1 and [rec["pose"] for rec in later["records"]] == [1]
    ref = next(rec for rec in both["records"] if rec["pose"] == 1)
    rec = later["records"][0]
    assert (rec["yaw_deg"], rec["xy"], rec["n_points"]) == (ref["yaw_deg"], ref["xy"], ref["n_points"])
    assert [t["success"] for t in rec["trials"]] == [t["success"] for t in ref["trials"]]
    assert rec["trials"][0]["grasp"] == ref["trials"][0]["grasp"]


@dataclasses.dataclass(frozen=True)
class _FakeJob:
    object_name: str
    pose_index: int
    algorithms: tuple


def _crash_on_bad_pose_2(job):
    """A stand-in for run_pose whose "bad" algorithm kills its process on pose 2, as a native
    library's segfault does."""
    if job.pose_index == 2 and "bad" in job.algorithms:
        faulthandler.disable()  # pytest's traceback dump of the "crash" is noise here
        os.kill(os.getpid(), signal.SIGSEGV)
    return [{"object": job.object_name, "pose": job.pose_index, "algorithm": a, "status": "ok"}
            for a in job.algorithms]


@pytest.mark.parametrize("jobs", [1, 2])
def test_a_worker_crash_loses_only_the_crashing_algorithm_of_that_pose(monkeypatch, jobs):
    from grasptool.commands import evaluate as command

    monkeypatch.setattr(command, "_run", _crash_on_bad_pose_2)
    job_list = [_FakeJob("o", k, ("good", "bad")) for k in range(6)]
    records = command._map(job_list, jobs)
    got = sorted((r["pose"], r["algorithm"], r["status"]) for r in records)
    want = sorted((k, a, "error" if (k, a) == (2, "bad") else "ok") for k in range(6) for a in ("good", "bad"))
    assert got == want
    crashed = next(r for r in records if r["status"] == "error")
    assert crashed["reason"].startswith("crashed")


def test_top_k_executes_that_many_cshape_grasps_and_the_learned_order_scores_them(cli, corpus, tmp_path):
    out = tmp_path / "ranks"
    r = cli("evaluate", "--algorithm", "cshape-gravity,cshape-learned", "--no-baseline", "--corpus", corpus,
            "-o", out, "--objects", "can", "--poses", "1", "--top", "8", "--hold", "0.25", "--set",
            "protocol.shake_axes=[]")
    assert r.code == 0, r.stderr
    recs = {rec["algorithm"]: rec for rec in json.loads((out / "results.json").read_text())["records"]}
    gravity, learned = recs["cshape-gravity"]["trials"], recs["cshape-learned"]["trials"]
    assert len(gravity) == 8  # more than cshape's own top_k (5): --top decides
    scores = [t["grasp"]["metrics"]["learned_score"] for t in learned]
    assert scores == sorted(scores, reverse=True)
    arms = [t["grasp"]["metrics"]["gravity_arm"] for t in gravity]
    assert arms == sorted(arms)
