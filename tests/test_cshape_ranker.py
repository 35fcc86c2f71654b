"""The learned C-shape order: features, model file, training table, leave-one-object-out, and the
planner's rank "learned" (grasptool/grasping/cshape/ranker.py, grasptool/sim/ranker_training.py)."""

import json

import numpy as np
import pytest

from grasptool.corpus.objects import make
from grasptool.errors import ConfigError
from grasptool.grasping.cshape import plan
from grasptool.grasping.cshape.config import CShapeConfig
from grasptool.grasping.cshape.ranker import FEATURES, feature_matrix, load_model, reorder
from grasptool.grasp_types import load_gripper
from grasptool.sim import ranker_training as rt
from test_cshape_scenes import shot

FETCH = load_gripper("lacquey_fetch")


def _metrics(arm, height=0.05, sigma=0.1):
    return {"gravity_arm": arm, "spin_lever": arm / 2, "tilt_lever": arm / 3, "across_load": 1.0, "sigma": sigma,
            "variance": 0.001, "contact_width": 0.05, "extent": 0.055, "enclosed_points": 40, "side_points": 12,
            "round": False, "closing_up": 0.1, "approach_up": -0.2, "height": height, "object_height": 0.1}


def test_features_are_relative_to_the_most_central_candidate():
    X = feature_matrix([_metrics(0.01), _metrics(0.03, height=0.08)])
    col = {f: i for i, f in enumerate(FEATURES)}
    assert X.shape == (2, len(FEATURES))
    assert X[:, col["arm_excess"]] == pytest.approx([0.0, 0.02])
    assert X[:, col["relative_height"]] == pytest.approx([0.5, 0.8])
    assert X[0, col["log_enclosed"]] == pytest.approx(np.log1p(40))


def _synthetic_run(objects=("a", "b", "c"), poses=6, seed=0):
    """An evaluate document whose trials hold exactly when the grasp is low on the object."""
    rng = np.random.default_rng(seed)
    records = []
    for o in objects:
        for k in range(poses):
            trials = []
            for arm in np.sort(rng.uniform(0.0, 0.05, 8)):
                h = float(rng.uniform(0.01, 0.09))
                trials.append({"success": h < 0.05, "reason": None if h < 0.05 else "dropped_on_lift",
                               "grasp": {"metrics": _metrics(float(arm), height=h)}})
            records.append({"object": o, "pose": k, "algorithm": rt.SOURCE, "status": "ok", "fits_gripper": True,
                            "trials": trials})
    records.append({"object": "flat", "pose": 0, "algorithm": rt.SOURCE, "status": "ok", "fits_gripper": False,
                    "trials": trials})
    return {"records": records, "gripper": "lacquey_fetch"}


def test_a_model_learns_what_holds_and_reorders_only_its_shortlist(tmp_path):
    rows = rt.trials_table(_synthetic_run())
    assert len(rows) == 3 * 6 * 8  # the object that does not fit the gripper is left out
    model = rt.fit(rows, shortlist=5)
    path = tmp_path / "m.json"
    path.write_text(json.dumps(model.to_json()))
    again = load_model(path)
    metrics = [_metrics(0.01 * i, height=0.09 - 0.01 * i) for i in range(8)]
    X = feature_matrix(metrics)
    assert again.score(X) == pytest.approx(model.score(X))
    order = reorder(metrics, again)
    assert order[:5] == [4, 3, 2, 1, 0]  # lower grasps first: what held in training
    assert order[5:] == [5, 6, 7]  # beyond the shortlist: gravity order
    assert metrics[4]["learned_score"] > 0.5 > metrics[0]["learned_score"]


def test_training_table_round_trips_through_csv(tmp_path):
    rows = rt.trials_table(_synthetic_run(objects=("a",), poses=2))
    rt.write_table(rows, tmp_path / "t.csv")
    back = rt.read_table(tmp_path / "t.csv")
    assert [r["success"] for r in back] == [r["success"] for r in rows]
    assert back[3]["relative_height"] == pytest.approx(rows[3]["relative_height"], rel=1e-8)


def test_leave_one_object_out_never_trains_on_the_object_it_scores(monkeypatch):
    rows = rt.trials_table(_synthetic_run())
    seen = []
    fit = rt.fit
    monkeypatch.setattr(rt, "fit", lambda r, s, *a: seen.append({x["object"] for x in r}) or fit(r, s, *a))
    table = rt.leave_one_object_out(rows, shortlist=8)
    assert seen == [{"b", "c"}, {"a", "c"}, {"a", "b"}]
    for obj, t in table.items():
        assert t["learned"][1] == t["gravity"][1] == 6
        assert t["learned"][0] >= t["gravity"][0]  # the rule is learnable across objects
        assert t["any"][0] >= t["learned"][0]
    assert "| ALL |" in rt.loo_markdown(table)


