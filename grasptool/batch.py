"""Run one job per input file: output naming, progress bar, parallel processes, error isolation.

Every command that takes INPUT... uses `run_batch`: `-o` names a file for one input and a
directory for several (one output per input, named after it). One bad input is reported on
stderr and skipped; the rest are still processed; the exit code is the worst one seen.
"""

from __future__ import annotations

import os
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable

import click

from grasptool.errors import EXIT_BAD_INPUT, EXIT_INTERNAL, EXIT_NO_RESULT, EXIT_OK, GraspToolError, InputError, OutputError

CLOUD_SUFFIXES = (".pcd", ".ply", ".npy", ".mcap")


@dataclass(frozen=True)
class Job:
    input: Path
    output: Path
    log: Path | None = None


def expand_inputs(inputs: Iterable[str], suffixes=CLOUD_SUFFIXES) -> list[Path]:
    """Files as given; directories expand to their files with a known suffix (sorted).
    A missing path stays in the list so the job reports it as that input's error."""
    out: list[Path] = []
    for raw in inputs:
        p = Path(raw)
        if p.is_dir():
            found = sorted(q for q in p.iterdir() if q.is_file() and q.suffix.lower() in suffixes)
            if not found:
                raise InputError(f"{p}: directory holds no input files ({', '.join(suffixes)})")
            out.extend(found)
        else:
            out.append(p)
    if not out:
        raise InputError("no input given")
    return out


def plan_outputs(inputs: list[Path], output: str | None, suffix: str, log: str | None = None,
                 default_dir: str = "results") -> list[Job]:
    """Pair each input with its output (and MCAP log) path.

    One input: `-o` is the output file (or a directory to put it in). Several: `-o` is a
    directory and each output is named after its input's stem."""
    many = len(inputs) > 1
    out = Path(output) if output else Path(default_dir)
    as_dir = many or output is None or out.is_dir() or str(output).endswith(os.sep) or out.suffix == ""
    if as_dir:
        if out.exists() and not out.is_dir():
            raise OutputError(f"{out}: several inputs need -o to be a directory, but it is a file")
        names = [p.stem for p in inputs]
        dupes = {n for n in names if names.count(n) > 1}
        jobs = []
        for p in inputs:
            stem = p.stem if p.stem not in dupes else f"{p.parent.name}_{p.stem}"
            lg = None
            if log:
                lp = Path(log)
                lg = (lp / f"{stem}.mcap") if (many or lp.suffix == "" or lp.is_dir()) else lp
            jobs.append(Job(p, out / f"{stem}{suffix}", lg))
        return jobs
    return [Job(inputs[0], out, Path(log) if log else None)]


def _progress_enabled() -> bool:
    return sys.stderr.isatty() and not os.environ.get("CI")


def _run_one(fn: Callable[[Job], int], job: Job) -> tuple[int, str | None]:
    try:
        return fn(job), None
    except GraspToolError as exc:
        msg = str(exc)
        # with several inputs the line must say which one it is about
        return exc.exit_code, msg if str(job.input) in msg else f"{job.input}: {msg}"
    except MemoryError:
        return EXIT_BAD_INPUT, f"{job.input}: out of memory while processing"
    except Exception as exc:  # noqa: BLE001 - isolate one bad input from the rest
        if os.environ.get("GRASPTOOL_DEBUG"):
            import traceback

            traceback.print_exc()
        return EXIT_INTERNAL, f"{job.input}: internal error: {exc.__class__.__name__}: {exc}"


def _worst(codes: list[int]) -> int:
    # bad input / internal beat "no result", which beats success
    for code in (EXIT_INTERNAL, EXIT_BAD_INPUT, EXIT_NO_RESULT):
        if code in codes:
            return code
    return max(codes, default=EXIT_OK)


def run_batch(jobs: list[Job], fn: Callable[[Job], int], jobs_n: int = 1, label: str = "processing") -> int:
    """Run `fn(job)` for every job (in `jobs_n` processes when > 1); `fn` returns an exit code
    and must be a picklable top-level function. Returns the worst exit code."""
    codes: list[int] = []
    show = _progress_enabled() and len(jobs) > 1

    def report(job: Job, code: int, msg: str | None):
        codes.append(code)
        if msg:
            click.echo(f"grasptool: error: {msg}", err=True)

    progress = None
    task = None
    if show:
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

        from rich.console import Console

        progress = Progress(TextColumn(f"[bold]{label}"), BarColumn(), MofNCompleteColumn(),
                            TimeElapsedColumn(), TextColumn("{task.description}"),
                            console=Console(stderr=True), transient=False)
        progress.start()
        task = progress.add_task("", total=len(jobs))
    try:
        if jobs_n > 1 and len(jobs) > 1:
            with ProcessPoolExecutor(max_workers=jobs_n) as pool:
                futures = {pool.submit(_run_one, fn, j): j for j in jobs}
                for fut in as_completed(futures):
                    job = futures[fut]
                    try:
                        code, msg = fut.result()
                    except Exception as exc:  # a worker that died (segfault, OOM kill)
                        code, msg = EXIT_INTERNAL, f"{job.input}: worker failed: {exc}"
                    report(job, code, msg)
                    if progress:
                        progress.update(task, advance=1, description=job.input.name)
        else:
            for job in jobs:
                if progress:
                    progress.update(task, description=job.input.name)
                code, msg = _run_one(fn, job)
                report(job, code, msg)
                if progress:
                    progress.update(task, advance=1)
    finally:
        if progress:
            progress.stop()
    return _worst(codes)
