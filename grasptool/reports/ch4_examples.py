"""The examples of thesis chapter 4 (boundary grasping) run with `boundary`, next to what the
thesis reports for them; writes results/tables/ch4_examples.md, the raw rows as JSON and one
picture per example.

    python -m grasptool.reports.ch4_examples [--corpus clouds] [--out results]

Objects come from the corpus (single view, object alone: <name>_notable.pcd with its
ground-truth sidecar). The thesis's pan, hammer and juice box are not in the corpus; stand-ins
are built here from primitives and scanned with the same virtual camera as the corpus. Every
grasp is also checked against the true mesh (grasptool.grasping.quality): the open and closed
gripper must not hit the mesh or the table, and the closing line must be antipodal at μ = 0.4.
"""

from __future__ import annotations

import argparse
import statistics
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from grasptool.config import load_model
from grasptool.corpus.build import DEFAULT_CONFIG, CorpusConfig, _at_resolution
from grasptool.grasp_types import load_gripper
from grasptool.grasping.boundary import load_config, plan
from grasptool.grasping.quality import MeshChecker, antipodal
from grasptool.io.atomic import write_json, write_text
from grasptool.io.clouds import read_cloud
from grasptool.io.meshes import load_sidecar
from grasptool.perception.scan import SceneObject, load_camera, place_on_table, render
from grasptool.pictures.draw import draw_grasps

MU = 0.4
GRIPPERS = ("lacquey_fetch", "pr2")


@dataclass(frozen=True)
class Example:
    figure: str
    name: str  # corpus object, or a stand-in built below
    thesis: str  # what the thesis reports for it


# Thesis chapter 4: the walk-through object (Fig 4.3-4.17), the simulations of Fig 4.18, the
# experiments of Fig 4.20, and the flat objects of issue 4 (no figure in the thesis).
EXAMPLES = [
    Example("Fig 4.3-4.17", "teddy_bear", "walk-through: OBB, hull, finger candidates; the feasible grasp "
            "nearest the gravity centre is chosen (Fig 4.17 b)"),
    Example("Fig 4.18", "teddy_bear", "simulation (Gazebo, UR5 + Lacquey): good grasp found and executed"),
    Example("Fig 4.18", "electric_drill", "simulation: good grasp found and executed"),
    Example("Fig 4.18", "pistol", "simulation: good grasp found and executed"),
    Example("Fig 4.18", "spray_bottle", "simulation: good grasp found and executed"),
    Example("Fig 4.18", "pan", "simulation: good grasp found and executed"),
    Example("Fig 4.20", "electric_drill", "experiment (real UR5 + Lacquey): grasped; computed in < 1 s "
            "despite missing pixels"),
    Example("Fig 4.20", "spray_bottle", "experiment: grasped; < 1 s despite missing pixels"),
    Example("Fig 4.20", "hammer", "experiment: grasped; < 1 s"),
    Example("Fig 4.20", "pan", "experiment: grasped; < 1 s despite missing pixels"),
    Example("Fig 4.20", "juice_box", "experiment: grasped; < 1 s"),
    Example("issue 4", "plate", "(not in the thesis)"),
    Example("issue 4", "book", "(not in the thesis)"),
    Example("issue 4", "tray", "(not in the thesis)"),
    Example("issue 4", "table_tennis_racket", "(not in the thesis; Table 6.5 object)"),
    Example("issue 4", "l_plate", "(not in the thesis; gravity criterion test shape)"),
]


