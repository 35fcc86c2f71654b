"""Planner studies from YAML (the thesis's 6.3 and the AIM/ICAR 2017 papers): every run in its
own worker process (a crash is recorded, the study goes on), resumable from runs.jsonl, then
OMPL benchmark logs, a CSV of every run, Markdown tables beside the papers' numbers with
Spearman rank correlations, and box plots like thesis Fig. 6.14."""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Literal

import numpy as np
from pydantic import Field

from grasptool.config import CONFIG_ROOT, load_model, read_yaml
from grasptool.errors import ConfigError, InputError
from grasptool.executor import LOCAL, ExecutorSpec, ray_stream
from grasptool.planning.checker import make_checker
from grasptool.planning.planners import PLANNERS, plan_motion, resolve_states
from grasptool.planning.scene import load_scene
from grasptool.robots.robot import load_robot, pose_to_matrix
from grasptool.strict_model import StrictModel

STATUS_ENUM = ["Unknown status", "Invalid start", "Invalid goal", "Unrecognized goal type", "Timeout",
               "Approximate solution", "Exact solution", "Crash", "Abort"]


class BenchmarkSpec(StrictModel):
    name: str                      # e.g. B1
    scene: str                     # scene name or path
    robots: list[str] = ["ur5"]
    time_limits: list[float] | None = None   # overrides the study's
    reference: str | None = None   # key in the reference tables (configs/benchmarks/reference.yaml)


class PlannerSpec(StrictModel):
    params: dict[str, Any] = {}                  # OMPL parameter names -> values
    robots: dict[str, dict[str, Any]] = {}       # per-robot overrides (ICAR Table II)
    skip: bool = False                           # leave the planner out of the study


class Study(StrictModel):
    name: str
    description: str = ""
    source: str = ""
    runs: int = Field(30, ge=1)
    time_limits: list[float] = [10.0]
    seed: int = Field(0, ge=0)                   # run k uses seed + k (IK goals use `seed`)
    longest_valid_segment_fraction: float = Field(0.005, gt=0, le=1)
    simplify: bool = True
    # "path_length": MoveIt's default objective for every planner (PRM and LazyPRM then use the
    # whole limit, as in the thesis's tables); "none": OMPL's planners on their own
    objective: Literal["none", "path_length"] = "none"
    benchmarks: list[BenchmarkSpec]
    planners: dict[str, PlannerSpec]

    def check(self, source: str) -> "Study":
        unknown = sorted(set(self.planners) - set(PLANNERS))
        if unknown:
            raise ConfigError(f"{source}: unknown planner(s) {', '.join(unknown)} (known: {', '.join(PLANNERS)})")
        return self


def load_study(path: str | Path) -> Study:
    p = Path(path)
    if not p.exists() and (CONFIG_ROOT / "benchmarks" / f"{path}.yaml").exists():
        p = CONFIG_ROOT / "benchmarks" / f"{path}.yaml"
    return load_model(Study, p).check(str(p))


def load_reference() -> dict:
    path = CONFIG_ROOT / "benchmarks" / "reference.yaml"
    return read_yaml(path) if path.exists() else {}


@dataclass(frozen=True)
class RunKey:
    benchmark: str
    robot: str
    time_limit: float
    planner: str
    run: int

    @property
    def id(self) -> str:
        return f"{self.benchmark}/{self.robot}/{self.time_limit:g}s/{self.planner}/{self.run}"


def planner_params(study: Study, planner: str, robot: str) -> dict[str, Any]:
    spec = study.planners.get(planner, PlannerSpec())
    return {**spec.params, **spec.robots.get(robot, {})}


def study_keys(study: Study, runs: int | None = None) -> list[RunKey]:
    keys = []
    n = runs or study.runs
    for b in study.benchmarks:
        for robot in b.robots:
            for tl in b.time_limits or study.time_limits:
                for planner in PLANNERS:
                    if planner in study.planners and study.planners[planner].skip:
                        continue
                    for k in range(n):
                        keys.append(RunKey(b.name, robot, float(tl), planner, k))
    return keys


# --- problems: start and goal joints solved once per (benchmark, robot) ---------------------

