"""The scene context: frames and TF, camera poses and extrinsics, units, the estimated table and
up, and the same grasps from every algorithm whether a scene comes in a camera's optical frame
or in the world."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from grasptool import grasping
from grasptool.errors import InputError
from grasptool.grasp_types import Grasp, load_gripper
from grasptool.io.clouds import read_cloud, write_cloud
from grasptool.io.frames import BODY_FROM_OPTICAL, camera_to_world, check_units, pose_matrix, read_extrinsics
from grasptool.io.inputs import InputSpec
from grasptool.io.tf import TfBuffer
from grasptool.perception.in_scene import segment_in_scene
from grasptool.perception.segment import SegmentConfig
from grasptool.scene import SceneContext, matrix_to_quat, quat_to_matrix, resolve_scene, rigid, transform_cloud
from test_io_mcap import POINTCLOUD2, TFMESSAGE, _pc2

ROOT = Path(__file__).resolve().parent.parent
SCENE = ROOT / "clouds" / "spray_bottle_table.pcd"
FETCH = load_gripper("lacquey_fetch")


def camera_frame_copy(world):
    """The corpus cloud as its camera wrote it: optical frame, sensor at the origin, no pose."""
    pose = rigid(quat_to_matrix(world.viewpoint_rotation), world.viewpoint)
    cam = transform_cloud(world, np.linalg.inv(pose), frame="camera_optical")
    return replace(cam, viewpoint=np.zeros(3), viewpoint_rotation=np.array([0.0, 0.0, 0.0, 1.0]),
                   viewpoint_source="default"), pose


def plan_scene(cloud, algorithm):
    scene = resolve_scene(cloud)
    seg = segment_in_scene(cloud, scene, SegmentConfig())
    scene = scene.with_table(seg.table.normal, seg.table.offset, "segment")
    return scene, grasping.plan(algorithm, seg.objects[0], FETCH, scene).result


def assert_same_grasps(world_grasps, cam_grasps, pose, pos_tol=1e-5, angle_tol_deg=0.01):
    assert len(world_grasps) == len(cam_grasps) > 0
    for gw, gc in zip(world_grasps, cam_grasps):
        np.testing.assert_allclose(pose[:3, :3] @ gc.position + pose[:3, 3], gw.position, atol=pos_tol)
        r = (pose[:3, :3] @ gc.rotation).T @ gw.rotation
        assert np.degrees(Rotation.from_matrix(r).magnitude()) < angle_tol_deg
        assert gc.width == pytest.approx(gw.width, abs=1e-6)


def assert_above_table(grasps, scene, approach=0.10):
    for g in grasps:
        assert g.lowest_on_approach(FETCH, scene.table_plane, approach) >= -1e-6


# -- TF ------------------------------------------------------------------------------------
def _quat(axis, deg):
    return Rotation.from_rotvec(np.radians(deg) * np.asarray(axis, float) / np.linalg.norm(axis)).as_quat()


def test_tf_chain_of_three_frames_static_and_dynamic():
    buf = TfBuffer()
    buf.add("world", "base", None, [1.0, 0.0, 0.0], _quat([0, 0, 1], 90))
    buf.add("base", "camera_link", 0, [0.0, 0.0, 0.5], _quat([0, 1, 0], 0))
    buf.add("base", "camera_link", 10, [0.0, 0.0, 1.5], _quat([0, 1, 0], 40))
    buf.add("/camera_link", "camera_optical", None, [0.0, 0.0, 0.0], matrix_to_quat(BODY_FROM_OPTICAL))
    assert buf.root("camera_optical") == "world"
    t = buf.lookup("world", "camera_optical", 5)
    # by hand: world<-base (static), base<-camera_link halfway (z 1.0, 20 deg), camera_link<-optical
    expect = (rigid(quat_to_matrix(_quat([0, 0, 1], 90)), [1, 0, 0])
              @ rigid(quat_to_matrix(_quat([0, 1, 0], 20)), [0, 0, 1.0]) @ rigid(BODY_FROM_OPTICAL, [0, 0, 0]))
    np.testing.assert_allclose(t, expect, atol=1e-12)
    # before the first and after the last sample: the nearest one
    np.testing.assert_allclose(buf.lookup("base", "camera_link", -5)[:3, 3], [0, 0, 0.5])
    np.testing.assert_allclose(buf.lookup("base", "camera_link", 99)[:3, 3], [0, 0, 1.5])
    # the inverse direction and unknown or disconnected frames
    np.testing.assert_allclose(buf.lookup("camera_optical", "world", 5) @ t, np.eye(4), atol=1e-12)
    with pytest.raises(InputError, match="no transform mentions frame 'nowhere'"):
        buf.lookup("world", "nowhere")
    buf.add("map", "odom", None, [0, 0, 0], [0, 0, 0, 1])
    with pytest.raises(InputError, match="not connected"):
        buf.lookup("map", "camera_optical")
    with pytest.raises(InputError, match="two parents"):
        buf.add("map", "base", None, [0, 0, 0], [0, 0, 0, 1])


def _tf_msg(parent, child, pose4, sec=0):
    q = matrix_to_quat(pose4[:3, :3])
    return {"transforms": [{"header": {"stamp": {"sec": sec, "nanosec": 0}, "frame_id": parent}, "child_frame_id": child,
                            "transform": {"translation": dict(zip("xyz", map(float, pose4[:3, 3]))),
                                          "rotation": dict(zip("xyzw", map(float, q)))}}]}


def _bag(path, cloud_pts, frame, transforms):
    """A ROS 2 bag written by mcap-ros2: /tf_static + /tf (parent, child, pose, time) + a cloud."""
    from mcap_ros2.writer import Writer

    with open(path, "wb") as fh:
        w = Writer(fh)
        cloud_schema = w.register_msgdef("sensor_msgs/msg/PointCloud2", POINTCLOUD2)
        tf_schema = w.register_msgdef("tf2_msgs/msg/TFMessage", TFMESSAGE)
        for parent, child, pose4, t, static in transforms:
            w.write_message("/tf_static" if static else "/tf", tf_schema, _tf_msg(parent, child, pose4),
                            log_time=t, publish_time=t)
        w.write_message("/camera/depth/points", cloud_schema, _pc2(cloud_pts.astype(np.float32), frame=frame),
                        log_time=1_000_000_000, publish_time=1_000_000_000)
        w.finish()


@pytest.fixture(scope="module")
def world_scene():
    return read_cloud(SCENE)


def test_bag_with_tf_maps_a_camera_frame_cloud_to_the_tree_root(tmp_path, world_scene):
    cam, pose = camera_frame_copy(world_scene)
    # world -> base_link (static) -> camera_link (dynamic) -> camera_optical (static)
    base = rigid(quat_to_matrix(_quat([0, 0, 1], 30)), [0.2, -0.1, 0.0])
    link = np.linalg.inv(base) @ pose @ np.linalg.inv(rigid(BODY_FROM_OPTICAL, [0, 0, 0]))
    path = tmp_path / "kinect.mcap"
    _bag(path, cam.points, "camera_optical", [
        ("world", "base_link", base, 0, True),
        ("base_link", "camera_link", link, 900_000_000, False),
        ("base_link", "camera_link", link, 1_100_000_000, False),
        ("camera_link", "camera_optical", rigid(BODY_FROM_OPTICAL, [0, 0, 0]), 0, True)])
    c = read_cloud(path)
    assert c.frame == "world" and c.viewpoint_source == "tf"
    np.testing.assert_allclose(c.points, world_scene.points, atol=2e-6)  # float32 in the bag
    np.testing.assert_allclose(c.viewpoint, world_scene.viewpoint, atol=1e-9)
    np.testing.assert_allclose(c.frame_up, [0, 0, 1])
    c2 = read_cloud(path, target_frame="base_link")
    assert c2.frame == "base_link"
    with pytest.raises(InputError, match="kinect.mcap: TF: no transform mentions frame 'map'"):
        read_cloud(path, target_frame="map")


def test_bag_without_tf_world_cloud_segments(tmp_path, world_scene, cli):
    """A world-frame cloud in a bag with no TF and no viewpoint: the table is the side the
    objects stand on, not the side the origin is on."""
    path = tmp_path / "world.mcap"
    shifted = world_scene.points + [0.0, 0.0, 0.75]  # a table 75 cm above the world origin
    _bag(path, shifted, "map", [])
    out = tmp_path / "seg" / "object.pcd"
    r = cli("segment", path, "-o", out)
    assert r.code == 0, r.stderr
    assert "no sensor viewpoint in the file" in r.stderr and len(r.stderr.strip().splitlines()) <= 2
    doc = json.loads((tmp_path / "seg" / "object.segment.json").read_text())
    assert doc["scene"]["sources"]["viewpoint"] == "estimated"
    np.testing.assert_allclose(doc["scene"]["up"], [0, 0, 1], atol=0.01)
    obj = read_cloud(out)
    assert len(obj) > 1000 and obj.points[:, 2].min() > 0.75


# -- camera poses, extrinsics, units --------------------------------------------------------
def test_camera_pose_and_body_convention_give_the_world_cloud(tmp_path, world_scene):
    cam, pose = camera_frame_copy(world_scene)
    via_pose = camera_to_world(cam, pose)
    np.testing.assert_allclose(via_pose.points, world_scene.points, atol=1e-9)
    assert via_pose.viewpoint_source == "extrinsics"
    body = pose @ np.linalg.inv(rigid(BODY_FROM_OPTICAL, [0, 0, 0]))
    np.testing.assert_allclose(camera_to_world(cam, body, "body").points, world_scene.points, atol=1e-9)
    # the same pose as a 4x4 text file, as YAML (translation + rotation) and as a PCD on the CLI
    (tmp_path / "T.txt").write_text("\n".join(" ".join(repr(float(v)) for v in row) for row in pose))
    np.testing.assert_allclose(read_extrinsics(tmp_path / "T.txt"), pose, atol=1e-12)
    q = matrix_to_quat(pose[:3, :3])
    (tmp_path / "T.yaml").write_text(f"translation: {pose[:3, 3].tolist()}\nrotation: {q.tolist()}\n")
    np.testing.assert_allclose(read_extrinsics(tmp_path / "T.yaml"), pose, atol=1e-9)
    (tmp_path / "bad.txt").write_text("1 2 3")
    with pytest.raises(InputError, match="16 numbers"):
        read_extrinsics(tmp_path / "bad.txt")
    (tmp_path / "skew.txt").write_text(" ".join(["2"] * 12 + ["0", "0", "0", "1"]))
    with pytest.raises(InputError, match="not a rotation"):
        read_extrinsics(tmp_path / "skew.txt")
    with pytest.raises(InputError, match="unit length"):
        pose_matrix([0, 0, 0, 0, 0, 0, 2])


def test_millimetre_cloud_is_refused_with_the_hint_and_scale_reads_it(tmp_path, world_scene, cli):
    mm = replace(world_scene, points=world_scene.points * 1000.0, viewpoint=world_scene.viewpoint * 1000.0)
    with pytest.raises(InputError, match="looks like millimetres: pass --scale 0.001"):
        check_units(mm)
    path = tmp_path / "mm.pcd"
    write_cloud(path, mm)
    for cmd in ("segment", "cshape", "boundary", "grasp"):
        r = cli(cmd, path, "-o", tmp_path / f"{cmd}.{'pcd' if cmd == 'segment' else 'json'}")
        assert r.code == 2 and "looks like millimetres: pass --scale 0.001" in r.stderr, (cmd, r.stderr)
    r = cli("grasp", path, "--scale", "0.001", "-o", tmp_path / "ok.json")
    assert r.code == 0, r.stderr
    check_units(world_scene)  # metres pass


def test_bad_pose_options_are_usage_errors(tmp_path, cli):
    for args in (["--camera-pose", "1,2,3"], ["--camera-pose", "0,0,0,0,0,0,3"], ["--scale", "-1"],
                 ["--camera-pose", "0,0,0,0,0,0,1", "--extrinsics", str(SCENE)]):
        r = cli("cshape", SCENE, "-o", tmp_path / "g.json", *args)
        assert r.code == 2, (args, r.stderr)
        assert not (tmp_path / "g.json").exists()


# -- estimated up and table ------------------------------------------------------------------
def test_estimated_table_of_a_camera_frame_scene(world_scene):
    cam, pose = camera_frame_copy(world_scene)
    scene = resolve_scene(cam)
    assert scene.sources == {"viewpoint": "default", "up": "estimated", "table": "estimated"}
    np.testing.assert_allclose(pose[:3, :3] @ scene.up, [0, 0, 1], atol=0.01)


def test_object_clouds_get_no_table_estimate():
    """A flat face or a strip of an object is not a table: segmented corpus objects get none."""
    for name in ("golden_box", "golden_cylinder", "spray_bottle", "mug", "book", "vase"):
        c = read_cloud(ROOT / "clouds" / f"{name}_notable.pcd")
        assert resolve_scene(c).table is None, name


@settings(max_examples=8, deadline=None)
@given(st.floats(-180, 180), st.floats(-60, 60), st.floats(-0.5, 0.5))
def test_working_frame_is_intrinsic(yaw, tilt, shift):
    """Any rigid motion of the scene moves its working frame with it (so grasps follow)."""
    scene = SceneContext(frame="a", viewpoint=[-0.5, 0.1, 0.6], sensor_rotation=_quat([1, 1, 0], 120),
                         up=[0, 0, 1], table=[0, 0, 1, -0.02])
    t = rigid(Rotation.from_euler("zx", [yaw, tilt], degrees=True).as_matrix(), [shift, -shift, 0.3])
    moved = scene.transformed(t, "b")
    np.testing.assert_allclose(moved.working_frame(), t @ scene.working_frame(), atol=1e-9)
    w = scene.working_frame()
    assert abs(scene.height(w[:3, 3][None])[0]) < 1e-12 and np.allclose(w[:3, 2], [0, 0, 1])


def test_scene_context_json_round_trip_and_errors():
    s = SceneContext(frame="world", viewpoint=[1, 2, 3], up=[0, 0, 2], table=[0, 0, -1, 0.1],
                     sources={"viewpoint": "given", "up": "tf", "table": "segment"})
    assert s.table_plane == [0.0, 0.0, 1.0, -0.1]  # turned along up
    back = SceneContext.from_json(json.loads(json.dumps(s.to_json())))
    assert back.to_json() == s.to_json()
    with pytest.raises(InputError, match="not a scene context"):
        SceneContext.from_json({"schema": "other"})
    with pytest.raises(InputError, match="unknown source"):
        SceneContext.from_json({**s.to_json(), "sources": {"up": "guessed"}})


# -- every algorithm: same grasps in the camera frame, never below the table -----------------
@pytest.mark.parametrize("algorithm", ["cshape", "pca", "boundary", "random"])
def test_camera_frame_grasps_equal_world_grasps(world_scene, algorithm):
    cam, pose = camera_frame_copy(world_scene)
    w_scene, w = plan_scene(world_scene, algorithm)
    c_scene, c = plan_scene(cam, algorithm)
    assert_same_grasps(w.grasps, c.grasps, pose)
    assert_above_table(c.grasps, c_scene)
    assert_above_table(w.grasps, w_scene)


def test_concavity_in_any_frame_with_a_given_table():
    """A full cloud of the U part on the table (ch. 5 wants a fused full cloud): the same grasps
    after any rigid motion of cloud and scene together, none reaching below the table."""
    import trimesh

    from grasptool.cloud import Cloud
    from grasptool.corpus.objects import make

    mesh = make("u_part")
    mesh.apply_translation([0, 0, -mesh.bounds[0, 2]])
    pts, face = trimesh.sample.sample_surface(mesh, 6000, seed=3)
    cloud = Cloud(pts, normals=mesh.face_normals[face], frame="world", viewpoint=[-0.5, 0, 0.6])
    scene = SceneContext(frame="world", viewpoint=cloud.viewpoint, sensor_rotation=_quat([0, 1, 0], 130),
                         up=[0, 0, 1], table=[0, 0, 1, 0.0])
    t = rigid(Rotation.from_euler("xyz", [100, -20, 35], degrees=True).as_matrix(), [0.3, -0.2, 1.1])
    w = grasping.plan("concavity", cloud, FETCH, scene).result
    c = grasping.plan("concavity", transform_cloud(cloud, t, "camera"), FETCH, scene.transformed(t, "camera")).result
    assert_same_grasps(w.grasps, c.grasps, np.linalg.inv(t), pos_tol=1e-6)
    assert_above_table(w.grasps, scene)


def test_tilted_table_no_grasp_below_it(world_scene):
    """A table tilted by 20 degrees in its frame (a camera held askew): every grasp of every
    single-view algorithm stays on the table's upper side along its approach."""
    t = rigid(Rotation.from_euler("x", 20, degrees=True).as_matrix(), [0, 0, 0])
    tilted = transform_cloud(world_scene, t)
    for algorithm in ("cshape", "pca", "boundary", "random"):
        scene, res = plan_scene(tilted, algorithm)
        np.testing.assert_allclose(scene.up, t[:3, :3] @ [0, 0, 1], atol=0.01)
        assert res.grasps, algorithm
        assert_above_table(res.grasps, scene)


