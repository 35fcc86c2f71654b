"""Streaming and resume, the executor-independent half of the Ray work: a driver killed with
SIGKILL mid-run leaves whole records (runs.jsonl, records.jsonl), and `--resume` runs only what
is missing, so the finished study has every record exactly once and the records of an
uninterrupted run (timing fields aside)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from conftest import ROOT, run_grasptool
from test_ray_cluster import EVAL, without_timing

from grasptool.executor import RecordLog

STUDY = {
    "name": "resume-smoke", "runs": 6, "time_limits": [1.0], "seed": 11,
    "benchmarks": [{"name": "S1", "scene": "smoke", "robots": ["ur5"]}],
    "planners": {p: {"skip": True} for p in (
        "SBL", "EST", "BiEST", "ProjEST", "BKPIECE", "LBKPIECE", "RRT", "PDST", "STRIDE", "PRM", "LazyPRM",
        "RRTstar", "PRMstar", "LazyPRMstar", "FMT", "BFMT", "TRRT", "BiTRRT", "SPARS", "SPARStwo", "LBTRRT")},
}  # RRTConnect and KPIECE, 6 runs each: 12 records


def _session(sid: int) -> list[int]:
    """The live processes of a session (the driver and every process it started)."""
    pids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if os.getsid(int(entry.name)) == sid and "Z" not in (entry / "stat").read_text().split(")")[1][:3]:
                    pids.append(int(entry.name))
            except (OSError, IndexError):
                continue
    return pids


def _kill_when(args: list, state: Path, lines: int, timeout: float = 180.0) -> int:
    """Start the CLI, SIGKILL it (the driver alone) once `state` holds `lines` lines; its worker
    processes must then end on their own within a few seconds. Returns the lines held then."""
    proc = subprocess.Popen([sys.executable, "-m", "grasptool", *map(str, args)], cwd=ROOT,
                            env=dict(os.environ, CI="true"), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True)
    try:
        deadline = time.monotonic() + timeout
        while not (state.exists() and state.read_bytes().count(b"\n") >= lines):
            if proc.poll() is not None:
                pytest.fail(f"the run ended before it could be killed: {proc.stderr.read().decode()[-1500:]}")
            assert time.monotonic() < deadline
            time.sleep(0.02)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10)
        deadline = time.monotonic() + 20
        while _session(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert not _session(proc.pid), "worker processes outlived the killed driver"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        for pid in _session(proc.pid):  # none if the test passed; never left behind if it failed
            os.kill(pid, signal.SIGKILL)
        proc.stderr.close()
    return state.read_bytes().count(b"\n")


def test_a_killed_planner_study_resumes_with_every_run_once(tmp_path):
    pytest.importorskip("grasptool.planning._ompl", reason="OMPL extension not built")
    study = tmp_path / "resume-smoke.yaml"
    study.write_text(yaml.safe_dump(STUDY))
    r = run_grasptool("benchmark-planners", study, "-o", tmp_path / "whole", "--no-db")
    assert r.code == 0, r.stderr
    out = tmp_path / "parts"
    kept = _kill_when(["benchmark-planners", study, "-o", out, "--no-db"], out / "runs.jsonl", 3)
    assert kept < 12
    r = run_grasptool("benchmark-planners", study, "-o", out, "--no-db", "--resume")
    assert r.code == 0, r.stderr
    lines = (out / "runs.jsonl").read_text().splitlines()
    ids = [json.loads(x)["id"] for x in lines]
    assert len(ids) == len(set(ids)) == 12
    whole = {json.loads(x)["id"]: without_timing(json.loads(x)) for x in (tmp_path / "whole" / "runs.jsonl").open()}
    assert {json.loads(x)["id"]: without_timing(json.loads(x)) for x in lines} == whole


def test_a_killed_evaluation_resumes_with_every_pose_once(tmp_path):
    whole = tmp_path / "whole"
    r = run_grasptool(*EVAL, "-o", whole)
    assert r.code == 0, r.stderr
    out = tmp_path / "parts"
    kept = _kill_when([*EVAL, "-o", out], out / "records.jsonl", 1)
    assert kept < 4
    r = run_grasptool(*EVAL, "-o", out, "--resume")
    assert r.code == 0, r.stderr
    assert f"resuming: {kept} of 4 poses done" in r.stderr
    got, want = (json.loads((d / "results.json").read_text()) for d in (out, whole))
    keys = [(x["object"], x["pose"], x["algorithm"]) for x in got["records"]]
    assert len(keys) == len(set(keys)) == 4
    assert without_timing(got["records"]) == without_timing(want["records"])
    assert without_timing(got["table"]) == without_timing(want["table"])
    assert not (out / "records.jsonl").exists()  # finished: results.json holds every record
    # other settings are another run: nothing of the first is kept
    r = run_grasptool(*EVAL, "-o", out, "--resume", "--seed", "1", "--poses", "1")
    assert r.code == 0 and "resuming: 0 of 1 poses done" in r.stderr, r.stderr


def test_record_log_drops_a_cut_line_and_keeps_one_entry_per_unit(tmp_path):
    path = tmp_path / "records.jsonl"
    log = RecordLog(path, resume=False)
    log.append("a/0", "f1", records=[1])
    log.append("a/1", "f1", records=[2])
    log.append("a/0", "f1", records=[1])  # a unit finished twice (a retried task) counts once
    log.close()
    with path.open("a") as fh:
        fh.write('{"key": "a/2", "job": "f1", "reco')  # the driver was killed mid-line
    again = RecordLog(path, resume=True)
    again.close()
    assert sorted(again.done) == ["a/0", "a/1"]
    assert again.finished("a/1", "f1") == {"key": "a/1", "job": "f1", "records": [2]}
    assert again.finished("a/1", "f2") is None  # other inputs: run again
    assert path.read_text().count("\n") == 2
    RecordLog(path, resume=False).close()  # without --resume the old state is gone
    assert path.read_text() == ""


@pytest.mark.parametrize("command", [("pca", str(ROOT / "clouds" / "mug_table.pcd")),
                                     ("benchmark-planners", "smoke", "-o", "unused")])
def test_a_ray_address_without_the_ray_executor_is_a_usage_error(cli, command, tmp_path):
    r = cli(*command, "--ray-address", "auto", cwd=tmp_path)
    assert r.code == 2 and "--ray-address needs --executor ray" in r.stderr, r
    assert not (tmp_path / "unused").exists()


def test_the_ray_executor_without_ray_installed_says_how_to_install_it(monkeypatch):
    from grasptool.errors import InputError
    from grasptool.executor import ExecutorSpec, connect

    monkeypatch.setitem(sys.modules, "ray", None)  # what `import ray` meets where Ray is not installed
    with pytest.raises(InputError, match=r"pip install 'grasptool\[ray\]'") as err:
        connect(ExecutorSpec("ray"))
    assert err.value.exit_code == 2


def test_tables_only_tabulates_the_complete_groups_of_a_stopped_study(cli, tmp_path):
    pytest.importorskip("grasptool.planning._ompl", reason="OMPL extension not built")
    study = tmp_path / "two-limits.yaml"
    skip = {p: {"skip": True} for p in STUDY["planners"]} | {"KPIECE": {"skip": True}}
    study.write_text(yaml.safe_dump({**STUDY, "runs": 2, "time_limits": [0.5, 1.0], "planners": skip}))
    out = tmp_path / "out"
    r = cli("benchmark-planners", study, "-o", out, "--no-db")
    assert r.code == 0, r.stderr
    lines = (out / "runs.jsonl").read_text().splitlines()
    assert len(lines) == 4  # RRTConnect, 2 runs at 0.5 s and 2 at 1 s
    (out / "runs.jsonl").write_text("\n".join(lines[:3]) + "\n")  # stopped before the last 1 s run
    for stale in out.glob("*_ur5_*s.*"):
        stale.unlink()
    r = cli("benchmark-planners", study, "-o", out, "--no-db", "--tables-only")
    assert r.code == 0 and "3 of 4 runs done; tables of the 1 complete benchmark/limit groups (2 runs)" in r.stderr, r
    assert (out / "S1_ur5_0.5s.log").exists() and not (out / "S1_ur5_1s.log").exists()
    assert (out / "runs.jsonl").read_text().count("\n") == 3  # nothing was run
    r = cli("benchmark-planners", study, "-o", out, "--no-db", "--resume")
    assert r.code == 0 and (out / "S1_ur5_1s.log").exists(), r.stderr
    r = cli("benchmark-planners", study, "-o", tmp_path / "none", "--tables-only")
    assert r.code == 2 and "no runs to make tables of" in r.stderr, r
