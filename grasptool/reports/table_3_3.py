"""Thesis Table 3.3 reproduced: the final two-camera grasp and its force balance.

Section 3.5 fuses a head and a hand camera's views into one "big" cloud, puts virtual
viewpoints between the two cameras around the principal axis, keeps the best XOY grasp of each
viewpoint (the grasp vector G) and chooses among them the one with the smallest XOZ height
difference ΔZ (Eq 3.10, Figure 3.27). Table 3.3 gives, for five objects, the XOY angle and the
ΔZ of that final grasp. Here the same search (`grasptool.grasping.pca.plan` with the two camera
positions) runs on the corpus's merged head + hand clouds (`clouds/<object>_twocam.pcd`), the
object's points taken from the sidecar's labels and the table plane from the sidecar. Every
final grasp is also checked against the object's true mesh (collision-free, antipodal), which
the thesis could only do by executing it. Writes results/tables/table_3_3.md (+ .json) and one
picture of the final grasp per object.

    python -m grasptool.reports.table_3_3 [--corpus clouds] [--out results/tables] [--no-pictures]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from grasptool.grasp_types import load_gripper
from grasptool.grasping.pca import drawable_features, load_config, plan
from grasptool.grasping.quality import MeshChecker, check_grasps
from grasptool.io.atomic import write_json, write_text
from grasptool.io.clouds import read_cloud
from grasptool.io.meshes import load_sidecar
from grasptool.perception.sidecar import sidecar_viewpoints
from grasptool.pictures.draw import draw_grasps
from grasptool.reports.table_3_1 import THESIS_FILE, fmt

# Thesis Table 3.3 (thesis text lines 813-817). Its columns are "Force balance 1..5" without
# object names; Figure 3.28, which they belong to, shows the five objects of Table 3.4, so they
# are read in Table 3.4's order. Neither unit is printed: XOY is read as radians (Eq 3.5),
# XOZ is given as printed (see the notes of the table).
THESIS = {
    "spray_bottle": ("Spray bottle", 1, 0.3576, 0.0002),
    "table_tennis_racket": ("Table tennis racket", 2, 0.0618, 0.0021),
    "vase": ("Vase", 3, 0.0034, 0.0005),
    "shampoo_bottle": ("Shampoo bottle", 4, 0.0003, 0.0054),
    "oatmeal_box": ("Oatmeal box", 5, 8.5e-6, 0.0021),
}
THESIS_LINES = "813-817"
# The opening of the what-if gripper for objects wider than the gripper's range (the corpus
# oatmeal box is 132 mm across): a Lacquey Fetch opened this far, nothing else changed.
WIDE_OPENING = 0.150


def plan_object(path: Path, gripper, cfg):
    """(object cloud, two-camera GraspResult, sidecar) of one corpus `_twocam` cloud."""
    gt = load_sidecar(path)
    cloud = read_cloud(path).select(gt.labels > 0)
    res = plan(cloud, gripper, cfg, viewpoints=sidecar_viewpoints(path), table_plane=gt.table_plane)
    return cloud, res, gt


def result_row(res, gt, gripper, cfg) -> dict:
    """The final grasp's numbers, the per-viewpoint vectors (G's XOY angles and ΔZ) and the
    mesh checks of one two-camera result."""
    n = int(res.extra["n_viewpoints"])
    row = {"status": res.status, "reason": res.reason, "n_viewpoints": n,
           "span_deg": abs(float(np.degrees(res.extra["span_rad"]))),  # its sign is the turning sense
           "best_xoy_per_viewpoint": res.extra["best_xoy_per_viewpoint"],
           "dz_mm_per_viewpoint": [None if d is None else 1e3 * d for d in res.extra["dz_per_viewpoint"]],
           "viewpoints_with_grasp": sum(v is not None for v in res.extra["best_xoy_per_viewpoint"]),
           "grasp_range_mm": 1e3 * (gripper.max_opening - 2 * cfg.clearance),
           "extent_mm": sorted((1e3 * gt.mesh(frame="mesh").extents).round(1).tolist(), reverse=True)}
    if res.grasps:
        g = res.grasps[0]
        check = check_grasps([g], MeshChecker(gt.mesh(), gt.table_plane), gripper)[0]
        # the chosen virtual viewpoint's angle from the hand camera (q_θ0) about the principal axis
        step = row["span_deg"] / max(n - 1, 1)
        row |= {"xoy_rad": g.metrics["xoy_angle"], "xoz_mm": 1e3 * g.metrics["xoz_dz"],
                "viewpoint": int(g.metrics["viewpoint"]), "viewpoint_deg": step * int(g.metrics["viewpoint"]),
                "width_mm": 1e3 * g.width, "object_width_mm": 1e3 * g.metrics["object_width"],
                "position": g.position.tolist(), "closing": g.closing.tolist(), "approach": g.approach.tolist(),
                "collision_free": check["collision_free"], "antipodal": check["antipodal"]}
    return row


def picture(path: Path, cloud, res, gripper, title: str) -> None:
    """The final grasp on the big cloud with the chosen viewpoint's features (Figure 3.28's
    fourth column)."""
    features = drawable_features(res)
    features.pop("virtual_viewpoints", None)  # half a metre away: the object would be a speck
    path.parent.mkdir(parents=True, exist_ok=True)
    draw_grasps(path, res.grasps[:1], gripper, cloud_points=cloud.points, features=features,
                title=title, size_px=560)


def run(corpus: Path, gripper_name: str, pictures: Path | None = None) -> list[dict]:
    """One row per Table 3.3 object; objects with no grasp get a second row with the wide
    what-if gripper (`WIDE_OPENING`) that shows whether the gripper's range is the cause."""
    cfg = load_config()
    gripper = load_gripper(gripper_name)
    wide = gripper.model_copy(update={"name": f"{gripper.name} opened to {1e3 * WIDE_OPENING:.0f} mm",
                                      "max_opening": WIDE_OPENING})
    rows = []
    for name, (label, column, t_xoy, t_xoz) in THESIS.items():
        path = corpus / f"{name}_twocam.pcd"
        base = {"object": label, "corpus": name, "cloud": str(path), "thesis_column": column,
                "thesis_xoy_rad": t_xoy, "thesis_xoz": t_xoz}
        if not path.exists():
            rows.append(base | {"gripper": gripper.name, "status": "missing",
                                "reason": f"{path} not found (run `make clouds`)"})
            continue
        for grip in (gripper, wide):
            cloud, res, gt = plan_object(path, grip, cfg)
            row = base | {"gripper": grip.name, "what_if": grip is wide, "points": len(cloud)}
            row |= result_row(res, gt, grip, cfg)
            if pictures is not None and res.grasps:
                pic = pictures / f"{name}{'_wide' if grip is wide else ''}.png"
                picture(pic, cloud, res, grip, f"Table 3.3 {label}: final two-camera grasp ({grip.name}), "
                        f"XOY {row['xoy_rad']:.4f} rad, ΔZ {row['xoz_mm']:.2f} mm")
                row["picture"] = str(pic)
            rows.append(row)
            if res.grasps:  # the what-if only where the gripper found nothing
                break
    return rows


