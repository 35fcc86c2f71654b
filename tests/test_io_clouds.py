"""Cloud files: round trips for every format and encoding, files written by open3d, organised
PCDs with NaNs, packed colours, viewpoints, content sniffing, and hypothesis round trips."""

from __future__ import annotations

import struct

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from grasptool.cloud import Cloud
from grasptool.errors import InputError, OutputError
from grasptool.io.clouds import read_cloud, sniff, write_cloud

F32 = 1e-6  # PCD/PLY store float32 coordinates
RGB8 = 0.5 / 255 + 1e-9  # colours are stored as 8-bit channels

FORMATS = [
    ("c.pcd", "ascii"), ("c.pcd", "binary"), ("c.pcd", "binary_compressed"),
    ("c.ply", "ascii"), ("c.ply", "binary_little_endian"), ("c.ply", "binary_big_endian"),
]


def _cloud(n=200, seed=0, normals=True, colors=True) -> Cloud:
    rng = np.random.default_rng(seed)
    nrm = rng.normal(size=(n, 3))
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    q = np.array([0.1, -0.2, 0.3, 0.9])
    return Cloud(points=rng.uniform(-2, 2, (n, 3)), normals=nrm if normals else None,
                 colors=rng.random((n, 3)) if colors else None, frame="world",
                 viewpoint=[0.5, -1.25, 2.0], viewpoint_rotation=q / np.linalg.norm(q))


@pytest.mark.parametrize("name,encoding", FORMATS)
def test_round_trip_keeps_points_normals_colors_viewpoint(tmp_path, name, encoding):
    c = _cloud()
    path = tmp_path / name
    write_cloud(path, c, encoding=encoding)
    r = read_cloud(path)
    assert len(r) == len(c)
    np.testing.assert_allclose(r.points, c.points, atol=F32 * 4)
    np.testing.assert_allclose(r.normals, c.normals, atol=F32)
    np.testing.assert_allclose(r.colors, c.colors, atol=RGB8)
    np.testing.assert_allclose(r.viewpoint, c.viewpoint)
    np.testing.assert_allclose(r.viewpoint_rotation, c.viewpoint_rotation, atol=1e-12)
    assert r.frame == "world"
    assert r.dropped == {}
    assert r.source == str(path)


def test_npy_round_trip_is_exact_and_keeps_normals(tmp_path):
    c = _cloud(colors=False)
    write_cloud(tmp_path / "c.npy", c)
    r = read_cloud(tmp_path / "c.npy")
    np.testing.assert_array_equal(r.points, c.points)
    np.testing.assert_array_equal(r.normals, c.normals)
    assert np.load(tmp_path / "c.npy").shape == (len(c), 6)
    write_cloud(tmp_path / "p.npy", Cloud(c.points))
    assert np.load(tmp_path / "p.npy").shape == (len(c), 3)


def test_npy_structured_array(tmp_path):
    arr = np.zeros(4, dtype=[("x", "f4"), ("y", "f4"), ("z", "f4"), ("red", "u1"), ("green", "u1"), ("blue", "u1")])
    arr["x"] = [0, 1, 2, 3]
    arr["red"] = 255
    np.save(tmp_path / "s.npy", arr)
    r = read_cloud(tmp_path / "s.npy")
    np.testing.assert_array_equal(r.points[:, 0], [0, 1, 2, 3])
    np.testing.assert_array_equal(r.colors[:, 0], 1.0)


@pytest.mark.parametrize("kwargs,ext", [
    ({"write_ascii": True}, "pcd"), ({}, "pcd"), ({"compressed": True}, "pcd"),
    ({"write_ascii": True}, "ply"), ({}, "ply"),
])
def test_reads_files_written_by_open3d(tmp_path, kwargs, ext):
    import open3d as o3d

    c = _cloud(300, seed=3)
    pc = o3d.geometry.PointCloud()
    pc.points = o3d.utility.Vector3dVector(c.points)
    pc.normals = o3d.utility.Vector3dVector(c.normals)
    pc.colors = o3d.utility.Vector3dVector(c.colors)
    path = tmp_path / f"o3d.{ext}"
    assert o3d.io.write_point_cloud(str(path), pc, **kwargs)
    r = read_cloud(path)
    # open3d writes PCD as float32, binary PLY as double, ascii PLY with 6 significant digits
    tol = {"pcd": F32 * 4, "ply": 1e-5 if kwargs else 1e-12}[ext]
    np.testing.assert_allclose(r.points, c.points, atol=tol)
    np.testing.assert_allclose(r.normals, c.normals, atol=tol)
    np.testing.assert_allclose(r.colors, c.colors, atol=RGB8)


