"""Run one job per input file: output naming, checks before work, resume, progress, parallel
worker processes, clean interrupts, error isolation and the end-of-batch summary.

Every command that takes INPUT... uses `run_batch`: `-o` names a file for one input and a
directory for several (one output per input, named after it). One bad input is reported on
stderr and skipped; the rest are still processed; the exit code is the worst one seen.

Before any input is read every output path is checked, so an unwritable `--log` cannot cost
an earlier result. SIGINT (Ctrl-C) and SIGTERM stop the run within about a second: the
workers are terminated (killed if they do not stop in time), the temporary files of the jobs
in flight are removed, the finished outputs stay, a summary says what was done, and the exit
code is 130 (SIGINT) or 143 (SIGTERM). Workers die with their parent even when it is killed.

With `--executor ray` each input is a Ray task (grasptool.executor): the task writes the job's
outputs into temporary folders of its node and hands back every file written there, and the
driver writes them where they belong, one atomic file at a time; only the inputs must be
readable on every node (the same path, e.g. a shared folder). Files an earlier run left beside
the outputs are not removed on the driver's side (a local run removes the object clouds of an
earlier segment run that found more objects).
"""

from __future__ import annotations

import collections
import errno
import json
import os
import signal
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable

import click

from grasptool.errors import EXIT_BAD_INPUT, EXIT_INTERNAL, EXIT_NO_RESULT, EXIT_OK, GraspToolError, InputError, OutputError

CLOUD_SUFFIXES = (".pcd", ".ply", ".npy", ".mcap")
# Files that live beside clouds by design (sidecars, summaries): skipped without a warning.
COMPANION_SUFFIXES = (".json", ".yaml", ".yml", ".md", ".txt", ".png", ".csv")
STATUS = {EXIT_OK: "ok", EXIT_NO_RESULT: "no grasp", EXIT_BAD_INPUT: "bad input", EXIT_INTERNAL: "failed"}
EXIT_SIGNAL = {signal.SIGINT: 130, signal.SIGTERM: 143}
# How long workers get to stop on their own after SIGTERM before they are killed.
STOP_GRACE_S = 0.5


@dataclass(frozen=True)
class Job:
    input: Path
    output: Path
    log: Path | None = None


@dataclass
class BatchSettings:
    """Options every batch command shares that do not reach the command's function (set by
    `batch_options` through click's context): --report, --skip-existing, --verbose."""

    report: Path | None = None
    skip_existing: bool = False
    verbose: bool = False
    executor: str = "local"  # --executor: local worker processes or ray tasks
    ray_address: str | None = None


def settings() -> BatchSettings:
    """The BatchSettings of the running click command (defaults outside one)."""
    ctx = click.get_current_context(silent=True)
    if ctx is None:
        return BatchSettings()
    return ctx.find_root().meta.setdefault("grasptool.batch", BatchSettings())


_ACTIVE: "_Run | None" = None  # the batch running in this process: its lines go above the progress bar


def warn(message: str) -> None:
    """One warning line on stderr (above the progress bar while one is shown)."""
    line = f"grasptool: warning: {message}"
    if _ACTIVE is not None:
        _ACTIVE.echo(line)
    else:
        click.echo(line, err=True)


def link_problem(path: Path) -> str | None:
    """Why a symbolic link cannot be read ('symbolic link loop', 'broken symbolic link'), or None."""
    if not path.is_symlink():
        return None
    try:
        os.stat(path)
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            return "symbolic link loop (the link points back to itself)"
        return f"broken symbolic link (points to {os.readlink(path)}, which does not exist)"
    return None


