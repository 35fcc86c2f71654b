"""evaluate's `pca-move` row: pca's camera move of thesis 3.2.3 carried out by the renderer. On the
bundled milk carton at pose 0 the first view gives pca no grasp; the moved camera's view does, and
that grasp holds."""

from pathlib import Path

import numpy as np

from grasptool.grasp_types import load_gripper
from grasptool.sim.evaluate import PoseJob, algorithm_config, algorithm_module, render_pose, rescanner, run_pose, trial_scene

SIDE = Path("clouds/milk_carton_table.gt.json")


def test_rescanner_sees_the_resting_object_from_the_given_viewpoint():
    job = PoseJob(SIDE, "milk_carton", 0, 0, ("pca-move",), "lacquey_fetch", 1)
    r = render_pose(job)
    rescan = rescanner(job, r)
    centre = r.cloud.points.mean(axis=0)
    vp = centre + np.array([0.0, -0.7, 0.4])
    cloud = rescan(vp)
    np.testing.assert_allclose(cloud.viewpoint, vp)
    assert len(cloud) > 200
    # the points are on the object's side facing the new camera (-y), not the first view's (-x)
    assert np.median(cloud.points[:, 1]) < np.median(r.cloud.points[:, 1])
    assert (cloud.points[:, 2] > r.table.top_z - 0.002).all()
    # the first view's plan finds nothing and proposes the move
    mod = algorithm_module("pca")
    first = mod.plan(r.cloud, load_gripper("lacquey_fetch"),
                     algorithm_config("pca", mod), scene=trial_scene(r.cloud, r.table_plane))
    assert not first.grasps and "camera_move" in first.extra


def test_pca_move_grasps_where_pca_found_none():
    job = PoseJob(SIDE, "milk_carton", 0, 0, ("pca", "pca-move"), "lacquey_fetch", 1)
    pca, moved = run_pose(job)
    assert pca["status"] == "no_grasp"
    assert moved["status"] == "ok" and moved["trials"][0]["success"]
