"""The vectorised search computes what the literal per-candidate loop (thesis steps as written,
convex hulls and all) computes."""

from __future__ import annotations

import numpy as np

from grasptool.corpus.objects import make
from grasptool.grasping import cshape as C
from grasptool.grasping.cshape.config import CShapeConfig
from grasptool.grasping.cshape.reference import evaluate_normal_loop, plan_reference
from grasptool.grasp_types import load_gripper
from test_cshape_scenes import shot

FETCH = load_gripper("lacquey_fetch")


def test_vectorised_equals_loop():
    cloud, _ = shot(make("golden_box"), yaw=30.0)
    cfg = CShapeConfig(mode="best", table={"mode": "plane", "plane": (0.0, 0.0, 1.0, 0.0)})
    scene, (sel, nrm, axes), _ = C.prepare(cloud, FETCH, cfg, {}, {})
    reasons = set()
    for i in range(len(sel)):
        p = scene.points[sel[i]]
        a = C.evaluate_normal(scene, p, nrm[i], axes[i])
        b = evaluate_normal_loop(scene, p, nrm[i], axes[i])
        assert list(a["reason"]) == list(b["reason"]), i
        assert np.allclose(a["zc"], b["zc"], atol=1e-12)
        assert list(a["coll_visible"]) == list(b["coll_visible"]) and list(a["coll_unseen"]) == list(b["coll_unseen"])
        reasons |= {C.REASONS[r] for r in a["reason"]}
    assert {"ok", "collision", "collision_unseen", "table"} <= reasons  # the comparison covers them
    ga = C.plan(cloud, FETCH, cfg).grasps
    gb = plan_reference(cloud, FETCH, cfg).grasps
    assert len(ga) == len(gb) > 0
    for x, y in zip(ga, gb):
        assert np.allclose(x.position, y.position) and np.allclose(x.quaternion, y.quaternion)
