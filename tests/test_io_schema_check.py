"""The schema check of the JSON files we write and read: jsonschema-rs gives the verdict (it
imports in milliseconds), jsonschema the messages of a failing document. Here the two are held
to the same verdict on mutated grasp and scene-grasp documents (hypothesis: keys dropped or
added, values replaced by any JSON value), and a failing document still gets jsonschema's words."""

from __future__ import annotations

import copy
import json

import jsonschema
import jsonschema_rs
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import ROOT
from grasptool.cloud import Cloud
from grasptool.grasp_types import Grasp, GraspResult, load_gripper
from grasptool.io import grasps as grasp_io
from grasptool.io import scene_grasps
from grasptool.scene import SceneContext

json_values = st.recursive(
    st.none() | st.booleans() | st.integers(-10**20, 10**20) | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(max_size=8) | st.sampled_from(["ok", "no_result", "camera", "grasptool.grasps/1", "0" * 64]),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=3),
    max_leaves=8)


def _grasp_doc() -> dict:
    cloud = Cloud(np.random.default_rng(0).random((50, 3)), frame="world", viewpoint=[0, 0, 1])
    grasps = [Grasp.from_axes([0.0, 0.0, 0.1], [1, 0, 0], [0, 0, -1], 0.05, 0.9, {"sigma": 0.1}),
              Grasp.from_axes([0.02, 0.0, 0.1], [0, 1, 0], [0, 0.1, -1], 0.04, 0.5, {"n": 3})]
    result = GraspResult("cshape", grasps, {"search": 0.01}, extra={"k": [1, 2]})
    scene = SceneContext(frame="world", up=[0, 0, 1], table=[0, 0, 1, 0])
    doc = grasp_io.grasps_document(result, input_path=None, cloud=cloud, gripper=load_gripper("lacquey_fetch"),
                                   config={"seed": 0}, scene=scene)
    return json.loads(grasp_io.dumps(doc))


@pytest.fixture(scope="module")
def documents(tmp_path_factory):
    from conftest import run_grasptool

    out = tmp_path_factory.mktemp("scene") / "scene.json"
    r = run_grasptool("grasp", ROOT / "clouds" / "kinect_table.pcd", "--algorithm", "pca", "-o", out)
    assert r.code in (0, 3), r.stderr
    return {"grasps": (_grasp_doc(), grasp_io.schema()), "scene_grasps": (json.loads(out.read_text()), scene_grasps.schema())}


def _paths(doc, prefix=()):
    """Every (path, container) in the document: where a mutation can happen."""
    yield prefix
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield from _paths(v, prefix + (i,))


def _mutate(doc, path, how, value):
    doc = copy.deepcopy(doc)
    if not path:
        return value
    parent = doc
    for p in path[:-1]:
        parent = parent[p]
    last = path[-1]
    if how == "delete":
        del parent[last]
    elif how == "add" and isinstance(parent, dict):
        parent["extra_key"] = value
    else:
        parent[last] = value
    return doc


@pytest.mark.parametrize("kind", ["grasps", "scene_grasps"])
def test_the_two_validators_agree_on_mutated_documents(documents, kind):
    doc, schema = documents[kind]
    fast, full = jsonschema_rs.validator_for(schema), jsonschema.Draft202012Validator(schema)
    assert fast.is_valid(doc) and not list(full.iter_errors(doc))
    paths = list(_paths(doc))

    @settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(i=st.integers(0, len(paths) - 1), how=st.sampled_from(["delete", "replace", "add"]), value=json_values)
    def check(i, how, value):
        bad = _mutate(doc, paths[i], how, value)
        assert fast.is_valid(bad) == (not list(full.iter_errors(bad))), (paths[i], how, value)

    check()


def test_a_failing_document_gets_jsonschemas_messages():
    doc = _grasp_doc()
    doc["status"] = "maybe"
    del doc["grasps"][0]["width"]
    problems = grasp_io.validation_errors(doc)
    words = sorted(f"{'/'.join(map(str, e.absolute_path)) or '(top level)'}: {e.message}"
                   for e in jsonschema.Draft202012Validator(grasp_io.schema()).iter_errors(doc))
    assert problems and sorted(problems) == words
    assert grasp_io.validation_errors(_grasp_doc()) == []
    doc = _grasp_doc()
    doc["input"]["n_points"] = 10**30  # past 64 bits: jsonschema decides
    assert grasp_io.validation_errors(doc) == []
