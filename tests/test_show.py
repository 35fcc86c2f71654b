"""`grasptool show` on the real outputs of every grasp algorithm and of plan-motion: the PNG is a
real picture (size, not blank), the gripper lands where the grasp projects, the log's features
are drawn, trajectory strips show the robot in every panel, bad input is exit 2."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import ROOT, run_grasptool
from matplotlib.image import imread

from grasptool.errors import InputError
from grasptool.grasp_types import Grasp, Gripper
from grasptool.io.clouds import read_cloud
from grasptool.pictures.draw import CLOSING_COLOUR, draw_grasps
from grasptool.pictures.files import load_doc
from grasptool.pictures.mcap_features import DEFAULT_TOPICS, read_layers

CLOUDS = ROOT / "clouds"
# one bundled cloud per algorithm, of the kind it is made for
RUNS = {
    "pca": CLOUDS / "spray_bottle_notable.pcd",
    "boundary": CLOUDS / "table_tennis_racket_notable.pcd",
    "cshape": CLOUDS / "mug_notable.pcd",
    "concavity": CLOUDS / "wine_glass_twocam.pcd",
}
# a legend entry each algorithm's picture must have (its key intermediate step)
KEY_LABEL = {"pca": "principal axis", "boundary": "step points", "cshape": "C-shapes passed",
             "concavity": "concavity per point (blue low, red high)"}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("show_runs")
    out = {}
    for alg, cloud in RUNS.items():
        if not (ROOT / "grasptool" / "commands" / f"{alg}.py").exists():
            continue
        r = run_grasptool(alg, cloud, "-o", d / f"{alg}.json", "--log", d / f"{alg}.mcap", cwd=d)
        assert r.code == 0, f"{alg}: {r.stderr}"
        out[alg] = (d / f"{alg}.json", d / f"{alg}.mcap")
    return out


def show_inproc(*args, fails: bool = False):
    """`grasptool show ...` in this process (no interpreter start-up). With `fails`, the run must
    stop on an InputError (exit 2 through the entry point; one subprocess test checks that)."""
    from click.testing import CliRunner

    from grasptool.cli import cli

    r = CliRunner().invoke(cli, ["show", *map(str, args)])
    if fails:
        assert isinstance(r.exception, InputError), r.exception
        return str(r.exception)
    assert r.exit_code == 0, (r.output, r.exception)
    return r.output


def _non_white(img: np.ndarray) -> float:
    return float((img[..., :3].min(axis=2) < 0.95).mean())


def _window(img, px, half=3):
    c, r = int(round(px[0])), int(round(px[1]))
    return img[max(r - half, 0):r + half + 1, max(c - half, 0):c + half + 1, :3].reshape(-1, 3)


@pytest.mark.parametrize("alg", list(RUNS))
def test_gripper_pixels_where_the_grasp_projects(runs, alg, tmp_path):
    if alg not in runs:
        pytest.fail(f"{alg}: command missing")
    doc = load_doc(runs[alg][0])
    grasp = Grasp.from_json(doc["grasps"][0])
    cloud = read_cloud(doc["input"]["path"])
    png = tmp_path / "one.png"
    info = draw_grasps(png, [grasp], Gripper(**doc["gripper"]), cloud.points, None, view="iso", size_px=500)
    img = imread(png)
    assert img.shape[:2] == (500, 500) and info["size"] == (500, 500)
    assert 0.02 < _non_white(img) < 0.9
    # the closing line (pure red, drawn on top) passes through the grasp position
    px = info["grasp_pixels"][0]
    assert 0 <= px[0] < 500 and 0 <= px[1] < 500
    red = np.asarray(CLOSING_COLOUR[:3])
    assert (np.abs(_window(img, px) - red).max(axis=1) < 0.2).any(), f"{alg}: no closing-line pixel at {px}"
    # the finger boxes: the best grasp's colour (viridis top = yellow, alpha-blended: blue well below red)
    for fpx in info["finger_pixels"][0]:
        w = _window(img, fpx, 4)
        assert ((w[:, 0] - w[:, 2] > 0.25) & (w[:, 1] > 0.5)).any(), f"{alg}: no gripper colour at {fpx}"
    # a shifted grasp moves the pixels: the projection is computed, not fixed
    moved = Grasp(grasp.position + [0.05, 0.0, 0.0], grasp.quaternion, grasp.width, grasp.score)
    info2 = draw_grasps(tmp_path / "two.png", [grasp, moved], Gripper(**doc["gripper"]), cloud.points, size_px=500)
    assert np.linalg.norm(info2["grasp_pixels"][1] - info2["grasp_pixels"][0]) > 5


@pytest.mark.parametrize("alg", list(RUNS))
def test_show_with_the_log_draws_its_features(runs, alg, tmp_path):
    if alg not in runs:
        pytest.fail(f"{alg}: command missing")
    js, log = runs[alg]
    layers = read_layers(log, DEFAULT_TOPICS[alg])
    assert layers and all(len(ly.data) for ly in layers if ly.kind != "frame")
    assert KEY_LABEL[alg] in {ly.label for ly in layers}
    plain, feat = tmp_path / "plain.png", tmp_path / "feat.png"
    show_inproc(js, "-o", plain, "--size", "400", "--top", "2")
    show_inproc(js, "--log", log, "-o", feat, "--size", "400", "--top", "2")
    a, b = imread(plain), imread(feat)
    assert b.shape[:2] == (400, 400) and feat.stat().st_size > 15_000
    assert 0.02 < _non_white(b) < 0.9
    assert len(np.unique((b[..., :3] * 255).astype(np.uint8).reshape(-1, 3), axis=0)) > 50
    assert np.abs(a[..., :3] - b[..., :3]).max(axis=2).mean() > 0.002  # the features changed the picture


def test_feature_topics_choice_list_and_unknown(runs, tmp_path):
    alg = next(iter(runs))
    js, log = runs[alg]
    out = show_inproc(js, "--log", log, "--feature-topics", "list", "-o", tmp_path / "x.png")
    assert f"/{alg}/input" in out and "*" in out
    r = run_grasptool("show", js, "--log", log, "--feature-topics", "/nope", "-o", tmp_path / "x.png")
    assert r.code == 2 and "/nope" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "x.png").exists()
    assert "MCAP" in show_inproc(js, "--log", js, "-o", tmp_path / "x.png", fails=True)  # JSON as the log
    # choosing topics draws those only
    layers = read_layers(log, [f"/{alg}/input"])
    assert [ly.kind for ly in layers] == ["points"] and len(layers[0].data) == load_doc(js)["input"]["n_points"]


def test_boundary_entity_selection(runs):
    if "boundary" not in runs:
        pytest.fail("boundary command missing")
    layers = read_layers(runs["boundary"][1], ["/boundary/obb#main_plane"])
    assert [ly.kind for ly in layers] == ["lines"] and len(layers[0].data[0]) == 5  # closed loop of 4


def test_trajectory_strip(tmp_path):
    traj = tmp_path / "traj.json"
    r = run_grasptool("plan-motion", "--scene", "thesis_b1", "-o", traj, "--time-limit", "2")
    assert r.code == 0, r.stderr
    png = tmp_path / "strip.png"
    show_inproc(traj, "--scene", ROOT / "configs/scenes/thesis_b1.yaml", "-o", png, "--poses", "4", "--size", "400")
    img = imread(png)
    h, w = img.shape[:2]
    assert w == 4 * 200 and h > 150
    orange = (img[..., 0] > 0.8) & (img[..., 1] > 0.4) & (img[..., 1] < 0.7) & (img[..., 2] < 0.3)
    for k in range(4):  # the robot is in every panel
        assert orange[:, k * 200:(k + 1) * 200].mean() > 0.005, f"panel {k}: no robot"
    # the poses differ: start and goal panels are not the same picture
    assert np.abs(img[:, :200, :3] - img[:, 600:800, :3]).mean() > 0.005
    assert "no_such_scene" in show_inproc(traj, "--scene", "no_such_scene", "-o", tmp_path / "y.png", fails=True)


def test_bad_json_is_exit_2(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"schema": "other/1"}')
    assert "bad.json" in show_inproc(bad, "-o", tmp_path / "x.png", fails=True)


def test_thinning_keeps_connected_runs_whole():
    from grasptool.pictures.mcap_features import _thin

    t = np.linspace(0, np.pi, 31)
    runs = [np.stack([np.column_stack([np.cos(t[:-1]), np.sin(t[:-1]), np.full(30, z)]),
                      np.column_stack([np.cos(t[1:]), np.sin(t[1:]), np.full(30, z)])], axis=1)
            for z in np.arange(10.0)]
    segs = np.concatenate(runs)  # 10 arcs of 30 joined segments
    kept = _thin(segs, 100)
    assert 30 <= len(kept) <= 100 and len(kept) % 30 == 0
    for arc in kept.reshape(-1, 30, 2, 3):  # each kept arc whole and in order
        assert np.allclose(arc[1:, 0], arc[:-1, 1]) and len(np.unique(arc[:, 0, 2])) == 1
    assert len(_thin(segs, 1000)) == 300


def test_default_entity_missing_draws_the_topic_whole(runs):
    if "boundary" not in runs:
        pytest.fail("boundary command missing")
    log = runs["boundary"][1]
    with pytest.raises(InputError, match="no entity nope"):
        read_layers(log, ["/boundary/obb#nope"])
    whole = read_layers(log, ["/boundary/obb#nope"], strict=False)
    assert {ly.kind for ly in whole} == {"lines", "boxes"}  # main plane and the OBB
