"""auto's calibration (grasptool.sim.auto_training): per-member logistic fits of held-or-not on the
member's own score, leave-one-object-out picks, and the command line."""

import json

import numpy as np
import pytest

from grasptool.sim import auto_training as at


def _record(algorithm, obj, pose, score=None, held=None, geometry=None):
    rec = {"algorithm": algorithm, "object": obj, "pose": pose, "status": "ok", "trials": []}
    if score is not None:
        metrics = {"learned_score": score} if algorithm == "cshape-learned" else {}
        rec["trials"] = [{"success": bool(held), "grasp": {"score": score, "metrics": metrics}}]
    if geometry:
        rec["auto"] = {"geometry": geometry}
    return rec


def _run(seed=0, objects=8, poses=3):
    """Members on the same poses: cshape-learned's score tells held from failed, random's does not."""
    rng = np.random.default_rng(seed)
    recs = []
    for o in range(objects):
        for p in range(poses):
            s = rng.uniform(0.2, 1.0)
            recs.append(_record("cshape-learned", f"obj{o}", p, s, s > 0.6))
            recs.append(_record("boundary-top", f"obj{o}", p, rng.uniform(0.5, 1), rng.random() < 0.5))
            recs.append(_record("pca-move", f"obj{o}", p) if p == 0 else
                        _record("pca-move", f"obj{o}", p, 0.9, True))
            recs.append(_record("random", f"obj{o}", p, rng.uniform(0.7, 0.9), rng.random() < 0.5))
            recs.append(_record("auto", f"obj{o}", p, geometry={"height": 0.03 + 0.01 * o, "narrow_width": 0.05}))
    return {"corpus": "train", "gripper": "lacquey_fetch", "records": recs}


def test_an_informative_score_gets_a_slope_and_an_uninformative_one_little():
    model = at.fit(at.examples([_run()]))
    assert model["cshape-learned"].coef > 1.0
    assert abs(model["random"].coef) < model["cshape-learned"].coef / 3
    # pca-move held every time it offered a grasp: no slope, the add-one rate
    assert model["pca"].coef == 0.0 and model["pca"].probability(0.1) == pytest.approx(17 / 18)
    assert model["pca"].examples == 16 and model["pca"].held == 16
    lo, hi = model["cshape-learned"].probability([0.3, 0.9])
    assert lo < 0.5 < hi


def test_every_pose_counts_and_the_pick_is_the_best_modelled_member():
    table = at.examples([_run()])
    assert len(table) == 24 and all("pca" not in v for (o, p), v in table.items() if p == 0)
    model = at.fit(table)
    pose = {"cshape-learned": (0.95, 1), "random": (0.8, 0)}
    assert at.pick(pose, model, at.ROWS) == "cshape-learned"
    assert at.pick({}, model, at.ROWS) is None
    loo = at.leave_one_object_out(table)
    assert set(loo) == {f"obj{o}" for o in range(8)}
    total = sum(t["calibrated"][0] for t in loo.values())
    assert all(t["calibrated"][1] == 3 for t in loo.values())
    assert total <= sum(t["any"][0] for t in loo.values())
    assert "| ALL |" in at.loo_markdown(loo)


def test_cli_writes_the_model_with_its_range_and_refuses_bad_input(tmp_path):
    run = tmp_path / "results.json"
    run.write_text(json.dumps(_run()))
    model, report = tmp_path / "cal.json", tmp_path / "loo.md"
    assert at.main([str(run), "--model", str(model), "--report", str(report)]) == 0
    doc = json.loads(model.read_text())
    assert doc["schema"] == "grasptool.auto-calibration/1" and set(doc["members"]) == set(at.ROWS)
    assert doc["provenance"]["range"]["height"] == [pytest.approx(0.03), pytest.approx(0.10)]
    from grasptool.grasping import auto

    members, prov = auto.load_calibration(model)
    assert members["cshape-learned"].metric == "learned_score"
    bad = tmp_path / "bad.json"
    bad.write_text("[1, 2]")
    assert at.main([str(bad), "--model", str(model), "--report", str(report)]) == 2
