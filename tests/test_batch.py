"""Batch contract: output naming, bad inputs isolated, worst exit code, parallel == serial."""

from pathlib import Path

import pytest

from grasptool.batch import Job, expand_inputs, plan_outputs, run_batch
from grasptool.errors import InputError, NoResultError, OutputError


def test_one_input_output_is_a_file(tmp_path):
    jobs = plan_outputs([Path("a/x.pcd")], str(tmp_path / "out.json"), ".json", str(tmp_path / "l.mcap"))
    assert jobs == [Job(Path("a/x.pcd"), tmp_path / "out.json", tmp_path / "l.mcap")]


def test_several_inputs_output_is_a_directory_named_after_inputs(tmp_path):
    jobs = plan_outputs([Path("a/x.pcd"), Path("b/y.ply")], str(tmp_path / "res"), ".json", str(tmp_path / "logs"))
    assert [j.output.name for j in jobs] == ["x.json", "y.json"]
    assert [j.log.name for j in jobs] == ["x.mcap", "y.mcap"]


def test_same_stems_in_different_folders_do_not_collide(tmp_path):
    jobs = plan_outputs([Path("a/x.pcd"), Path("b/x.pcd")], str(tmp_path), ".json")
    assert len({j.output for j in jobs}) == 2


def test_several_inputs_and_output_file_is_an_error(tmp_path):
    f = tmp_path / "exists.json"
    f.write_text("{}")
    with pytest.raises(OutputError, match="directory"):
        plan_outputs([Path("x.pcd"), Path("y.pcd")], str(f), ".json")


def test_directory_input_expands_to_cloud_files(tmp_path):
    for name in ("b.pcd", "a.ply", "notes.txt"):
        (tmp_path / name).write_text("")
    assert [p.name for p in expand_inputs([str(tmp_path)])] == ["a.ply", "b.pcd"]
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(InputError, match="no input files"):
        expand_inputs([str(empty)])


def _job(job: Job) -> int:
    name = job.input.name
    if name.startswith("bad"):
        raise InputError(f"{job.input}: bad file")
    if name.startswith("none"):
        raise NoResultError(f"{job.input}: nothing")
    if name.startswith("crash"):
        raise RuntimeError("boom")
    job.output.parent.mkdir(parents=True, exist_ok=True)
    job.output.write_text(name)
    return 0


@pytest.mark.parametrize("jobs_n", [1, 2])
def test_bad_input_is_reported_and_the_rest_processed(tmp_path, capsys, jobs_n):
    names = ["ok1.pcd", "bad.pcd", "ok2.pcd", "none.pcd"]
    planned = plan_outputs([Path(n) for n in names], str(tmp_path), ".json")
    code = run_batch(planned, _job, jobs_n)
    assert code == 2
    assert (tmp_path / "ok1.json").read_text() == "ok1.pcd" and (tmp_path / "ok2.json").exists()
    err = capsys.readouterr().err
    assert "bad.pcd: bad file" in err and "none.pcd: nothing" in err


def test_exit_codes_worst_wins(tmp_path):
    assert run_batch(plan_outputs([Path("ok.pcd")], str(tmp_path / "o.json"), ".json"), _job) == 0
    assert run_batch(plan_outputs([Path("ok.pcd"), Path("none.pcd")], str(tmp_path), ".json"), _job) == 3
    assert run_batch(plan_outputs([Path("crash.pcd"), Path("bad.pcd")], str(tmp_path), ".json"), _job) == 1