@pytest.mark.parametrize("name,encoding", FORMATS)
def test_open3d_reads_our_files(tmp_path, name, encoding):
    import open3d as o3d

    c = _cloud(100, seed=5)
    path = tmp_path / name
    write_cloud(path, c, encoding=encoding)
    pc = o3d.io.read_point_cloud(str(path))
    np.testing.assert_allclose(np.asarray(pc.points), c.points, atol=F32 * 4)
    np.testing.assert_allclose(np.asarray(pc.colors), c.colors, atol=RGB8)


def _pcd_header(fields, sizes, types, width, height, data, viewpoint="0 0 0 1 0 0 0", points=None):
    return (
        "# .PCD v0.7\nVERSION 0.7\n"
        f"FIELDS {' '.join(fields)}\nSIZE {' '.join(map(str, sizes))}\nTYPE {' '.join(types)}\n"
        f"COUNT {' '.join('1' for _ in fields)}\nWIDTH {width}\nHEIGHT {height}\nVIEWPOINT {viewpoint}\n"
        f"POINTS {width * height if points is None else points}\nDATA {data}\n"
    ).encode()


def test_organised_pcd_with_nans_drops_and_counts_them(tmp_path):
    grid = np.random.default_rng(1).random((4, 5, 3)).astype(np.float32)
    grid[0, :2] = np.nan  # dropout pixels of a depth camera
    grid[3, 4, 2] = np.inf
    path = tmp_path / "organised.pcd"
    path.write_bytes(_pcd_header("xyz", [4, 4, 4], "FFF", 5, 4, "binary") + grid.tobytes())
    r = read_cloud(path)
    assert len(r) == 17
    assert r.dropped == {"non_finite": 3}


def test_packed_float_rgb_and_extra_fields_and_viewpoint(tmp_path):
    """PCL's PointXYZRGB layout: rgb as the bits of a float, padding and other fields skipped."""
    n = 3
    rec = np.zeros(n, dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("_", "<f4"), ("rgb", "<u4"),
                             ("intensity", "<u2"), ("ring", "<i1")])
    rec["x"] = [1, 2, 3]
    rec["rgb"] = [0xFF0000, 0x00FF00, 0x0000FF]
    header = _pcd_header(["x", "y", "z", "_", "rgb", "intensity", "ring"], [4, 4, 4, 4, 4, 2, 1],
                         ["F", "F", "F", "F", "F", "U", "I"], n, 1, "binary",
                         viewpoint="1 2 3 0.7071068 0 0.7071068 0")
    path = tmp_path / "pcl.pcd"
    path.write_bytes(header + rec.tobytes())
    r = read_cloud(path)
    np.testing.assert_allclose(r.colors, np.eye(3))
    np.testing.assert_allclose(r.viewpoint, [1, 2, 3])
    # PCD order is w x y z; Cloud keeps x y z w
    np.testing.assert_allclose(r.viewpoint_rotation, [0, 0.7071068, 0, 0.7071068], atol=1e-6)
    assert r.frame == "camera"


def test_ascii_rgb_as_integer_or_as_packed_float_value(tmp_path):
    header = _pcd_header(["x", "y", "z", "rgb"], [4] * 4, "FFFF", 2, 1, "ascii")
    as_int = tmp_path / "int.pcd"
    as_int.write_bytes(header + b"0 0 0 16711680\n1 1 1 255\n")
    np.testing.assert_allclose(read_cloud(as_int).colors, [[1, 0, 0], [0, 0, 1]])
    red_bits = np.array([0x00FF0000], np.uint32).view(np.float32)[0]
    as_float = tmp_path / "float.pcd"
    as_float.write_bytes(header + f"0 0 0 {float(red_bits)!r}\n1 1 1 0\n".encode())
    np.testing.assert_allclose(read_cloud(as_float).colors, [[1, 0, 0], [0, 0, 0]])


def test_big_endian_ply_and_float_colors(tmp_path):
    import plyfile

    arr = np.zeros(3, dtype=[("x", ">f8"), ("y", ">f8"), ("z", ">f8"), ("red", ">f4"), ("green", ">f4"), ("blue", ">f4")])
    arr["x"] = [1.5, 2.5, 3.5]
    arr["green"] = 0.25
    plyfile.PlyData([plyfile.PlyElement.describe(arr, "vertex")], byte_order=">").write(str(tmp_path / "be.ply"))
    r = read_cloud(tmp_path / "be.ply")
    np.testing.assert_array_equal(r.points[:, 0], [1.5, 2.5, 3.5])
    np.testing.assert_allclose(r.colors[:, 1], 0.25)


