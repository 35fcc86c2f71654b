"""`grasptool evaluate`: grasp-success rates of algorithms over a corpus, beside the random baseline."""

from __future__ import annotations

import dataclasses
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

import click
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from grasptool import grasping, sim  # lazy packages: their modules load when first used, not at --help
from grasptool.batch import _die_with_parent
from grasptool.commands.common import grasp_types, top_k_option
from grasptool.errors import InputError
from grasptool.executor import LOCAL, RecordLog, executor_options, fingerprint, ray_stream
from grasptool.io.atomic import write_json, write_text
from grasptool.sim.overrides import parse_sections


def _run(job):  # top level: picklable for the process pool
    return sim.evaluate.run_pose(job)


@click.command("evaluate")
@click.option("--algorithm", "algorithms", required=True,
              help="Algorithm(s), comma-separated: cshape, cshape-best (mode best, rank gravity-sigma), cshape-gravity (mode best, rank gravity), cshape-learned (mode best, rank learned), pca, pca-move (with its camera move), boundary, boundary-top (in the table plane), concavity, auto (the algorithm chosen per object, then fallbacks), random.")
@click.option("--corpus", type=click.Path(file_okay=False), default="clouds", show_default=True,
              help="Folder of clouds with ground-truth sidecars (*.gt.json).")
@click.option("-o", "--output", default="results/eval", show_default=True, type=click.Path(file_okay=False),
              help="Folder for results.json, success.md, success.csv, success.png.")
@click.option("--gripper", default="lacquey_fetch", show_default=True, help="Gripper config name or YAML.")
@click.option("--poses", type=click.IntRange(min=1), default=5, show_default=True,
              help="Random object poses (yaw, shift on the table) per object.")
@click.option("--first-pose", type=click.IntRange(min=0), default=0, show_default=True,
              help="Index of the first pose: poses FIRST .. FIRST+POSES-1 (pose k is the same in every run, so "
                   "--first-pose 5 --poses 5 gives the poses a 10-pose run adds to a 5-pose one).")
@top_k_option("top_k", default=3, help="Grasps executed per algorithm and pose (the best k).")
@click.option("--seed", type=int, default=0, show_default=True)
@click.option("--jobs", "-j", type=click.IntRange(min=1), default=1, show_default=True,
              help="Object poses run in parallel processes.")
@click.option("--hold", "hold_time", type=click.FloatRange(min=0), default=None,
              help="Override the protocol's hold time (simulated seconds).")
@click.option("--objects", "object_names", default=None, metavar="NAME[,NAME]",
              help="Run only these corpus objects (their ground-truth names).")
@click.option("--protocol", "protocol_path", type=click.Path(dir_okay=False), default=None,
              help="Protocol YAML (default configs/sim/protocol.yaml).")
@click.option("--physics", "physics_path", type=click.Path(dir_okay=False), default=None,
              help="Object physics YAML of the trials (default configs/sim/object.yaml).")
@click.option("--set", "set_items", multiple=True, metavar="protocol.KEY=VALUE|physics.KEY=VALUE|ALGORITHM.KEY=VALUE",
              help="Override one protocol, physics or algorithm config key (dotted for nested keys, YAML "
                   "value; repeatable). An algorithm's keys (e.g. cshape.learned_model=FILE) reach its "
                   "variants too (cshape-best, cshape-learned, ...), not auto's members.")
@click.option("--log-failures", "log_failures", type=click.Path(file_okay=False), default=None,
              help="Folder for an MCAP log (as execute --log) of every failed trial: "
                   "<object>_p<pose>_<algorithm>_g<k>.mcap.")
@click.option("--quick", is_flag=True, help="3 objects, 2 poses, top 1, 5 s hold: a fast smoke run.")
@click.option("--no-baseline", is_flag=True, help="Leave out the random antipodal baseline.")
@click.option("--resume", is_flag=True,
              help="Keep the poses the folder's records.jsonl holds for these same settings and run the rest "
                   "(a stopped or killed run goes on where it was).")