def expand_inputs(inputs: Iterable[str], suffixes=CLOUD_SUFFIXES) -> list[Path]:
    """Files as given; directories expand to their files with a known suffix (sorted).

    A missing path stays in the list so the job reports it as that input's error; so do broken
    links and link loops inside a directory whose name has a known suffix. Other entries of a
    directory that are not inputs are reported in one warning line per directory (sidecars and
    notes such as .json, .yaml, .md are expected there and not mentioned)."""
    out: list[Path] = []
    for raw in inputs:
        p = Path(raw)
        if p.is_dir():
            found, skipped, bad_links = [], collections.Counter(), []
            for q in sorted(p.iterdir()):
                known = q.suffix.lower() in suffixes
                if q.is_symlink() and link_problem(q):
                    if known:
                        found.append(q)  # its job reports it: a lost input is an error, not a skip
                    else:
                        bad_links.append(q.name)
                elif q.is_file():
                    if known:
                        found.append(q)
                    elif q.suffix.lower() not in COMPANION_SUFFIXES:
                        skipped[q.suffix.lower() or "(no suffix)"] += 1
            if skipped:
                kinds = ", ".join(f"{k} x{n}" for k, n in sorted(skipped.items()))
                warn(f"{p}: skipped {sum(skipped.values())} file(s) that are not inputs ({kinds}); "
                     f"inputs are {', '.join(suffixes)}")
            if bad_links:
                warn(f"{p}: skipped {len(bad_links)} unreadable symbolic link(s): {', '.join(bad_links[:5])}"
                     + (" ..." if len(bad_links) > 5 else ""))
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
    directory and each output is named after its input's stem. Without `-o` the outputs go
    into `default_dir` (./results/)."""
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


# ---- checks before any work -------------------------------------------------------------------

def job_outputs(job: Job, outputs_of: Callable[[Job], list[Path]] | None = None) -> list[Path]:
    """Every file a job writes: its output, its log, and what `outputs_of` adds (e.g. a sidecar)."""
    paths = [job.output] + ([job.log] if job.log is not None else [])
    if outputs_of is not None:
        paths += [Path(p) for p in outputs_of(job)]
    return paths


def check_outputs(jobs: list[Job], outputs_of=None, report: Path | None = None) -> None:
    """OutputError for the first output path that cannot be written (nothing is created)."""
    from grasptool.io.atomic import check_writable

    for job in jobs:
        for path in job_outputs(job, outputs_of):
            check_writable(path)
    if report is not None:
        check_writable(report)


def config_files(label: str) -> list[Path]:
    """The YAML files the running command reads (--config or its default, the --gripper file):
    an output older than one of them is out of date."""
    ctx = click.get_current_context(silent=True)
    params = ctx.params if ctx is not None else {}
    files = []
    cfg = params.get("config_path")
    if cfg:
        files.append(Path(cfg))
    else:
        from grasptool.config import default_config_path

        try:
            files.append(Path(default_config_path("algorithms", label)))
        except Exception:  # noqa: BLE001 - a command without an algorithm config
            pass
    grip = params.get("gripper_ref") or params.get("gripper")
    if isinstance(grip, str):
        from grasptool.config import resolve_named

        try:
            files.append(Path(resolve_named("grippers", grip)))
        except Exception:  # noqa: BLE001 - reported by the command itself
            pass
    return [f for f in files if f.exists()]


def up_to_date(job: Job, depends_on: list[Path], outputs_of=None) -> bool:
    """True when every output of `job` exists, is complete (non-empty; a JSON output parses)
    and is newer than the input and every file in `depends_on`."""
    try:
        newest_dep = max(Path(p).stat().st_mtime for p in [job.input, *depends_on])
    except OSError:
        return False  # a missing input: let its job report it
    for path in job_outputs(job, outputs_of):
        try:
            st = path.stat()
        except OSError:
            return False
        if st.st_size == 0 or st.st_mtime < newest_dep:
            return False
        if path.suffix.lower() == ".json":
            try:
                if not isinstance(json.loads(path.read_text("utf-8")), dict):
                    return False
            except (OSError, ValueError):
                return False
    return True


# What an output's "status" says of the run that wrote it.
RECORDED_STATUS = {"ok": EXIT_OK, "no_grasp": EXIT_NO_RESULT, "no_result": EXIT_NO_RESULT, "no_plan": EXIT_NO_RESULT}


def recorded_code(job: Job) -> int:
    """The exit code of an input that --skip-existing does not run again: the one its JSON output
    records (status no_grasp, no_result or no_plan: 3), so that a skipped input with no grasp
    does not pass for a success; 0 for an output that records no status."""
    if job.output.suffix.lower() != ".json":
        return EXIT_OK
    try:
        doc = json.loads(job.output.read_text("utf-8"))
    except (OSError, ValueError):
        return EXIT_OK
    return RECORDED_STATUS.get(doc.get("status"), EXIT_OK) if isinstance(doc, dict) else EXIT_OK


# ---- one job ----------------------------------------------------------------------------------

class Interrupted(BaseException):
    """SIGINT or SIGTERM arrived: unwinds the job (its atomic writes remove their temp files)."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _raise_interrupted(signum, frame):
    raise Interrupted(signum)