def test_format_is_told_by_content_not_extension(tmp_path):
    c = _cloud(20, colors=False, normals=False)
    write_cloud(tmp_path / "real.ply", c)
    misnamed = tmp_path / "looks_like.pcd"
    misnamed.write_bytes((tmp_path / "real.ply").read_bytes())
    np.testing.assert_allclose(read_cloud(misnamed).points, c.points, atol=F32 * 4)
    assert sniff(misnamed, misnamed.read_bytes()[:64]) == "ply"


def test_viewpoint_argument_overrides_the_file(tmp_path):
    write_cloud(tmp_path / "c.pcd", _cloud(10))
    r = read_cloud(tmp_path / "c.pcd", viewpoint=(0.0, 0.0, 9.0))
    np.testing.assert_allclose(r.viewpoint, [0, 0, 9])


def test_topic_on_a_non_mcap_file_is_an_error(tmp_path):
    write_cloud(tmp_path / "c.pcd", _cloud(10))
    with pytest.raises(InputError, match="MCAP files only"):
        read_cloud(tmp_path / "c.pcd", topic="/points")


def test_unknown_output_extension(tmp_path):
    with pytest.raises(OutputError, match=".xyz"):
        write_cloud(tmp_path / "c.xyz", _cloud(5))


def test_compressed_pcd_bytes_are_lzf_structure_of_arrays(tmp_path):
    """The compressed block holds each field for all points in turn (PCL's layout)."""
    import lzf

    c = Cloud(np.arange(12, dtype=float).reshape(4, 3))
    path = tmp_path / "c.pcd"
    write_cloud(path, c, encoding="binary_compressed")
    raw = path.read_bytes()
    body = raw[raw.index(b"DATA binary_compressed\n") + 23:]
    csize, usize = struct.unpack("<II", body[:8])
    soa = np.frombuffer(lzf.decompress(body[8:8 + csize], usize), "<f4").reshape(3, 4)
    np.testing.assert_array_equal(soa, c.points.T)


finite = st.floats(-1e3, 1e3, allow_nan=False, width=32)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(pts=arrays(np.float32, st.tuples(st.integers(1, 40), st.just(3)), elements=finite),
       fmt=st.sampled_from(FORMATS + [("c.npy", None)]),
       with_colors=st.booleans())
def test_property_round_trip(tmp_path, pts, fmt, with_colors):
    name, encoding = fmt
    rng = np.random.default_rng(len(pts))
    colors = rng.random((len(pts), 3)) if with_colors and name != "c.npy" else None
    c = Cloud(pts.astype(np.float64), colors=colors, viewpoint=rng.normal(size=3))
    path = tmp_path / name
    write_cloud(path, c, encoding=encoding)
    r = read_cloud(path)
    # float32 input survives every format exactly
    np.testing.assert_array_equal(r.points, c.points)
    if colors is not None:
        np.testing.assert_allclose(r.colors, colors, atol=RGB8)
    if name != "c.npy":
        np.testing.assert_allclose(r.viewpoint, c.viewpoint, rtol=1e-15)


def _valid_files(root):
    """One small valid file per format/encoding (and an MCAP log) to damage."""
    from grasptool.io.mcaplog import McapLog

    c = _cloud(40, seed=9)
    files = []
    for name, encoding in FORMATS + [("c.npy", None)]:
        path = root / f"{encoding or 'npy'}_{name}"
        write_cloud(path, c, encoding=encoding)
        files.append(path.read_bytes())
    mcap = root / "log.mcap"
    with McapLog(mcap) as log:
        log.cloud("/c", c.points)
    files.append(mcap.read_bytes())
    return files


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(which=st.integers(0, 7), cut=st.floats(0, 1), flips=st.lists(st.tuples(st.floats(0, 1), st.integers(0, 255)),
                                                                    max_size=4))
def test_property_damaged_files_give_input_errors_only(tmp_path_factory, which, cut, flips):
    """Truncated or corrupted files either still read or raise InputError; nothing else escapes."""
    root = tmp_path_factory.getbasetemp() / "damage"
    if not root.exists():
        root.mkdir()
        for i, data in enumerate(_valid_files(root)):
            (root / f"good{i}").write_bytes(data)
    data = bytearray((root / f"good{which}").read_bytes())
    data = data[: max(1, int(len(data) * cut))] if cut < 0.98 else data
    for pos, value in flips:
        data[int(pos * (len(data) - 1))] = value
    path = tmp_path_factory.mktemp("d") / "damaged"
    path.write_bytes(bytes(data))
    try:
        cloud = read_cloud(path)
    except InputError as exc:
        assert str(path) in str(exc) and "\n" not in str(exc)
    else:
        assert cloud.points.shape[1] == 3 and np.isfinite(cloud.points).all()