def _stand_in(name: str):
    """Primitive stand-ins for the thesis objects the corpus lacks (resting on z = 0)."""
    import trimesh
    from trimesh.creation import box, cylinder

    def at(m, xyz):
        m.apply_translation(xyz)
        return m

    if name == "pan":  # frying pan: 24 cm dish, 4 cm deep, 18 cm handle at the rim
        dish = cylinder(radius=0.12, height=0.04, sections=48)
        inner = cylinder(radius=0.113, height=0.04, sections=48)
        dish = trimesh.boolean.difference([at(dish, (0, 0, 0.02)), at(inner, (0, 0, 0.024))], engine="manifold")
        handle = at(box((0.18, 0.028, 0.018)), (0.2, 0, 0.031))
        return trimesh.boolean.union([dish, handle], engine="manifold")
    if name == "hammer":  # claw hammer lying on its side: 30 cm handle, 10 cm head
        handle = at(box((0.30, 0.028, 0.022)), (0, 0, 0.011 + 0.004))
        head = at(box((0.032, 0.10, 0.03)), (0.16, 0, 0.015))
        return trimesh.boolean.union([handle, head], engine="manifold")
    if name == "juice_box":  # 200 ml juice carton standing: 6.3 x 4 x 10.5 cm
        return at(box((0.063, 0.040, 0.105)), (0, 0, 0.0525))
    raise KeyError(name)


def _scan_stand_in(name: str, seed: int = 0):
    """Scan a stand-in with the corpus's single-view camera (object alone, sensor noise on)."""
    cfg = load_model(CorpusConfig, DEFAULT_CONFIG)
    view = _at_resolution(cfg.single, cfg.resolution)
    mesh = _stand_in(name)
    obj = [SceneObject(name, mesh, place_on_table(mesh, yaw_deg=30.0))]
    scan = render(obj, load_camera(view.camera), view.pose(obj), table=None, noise=cfg.noise, seed=seed, name=view.name)
    return scan.cloud, obj[0].posed_mesh(), None, "stand-in (primitives, scanned here)"


def load_example(name: str, corpus: Path):
    """(cloud, ground-truth mesh in the cloud frame, table plane or None, source label)."""
    path = corpus / f"{name}_notable.pcd"
    if path.exists():
        gt = load_sidecar(path)
        plane = np.asarray(gt.table["plane"], float) if gt.table else np.array([0.0, 0.0, 1.0, 0.0])
        return read_cloud(path), gt.mesh(), plane, f"corpus {path.name}"
    cloud, mesh, plane, label = _scan_stand_in(name)
    return cloud, mesh, np.array([0.0, 0.0, 1.0, 0.0]) if plane is None else plane, label


def _checks(grasp, gripper, mesh, plane) -> tuple[bool | None, bool | None]:
    free = MeshChecker(mesh, table_plane=plane).collision(grasp, gripper).free
    anti = antipodal(grasp, mesh, mus=(MU,))
    return free, bool(anti.ok[MU])


def run(corpus: Path, out: Path, repeat: int = 5, pictures: bool = True, only: list[str] | None = None,
        grippers=GRIPPERS) -> list[dict]:
    cfg = load_config()
    rows, cache = [], {}
    for ex in EXAMPLES:
        if only and ex.name not in only:
            continue
        if ex.name not in cache:
            cache[ex.name] = load_example(ex.name, corpus)
        cloud, mesh, plane, source = cache[ex.name]
        for gname in grippers:
            gripper = load_gripper(gname)
            res = plan(cloud, gripper, cfg)
            times = [plan(cloud, gripper, cfg).timing_s["total"] for _ in range(repeat)]
            row = {"figure": ex.figure, "object": ex.name, "source": source, "points": len(cloud),
                   "gripper": gname, "status": res.status, "reason": res.reason, "time_s": statistics.median(times),
                   "thesis": ex.thesis, "candidates": res.extra.get("candidates", {})}
            if res.grasps:
                g = res.grasps[0]
                free, anti = _checks(g, gripper, mesh, plane)
                row.update({"width": g.width, "force_angle": g.metrics["force_angle"], "torque": g.metrics["torque"],
                            "variance": g.metrics["variance"], "gravity_distance": g.metrics["gravity_distance"],
                            "position": g.position.tolist(), "approach": g.approach.tolist(),
                            "collision_free": free, f"antipodal_mu{MU}": anti})
                if pictures and ex.figure != "Fig 4.3-4.17":
                    _picture(out / "ch4" / f"{ex.name}_{gname}.png", res, gripper, cloud, f"{ex.name} ({gname})")
            rows.append(row)
    return rows