# -- commands read the scene -----------------------------------------------------------------
def test_commands_read_the_segment_sidecar_and_record_the_scene(tmp_path, world_scene, cli):
    cam, _ = camera_frame_copy(world_scene)
    src = tmp_path / "cam.pcd"
    write_cloud(src, cam)
    obj = tmp_path / "object.pcd"
    assert cli("segment", src, "-o", obj).code == 0
    side = json.loads((tmp_path / "object.segment.json").read_text())
    assert side["scene"]["sources"]["table"] == "segment"
    for cmd in ("cshape", "pca", "boundary"):
        out = tmp_path / f"{cmd}.json"
        r = cli(cmd, obj, "-o", out, "--log", tmp_path / f"{cmd}.mcap")
        assert r.code == 0, (cmd, r.stderr)
        doc = json.loads(out.read_text())
        assert doc["scene"]["table"] == side["scene"]["table"]
        assert doc["scene"]["sources"]["table"] == "segment"
        assert doc["input"]["frame"] == "camera_optical"
        scene = SceneContext.from_json(doc["scene"])
        for g in doc["grasps"]:
            assert scene.height(np.array([g["position"]]))[0] > 0
    # --scene wins over the sidecar; a scene in another frame is refused
    other = SceneContext(frame="world", up=[0, 0, 1], table=[0, 0, 1, 0]).to_json()
    (tmp_path / "world_scene.json").write_text(json.dumps(other))
    r = cli("cshape", obj, "-o", tmp_path / "x.json", "--scene", tmp_path / "world_scene.json")
    assert r.code == 2 and "frame 'world'" in r.stderr