def resolve_problems(study: Study) -> dict[str, dict]:
    out = {}
    for b in study.benchmarks:
        scene = load_scene(b.scene)
        for robot_name in b.robots:
            robot = load_robot(robot_name)
            pr = scene.problem(robot.name)
            base = pose_to_matrix(pr.base)
            chk = make_checker(robot, scene, base=base, constraint=pr.constraint)
            start = resolve_states(robot, pr.start, chk, base=base, seed=study.seed, max_solutions=1, what="start")
            goals = resolve_states(robot, pr.goal, chk, base=base, seed=study.seed + 1, reference=start[0],
                                   max_solutions=4, what="goal")
            out[f"{b.name}/{robot_name}"] = {"scene": b.scene, "robot": robot_name, "start": start[0].tolist(),
                                             "goals": goals.tolist()}
    return out


# --- one run (in a worker process) ----------------------------------------------------------

def run_one(task: dict) -> dict:
    """Plan once; returns the run's record (planner statistics)."""
    robot = load_robot(task["robot"])
    scene = load_scene(task["scene"])
    t0 = time.perf_counter()
    res = plan_motion(robot, scene, planner=task["planner"], params=task["params"], time_limit=task["time_limit"],
                      seed=task["seed"], start=np.asarray(task["start"], float),
                      goal=np.asarray(task["goals"], float),
                      longest_valid_segment_fraction=task["lvsf"], simplify=task["simplify"],
                      objective=None if task.get("objective", "none") == "none" else task["objective"])
    st = res.stats
    return {
        "status": res.status, "solved": bool(res.solved), "reason": res.reason,
        "time": float(st.get("solve_time", 0.0)) + float(st.get("simplify_time", 0.0) or 0.0),
        "solve_time": st.get("solve_time"), "simplify_time": st.get("simplify_time"),
        "length": st.get("length") if res.solved else None, "raw_length": st.get("raw_length"),
        "simplified": st.get("simplified"), "dense_valid": st.get("dense_valid"),
        "graph_states": st.get("graph_states"), "graph_motions": st.get("graph_motions"),
        "checks": st.get("checks_total", st.get("checks_solve")), "smoothness": st.get("smoothness"),
        "approximate_difference": st.get("approximate_difference"), "params": st.get("params", {}),
        "goal_states": int(len(res.goals)) if res.goals is not None else None,
        "wall_time": time.perf_counter() - t0,
        # the machine's load when the run ended: a time-limited planner gets less done on a busy one
        "load_1min": round(os.getloadavg()[0], 2),
    }


def _worker(conn, fn, task):
    try:
        rec = fn(task)
        conn.send(("ok", rec))
    except BaseException as exc:  # reported to the parent; the study goes on
        conn.send(("error", f"{exc.__class__.__name__}: {exc}"))
    finally:
        conn.close()


class RunCrashed(RuntimeError):
    """A run's forked child died without answering (raised inside a Ray task, so that Ray
    retries the run; the exit code is the argument, which keeps the exception picklable)."""

    def __init__(self, exitcode: int | None):
        super().__init__(exitcode)
        self.exitcode = exitcode

    def __str__(self) -> str:
        return f"worker process died (exit code {self.exitcode})"


def run_keys(study: Study, runs: int | None = None, quick: bool = False) -> list[RunKey]:
    """Every run of the study (`runs` per planner; `quick`: 2 runs of at most 1 s at each
    benchmark's shortest limit, a look at the whole study)."""
    if quick:
        runs = runs or 2
    keys = study_keys(study, runs)
    if quick:
        shortest = {}
        for k in keys:
            shortest[k.benchmark] = min(shortest.get(k.benchmark, k.time_limit), k.time_limit)
        keys = [RunKey(k.benchmark, k.robot, min(k.time_limit, 1.0), k.planner, k.run) for k in keys
                if k.time_limit == shortest[k.benchmark]]
    return keys


def complete_groups(keys: list[RunKey], records: list[dict]) -> list[dict]:
    """The records of the (benchmark, robot, time limit) groups in which every run of `keys` is
    done: the tables of a study stopped part-way hold those groups only, never a planner with
    some of its runs missing."""
    import collections

    ids = {k.id for k in keys}
    need = collections.Counter((k.benchmark, k.robot, k.time_limit) for k in keys)
    mine = [r for r in records if r["id"] in ids]
    have = collections.Counter((r["benchmark"], r["robot"], r["time_limit"]) for r in mine)
    return [r for r in mine if have[(r["benchmark"], r["robot"], r["time_limit"])] == need[(r["benchmark"], r["robot"], r["time_limit"])]]


