"""`grasptool show`: a PNG of grasps drawn on their cloud."""

from __future__ import annotations

import json
from pathlib import Path

import click

from grasptool.config import validate
from grasptool.errors import InputError
from grasptool.grasping.types import Grasp, Gripper


def load_grasp_doc(path: Path) -> dict:
    try:
        doc = json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise InputError(f"{path}: file not found") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not a grasp JSON file ({exc})") from None
    if not isinstance(doc, dict) or not str(doc.get("schema", "")).startswith("grasptool.grasps/"):
        raise InputError(f"{path}: not a grasp JSON file (no 'schema': 'grasptool.grasps/...')")
    return doc


@click.command("show")
@click.argument("grasps_json", type=click.Path(dir_okay=False))
@click.option("--cloud", "cloud_path", type=click.Path(), default=None,
              help="Cloud to draw (default: the JSON's input path).")
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False), help="PNG to write.")
@click.option("--top", "top_k", type=click.IntRange(min=1), default=3, show_default=True,
              help="How many of the best grasps to draw.")
@click.option("--view", type=click.Choice(["iso", "top", "front"]), default="iso", show_default=True)
@click.option("--size", "size_px", type=click.IntRange(200, 4000), default=900, show_default=True,
              help="Picture size in pixels.")
def show(grasps_json, cloud_path, output, top_k, view, size_px):
    """Draw the top-K grasps of GRASPS_JSON on their cloud as a PNG, the gripper as its real
    outline (palm + fingers) coloured by score."""
    from grasptool.io.atomic import atomic_path
    from grasptool.io.clouds import read_cloud
    from grasptool.reports.draw import draw_grasps

    doc = load_grasp_doc(Path(grasps_json))
    gripper = validate(Gripper, doc.get("gripper"), f"{grasps_json}: gripper")
    grasps = [Grasp.from_json(g) for g in doc.get("grasps", [])[:top_k]]
    src = cloud_path or (doc.get("input") or {}).get("path")
    cloud = read_cloud(Path(src)) if src else None
    if cloud is None and not grasps:
        raise InputError(f"{grasps_json}: no grasps and no cloud to draw")
    title = f"{doc.get('algorithm', '?')} · {Path(src).name if src else ''} · {doc.get('status')}"
    if not grasps:
        title += f" ({doc.get('reason')})"
    if not str(output).lower().endswith(".png"):
        raise InputError(f"{output}: output must be a .png file")
    with atomic_path(output) as tmp:
        draw_grasps(tmp, grasps, gripper, None if cloud is None else cloud.points,
                    None if cloud is None else cloud.colors,
                    (doc.get("extra") or {}).get("features"), view=view, title=title, size_px=size_px)
    click.echo(f"wrote {output}")
