"""Benchmark start-up: the wall and CPU time of a whole CLI call, as a user waits for it, against
the bare interpreter (`python -c pass`) and against the imports the call cannot do without,
all measured interleaved in the same run.

Calls timed: `grasptool --help`, `grasptool cshape --help`, `grasptool cshape ONE.pcd -o g.json`
(a bundled object cloud) and the cshape call's work alone (its `timing_s.total` from the JSON).
The floor is the libraries the call cannot do without, loaded and used as the call first uses
them: numpy (with the numpy.random and numpy.ma that `default_rng` and `np.unique` load),
pykdtree (the KD-tree of grasptool/geometry/neighbours.py), pydantic with one constrained model
(the configs: a first model loads most of pydantic), yaml, click and jsonschema-rs (every grasp
JSON is checked before it is written); `import numpy` alone is timed too, the largest part.
The call needs no scipy: the KD-tree, the grasp rotations (geometry/rotations.py) and the
closing of the unseen part's image (geometry/morphology.py) were what loaded scipy.spatial
(with scipy.sparse, scipy.linalg and scipy.special) and scipy.ndimage, about 0.8 s on an idle
machine. Targets of the issue: `--help` <= 0.15 s and the one-cloud call <= 0.4 s wall on an idle
machine; reported here as ratios to `python -c pass` (which a busy machine slows as much), next
to the absolute medians, and as CPU seconds (user + system, which a busy machine inflates less
than wall time). Where the imports go: `python -X importtime -m grasptool cshape ...` (the top
entries are written to the JSON).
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

from machine import MachineUse, describe  # bench/machine.py (scripts run from bench/)

ROOT = Path(__file__).resolve().parent.parent
CLOUD = ROOT / "clouds" / "mug_notable.pcd"
FLOOR_IMPORTS = "numpy (+ numpy.random, numpy.ma), pykdtree.kdtree, pydantic (+ one model), yaml, click, jsonschema_rs"
FLOOR_CODE = ("import numpy, pykdtree.kdtree, yaml, click, jsonschema_rs\n"
              "from pydantic import BaseModel, ConfigDict, Field\n"
              "class M(BaseModel):\n    model_config = ConfigDict(extra='forbid', frozen=True)\n"
              "    x: float = Field(1.0, gt=0)\n"
              "numpy.random.default_rng(0); numpy.unique(numpy.zeros(3))")


def compile_bytecode() -> None:
    """Compile grasptool's modules to bytecode, as pip does on a regular install. An editable
    install gets its bytecode on first import, unless PYTHONDONTWRITEBYTECODE is set (as in some
    CI runners and sandboxes): every call would then compile the ~40 modules of the one-cloud
    path again, about 0.1 s, which no installed copy pays."""
    import compileall

    compileall.compile_dir(ROOT / "grasptool", quiet=1)


def _timed(cmd: list[str], env: dict) -> tuple[float, float]:
    """(wall s, CPU s of the child: user + system)."""
    t = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    _, _, usage = os.wait4(proc.pid, 0)
    proc.returncode = 0
    return time.perf_counter() - t, usage.ru_utime + usage.ru_stime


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
    compile_bytecode()
    load_start = os.getloadavg()[0]
    env = dict(os.environ, CI="true")
    env.pop("GRASPTOOL_DEBUG", None)
    py = sys.executable
    one = "grasptool cshape one.pcd -o g.json"
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "g.json"
        calls = {
            "python -c pass": [py, "-c", "pass"],
            "import numpy": [py, "-c", "import numpy"],
            "imports the call needs (floor)": [py, "-c", FLOOR_CODE],
            "grasptool --help": [py, "-m", "grasptool", "--help"],
            "grasptool cshape --help": [py, "-m", "grasptool", "cshape", "--help"],
            one: [py, "-m", "grasptool", "cshape", str(CLOUD), "-o", str(out)],
        }
        wall: dict[str, list[float]] = {k: [] for k in calls}
        cpu: dict[str, list[float]] = {k: [] for k in calls}
        for cmd in calls.values():  # warm the file cache
            _timed(cmd, env)
        with MachineUse() as use:
            for _ in range(args.repeat):  # interleaved: a busy moment slows every call alike
                for name, cmd in calls.items():
                    w, c = _timed(cmd, env)
                    wall[name].append(w)
                    cpu[name].append(c)
        work = json.loads(out.read_text())["timing_s"]["total"]
        imports = top_imports(calls[one], env)
    med = {k: statistics.median(v) for k, v in wall.items()}
    med_cpu = {k: statistics.median(v) for k, v in cpu.items()}
    base, floor = med["python -c pass"], med["imports the call needs (floor)"]
    result = {
        "cloud": str(CLOUD.relative_to(ROOT)),
        "repeat": args.repeat,
        "floor_imports": FLOOR_IMPORTS,
        "median_s": {k: round(v, 4) for k, v in med.items()},
        "median_cpu_s": {k: round(v, 4) for k, v in med_cpu.items()},
        "ratio_to_python": {k: round(v / base, 2) for k, v in med.items()},
        "cshape_work_s": round(work, 4),
        "cshape_startup_s": round(med[one] - work, 4),
        "cshape_above_floor_s": round(med[one] - work - floor, 4),
        "targets_s": {"grasptool --help": 0.15, one: 0.4},
        "top_imports_of_cshape_ms": imports,
        "bytecode": "compiled before timing (bench_startup.compile_bytecode)",
        "load_1min_start": load_start, "load_1min": os.getloadavg()[0], "cpus": os.cpu_count(),
        "machine_use": use.record(),
    }
    Path(args.out).mkdir(parents=True, exist_ok=True)
    path = Path(args.out) / "startup.json"
    path.write_text(json.dumps(result, indent=2) + "\n")
    for k, v in med.items():
        print(f"{k:36s} {v:7.3f} s wall  {med_cpu[k]:6.3f} s CPU   x{v / base:5.2f} of python -c pass")
    print(f"cshape work {work:.3f} s; start-up and writing {med[one] - work:.3f} s, of which {floor:.3f} s "
          f"are the imports the call needs")
    print("heaviest imports of the cshape call (ms):", ", ".join(f"{r['module']} {r['ms']}" for r in imports[:6]))
    print(f"machine during the timed calls: {describe(result['machine_use'])}")
    print(f"-> {path}")


if __name__ == "__main__":
    main()
