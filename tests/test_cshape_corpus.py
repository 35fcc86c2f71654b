"""Every grasp `cshape` returns on the bundled corpus (clouds/, rendered with ground-truth
sidecars) is checked against the object's true mesh: within the gripper's opening, free of
collision with the mesh and the table on approach, and antipodal per friction coefficient μ
(GraspNet-1Billion style). The fractions per μ are reported (printed; run with -s) and
recorded as test properties."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from grasptool.grasping.cshape import plan
from grasptool.grasping.cshape.config import CShapeConfig
from grasptool.grasping.quality import MUS, MeshChecker, check_grasps
from grasptool.grasp_types import load_gripper
from grasptool.io.clouds import read_cloud
from grasptool.io.meshes import load_sidecar

ROOT = Path(__file__).resolve().parent.parent
THESIS = ["spray_bottle", "pistol", "electric_drill", "table_tennis_racket", "water_bottle", "telephone_handset",
          "milk_carton", "kinect", "shampoo_bottle"]
GOLDEN = ["golden_cylinder", "golden_box", "golden_sphere", "golden_plate"]
FETCH = load_gripper("lacquey_fetch")
FLAT = {"pistol", "table_tennis_racket", "golden_plate"}


def corpus_cases():
    clouds = ROOT / "clouds"
    return [n for n in THESIS + GOLDEN if (clouds / f"{n}_table.pcd").exists()]


def test_the_corpus_is_there():
    assert len(corpus_cases()) == len(THESIS + GOLDEN), "build it with `make clouds`"


@pytest.fixture(scope="module")
def results():
    rows = {}
    for name in corpus_cases():
        path = ROOT / "clouds" / f"{name}_table.pcd"
        cloud, gt = read_cloud(path), load_sidecar(path)
        obj = cloud.select(gt.object_mask())  # the segmented object, as the algorithm gets it
        checker = MeshChecker(gt.mesh(), gt.table_plane)
        table = {"mode": "plane", "plane": tuple(gt.table_plane)}
        per = {}
        for mode in ("first", "best"):
            res = plan(obj, FETCH, CShapeConfig(mode=mode, table=table))
            per[mode] = (res, check_grasps(res.grasps, checker, FETCH))
        # the unsegmented cloud: the table is found by RANSAC and must be respected
        raw = plan(cloud, FETCH, CShapeConfig(mode="first"))
        per["raw"] = (raw, check_grasps(raw.grasps, checker, FETCH))
        rows[name] = per
    return rows


def test_every_grasp_fits_and_is_collision_free(results):
    for name, per in results.items():
        for mode, (res, checks) in per.items():
            for g, c in zip(res.grasps, checks):
                assert c["width_ok"], (name, mode, g.width)
                assert c["collision_free"], (name, mode, g.metrics, c)


def test_grasps_are_found_and_antipodal_fractions(results, record_property):
    found = {mode: sum(bool(per[mode][0].grasps) for per in results.values()) for mode in ("first", "best", "raw")}
    report = {"objects": len(results), "with_grasp": found}
    for mode in ("first", "best"):
        checks = [c for per in results.values() for c in per[mode][1][:1]]  # the top grasp per object
        report[f"top_grasp_antipodal_{mode}"] = {str(mu): float(np.mean([c["antipodal"][str(mu)] for c in checks]))
                                                 for mu in MUS} if checks else None
        allc = [c for per in results.values() for c in per[mode][1]]
        report[f"all_grasps_antipodal_{mode}"] = {str(mu): float(np.mean([c["antipodal"][str(mu)] for c in allc]))
                                                  for mu in MUS} if allc else None
    print("\ncshape corpus quality:", json.dumps(report, indent=1))
    record_property("cshape_corpus_quality", json.dumps(report))
    # Objects lying flat (the pistol on its side, the racket, the plate: 2.5-3 cm thick) have
    # none: the C's horns would go through the table. Every other object has one.
    for name, per in results.items():
        if name not in FLAT:
            for mode in ("first", "best", "raw"):
                assert per[mode][0].grasps, (name, mode, per[mode][0].reason)
        else:
            assert per["best"][0].extra["rejected"]["table"] > 0
    top = report["top_grasp_antipodal_best"]
    assert top["0.8"] >= 0.5  # most best-ranked grasps hold at high friction
    assert all(top[str(a)] <= top[str(b)] for a, b in zip(MUS, MUS[1:]))  # monotone in μ
