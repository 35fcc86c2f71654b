"""Exit codes of inputs that used to crash or be killed: a planar cloud for concavity, Qhull's
precision errors, and allocations that cannot fit in memory (a millimetre cloud read as metres)
are exit 2 with one line saying why, never exit 1 or an OOM kill."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from grasptool.batch import Job, plan_outputs, run_batch
from grasptool.cloud import Cloud
from grasptool.errors import InputError
from grasptool.io.clouds import write_cloud


def _one_line(stderr: str) -> str:
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in stderr, stderr
    return lines[0]


def test_concavity_on_a_planar_cloud_is_exit_2_with_the_reason(cli, tmp_path):
    g = np.arange(-0.05, 0.05, 0.004)
    path = tmp_path / "plane.pcd"
    write_cloud(path, Cloud(np.array(np.meshgrid(g, g, [0.5])).reshape(3, -1).T))
    res = cli("concavity", path, "-o", tmp_path / "g.json")
    assert res.code == 2, res
    assert f"{path}: all points lie in one plane" in _one_line(res.stderr)
    assert not (tmp_path / "g.json").exists()


def _qhull_fails(job: Job) -> int:
    from scipy.spatial import ConvexHull

    ConvexHull(np.zeros((5, 3)))  # all points equal: QH6154 initial simplex is flat
    return 0


def test_a_qhull_error_is_bad_input_not_internal(tmp_path, capsys):
    code = run_batch(plan_outputs([Path("flat.pcd")], str(tmp_path / "o.json"), ".json"), _qhull_fails)
    assert code == 2
    err = capsys.readouterr().err
    assert "flat.pcd: degenerate geometry (Qhull QH6" in err and "error: flat.pcd: internal error" not in err


@pytest.fixture
def mm_cloud() -> Cloud:
    """A 60 mm cube of points written in millimetres (values ~1000x a metre cloud's)."""
    return Cloud(np.random.default_rng(0).uniform(-30, 30, (3000, 3)) + [0, 0, 500])


def test_boundary_refuses_a_pair_table_that_cannot_fit(mm_cloud, monkeypatch):
    from grasptool.grasping.boundary import load_config, plan
    from grasptool.grasp_types import load_gripper

    monkeypatch.setenv("GRASPTOOL_MAX_MEMORY", "2G")
    with pytest.raises(InputError, match=r"boundary: \d+ finger candidates \([\d,]+ pairs\) would need about "
                                         r"[\d.]+ GB of memory, more than the 2.1 GB available; is the cloud in metres"):
        plan(mm_cloud, load_gripper("lacquey_fetch"), load_config(None, {}))


def test_concavity_refuses_a_hull_that_cannot_fit(mm_cloud, monkeypatch):
    from grasptool.grasping.concavity import load_config, plan
    from grasptool.grasp_types import load_gripper

    monkeypatch.setenv("GRASPTOOL_MAX_MEMORY", "2G")
    with pytest.raises(InputError, match=r"concavity: an outer hull of extent .* would need about [\d.]+ GB "
                                         r"of memory.*millimetre files need --scale 0.001"):
        plan(mm_cloud, load_gripper("lacquey_fetch"), load_config(None, {}))


def test_memory_budget_reads_the_environment(monkeypatch):
    from grasptool.memory import budget, check_allocation, parse_size

    assert parse_size("4G") == 4 * 2**30 and parse_size("512M") == 512 * 2**20 and parse_size("1000") == 1000
    monkeypatch.setenv("GRASPTOOL_MAX_MEMORY", "1M")
    assert budget() == 2**20
    check_allocation("x", 1000, 1000, "a small table")  # 1 MB decimal fits in 1 MiB
    with pytest.raises(InputError, match="x: a big table would need about 2.0 MB"):
        check_allocation("x", 2000, 1000, "a big table")


SCENE = Path(__file__).resolve().parent.parent / "clouds" / "golden_box_table.pcd"


@pytest.mark.parametrize("args,expect", [
    (["--normal-hint", "0,0,0"], "the table normal must not be zero"),
    (["--min-distance", "3", "--max-distance", "1"], "min distance 3 m is not below max distance 1 m"),
])
def test_segment_options_that_cannot_work_are_usage_errors(cli, tmp_path, args, expect):
    res = cli("segment", SCENE, "-o", tmp_path / "o.pcd", *args)
    assert res.code == 2, res
    assert expect in res.stderr and "Traceback" not in res.stderr and "RuntimeWarning" not in res.stderr
    assert list(tmp_path.iterdir()) == []
