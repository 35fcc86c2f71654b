"""The bad-input corpus (tests/bad_inputs/make_bad_inputs.py): every case is one clear error
line naming the file, the right exit code, no traceback, and no earlier output destroyed."""

from __future__ import annotations

import contextlib
import shutil
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

from grasptool.cloud import Cloud
from grasptool.config import default_config_path
from grasptool.errors import ConfigError, InputError, OutputError
from grasptool.io.clouds import read_cloud, write_cloud

sys.path.insert(0, str(Path(__file__).resolve().parent / "bad_inputs"))
from make_bad_inputs import make_cases, write_big_pcd  # noqa: E402

# Cases that are not one cloud file on the command line of a batch run
NOT_IN_BATCH = {"directory"}  # a directory argument is expanded into its files by the batch runner
CLI_EXPECT = {"directory": "directory holds no input files"}  # ... so on the command line it says so


@pytest.fixture(scope="module")
def corpus(tmp_path_factory):
    root = tmp_path_factory.mktemp("bad")
    cases = make_cases(root)
    return {c.name: c for c in cases}


def _scene(path: Path) -> Path:
    """A small table with a box on it: a valid input for segment."""
    g = np.arange(-0.3, 0.3, 0.01)
    table = np.array(np.meshgrid(g, g, [0.0])).reshape(3, -1).T
    b = np.arange(-0.03, 0.03, 0.004)
    box = np.array(np.meshgrid(b, b, b + 0.045)).reshape(3, -1).T
    write_cloud(path, Cloud(np.vstack([table, box]), frame="world", viewpoint=[0, -0.3, 0.8]))
    return path


def _one_clean_line(stderr: str) -> str:
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, f"expected one stderr line, got: {stderr!r}"
    assert "Traceback" not in stderr
    return lines[0]


def test_corpus_has_at_least_50_cases(corpus):
    assert len(corpus) >= 50
    assert {c.kind for c in corpus.values()} == {"cloud", "config", "gripper", "output", "grasps"}


def test_every_bad_cloud_is_one_line_input_error_naming_the_file(corpus):
    for case in (c for c in corpus.values() if c.kind == "cloud"):
        with pytest.raises(InputError) as info:
            read_cloud(case.path)
        msg = str(info.value)
        assert str(case.path) in msg, (case.name, msg)
        assert case.expect in msg, (case.name, msg)
        assert "\n" not in msg, (case.name, msg)


# one process per case costs seconds; the batch test below runs every case through the CLI once
@pytest.mark.parametrize("name", ["empty_pcd", "truncated_binary_pcd", "nan_only_pcd", "mcap_without_clouds_mcap",
                                  "directory"])
def test_segment_on_a_bad_cloud_exits_2_and_keeps_earlier_output(cli, corpus, tmp_path, name):
    case = corpus[name]
    out = tmp_path / "object.pcd"
    out.write_bytes(b"earlier result")
    res = cli("segment", case.path, "-o", out)
    assert res.code == 2, res
    line = _one_clean_line(res.stderr)
    assert line.startswith("grasptool: error: ") and CLI_EXPECT.get(name, case.expect) in line, line
    assert out.read_bytes() == b"earlier result"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["object.pcd"]  # no temp files left


def test_segment_batch_of_bad_clouds_reports_each_once_and_processes_the_good_one(cli, corpus, tmp_path):
    bad = [c for c in corpus.values() if c.kind == "cloud" and c.name not in NOT_IN_BATCH]
    good = _scene(tmp_path / "good.pcd")
    res = cli("segment", *[c.path for c in bad], good, "-o", tmp_path / "out")
    assert res.code == 2, res
    assert "Traceback" not in res.stderr
    lines = [ln for ln in res.stderr.splitlines() if ln.startswith("grasptool: error: ")]
    assert len(lines) == len(bad), res.stderr
    for case in bad:
        assert sum(str(case.path) in ln for ln in lines) == 1, case.name
    assert (tmp_path / "out" / "good.pcd").exists()


@pytest.mark.parametrize("name", ["invalid_yaml", "unknown_key_yaml"])
def test_bad_config_exits_2(cli, corpus, tmp_path, name):
    case = corpus[name]
    res = cli("segment", _scene(tmp_path / "scene.pcd"), "--config", case.path, "-o", tmp_path / "o.pcd")
    assert res.code == 2, res
    line = _one_clean_line(res.stderr)
    assert case.expect in line and str(case.path) in line, line


def test_output_that_cannot_be_created_exits_2(cli, corpus, tmp_path):
    case = corpus["output_under_a_file"]
    res = cli("segment", _scene(tmp_path / "scene.pcd"), "-o", case.path)
    assert res.code == 2, res
    assert case.expect in _one_clean_line(res.stderr)
    with pytest.raises(OutputError, match="cannot create output directory"):
        write_cloud(case.path, Cloud(np.zeros((1, 3))))


def test_unknown_gripper_is_a_config_error_listing_the_known_ones(corpus):
    from grasptool.grasp_types import load_gripper

    with pytest.raises(ConfigError, match=r"unknown gripper 'no_such_gripper' \(known: .*pr2"):
        load_gripper(corpus["unknown_gripper"].path)


def test_unknown_gripper_on_the_command_line_exits_2(cli, corpus, tmp_path):
    case = corpus["unknown_gripper"]
    out = tmp_path / "g.json"
    out.write_text("earlier")
    res = cli("pca", _scene(tmp_path / "scene.pcd"), "--gripper", case.path, "-o", out)
    assert res.code == 2, res
    assert case.expect in _one_clean_line(res.stderr)
    assert out.read_text() == "earlier"


