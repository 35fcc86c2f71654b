"""One picture per corpus object and algorithm (`make reproduce-pictures`), and trajectory strips.

Each algorithm runs through its real command on the bundled clouds of the kind it is made for
(one batch process per algorithm, grasp JSON + MCAP log per cloud), then the drawing of
`grasptool show --log` (grasptool.pictures.files) draws the grasps with the algorithm's
intermediate features. --quick takes a handful of objects
per algorithm. Writes results/pictures/<algorithm>/<object>.png, the JSON/MCAP behind each under
results/pictures/<algorithm>/data/, and results/pictures/pictures.json (what was drawn, or why not).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

from grasptool.corpus.objects import OBJECTS
from grasptool.errors import GraspToolError
from grasptool.io.atomic import write_json
from grasptool.pictures import files as picture_files

# algorithm -> (corpus groups, cloud variant, objects in --quick mode)
PLAN: dict[str, tuple[tuple[str, ...], str, tuple[str, ...]]] = {
    "pca": (("thesis", "golden"), "notable", ("spray_bottle", "water_bottle", "oatmeal_box")),
    "boundary": (("flat",), "notable", ("table_tennis_racket", "l_plate", "book")),
    "cshape": (("thesis", "concave"), "notable", ("mug", "spray_bottle", "teddy_bear")),
    "concavity": (("concave",), "twocam", ("wine_glass", "mug")),
}
EXTRA_OBJECTS = {"boundary": ("table_tennis_racket",), "concavity": ("vase", "wine_glass")}  # thesis figures
SCENES_QUICK = ("thesis_b1",)
SCENES_FULL = ("thesis_b1", "thesis_b2", "aim_b3", "aim_b4")
SIZE = 560  # px: readable in the report, small enough to embed dozens


def objects_for(alg: str, quick: bool) -> list[str]:
    groups, _, quick_list = PLAN[alg]
    if quick:
        return list(quick_list)
    names = [n for n, (_, g) in OBJECTS.items() if g in groups]
    return names + [n for n in EXTRA_OBJECTS.get(alg, ()) if n not in names]


def _grasptool(*args) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "grasptool", *map(str, args)], capture_output=True, text=True)


def _draw(json_path: Path, png: Path, **options) -> str | None:
    """The picture `grasptool show` draws of `json_path`, in this process; None on success,
    else the one-line error."""
    try:
        picture_files.draw_file(json_path, png, **options)
    except GraspToolError as exc:
        return str(exc)
    return None


def algorithm_pictures(alg: str, corpus: Path, out: Path, quick: bool) -> list[dict]:
    _, variant, _ = PLAN[alg]
    clouds = [corpus / f"{name}_{variant}.pcd" for name in objects_for(alg, quick)]
    clouds = [c for c in clouds if c.exists()]
    data = out / alg / "data"
    data.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    run = _grasptool(alg, *clouds, "-o", data, "--log", data)
    elapsed = time.perf_counter() - t0
    rows = []
    for c in clouds:
        name = c.stem.rsplit("_", 1)[0]
        # the commands name their JSON <stem>.json or <stem>.<kind>.json
        found = sorted(data.glob(f"{c.stem}.json")) + sorted(data.glob(f"{c.stem}.*.json"))
        js, log = (found[0] if found else data / f"{c.stem}.json"), data / f"{c.stem}.mcap"
        row = {"algorithm": alg, "object": name, "cloud": c.name, "json": str(js.relative_to(out)),
               "log": str(log.relative_to(out)), "picture": None, "status": None, "error": None}
        if not js.exists():
            row["error"] = (run.stderr.strip().splitlines() or [f"exit {run.returncode}"])[-1]
        else:
            row["status"] = json.loads(js.read_text()).get("status")
            png = out / alg / f"{name}.png"
            row["error"] = _draw(js, png, size_px=SIZE, top_k=3, log_path=log if log.exists() else None)
            if row["error"] is None:
                row["picture"] = str(png.relative_to(out))
        rows.append(row)
    print(f"pictures {alg}: {sum(r['picture'] is not None for r in rows)}/{len(rows)} drawn "
          f"({elapsed:.1f} s for the algorithm, exit {run.returncode})", flush=True)
    return rows


def trajectory_pictures(out: Path, quick: bool) -> list[dict]:
    rows = []
    d = out / "planning" / "data"
    d.mkdir(parents=True, exist_ok=True)
    for scene in SCENES_QUICK if quick else SCENES_FULL:
        traj = d / f"{scene}.json"
        run = _grasptool("plan-motion", "--scene", scene, "-o", traj, "--time-limit", "5", "--seed", "0")
        row = {"algorithm": "planning", "object": scene, "json": str(traj.relative_to(out)), "picture": None,
               "status": None, "error": None}
        if not traj.exists():
            row["error"] = (run.stderr.strip().splitlines() or [f"exit {run.returncode}"])[-1]
        else:
            png = out / "planning" / f"{scene}.png"
            row["error"] = _draw(traj, png, n_poses=5, size_px=500)
            row["status"] = "ok" if run.returncode == 0 else f"exit {run.returncode}"
            if row["error"] is None:
                row["picture"] = str(png.relative_to(out))
        rows.append(row)
    print(f"pictures planning: {sum(r['picture'] is not None for r in rows)}/{len(rows)} drawn", flush=True)
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--corpus", default="clouds", type=Path)
    ap.add_argument("--out", default="results/pictures", type=Path)
    ap.add_argument("--quick", action="store_true", help="a handful of objects per algorithm")
    ap.add_argument("--only", nargs="*", default=None, help="algorithms (default: all, and planning)")
    args = ap.parse_args(argv)
    root = Path(__file__).resolve().parents[1] / "commands"
    algs = [a for a in PLAN if (root / f"{a}.py").exists() and (args.only is None or a in args.only)]
    rows: list[dict] = []
    for alg in algs:
        rows += algorithm_pictures(alg, args.corpus, args.out, args.quick)
    if args.only is None or "planning" in args.only:
        rows += trajectory_pictures(args.out, args.quick)
    write_json(args.out / "pictures.json", {"quick": args.quick, "pictures": rows})
    failed = [r for r in rows if r["picture"] is None]
    for r in failed:
        print(f"  not drawn: {r['algorithm']} {r['object']}: {r['error']}", flush=True)
    return 1 if rows and len(failed) == len(rows) else 0


if __name__ == "__main__":
    sys.exit(main())
