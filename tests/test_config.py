"""Configs: every bundled YAML validates; bad keys and values are one clear line."""

from pathlib import Path

import pytest

from grasptool.config import CONFIG_ROOT, load_model, resolve_named
from grasptool.errors import ConfigError
from grasptool.grasp_types import Gripper, load_gripper
from grasptool.perception.segment import SegmentConfig


@pytest.mark.parametrize("name", ["lacquey_fetch", "pr2", "robotiq_2f85", "franka_hand"])
def test_bundled_grippers_load(name):
    g = load_gripper(name)
    assert g.name == name and 0 < g.max_opening <= 0.2 and g.finger_depth > 0


def test_every_bundled_gripper_file_is_valid():
    for path in sorted((CONFIG_ROOT / "grippers").glob("*.yaml")):
        load_model(Gripper, path)


def test_unknown_key_names_file_key_and_allowed(tmp_path):
    p = tmp_path / "g.yaml"
    p.write_text((CONFIG_ROOT / "grippers" / "pr2.yaml").read_text() + "finger_lenght: 0.1\n")
    with pytest.raises(ConfigError) as exc:
        load_model(Gripper, p)
    msg = str(exc.value)
    assert str(p) in msg and "finger_lenght" in msg and "finger_depth" in msg


def test_bad_literal_lists_allowed_values(tmp_path):
    p = tmp_path / "g.yaml"
    p.write_text((CONFIG_ROOT / "grippers" / "pr2.yaml").read_text().replace("kind: parallel", "kind: vacuum"))
    with pytest.raises(ConfigError, match="allowed: 'parallel' or 'underactuated'"):
        load_model(Gripper, p)


def test_nested_unknown_key_lists_nested_allowed(tmp_path):
    p = tmp_path / "s.yaml"
    p.write_text("table:\n  iterationz: 3\n")
    with pytest.raises(ConfigError, match=r"table\.iterationz.*distance_threshold"):
        load_model(SegmentConfig, p)


def test_invalid_yaml_reports_line(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("a: [1, 2\nb: 3\n")
    with pytest.raises(ConfigError, match="invalid YAML at line"):
        load_model(SegmentConfig, p)


def test_out_of_range_value(tmp_path):
    p = tmp_path / "g.yaml"
    p.write_text((CONFIG_ROOT / "grippers" / "pr2.yaml").read_text().replace("max_opening: 0.090", "max_opening: -1"))
    with pytest.raises(ConfigError, match="max_opening"):
        load_model(Gripper, p)


def test_dotted_overrides_reach_nested_sections():
    cfg = load_model(SegmentConfig, None, {"table.distance_threshold": 0.02, "voxel_size": 0.01, "seed": None})
    assert cfg.table.distance_threshold == 0.02 and cfg.voxel_size == 0.01 and cfg.seed == 0


def test_unknown_gripper_name_lists_known():
    with pytest.raises(ConfigError, match="known: .*pr2"):
        resolve_named("grippers", "robotiq_3f")


def test_missing_and_directory_config(tmp_path):
    with pytest.raises(ConfigError, match="not found"):
        load_model(SegmentConfig, tmp_path / "nope.yaml")
    with pytest.raises(ConfigError, match="directory"):
        load_model(SegmentConfig, tmp_path)


def test_bundled_segment_config_matches_defaults_keys():
    cfg = load_model(SegmentConfig, Path(CONFIG_ROOT / "algorithms" / "segment.yaml"))
    assert cfg.select == "largest"