@pytest.mark.parametrize("name", ["not_json_json", "wrong_schema_json"])
def test_compare_on_bad_grasp_files_exits_2(cli, corpus, name):
    case = corpus[name]
    res = cli("compare", case.path, case.path)
    assert res.code == 2, res
    assert case.expect in _one_clean_line(res.stderr)


def test_single_point_reads_and_segment_fails_cleanly(cli, tmp_path):
    path = tmp_path / "one.pcd"
    write_cloud(path, Cloud(np.array([[0.1, 0.2, 0.5]])))
    assert len(read_cloud(path)) == 1
    res = cli("segment", path, "-o", tmp_path / "o.pcd")
    assert res.code == 3, res  # valid input, no object in it
    assert "no object cluster found" in _one_clean_line(res.stderr)


@contextlib.contextmanager
def _as_unprivileged_user():
    """Root reads any file whatever its mode, so drop the effective uid for the duration."""
    if os.geteuid() != 0:
        yield
        return
    os.seteuid(65534)  # nobody
    try:
        yield
    finally:
        os.seteuid(0)


def test_unreadable_file(capsys):
    import grasptool.commands.segment  # noqa: F401 - imported while we may still read everything
    from grasptool.cli import main

    with tempfile.TemporaryDirectory(prefix="grasptool-perm-") as d:
        os.chmod(d, 0o755)  # the user we become must reach the file, just not read it
        path = Path(d) / "secret.pcd"
        write_cloud(path, Cloud(np.zeros((3, 3))))
        os.chmod(path, 0o000)
        # the checkout may sit in a folder the unprivileged user cannot enter: give it a config
        config = Path(d) / "segment.yaml"
        shutil.copy(default_config_path("algorithms", "segment"), config)
        with _as_unprivileged_user():
            with pytest.raises(InputError, match="permission denied"):
                read_cloud(path)
            with pytest.raises(SystemExit) as code:
                main(["segment", str(path), "-o", str(Path(d) / "o.pcd"), "--config", str(config)])
        assert code.value.code == 2
        line = _one_clean_line(capsys.readouterr().err)
        assert "permission denied" in line and str(path) in line


def test_ten_million_points_read_within_memory(tmp_path):
    """A 10M-point binary PCD (120 MB) reads in a fresh process with a bounded peak memory."""
    path = write_big_pcd(tmp_path / "big.pcd")
    # VmHWM: the peak of this process's own memory. ru_maxrss is not: Linux keeps across exec the
    # high-water mark of the image the child was forked from (here the test worker, which after a
    # long run of tests is itself well over the bound)
    code = ("import sys; from grasptool.io.clouds import read_cloud; c = read_cloud(sys.argv[1]); "
            "hwm = next(int(l.split()[1]) for l in open('/proc/self/status') if l.startswith('VmHWM:')); "
            "print(len(c), hwm // 1024)")
    proc = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    n, peak_mb = map(int, proc.stdout.split())
    assert n == 10_000_000
    # 240 MB of float64 points + the 120 MB file read once; no copies beyond that
    assert peak_mb < 800, peak_mb


def test_nan_points_dropped_on_load_are_counted_in_the_grasp_json(tmp_path):
    from grasptool.grasp_types import GraspResult, load_gripper
    from grasptool.io.grasps import read_grasps, write_grasps

    pts = np.random.default_rng(0).uniform(-0.05, 0.05, (100, 3)) + [0, 0, 0.5]
    pts[[3, 50, 77]] = np.nan
    path = tmp_path / "some_nan.pcd"
    write_cloud(path, Cloud(pts))
    cloud = read_cloud(path)
    assert len(cloud) == 97 and cloud.dropped == {"non_finite": 3}
    out = tmp_path / "g.json"
    write_grasps(out, GraspResult(algorithm="cshape", grasps=[], reason="test"),
                 input_path=path, cloud=cloud, gripper=load_gripper("pr2"), config=None)
    doc, _ = read_grasps(out)  # validated against the schema
    assert doc["input"]["n_points"] == 97 and doc["input"]["dropped"] == {"non_finite": 3}


def test_symlink_loop_and_broken_link_are_told_apart(tmp_path):
    from grasptool.errors import InputError
    from grasptool.io.clouds import read_cloud

    (tmp_path / "a.pcd").symlink_to(tmp_path / "b.pcd")
    (tmp_path / "b.pcd").symlink_to(tmp_path / "a.pcd")
    (tmp_path / "gone.pcd").symlink_to(tmp_path / "nothing.pcd")
    with pytest.raises(InputError, match="symbolic link loop"):
        read_cloud(tmp_path / "a.pcd")
    with pytest.raises(InputError, match="broken symbolic link"):
        read_cloud(tmp_path / "gone.pcd")


def test_overflowing_npy_values_print_no_numpy_warning(tmp_path):
    """A row with an infinite coordinate is dropped and counted, with no numpy warning printed."""
    import warnings

    from grasptool.io.clouds import read_cloud

    pts = np.random.default_rng(0).uniform(-1, 1, (50, 3))
    pts[3] = np.inf
    np.save(tmp_path / "c.npy", pts)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        c = read_cloud(tmp_path / "c.npy")
    assert len(c) == 49 and c.dropped == {"non_finite": 1}