def test_training_needs_both_outcomes():
    rows = [r | {"success": 1} for r in rt.trials_table(_synthetic_run(objects=("a",), poses=1))]
    with pytest.raises(ValueError, match="nothing to learn"):
        rt.fit(rows, 5)


def test_a_model_file_of_another_kind_or_version_is_refused(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"schema": "something/1"}))
    with pytest.raises(ConfigError, match="not a C-shape ranker"):
        load_model(bad)
    model = rt.fit(rt.trials_table(_synthetic_run()), 5).to_json()
    model["features"] = model["features"][:-1]
    bad.write_text(json.dumps(model))
    with pytest.raises(ConfigError, match="retrain"):
        load_model(bad)
    (tmp_path / "cut.json").write_text('{"schema": ')
    with pytest.raises(ConfigError, match="cannot read"):
        load_model(tmp_path / "cut.json")


def test_rank_learned_reorders_the_central_shortlist_with_the_bundled_model():
    cloud, _ = shot(make("water_bottle"), table=True)
    table = {"mode": "plane", "plane": (0.0, 0.0, 1.0, 0.0)}
    gravity = plan(cloud, FETCH, CShapeConfig(mode="best", rank="gravity", top_k=50, table=table))
    learned = plan(cloud, FETCH, CShapeConfig(mode="best", rank="learned", top_k=50, table=table))
    model = load_model()
    n = min(model.shortlist, len(gravity.grasps))
    key = lambda g: tuple(np.round(g.position, 9))  # noqa: E731
    assert n >= 2
    assert {key(g) for g in learned.grasps[:n]} == {key(g) for g in gravity.grasps[:n]}
    assert [key(g) for g in learned.grasps[n:]] == [key(g) for g in gravity.grasps[n:]]
    scores = [g.metrics["learned_score"] for g in learned.grasps[:n]]
    assert scores == sorted(scores, reverse=True)


def test_training_command_writes_model_table_and_report(tmp_path, capsys):
    run = tmp_path / "results.json"
    run.write_text(json.dumps(_synthetic_run()))
    model, report = tmp_path / "model.json", tmp_path / "report"
    assert rt.main([str(run), "--model", str(model), "--report", str(report), "--shortlist", "8"]) == 0
    m = load_model(model)
    assert m.shortlist == 8 and m.provenance["examples"] == 3 * 6 * 8 and m.provenance["objects"] == ["a", "b", "c"]
    assert len(rt.read_table(report / "trials.csv")) == 3 * 6 * 8
    assert "| ALL |" in (report / "loo.md").read_text()


def test_training_command_refuses_a_run_without_examples(tmp_path, capsys):
    empty = tmp_path / "results.json"
    empty.write_text(json.dumps({"records": [{"algorithm": "pca", "status": "ok", "trials": []}]}))
    assert rt.main([str(empty), "--model", str(tmp_path / "m.json"), "--report", str(tmp_path / "r")]) == 2
    assert "no executed cshape-gravity trials" in capsys.readouterr().err
    cut = tmp_path / "cut.json"
    cut.write_text('{"records": [')
    assert rt.main([str(cut), "--model", str(tmp_path / "m.json"), "--report", str(tmp_path / "r")]) == 2
    assert "not an evaluate results.json" in capsys.readouterr().err
    assert not (tmp_path / "m.json").exists() and not (tmp_path / "r").exists()


def test_gravity_sigma_order_is_one_function_for_planner_and_training():
    from grasptool.grasping.cshape import balanced_head_order

    # the three most central by σ, the fourth stays last; equal σ keeps gravity order
    assert balanced_head_order([0.3, 0.1, 0.2, 0.05], [0.01, 0.02, 0.03, 0.04], 3) == [1, 2, 0, 3]
    assert balanced_head_order([0.1, 0.1], [0.02, 0.02], 5) == [0, 1]
    rows = [{"rank": i, "sigma_order": s, "gravity_arm": 0.01 * i, "success": int(i == 1)}
            for i, s in enumerate([0.3, 0.1, 0.2])]
    assert rt.picks(rows, None, 15) == {"gravity": 0, "gravity-sigma": 1, "any": 1}
