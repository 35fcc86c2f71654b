"""`grasptool benchmark-planners`: run a planner study (configs/benchmarks/*.yaml)."""

from __future__ import annotations

import time
from pathlib import Path

import click

from grasptool import planning  # lazy package: the study modules (and OMPL) load when first used, not at --help
from grasptool.errors import InputError
from grasptool.executor import executor_options


@click.command("benchmark-planners")
@click.argument("study_path")
@click.option("-o", "--output", "out_dir", type=click.Path(), required=True, help="Output folder (results/<study>/).")
@click.option("--jobs", type=click.IntRange(min=1), default=1, show_default=True,
              help="Runs in parallel (each in its own process; timings are fairest with 1). With --executor ray "
                   "the cluster's CPUs decide instead.")
@click.option("--resume", is_flag=True, help="Keep finished runs in the folder's runs.jsonl and do the rest.")
@click.option("--runs", type=click.IntRange(min=1), default=None, help="Runs per planner (default: the study's).")
@click.option("--quick", is_flag=True, help="2 runs per planner and at most 1 s per run: a look at the whole study.")
@click.option("--no-db", is_flag=True, help="Skip the Planner Arena database (ompl_benchmark_statistics).")
@click.option("--tables-only", is_flag=True,
              help="Run nothing: the tables, CSV, logs and plots of the folder's runs.jsonl as it is, over the "
                   "benchmark/limit groups whose runs are all done (a study stopped part-way; --resume goes on).")
@executor_options
def benchmark_planners(study_path, out_dir, jobs, resume, runs, quick, no_db, tables_only, executor):
    """Run every planner of a study on its benchmarks; write runs.jsonl, runs.csv, OMPL .log
    files (+ benchmark.db), tables.md beside the papers' numbers and box plots (PNG)."""
    study = planning.benchmark.load_study(study_path)
    out = planning.benchmark.check_output_dir(Path(out_dir))
    if tables_only:
        return _tables_only(study, out, runs, quick, database=not no_db)
    t0 = time.perf_counter()
    records = planning.benchmark.run_study(study, out, jobs=jobs, resume=resume, runs=runs, quick=quick, executor=executor)
    summary = planning.bench_report.write_outputs(study, records, out, total_time=time.perf_counter() - t0, database=not no_db)
    crashed = sum(bool(r.get("crashed")) for r in records)
    solved = sum(bool(r.get("solved")) for r in records)
    click.echo(f"{study.name}: {len(records)} runs ({solved} solved, {crashed} crashed) -> {out}/tables.md; "
               f"{summary['database']}", err=True)
    return 0


def _tables_only(study, out: Path, runs, quick: bool, database: bool) -> int:
    path = out / "runs.jsonl"
    if not path.is_file():
        raise InputError(f"{path}: no runs to make tables of")
    done = list(planning.benchmark.read_runs(path).values())
    keys = planning.benchmark.run_keys(study, runs, quick)
    records = planning.benchmark.complete_groups(keys, done)
    run_time = sum(r.get("wall_time") or 0.0 for r in done)
    summary = planning.bench_report.write_outputs(study, records, out, total_time=run_time, database=database)
    click.echo(f"{study.name}: {len(done)} of {len(keys)} runs done; tables of the {summary['groups']} complete "
               f"benchmark/limit groups ({len(records)} runs) -> {out}/tables.md", err=True)
    return 0
