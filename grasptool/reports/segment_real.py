"""How well each `segment --method` isolates the objects of real cluttered tables: PCL's mOSD
learn set (45 labelled Kinect scenes, clouds/real/mosd_learn); writes
results/tables/segment_real.md.

Scoring (on the down-sampled points the segmentation works on; each is a real input point and
carries its mOSD label): a labelled object part (label >= 20; mOSD labels disjoint parts of one
object separately, since no model-free method can join them) is *isolated* when one cluster
holds >= 80 % of its points (recall) and is >= 80 % made of it (precision). The weighted
overlap (WOv, as in Stein et al. 2014) is the mean over parts, weighted by part size, of the
best intersection-over-union with any cluster.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from grasptool.config import default_config_path, load_model
from grasptool.errors import InputError, NoResultError
from grasptool.io import pcd as pcd_io
from grasptool.io.atomic import write_text
from grasptool.io.clouds import read_cloud
from grasptool.perception.in_scene import segment_in_scene
from grasptool.perception.segment import SegmentConfig
from grasptool.perception.segment_methods import METHODS
from grasptool.reports.segment_scores import score_scene as score_single
from grasptool.reports.segment_scores import table_scenes
from grasptool.scene import resolve_scene

# mOSD README: learn 0-16 boxes, 17-24 stacked boxes, 25-32 occluded objects, 33-44 cylindric
CATEGORIES = (("boxes", range(0, 17)), ("stacked boxes", range(17, 25)),
              ("occluded objects", range(25, 33)), ("cylindric objects", range(33, 45)))
OBJECT_LABEL = 20  # labels 1-9: table; 20-29 first object, 30-39 second, ...
THRESHOLD = 0.8


def read_labels(path: str | Path) -> np.ndarray:
    """The `label` field of a PCD file, for the points `read_cloud` keeps (finite x, y, z),
    in the same order. The project's reader skips fields it has no use for; this reads the
    label column with the same header checks and decoders."""
    path = Path(path)
    keys, offset, _ = pcd_io._header(path)
    fields, types, sizes, counts, n = pcd_io._layout(path, keys)
    if "label" not in fields:
        raise InputError(f"{path}: PCD has no 'label' field (fields: {' '.join(fields)})")
    dtype = pcd_io._dtype(path, fields, types, sizes, counts)
    data = (keys["DATA"] or [""])[0].lower()
    available = path.stat().st_size - offset
    if data == "binary_compressed":
        cols = pcd_io._read_compressed(path, offset, available, n, dtype)
    elif data == "binary":
        arr = np.fromfile(path, dtype=dtype, count=n, offset=offset)
        cols = {name: arr[name] for name in dtype.names}
    else:
        cols = pcd_io._read_ascii(path, offset, n, dtype, fields, counts)
    finite = np.isfinite(cols["x"]) & np.isfinite(cols["y"]) & np.isfinite(cols["z"])
    return np.asarray(cols["label"]).astype(np.int64)[finite]


@dataclass
class SceneResult:
    scene: str
    category: str
    method: str
    parts: int  # labelled object parts in the scene
    isolated: int
    wov_num: float  # sum over parts of |part| * best IoU
    wov_den: float  # sum of |part|
    clusters: int
    time_s: float


def cluster_of_points(points: np.ndarray, clusters: list[np.ndarray]) -> np.ndarray:
    """Cluster id of each of `points` (-1: in no cluster); clusters hold a subset of them."""
    out = np.full(len(points), -1)
    if not clusters:
        return out
    tree = cKDTree(points)
    for i, c in enumerate(clusters):
        _, idx = tree.query(c, k=1)
        out[idx] = i
    return out


def score_labels(labels: np.ndarray, assigned: np.ndarray, n_clusters: int) -> tuple[int, int, float, float]:
    """(parts, isolated, WOv numerator, WOv denominator) of one scene.

    `labels` are the mOSD labels of the scored points, `assigned` their cluster ids (-1 = none)."""
    parts = np.unique(labels[labels >= OBJECT_LABEL])
    if len(parts) == 0:
        return 0, 0, 0.0, 0.0
    part_index = np.searchsorted(parts, labels)
    is_part = (labels >= OBJECT_LABEL)
    # contingency table parts x clusters (+1 column for "no cluster")
    table = np.zeros((len(parts), n_clusters + 1))
    np.add.at(table, (part_index[is_part], assigned[is_part] + 1), 1)
    cluster_sizes = np.bincount(assigned[assigned >= 0], minlength=n_clusters).astype(float)
    part_sizes = table.sum(axis=1)
    inter = table[:, 1:]
    recall = inter / part_sizes[:, None]
    precision = inter / np.maximum(cluster_sizes[None, :], 1)
    isolated = int(np.sum(np.any((recall >= THRESHOLD) & (precision >= THRESHOLD), axis=1)))
    iou = inter / np.maximum(part_sizes[:, None] + cluster_sizes[None, :] - inter, 1)
    best = iou.max(axis=1) if n_clusters else np.zeros(len(parts))
    return len(parts), isolated, float(np.sum(part_sizes * best)), float(part_sizes.sum())


def score_scene(path: Path, cfg: SegmentConfig, category: str) -> SceneResult:
    """Segment one labelled scene with `cfg` (all clusters kept) and score it."""
    cloud, labels = read_cloud(path), read_labels(path)
    t = time.perf_counter()
    try:
        # as `grasptool segment` runs it: the scene context from the file and the data (here the
        # table and up, estimated), then segmentation in the scene's working frame
        scene = resolve_scene(cloud, seed=cfg.seed)
        res = segment_in_scene(cloud, scene, cfg)
        clusters = [c.points for c in res.clusters]
        scored = res.stages["downsample"].points
    except NoResultError:
        clusters, scored = [], None
    elapsed = time.perf_counter() - t
    if scored is None:
        parts = np.unique(labels[labels >= OBJECT_LABEL])
        return SceneResult(path.stem, category, cfg.method, len(parts), 0, 0.0, 1.0, 0, elapsed)
    _, nearest = cKDTree(cloud.points).query(scored, k=1)
    assigned = cluster_of_points(scored, clusters)
    parts, isolated, num, den = score_labels(labels[nearest], assigned, len(clusters))
    return SceneResult(path.stem, category, cfg.method, parts, isolated, num, den, len(clusters), elapsed)


def learn_scenes(folder: Path) -> list[tuple[Path, str]]:
    """(path, category) of every learn scene present under `folder`."""
    out = []
    for name, ids in CATEGORIES:
        out += [(folder / f"learn{i}.pcd", name) for i in ids if (folder / f"learn{i}.pcd").exists()]
    return out


def chosen_scenes(folder: Path, indices: str | None, quick: bool) -> list[tuple[Path, str]]:
    """(path, category) of the learn scenes named by `indices` ("0,17,..."; None: all), or with
    `quick` the first scene of each category; exits with a message when there is none."""
    scenes = learn_scenes(folder)
    if quick and not indices:
        indices = ",".join(str(ids[0]) for _, ids in CATEGORIES)
    if indices:
        wanted = {f"learn{int(i)}" for i in indices.split(",")}
        scenes = [(p, c) for p, c in scenes if p.stem in wanted]
    if not scenes:
        raise SystemExit(f"no mOSD learn scenes (learn*.pcd) under {folder}")
    return scenes


def method_config(base: SegmentConfig, method: str) -> SegmentConfig:
    """`base` with another method and every cluster kept."""
    return base.model_copy(update={"method": method, "select": "all"})


def summarise(results: list[SceneResult]) -> dict:
    parts = sum(r.parts for r in results)
    isolated = sum(r.isolated for r in results)
    den = sum(r.wov_den for r in results)
    return {"scenes": len(results), "parts": parts, "isolated": isolated,
            "isolated_fraction": isolated / parts if parts else float("nan"),
            "wov": sum(r.wov_num for r in results) / den if den else float("nan"),
            "time_s": float(np.mean([r.time_s for r in results])) if results else float("nan")}


PUBLISHED = """\
Published figures: the OSD paper (Richtsfeld et al. 2012, IROS) and the LCCP paper (Stein et al.
2014, CVPR) report their own measures on OSD; their tables were not available here to check,
so no published number is put beside ours: an unchecked number would not be a citation."""


def single_object_check(corpus: Path, base: SegmentConfig, methods: list[str]) -> dict[str, list[str]]:
    """Per method, the bundled single-object table scenes whose object does not come out whole
    (largest cluster: object kept < 95 % or table left > 2 %, as in results/tables/segment.md).
    The thesis's objects are often not convex (mug, drill, vase): a method that cuts at concave
    creases may split them."""
    out = {}
    for m in methods:
        cfg = base.model_copy(update={"method": m, "select": "largest"})
        out[m] = [s.name for s in (score_single(p, cfg) for p in table_scenes(corpus))
                  if s.object_kept < 0.95 or s.table_fraction > 0.02]
    return out


def markdown(by_method: dict[str, list[SceneResult]], default: str, cfg_source: str,
             single: dict[str, list[str]] | None = None, n_single: int = 0) -> str:
    methods = list(by_method)
    lines = ["# Segmentation of real cluttered tables (PCL mOSD learn set)", "",
             "45 labelled Kinect scenes (camera frame, camera at the origin) from PCL's data "
             "repository (`clouds/real/mosd_learn`). A labelled object part counts as isolated when "
             "one cluster holds >= 80 % of its points and is >= 80 % made of it; WOv is the weighted "
             "overlap (size-weighted best IoU per part). Scored on the down-sampled points "
             f"the segmentation works on. Config: `{cfg_source}`; default method: **{default}**. "
             "Each scene is segmented as `grasptool segment` does it (scene context estimated "
             "from the data, segmentation in the z-up working frame). Time: scene estimate and "
             "segmentation per scene (reading excluded), on this machine.", ""]
    header = "| category | scenes | parts | " + " | ".join(
        f"{m} isolated | {m} WOv | {m} s/scene" for m in methods) + " |"
    lines += [header, "|---|---:|---:|" + "---:|---:|---:|" * len(methods)]
    cats = [name for name, _ in CATEGORIES] + ["all"]
    for cat in cats:
        row = None
        cells = []
        for m in methods:
            rs = [r for r in by_method[m] if cat == "all" or r.category == cat]
            if not rs:
                continue
            s = summarise(rs)
            row = row or (s["scenes"], s["parts"])
            cells.append(f"{s['isolated']}/{s['parts']} ({100 * s['isolated_fraction']:.0f} %) | "
                         f"{100 * s['wov']:.1f} % | {s['time_s']:.2f}")
        if row is None:
            continue
        name = f"**{cat}**" if cat == "all" else cat
        lines.append(f"| {name} | {row[0]} | {row[1]} | " + " | ".join(cells) + " |")
    lines += ["", "Target (issue 15): >= 90 % of the labelled objects isolated with the default method.",
              "", PUBLISHED, ""]
    if single is not None:
        lines += ["## The same methods on the bundled single-object scenes", "",
                  f"The {n_single} `clouds/*_table.pcd` scenes (one object each, many not convex): scenes "
                  "whose object does not come out whole as the largest cluster (kept < 95 % or table "
                  "left > 2 %, the criterion of results/tables/segment.md).", "",
                  "| method | objects not whole | scenes |", "|---|---:|---|"]
        for m, bad in single.items():
            lines.append(f"| {m} | {len(bad)}/{n_single} | {', '.join(b.replace('_table', '') for b in bad) or '-'} |")
        lines.append("")
    lines += ["## Per scene", "",
              "| scene | category | parts | " + " | ".join(f"{m} isolated" for m in methods) + " |",
              "|---|---|---:|" + "---:|" * len(methods)]
    first = by_method[methods[0]]
    for i, r in enumerate(first):
        cells = [f"{by_method[m][i].isolated}" for m in methods]
        lines.append(f"| {r.scene} | {r.category} | {r.parts} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def parse_sweep(text: str) -> tuple[str, list]:
    """`lccp.concavity_tolerance_deg=20,30,40` -> the dotted config key and its values (YAML)."""
    import yaml

    key, sep, values = text.partition("=")
    if not sep or not key.strip() or not values.strip():
        raise SystemExit(f"--sweep {text!r}: expected KEY=V1,V2,... (a dotted segment config key)")
    return key.strip(), [yaml.safe_load(v) for v in values.split(",")]


def sweep_markdown(key: str, rows: list[tuple[object, dict, list[str] | None]], method: str, n_single: int,
                   n_scenes: int) -> str:
    """One row per value of the swept key: the real scenes' isolation and the bundled objects cut."""
    lines = [f"# Segmentation sweep: `{key}` ({method})", "",
             f"The mOSD learn scenes ({n_scenes}) scored as in segment_real.md, and the bundled single-object "
             "scenes whose object does not come out whole, for each value of the key (the rest of the config "
             "as given).", "",
             "| value | isolated | WOv | s/scene | single objects not whole | which |", "|---|---:|---:|---:|---:|---|"]
    for value, s, bad in rows:
        cut = "-" if bad is None else f"{len(bad)}/{n_single}"
        which = "-" if not bad else ", ".join(b.replace("_table", "") for b in bad)
        lines.append(f"| {value} | {s['isolated']}/{s['parts']} ({100 * s['isolated_fraction']:.0f} %) | "
                     f"{100 * s['wov']:.1f} % | {s['time_s']:.2f} | {cut} | {which} |")
    return "\n".join(lines) + "\n"