@executor_options
def evaluate(algorithms, corpus, output, gripper, poses, first_pose, top_k, seed, jobs, hold_time, object_names, protocol_path,
             physics_path, set_items, log_failures, quick, no_baseline, resume, executor):
    """Scan every corpus object at several seeded poses, plan with each algorithm (and the random
    antipodal baseline) on the same cloud, execute the top grasps in pybullet and write
    success-rate tables per object and algorithm, each rate with its Wilson 95% interval.
    Missing algorithms are "not available" rows. Each pose's records are appended to
    records.jsonl as it finishes (the state --resume goes on from)."""
    names = _algorithm_names(algorithms, no_baseline)
    grasp_types.load_gripper(gripper)  # fail early on a bad gripper
    sidecars, objects = _corpus(Path(corpus), object_names)
    protocol_sets, physics_sets, algorithm_sets = _parse_sets(set_items, names)
    overrides = {}
    if quick:
        if object_names is None:  # objects named on the command line are all run
            sidecars, objects = sidecars[:3], objects[:3]
        poses, top_k = min(poses, 2), 1
        overrides["hold_time"] = 5.0
    overrides.update(protocol_sets)
    if hold_time is not None:
        overrides["hold_time"] = hold_time
    # loaded (and validated) here, once: a bad file or key fails before any trial, and the
    # workers get the effective values
    protocol = sim.protocol.load_protocol(protocol_path, overrides).model_dump(mode="json")
    physics = sim.protocol.load_object_physics(physics_path, physics_sets).model_dump(mode="json")
    if log_failures:
        Path(log_failures).mkdir(parents=True, exist_ok=True)
    job_list = [sim.evaluate.PoseJob(p, name, k, seed, tuple(names), gripper, top_k, protocol=protocol,
                        physics=physics, log_failures=str(log_failures) if log_failures else None,
                        algorithm_sets=algorithm_sets or None)
                for p, name in zip(sidecars, objects) for k in range(first_pose, first_pose + poses)]
    out = Path(output)
    if out.exists() and not out.is_dir():
        raise InputError(f"{out}: exists and is not a directory")
    t0 = time.perf_counter()
    records = _run_resumable(job_list, out, resume, jobs, executor)
    wall = time.perf_counter() - t0
    records.sort(key=lambda r: (objects.index(r["object"]), r["pose"], names.index(r["algorithm"])))
    rows = sim.evaluate.aggregate(records, names, objects, top_k)
    n_trials = sum(len(r.get("trials", [])) for r in records)
    doc = {"schema": "grasptool.evaluation/1", "corpus": str(corpus), "gripper": gripper, "poses": poses,
           "first_pose": first_pose, "top_k": top_k, "seed": seed,
           "protocol_file": str(protocol_path or "configs/sim/protocol.yaml"), "protocol_overrides": overrides,
           "protocol": protocol,
           "physics_file": str(physics_path or "configs/sim/object.yaml"), "physics_overrides": physics_sets,
           "physics": physics,
           **({"algorithm_overrides": algorithm_sets} if algorithm_sets else {}),
           "log_failures": str(log_failures) if log_failures else None,
           "algorithms": names, "objects": objects, "table": rows, "records": records,
           "wall_time_s": round(wall, 3), "trials": n_trials,
           "trials_per_s": round(n_trials / wall, 4) if wall > 0 else None}
    _write_results(out, doc, rows, objects, names, top_k)
    _say_rates(rows)
    if log_failures:
        n_logs = sum(1 for r in records for t in r.get("trials", []) if "log" in t)
        click.echo(f"{n_logs} failed trials logged -> {log_failures}/", err=True)
    click.echo(f"{n_trials} trials in {wall:.1f} s -> {out}/", err=True)
    return 0


def _algorithm_names(algorithms: str, no_baseline: bool) -> list[str]:
    """The --algorithm list checked against the rows evaluate knows, with the baseline added."""
    names = [a.strip() for a in algorithms.split(",") if a.strip()]
    known = sim.evaluate.ALGORITHMS
    unknown = [a for a in names if a not in known]
    if unknown or not names:
        raise InputError(f"unknown algorithm {', '.join(unknown) or '(none)'} (known: {', '.join(known)})")
    if not no_baseline and sim.evaluate.BASELINE not in names:
        names.append(sim.evaluate.BASELINE)
    return names


