"""MCAP: clouds written by the mcap library's own writers (ROS 2 CDR, Foxglove protobuf, JSON)
read into a Cloud; topic/index choice; viewpoints from transforms; our McapLog read back by
Python and by the reference TypeScript reader."""

from __future__ import annotations

import base64
import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from grasptool.errors import InputError
from grasptool.io.clouds import read_cloud

# the reference reader (@mcap/core, as Foxglove uses it), installed with npm at test time
MCAPCHECK = Path(__file__).resolve().parent / "mcapcheck"

HEADER = """================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
"""
POINTCLOUD2 = """std_msgs/Header header
uint32 height
uint32 width
sensor_msgs/PointField[] fields
bool is_bigendian
uint32 point_step
uint32 row_step
uint8[] data
bool is_dense
""" + HEADER + """================================================================================
MSG: sensor_msgs/PointField
uint8 INT8    = 1
uint8 UINT8   = 2
uint8 INT16   = 3
uint8 UINT16  = 4
uint8 INT32   = 5
uint8 UINT32  = 6
uint8 FLOAT32 = 7
uint8 FLOAT64 = 8
string name
uint32 offset
uint8  datatype
uint32 count
"""
TFMESSAGE = """geometry_msgs/TransformStamped[] transforms
================================================================================
MSG: geometry_msgs/TransformStamped
std_msgs/Header header
string child_frame_id
geometry_msgs/Transform transform
================================================================================
MSG: geometry_msgs/Transform
geometry_msgs/Vector3 translation
geometry_msgs/Quaternion rotation
================================================================================
MSG: geometry_msgs/Vector3
float64 x
float64 y
float64 z
================================================================================
MSG: geometry_msgs/Quaternion
float64 x
float64 y
float64 z
float64 w
""" + HEADER


