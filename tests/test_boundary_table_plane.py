"""boundary `main_plane: table`: the grasps lie in the table's plane and approach straight down
onto it, whatever the camera's tilt; without a table the thesis's OBB plane is kept."""

import numpy as np
from scipy.spatial.transform import Rotation

from grasptool.cloud import Cloud
from grasptool.grasping import boundary
from grasptool.grasp_types import load_gripper
from grasptool.io.clouds import read_cloud
from grasptool.io.meshes import load_sidecar


def test_table_plane_grasps_approach_along_the_tables_normal():
    path = "clouds/table_tennis_racket_table.pcd"
    gt = load_sidecar(path)
    cloud = read_cloud(path).select(gt.labels > 0)
    gripper = load_gripper("lacquey_fetch")
    # the whole scene turned by 20 degrees: the table's normal is no longer z
    R = Rotation.from_euler("xy", [20, -10], degrees=True).as_matrix()
    turned = Cloud(cloud.points @ R.T, viewpoint=R @ cloud.viewpoint)
    n = R @ np.array([0.0, 0.0, 1.0])
    plane = [*n, 0.0]
    cfg = boundary.load_config(None, {"main_plane": "table", "table_plane": plane})
    result = boundary.plan(turned, gripper, cfg)
    assert result.grasps, result.reason
    for g in result.grasps:
        np.testing.assert_allclose(g.approach, -n, atol=1e-9)
        assert abs(g.closing @ n) < 1e-9  # closing within the table's plane
        assert g.position @ n > 0  # the fingertips stay above the table
    # without a table the same setting keeps the OBB's plane
    free = boundary.plan(turned, gripper, boundary.load_config(None, {"main_plane": "table"}))
    obb = boundary.plan(turned, gripper, boundary.load_config(None, {}))
    assert [g.position.tolist() for g in free.grasps] == [g.position.tolist() for g in obb.grasps]


def test_open_fingertips_clear_the_table_and_close_low_on_a_flat_object():
    """In the table's plane the tips close at table_tip_fraction of the object's height above
    the table, and the open tips, which lead the closed ones by the fingers' swing, stay at least
    table_tip_clearance above it (3 mm tips met the table on the approach)."""
    import trimesh

    from grasptool.config import load_model
    from grasptool.corpus.build import DEFAULT_CONFIG, CorpusConfig, _at_resolution
    from grasptool.perception.scan import SceneObject, load_camera, place_on_table, render

    mesh = trimesh.creation.box((0.09, 0.05, 0.03))  # a 3 cm slab lying flat
    corpus = load_model(CorpusConfig, DEFAULT_CONFIG, {})
    obj = [SceneObject("slab", mesh, place_on_table(mesh, top_z=0.0))]
    view = _at_resolution(corpus.single, corpus.resolution)
    scan = render(obj, load_camera(view.camera), view.pose(obj), table=corpus.table, seed=0)
    cloud = scan.cloud.select(scan.labels > 0)
    gripper = load_gripper("lacquey_fetch")
    cfg = boundary.load_config(None, {"main_plane": "table", "table_plane": [0.0, 0.0, 1.0, 0.0]})
    result = boundary.plan(cloud, gripper, cfg)
    assert result.grasps, result.reason
    top = np.percentile(cloud.points[:, 2], 98)
    for g in result.grasps:
        lead = float(gripper.tip_lead(g.width))
        assert g.position[2] - lead >= cfg.table_tip_clearance - 1e-9
        assert g.position[2] <= max(cfg.table_tip_clearance + lead, cfg.table_tip_fraction * top) + 0.003
        assert boundary.clears_table(g, gripper, cfg)


def test_tip_lead_of_swinging_fingers_and_parallel_jaws():
    gripper = load_gripper("lacquey_fetch")
    L, w_max = gripper.finger_depth, gripper.max_opening
    assert float(gripper.tip_lead(w_max)) == 0.0  # fully open: no swing yet
    w = np.linspace(0.0, w_max, 12)
    lead = gripper.tip_lead(w)
    assert np.all(np.diff(lead) <= 0)  # the narrower the grasp, the further the hand goes in
    theta = np.arcsin((w_max - w) / (2 * L))
    np.testing.assert_allclose(lead, L * (1 - np.cos(theta)), atol=1e-12)
    jaws = gripper.model_copy(update={"kind": "parallel"})
    assert np.all(jaws.tip_lead(w) == 0)


def test_obb_plane_grasps_of_a_thin_object_are_raised_not_dropped_by_the_swing():
    """In the thesis's OBB plane the tips of the 2.5 cm racket would stop 3 mm above the table;
    the open fingers go in Gripper.tip_lead further, so the tips are raised until those stay
    tip_clearance above it, and every grasp still clears the table."""
    path = "clouds/table_tennis_racket_table.pcd"
    gt = load_sidecar(path)
    cloud = read_cloud(path).select(gt.labels > 0)
    gripper = load_gripper("lacquey_fetch")
    plane = list(gt.table["plane"])
    cfg = boundary.load_config(None, {"table_plane": plane})
    result = boundary.plan(cloud, gripper, cfg)
    assert result.grasps and result.extra["below_table"] == 0
    n = np.asarray(plane[:3]) / np.linalg.norm(plane[:3])
    for g in result.grasps:
        assert boundary.clears_table(g, gripper, cfg)
        tip_height = g.position @ n + plane[3] / np.linalg.norm(plane[:3])
        assert tip_height >= float(gripper.tip_lead(g.width)) + cfg.tip_clearance - 1e-3
