"""Where the work units of a study run: this machine's worker processes (`--executor local`, the
default) or the tasks of a Ray cluster (`--executor ray`).

The work units are the same either way (one pose job of `evaluate`, one planner run of
`benchmark-planners`, one input file of a batch command), pure functions of their inputs and
seed, so a Ray run writes the same records as a local one (timing fields aside). This module
holds what is Ray-specific: connecting, submitting the units as Ray tasks and taking their
results back in the order they finish (`ray.wait`), so that each record reaches the output
as soon as it exists. Ray itself retries a task whose worker process or node died
(`max_retries`); `Crashed` is what is left when the retries are spent.

Ray is an optional dependency (`pip install 'grasptool[ray]'`); it is imported only here and
only when `--executor ray` is asked for.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any, Callable, Iterable

import click

EXECUTORS = ("local", "ray")
# Attempts after the first for a task whose worker or node died: a lost node or an OOM kill is
# over after one retry; a unit that kills its worker every time is not worth more than a few.
DEFAULT_RETRIES = 2


@dataclass(frozen=True)
class ExecutorSpec:
    """The executor options of a command: `kind` local or ray, the Ray cluster's `address`
    (None: RAY_ADDRESS, else a running local cluster, else a one-machine Ray started for the
    run; "auto": a running cluster, else an error) and the bounded `retries` of a lost task."""

    kind: str = "local"
    address: str | None = None
    retries: int = DEFAULT_RETRIES

    @property
    def is_ray(self) -> bool:
        return self.kind == "ray"


LOCAL = ExecutorSpec()


def executor_spec(kind: str | None, address: str | None) -> ExecutorSpec:
    """The checked --executor / --ray-address pair (a usage error for an address without ray)."""
    kind = kind or "local"
    if address is not None and kind != "ray":
        raise click.UsageError("--ray-address needs --executor ray")
    return ExecutorSpec(kind, address)


def executor_options(f):
    """--executor and --ray-address, as every command that runs work units takes them; the
    command gets one `executor` argument (an ExecutorSpec)."""
    import functools

    @functools.wraps(f)
    def wrapper(*args, **kwargs):
        kwargs["executor"] = executor_spec(kwargs.pop("executor_kind"), kwargs.pop("ray_address"))
        return f(*args, **kwargs)

    w = click.option("--ray-address", default=None, metavar="ADDR|auto",
                     help="Ray cluster to run on (host:port of its head, or auto for the running one; "
                          "default: RAY_ADDRESS, else a Ray started on this machine for the run).")(wrapper)
    w = click.option("--executor", "executor_kind", type=click.Choice(EXECUTORS), default="local",
                     show_default=True,
                     help="Where the work runs: local worker processes, or the tasks of a Ray cluster "
                          "(docs/scale-out.md).")(w)
    return w


def connect(spec: ExecutorSpec):
    """The `ray` module, connected to the spec's cluster (once per process)."""
    from grasptool.errors import InputError

    try:
        import ray
    except ImportError:
        raise InputError("--executor ray needs Ray: pip install 'grasptool[ray]'") from None
    if not ray.is_initialized():
        try:
            # log_to_driver off: the workers' output would run through the progress bar; a
            # unit's errors come back in its record
            ray.init(address=spec.address, namespace="grasptool", log_to_driver=False,
                     configure_logging=False)
        except ConnectionError as exc:
            raise InputError(f"--ray-address {spec.address}: {exc}") from None
    return ray


@dataclass(frozen=True)
class Crashed:
    """A unit whose task failed after Ray's retries: `reason` says what was lost and how."""

    reason: str
    worker_died: bool  # its worker process (or the unit's own forked child) died, i.e. a crash
    cause: BaseException | None = None  # the unit's own exception (one of the retry_exceptions)


def _in_driver_cwd(fn: Callable, cwd: str, env: dict[str, str], *args):
    """Run fn(*args) in the driver's working directory (relative paths of the inputs and the
    configs then mean on every node what they mean on the driver's machine)."""
    if os.path.isdir(cwd) and os.getcwd() != cwd:
        os.chdir(cwd)
    os.environ.update(env)
    return fn(*args)


# Environment the units read (named settings of the package), handed on to every task.
FORWARDED_ENV = ("GRASPTOOL_DEBUG",)


