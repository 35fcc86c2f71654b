"""Grasp JSON: schema-valid, byte-identical for the same inputs (apart from timing_s), exact
round trips, clear errors on bad files, atomic writes."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from grasptool.cloud import Cloud
from grasptool.errors import InputError
from grasptool.grasp_types import Grasp, GraspResult, load_gripper
from grasptool.io.clouds import write_cloud
from grasptool.io.grasps import SCHEMA_ID, read_grasps, schema, validation_errors, write_grasps


@pytest.fixture
def setup(tmp_path):
    cloud = Cloud(np.random.default_rng(0).random((50, 3)), frame="world", viewpoint=[0, 0, 1])
    path = tmp_path / "in.pcd"
    write_cloud(path, cloud)
    grasps = [
        Grasp.from_axes([0.0, 0.0, 0.1], [1, 0, 0], [0, 0, -1], 0.05, 0.9, {"xoy_angle": np.float64(0.1), "ok": np.bool_(True)}),
        Grasp.from_axes([0.02, 0.0, 0.1], [0, 1, 0], [0, 0.1, -1], 0.04, 0.5, {"sigma": float("nan"), "n": np.int64(3)}),
    ]
    return dict(cloud=cloud, path=path, grasps=grasps, gripper=load_gripper("lacquey_fetch"))


def _write(out, s, timing=None, grasps=None, reason=None):
    result = GraspResult("pca", s["grasps"] if grasps is None else grasps, timing or {"features": 0.01, "rank": 0.002},
                         reason=reason, extra={"camera_move": [0.0, 0.1, 0.0]})
    return write_grasps(out, result, input_path=s["path"], cloud=s["cloud"], gripper=s["gripper"],
                        config={"seed": 0, "step": 0.005})


def test_schema_is_a_valid_json_schema():
    import jsonschema

    jsonschema.Draft202012Validator.check_schema(schema())


def test_written_file_is_valid_ranked_and_reads_back(tmp_path, setup):
    out = tmp_path / "g.json"
    _write(out, setup)
    doc = json.loads(out.read_text())
    assert validation_errors(doc) == []
    assert doc["schema"] == SCHEMA_ID and doc["status"] == "ok" and doc["reason"] is None
    assert [g["rank"] for g in doc["grasps"]] == [1, 2]
    assert doc["input"]["n_points"] == 50 and doc["input"]["frame"] == "world"
    assert doc["input"]["viewpoint"] == [0.0, 0.0, 1.0] and len(doc["input"]["sha256"]) == 64
    assert doc["gripper"]["name"] == "lacquey_fetch"
    assert doc["timing_s"]["total"] == pytest.approx(0.012)
    assert doc["grasps"][1]["metrics"] == {"n": 3, "sigma": None}
    _, grasps = read_grasps(out)
    for a, b in zip(grasps, setup["grasps"]):
        np.testing.assert_array_equal(a.position, b.position)
        np.testing.assert_array_equal(a.quaternion, b.quaternion)
        assert (a.width, a.score) == (b.width, b.score)


def test_same_inputs_give_the_same_bytes_apart_from_timing(tmp_path, setup):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    _write(a, setup, timing={"features": 0.01})
    _write(b, setup, timing={"features": 0.5})
    da, db = json.loads(a.read_text()), json.loads(b.read_text())
    assert da.pop("timing_s") != db.pop("timing_s")
    assert da == db
    _write(b, setup, timing={"features": 0.01})
    assert a.read_bytes() == b.read_bytes()


def test_no_grasp_result(tmp_path, setup):
    out = tmp_path / "none.json"
    _write(out, setup, grasps=[], reason="no scan line wide enough for the gripper")
    doc, grasps = read_grasps(out)
    assert grasps == [] and doc["status"] == "no_grasp" and "scan line" in doc["reason"]


@pytest.mark.parametrize("mutate,match", [
    (lambda d: d.pop("algorithm"), "'algorithm' is a required property"),
    (lambda d: d.update(status="ok", grasps=[]), "grasps"),
    (lambda d: d["grasps"][0].update(width=-1), "grasps/0/width"),
    (lambda d: d["grasps"][0].update(quaternion=[0, 0, 1]), "grasps/0/quaternion"),
    (lambda d: d.update(surprise=1), "Additional properties"),
])
def test_invalid_files_are_clear_input_errors(tmp_path, setup, mutate, match):
    out = tmp_path / "g.json"
    _write(out, setup)
    doc = json.loads(out.read_text())
    mutate(doc)
    out.write_text(json.dumps(doc))
    with pytest.raises(InputError, match=match) as info:
        read_grasps(out)
    assert str(out) in str(info.value)


def test_schema_violation_on_write_keeps_the_earlier_file(tmp_path, setup):
    out = tmp_path / "g.json"
    _write(out, setup)
    before = out.read_bytes()
    bad = Grasp(np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0]), -0.01, 1.0)  # negative width
    with pytest.raises(RuntimeError, match="schema"):
        _write(out, setup, grasps=[bad])
    assert out.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


unit = st.floats(-1, 1, allow_nan=False)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(pos=st.lists(st.floats(-10, 10, allow_nan=False), min_size=3, max_size=3),
       closing=st.lists(unit, min_size=3, max_size=3), approach=st.lists(unit, min_size=3, max_size=3),
       width=st.floats(0, 0.2), score=st.floats(-1e6, 1e6, allow_nan=False))
def test_property_grasp_round_trip_is_exact(tmp_path, setup, pos, closing, approach, width, score):
    c, a = np.array(closing), np.array(approach)
    if np.linalg.norm(c) < 1e-3 or np.linalg.norm(np.cross(c, a)) < 1e-3:
        return
    g = Grasp.from_axes(pos, c, a, width, score)
    out = tmp_path / "p.json"
    _write(out, setup, grasps=[g])
    (r,) = read_grasps(out)[1]
    np.testing.assert_array_equal(r.position, g.position)
    np.testing.assert_array_equal(r.quaternion, g.quaternion)
    assert r.width == g.width and r.score == g.score


def test_write_json_one_line_items_round_trip(tmp_path):
    from grasptool.io.atomic import write_json

    doc = {"schema": "x/1", "nested": {"a": [1, 2], "b": {"c": None}},
           "records": [{"k": i, "v": [0.5, {"w": "é"}]} for i in range(3)], "empty": [], "n": 3}
    path = tmp_path / "r.json"
    write_json(path, doc, one_line=("records", "empty"))
    text = path.read_text()
    assert json.loads(text) == doc
    lines = text.splitlines()
    assert sum(line.strip().startswith('{"k":') for line in lines) == 3  # one line per record
    assert '"empty": []' in text
    write_json(path, doc)  # without one_line: plain indented JSON, the same document
    assert json.loads(path.read_text()) == doc and len(path.read_text().splitlines()) > len(lines)