def test_grasp_command_on_a_camera_frame_scene(tmp_path, world_scene, cli):
    from grasptool.io.scene_grasps import validation_errors

    cam, pose = camera_frame_copy(world_scene)
    src = tmp_path / "kinect.pcd"
    write_cloud(src, cam)
    out, log = tmp_path / "scene.json", tmp_path / "scene.mcap"
    r = cli("grasp", src, "-o", out, "--log", log)
    assert r.code == 0, r.stderr
    doc = json.loads(out.read_text())
    assert validation_errors(doc) == []
    assert doc["status"] == "ok" and doc["scene"]["sources"]["up"] == "estimated"
    # the default segmentation (LCCP) cuts the spray bottle at its neck: body and trigger head
    assert 1 <= len(doc["objects"]) <= 2
    with_grasps = [o for o in doc["objects"] if o["grasps"]]
    assert with_grasps
    # extents along the table's axes: the spray bottle's body stands over 20 cm tall
    assert 0.15 < doc["objects"][0]["extents"][2] < 0.35
    assert log.stat().st_size > 1000
    # the same scene given its camera pose: the grasps come in the world, where the corpus has them
    q = matrix_to_quat(pose[:3, :3])
    r = cli("grasp", src, "-o", tmp_path / "world.json", "--camera-pose",
            ",".join(repr(float(v)) for v in [*pose[:3, 3], *q]))
    assert r.code == 0, r.stderr
    wdoc = json.loads((tmp_path / "world.json").read_text())
    assert wdoc["input"]["frame"] == "world" and wdoc["scene"]["sources"]["viewpoint"] == "extrinsics"
    k = with_grasps[0]["id"]
    g_cam = np.array(doc["objects"][k]["grasps"][0]["position"])
    g_world = np.array(wdoc["objects"][k]["grasps"][0]["position"])
    np.testing.assert_allclose(pose[:3, :3] @ g_cam + pose[:3, 3], g_world, atol=1e-4)
    # show draws a scene's grasps on its cloud, and refuses a cloud in another frame than the grasps'
    assert cli("show", out, "-o", tmp_path / "scene.png").code == 0
    r = cli("show", tmp_path / "world.json", "-o", tmp_path / "world.png")
    assert r.code == 2 and "give the cloud in 'world' with --cloud" in r.stderr
    assert cli("show", tmp_path / "world.json", "--cloud", SCENE, "-o", tmp_path / "world.png").code == 0