def _pc2(points, colors=None, frame="camera_optical", width=None, pad=0):
    """A PointCloud2 dict: float32 xyz (+ packed float rgb), rows padded by `pad` bytes."""
    n = len(points)
    width = width or n
    height = n // width
    dtype = [("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("rgb", "<u4")]
    rec = np.zeros(n, dtype=dtype)
    rec["x"], rec["y"], rec["z"] = points.T
    if colors is not None:
        c = np.round(colors * 255).astype(np.uint32)
        rec["rgb"] = (c[:, 0] << 16) | (c[:, 1] << 8) | c[:, 2]
    rows = rec.tobytes()
    step = 16 * width
    data = b"".join(rows[r * step:(r + 1) * step] + b"\0" * pad for r in range(height))
    fields = [{"name": k, "offset": 4 * i, "datatype": 7, "count": 1} for i, k in enumerate(("x", "y", "z", "rgb"))]
    return {"header": {"stamp": {"sec": 1, "nanosec": 0}, "frame_id": frame}, "height": height, "width": width,
            "fields": fields, "is_bigendian": False, "point_step": 16, "row_step": step + pad, "data": data,
            "is_dense": False}


def _tf(parent, child, t):
    return {"transforms": [{"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": parent}, "child_frame_id": child,
                            "transform": {"translation": {"x": t[0], "y": t[1], "z": t[2]},
                                          "rotation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}}]}


def _write_ros2(path, messages):
    """messages: (topic, 'cloud'|'tf', dict, log_time)."""
    from mcap_ros2.writer import Writer

    with open(path, "wb") as fh:
        w = Writer(fh)
        schemas = {"cloud": w.register_msgdef("sensor_msgs/msg/PointCloud2", POINTCLOUD2),
                   "tf": w.register_msgdef("tf2_msgs/msg/TFMessage", TFMESSAGE)}
        for topic, kind, msg, t in messages:
            w.write_message(topic, schemas[kind], msg, log_time=t, publish_time=t)
        w.finish()


@pytest.fixture
def pts():
    return np.random.default_rng(0).uniform(-1, 1, (60, 3)).astype(np.float32).astype(np.float64)


def test_ros2_pointcloud2_with_row_padding_colors_nans_and_tf_viewpoint(tmp_path, pts):
    pts = pts.copy()
    pts[5] = np.nan
    colors = np.random.default_rng(1).random((60, 3))
    path = tmp_path / "ros2.mcap"
    _write_ros2(path, [
        ("/tf", "tf", _tf("base_link", "camera_optical", (0.1, 0.2, 1.3)), 0),
        ("/camera/points", "cloud", _pc2(pts, colors, frame="base_link", width=10, pad=8), 10),
    ])
    c = read_cloud(path)
    keep = np.isfinite(pts).all(axis=1)
    np.testing.assert_array_equal(c.points, pts[keep])
    np.testing.assert_allclose(c.colors, colors[keep], atol=0.5 / 255 + 1e-9)
    assert c.dropped == {"non_finite": 1}
    assert c.frame == "base_link"
    np.testing.assert_allclose(c.viewpoint, [0.1, 0.2, 1.3])


def test_ros2_topic_and_index_choice_and_listing(tmp_path, pts):
    path = tmp_path / "two.mcap"
    _write_ros2(path, [
        ("/a", "cloud", _pc2(pts[:10]), 1), ("/a", "cloud", _pc2(pts[:20]), 2), ("/b", "cloud", _pc2(pts[:30]), 3),
    ])
    with pytest.raises(InputError, match=r"several cloud topics.*/a, /b"):
        read_cloud(path)
    assert len(read_cloud(path, topic="/a")) == 10
    assert len(read_cloud(path, topic="/a", index=1)) == 20
    assert len(read_cloud(path, topic="/b")) == 30
    with pytest.raises(InputError, match="has 2 message"):
        read_cloud(path, topic="/a", index=2)
    with pytest.raises(InputError, match="no cloud topic '/c'"):
        read_cloud(path, topic="/c")


def test_mcap_without_clouds_lists_its_topics(tmp_path):
    path = tmp_path / "tf_only.mcap"
    _write_ros2(path, [("/tf", "tf", _tf("a", "b", (0, 0, 0)), 0)])
    with pytest.raises(InputError, match=r"no point cloud topic.*/tf \(tf2_msgs/msg/TFMessage\)"):
        read_cloud(path)


def test_foxglove_protobuf_cloud_with_pose_and_frame_transform(tmp_path, pts):
    from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
    from foxglove_schemas_protobuf.PackedElementField_pb2 import PackedElementField
    from foxglove_schemas_protobuf.PointCloud_pb2 import PointCloud
    from foxglove_schemas_protobuf.Pose_pb2 import Pose
    from foxglove_schemas_protobuf.Quaternion_pb2 import Quaternion
    from foxglove_schemas_protobuf.Vector3_pb2 import Vector3
    from mcap_protobuf.writer import Writer

    rec = np.zeros(len(pts), dtype=[("x", "<f8"), ("y", "<f8"), ("z", "<f8"), ("red", "u1"), ("green", "u1"),
                                    ("blue", "u1"), ("pad", "u1", (5,))])
    rec["x"], rec["y"], rec["z"] = pts.T
    rec["green"] = 255
    fields = [PackedElementField(name=k, offset=8 * i, type=PackedElementField.FLOAT64) for i, k in enumerate("xyz")]
    fields += [PackedElementField(name=k, offset=24 + i, type=PackedElementField.UINT8)
               for i, k in enumerate(("red", "green", "blue"))]
    # a cloud given relative to a pose 90 degrees about z, shifted by (1, 0, 0)
    s = np.sqrt(0.5)
    msg = PointCloud(frame_id="world", point_stride=32, fields=fields, data=rec.tobytes(),
                     pose=Pose(position=Vector3(x=1.0), orientation=Quaternion(z=s, w=s)))
    path = tmp_path / "fox.mcap"
    with open(path, "wb") as fh, Writer(fh) as w:
        w.write_message("/cloud", msg, log_time=5)
    c = read_cloud(path)
    expected = np.column_stack([1.0 - pts[:, 1], pts[:, 0], pts[:, 2]])
    np.testing.assert_allclose(c.points, expected, atol=1e-12)
    np.testing.assert_allclose(c.colors, np.tile([0, 1, 0], (len(pts), 1)))
    np.testing.assert_allclose(c.viewpoint, [1, 0, 0])  # the pose's origin when no transform
    assert c.frame == "world"

    with open(path, "wb") as fh, Writer(fh) as w:
        w.write_message("/tf", FrameTransform(parent_frame_id="world", child_frame_id="head_camera",
                                              translation=Vector3(x=0.3, y=0.0, z=1.5), rotation=Quaternion(w=1.0)),
                        log_time=1)
        w.write_message("/tf", FrameTransform(parent_frame_id="world", child_frame_id="head_camera",
                                              translation=Vector3(x=0.4, y=0.0, z=1.5), rotation=Quaternion(w=1.0)),
                        log_time=9)  # after the cloud: not used
        w.write_message("/cloud", msg, log_time=5)
    np.testing.assert_allclose(read_cloud(path).viewpoint, [0.3, 0.0, 1.5])


def test_foxglove_json_encoded_cloud(tmp_path, pts):
    from mcap.writer import Writer

    data = pts.astype("<f4").tobytes()
    msg = {"timestamp": {"sec": 0, "nsec": 0}, "frame_id": "lidar", "pose": None, "point_stride": 12,
           "fields": [{"name": k, "offset": 4 * i, "type": 7} for i, k in enumerate("xyz")],
           "data": base64.b64encode(data).decode()}
    path = tmp_path / "json.mcap"
    with open(path, "wb") as fh:
        w = Writer(fh)
        w.start()
        sid = w.register_schema("foxglove.PointCloud", "jsonschema", json.dumps({"type": "object"}).encode())
        cid = w.register_channel("/lidar", "json", sid)
        w.add_message(cid, log_time=0, data=json.dumps(msg).encode(), publish_time=0)
        w.finish()
    c = read_cloud(path)
    np.testing.assert_array_equal(c.points, pts)
    assert c.frame == "lidar"


def test_corrupt_mcap_is_a_clear_error(tmp_path, pts):
    path = tmp_path / "cut.mcap"
    _write_ros2(path, [("/p", "cloud", _pc2(pts), 0)])
    raw = path.read_bytes()
    path.write_bytes(raw[: len(raw) // 3])
    with pytest.raises(InputError, match=str(path)):
        read_cloud(path)


# --- McapLog ---------------------------------------------------------------------------------

def _log_everything(path, pts):
    from grasptool.grasp_types import Box, Grasp, load_gripper
    from grasptool.io import mcaplog as ml

    grasp = Grasp.from_axes([0, 0, 0.1], [1, 0, 0], [0, 0, -1], 0.05, 1.0)
    with ml.McapLog(path) as log:
        log.transform("world", "camera", [0.0, -0.5, 1.0], [0, 0, 0, 1], t=0.0)
        log.cloud("/input", pts, colors=np.tile([1.0, 0.5, 0.0], (len(pts), 1)), frame="world", t=0.5)
        log.scene("/features", [ml.entity("hull", ml.line_strip(pts[:6], closed=True), ml.line_list(pts[:4]),
                                          ml.sphere(pts[0]), ml.mesh(pts[:3], [[0, 1, 2]]), ml.text(pts[0], "hull"),
                                          ml.arrow(pts[0], [0, 0, 1]),
                                          ml.box(Box(np.zeros(3), np.eye(3), np.array([0.1, 0.2, 0.3]))))], t=1.0)
        log.gripper("/grasps/best", grasp, load_gripper("pr2"), t=2.0)
        log.log("info", "done", t=3.0)


def test_mcaplog_round_trip(tmp_path, pts):
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    path = tmp_path / "log.mcap"
    _log_everything(path, pts)
    c = read_cloud(path)
    np.testing.assert_allclose(c.points, pts, atol=1e-6)
    np.testing.assert_allclose(c.colors, np.tile([1.0, 0.5, 0.0], (len(pts), 1)), atol=0.5 / 255 + 1e-9)
    np.testing.assert_allclose(c.viewpoint, [0.0, -0.5, 1.0])
    with open(path, "rb") as fh:
        msgs = {ch.topic: (schema.name, m, dec) for schema, ch, m, dec in
                make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages()}
    assert {k: v[0] for k, v in msgs.items()} == {
        "/tf": "foxglove.FrameTransform", "/input": "foxglove.PointCloud", "/features": "foxglove.SceneUpdate",
        "/grasps/best": "foxglove.SceneUpdate", "/log": "foxglove.Log"}
    hull = msgs["/features"][2].entities[0]
    assert (len(hull.lines), len(hull.spheres), len(hull.triangles), len(hull.texts), len(hull.arrows),
            len(hull.cubes)) == (2, 1, 1, 1, 1, 1)
    assert [round(v, 9) for v in (hull.cubes[0].size.x, hull.cubes[0].size.y, hull.cubes[0].size.z)] == [0.2, 0.4, 0.6]
    gripper = msgs["/grasps/best"][2].entities[0]
    assert len(gripper.cubes) == 3  # palm and two fingers
    assert msgs["/grasps/best"][1].log_time == 2_000_000_000


def test_mcaplog_failure_keeps_the_earlier_log(tmp_path, pts):
    from grasptool.io.mcaplog import McapLog

    path = tmp_path / "log.mcap"
    _log_everything(path, pts)
    before = path.read_bytes()
    with pytest.raises(RuntimeError):
        with McapLog(path) as log:
            log.cloud("/input", pts[:3])
            raise RuntimeError("stage failed")
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log.mcap"]


@pytest.fixture(scope="session")
def mcapcheck(tmp_path_factory):
    node, npm = shutil.which("node"), shutil.which("npm")
    if node is None or npm is None:
        pytest.skip("node/npm not installed: the reference TypeScript reader cannot run")
    if not MCAPCHECK.is_dir():
        pytest.skip(f"reference reader sources not found at {MCAPCHECK}")
    work = tmp_path_factory.mktemp("mcapcheck")
    shutil.copytree(MCAPCHECK, work, dirs_exist_ok=True)
    proc = subprocess.run([npm, "install", "--silent", "--no-audit", "--no-fund"], cwd=work, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, f"npm install failed: {proc.stderr[-500:]}"
    return [node, str(work / "mcapcheck.mjs")]


def test_reference_typescript_reader_opens_our_log(tmp_path, pts, mcapcheck):
    path = tmp_path / "log.mcap"
    _log_everything(path, pts)
    proc = subprocess.run([*mcapcheck, str(path)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    lines = dict(line.split("\t", 1) for line in proc.stdout.splitlines() if "\t" in line)
    assert lines["/input"] == "foxglove.PointCloud\tprotobuf\t1"
    assert lines["/grasps/best"] == "foxglove.SceneUpdate\tprotobuf\t1"
    assert "total 5 messages on 5 channels" in proc.stdout