def _picture(path: Path, res, gripper, cloud, title: str) -> None:
    f = res.features
    feats = {"hull": {"type": "polygon", "data": f["hull"]},
             "step points": {"type": "points", "data": f["step_points"]},
             "gravity centre": {"type": "points", "data": [f["gravity_center"]]}}
    path.parent.mkdir(parents=True, exist_ok=True)
    draw_grasps(path, res.grasps[:1], gripper, cloud.points, features=feats, title=title, size_px=700)


def _mm(v) -> str:
    return "–" if v is None else f"{1e3 * v:.1f}"


def markdown(rows: list[dict]) -> str:
    ok = [r for r in rows if r["status"] == "ok"]
    lines = [
        "# Thesis chapter 4: boundary grasping examples",
        "",
        "Our `boundary` on the chapter's objects (single view, object alone, Kinect-like virtual camera "
        "with noise), for the Lacquey Fetch and the PR2 gripper (thesis Fig 4.1). Best grasp per row: "
        "opening (mm, contact width + clearance), force-balance angle γ (rad), torque offset (mm), "
        "variance ν (mm), distance of the gravity centre to the grasp line (mm), median time of "
        f"`plan` (ms). Checks against the true mesh: gripper free of mesh and table, antipodal at μ = {MU}. "
        "The thesis gives no numbers for these figures; its column quotes what it reports.",
        "",
        "| Figure | Object | Points | Gripper | Outcome | Opening | γ | Torque | ν | Gravity d | Time ms "
        "| Free | Antipodal | Thesis |",
        "|---|---|---:|---|---|---:|---:|---:|---:|---:|---:|---|---|---|",
    ]
    for r in rows:
        outcome = "grasp" if r["status"] == "ok" else f"no grasp ({_short(r['reason'])})"
        yes = {True: "yes", False: "**no**", None: "–"}
        lines.append(
            f"| {r['figure']} | {r['object']} | {r['points']} | {r['gripper']} | {outcome} | {_mm(r.get('width'))} | "
            f"{'–' if 'force_angle' not in r else format(r['force_angle'], '.3f')} | {_mm(r.get('torque'))} | "
            f"{_mm(r.get('variance'))} | {_mm(r.get('gravity_distance'))} | {1e3 * r['time_s']:.1f} | "
            f"{yes[r.get('collision_free')]} | {yes[r.get(f'antipodal_mu{MU}')]} | {r['thesis']} |")
    times = [r["time_s"] for r in rows]
    lines += [
        "",
        f"Grasps found: {len(ok)} of {len(rows)} runs; collision-free: "
        f"{sum(bool(r.get('collision_free')) for r in ok)}; antipodal at μ = {MU}: "
        f"{sum(bool(r.get(f'antipodal_mu{MU}')) for r in ok)}. "
        f"Time: median {1e3 * statistics.median(times):.1f} ms, max {1e3 * max(times):.1f} ms "
        "(thesis: within 1 s).",
        "",
        "Sources: " + "; ".join(sorted({f"{r['object']}: {r['source']}" for r in rows})) + ".",
        "",
        "No grasp means no pair of finger candidates passed every criterion; the criterion named is the "
        "first that left none (e.g. `range`: every pair across the object is wider than the gripper opens — "
        "the 24 cm plate, the 17 cm book and the 25 cm tray have nothing narrower than the opening when seen "
        "along their main-plane normal).",
        "",
    ]
    return "\n".join(lines)


def _short(reason: str | None) -> str:
    if not reason:
        return "?"
    if "after '" in reason:
        return reason.split("after '")[1].rstrip("')")
    return reason


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--corpus", default="clouds", type=Path)
    ap.add_argument("--out", default="results", type=Path)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--no-pictures", action="store_true")
    ap.add_argument("--only", nargs="*", default=None, help="object names (default: every example)")
    args = ap.parse_args(argv)

    rows = run(args.corpus, args.out, args.repeat, pictures=not args.no_pictures, only=args.only)
    write_text(args.out / "tables" / "ch4_examples.md", markdown(rows))
    write_json(args.out / "ch4" / "ch4_examples.json", {"rows": rows})
    print(f"wrote {args.out / 'tables' / 'ch4_examples.md'} ({len(rows)} rows)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
