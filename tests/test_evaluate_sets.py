"""`evaluate --set ALGORITHM.KEY=VALUE`: an algorithm's config keys reach it and its variants, a bad
key fails before any trial, and --top-k raises whatever an algorithm calls its grasp count."""

from __future__ import annotations

import json
import shutil

from conftest import run_grasptool
from grasptool.sim.evaluate import algorithm_config, algorithm_module
from test_ray_cluster import without_timing


def test_sets_reach_the_algorithm_and_its_variants():
    sets = {"cshape": {"gravity_shortlist": 7}}
    for name in ("cshape", "cshape-best", "cshape-learned"):
        cfg = algorithm_config(name, algorithm_module(name), sets)
        assert cfg.gravity_shortlist == 7
    # the variant's own keys stay
    assert algorithm_config("cshape-learned", algorithm_module("cshape-learned"), sets).rank == "learned"
    assert algorithm_config("boundary", algorithm_module("boundary"), sets) == \
        algorithm_config("boundary", algorithm_module("boundary"))


def test_top_k_raises_each_algorithms_own_grasp_count():
    boundary = algorithm_config("boundary", algorithm_module("boundary"), None, top_k=25)
    assert boundary.max_grasps == 25  # boundary calls it max_grasps
    assert algorithm_config("cshape", algorithm_module("cshape"), None, top_k=25).top_k == 25
    default = algorithm_config("boundary", algorithm_module("boundary"))
    assert algorithm_config("boundary", algorithm_module("boundary"), None, top_k=1).max_grasps == default.max_grasps


def _evaluate(out, *extra):
    return run_grasptool("evaluate", "--algorithm", "cshape-learned", "--no-baseline", "--objects", "golden_box",
                         "--poses", "1", "--top-k", "1", "--hold", "0.5", "--jobs", "1", "-o", out, *extra)


def test_a_bad_algorithm_key_fails_before_any_trial(tmp_path):
    res = _evaluate(tmp_path / "bad", "--set", "cshape.no_such_key=1")
    assert res.code == 2 and "no_such_key" in res.stderr
    assert not (tmp_path / "bad").exists()
    res = _evaluate(tmp_path / "bad", "--set", "nothing.key=1")
    assert res.code == 2 and "SECTION one of" in res.stderr


def test_the_learned_model_can_be_swapped(repo_root, tmp_path):
    model = tmp_path / "model.json"
    shutil.copy(repo_root / "configs" / "models" / "cshape_ranker.json", model)
    assert _evaluate(tmp_path / "default").code == 0
    res = _evaluate(tmp_path / "swapped", "--set", f"cshape.learned_model={model}")
    assert res.code == 0, res.stderr
    a, b = (json.loads((tmp_path / d / "results.json").read_text()) for d in ("default", "swapped"))
    assert b["algorithm_overrides"] == {"cshape": {"learned_model": str(model)}}
    assert without_timing(a["records"]) == without_timing(b["records"])
    # a model that is not one fails before any trial
    model.write_text("{}")
    res = _evaluate(tmp_path / "broken", "--set", f"cshape.learned_model={model}")
    assert res.code == 2 and "ranker model" in res.stderr and not (tmp_path / "broken").exists()
