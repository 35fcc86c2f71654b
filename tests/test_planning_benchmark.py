"""benchmark-planners: crash isolation, resume, determinism, OMPL log -> Planner Arena database,
tables and plots."""

from __future__ import annotations

import json
import shutil
import sqlite3

import pytest

pytest.importorskip("grasptool.planning._ompl", reason="OMPL extension not built")

from grasptool.planning.bench_report import write_outputs  # noqa: E402
from grasptool.planning.benchmark import Study, load_study, run_one, run_study  # noqa: E402

MINI = {
    "name": "mini", "runs": 2, "time_limits": [0.5], "seed": 3,
    "benchmarks": [{"name": "S1", "scene": "smoke", "robots": ["ur5"]}],
    "planners": {p: {"skip": True} for p in (
        "SBL", "EST", "BiEST", "ProjEST", "BKPIECE", "LBKPIECE", "RRT", "PDST", "STRIDE", "PRM", "LazyPRM",
        "RRTstar", "PRMstar", "LazyPRMstar", "FMT", "BFMT", "TRRT", "BiTRRT", "SPARS", "SPARStwo")}
    | {"KPIECE": {"params": {"range": 0.625, "goal_bias": 0.05}}},
}  # runs RRTConnect, KPIECE and LBTRRT


def crash_on_lbtrrt(task):
    if task["planner"] == "LBTRRT":
        import faulthandler

        from grasptool.planning import _ompl

        faulthandler.disable()  # pytest's handler would print this child's stack on SIGABRT

        _ompl._abort()  # a real crash of the worker process (SIGABRT)
    return run_one(task)


@pytest.fixture(scope="module")
def mini_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("mini")
    study = Study.model_validate(MINI)
    records = run_study(study, out, worker=crash_on_lbtrrt, progress=False)
    return study, out, records


def test_a_crashing_worker_is_recorded_and_the_study_goes_on(mini_run):
    _, _, records = mini_run
    assert len(records) == 6
    lbt = [r for r in records if r["planner"] == "LBTRRT"]
    assert all(r["crashed"] and r["status"] == "Crash" and not r["solved"] for r in lbt)
    others = [r for r in records if r["planner"] != "LBTRRT"]
    assert all(r["solved"] and not r["crashed"] for r in others)


def test_runs_are_deterministic_for_a_seed(mini_run, tmp_path):
    study, _, records = mini_run
    again = run_study(study, tmp_path, runs=1, progress=False)
    first = {r["id"]: r for r in records}
    for r in again:
        if r["planner"] in ("RRTConnect", "KPIECE"):
            assert r["length"] == first[r["id"]]["length"]
            assert r["checks"] == first[r["id"]]["checks"]


def test_resume_runs_only_what_is_missing(mini_run, tmp_path):
    study, out, _ = mini_run
    shutil.copy(out / "runs.jsonl", tmp_path / "runs.jsonl")
    shutil.copy(out / "problems.json", tmp_path / "problems.json")
    lines = (tmp_path / "runs.jsonl").read_text().splitlines()
    (tmp_path / "runs.jsonl").write_text("\n".join(lines[:3]) + "\n" + lines[3][:20])  # cut short mid-line
    kept = [json.loads(x) for x in lines[:3]]
    records = run_study(study, tmp_path, resume=True, worker=crash_on_lbtrrt, progress=False)
    assert len(records) == 6 and len({r["id"] for r in records}) == 6
    by_id = {r["id"]: r for r in records}
    for old in kept:  # finished runs are not run again (their wall times are the old ones)
        assert by_id[old["id"]].get("wall_time") == old.get("wall_time") and by_id[old["id"]]["status"] == old["status"]
    on_disk = [json.loads(x) for x in (tmp_path / "runs.jsonl").read_text().splitlines()]
    assert len(on_disk) == 6


def test_outputs_ompl_log_database_csv_tables_plot(mini_run):
    study, out, records = mini_run
    summary = write_outputs(study, records, out)
    log = (out / "S1_ur5_0.5s.log").read_text()
    assert log.startswith("OMPL version") and "geometric_RRTConnect" in log and "3 planners" in log
    # ompl-demos (scripts/system-packages.txt) ships Planner Arena's converter
    assert shutil.which("ompl_benchmark_statistics"), "install the Debian package ompl-demos"
    assert (out / "benchmark.db").exists(), summary["database"]
    db = sqlite3.connect(out / "benchmark.db")
    rows = db.execute("SELECT p.name, COUNT(*), SUM(r.solved), SUM(r.crashed) FROM runs r "
                      "JOIN plannerConfigs p ON r.plannerid = p.id GROUP BY p.name").fetchall()
    got = {name: (n, s, c) for name, n, s, c in rows}
    assert got == {"geometric_RRTConnect": (2, 2, 0), "geometric_KPIECE": (2, 2, 0), "geometric_LBTRRT": (2, 0, 2)}
    settings = db.execute("SELECT settings FROM plannerConfigs WHERE name='geometric_KPIECE'").fetchone()[0]
    assert "range = 0.625" in settings
    csv_lines = (out / "runs.csv").read_text().splitlines()
    assert len(csv_lines) == 7 and csv_lines[0].startswith("id,benchmark,robot")
    md = (out / "tables.md").read_text()
    assert "| LBTRRT | 0 (2 crashed) |" in md
    png = (out / "S1_ur5_0.5s.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000


def test_cli_smoke_subset_and_bundled_studies_load(cli, tmp_path):
    for name in ("smoke", "thesis-ch6", "aim2017", "icar2017"):
        study = load_study(name)
        assert study.benchmarks
    cfg = tmp_path / "tiny.yaml"
    import yaml

    # 2 s, not the 0.3 s these planners need on an idle machine: the test must not depend on
    # how busy the machine is (at 0.3 s one of three went unsolved with the cores oversubscribed)
    tiny = dict(MINI, time_limits=[2.0], runs=1)
    cfg.write_text(yaml.safe_dump(tiny))
    r = cli("benchmark-planners", cfg, "-o", tmp_path / "out", "--jobs", "2")
    assert r.code == 0, r.stderr
    assert "3 runs (3 solved, 0 crashed)" in r.stderr
    assert json.loads((tmp_path / "out" / "problems.json").read_text())["S1/ur5"]["start"]
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(dict(MINI, planners={"RRTConect": {}})))
    r = cli("benchmark-planners", bad, "-o", tmp_path / "out2")
    assert r.code == 2 and "unknown planner" in r.stderr and "RRTConnect" in r.stderr
