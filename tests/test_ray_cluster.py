"""--executor ray on a real two-node Ray cluster on 127.0.0.1 (a head and a worker node, one CPU
each, each under its own temporary folder): a planner study and an evaluation give the records
of a local run; the worker node's raylet killed mid-run costs retries only (every record once,
equal to the local run's). The cluster is stopped at the end, also when a test fails."""

from __future__ import annotations

import dataclasses
import json
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

pytest.importorskip("ray", reason="Ray is in the test extra: pip install -e '.[test]'")
pytest.importorskip("grasptool.planning._ompl", reason="OMPL extension not built")

from conftest import ROOT, run_grasptool  # noqa: E402

# the `ray` command of this Python's environment (the one the nodes' workers then run)
RAY = str(Path(sys.executable).with_name("ray")) if Path(sys.executable).with_name("ray").exists() else "ray"
# Fields that measure time: they differ between any two runs, local or not.
TIMING = {"time", "solve_time", "simplify_time", "wall_time", "load_1min", "plan_s", "sim_s", "mean_plan_s", "wall_time_s",
          "trials_per_s", "time_s", "timing_s"}
# RRTConnect and KPIECE stop at their first path: a pure function of the seed (anytime planners
# that use the whole limit are not, even between two local runs).
STUDY = {
    "name": "ray-smoke", "runs": 3, "time_limits": [1.0], "seed": 5,
    "benchmarks": [{"name": "S1", "scene": "smoke", "robots": ["ur5"]}],
    "planners": {p: {"skip": True} for p in (
        "SBL", "EST", "BiEST", "ProjEST", "BKPIECE", "LBKPIECE", "RRT", "PDST", "STRIDE", "PRM", "LazyPRM",
        "RRTstar", "PRMstar", "LazyPRMstar", "FMT", "BFMT", "TRRT", "BiTRRT", "SPARS", "SPARStwo", "LBTRRT")},
}
EVAL = ("evaluate", "--algorithm", "random", "--no-baseline", "--objects", "golden_box", "--poses", "4",
        "--top-k", "1", "--hold", "0.5", "--gripper", "robotiq_2f85")


