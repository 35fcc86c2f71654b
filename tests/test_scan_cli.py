"""`grasptool scan` end to end, and mesh loading errors (exit 2, one line on stderr)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from grasptool.cli import main
from grasptool.errors import InputError
from grasptool.io.clouds import read_cloud
from grasptool.io.meshes import load_mesh, load_sidecar, mesh_info

BOX = "clouds/meshes/golden_box.obj"


def run_main(capsys, *args):
    """The real entry point in this process (the subprocess start-up costs seconds per call)."""
    with pytest.raises(SystemExit) as exc:
        main([str(a) for a in args])
    out = capsys.readouterr()
    return exc.value.code, out.out, out.err


def test_scan_writes_cloud_and_sidecar(cli, tmp_path, repo_root):
    out = tmp_path / "box.pcd"
    r = cli("scan", repo_root / BOX, "-o", out, "--camera", "kinect_qvga", "--seed", "4", "--yaw", "20")
    assert r.code == 0, r.stderr
    assert "box.pcd" in r.stdout and r.stderr == ""
    cloud = read_cloud(out)
    gt = load_sidecar(out)
    assert cloud.frame == "world" and len(cloud) == gt.n_points > 1000
    assert gt.mesh_path() == (repo_root / BOX).resolve()
    assert gt.object_name == "golden_box" and gt.data["seed"] == 4
    assert 0 < gt.object_mask().sum() < len(cloud) and gt.table_mask.any()
    assert np.allclose(cloud.viewpoint, gt.viewpoints[0], atol=1e-6)
    mesh = gt.mesh()
    lo, hi = mesh.bounds
    assert np.isclose(lo[2], 0.0) and np.isclose(hi[2], 0.12)
    obj = cloud.points[gt.object_mask()]
    assert (obj[:, 2] > -0.01).all() and (obj[:, 2] < 0.13).all()


def test_two_camera_each_and_explicit_poses(capsys, tmp_path, repo_root):
    out = tmp_path / "two.ply"
    code, _, err = run_main(capsys, "scan", repo_root / BOX, "-o", out, "--two-camera", "--each", "--no-table")
    assert code == 0, err
    gt = load_sidecar(out)
    assert [c["name"] for c in gt.cameras] == ["head", "hand"]
    n_head, n_hand = (load_sidecar(tmp_path / f"two_{k}.ply").n_points for k in ("head", "hand"))
    assert gt.n_points == n_head + n_hand and (gt.camera_index[:n_head] == 0).all()

    # --pose x,y,z, --look-from x,y,z and the equivalent 4x4 give the same cloud.
    a, b, c = tmp_path / "a.npy", tmp_path / "b.npy", tmp_path / "c.npy"
    assert run_main(capsys, "scan", repo_root / BOX, "-o", a, "--pose", "-0.6,0.1,0.5", "--no-noise",
                    "--camera", "kinect_qvga")[0] == 0
    assert run_main(capsys, "scan", repo_root / BOX, "-o", b, "--look-from", "-0.6,0.1,0.5", "--look-at", "0,0,0.06",
                    "--no-noise", "--camera", "kinect_qvga")[0] == 0
    T = np.array(json.loads((tmp_path / "a.gt.json").read_text())["cameras"][0]["matrix"])
    code, _, err = run_main(capsys, "scan", repo_root / BOX, "-o", c, "--pose", ",".join(f"{v:.12g}" for v in T.ravel()),
                            "--no-noise", "--camera", "kinect_qvga", "--object-pose", "0,0,0,0,0,0,1")
    assert code == 0, err
    pa, pb, pc = (np.load(p) for p in (a, b, c))
    assert np.allclose(pa, pb) and np.allclose(pa, pc, atol=1e-6)
    assert np.allclose(load_sidecar(c).object_pose(), np.eye(4))


def _bad_meshes(tmp_path):
    (tmp_path / "empty.obj").write_bytes(b"")
    (tmp_path / "garbage.obj").write_text("this is not a mesh\n")
    (tmp_path / "nofaces.stl").write_text("solid x\nendsolid x\n")
    (tmp_path / "nan.obj").write_text("v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n")
    (tmp_path / "flat.obj").write_text("v 0 0 0\nv 0 0 0\nv 0 0 0\nf 1 2 3\n")
    (tmp_path / "mesh.txt").write_text("v 0 0 0\n")
    (tmp_path / "adir.obj").mkdir()
    return ["missing.obj", "empty.obj", "garbage.obj", "nofaces.stl", "nan.obj", "flat.obj", "mesh.txt", "adir.obj"]


def test_bad_meshes_are_input_errors(tmp_path):
    for name in _bad_meshes(tmp_path):
        with pytest.raises(InputError, match=name):
            load_mesh(tmp_path / name)


def test_bad_mesh_cli_exit_2_one_line_and_earlier_output_kept(cli, capsys, tmp_path):
    names = _bad_meshes(tmp_path)
    out = tmp_path / "keep.pcd"
    out.write_bytes(b"earlier result")
    r = cli("scan", tmp_path / "garbage.obj", "-o", out)  # as a user runs it
    assert r.code == 2 and len(r.stderr.strip().splitlines()) == 1 and "garbage.obj" in r.stderr, r.stderr
    for name in names:
        code, _, err = run_main(capsys, "scan", tmp_path / name, "-o", out)
        assert code == 2, (name, err)
        lines = err.strip().splitlines()
        assert len(lines) == 1 and name in lines[0] and "Traceback" not in err, err
    assert out.read_bytes() == b"earlier result"
    assert not (tmp_path / "keep.gt.json").exists()


def test_bad_output_suffix_and_conflicting_options(capsys, tmp_path, repo_root):
    code, _, err = run_main(capsys, "scan", repo_root / BOX, "-o", tmp_path / "x.txt")
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert run_main(capsys, "scan", repo_root / BOX, "-o", tmp_path / "x.pcd", "--pose", "1,1,1", "--look-from", "1,1,1")[0] == 2
    code, _, err = run_main(capsys, "scan", repo_root / BOX, "-o", tmp_path / "x.pcd", "--two-camera", "--camera", "xtion")
    assert code == 2 and "--camera" in err
    assert run_main(capsys, "scan", repo_root / BOX, "-o", tmp_path / "x.pcd", "--pose", "1,1,1", "--distance", "2")[0] == 2
    assert not (tmp_path / "x.pcd").exists()
    code, _, err = run_main(capsys, "scan", repo_root / BOX, "-o", tmp_path / "x.pcd", "--pose", "0,0,-1",
                            "--look-at", "0,0,-2", "--no-table")
    assert code == 3 and "sees nothing" in err


def test_mesh_info_and_scale(repo_root):
    m = load_mesh(repo_root / BOX, scale=1000.0)
    info = mesh_info(m)
    assert info["watertight"] and np.allclose(sorted(info["extents"]), [60, 80, 120])
    assert info["volume"] == pytest.approx(60 * 80 * 120)