def test_grasp_command_with_nothing_on_the_table(tmp_path, world_scene, cli):
    table_only = world_scene.select(world_scene.points[:, 2] < 0.002)
    src = tmp_path / "empty.pcd"
    write_cloud(src, table_only)
    r = cli("grasp", src, "-o", tmp_path / "e.json")
    assert r.code == 3
    assert json.loads((tmp_path / "e.json").read_text())["status"] == "no_object"


def test_input_spec_is_picklable_for_batch_workers():
    import pickle

    spec = InputSpec(viewpoint=(0.0, 0.0, 1.0), camera_pose=tuple(np.eye(4).reshape(-1)), scale=0.001)
    assert pickle.loads(pickle.dumps(spec)) == spec


# -- the bundled camera-frame scenes ---------------------------------------------------------
def test_bundled_camera_frame_scenes_are_current_and_map_to_the_world(tmp_path):
    """clouds/camera/ is what `make clouds` writes (byte for byte), and each cloud with its
    extrinsics file is the world-frame scene again."""
    from grasptool.corpus.camera_frame import write_camera_frame_corpus

    committed = ROOT / "clouds" / "camera"
    written = write_camera_frame_corpus(ROOT / "clouds", tmp_path)
    assert len(written) == len(list((ROOT / "clouds").glob("*_table.pcd"))) > 20
    for p in written:
        assert p.read_bytes() == (committed / p.name).read_bytes(), p.name
        ext = p.with_name(p.stem + ".extrinsics.yaml")
        assert ext.read_text() == (committed / ext.name).read_text()
    spec = InputSpec(camera_pose=tuple(read_extrinsics(committed / "mug_table_cam.extrinsics.yaml").reshape(-1)))
    world = spec.read(committed / "mug_table_cam.pcd")
    np.testing.assert_allclose(world.points, read_cloud(ROOT / "clouds" / "mug_table.pcd").points, atol=1e-6)


def test_grasp_command_on_a_real_kinect_scene(tmp_path, cli):
    """A real mOSD learn scene (Kinect, camera frame, no pose): the table found below the objects
    without any viewpoint, objects found, and no grasp of any object reaching below the table."""
    src = ROOT / "clouds" / "real" / "mosd_learn" / "learn0.pcd"
    out = tmp_path / "learn0.json"
    r = cli("grasp", src, "--algorithm", "cshape", "-o", out)
    assert r.code == 0, r.stderr
    doc = json.loads(out.read_text())
    scene = SceneContext.from_json(doc["scene"])
    assert scene.sources["table"] == "segment" and scene.up @ [0, -1, 0] > 0.7  # the camera looked down
    assert scene.height(np.zeros((1, 3)))[0] > 0.3  # the Kinect above the table
    planned = [o for o in doc["objects"] if o["grasps"]]
    assert len(doc["objects"]) >= 2 and planned
    for o in planned:
        assert scene.height(np.array([o["centroid"]]))[0] > 0
        for g in o["grasps"]:
            grasp = Grasp.from_json(g)
            assert grasp.lowest_on_approach(FETCH, scene.table_plane, 0.10) >= -1e-6