def without_timing(value):
    if isinstance(value, dict):
        return {k: without_timing(v) for k, v in value.items() if k not in TIMING}
    if isinstance(value, list):
        return [without_timing(v) for v in value]
    return value


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Cluster:
    """A head and one worker node started with `ray start --block`, each in a process group of
    its own: stopping a node is signalling its group, nothing else on the machine."""

    def __init__(self, root: Path):
        self.root = root
        self.port = _free_port()
        self.address = f"127.0.0.1:{self.port}"
        token = root / "token"
        token.write_text(secrets.token_hex(32))
        self.env = dict(os.environ, RAY_AUTH_TOKEN_PATH=str(token), RAY_USAGE_STATS_ENABLED="0",
                        # a lost node is declared dead after ~3 s instead of ~30 s
                        RAY_health_check_period_ms="1000", RAY_health_check_failure_threshold="3",
                        RAY_health_check_timeout_ms="1000")
        self.nodes: dict[str, subprocess.Popen] = {}

    def start_node(self, name: str, head: bool) -> None:
        args = [RAY, "start", "--block", "--node-ip-address", "127.0.0.1", "--num-cpus", "1",
                "--temp-dir", str(self.root / name), "--object-store-memory", str(80 * 2**20),
                "--disable-usage-stats"]
        args += ["--head", "--port", str(self.port), "--include-dashboard", "false"] if head else \
            ["--address", self.address]
        log = open(self.root / f"{name}.log", "w")
        self.nodes[name] = subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT, env=self.env,
                                            start_new_session=True)

    def alive_nodes(self) -> int:
        code = ("import ray; ray.init(address=%r, log_to_driver=False); "
                "print(sum(n['Alive'] for n in ray.nodes()))" % self.address)
        proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=self.env,
                              timeout=60)
        try:
            return int(proc.stdout.strip().splitlines()[-1])
        except (ValueError, IndexError):
            return 0

    def wait_for(self, n: int, timeout: float = 90.0) -> None:
        deadline = time.monotonic() + timeout
        while self.alive_nodes() != n:
            for name, proc in self.nodes.items():
                if proc.poll() is not None and (name == "head" or n == 2):
                    pytest.fail(f"ray node {name} exited: {(self.root / f'{name}.log').read_text()[-2000:]}")
            if time.monotonic() > deadline:
                pytest.fail(f"the Ray cluster did not reach {n} alive nodes in {timeout:.0f} s")
            time.sleep(1.0)

    def raylet_pid(self, name: str) -> int:
        """The raylet of one node: the process named raylet in that node's process group."""
        group = self.nodes[name].pid
        for entry in Path("/proc").iterdir():
            if not entry.name.isdigit():
                continue
            try:
                comm = (entry / "comm").read_text().strip()
                if comm == "raylet" and os.getpgid(int(entry.name)) == group:
                    return int(entry.name)
            except (OSError, ProcessLookupError):
                continue
        raise AssertionError(f"no raylet in the process group of node {name}")

    def stop(self) -> None:
        for proc in self.nodes.values():
            try:
                os.killpg(proc.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + 5.0
        for proc in self.nodes.values():
            try:
                proc.wait(max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
        for proc in self.nodes.values():
            try:  # the group's other processes (gcs, raylet, workers) may outlive the ray start process
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            proc.wait(5)

    def cli(self, *args, **kw):
        return run_grasptool(*args, "--executor", "ray", "--ray-address", self.address, env=self._cli_env(), **kw)

    def _cli_env(self) -> dict:
        return {k: self.env[k] for k in ("RAY_AUTH_TOKEN_PATH", "RAY_USAGE_STATS_ENABLED")}


@pytest.fixture(scope="module")
def cluster():
    # a short folder: Ray's socket paths beneath it must stay within the 107 characters of a
    # Unix socket address
    root = Path(tempfile.mkdtemp(prefix="gtray-"))
    c = Cluster(root)
    try:
        c.start_node("head", head=True)
        c.wait_for(1)
        c.start_node("worker", head=False)
        c.wait_for(2)
        yield c
    finally:
        c.stop()
        shutil.rmtree(root, ignore_errors=True)


@pytest.fixture(scope="module")
def study_file(tmp_path_factory):
    import yaml

    path = tmp_path_factory.mktemp("study") / "ray-smoke.yaml"
    path.write_text(yaml.safe_dump(STUDY))
    return path


@pytest.fixture(scope="module")
def local_eval(tmp_path_factory):
    out = tmp_path_factory.mktemp("eval-local")
    r = run_grasptool(*EVAL, "-o", out)
    assert r.code == 0, r.stderr
    return json.loads((out / "results.json").read_text())


def _runs(folder: Path) -> list[dict]:
    return [json.loads(line) for line in (folder / "runs.jsonl").read_text().splitlines()]


def test_a_planner_study_on_the_cluster_gives_the_local_records(cluster, study_file, tmp_path):
    r = run_grasptool("benchmark-planners", study_file, "-o", tmp_path / "local", "--no-db")
    assert r.code == 0, r.stderr
    r = cluster.cli("benchmark-planners", study_file, "-o", tmp_path / "ray", "--no-db")
    assert r.code == 0, r.stderr
    local, remote = _runs(tmp_path / "local"), _runs(tmp_path / "ray")
    assert len(remote) == len(local) == 6 and len({x["id"] for x in remote}) == 6
    by_id = {x["id"]: without_timing(x) for x in local}
    assert all(x["solved"] for x in remote)
    assert {x["id"]: without_timing(x) for x in remote} == by_id


@pytest.fixture
def driver(cluster, monkeypatch):
    """This test process as a driver of the cluster (for units that are test functions: shipped
    to the workers by value), disconnected afterwards."""
    import ray
    import ray.cloudpickle

    from grasptool.executor import ExecutorSpec

    monkeypatch.setenv("RAY_AUTH_TOKEN_PATH", cluster.env["RAY_AUTH_TOKEN_PATH"])
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    try:
        yield ExecutorSpec("ray", cluster.address, retries=2)
    finally:
        ray.shutdown()
        ray.cloudpickle.unregister_pickle_by_value(sys.modules[__name__])


def abort_on_kpiece(task):
    """run_one, except that KPIECE kills its process (SIGABRT) and notes each attempt."""
    from grasptool.planning.benchmark import run_one

    if task["planner"] == "KPIECE":
        import faulthandler

        from grasptool.planning import _ompl

        with open(task["attempts"], "a") as fh:
            fh.write(f"{task['seed']}\n")
        faulthandler.disable()
        _ompl._abort()
    return run_one(task)


def test_a_run_that_always_crashes_is_retried_then_recorded_and_the_study_goes_on(driver, tmp_path):
    from grasptool.planning.benchmark import Study, run_study

    attempts = tmp_path / "attempts.txt"
    study = Study.model_validate({**STUDY, "runs": 2})

    def worker(task):
        return abort_on_kpiece({**task, "attempts": str(attempts)})

    local = run_study(study, tmp_path / "local", worker=worker, progress=False)
    assert attempts.read_text().count("\n") == 2  # locally: no retry
    attempts.unlink()
    remote = run_study(study, tmp_path / "ray", worker=worker, progress=False, executor=driver)
    assert sorted(r["id"] for r in remote) == sorted(r["id"] for r in local)
    crashed = [r for r in remote if r["planner"] == "KPIECE"]
    assert all(r["crashed"] and r["status"] == "Crash" and r["reason"].startswith("worker process died (exit code")
               for r in crashed)
    assert attempts.read_text().count("\n") == 2 * (1 + driver.retries)  # each run: the first try and 2 retries
    assert {r["id"]: without_timing(r) for r in remote} == {r["id"]: without_timing(r) for r in local}


@dataclasses.dataclass(frozen=True)
class FakePose:
    object_name: str
    pose_index: int
    algorithms: tuple


def segfault_on_bad_pose_1(job):
    """A stand-in for run_pose whose "bad" algorithm kills its Ray worker on pose 1."""
    if job.pose_index == 1 and "bad" in job.algorithms:
        import faulthandler

        faulthandler.disable()
        os.kill(os.getpid(), signal.SIGSEGV)
    return [{"object": job.object_name, "pose": job.pose_index, "algorithm": a, "status": "ok"}
            for a in job.algorithms]


def test_a_pose_that_kills_its_worker_loses_only_that_algorithm(driver, monkeypatch):
    from grasptool.commands import evaluate as command

    monkeypatch.setattr(command, "_run", segfault_on_bad_pose_1)
    jobs = [FakePose("o", k, ("good", "bad")) for k in range(3)]
    remote = command._map(jobs, 1, executor=driver)
    local = command._map(jobs, 1)
    key = lambda r: (r["pose"], r["algorithm"])  # noqa: E731
    assert sorted(remote, key=key) == sorted(local, key=key)
    bad = [r for r in remote if r["status"] == "error"]
    assert [(r["pose"], r["algorithm"]) for r in bad] == [(1, "bad")] and bad[0]["reason"].startswith("crashed")


@pytest.mark.parametrize("command, inputs, extra", [
    ("pca", ["clouds/mug_table.pcd", "clouds/golden_box_table.pcd"], []),
    # TetGen runs in a forked child of the Ray task, as of a local worker
    ("concavity", ["clouds/meshes/golden_box.obj"], ["--sample-points", "5000"]),
    # several clouds per input, and a sidecar that lists them by their paths
    ("segment", ["clouds/mug_table.pcd"], ["--select", "all", "--write-clusters"]),
])
def test_a_batch_command_on_the_cluster_writes_the_local_outputs(cluster, tmp_path, command, inputs, extra):
    paths = [ROOT / p for p in inputs]
    for where, run in (("local", run_grasptool), ("ray", cluster.cli)):
        out = tmp_path / where
        r = run(command, *paths, "-o", f"{out}{os.sep}", "--log", out / "logs", *extra)
        assert r.code in (0, 3), r.stderr
    files = {w: sorted(p.relative_to(tmp_path / w) for p in (tmp_path / w).rglob("*") if p.is_file())
             for w in ("local", "ray")}
    assert files["ray"] == files["local"] and len(files["ray"]) >= 2 * len(paths)  # output and log of each
    for name in files["ray"]:
        local, remote = ((tmp_path / w / name).read_bytes() for w in ("local", "ray"))
        if name.suffix == ".json":  # the same record, naming its own folder
            local = json.loads(local.replace(str(tmp_path / "local").encode(), str(tmp_path / "ray").encode()))
            assert without_timing(json.loads(remote)) == without_timing(local), name
        elif name.suffix == ".pcd":
            assert remote == local, name
        else:  # an MCAP log (its recording times differ)
            assert len(remote) > 0, name


def test_a_lost_worker_node_costs_retries_only(cluster, local_eval, tmp_path):
    """The evaluation runs on both nodes; the worker node's raylet is killed once the first pose
    is in: its tasks run again on the head, and the results are the local run's, each once."""
    out = tmp_path / "ray"
    args = [sys.executable, "-m", "grasptool", *EVAL, "-o", str(out), "--executor", "ray",
            "--ray-address", cluster.address]
    env = dict(os.environ, CI="true", **cluster._cli_env())
    driver = subprocess.Popen(args, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        log = out / "records.jsonl"
        deadline = time.monotonic() + 120
        while not (log.exists() and log.read_text().count("\n") >= 1):
            assert driver.poll() is None, driver.communicate()[1]
            assert time.monotonic() < deadline, "no pose finished in 120 s"
            time.sleep(0.2)
        done_at_kill = log.read_text().count("\n")
        os.kill(cluster.raylet_pid("worker"), signal.SIGKILL)
        _, stderr = driver.communicate(timeout=300)
    finally:
        if driver.poll() is None:
            driver.kill()
            driver.wait()
    assert driver.returncode == 0, stderr
    assert done_at_kill < 4, "the run was over before the node was lost"
    got = json.loads((out / "results.json").read_text())
    keys = [(x["object"], x["pose"], x["algorithm"]) for x in got["records"]]
    assert len(keys) == len(set(keys)) == 4
    assert without_timing(got["records"]) == without_timing(local_eval["records"])
    assert without_timing(got["table"]) == without_timing(local_eval["table"])
    assert cluster.alive_nodes() == 1
