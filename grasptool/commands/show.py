"""`grasptool show`: a PNG of grasps drawn on their cloud (with the algorithm's intermediate
features from its MCAP log), or a strip of robot poses along a planned motion. The drawing is
grasptool.pictures.files (which `make reproduce-pictures` calls too)."""

from __future__ import annotations

from pathlib import Path

import click
import lazy_loader as lazy

from grasptool.commands.common import top_k_option

# the drawing (matplotlib, the grasp models) loads when a picture is made, not at --help
picture_files = lazy.load("grasptool.pictures.files", suppress_warning=True)


def _split_topics(values: tuple[str, ...]) -> list[str]:
    return [t.strip() for v in values for t in v.split(",") if t.strip()]


@click.command("show")
@click.argument("json_path", metavar="GRASPS_OR_TRAJECTORY_JSON", type=click.Path(dir_okay=False))
@click.option("--cloud", "cloud_path", type=click.Path(), default=None,
              help="Cloud to draw (default: the JSON's input path).")
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False), help="PNG to write.")
@top_k_option("top_k", default=3, help="How many of the best grasps to draw.")
@click.option("--view", type=click.Choice(["iso", "top", "front"]), default="iso", show_default=True)
@click.option("--size", "size_px", type=click.IntRange(200, 4000), default=900, show_default=True,
              help="Picture size in pixels (a trajectory strip: 2x this wide in all).")
@click.option("--log", "log_path", type=click.Path(dir_okay=False), default=None,
              help="The algorithm's MCAP log: draw its intermediate features (hulls, step points, "
                   "concavity, C-shapes, frames).")
@click.option("--feature-topics", multiple=True, metavar="TOPIC[#ENTITY],...",
              help="Log topics to draw (repeatable or comma-separated; default: the algorithm's key "
                   "steps). 'list' prints the log's topics.")
@click.option("--scene", default=None,
              help="Trajectory: scene YAML or bundled name (default: the trajectory's scene).")
@click.option("--poses", "n_poses", type=click.IntRange(1, 12), default=5, show_default=True,
              help="Trajectory: robot poses in the strip.")
def show(json_path, cloud_path, output, top_k, view, size_px, log_path, feature_topics, scene, n_poses):
    """Draw the top-K grasps of a grasp JSON on their cloud as a PNG, the gripper as its real
    outline (palm + fingers) coloured by score, with the algorithm's intermediate features from
    --log; or, for a trajectory JSON of plan-motion, a strip of robot poses among the scene's
    obstacles."""
    topics = _split_topics(feature_topics)
    if topics == ["list"]:
        for line in picture_files.log_topic_lines(picture_files.load_doc(Path(json_path)), log_path):
            click.echo(line)
        return
    picture_files.draw_file(json_path, output, cloud_path=cloud_path, top_k=top_k, view=view, size_px=size_px,
                            log_path=log_path, topics=topics, scene_name=scene, n_poses=n_poses)
    click.echo(f"wrote {output}")
