"""`grasptool cache info|clear`: the cache folder (convex decompositions of meshes)."""

from __future__ import annotations

import json

import click

from grasptool import cache as cache_dir


def _size(n: int) -> str:
    for unit in ("B", "kB", "MB", "GB"):
        if n < 1000 or unit == "GB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1000
    return f"{n} B"


@click.group("cache")
def cache():
    """The cache folder: $GRASPTOOL_CACHE_DIR or `grasptool --cache-dir DIR`, else
    $XDG_CACHE_HOME/grasptool, else ~/.cache/grasptool. It holds what can be recomputed (the
    convex decompositions of object meshes), never anything beside the inputs."""


@cache.command("info")
@click.option("--json", "as_json", is_flag=True, help="Print the numbers as JSON.")
def info(as_json):
    """Where the cache is, and how many files and bytes it holds (per kind)."""
    u = cache_dir.usage()
    if as_json:
        click.echo(json.dumps(u, indent=2))
        return 0
    click.echo(f"{u['path']}: {u['files']} files, {_size(u['bytes'])}" + ("" if u["exists"] else " (not created yet)"))
    for kind, k in sorted(u["kinds"].items()):
        click.echo(f"  {kind}: {k['files']} files, {_size(k['bytes'])}")
    return 0


@cache.command("clear")
def clear():
    """Remove everything in the cache folder (it is refilled on demand)."""
    before = cache_dir.clear()
    click.echo(f"{before['path']}: removed {before['files']} files, {_size(before['bytes'])}")
    return 0