def ray_stream(spec: ExecutorSpec, fn: Callable, items: Iterable[tuple], *, names: Iterable[str] | None = None,
               retry_exceptions: list[type] | None = None, max_in_flight: int | None = None,
               cancelled: Callable[[], bool] = lambda: False):
    """Run fn(*args) for every args tuple of `items` as Ray tasks and yield (index, result) in
    the order they finish; a task that failed after `spec.retries` retries yields a Crashed.

    Ray retries a task whose worker process or node died, and one whose fn raised one of the
    `retry_exceptions` (e.g. the unit's own forked child died). At most `max_in_flight` tasks
    are submitted at a time (default: twice the cluster's CPUs), so a study of thousands of
    units does not queue them all in the cluster at once. When `cancelled()` turns true no
    more are submitted and the ones in flight are cancelled."""
    ray = connect(spec)
    from ray import exceptions as rex

    items = list(items)
    names = list(names) if names is not None else [f"{getattr(fn, '__name__', 'unit')}-{i}" for i in range(len(items))]
    remote = ray.remote(_in_driver_cwd)
    task_options = {"num_cpus": 1, "max_retries": spec.retries, "retry_exceptions": list(retry_exceptions or [])}
    if max_in_flight is None:
        max_in_flight = max(2, 2 * int(ray.cluster_resources().get("CPU", 1)))
    cwd = os.getcwd()
    env = {k: os.environ[k] for k in FORWARDED_ENV if k in os.environ}
    fn_ref = ray.put(fn)  # one copy of the function in the object store, not one per task
    pending: dict[Any, int] = {}
    next_i = 0
    try:
        while next_i < len(items) or pending:
            while next_i < len(items) and len(pending) < max_in_flight and not cancelled():
                # the task's name is what the dashboard lists (the unit's id)
                ref = remote.options(name=names[next_i], **task_options).remote(fn_ref, cwd, env, *items[next_i])
                pending[ref] = next_i
                next_i += 1
            if cancelled():
                break
            if not pending:
                continue
            ready, _ = ray.wait(list(pending), num_returns=1, timeout=0.5)
            for ref in ready:
                index = pending.pop(ref)
                try:
                    yield index, ray.get(ref)
                except rex.RayTaskError as exc:  # fn raised: a retry_exceptions type after the retries
                    cause = exc.cause if getattr(exc, "cause", None) is not None else exc
                    retried = isinstance(cause, tuple(retry_exceptions or ()))
                    yield index, Crashed(f"{type(cause).__name__}: {_first_line(cause)}", worker_died=retried,
                                         cause=cause)
                except (rex.WorkerCrashedError, rex.OutOfMemoryError) as exc:
                    yield index, Crashed(f"{type(exc).__name__}: {_first_line(exc)}", worker_died=True)
                except rex.TaskCancelledError:
                    pending[ref] = index  # cancelled by us: reported as not run by the caller
                    raise
                except rex.RayError as exc:  # a lost node, object or raylet
                    yield index, Crashed(f"{type(exc).__name__}: {_first_line(exc)}", worker_died=False)
    finally:
        for ref in pending:
            ray.cancel(ref, force=True)


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return (text.splitlines()[0] if text else type(exc).__name__)[:300]


class RecordLog:
    """A JSON-lines file of finished work units, the resume state of a study: one line per unit
    ({"key", "job", ...}), each written with one write() on an O_APPEND descriptor, so a killed
    driver leaves whole lines (at worst one cut line, dropped when read back).

    `job` is a fingerprint of the unit's inputs: on resume a line counts only for the same
    unit run the same way (the same seed, algorithms, protocol, ...); any other is run again."""

    def __init__(self, path, resume: bool):
        from pathlib import Path

        self.path = Path(path)
        self.done: dict[str, dict] = {}
        if self.path.exists():
            if resume:
                self.done = self.read(self.path)
            else:
                self.path.unlink()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        # rewritten without a cut line or a duplicate before anything is appended to it
        from grasptool.io.atomic import write_text

        write_text(self.path, "".join(self._line(e) for e in self.done.values()))
        self._fd = os.open(self.path, os.O_WRONLY | os.O_APPEND)

    @staticmethod
    def read(path) -> dict[str, dict]:
        import json

        out: dict[str, dict] = {}
        for line in open(path, encoding="utf-8").read().splitlines():
            try:
                entry = json.loads(line)
            except json.JSONDecodeError:
                continue  # cut short by a killed run: that unit runs again
            if isinstance(entry, dict) and "key" in entry:
                out[entry["key"]] = entry
        return out

    @staticmethod
    def _line(entry: dict) -> str:
        import json

        return json.dumps(entry, allow_nan=False, default=str) + "\n"

    def finished(self, key: str, fingerprint: str) -> dict | None:
        """The entry of a unit finished earlier with these inputs, or None."""
        entry = self.done.get(key)
        return entry if entry is not None and entry.get("job") == fingerprint else None

    def append(self, key: str, fingerprint: str, **fields) -> None:
        entry = {"key": key, "job": fingerprint, **fields}
        os.write(self._fd, self._line(entry).encode("utf-8"))
        self.done[key] = entry

    def close(self) -> None:
        os.close(self._fd)


def fingerprint(unit) -> str:
    """A short hash of a work unit's inputs (a dataclass or plain data)."""
    import dataclasses
    import hashlib
    import json

    data = dataclasses.asdict(unit) if dataclasses.is_dataclass(unit) else unit
    return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()[:16]
