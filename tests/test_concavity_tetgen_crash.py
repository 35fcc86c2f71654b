"""TetGen segfaulted on one evaluation cloud (oatmeal_box, pose 2) and took the planning process
with it. It now runs in a forked child: a crash there is a TetGen failure like its reported
errors, and the free space comes from the Delaunay fallback with the reason recorded.

tests/data/oatmeal_box_pose2_cloud.npz is that cloud as the evaluation renders it:
`render_pose(PoseJob(<oatmeal_box sidecar>, "oatmeal_box", 2, 0, ("concavity",), "lacquey_fetch", 3))`
from grasptool.sim.evaluate (points in the world frame, no normals, and the table plane)."""

from __future__ import annotations

import faulthandler
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from grasptool.grasping.concavity import field as cf

CLOUD = Path(__file__).parent / "data" / "oatmeal_box_pose2_cloud.npz"

PLAN_SCRIPT = """
import json, sys
import numpy as np
from grasptool.cloud import Cloud
from grasptool.grasp_types import load_gripper
from grasptool.sim.evaluate import algorithm_config, algorithm_module, trial_scene

d = np.load(sys.argv[1])
mod = algorithm_module("concavity")
cloud = Cloud(points=d["points"], frame="world")
cfg = algorithm_config("concavity", mod)
r = mod.plan(cloud, load_gripper("lacquey_fetch"), cfg, scene=trial_scene(cloud, d["table_plane"].tolist()))
c = r.extra["concavity"]
print(json.dumps({"status": r.status, "free_space": c["free_space"], "note": c.get("free_space_note"),
                  "n_tetrahedra": c["n_tetrahedra"], "n_grasps": len(r.grasps)}))
"""


def test_the_crashing_cloud_plans_in_a_process_that_survives(repo_root):
    # a separate interpreter: a regression kills that one, not pytest
    r = subprocess.run([sys.executable, "-c", PLAN_SCRIPT, str(CLOUD)], cwd=repo_root, capture_output=True,
                       text=True, timeout=180)
    assert r.returncode == 0, f"planning died (exit code {r.returncode}): {r.stderr[-2000:]}"
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out["status"] in ("ok", "no_grasp")
    assert out["n_tetrahedra"] > 0
    assert out["free_space"] in ("tetgen", "delaunay (tetgen failed)")
    if out["free_space"] != "tetgen":  # the fallback says why
        assert out["note"]


def _segfault():
    faulthandler.disable()  # pytest's handler would print the child's traceback first
    os.kill(os.getpid(), signal.SIGSEGV)


def _report_failure():
    raise cf._TetgenFailed("Internal TetGen error within `recoversubfaces`.")


def _arrays(n):
    return np.arange(3 * n, dtype=float).reshape(n, 3), np.arange(4 * n, dtype=np.int32).reshape(n, 4)


def test_a_crash_in_the_child_is_a_tetgen_failure():
    with pytest.raises(cf._TetgenFailed, match="SIGSEGV"):
        cf.run_forked(_segfault)


def test_the_child_reports_tetgen_errors_and_returns_its_arrays():
    with pytest.raises(cf._TetgenFailed, match="recoversubfaces"):
        cf.run_forked(_report_failure)
    nodes, elems = cf.run_forked(_arrays, 50_000)  # a few MB through the pipe
    want = _arrays(50_000)
    assert np.array_equal(nodes, want[0]) and np.array_equal(elems, want[1])
    assert elems.dtype == np.int32


def test_a_bug_in_the_child_is_not_taken_for_a_tetgen_failure():
    with pytest.raises(RuntimeError, match="ZeroDivisionError"):
        cf.run_forked(lambda: 1 / 0)