def _run_one(fn: Callable[[Job], int], job: Job) -> tuple[int, str | None]:
    try:
        problem = link_problem(job.input)
        if problem:
            raise InputError(f"{job.input}: {problem}")
        return fn(job), None
    except GraspToolError as exc:
        msg = str(exc)
        # with several inputs the line must say which one it is about
        return exc.exit_code, msg if str(job.input) in msg else f"{job.input}: {msg}"
    except MemoryError:
        return EXIT_BAD_INPUT, f"{job.input}: out of memory while processing"
    except Exception as exc:  # noqa: BLE001 - isolate one bad input from the rest
        qhull = qhull_problem(exc)
        if qhull:  # degenerate geometry the algorithm did not foresee: the input's, not ours
            return EXIT_BAD_INPUT, f"{job.input}: degenerate geometry ({qhull})"
        if os.environ.get("GRASPTOOL_DEBUG"):
            import traceback

            traceback.print_exc()
        return EXIT_INTERNAL, f"{job.input}: internal error: {exc.__class__.__name__}: {exc}"


def qhull_problem(exc: BaseException) -> str | None:
    """'Qhull QH6239: ... precision error ...' for Qhull's errors (scipy's QhullError, or the
    RuntimeError that open3d raises with Qhull's text), else None."""
    text = str(exc)
    if exc.__class__.__name__ != "QhullError" and not text.lstrip().startswith("QH"):
        return None
    first = text.strip().splitlines()[0] if text.strip() else exc.__class__.__name__
    return f"Qhull {first[:160]}"


def remove_partial(job: Job, outputs_of=None) -> None:
    """Delete the temporary files a stopped job may have left beside its outputs."""
    from grasptool.io.atomic import temp_pattern

    for path in job_outputs(job, outputs_of):
        folder = path.parent
        if not folder.is_dir():
            continue
        pattern = temp_pattern(path)
        for pat in (pattern, "." + pattern):  # "." + ...: a writer's own temp file inside a group's
            for tmp in folder.glob(pat):
                try:
                    tmp.unlink()
                except OSError:
                    pass


def _worst(codes: list[int]) -> int:
    # bad input / internal beat "no result", which beats success
    for code in (EXIT_INTERNAL, EXIT_BAD_INPUT, EXIT_NO_RESULT):
        if code in codes:
            return code
    return max(codes, default=EXIT_OK)


# ---- worker processes ---------------------------------------------------------------------------

