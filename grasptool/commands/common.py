"""Options and parsing shared by the subcommands (kept here so every command reads alike)."""

from __future__ import annotations

import functools
from pathlib import Path

import click
import lazy_loader as lazy
import numpy as np

from grasptool import grasping, io  # lazy packages: their modules load when first used, not at --help
from grasptool.batch import settings, warn
from grasptool.errors import EXIT_NO_RESULT, EXIT_OK, InputError
from grasptool.io.atomic import AtomicGroup
from grasptool.io.frames import pose_matrix, read_extrinsics
from grasptool.io.inputs import InputSpec

# read only when --help shows a default that lives in a YAML config (ConfigDefault)
yaml = lazy.load("yaml")
config = lazy.load("grasptool.config", suppress_warning=True)
# the gripper's model (pydantic) loads when a job runs, not at --help; commands take it from here
grasp_types = lazy.load("grasptool.grasp_types", suppress_warning=True)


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


INPUT_KEYS = ("viewpoint", "topic", "index", "target_frame", "camera_pose", "extrinsics", "camera_convention",
              "scale", "scene_path")


def input_options(f):
    """How to read an input cloud and find its scene: the viewpoint, MCAP message and TF frame,
    the camera pose or extrinsics, units, a scene file. The command gets them as one
    `read_opts` argument (a grasptool.io.inputs.InputSpec)."""
    @functools.wraps(f)
    def wrapper(*args, **kwargs):
        opts = {k: kwargs.pop(k) for k in INPUT_KEYS}
        kwargs["read_opts"] = input_spec(**opts)
        return f(*args, **kwargs)

    w = wrapper
    w = click.option("--scene", "scene_path", type=click.Path(dir_okay=False), default=None,
                     help="Scene context JSON (table, up, sensor pose), or a segment sidecar; default: "
                          "<input>.segment.json beside the input, else estimated from the cloud.")(w)
    w = click.option("--scale", type=float, default=None,
                     help="Factor from the file's units to metres (0.001 for millimetres).")(w)
    w = click.option("--camera-convention", type=click.Choice(["optical", "body"]), default="optical",
                     show_default=True,
                     help="Which camera frame --camera-pose/--extrinsics give: optical (z forward, y down, "
                          "as drivers write clouds) or body (x forward, z up, e.g. ROS camera_link).")(w)
    w = click.option("--extrinsics", type=click.Path(dir_okay=False), default=None,
                     help="Camera->world transform: a 4x4 matrix (text or .npy) or YAML "
                          "(matrix, or translation + rotation x,y,z,w).")(w)
    w = click.option("--camera-pose", default=None, metavar="X,Y,Z,QX,QY,QZ,QW",
                     help="Pose of the cloud's camera frame in the world: the cloud is mapped into the "
                          "world (z up) before anything else.")(w)
    w = click.option("--target-frame", default=None,
                     help="MCAP: TF frame to map the cloud into (default: the root of its TF tree).")(w)
    w = click.option("--index", type=click.IntRange(min=0), default=None,
                     help="MCAP: message index on the topic (default 0).")(w)
    w = click.option("--topic", default=None, help="MCAP: topic holding the cloud (listed when ambiguous).")(w)
    w = click.option("--viewpoint", default=None, metavar="X,Y,Z",
                     help="Sensor origin in the cloud's frame (overrides the file's).")(w)
    return w


def input_spec(viewpoint=None, topic=None, index=None, target_frame=None, camera_pose=None, extrinsics=None,
               camera_convention="optical", scale=None, scene_path=None):
    """The input options, checked (usage errors here, before any input is read)."""
    if camera_pose is not None and extrinsics is not None:
        raise click.UsageError("give --camera-pose or --extrinsics, not both")
    pose = None
    if camera_pose is not None:
        try:
            pose = pose_matrix(parse_vector(camera_pose, 7, "--camera-pose"))
        except Exception as exc:  # InputError from the quaternion check: a usage error here
            raise click.BadParameter(str(exc), param_hint="--camera-pose") from None
    elif extrinsics is not None:
        pose = read_extrinsics(extrinsics)
    if scale is not None and not (np.isfinite(scale) and scale > 0):
        raise click.BadParameter(f"must be a positive number, got {scale}", param_hint="--scale")
    vp = parse_vector(viewpoint, 3, "--viewpoint")
    spec = InputSpec(topic=topic, index=index, viewpoint=None if vp is None else tuple(vp.tolist()),
                     target_frame=target_frame, camera_pose=None if pose is None else tuple(pose.reshape(-1).tolist()),
                     convention=camera_convention, scale=scale, scene_path=scene_path)
    if scene_path is not None:
        spec.given_scene()  # a bad scene file: one error before any input is read
    return spec