def run_sweep(spec: str, cfg_path, scenes, corpus: str, out: str) -> None:
    """The default method under each value of one config key (`--sweep`)."""
    key, values = parse_sweep(spec)
    n_single = len(table_scenes(Path(corpus))) if corpus else 0
    rows, method = [], None
    for v in values:
        cfg = load_model(SegmentConfig, cfg_path, {key: v})
        method = cfg.method
        s = summarise([score_scene(p, method_config(cfg, cfg.method), c) for p, c in scenes])
        bad = single_object_check(Path(corpus), cfg, [cfg.method])[cfg.method] if n_single else None
        print(f"{key}={v}: {s['isolated']}/{s['parts']} isolated, "
              f"{'-' if bad is None else len(bad)} single objects cut", flush=True)
        rows.append((v, s, bad))
    write_text(out, sweep_markdown(key, rows, method, n_single, len(scenes)))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default="clouds/real/mosd_learn")
    ap.add_argument("--config", default=None, help="segment config (default configs/algorithms/segment.yaml)")
    ap.add_argument("--methods", default=",".join(METHODS))
    ap.add_argument("--scenes", default=None, help="comma-separated learn indices (default: all)")
    ap.add_argument("--quick", action="store_true", help="the first scene of each category only, no single-object check")
    ap.add_argument("--corpus", default="clouds", help="bundled single-object scenes ('' to skip)")
    ap.add_argument("--out", default="results/tables/segment_real.md")
    ap.add_argument("--sweep", default=None, metavar="KEY=V1,V2,...",
                    help="instead: the default method under each value of one config key "
                         "(e.g. lccp.concavity_tolerance_deg=20,30,40), one row per value")
    args = ap.parse_args(argv)
    cfg_path = args.config or default_config_path("algorithms", "segment")
    base = load_model(SegmentConfig, cfg_path)
    scenes = chosen_scenes(Path(args.data), args.scenes, args.quick)
    if args.sweep:
        run_sweep(args.sweep, cfg_path, scenes, "" if args.quick else args.corpus, args.out)
        return
    by_method = {}
    for m in args.methods.split(","):
        cfg = method_config(base, m)
        by_method[m] = [score_scene(p, cfg, c) for p, c in scenes]
        s = summarise(by_method[m])
        print(f"{m}: {s['isolated']}/{s['parts']} isolated ({100 * s['isolated_fraction']:.1f} %), "
              f"WOv {100 * s['wov']:.1f} %, {s['time_s']:.2f} s/scene", flush=True)
    single, n_single = None, 0
    if args.corpus and not args.quick:
        from grasptool.reports.segment_scores import table_scenes

        n_single = len(table_scenes(Path(args.corpus)))
        single = single_object_check(Path(args.corpus), base, list(by_method)) if n_single else None
    text = markdown(by_method, base.method, Path(cfg_path).name, single, n_single)
    write_text(args.out, text)


if __name__ == "__main__":
    main()