def _die_with_parent() -> None:
    """Linux: the kernel sends this process SIGTERM when its parent dies (even by SIGKILL)."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        PR_SET_PDEATHSIG = 1
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    except (OSError, AttributeError):
        return


def _worker_main(conn, fn, parent_pid: int) -> None:
    global _ACTIVE
    _ACTIVE = None  # the parent's progress bar is not ours to draw on
    # Ctrl-C reaches the whole process group; the parent decides, and stops us with SIGTERM.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _raise_interrupted)
    _die_with_parent()
    if os.getppid() != parent_pid:  # the parent died before prctl took effect
        os._exit(143)
    try:
        while True:
            try:
                item = conn.recv()
            except (EOFError, OSError):
                return
            if item is None:
                return
            index, job = item
            t0 = time.monotonic()
            code, msg = _run_one(fn, job)
            conn.send((index, code, msg, time.monotonic() - t0))
    except Interrupted as exc:
        os._exit(128 + exc.signum)


@dataclass
class _Worker:
    process: multiprocessing.Process
    conn: object
    index: int | None = None
    started: float = 0.0


def _spawn(ctx, fn) -> _Worker:
    parent, child = ctx.Pipe()
    proc = ctx.Process(target=_worker_main, args=(child, fn, os.getpid()), daemon=True)
    proc.start()
    child.close()
    return _Worker(proc, parent)


def _stop_workers(workers: list[_Worker], grace: float = STOP_GRACE_S) -> None:
    """SIGTERM every live worker, SIGKILL the ones still alive after `grace` seconds, reap all."""
    for w in workers:
        if w.process.is_alive():
            try:
                os.kill(w.process.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
    deadline = time.monotonic() + grace
    for w in workers:
        w.process.join(max(0.0, deadline - time.monotonic()))
    for w in workers:
        if w.process.is_alive():
            w.process.kill()
            w.process.join(1.0)
        w.conn.close()


# ---- the batch ---------------------------------------------------------------------------------

@dataclass
class _Record:
    job: Job
    code: int | None = None  # None: not run (not started, stopped, or skipped)
    message: str | None = None
    time_s: float = 0.0
    skipped: bool = False
    stopped: bool = False


@dataclass
class _Run:
    label: str
    records: list[_Record]
    verbose_lines: bool
    progress: object = None
    task: object = None
    signum: int | None = None
    t0: float = field(default_factory=time.monotonic)

    def echo(self, line: str) -> None:
        # through the progress bar's console while it is live, so no line runs into the bar
        if self.progress is not None:
            self.progress.console.print(line, markup=False, highlight=False, soft_wrap=True)
        else:
            click.echo(line, err=True)

    def done(self, index: int, code: int, msg: str | None, dt: float) -> None:
        rec = self.records[index]
        rec.code, rec.message, rec.time_s = code, msg, dt
        if msg:
            self.echo(f"grasptool: error: {msg}")
        if self.verbose_lines:
            where = f" -> {rec.job.output}" if code in (EXIT_OK, EXIT_NO_RESULT) else ""
            self.echo(f"grasptool: {self.label}: {rec.job.input}{where}: {STATUS.get(code, code)} ({dt:.2f} s)")
        if self.progress is not None:
            self.progress.update(self.task, advance=1, description=rec.job.input.name)

    def counts(self) -> dict:
        c = {"ok": 0, "no_grasp": 0, "bad_input": 0, "failed": 0, "skipped": 0, "stopped": 0, "not_started": 0}
        for r in self.records:
            if r.skipped:
                c["skipped"] += 1
            elif r.stopped:
                c["stopped"] += 1
            elif r.code is None:
                c["not_started"] += 1
            else:
                c[STATUS.get(r.code, "failed").replace(" ", "_")] += 1
        return c

    def summary(self) -> str:
        c = self.counts()
        text = (f"{c['ok']} ok, {c['no_grasp']} no grasp, {c['bad_input']} bad input, {c['failed']} failed"
                + (f", {c['skipped']} skipped (up to date)" if c["skipped"] else ""))
        if self.signum is not None:
            text += (f"; interrupted by {signal.Signals(self.signum).name}: {c['stopped']} stopped (no partial file "
                     f"left), {c['not_started']} not started")
        return f"grasptool: {self.label}: {text} in {time.monotonic() - self.t0:.1f} s"

    def report(self) -> dict:
        return {
            "schema": "grasptool.batch-report/1",
            "command": self.label,
            "counts": self.counts(),
            "interrupted": None if self.signum is None else signal.Signals(self.signum).name,
            "time_s": round(time.monotonic() - self.t0, 3),
            "inputs": [{
                "input": str(r.job.input), "output": str(r.job.output),
                "log": None if r.job.log is None else str(r.job.log),
                "status": ("skipped" if r.skipped else "stopped" if r.stopped else "not_started" if r.code is None
                           else STATUS.get(r.code, "failed").replace(" ", "_")),
                "exit_code": r.code, "message": r.message, "time_s": round(r.time_s, 3),
            } for r in self.records],
        }


def _progress_enabled() -> bool:
    return sys.stderr.isatty() and not os.environ.get("CI")


def _start_progress(run: _Run, total: int, single: Job | None):
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

    if single is not None:  # one (maybe huge) input: a spinner and the elapsed time, gone when done
        progress = Progress(SpinnerColumn(), TextColumn(f"[bold]{run.label}[/] {single.input.name}"),
                            TimeElapsedColumn(), console=Console(stderr=True), transient=True)
        run.task = progress.add_task("", total=None)
    else:
        progress = Progress(TextColumn(f"[bold]{run.label}"), BarColumn(), MofNCompleteColumn(),
                            TimeElapsedColumn(), TextColumn("{task.description}"),
                            console=Console(stderr=True), transient=False)
        run.task = progress.add_task("", total=total)
    progress.start()
    run.progress = progress


def _serial(run: _Run, todo: list[int], fn) -> None:
    old = {s: signal.getsignal(s) for s in EXIT_SIGNAL}
    installed = _install(_raise_interrupted)
    current = None
    try:
        for index in todo:
            current = index
            t0 = time.monotonic()
            code, msg = _run_one(fn, run.records[index].job)
            current = None
            run.done(index, code, msg, time.monotonic() - t0)
    except Interrupted as exc:
        run.signum = exc.signum
    except KeyboardInterrupt:
        run.signum = signal.SIGINT
    finally:
        if installed:
            for s, h in old.items():
                signal.signal(s, h)
    if current is not None and run.signum is not None:
        run.records[current].stopped = True


def _install(handler) -> bool:
    try:
        for s in EXIT_SIGNAL:
            signal.signal(s, handler)
        return True
    except ValueError:  # not the main thread (a library user's thread): no handlers
        return False


def _parallel(run: _Run, todo: list[int], fn, n: int, outputs_of) -> None:
    import multiprocessing  # here: a one-input call does not pay for it at start-up
    import multiprocessing.connection

    ctx = multiprocessing.get_context("fork")
    pending = collections.deque(todo)
    old = {s: signal.getsignal(s) for s in EXIT_SIGNAL}

    def on_signal(signum, frame):
        run.signum = run.signum or signum

    installed = _install(on_signal)
    workers: list[_Worker] = []
    try:
        workers = [_spawn(ctx, fn) for _ in range(min(n, len(pending)))]

        def feed(w: _Worker) -> None:
            if pending and run.signum is None:
                w.index = pending.popleft()
                w.started = time.monotonic()
                w.conn.send((w.index, run.records[w.index].job))
            else:
                w.index = None

        for w in workers:
            feed(w)
        while any(w.index is not None for w in workers) and run.signum is None:
            busy = [w for w in workers if w.index is not None]
            ready = multiprocessing.connection.wait([w.conn for w in busy] + [w.process.sentinel for w in busy],
                                                    timeout=0.1)
            for w in busy:
                if w.conn in ready or w.conn.poll():
                    try:
                        index, code, msg, dt = w.conn.recv()
                    except (EOFError, OSError):
                        pass  # died while answering: the sentinel branch below reports it
                    else:
                        run.done(index, code, msg, dt)
                        feed(w)
                        continue
                if w.process.sentinel in ready or not w.process.is_alive():
                    w.process.join(0.1)
                    rc = w.process.exitcode
                    how = f"killed by {signal.Signals(-rc).name}" if rc is not None and rc < 0 else f"exit {rc}"
                    job = run.records[w.index].job
                    remove_partial(job, outputs_of)
                    run.done(w.index, EXIT_INTERNAL, f"{job.input}: worker process died ({how})",
                             time.monotonic() - w.started)
                    w.conn.close()
                    if run.signum is None and pending:
                        fresh = _spawn(ctx, fn)
                        workers[workers.index(w)] = fresh
                        feed(fresh)
                    else:
                        w.index = None
    finally:
        in_flight = [w.index for w in workers if w.index is not None]
        if run.signum is not None or in_flight:
            _stop_workers(workers)
            for index in in_flight:
                run.records[index].stopped = True
                remove_partial(run.records[index].job, outputs_of)
        else:
            for w in workers:
                try:
                    w.conn.send(None)
                except OSError:
                    pass
            for w in workers:
                w.process.join(2.0)
            _stop_workers(workers, grace=0.0)
        if installed:
            for s, h in old.items():
                signal.signal(s, h)


# ---- Ray tasks ----------------------------------------------------------------------------------

# Outputs whose text may name the output folder (a segment sidecar lists its clouds): written
# back with the driver's folder in place of the task's temporary one.
TEXT_SUFFIXES = (".json", ".yaml", ".yml", ".txt", ".md", ".csv")


def run_remote_job(fn, job: Job, outputs_of=None) -> tuple[int, str | None, float, list[tuple[str, bytes]], str]:
    """One job inside a Ray task: fn runs with its output and log folders replaced by temporary
    folders of this node. Returns (exit code, message, seconds, every file it wrote there as
    (the path it belongs at, its bytes), what the job wrote on stderr: its warnings, shown by the
    driver). Text outputs and messages name the driver's folders, as a local run's do."""
    import contextlib
    import io
    import tempfile

    with tempfile.TemporaryDirectory(prefix="grasptool-job-") as tmp:
        folders = [(Path(tmp, "out"), job.output.parent)]
        if job.log is not None:
            folders.append((Path(tmp, "log"), job.log.parent))
        here = Job(job.input, Path(tmp, "out", job.output.name),
                   None if job.log is None else Path(tmp, "log", job.log.name))
        for mine, _ in folders:
            mine.mkdir()
        for path in job_outputs(here, outputs_of):
            path.parent.mkdir(parents=True, exist_ok=True)
        t0 = time.monotonic()
        with contextlib.redirect_stderr(io.StringIO()) as err:
            code, msg = _run_one(fn, here)
        dt = time.monotonic() - t0

        def theirs(text: str) -> str:
            for mine, real in folders:
                real = str(real)
                text = text.replace(str(mine) + os.sep, "" if real == "." else real + os.sep).replace(str(mine), real)
            return text

        files = []
        for mine, real in folders:
            for path in sorted(mine.rglob("*")):
                if not path.is_file() or path.name.startswith("."):
                    continue  # a writer's temporary file
                data = path.read_bytes()
                if path.suffix.lower() in TEXT_SUFFIXES:
                    try:
                        data = theirs(data.decode("utf-8")).encode("utf-8")
                    except UnicodeDecodeError:
                        pass
                files.append((str(real / path.relative_to(mine)), data))
        # a file outside the two folders (outputs_of) was written where it belongs (a shared folder)
    return code, None if msg is None else theirs(msg), dt, files, theirs(err.getvalue())


def _ray(run: _Run, todo: list[int], fn, outputs_of, executor) -> None:
    from grasptool.executor import ray_stream
    from grasptool.io.atomic import write_bytes

    old = {s: signal.getsignal(s) for s in EXIT_SIGNAL}

    def on_signal(signum, frame):
        run.signum = run.signum or signum

    installed = _install(on_signal)
    left = set(todo)
    try:
        jobs = [run.records[i].job for i in todo]
        for k, got in ray_stream(executor, run_remote_job, [(fn, job, outputs_of) for job in jobs],
                                 names=[f"{run.label} {job.input.name}" for job in jobs],
                                 cancelled=lambda: run.signum is not None):
            index = todo[k]
            left.discard(index)
            job = run.records[index].job
            if not isinstance(got, tuple):  # a Crashed: the retries are spent
                how = "worker process died" if got.worker_died else "task lost"
                run.done(index, EXIT_INTERNAL, f"{job.input}: {how} ({got.reason})", 0.0)
                continue
            code, msg, dt, files, said = got
            for line in said.splitlines():
                run.echo(line)
            for path, data in files:
                write_bytes(path, data)
            run.done(index, code, msg, dt)
            if run.signum is not None:
                break
    finally:
        if run.signum is not None:
            for index in left:
                if run.records[index].code is None:
                    run.records[index].stopped = True
        if installed:
            for s, h in old.items():
                signal.signal(s, h)


def run_batch(jobs: list[Job], fn: Callable[[Job], int], jobs_n: int = 1, label: str = "processing",
              outputs_of: Callable[[Job], list[Path]] | None = None,
              depends_on: list[Path] | None = None) -> int:
    """Run `fn(job)` for every job (in `jobs_n` worker processes when > 1) and return the worst
    exit code (130 / 143 when interrupted by SIGINT / SIGTERM).

    `fn` returns an exit code and must be a top-level function or a partial of one.
    `outputs_of(job)` lists files a job writes besides its output and log (checked before any
    work, required by --skip-existing, cleaned when the job is stopped). `depends_on`: files an
    output must be newer than for --skip-existing (default: the command's config and gripper)."""
    opts = settings()
    check_outputs(jobs, outputs_of, opts.report)
    records = [_Record(j) for j in jobs]
    todo = list(range(len(jobs)))
    if opts.skip_existing:
        deps = config_files(label) if depends_on is None else [Path(p) for p in depends_on]
        for i in list(todo):
            if up_to_date(jobs[i], deps, outputs_of):
                records[i].skipped = True
                records[i].code = recorded_code(jobs[i])  # a resumed batch exits as the full run did
                todo.remove(i)
    from grasptool.executor import executor_spec

    executor = executor_spec(opts.executor, opts.ray_address)
    many = len(jobs) > 1
    run = _Run(label, records, verbose_lines=opts.verbose or sys.stderr.isatty())
    if _progress_enabled() and todo:
        _start_progress(run, len(todo), None if many else jobs[todo[0]])
    global _ACTIVE
    _ACTIVE = run
    try:
        if executor.is_ray and todo:
            _ray(run, todo, fn, outputs_of, executor)
        elif jobs_n > 1 and len(todo) > 1:
            _parallel(run, todo, fn, jobs_n, outputs_of)
        else:
            _serial(run, todo, fn)
    finally:
        _ACTIVE = None
        if run.progress is not None:
            run.progress.stop()
            run.progress = None
    if many or run.signum is not None or opts.skip_existing or opts.report is not None:
        click.echo(run.summary(), err=True)
    if opts.report is not None:
        from grasptool.io.atomic import write_json

        write_json(opts.report, run.report(), one_line=("inputs",))
    if run.signum is not None:
        return EXIT_SIGNAL.get(run.signum, 128 + run.signum)
    return _worst([r.code for r in records if r.code is not None])
