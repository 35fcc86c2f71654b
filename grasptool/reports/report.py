"""One self-contained HTML page for every reproduction: tables, plots, pictures, versions.

Reads what the `make reproduce-*` targets wrote under results/ (Markdown tables in
results/tables/, PNG plots and pictures anywhere under results/) and writes
results/report/index.html: images embedded (base64), no network, no JavaScript, links to the
JSON/MCAP/CSV files behind the numbers (relative, so the folder can be moved as a whole).
"""

from __future__ import annotations

import argparse
import base64
import datetime as dt
import html
import importlib.metadata
import os
import platform
import subprocess
from pathlib import Path

import markdown

from grasptool.io.atomic import write_text

DATA_SUFFIXES = (".json", ".mcap", ".csv", ".log", ".db")
PACKAGES = ("numpy", "scipy", "open3d", "trimesh", "pybullet", "mcap", "shapely", "matplotlib")

CSS = """
body{font-family:system-ui,sans-serif;margin:2em auto;max-width:1200px;color:#222;line-height:1.4}
h1{border-bottom:2px solid #444}h2{margin-top:2em;border-bottom:1px solid #bbb}
table{border-collapse:collapse;margin:1em 0;font-size:.9em}
th,td{border:1px solid #bbb;padding:.25em .6em;text-align:right}th{background:#eee}
td:first-child,th:first-child{text-align:left}
tr:nth-child(even) td{background:#fafafa}
strong{color:#a40000}
figure{display:inline-block;margin:.5em;vertical-align:top;max-width:560px}
figure img{max-width:100%;border:1px solid #ccc}figcaption{font-size:.8em;color:#555}
.meta td{text-align:left}.files{font-size:.85em;columns:3}
"""


def machine_info(root: Path) -> dict:
    info = {
        "date (UTC)": dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%d %H:%M"),
        "machine": f"{platform.machine()}, {os.cpu_count()} cores",
        "system": platform.platform(terse=True),
        "python": platform.python_version(),
    }
    for pkg in PACKAGES:
        try:
            info[pkg] = importlib.metadata.version(pkg)
        except importlib.metadata.PackageNotFoundError:
            info[pkg] = "not installed"
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root, capture_output=True,
                                text=True, timeout=10).stdout.strip()
        info["grasptool commit"] = commit or "unknown"
    except (OSError, subprocess.SubprocessError):
        info["grasptool commit"] = "unknown"
    return info


def _img_tag(path: Path, caption: str) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return (f'<figure><img alt="{html.escape(caption)}" src="data:image/png;base64,{data}">'
            f"<figcaption>{html.escape(caption)}</figcaption></figure>")


def build_report(results: Path, out: Path, repo_root: Path | None = None) -> Path:
    results, out = Path(results), Path(out)
    report_dir = out.parent
    parts = ["<!doctype html><html lang='en'><head><meta charset='utf-8'>",
             "<title>grasptool — reproduction report</title>", f"<style>{CSS}</style></head><body>",
             "<h1>grasptool — reproduction of <em>Feature-based fast grasping for unknown objects</em></h1>",
             "<p>Every table shows our values beside the thesis's; where they differ, the table's notes "
             "say why. Numbers come from the files linked under each section.</p>"]
    tables = sorted((results / "tables").glob("*.md")) if (results / "tables").is_dir() else []
    parts.append("<h2>Tables</h2>" if tables else "<h2>Tables</h2><p>No tables were produced.</p>")
    for t in tables:
        body = markdown.markdown(t.read_text(encoding="utf-8"), extensions=["tables"])
        rel = os.path.relpath(t, report_dir)
        parts.append(f"<section id='{html.escape(t.stem)}'>{body}"
                     f"<p class='src'>source: <a href='{html.escape(rel)}'>{html.escape(t.name)}</a></p></section>")
    pngs = sorted(p for p in results.rglob("*.png") if report_dir not in p.parents)
    by_folder: dict[str, list[Path]] = {}
    for p in pngs:
        by_folder.setdefault(str(p.parent.relative_to(results)), []).append(p)
    parts.append("<h2>Plots and pictures</h2>")
    if not pngs:
        parts.append("<p>No pictures were produced.</p>")
    for folder, files in by_folder.items():
        parts.append(f"<h3>{html.escape(folder)}</h3>")
        parts.extend(_img_tag(p, p.stem.replace("_", " ")) for p in files)
    data = sorted(p for p in results.rglob("*") if p.is_file() and p.suffix in DATA_SUFFIXES
                  and report_dir not in p.parents)
    parts.append("<h2>Data behind the numbers</h2>")
    if data:
        parts.append("<ul class='files'>" + "".join(
            f"<li><a href='{html.escape(os.path.relpath(p, report_dir))}'>{html.escape(str(p.relative_to(results)))}</a></li>"
            for p in data) + "</ul>")
    else:
        parts.append("<p>No data files.</p>")
    parts.append("<h2>Machine and versions</h2><table class='meta'>")
    for k, v in machine_info(repo_root or Path.cwd()).items():
        parts.append(f"<tr><td>{html.escape(k)}</td><td>{html.escape(str(v))}</td></tr>")
    parts.append("</table></body></html>")
    write_text(out, "\n".join(parts))
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--results", default="results")
    ap.add_argument("--out", default="results/report/index.html")
    args = ap.parse_args(argv)
    path = build_report(Path(args.results), Path(args.out), Path.cwd())
    print(f"report: {path}")


if __name__ == "__main__":
    main()
