"""How well `segment` separates object from table on the bundled table scenes, scored against
the ground-truth labels of the scan sidecars; writes results/tables/segment.md."""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from grasptool.errors import NoResultError
from grasptool.io.atomic import write_text
from grasptool.io.clouds import read_cloud
from grasptool.io.meshes import load_sidecar
from grasptool.perception.segment import SegmentConfig, label_scores, segment
from grasptool.perception.segment_methods import THESIS_METHOD


@dataclass
class SceneScore:
    name: str
    points: int
    object_points: int
    clusters: int
    object_kept: float
    table_fraction: float
    time_s: float


def score_scene(path: Path, cfg: SegmentConfig) -> SceneScore:
    cloud, gt = read_cloud(path), load_sidecar(path)
    try:
        res = segment(cloud, cfg)
    except NoResultError:
        return SceneScore(path.stem, len(cloud), int(gt.object_mask().sum()), 0, 0.0, 0.0, float("nan"))
    selected = np.vstack([o.points for o in res.objects])
    s = label_scores(selected, cloud.points, gt.object_mask(), radius=max(cfg.voxel_size, 1e-3) * np.sqrt(3))
    return SceneScore(path.stem, len(cloud), int(gt.object_mask().sum()), res.counts["clusters"],
                      s["object_kept"], s["table_fraction"], res.timing_s["total"])


def table_scenes(corpus: Path) -> list[Path]:
    return sorted(Path(corpus).glob("*_table.pcd"))


def markdown(scores: list[SceneScore]) -> str:
    lines = ["# Segmentation on the bundled table scenes", "",
             f"`segment` with the thesis's clustering (`--method {THESIS_METHOD}`; the default, lccp, is "
             "measured on these scenes in segment_real.md). "
             "Object points kept and table points left, against the scan sidecars' labels "
             "(issue target: kept ≥ 95 %, table ≤ 2 %; misses in **bold**).", "",
             "| scene | points | object points | clusters | object kept | table left | time ms |",
             "|---|---:|---:|---:|---:|---:|---:|"]
    for s in scores:
        kept = f"{100 * s.object_kept:.1f} %"
        table = f"{100 * s.table_fraction:.2f} %"
        kept = kept if s.object_kept >= 0.95 else f"**{kept}**"
        table = table if s.table_fraction <= 0.02 else f"**{table}**"
        lines.append(f"| {s.name} | {s.points} | {s.object_points} | {s.clusters} | {kept} | {table} | "
                     f"{1e3 * s.time_s:.0f} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--corpus", default="clouds")
    ap.add_argument("--out", default="results/tables/segment.md")
    args = ap.parse_args(argv)
    # the thesis's pipeline (its Euclidean clustering); LCCP on these scenes: segment_real.md
    scores = [score_scene(p, SegmentConfig(method=THESIS_METHOD)) for p in table_scenes(Path(args.corpus))]
    write_text(args.out, markdown(scores))
    print(markdown(scores))


if __name__ == "__main__":
    main()