def _vector(values, chosen: int | None, spec: str) -> str:
    """A per-viewpoint vector as text, the chosen viewpoint in bold, '·' where no grasp."""
    out = []
    for i, v in enumerate(values):
        s = "·" if v is None else format(v, spec)
        out.append(f"**{s}**" if i == chosen else s)
    return " ".join(out)


def markdown(rows: list[dict], gripper: str, cfg) -> str:
    lines = [
        "## Table 3.3 — final two-camera grasp and its force balance",
        "",
        f"Ours: `grasptool.grasping.pca` two-camera mode (virtual viewpoints every {cfg.two_camera.step_deg:g}° "
        f"between the hand and head cameras, best XOY grasp per viewpoint, then the smallest ΔZ), gripper "
        f"`{gripper}`, corpus head + hand clouds (`*_twocam.pcd`), object points from the ground-truth labels, "
        f"table plane from the sidecar. Thesis: Table 3.3 ({THESIS_FILE}, lines {THESIS_LINES}); its unnamed "
        "columns \"Force balance 1-5\" are read as the objects of Figure 3.28 / Table 3.4, in that order.",
        "",
        "| object | thesis column | points | ours XOY (rad) | thesis XOY (rad) | ours XOZ ΔZ (mm) | thesis XOZ "
        "(as printed) | chosen viewpoint (θ from hand camera) | width (mm) | mesh: collision-free | "
        "antipodal μ=0.4 | status |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | --- | ---: | --- | --- | --- |",
    ]
    for r in rows:
        status = r["status"] if r["status"] == "ok" else f"{r['status']}: {r.get('reason') or ''}"
        label = f"{r['object']} ({r['corpus']})" + (f", what-if: {r['gripper']}" if r.get("what_if") else "")
        vp = (f"{r['viewpoint']} of {r['n_viewpoints']} ({r['viewpoint_deg']:.0f}°)" if "viewpoint" in r
              else f"none of {r.get('n_viewpoints', '—')}")
        lines.append(
            f"| {label} | {r['thesis_column']} | {r.get('points', '—')} | {fmt(r.get('xoy_rad'))} | "
            f"{fmt(r['thesis_xoy_rad'], 'g')} | {fmt(r.get('xoz_mm'), '.3f')} | {fmt(r['thesis_xoz'], 'g')} | {vp} | "
            f"{fmt(r.get('width_mm'), '.1f')} | {_yes(r.get('collision_free'))} | "
            f"{_yes((r.get('antipodal') or {}).get('0.4'))} | {status} |")
    lines += [
        "",
        "The grasp vector G and the ΔZ vector (Figure 3.27) per object: the best XOY angle (rad) and its ΔZ (mm) "
        "at each virtual viewpoint from the hand camera (left) to the head camera (right); bold = the final "
        "grasp, · = no grasp passed the checks at that viewpoint.",
        "",
        "| object | viewpoints with a grasp | span (°) | best XOY per viewpoint (rad) | ΔZ per viewpoint (mm) |",
        "| --- | ---: | ---: | --- | --- |",
    ]
    for r in rows:
        if "n_viewpoints" not in r:
            continue
        label = r["object"] + (f" ({r['gripper']})" if r.get("what_if") else "")
        lines.append(f"| {label} | {r['viewpoints_with_grasp']} of {r['n_viewpoints']} | {r['span_deg']:.0f} | "
                     f"{_vector(r['best_xoy_per_viewpoint'], r.get('viewpoint'), '.3f')} | "
                     f"{_vector(r['dz_mm_per_viewpoint'], r.get('viewpoint'), '.2f')} |")
    lines += ["", *notes(rows, cfg), ""]
    return "\n".join(lines)


