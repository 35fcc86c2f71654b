"""The random antipodal baseline: finds antipodal pairs on a full cloud, seeded, fits the gripper."""

from __future__ import annotations

import numpy as np
import trimesh

from grasptool.cloud import Cloud
from grasptool.grasping import baseline
from grasptool.grasp_types import load_gripper


def _box_cloud():
    m = trimesh.creation.box([0.05, 0.07, 0.10])
    pts, face = trimesh.sample.sample_surface_even(m, 3000, seed=1)
    return Cloud(pts, normals=m.face_normals[face], frame="world", viewpoint=np.array([-0.8, 0.0, 0.6]))


def test_antipodal_grasps_on_a_box():
    cloud, grip = _box_cloud(), load_gripper("robotiq_2f85")
    res = baseline.plan(cloud, grip, baseline.load_config())
    assert res.grasps and res.status == "ok"
    for g in res.grasps:
        assert grip.fits(g.width)
        # closing along a box axis whose faces are within the opening (x: 5 cm or y: 7 cm)
        assert max(abs(g.closing[0]), abs(g.closing[1])) > np.cos(np.radians(baseline.load_config().max_angle_deg))
        assert np.dot(g.approach, g.position - cloud.viewpoint) > 0
    scores = [g.score for g in res.grasps]
    assert scores == sorted(scores, reverse=True)


def test_same_seed_same_grasps_other_seed_differs():
    cloud, grip = _box_cloud(), load_gripper("robotiq_2f85")
    cfg = baseline.load_config()
    a = baseline.plan(cloud, grip, cfg).grasps
    b = baseline.plan(cloud, grip, cfg).grasps
    c = baseline.plan(cloud, grip, cfg.model_copy(update={"seed": 1})).grasps
    assert [g.to_json() for g in a] == [g.to_json() for g in b]
    assert [g.to_json() for g in a] != [g.to_json() for g in c]


def test_no_pair_fits_a_tiny_gripper():
    grip = load_gripper("robotiq_2f85").model_copy(update={"max_opening": 0.02})
    res = baseline.plan(_box_cloud(), grip, baseline.load_config())
    assert res.grasps == [] and res.reason