def _corpus(corpus: Path, object_names: str | None) -> tuple[list, list[str]]:
    """The corpus's sidecars and their objects' names (only the --objects ones when given)."""
    sidecars = sim.evaluate.corpus_sidecars(corpus)
    objects = [json.loads(p.read_text())["objects"][0]["name"] for p in sidecars]
    if object_names is not None:
        sidecars, objects = _only(sidecars, objects, object_names)
    return sidecars, objects


def _parse_sets(items, names) -> tuple[dict, dict, dict]:
    """The --set items as protocol, physics and per-algorithm overrides. Each algorithm's config is
    loaded once with its keys here, so that a bad key or value fails before any trial."""
    algorithms = list(grasping.ALGORITHMS)
    found = parse_sections(items, ("protocol", "physics", *algorithms))
    sets = {a: found[a] for a in algorithms if found[a]}
    for name in names:
        mod = sim.evaluate.algorithm_module(name)
        if mod is not None:
            cfg = sim.evaluate.algorithm_config(name, mod, sets)
            if hasattr(mod, "check_config"):  # files the config names (cshape's learned model)
                mod.check_config(cfg)
    return found["protocol"], found["physics"], sets


def _run_resumable(job_list, out: Path, resume: bool, jobs: int, executor) -> list[dict]:
    """Every pose's records: the ones records.jsonl already holds for these settings (--resume),
    then the rest run, each pose appended to records.jsonl as it finishes."""
    log = RecordLog(out / "records.jsonl", resume)
    records, todo = [], []
    for job in job_list:
        entry = log.finished(_key(job), fingerprint(job))
        if entry is not None:
            records.extend(entry["records"])
        else:
            todo.append(job)
    if resume:
        click.echo(f"resuming: {len(job_list) - len(todo)} of {len(job_list)} poses done, {len(todo)} to run",
                   err=True)
    try:
        records += _map(todo, jobs, executor=executor,
                        on_done=lambda job, recs: log.append(_key(job), fingerprint(job), records=recs))
    finally:
        log.close()
    return records


def _write_results(out: Path, doc: dict, rows, objects, names, top_k: int) -> None:
    write_json(out / "results.json", doc, one_line=("records",))
    # the records are all in results.json now: the resume state of an unfinished run goes
    (out / "records.jsonl").unlink(missing_ok=True)
    write_text(out / "success.md", sim.evaluate.markdown_table(rows, top_k))
    write_text(out / "success.csv", sim.evaluate.csv_table(rows, top_k))
    sim.evaluate.bar_plot(out / "success.png", rows, objects, names)


def _say_rates(rows) -> None:
    """One line per algorithm: its top-1 success over all objects and over the fit ones."""
    for r in rows:
        if r["object"] in ("ALL", sim.evaluate.FITS):
            rate = ("not available" if r.get("status") != "ok"
                    else f"{sim.evaluate.rate_cell(r['top1_success'] or 0.0, r.get('top1_ci'))} top-1")
            where = "" if r["object"] == "ALL" else f" ({r['object']})"
            click.echo(f"{r['algorithm']}: {rate}{where}", err=True)


def _only(sidecars: list, objects: list[str], names: str) -> tuple[list, list[str]]:
    """The corpus entries of the comma-separated object names, in the order given."""
    wanted = [n.strip() for n in names.split(",") if n.strip()]
    unknown = [n for n in wanted if n not in objects]
    if unknown or not wanted:
        raise InputError(f"unknown object {', '.join(unknown) or '(none)'} in the corpus "
                         f"(known: {', '.join(objects)})")
    keep = [objects.index(n) for n in dict.fromkeys(wanted)]
    return [sidecars[i] for i in keep], [objects[i] for i in keep]


def _key(job) -> str:
    return f"{job.object_name}/{job.pose_index}"


