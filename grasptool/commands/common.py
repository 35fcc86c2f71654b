"""Options and parsing shared by the subcommands (kept here so every command reads alike)."""

from __future__ import annotations

import click
import numpy as np


def parse_vector(text: str | None, n: int = 3, name: str = "value") -> np.ndarray | None:
    """'x,y,z' -> array of n floats; a clear usage error otherwise."""
    if text is None:
        return None
    try:
        vals = [float(v) for v in str(text).replace(" ", "").split(",") if v != ""]
    except ValueError:
        raise click.BadParameter(f"{name} must be {n} comma-separated numbers, got {text!r}") from None
    if len(vals) != n or not np.all(np.isfinite(vals)):
        raise click.BadParameter(f"{name} must be {n} comma-separated finite numbers, got {text!r}")
    return np.array(vals, float)


def input_options(f):
    """--viewpoint, --topic, --index: how to read an input cloud."""
    f = click.option("--index", type=click.IntRange(min=0), default=None,
                     help="MCAP: message index on the topic (default 0).")(f)
    f = click.option("--topic", default=None, help="MCAP: topic holding the cloud (listed when ambiguous).")(f)
    f = click.option("--viewpoint", default=None, metavar="X,Y,Z",
                     help="Sensor origin in the cloud's frame (overrides the file's).")(f)
    return f


def batch_options(f):
    """-o, --jobs, --log: the batch contract of every INPUT... command."""
    f = click.option("--log", "log", default=None, type=click.Path(dir_okay=True),
                     help="MCAP log (a file for one input, a directory for several).")(f)
    f = click.option("--jobs", "-j", type=click.IntRange(min=1), default=1, show_default=True,
                     help="Inputs processed in parallel processes.")(f)
    f = click.option("-o", "--output", default=None, type=click.Path(),
                     help="Output file for one input, directory for several.")(f)
    return f


def require_json_output(path) -> None:
    from grasptool.errors import InputError

    if str(path).lower().endswith(".json"):
        return
    raise InputError(f"{path}: the grasp output must be a .json file")


def finish_grasp_job(job, cloud, result, gripper, cfg, write_log=None) -> int:
    """The common tail of every grasp command's job: grasp JSON (written even when no grasp was
    found), the MCAP log when asked, and the exit code (0 grasps found, 3 none)."""
    from grasptool.errors import EXIT_NO_RESULT, EXIT_OK
    from grasptool.io.grasps import write_grasps

    write_grasps(job.output, result, input_path=job.input, cloud=cloud, gripper=gripper, config=cfg)
    if job.log is not None and write_log is not None:
        write_log(job.log, cloud, result, gripper)
    return EXIT_OK if result.grasps else EXIT_NO_RESULT