def _batch_setting(name: str):
    """Store an option in the batch settings (grasptool.batch.settings) instead of passing it
    to the command's function: every INPUT... command gets it without a new parameter."""
    def store(ctx, param, value):
        if value is not None:
            setattr(settings(), name, value)
        return value
    return store


def batch_options(f):
    """-o, --jobs, --log, --report, --skip-existing, -v, --executor, --ray-address: the batch
    contract of every INPUT... command."""
    from grasptool.executor import EXECUTORS

    f = click.option("--ray-address", default=None, metavar="ADDR|auto", expose_value=False,
                     callback=_batch_setting("ray_address"),
                     help="Ray cluster to run on (host:port of its head, or auto; default: RAY_ADDRESS, else a "
                          "Ray started on this machine for the run).")(f)
    f = click.option("--executor", type=click.Choice(EXECUTORS), default="local", show_default=True,
                     expose_value=False, callback=_batch_setting("executor"),
                     help="Where the inputs are processed: local worker processes, or the tasks of a Ray "
                          "cluster (docs/scale-out.md).")(f)
    f = click.option("--verbose", "-v", is_flag=True, default=False, expose_value=False,
                     callback=_batch_setting("verbose"),
                     help="One line per input (where its output went, its status) even when stderr "
                          "is not a terminal.")(f)
    f = click.option("--skip-existing", "--resume", is_flag=True, default=False, expose_value=False,
                     callback=_batch_setting("skip_existing"),
                     help="Skip inputs whose outputs exist, are complete and are newer than the input "
                          "and the config (resume a stopped batch).")(f)
    f = click.option("--report", type=click.Path(dir_okay=False, path_type=Path), default=None,
                     expose_value=False, callback=_batch_setting("report"),
                     help="Also write the end-of-batch summary, with every input's status, to this JSON file.")(f)
    f = click.option("--log", "log", default=None, type=click.Path(dir_okay=True),
                     help="MCAP log (a file for one input, a directory for several).")(f)
    f = click.option("--jobs", "-j", type=click.IntRange(min=1), default=1, show_default=True,
                     help="Inputs processed in parallel processes.")(f)
    f = click.option("-o", "--output", default=None, type=click.Path(),
                     help="Output file for one input, directory for several (default: the folder "
                          "./results/, one file per input named after it).")(f)
    return f


def top_k_option(dest: str = "top_k", default=None, help: str = "Grasps written (best first).",
                 config: tuple[str, str] | None = None, key: str | None = None):
    """`--top-k K`: the number of grasps, under one name in every command. The names it had
    before (--max-grasps, --top) still work but are not listed in --help."""
    def take_alias(ctx, param, value):
        if value is not None:
            given = ctx.params.get(dest)
            if given is not None and given != value:
                raise click.BadParameter(f"{value} disagrees with --top-k {given}", param=param)
            ctx.params[dest] = value
        return value

    def take_main(ctx, param, value):
        alias = ctx.params.get(dest)  # set when an old name came first on the command line
        if alias is None:
            return value
        if ctx.get_parameter_source(param.name) == click.core.ParameterSource.COMMANDLINE and value != alias:
            raise click.BadParameter(f"{value} disagrees with --max-grasps/--top {alias}", param=param)
        return alias

    def decorate(f):
        f = click.option("--max-grasps", "--top", f"_{dest}_alias", type=click.IntRange(min=1), default=None,
                         hidden=True, expose_value=False, callback=take_alias)(f)
        extra = {"cls": ConfigDefault, "config": config, "key": key} if config else {}
        f = click.option("--top-k", dest, type=click.IntRange(min=1), default=default, callback=take_main,
                         show_default=default is not None, help=help, **extra)(f)
        return f
    return decorate


ALL_CANDIDATES_HELP = ("Write every candidate that passed all of the algorithm's tests in `grasps`, ranked best "
                       "first, with no --top-k cap and no de-duplication.")


def all_candidates_option(implies: str | None = None):
    """`--all-candidates`, with one meaning in every grasp command: `grasps` holds every
    candidate that passed, ranked, not only the best --top-k. (The ones that failed are listed
    by --include-rejected where an algorithm keeps them.)"""
    text = ALL_CANDIDATES_HELP + (f" Implies {implies}." if implies else "")
    return click.option("--all-candidates", is_flag=True, default=False, help=text)


