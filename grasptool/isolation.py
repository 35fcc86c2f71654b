"""Run a function in a forked child process, so a native library that crashes (OMPL 1.5.2's BFMT
segfaults on some problems, TetGen on some surfaces) raises an error in the caller instead of
ending it. The fork copies the inputs for free; the result comes back through a pipe."""

from __future__ import annotations

import signal
import sys


class ChildCrashed(RuntimeError):
    """The child process died without answering."""

    def __init__(self, exitcode: int | None):
        self.exitcode = exitcode
        super().__init__(f"the child process died ({self.how})")

    @property
    def how(self) -> str:
        code = self.exitcode
        if code is not None and code < 0:
            return f"killed by {signal.Signals(-code).name}, exit code {code}"
        return f"exit code {code}"


def run_in_child(fn, *args, **kwargs):
    """fn(*args, **kwargs) in a forked child. Its result is returned and what it raises is raised
    again here; a child that dies raises ChildCrashed."""
    import multiprocessing as mp
    import pickle

    ctx = mp.get_context("fork")
    receive, send = ctx.Pipe(duplex=False)

    def target():
        try:
            out = ("ok", fn(*args, **kwargs))
        except BaseException as exc:  # sent back and raised again in the parent
            out = ("error", exc)
        try:
            send.send(out)
        except (pickle.PicklingError, TypeError, AttributeError) as exc:
            send.send(("error", RuntimeError(f"{type(exc).__name__}: {exc}")))
        send.close()

    sys.stdout.flush()  # or the child would print the parent's buffered output again
    sys.stderr.flush()
    proc = ctx.Process(target=target, daemon=True)
    proc.start()
    send.close()
    try:
        kind, payload = receive.recv()
    except EOFError:
        proc.join()
        raise ChildCrashed(proc.exitcode) from None
    finally:
        receive.close()
    proc.join(timeout=2)
    if proc.is_alive():  # freeing a large result (a roadmap) can take seconds; it is already here
        proc.kill()
        proc.join()
    if kind == "error":
        raise payload
    return payload