def run_isolated(worker: Callable[[dict], dict], task: dict, timeout: float) -> dict:
    """One run in a forked child, as the local loop runs it, waiting at most `timeout` seconds:
    its record ("ok"), an Abort record (the run raised) or a Timeout record. A child that dies
    raises RunCrashed (in a Ray task: Ray runs it again, a bounded number of times)."""
    ctx = mp.get_context("fork")
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_worker, args=(child, worker, task), daemon=True)
    proc.start()
    child.close()
    try:
        if not parent.poll(timeout):  # poll is also true when the child died (end of file)
            proc.kill()
            proc.join()
            return _failed(None, "Timeout", f"killed after {timeout:.0f} s")
        try:
            kind, payload = parent.recv()
        except (EOFError, OSError):
            kind, payload = "crash", None
    finally:
        parent.close()
    proc.join(timeout=5)
    if proc.is_alive():  # freeing a big roadmap can take a while; don't wait for it
        proc.kill()
        proc.join()
    if kind == "ok":
        return {**payload, "crashed": False}
    if kind == "error":
        return _failed(None, "Abort", f"worker error: {payload}")
    raise RunCrashed(proc.exitcode)


def run_study(study: Study, out_dir: Path, *, jobs: int = 1, resume: bool = False, runs: int | None = None,
              quick: bool = False, worker: Callable[[dict], dict] = run_one, progress: bool | None = None,
              grace: float = 30.0, executor: ExecutorSpec = LOCAL) -> list[dict]:
    """Run every (benchmark, robot, time limit, planner, run) in a fresh forked process (on this
    machine, or inside a Ray task with `executor`); append each record to runs.jsonl as it
    finishes. Returns all records (old ones included on resume)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    runs_path = out_dir / "runs.jsonl"
    keys = run_keys(study, runs, quick)
    done: dict[str, dict] = {}
    if runs_path.exists():
        if not resume:
            runs_path.unlink()
        else:
            done = read_runs(runs_path)
            # drop any line an interruption cut short before appending to the file
            from grasptool.io.atomic import write_text

            write_text(runs_path, "".join(_line(r) for r in done.values()))
    problems_path = out_dir / "problems.json"
    if resume and problems_path.exists():
        problems = json.loads(problems_path.read_text())
    else:
        problems = resolve_problems(study)
        from grasptool.io.atomic import write_json

        write_json(problems_path, problems)
    todo = [k for k in keys if k.id not in done]
    scenes = {b.name: b.scene for b in study.benchmarks}
    show = progress if progress is not None else (os.isatty(2) and not os.environ.get("CI"))
    records = list(done.values())

    def task_of(key: RunKey) -> dict:
        prob = problems[f"{key.benchmark}/{key.robot}"]
        return {"robot": key.robot, "scene": scenes[key.benchmark], "planner": key.planner,
                "params": planner_params(study, key.planner, key.robot), "time_limit": key.time_limit,
                "seed": study.seed + key.run + 1, "start": prob["start"], "goals": prob["goals"],
                "lvsf": study.longest_valid_segment_fraction, "simplify": study.simplify,
                "objective": study.objective}

    # one write per record on an O_APPEND descriptor: a killed driver leaves whole lines (or, at
    # worst, one cut line that the next --resume drops and runs again), never a mixed one
    fd = os.open(runs_path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        with _progress(show, len(todo)) as bar:
            def emit(key: RunKey, rec: dict) -> None:
                rec.update(id=key.id, benchmark=key.benchmark, robot=key.robot, time_limit=key.time_limit,
                           planner=key.planner, run=key.run, seed=study.seed + key.run + 1)
                os.write(fd, _line(rec).encode("utf-8"))
                records.append(rec)
                bar(key)

            if executor.is_ray:
                _run_ray(todo, task_of, worker, grace, executor, emit)
            else:
                _run_local(todo, task_of, worker, grace, jobs, emit)
    finally:
        os.close(fd)
    return records


def _run_local(todo: list[RunKey], task_of, worker, grace: float, jobs: int, emit) -> None:
    """Up to `jobs` runs at a time, each in a forked process of this machine."""
    ctx = mp.get_context("fork")
    pending = list(todo)
    active: list[tuple[RunKey, Any, Any, float]] = []
    while pending or active:
        while pending and len(active) < max(1, jobs):
            key = pending.pop(0)
            parent, child = ctx.Pipe(duplex=False)
            proc = ctx.Process(target=_worker, args=(child, worker, task_of(key)), daemon=True)
            proc.start()
            child.close()
            active.append((key, proc, parent, time.monotonic()))
        time.sleep(0.005)
        still = []
        for key, proc, conn, t0 in active:
            rec = None
            if conn.poll():
                try:
                    kind, payload = conn.recv()
                except (EOFError, OSError):
                    kind, payload = "crash", None
                proc.join(timeout=5)
                if proc.is_alive():  # freeing a big roadmap can take a while; don't wait for it
                    proc.kill()
                    proc.join()
                if kind == "ok":
                    rec = {**payload, "crashed": False}
                elif kind == "error":
                    rec = _failed(key, "Abort", f"worker error: {payload}")
                else:  # the pipe closed without a result: the process died
                    rec = _crashed(str(RunCrashed(proc.exitcode)))
            elif not proc.is_alive():
                proc.join()
                rec = _crashed(str(RunCrashed(proc.exitcode)))
            elif time.monotonic() - t0 > key.time_limit + grace:
                proc.kill()
                proc.join()
                rec = _failed(key, "Timeout", f"killed after {key.time_limit + grace:.0f} s")
            if rec is None:
                still.append((key, proc, conn, t0))
                continue
            conn.close()
            emit(key, rec)
        active = still


def _run_ray(todo: list[RunKey], task_of, worker, grace: float, executor: ExecutorSpec, emit) -> None:
    """Every run as a Ray task that forks the run's child on its node (run_isolated): a child
    that dies, a worker or a node that is lost cost a bounded number of retries, then the run is
    recorded as crashed with the reason."""
    items = [(worker, task_of(k), k.time_limit + grace) for k in todo]
    for index, got in ray_stream(executor, run_isolated, items, names=[k.id for k in todo],
                                 retry_exceptions=[RunCrashed]):
        if not isinstance(got, dict):  # a Crashed: the retries are spent
            cause = got.cause
            reason = str(cause) if isinstance(cause, RunCrashed) else f"lost after {executor.retries + 1} attempts: {got.reason}"
            got = _crashed(reason)
        emit(todo[index], got)


def _crashed(reason: str) -> dict:
    rec = _failed(None, "Crash", reason)
    rec["crashed"] = True
    return rec


def _line(rec: dict) -> str:
    return json.dumps(rec, allow_nan=False, default=_json_default) + "\n"


def read_runs(path: Path) -> dict[str, dict]:
    """The records of a runs.jsonl by id (a line cut short by a killed run is left out; a run
    recorded twice counts once)."""
    done: dict[str, dict] = {}
    for line in path.read_text().splitlines():
        if line.strip():
            try:
                rec = json.loads(line)
            except json.JSONDecodeError:
                continue  # a line cut short by an interrupted run: run it again
            done[rec["id"]] = rec
    return done


def _json_default(v):
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    return str(v)


def _failed(key: RunKey | None, status: str, reason: str) -> dict:
    return {"status": status, "solved": False, "reason": reason, "time": None, "length": None, "crashed": False}


class _progress:
    def __init__(self, show: bool, total: int):
        self.show, self.total = show, total

    def __enter__(self):
        if not self.show:
            return lambda key: None
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

        self.p = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn())
        self.p.__enter__()
        task = self.p.add_task("runs", total=self.total)
        return lambda key: self.p.update(task, advance=1, description=key.id)

    def __exit__(self, *exc):
        if self.show:
            self.p.__exit__(*exc)
        return False


def records_by_id(path: Path) -> dict[str, dict]:
    out = {}
    for line in path.read_text().splitlines():
        if line.strip():
            rec = json.loads(line)
            out[rec["id"]] = rec
    return out


def check_output_dir(path: Path) -> Path:
    if path.exists() and not path.is_dir():
        raise InputError(f"{path}: exists and is not a directory")
    return path
