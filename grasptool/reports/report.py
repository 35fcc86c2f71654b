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
import json
import os
import platform
import re
import subprocess
from pathlib import Path

import markdown

from grasptool.io.atomic import write_text
from grasptool.reports.real_experiments import THESIS_6_6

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
figure.pic{max-width:280px}figure.pic img{width:280px}.fail{color:#a40000}
td.fail{font-weight:bold}
table.summary td,table.summary th{text-align:left}
"""


def machine_info(root: Path) -> dict:
    info = {
        "date (UTC)": dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%d %H:%M"),
        "machine": f"{platform.machine()}, {os.cpu_count()} cores",
        "load average (1, 5, 15 min)": " ".join(f"{v:.2f}" for v in os.getloadavg()),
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


def _runs_section(results: Path) -> list[str]:
    """The `make reproduce` run log (results/reproduce_runs.tsv): time, exit and quick mode per target."""
    tsv = results / "reproduce_runs.tsv"
    if not tsv.is_file():
        return []
    lines = [ln.split("\t") for ln in tsv.read_text(encoding="utf-8").splitlines() if ln.strip()]
    if len(lines) < 2:
        return []
    head, rows = lines[0], lines[1:]
    out = ["<h2>Reproduction runs</h2>", "<table class='runs'><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in head) + "</tr>"]
    total = 0.0
    for r in rows:
        cells = dict(zip(head, r))
        try:
            total += float(cells.get("seconds", 0))
        except ValueError:
            pass
        tds = []
        for h, v in zip(head, r):
            cls = " class='fail'" if h == "exit" and v != "0" else ""
            if h == "quick":
                v = {"yes": "yes", "no": "no quick mode (same commands)"}.get(v, v)
            tds.append(f"<td{cls}>{html.escape(v)}</td>")
        out.append("<tr>" + "".join(tds) + "</tr>")
    out.append("</table>")
    out.append(f"<p>{len(rows)} targets, {total / 60:.1f} min in all; load = 1-minute load average at the end of "
               f"each target, on {os.cpu_count()} cores.</p>")
    return out


def _load(path: Path):
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def _median(values) -> float | None:
    import statistics

    values = [v for v in values if v is not None]
    return statistics.median(values) if values else None


def _ms(v: float | None) -> str:
    return "—" if v is None else f"{1e3 * v:.0f} ms"


def _table_rows(doc) -> list[dict]:
    """A table's JSON rows: a list, or {"rows": [...]}."""
    if isinstance(doc, dict):
        doc = doc.get("rows")
    return doc if isinstance(doc, list) else []


# The headline of each chapter: (chapter, what, table file under the tables folder or results/,
# function of its JSON -> (thesis, ours) as text, or None when the file is absent).
def _h_3_1(doc):
    rows = [r for r in _table_rows(doc) if "thesis_xoy_rad" in r]
    ok = [r for r in rows if r.get("status") == "ok"]
    return (f"median XOY {_median(r['thesis_xoy_rad'] for r in rows):.3g} rad, grasps on {len(rows)} of {len(rows)}",
            f"median XOY {_median(r.get('xoy_rad') for r in ok) or float('nan'):.3g} rad, grasps on {len(ok)} of {len(rows)}")


def _h_3_3(doc):
    rows = [r for r in _table_rows(doc) if not r.get("what_if")]
    ok = [r for r in rows if r.get("status") == "ok"]
    return (f"median XOY {_median(r['thesis_xoy_rad'] for r in rows):.3g} rad, "
            f"ΔZ {_median(r['thesis_xoz'] for r in rows):.3g} (no unit printed), {len(rows)} of {len(rows)} grasped",
            f"median XOY {_median(r.get('xoy_rad') for r in ok) or float('nan'):.3g} rad, "
            f"ΔZ {_median(r.get('xoz_mm') for r in ok) or float('nan'):.2f} mm, {len(ok)} of {len(rows)} grasped")


def _h_3_4(doc):
    rows = [r for r in _table_rows(doc) if "thesis_time_s" in r]
    return (f"median {_median(r['thesis_time_s'] for r in rows):.2f} s per two-camera cloud",
            f"median {_ms(_median(r.get('time_s') for r in rows))} per two-camera cloud")


def _h_ch4(doc):
    rows = [r for r in _table_rows(doc) if str(r.get("figure", "")).startswith("Fig")]  # the thesis's examples
    found = sum(r.get("status") == "ok" for r in rows)
    return ("every example grasped, each within 1 s",
            f"{found} of {len(rows)} example runs grasped (2 grippers), median "
            f"{_ms(_median(r.get('time_s') for r in rows))}")


def _h_6_5(doc):
    rows = _table_rows(doc)
    return (f"median {_median(r['thesis_time_s'] for r in rows):.2f} s per object (9 objects)",
            f"median {_ms(_median(r['first']['median_s'] for r in rows))} (first), "
            f"{_ms(_median(r['best']['median_s'] for r in rows))} (best)")


def _h_real(doc):
    """Real-sensor tables: force balance for the pca one (Table 3.2 has no times), time for cshape."""
    rows = _table_rows(doc)
    found = [r for r in rows if r.get("status") == "ok"]
    if any("xoy_rad" in r or "thesis_xoy_rad" in r for r in rows):
        from grasptool.reports.real_experiments import THESIS_3_2

        return (f"median XOY {_median(v[0] for v in THESIS_3_2.values()):.3g} rad on its {len(THESIS_3_2)} objects",
                f"median XOY {_median(r.get('xoy_rad') for r in found) or float('nan'):.3g} rad, "
                f"grasps on {len(found)} of {len(rows)} real objects")

    return (f"median {_median(v[1] for v in THESIS_6_6.values()):.2f} s on its {len(THESIS_6_6)} objects",
            f"median {_ms(_median(r.get('time_first_s') for r in rows))} (first), "
            f"grasps on {len(found)} of {len(rows)} real objects")


def _planner_rho(md_path: Path):
    """(thesis, ours) for a planner study: Spearman ρ of the planners' mean times against the thesis."""
    if not md_path.is_file():
        return None
    rhos = re.findall(r"Spearman ρ \(mean time\): ([+-][0-9.]+)", md_path.read_text(encoding="utf-8"))
    if not rhos:
        return None
    return ("Tables 6.3-6.4: the planners' mean times", f"Spearman ρ of the ranking {', '.join(rhos)} (B1/B2 × 3 s/10 s)")


def _success_rates(md_path: Path) -> str | None:
    """'alg 92%, ...' from the "ALL that fit the gripper" rows of an evaluation's success.md."""
    if not md_path.is_file():
        return None
    rates = re.findall(r"^\| ([\w-]+) \| ALL that fit the gripper \| \d+ \| (\d+%)", md_path.read_text(encoding="utf-8"), re.M)
    return ", ".join(f"{alg} {rate}" for alg, rate in rates) or None


HEADLINES = [
    ("3", "Table 3.1 — single-view force balance", "table_3_1.json", _h_3_1),
    ("3", "Table 3.2 — real sensor clouds, force balance (pca)", "real_3_2.json", _h_real),
    ("3", "Table 3.3 — two-camera final grasp", "table_3_3.json", _h_3_3),
    ("3", "Table 3.4 — two-camera computing time", "table_3_4.json", _h_3_4),
    ("4", "Figs 4.3-4.20 — boundary grasping examples", "../ch4/ch4_examples.json", _h_ch4),
    ("6", "Table 6.5 — C-shape computing time", "table_6_5.json", _h_6_5),
    ("6", "Table 6.6 — real sensor clouds (cshape)", "real_6_6.json", _h_real),
]


def _summary_section(results: Path, tables: Path) -> list[str]:
    """One screen: the headline figure of each chapter, ours beside the thesis's, linked to its table."""
    out = ["<h2 id='summary'>Summary</h2>",
           "<table class='summary'><tr><th>chapter</th><th>reproduction</th><th>thesis</th><th>ours</th></tr>"]
    for chapter, what, name, headline in HEADLINES:
        path = (tables / name).resolve() if name.startswith("..") else tables / name
        doc = _load(path) if path.is_file() else None
        md = path.with_suffix(".md")
        if name.startswith("../ch4"):
            md = tables / "ch4_examples.md"
        anchor = str(md.relative_to(results).with_suffix("")).replace(os.sep, "-") if md.is_file() else None
        if doc is None:
            out.append(f"<tr><td>{chapter}</td><td>{html.escape(what)}</td><td colspan='2' class='fail'>"
                       f"not produced ({html.escape(str(path.relative_to(results) if path.is_relative_to(results) else path))} "
                       f"missing)</td></tr>")
            continue
        try:
            thesis, ours = headline(doc)
        except (KeyError, TypeError, ValueError) as exc:  # a table of another layout: say so, do not hide it
            thesis, ours = "—", f"unreadable ({exc!r})"
        link = f"<a href='#{html.escape(anchor)}'>{html.escape(what)}</a>" if anchor else html.escape(what)
        out.append(f"<tr><td>{chapter}</td><td>{link}</td><td>{html.escape(thesis)}</td><td>{html.escape(ours)}</td></tr>")
    planners = _planner_rho(results / "thesis-ch6" / "tables.md")
    if planners:
        out.append(f"<tr><td>6</td><td><a href='#thesis-ch6-tables'>{html.escape(planners[0])}</a></td>"
                   f"<td>the ranking of Tables 6.3-6.4</td><td>{html.escape(planners[1])}</td></tr>")
    success = _success_rates(results / "eval" / "success.md")
    if success:
        out.append("<tr><td>—</td><td><a href='#eval-success'>grasp success in simulation (not in the thesis)</a></td>"
                   f"<td>not measured</td><td>top-1 on the poses that fit the gripper: {html.escape(success)}</td></tr>")
    out.append("</table>")
    out.append("<p>Chapter 5 (concavity) has no table in the thesis; its claim (a grasp within 12 s) is checked "
               "by the benchmarks. Each line links to its table below, where the notes say why ours differ.</p>")
    return out


def _pictures_section(results: Path, report_dir: Path) -> list[str]:
    """results/pictures/pictures.json as a grid: one row per object, one column per algorithm."""
    import json

    index = results / "pictures" / "pictures.json"
    if not index.is_file():
        return []
    doc = json.loads(index.read_text(encoding="utf-8"))
    rows = doc.get("pictures", [])
    base = index.parent
    out = ["<h2>Pictures</h2>", "<p>Top 3 grasps (colour = score, red = closing line) with each algorithm's "
           "intermediate features read from its MCAP log" + (" (quick run: a few objects per algorithm)" if doc.get("quick") else "")
           + ".</p>"]

    def figure(r: dict) -> str:
        links = " · ".join(f"<a href='{html.escape(os.path.relpath(base / r[k], report_dir))}'>{k}</a>"
                           for k in ("json", "log") if r.get(k) and (base / r[k]).exists())
        name = html.escape(str(r["object"]))
        if r.get("picture") and (base / r["picture"]).is_file():
            data = base64.b64encode((base / r["picture"]).read_bytes()).decode("ascii")
            return (f"<figure class='pic'><img alt='{html.escape(r['algorithm'])} {name}' "
                    f"src='data:image/png;base64,{data}'><figcaption>{name}: "
                    f"{html.escape(str(r.get('status')))} · {links}</figcaption></figure>")
        return (f"<figure class='pic'><figcaption class='fail'>{name}: not drawn "
                f"({html.escape(str(r.get('error')))})</figcaption></figure>")

    grasp_rows = [r for r in rows if r.get("algorithm") != "planning"]
    for alg in dict.fromkeys(r["algorithm"] for r in grasp_rows):
        mine = [r for r in grasp_rows if r["algorithm"] == alg]
        drawn = sum(1 for r in mine if r.get("picture"))
        out.append(f"<h3 id='pictures-{html.escape(alg)}'>{html.escape(alg)} ({drawn} of {len(mine)} objects)</h3>")
        out.extend(figure(r) for r in mine)
    motion = [r for r in rows if r.get("algorithm") == "planning"]
    if motion:
        out.append("<h3>Planned motions</h3>")
        for r in motion:
            if r.get("picture") and (base / r["picture"]).is_file():
                out.append(_img_tag(base / r["picture"], f"{r['object']}: {r.get('status')}", wide=True))
            else:
                out.append(f"<p class='fail'>{html.escape(r['object'])}: {html.escape(str(r.get('error')))}</p>")
    return out


def _img_tag(path: Path, caption: str, wide: bool = False) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    style = " style='max-width:100%'" if wide else ""
    return (f'<figure{style}><img alt="{html.escape(caption)}" src="data:image/png;base64,{data}">'
            f"<figcaption>{html.escape(caption)}</figcaption></figure>")


def build_report(results: Path, out: Path, repo_root: Path | None = None, quick: bool = False) -> Path:
    """Write the report of `results` to `out`; with `quick`, the summary reads the tables of a
    `make reproduce QUICK=1` run (results/tables-quick) where they exist."""
    results, out = Path(results), Path(out)
    report_dir = out.parent
    tables_dir = results / "tables-quick" if quick and (results / "tables-quick").is_dir() else results / "tables"
    parts = ["<!doctype html><html lang='en'><head><meta charset='utf-8'>",
             "<title>grasptool — reproduction report</title>", f"<style>{CSS}</style></head><body>",
             "<h1>grasptool — reproduction of <em>Feature-based fast grasping for unknown objects</em></h1>",
             "<p>Every table shows our values beside the thesis's; where they differ, the table's notes "
             "say why. Numbers come from the files linked under each section."
             + (" Quick run: the summary reads results/tables-quick." if tables_dir.name == "tables-quick" else "")
             + "</p>"]
    parts.extend(_summary_section(results, tables_dir))
    tables = sorted((results / "tables").glob("*.md")) if (results / "tables").is_dir() else []
    # studies that keep their tables beside their data (e.g. results/<planner study>/tables.md)
    tables += sorted(p for p in results.rglob("*.md") if p.parent != results / "tables"
                     and report_dir not in p.parents and p.parent != results)
    parts.append("<h2>Tables</h2>" if tables else "<h2>Tables</h2><p>No tables were produced.</p>")
    for t in tables:
        body = markdown.markdown(t.read_text(encoding="utf-8"), extensions=["tables"])
        rel = os.path.relpath(t, report_dir)
        sid = str(t.relative_to(results).with_suffix("")).replace(os.sep, "-")
        parts.append(f"<section id='{html.escape(sid)}'>{body}"
                     f"<p class='src'>source: <a href='{html.escape(rel)}'>{html.escape(str(t.relative_to(results)))}</a></p></section>")
    parts.extend(_pictures_section(results, report_dir))
    pictures_dir = results / "pictures"  # drawn in the grid above
    pngs = sorted(p for p in results.rglob("*.png") if report_dir not in p.parents
                  and not ((pictures_dir / "pictures.json").is_file() and pictures_dir in p.parents))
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
    parts.extend(_runs_section(results))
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
    ap.add_argument("--quick", action="store_true", help="summary from the QUICK run's tables (results/tables-quick)")
    args = ap.parse_args(argv)
    path = build_report(Path(args.results), Path(args.out), Path.cwd(), quick=args.quick)
    print(f"report: {path}")


if __name__ == "__main__":
    main()
