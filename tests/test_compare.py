"""`grasptool compare`: agreement within tolerances, the two-finger flip symmetry, drift tables,
exit codes 0 / 1 / 2."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from grasptool.cli import main
from grasptool.cloud import Cloud
from grasptool.commands.compare import parse_angle, rotation_angles
from grasptool.grasp_types import Grasp, GraspResult, load_gripper
from grasptool.io.grasps import write_grasps

GRIPPER = load_gripper("pr2")


def _grasps(n=3, seed=0):
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        closing = rng.normal(size=3)
        approach = np.cross(closing, rng.normal(size=3))
        out.append(Grasp.from_axes(rng.uniform(-0.2, 0.2, 3), closing, approach, 0.03 + 0.01 * i, 1.0 - 0.1 * i))
    return out


def _file(path, grasps, algorithm="pca"):
    write_grasps(path, GraspResult(algorithm, grasps, {"total": 0.1}), input_path=None,
                 cloud=Cloud(np.zeros((5, 3))), gripper=GRIPPER, config={"seed": 0})
    return path


def _run(capsys, *args):
    with pytest.raises(SystemExit) as info:
        main(["compare", *map(str, args)])
    out = capsys.readouterr()
    return info.value.code, out.out, out.err


def _moved(g: Grasp, dpos=(0, 0, 0), rot_z=0.0, dwidth=0.0) -> Grasp:
    """`g` shifted, turned about its own approach axis, opened wider."""
    r = Rotation.from_quat(g.quaternion) * Rotation.from_euler("z", rot_z)
    return Grasp(g.position + np.asarray(dpos), r.as_quat(), g.width + dwidth, g.score)


def test_identical_files_agree(tmp_path, capsys):
    a = _file(tmp_path / "a.json", _grasps())
    code, out, _ = _run(capsys, a, a)
    assert code == 0 and "agrees" in out and "3 grasp(s)" in out


def test_flip_about_the_approach_axis_is_the_same_grasp(tmp_path, capsys):
    g = _grasps()
    a = _file(tmp_path / "a.json", g)
    b = _file(tmp_path / "b.json", [_moved(x, rot_z=math.pi) for x in g])
    assert _run(capsys, a, b)[0] == 0
    c = _file(tmp_path / "c.json", [_moved(x, rot_z=math.pi / 2) for x in g])
    code, out, _ = _run(capsys, a, c)
    assert code == 1 and "DRIFT" in out and "90.000" in out


@pytest.mark.parametrize("change,args,expected", [
    (dict(dpos=(0.004, 0, 0)), [], 0),
    (dict(dpos=(0.006, 0, 0)), [], 1),
    (dict(dpos=(0.006, 0, 0)), ["--pos-tol", "0.01"], 0),
    (dict(rot_z=math.radians(4)), [], 0),
    (dict(rot_z=math.radians(6)), [], 1),
    (dict(rot_z=math.radians(6)), ["--angle-tol", "0.2rad"], 0),
    (dict(dwidth=0.006), [], 1),
    (dict(dwidth=0.006), ["--width-tol", "0.01"], 0),
])
def test_tolerances(tmp_path, capsys, change, args, expected):
    g = _grasps()
    a = _file(tmp_path / "a.json", g)
    b = _file(tmp_path / "b.json", [g[0], _moved(g[1], **change), g[2]])
    code, out, _ = _run(capsys, a, b, *args)
    assert code == expected, out
    if expected == 1:
        assert "drifts" in out and "1 of 3" in out


def test_count_top_and_order(tmp_path, capsys):
    g = _grasps(4)
    a = _file(tmp_path / "a.json", g)
    fewer = _file(tmp_path / "fewer.json", g[:2])
    code, out, _ = _run(capsys, a, fewer)
    assert code == 1 and "number of grasps differs: 4 vs 2" in out
    assert _run(capsys, a, fewer, "--top", "2")[0] == 0
    swapped = _file(tmp_path / "swapped.json", [g[1], g[0], g[2], g[3]])
    assert _run(capsys, a, swapped)[0] == 1
    assert _run(capsys, a, swapped, "--any-order")[0] == 0


def test_algorithm_or_status_change_is_drift(tmp_path, capsys):
    g = _grasps()
    a = _file(tmp_path / "a.json", g)
    code, out, _ = _run(capsys, a, _file(tmp_path / "b.json", g, algorithm="cshape"))
    assert code == 1 and "algorithm differs: pca vs cshape" in out
    code, out, _ = _run(capsys, a, _file(tmp_path / "none.json", []))
    assert code == 1 and "status differs: ok vs no_grasp" in out


def test_bad_input_exits_2(tmp_path, capsys):
    a = _file(tmp_path / "a.json", _grasps())
    code, _, err = _run(capsys, a, tmp_path / "missing.json")
    assert code == 2 and err.strip() == f"grasptool: error: {tmp_path / 'missing.json'}: file not found"
    code, _, err = _run(capsys, a, a, "--angle-tol", "five")
    assert code == 2 and "--angle-tol" in err and "Traceback" not in err


def test_on_a_real_algorithm_output(tmp_path, cli, capsys, repo_root):
    """The JSON of a real run (pca on a bundled cloud) against itself and a drifted copy."""
    import json

    out = tmp_path / "mug.json"
    res = cli("pca", repo_root / "clouds" / "mug_notable.pcd", "-o", out)
    assert res.code == 0, res.stderr
    assert _run(capsys, out, out)[0] == 0
    doc = json.loads(out.read_text())
    doc["grasps"][0]["position"][2] += 0.01
    drifted = tmp_path / "drifted.json"
    drifted.write_text(json.dumps(doc))
    code, text, _ = _run(capsys, out, drifted)
    assert code == 1 and "10.000 !" in text


def test_parse_angle():
    assert parse_angle("5deg") == pytest.approx(math.radians(5))
    assert parse_angle("5") == pytest.approx(math.radians(5))
    assert parse_angle("0.1rad") == pytest.approx(0.1)


@settings(max_examples=50, deadline=None)
@given(q=st.lists(st.floats(-1, 1), min_size=4, max_size=4), theta=st.floats(-math.pi, math.pi))
def test_property_angle_about_approach_axis(q, theta):
    q = np.array(q)
    if np.linalg.norm(q) < 1e-3:
        return
    r = Rotation.from_quat(q)
    turned = (r * Rotation.from_euler("z", theta)).as_quat()
    expected = min(abs(theta), math.pi - abs(theta))  # 180 degrees about z is the same grasp
    assert rotation_angles(q, turned)[0, 0] == pytest.approx(expected, abs=1e-6)
    assert rotation_angles(turned, q)[0, 0] == pytest.approx(expected, abs=1e-6)
