"""The learned order's training takes several inputs: evaluate runs and earlier training tables."""

from __future__ import annotations

import json

import numpy as np

from grasptool.grasping.cshape.ranker import load_model
from grasptool.sim import ranker_training as rt
from test_cshape_ranker import _synthetic_run


def test_the_committed_table_retrains_the_committed_model(repo_root, tmp_path):
    """trials.csv is the whole training set of configs/models/cshape_ranker.json: retraining on it
    gives the same model (the fit is deterministic)."""
    model = tmp_path / "m.json"
    assert rt.main([str(repo_root / "results" / "ranker" / "trials.csv"), "--model", str(model),
                    "--report", str(tmp_path / "r")]) == 0
    got, want = load_model(model), load_model(repo_root / "configs" / "models" / "cshape_ranker.json")
    assert list(got.features) == list(want.features) and got.shortlist == want.shortlist
    assert np.allclose(got.coef, want.coef, atol=1e-6) and abs(got.intercept - want.intercept) < 1e-6


def test_a_run_and_a_table_train_one_model_with_a_row_per_input(tmp_path):
    run = tmp_path / "collect-a" / "results.json"
    run.parent.mkdir()
    run.write_text(json.dumps(_synthetic_run()))
    first = tmp_path / "first"
    assert rt.main([str(run), "--model", str(tmp_path / "a.json"), "--report", str(first)]) == 0
    # the same examples again under other object names, from the table the first training wrote
    table = tmp_path / "collect-b" / "trials.csv"
    table.parent.mkdir()
    table.write_text((first / "trials.csv").read_text().replace("\na,", "\nx,").replace("\nb,", "\ny,")
                     .replace("\nc,", "\nz,"))
    both = tmp_path / "both"
    assert rt.main([str(run), str(table), "--model", str(tmp_path / "ab.json"), "--report", str(both)]) == 0
    prov = load_model(tmp_path / "ab.json").provenance
    assert prov["objects"] == ["a", "b", "c", "x", "y", "z"] and prov["examples"] == 2 * 3 * 6 * 8
    # named without the machine's folders
    assert [i.get("table") or i.get("results") for i in prov["inputs"]] == ["collect-a/results.json",
                                                                            "collect-b/trials.csv"]
    loo = (both / "loo.md").read_text()
    assert "| ALL collect-a |" in loo and "| ALL collect-b |" in loo
    assert len(rt.read_table(both / "trials.csv")) == 2 * len(rt.read_table(first / "trials.csv"))