class ConfigDefault(click.Option):
    """An option whose default lives in a YAML config: --help shows the value the default
    config file gives (read only when help is shown), while the option itself stays None so
    that a --config file's value is not overridden."""

    def __init__(self, *args, config: tuple[str, str], key: str, **kwargs):
        super().__init__(*args, **kwargs)
        self.config, self.key = config, key

    def get_help_record(self, ctx):
        record = super().get_help_record(ctx)
        if record is None:
            return None
        value = self.config_value()
        if value is _MISSING:
            return record
        shown = "off" if value is False else "on" if value is True else "none" if value is None else value
        if isinstance(shown, (list, tuple)):
            shown = ",".join(f"{v:g}" if isinstance(v, float) else str(v) for v in shown)
        elif isinstance(shown, float):
            shown = f"{shown:g}"
        return record[0], f"{record[1]}  [default: {shown}, from configs/{self.config[0]}/{self.config[1]}.yaml]"

    def config_value(self):
        try:
            data = yaml.safe_load(config.default_config_path(*self.config).read_text("utf-8")) or {}
            for part in self.key.split("."):
                data = data[part]
        except (OSError, KeyError, TypeError, yaml.YAMLError):
            return _MISSING
        return data


_MISSING = object()


def require_json_output(path) -> None:
    if str(path).lower().endswith(".json"):
        return
    raise InputError(f"{path}: the grasp output must be a .json file")


def warn_if_whole_scene(path, cloud, scene) -> None:
    """One line when a grasp command is given a whole scene (its table found in the cloud
    itself) rather than a segmented object: the algorithms plan one object."""
    if scene is None or scene.sources.get("table") != "estimated":
        return
    extent = float(np.linalg.norm(cloud.points.max(axis=0) - cloud.points.min(axis=0)))
    warn(f"{path}: looks like a whole scene (a table under {len(cloud)} points over {extent:.2f} m), not one "
         f"object: `grasptool grasp` segments it and grasps every object (or run `grasptool segment` first)")


def finish_grasp_job(job, cloud, result, gripper, cfg, write_log=None, scene=None) -> int:
    """The common tail of every grasp command's job: grasp JSON (written even when no grasp was
    found), the MCAP log when asked, and the exit code (0 grasps found, 3 none).

    `result` is a GraspResult, or a grasptool.grasping.Planned: then the JSON holds the grasps
    in the input's frame and the log shows what the algorithm saw, in its working frame, placed
    in the input's frame by a static transform."""
    planned = result if isinstance(result, grasping.Planned) else None
    final = planned.result if planned else result
    frames = []
    log_cloud, log_result = cloud, final
    if planned is not None and planned.pose is not None:
        frames = [(cloud.frame, planned.working_cloud.frame, planned.pose)]
        log_cloud, log_result = planned.working_cloud, planned.working
    with AtomicGroup() as group:  # the JSON and its log replace earlier ones together, or neither does
        io.grasps.write_grasps(group.path(job.output), final, input_path=job.input, cloud=cloud, gripper=gripper,
                               config=cfg, scene=scene)
        if job.log is not None and write_log is not None:
            with io.mcaplog.declared_frames(frames):  # protobuf schemas: loaded only when a log is asked
                write_log(group.path(job.log), log_cloud, log_result, gripper)
    return EXIT_OK if final.grasps else EXIT_NO_RESULT


def gripper_config_options(algorithm: str):
    """--gripper and --config of a grasp command (config default: configs/algorithms/<algorithm>.yaml)."""
    def decorate(f):
        f = click.option("--config", "config_path", type=click.Path(), default=None,
                         help=f"YAML config (default configs/algorithms/{algorithm}.yaml).")(f)
        f = click.option("--gripper", "gripper_ref", default="lacquey_fetch", show_default=True,
                         help="Gripper config: a bundled name (lacquey_fetch, pr2, ...) or a YAML path.")(f)
        return f
    return decorate


def log_grasps(log, prefix: str, result, gripper, frame: str, max_grippers: int = 5, note: str = "") -> None:
    """The best grasps as grippers (the best in red) and a one-line summary, at t = 1 s."""
    ml = io.mcaplog
    for k, g in enumerate(result.grasps[:max_grippers]):
        log.gripper(f"{prefix}/grasps/{k}", g, gripper, color=ml.BLUE if k else ml.RED, frame=frame, t=1.0,
                    id=f"grasp{k}")
    log.log("info" if result.grasps else "warning",
            f"{result.algorithm}: {len(result.grasps)} grasps" + (f" ({result.reason})" if result.reason else "")
            + note, t=1.0)