def _map(job_list, jobs: int, executor=LOCAL, on_done=None) -> list[dict]:
    """Run the pose jobs in worker processes (or Ray tasks) with a progress bar on a terminal;
    `on_done(job, records)` is called as each pose finishes.

    Always in processes, even with one job: a native library that crashes (a segfault in a
    mesher, say) then takes down one worker, not the run. The poses a dead worker left
    unfinished run again, the suspects alone; an algorithm that kills its worker on its own is
    recorded as an error of that pose and algorithm, and every other result is kept. Under Ray
    the same holds per task: Ray retries a pose whose worker or node died, then each of its
    algorithms runs as a task of its own."""
    show = sys.stderr.isatty() and not os.environ.get("CI")
    records: list[dict] = []
    with Progress(TextColumn("[bold]evaluating"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                  TextColumn("{task.description}"), console=Console(stderr=True), disable=not show) as prog:
        task = prog.add_task("", total=len(job_list))

        def finished(job, recs):
            records.extend(recs)
            if on_done is not None:
                on_done(job, recs)
            prog.update(task, advance=1, description=f"{job.object_name} #{job.pose_index}")

        if executor.is_ray:
            _map_ray(job_list, executor, finished)
            return records
        pending = list(job_list)
        while pending:
            left = _run_pool(pending, jobs, finished)
            # the pool hands out jobs in order: the dead worker's job is among the first
            # unfinished ones (at most one per worker, plus the one queued ahead)
            suspects, pending = left[: jobs + 1], left[jobs + 1:]
            for job in suspects:
                if _run_pool([job], 1, finished):
                    finished(job, _per_algorithm(job))
    return records


def _run_pool(job_list, jobs: int, finished) -> list:
    """Run the jobs in a process pool, calling `finished(job, records)` as each completes.
    Returns the jobs left unfinished because a worker process died (in submission order)."""
    left = []
    with ProcessPoolExecutor(max_workers=max(1, min(jobs, len(job_list))), initializer=_die_with_driver,
                             initargs=(os.getpid(),)) as pool:
        futures = {pool.submit(_run, job): i for i, job in enumerate(job_list)}
        for fut in as_completed(futures):
            try:
                recs = fut.result()
            except BrokenProcessPool:
                left.append(futures[fut])
                continue
            finished(job_list[futures[fut]], recs)
    return [job_list[i] for i in sorted(left)]


CRASHED = "crashed: the worker process died (a native library crashed on this pose)"


def _map_ray(job_list, executor, finished) -> None:
    """The pose jobs as Ray tasks, each finished as it comes back; a pose whose task failed
    after Ray's retries runs again one task per algorithm (as _per_algorithm does locally)."""
    lost = []
    for index, got in ray_stream(executor, _run, [(job,) for job in job_list],
                                 names=[f"evaluate {_key(job)}" for job in job_list]):
        if isinstance(got, list):
            finished(job_list[index], got)
        else:
            lost.append(job_list[index])
    for job in lost:
        singles = [dataclasses.replace(job, algorithms=(name,)) for name in job.algorithms]
        got_by_alg: dict[int, list[dict]] = {}
        for index, got in ray_stream(executor, _run, [(one,) for one in singles],
                                     names=[f"evaluate {_key(job)} {name}" for name in job.algorithms]):
            if isinstance(got, list):
                got_by_alg[index] = got
            else:
                reason = CRASHED if got.worker_died else f"crashed: {got.reason}"
                got_by_alg[index] = [{"object": job.object_name, "pose": job.pose_index,
                                      "algorithm": job.algorithms[index], "status": "error", "reason": reason}]
        finished(job, [r for i in range(len(singles)) for r in got_by_alg[i]])


def _die_with_driver(driver_pid: int) -> None:
    """A pool worker ends with the evaluation: the kernel sends it SIGTERM when the driver dies,
    even by SIGKILL (a pool worker would otherwise wait for work forever, holding its memory)."""
    _die_with_parent()
    if os.getppid() != driver_pid:  # the driver died before the request took effect
        os._exit(143)


def _per_algorithm(job) -> list[dict]:
    """A pose whose worker died even alone: each algorithm in its own process, so only the one
    that crashes is lost (recorded as an error)."""
    records: list[dict] = []
    for name in job.algorithms:
        one = dataclasses.replace(job, algorithms=(name,))
        got: list[dict] = []
        if _run_pool([one], 1, lambda _job, recs: got.extend(recs)):
            got = [{"object": job.object_name, "pose": job.pose_index, "algorithm": name, "status": "error",
                    "reason": CRASHED}]
        records.extend(got)
    return records