def _yes(v) -> str:
    return "—" if v is None else ("yes" if v else "no")


def notes(rows: list[dict], cfg) -> list[str]:
    """Where ours and the thesis's differ, and why."""
    out = [
        "Where the objects and numbers differ:",
        "",
        "- The thesis's meshes, camera poses and gripper size are not published. The corpus objects are the "
        "project's own meshes of the same kinds, so the values compare in kind (both small: parallel sides, "
        "level contacts), not digit by digit.",
        "- Units. Table 3.3 prints no unit. Its XOZ values (0.0002-0.0054) are millimetres of Table 3.1's "
        "kind only if read as metres (0.2-5.4 mm); read as millimetres they would be far below a depth "
        f"camera's noise. Ours are in millimetres; every ΔZ must be below Zdif_max = {1e3 * cfg.zdif_max:g} mm.",
    ]
    for r in rows:
        if r.get("extent_mm") and r["status"] != "ok" and not r.get("what_if"):
            ext = " × ".join(f"{e:.0f}" for e in r["extent_mm"])
            wide = next((w for w in rows if w.get("what_if") and w["corpus"] == r["corpus"]), None)
            line = (f"- {r['object']}: the corpus mesh is {ext} mm, so it is wider than the grasp range of "
                    f"`{r['gripper']}` ({r['grasp_range_mm']:.0f} mm = opening − 2 × clearance) from every side the "
                    f"cameras see; no viewpoint has a band within the range, hence no grasp (as in Table 3.1). "
                    f"The thesis found a grasp on its box, so its box was narrower than its gripper's opening, at least across one side its cameras saw.")
            if wide is not None:
                line += (f" With the same gripper opened to {1e3 * WIDE_OPENING:.0f} mm (a what-if, no gripper of the "
                         f"project) the search finds it: XOY {fmt(wide.get('xoy_rad'))} rad, ΔZ "
                         f"{fmt(wide.get('xoz_mm'), '.2f')} mm at {wide['viewpoints_with_grasp']} of "
                         f"{wide['n_viewpoints']} viewpoints, width {fmt(wide.get('width_mm'), '.0f')} mm, "
                         f"collision-free: {_yes(wide.get('collision_free'))}.")
            out.append(line)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--corpus", default="clouds")
    ap.add_argument("--out", default="results/tables")
    ap.add_argument("--gripper", default="lacquey_fetch")
    ap.add_argument("--no-pictures", action="store_true", help="skip the picture of each final grasp")
    args = ap.parse_args(argv)
    out = Path(args.out)
    rows = run(Path(args.corpus), args.gripper, None if args.no_pictures else out / "table_3_3")
    write_text(out / "table_3_3.md", markdown(rows, args.gripper, load_config()))
    write_json(out / "table_3_3.json", json.loads(json.dumps({"gripper": args.gripper, "rows": rows}, default=float)))
    print((out / "table_3_3.md").read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
