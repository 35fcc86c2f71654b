"""`auto`: the member chosen from the cloud's geometry, the fallback order, and grasps for flat,
thin and small objects."""

import numpy as np
import pytest

from grasptool.grasping import auto
from grasptool.grasp_types import load_gripper
from grasptool.io.clouds import read_cloud
from grasptool.io.meshes import load_sidecar

CLOUDS = "clouds"


@pytest.fixture(scope="module")
def gripper():
    return load_gripper("lacquey_fetch")


def _object(name):
    """The object's points of a bundled single view and the table plane of its sidecar."""
    path = f"{CLOUDS}/{name}_table.pcd"
    gt = load_sidecar(path)
    return read_cloud(path).select(gt.labels > 0), gt.table["plane"]


@pytest.mark.parametrize("name, kind, first", [("golden_plate", "flat", "boundary-top"),
                                               ("water_bottle", "upright", "cshape-learned")])
def test_auto_picks_boundary_for_a_plate_and_cshape_for_a_bottle(gripper, name, kind, first):
    cloud, plane = _object(name)
    got_kind, order, geo = auto.choose(cloud, gripper, table_plane=plane)
    assert (got_kind, order[0]) == (kind, first)
    result = auto.plan(cloud, gripper, table_plane=plane)
    assert result.grasps and result.extra["auto"]["chosen"] == first
    assert all(g.metrics["auto_member"] == first for g in result.grasps)
    # the plate's top is below a side grasp's finger band; the bottle stands 22 cm tall
    assert (geo["height"] < gripper.finger_width) == (kind == "flat")


def _render(mesh, seed=0):
    """A single view of `mesh` standing on the corpus table, as the corpus builder renders it."""
    from grasptool.config import load_model
    from grasptool.corpus.build import DEFAULT_CONFIG, CorpusConfig, _at_resolution
    from grasptool.perception.scan import SceneObject, load_camera, place_on_table, render

    cfg = load_model(CorpusConfig, DEFAULT_CONFIG, {})
    obj = [SceneObject("x", mesh, place_on_table(mesh, top_z=0.0))]
    view = _at_resolution(cfg.single, cfg.resolution)
    scan = render(obj, load_camera(view.camera), view.pose(obj), table=cfg.table, seed=seed)
    return scan.cloud.select(scan.labels > 0), [0.0, 0.0, 1.0, 0.0]


def test_a_thin_flat_object_gets_a_grasp_from_above(gripper):
    import trimesh

    # a 3 cm thick slab lying flat, 9 x 6 cm: below the finger band, so no side C-shape fits
    cloud, plane = _render(trimesh.creation.box((0.09, 0.06, 0.03)))
    kind, order, _ = auto.choose(cloud, gripper, table_plane=plane)
    assert kind == "flat" and order[0] == "boundary-top"
    result = auto.plan(cloud, gripper, table_plane=plane)
    assert result.grasps, result.reason
    g = result.grasps[0]
    approach = g.rotation[:, 2] if hasattr(g, "rotation") else None
    if approach is not None:
        assert approach[2] < -0.9  # from above, down onto the table
    assert g.width <= gripper.max_opening


def test_a_lemon_sized_object_gets_a_grasp(gripper):
    import trimesh

    cloud, plane = _render(trimesh.creation.icosphere(subdivisions=3, radius=0.02))  # 4 cm
    result = auto.plan(cloud, gripper, table_plane=plane)
    assert result.grasps, result.reason
    assert result.extra["auto"]["small_object"]  # shorter finger candidates on the small outline
    g = result.grasps[0]
    assert g.approach[2] < -0.9 and 0.03 < g.width <= gripper.max_opening
    assert 0.005 < g.position[2] < 0.035  # closing across the lemon, above the table


def test_the_racket_gets_a_grasp(gripper):
    cloud, plane = _object("table_tennis_racket")  # 2.5 cm thick lying flat
    result = auto.plan(cloud, gripper, table_plane=plane)
    assert result.grasps and result.extra["auto"]["class"] == "flat"


def test_fallback_runs_the_next_member_when_the_first_finds_nothing(gripper):
    cloud, plane = _object("golden_plate")
    cfg = auto.AutoConfig(flat=["cshape-learned", "boundary-top"])
    result = auto.plan(cloud, gripper, cfg, table_plane=plane)
    assert result.extra["auto"]["tried"] == ["cshape-learned", "boundary-top"]
    assert result.extra["auto"]["chosen"] == "boundary-top" and "cshape-learned" in result.extra["auto"]["no_grasp"]


def test_unknown_members_are_a_config_error():
    with pytest.raises(ValueError, match="unknown auto members"):
        auto.AutoConfig(flat=["boundary", "magic"])


def test_geometry_without_a_table_uses_the_lowest_point():
    pts = np.random.default_rng(0).uniform([0, 0, 0.5], [0.1, 0.02, 0.53], (500, 3))
    geo = auto.object_geometry(pts, None)
    assert geo["height"] == pytest.approx(0.03, abs=0.002)
    assert geo["narrow_width"] == pytest.approx(0.02, abs=0.002)
    assert geo["wide_width"] == pytest.approx(0.1, abs=0.003)


def test_calibrated_rank_puts_every_members_grasps_on_one_scale(gripper):
    cloud, plane = _object("mug")  # 9.6 cm tall, 7.7 cm across: inside the train objects' range
    result = auto.plan(cloud, gripper, table_plane=plane)
    info = result.extra["auto"]
    assert info["rank"] == "calibrated" and not info["outside_calibration"]
    assert info["tried"] == auto.AutoConfig().members  # every member ran
    p = [g.metrics["auto_p"] for g in result.grasps]
    assert p == sorted(p, reverse=True) and all(0 < v < 1 for v in p)
    assert info["chosen"] == result.grasps[0].metrics["auto_member"]
    assert info["first_p"][info["chosen"]] == pytest.approx(max(info["first_p"].values()), abs=1e-6)
    model, _ = auto.load_calibration()
    g = result.grasps[0]
    name = g.metrics["auto_member"]
    assert g.metrics["auto_p"] == pytest.approx(float(model[name].probability(auto.grasp_score(name, g))))


def test_objects_unlike_the_calibrations_keep_the_class_order(gripper):
    cloud, plane = _object("water_bottle")  # 22 cm tall: taller than any train object
    info = auto.plan(cloud, gripper, table_plane=plane).extra["auto"]
    assert info["rank"] == "order" and "height" in info["outside_calibration"]


def test_a_bad_calibration_file_is_a_config_error(tmp_path):
    from grasptool.errors import ConfigError

    bad = tmp_path / "cal.json"
    bad.write_text('{"schema": "something else", "members": {}}')
    with pytest.raises(ConfigError, match="not an auto calibration"):
        auto.load_calibration(bad)
    bad.write_text('{"schema": "grasptool.auto-calibration/1", "members": {"magic": {}}}')
    with pytest.raises(ConfigError):
        auto.load_calibration(bad)
