"""`evaluate --algorithm auto` on the public objects end to end, and the report that merges runs
of different algorithms (grasptool.sim.eval_public): the same records as one run with all."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from grasptool.errors import InputError
from grasptool.sim import eval_public

CORPUS = "clouds/public/random_urdfs/train"
BASE = ["--corpus", CORPUS, "--objects", "random_urdf_000,random_urdf_004", "--poses", "1", "--top", "1",
        "--hold", "1", "--jobs", "1"]


def _evaluate(out, *args):
    cmd = [sys.executable, "-m", "grasptool.cli", "evaluate", *BASE, "-o", str(out), *args]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return json.loads((out / "results.json").read_text())


def _verdicts(doc):
    return sorted((r["object"], r["pose"], r["algorithm"], r["status"],
                   tuple((t["success"], t["reason"]) for t in r.get("trials", []))) for r in doc["records"])


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("pub")
    a = _evaluate(tmp / "a", "--algorithm", "auto", "--no-baseline")
    b = _evaluate(tmp / "b", "--algorithm", "boundary-top")  # + random
    both = _evaluate(tmp / "both", "--algorithm", "auto,boundary-top")
    return tmp, a, b, both


def test_auto_runs_in_evaluate_and_names_its_member(runs):
    _, a, _, _ = runs
    recs = [r for r in a["records"] if r["algorithm"] == "auto"]
    assert len(recs) == 2 and all(r["status"] in ("ok", "no_grasp") for r in recs)
    assert any(r["status"] == "ok" for r in recs)  # flat 3 cm blobs: boundary-top grasps them


def test_merged_runs_equal_one_run_with_every_algorithm(runs, tmp_path):
    tmp, _, _, both = runs
    doc = eval_public.merge([tmp / "a", tmp / "b"])
    assert doc["algorithms"] == ["auto", "boundary-top", "random"]
    assert _verdicts(doc) == _verdicts(both)
    eval_public.write_part(tmp_path / "train", doc)
    text, data = eval_public.summary({"train": doc})
    assert "| auto |" in text and set(data["top1"]) == {"auto", "boundary-top", "random"}
    row = data["top1"]["auto"]["train"]["all"]
    assert row["poses"] == 2 and 0 <= row["held"] <= 2 and len(row["ci"]) == 2


def test_runs_of_another_set_up_are_not_merged(runs, tmp_path):
    tmp, _, _, _ = runs
    other = _evaluate(tmp_path / "c", "--algorithm", "pca", "--first-pose", "1")
    assert other["first_pose"] == 1
    with pytest.raises(InputError, match="first_pose"):
        eval_public.merge([tmp / "a", tmp_path / "c"])


def test_a_protocol_key_added_since_a_run_does_not_keep_it_apart(runs, tmp_path):
    """A run written before a protocol key existed (the key missing) merges with a run that
    records it at its default; a run with the key at another value is refused."""
    tmp, _, _, _ = runs
    older = json.loads((tmp / "b" / "results.json").read_text())
    assert older["protocol"]["hold_check_every"] is None  # today's default, recorded
    del older["protocol"]["hold_check_every"]
    (tmp_path / "older").mkdir()
    (tmp_path / "older" / "results.json").write_text(json.dumps(older))
    doc = eval_public.merge([tmp / "a", tmp_path / "older"])
    assert doc["algorithms"] == ["auto", "boundary-top", "random"]
    older["protocol"]["hold_check_every"] = 0.5
    (tmp_path / "older" / "results.json").write_text(json.dumps(older))
    with pytest.raises(InputError, match="protocol"):
        eval_public.merge([tmp / "a", tmp_path / "older"])


def test_a_merge_says_which_run_each_algorithm_came_from(runs, tmp_path):
    tmp, a, b, _ = runs
    doc = eval_public.merge([tmp / "a", tmp / "b"])
    assert [(r["name"], r["algorithms"]) for r in doc["merged_runs"]] == [("a", ["auto"]), ("b", ["boundary-top", "random"])]
    assert [r["trials"] for r in doc["merged_runs"]] == [a["trials"], b["trials"]]
    # a merge of a merge keeps the runs, and a run whose records were all superseded drops out
    (tmp_path / "m").mkdir()
    (tmp_path / "m" / "results.json").write_text(json.dumps(doc))
    again = eval_public.merge([tmp / "b", tmp_path / "m"])
    assert [(r["name"], r["algorithms"]) for r in again["merged_runs"]] == [("b", ["boundary-top", "random"]), ("a", ["auto"])]


def test_rows_run_again_go_in_place_keeping_the_folders_order(runs, tmp_path):
    """`--into DIR RUN`: the re-run rows replace theirs, the other rows and the committed order of
    algorithms stay, and the folder is rewritten."""
    import shutil

    tmp, _, b, both = runs
    committed = tmp_path / "committed"
    shutil.copytree(tmp / "both", committed)
    order = json.loads((committed / "results.json").read_text())["algorithms"]
    assert eval_public.main(["--into", str(committed), str(tmp / "b")]) == 0
    doc = json.loads((committed / "results.json").read_text())
    assert doc["algorithms"] == order == ["auto", "boundary-top", "random"]
    assert [(r["name"], r["algorithms"]) for r in doc["merged_runs"]] == [("b", ["boundary-top", "random"]),
                                                                         ("committed", ["auto"])]
    assert _verdicts(doc) == _verdicts(both)  # the same trials: deterministic runs
    assert (committed / "success.md").exists()
    assert eval_public.main(["--into", str(tmp_path / "nowhere"), str(tmp / "b")]) == 2
