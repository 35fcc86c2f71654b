"""The lazy packages (lazy_loader stubs, grasptool/**/__init__.pyi) and what a call imports.

Start-up time itself is measured by bench/bench_startup.py as a ratio; here the import sets
are checked: a name in a stub must resolve, and light calls must not load the heavy libraries
they do not use."""

from __future__ import annotations

import importlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import ROOT

PACKAGES = ["grasptool", "grasptool.io", "grasptool.perception", "grasptool.perception.scan", "grasptool.planning", "grasptool.reports",
            "grasptool.sim", "grasptool.corpus", "grasptool.robots", "grasptool.grasping", "grasptool.geometry"]
HEAVY = ("scipy", "open3d", "trimesh", "pybullet", "matplotlib", "mcap", "foxglove_schemas_protobuf", "rich",
         "shapely", "sklearn", "jsonschema", "coacd", "tetgen", "pydantic", "numpy")


@pytest.mark.parametrize("package", PACKAGES)
def test_every_name_in_a_stub_resolves(package):
    pkg = importlib.import_module(package)
    stub = Path(pkg.__file__).with_suffix(".pyi")
    assert stub.exists()
    # grasptool.grasping keeps its own names (the registry) beside the stub's: its list is _lazy_all
    names = [n for n in getattr(pkg, "_lazy_all", None) or pkg.__all__ if n != "__version__"]
    assert names
    for name in names:
        assert getattr(pkg, name) is not None, f"{package}.{name}"


def test_a_module_missing_from_a_stub_still_imports():
    # `from package import module` falls back to the import system when the stub does not name it
    from grasptool.io import textrows

    assert textrows.__name__ == "grasptool.io.textrows"


def _loaded_by(*args, depth: int = 1) -> set[str]:
    """The heavy libraries a CLI call imports (top-level names; depth 2: scipy.spatial etc. too)."""
    code = ("import sys, json\nfrom grasptool.cli import main\ntry:\n    main(sys.argv[1:])\nexcept SystemExit:\n"
            "    pass\n"
            # a lazy_loader.load proxy not reached yet is not loaded
            "loaded = [m for m, mod in sys.modules.items() if type(mod).__name__ != '_LazyModule']\n"
            f"print(json.dumps(sorted({{'.'.join(m.split('.')[:{depth}]) for m in loaded}})))")
    env = dict(os.environ, CI="true")
    proc = subprocess.run([sys.executable, "-c", code, *map(str, args)], capture_output=True, text=True, cwd=ROOT,
                          env=env, timeout=300)
    names = set(json.loads(proc.stdout.strip().splitlines()[-1]))
    return {n for n in names if n.split(".")[0] in HEAVY}


def test_help_loads_no_library():
    assert _loaded_by("--help") == set()


def test_one_cloud_cshape_loads_only_what_it_uses(tmp_path):
    loaded = _loaded_by("cshape", ROOT / "clouds" / "mug_notable.pcd", "-o", tmp_path / "g.json")
    assert (tmp_path / "g.json").exists()
    # numpy and pydantic (configs). No scipy: the KD-tree, the rotations and the unseen part's
    # closing come from grasptool.geometry (pykdtree, numpy). No jsonschema: jsonschema-rs checks
    # the output, jsonschema words the problems of a document that fails (io/grasps.py)
    assert loaded == {"numpy", "pydantic"}


def test_compare_and_evaluate_help_load_no_scipy_subpackage():
    for command in ("compare", "evaluate", "cache"):
        loaded = _loaded_by(command, "--help", depth=2)
        assert not {n for n in loaded if n.startswith("scipy.") and not n.startswith("scipy._")} - {"scipy.version"}, \
            (command, loaded)


HELP_COMMANDS = ["cshape", "boundary", "concavity", "execute", "evaluate", "segment", "pca", "grasp", "show", "scan",
                 "plan-motion", "compare", "benchmark-planners"]


@pytest.mark.parametrize("command", HELP_COMMANDS)
def test_command_help_loads_no_pydantic_scipy_spatial_or_open3d(command):
    # --help shows config defaults read from the YAML (commands/common.ConfigDefault) and needs
    # no model: grasptool.config imports pydantic only to validate, the gripper's module loads
    # when a job runs (about 0.07 s of every --help). pca --help loaded open3d (the sidecar's
    # renderer) and scipy.spatial, about 1.5 s; segment's and grasp's loaded scipy.spatial
    # through the segmentation methods
    loaded = _loaded_by(command, "--help", depth=2)
    top = {n.split(".")[0] for n in loaded}
    assert "pydantic" not in top, loaded
    assert not top & {"open3d", "trimesh", "pybullet"}, loaded
    assert "scipy.spatial" not in loaded, loaded
    if command != "compare":  # its lazy scipy.optimize imports the scipy package (see above)
        assert "scipy" not in top, loaded


def test_one_cloud_pca_without_a_camera_move_loads_no_renderer(tmp_path):
    # the sidecar beside the cloud makes a re-scan possible; its scene (trimesh) and the
    # renderer (open3d) load only when the camera move happens, which the mug's view does not need
    loaded = _loaded_by("pca", ROOT / "clouds" / "mug_notable.pcd", "-o", tmp_path / "p.json")
    doc = json.loads((tmp_path / "p.json").read_text())
    assert doc["status"] == "ok" and "camera_move" not in doc["extra"]
    assert not loaded & {"open3d", "trimesh"}, loaded
