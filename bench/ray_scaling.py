"""1 vs 2 workers under --executor ray: the same evaluation (fixed work per pose) on a one-CPU
Ray head, then with a one-CPU worker node added (both on 127.0.0.1, as tests/test_ray_cluster.py
starts them), with the load average before and after each run (the machine may be shared).

    .venv/bin/python bench/ray_scaling.py [--poses 2] [--hold 0.5] [--out results/bench/ray_scaling.json]

Not one of `make bench`'s bench_*.py: it needs Ray and starts a cluster of its own."""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from test_ray_cluster import TIMING, Cluster, without_timing  # noqa: E402

OBJECTS = "golden_box,mug,milk_carton,shampoo_bottle"


def _load() -> float:
    return float(Path("/proc/loadavg").read_text().split()[0])


def _evaluate(cluster: Cluster, out: Path, poses: int, hold: float) -> dict:
    args = ["evaluate", "--algorithm", "random", "--no-baseline", "--objects", OBJECTS, "--poses", str(poses),
            "--top-k", "3", "--hold", str(hold), "--gripper", "robotiq_2f85", "-o", str(out),
            "--executor", "ray", "--ray-address", cluster.address]
    before, t0 = _load(), time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "grasptool", *args], cwd=ROOT, capture_output=True, text=True,
                          env=dict(os.environ, CI="true", **cluster._cli_env()))
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        sys.exit(proc.stderr)
    doc = json.loads((out / "results.json").read_text())
    return {"wall_s": round(wall, 2), "load_before": before, "load_after": _load(), "trials": doc["trials"],
            "records": without_timing(doc["records"])}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--poses", type=int, default=2, help="poses per object (4 objects)")
    ap.add_argument("--hold", type=float, default=0.5, help="simulated hold time of each trial (s)")
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "bench" / "ray_scaling.json")
    opts = ap.parse_args()
    root = Path(tempfile.mkdtemp(prefix="gtray-"))
    cluster = Cluster(root)
    try:
        cluster.start_node("head", head=True)
        cluster.wait_for(1)
        one = _evaluate(cluster, root / "one", opts.poses, opts.hold)
        cluster.start_node("worker", head=False)
        cluster.wait_for(2)
        two = _evaluate(cluster, root / "two", opts.poses, opts.hold)
    finally:
        cluster.stop()
        shutil.rmtree(root, ignore_errors=True)
    result = {"objects": OBJECTS, "poses": opts.poses, "hold_s": opts.hold, "cpus": os.cpu_count(), "timing_fields_ignored": sorted(TIMING),
              "same_records": one.pop("records") == two.pop("records"), "one_node": one, "two_nodes": two,
              "speed_up": round(one["wall_s"] / two["wall_s"], 3)}
    opts.out.parent.mkdir(parents=True, exist_ok=True)
    opts.out.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
