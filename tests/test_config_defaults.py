"""Config defaults live in two places, the pydantic models and configs/algorithms/*.yaml: they
must say the same, every key (a change to one alone fails here), and the YAML, where a user reads
the defaults, must write every key of the model (a key left out would hide its default)."""

from __future__ import annotations

import pytest

from grasptool import grasping
from grasptool.config import default_config_path, load_model, read_yaml
from grasptool.perception.segment import SegmentConfig


def _flat(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict) and v:
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def _configs():
    yield "segment", load_model(SegmentConfig, default_config_path("algorithms", "segment"))
    for name in grasping.ALGORITHMS:
        yield name, grasping.module(name).load_config(default_config_path("algorithms", name), {})


def test_every_registered_algorithm_has_its_yaml():
    for name in grasping.ALGORITHMS:
        assert default_config_path("algorithms", name).exists(), name


@pytest.mark.parametrize("name,cfg", list(_configs()), ids=lambda v: v if isinstance(v, str) else "")
def test_yaml_and_model_defaults_agree(name, cfg):
    from_yaml = _flat(cfg.model_dump(mode="json"))
    defaults = _flat(type(cfg)().model_dump(mode="json"))
    assert from_yaml == defaults, {k: (from_yaml.get(k), defaults.get(k)) for k in from_yaml
                                   if from_yaml.get(k) != defaults.get(k)}
    # and the YAML names every key of the model and no other (strict models refuse others on
    # load anyway); an empty section ({}) counts as its key
    in_yaml = set(_flat(read_yaml(default_config_path("algorithms", name)) or {}))
    assert in_yaml == set(defaults), {"not in the YAML": sorted(set(defaults) - in_yaml),
                                      "not in the model": sorted(in_yaml - set(defaults))}


def test_every_registered_algorithm_plans_through_one_interface():
    import inspect

    for name in grasping.ALGORITHMS:
        mod = grasping.module(name)
        params = inspect.signature(mod.plan).parameters
        assert list(params)[:3] == ["cloud", "gripper", "cfg"] and "scene" in params, name
        assert callable(mod.load_config), name
