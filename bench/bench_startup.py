"""Benchmark start-up: the wall time of a whole CLI call, as a user waits for it, against the
bare interpreter (`python -c pass`) measured interleaved in the same run.

Calls timed: `grasptool --help`, `grasptool cshape ONE.pcd -o g.json` (a bundled object cloud),
and the same cshape call's work alone (its `timing_s.total` from the JSON), so the gap between
the two is start-up (imports, config, writing). Targets of the issue: `--help` <= 0.15 s and
the one-cloud call <= 0.4 s wall on an idle machine; reported here as ratios to `python -c pass`
(which a busy machine slows as much), next to the absolute medians. Where the imports go:
`python -X importtime -m grasptool cshape ...` (the top entries are written to the JSON).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CLOUD = ROOT / "clouds" / "golden_box_notable.pcd"


def _wall(cmd: list[str], env: dict) -> float:
    t = time.perf_counter()
    subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env, check=False)
    return time.perf_counter() - t


def top_imports(cmd: list[str], env: dict, n: int = 12) -> list[dict]:
    """The `n` most expensive top-level imports of a call (cumulative, ms)."""
    proc = subprocess.run([sys.executable, "-X", "importtime", *cmd[1:]], capture_output=True, text=True, env=env)
    rows = []
    for line in proc.stderr.splitlines():
        if not line.startswith("import time:") or "|" not in line:
            continue
        _, cumulative, name = line.split("|", 2)
        if name.startswith("  ") or not cumulative.strip().isdigit():
            continue  # nested: counted in its parent
        rows.append({"module": name.strip(), "ms": round(int(cumulative) / 1000, 1)})
    return sorted(rows, key=lambda r: -r["ms"])[:n]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="results/bench")
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()
    env = dict(os.environ, CI="true")
    env.pop("GRASPTOOL_DEBUG", None)
    py = sys.executable
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "g.json"
        calls = {
            "python -c pass": [py, "-c", "pass"],
            "grasptool --help": [py, "-m", "grasptool", "--help"],
            "grasptool cshape one.pcd -o g.json": [py, "-m", "grasptool", "cshape", str(CLOUD), "-o", str(out)],
        }
        times: dict[str, list[float]] = {k: [] for k in calls}
        for cmd in calls.values():  # warm the file cache
            _wall(cmd, env)
        for _ in range(args.repeat):  # interleaved: a busy moment slows every call alike
            for name, cmd in calls.items():
                times[name].append(_wall(cmd, env))
        work = json.loads(out.read_text())["timing_s"]["total"]
        imports = top_imports(calls["grasptool cshape one.pcd -o g.json"], env)
    med = {k: statistics.median(v) for k, v in times.items()}
    base = med["python -c pass"]
    result = {
        "cloud": str(CLOUD.relative_to(ROOT)),
        "repeat": args.repeat,
        "median_s": {k: round(v, 4) for k, v in med.items()},
        "ratio_to_python": {k: round(v / base, 2) for k, v in med.items()},
        "cshape_work_s": round(work, 4),
        "cshape_startup_s": round(med["grasptool cshape one.pcd -o g.json"] - work, 4),
        "targets_s": {"grasptool --help": 0.15, "grasptool cshape one.pcd -o g.json": 0.4},
        "top_imports_of_cshape_ms": imports,
        "load_1min": os.getloadavg()[0], "cpus": os.cpu_count(),
    }
    Path(args.out).mkdir(parents=True, exist_ok=True)
    path = Path(args.out) / "startup.json"
    path.write_text(json.dumps(result, indent=2) + "\n")
    for k, v in med.items():
        print(f"{k:40s} {v:7.3f} s   x{v / base:5.2f} of python -c pass")
    print(f"cshape work {work:.3f} s; start-up and writing {med['grasptool cshape one.pcd -o g.json'] - work:.3f} s")
    print("heaviest imports of the cshape call (ms):", ", ".join(f"{r['module']} {r['ms']}" for r in imports[:6]))
    print(f"-> {path}")


if __name__ == "__main__":
    main()
