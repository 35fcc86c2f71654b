"""Mutation fuzzing of every reader: clouds (PCD ascii / binary / binary_compressed, PLY ascii /
binary, NPY, MCAP with Foxglove or ROS 2 clouds) and every config YAML under configs/.

Each case is a valid seed file mutated by a seeded random choice of byte-level mutations (bit
flips, interesting bytes, cuts, duplicated or spliced chunks, truncation) and structure-aware
ones (a header number replaced by 0, -1, 2**31, 1e308, nan...; header lines dropped,
duplicated or swapped; YAML values replaced by other types; PointCloud2 fields and sizes
changed before encoding). A reader passes a case when it returns a sane Cloud (or config) or
raises the tool's own error with a one-line message; anything else is a crash. Case `i` of a
format is the same bytes on every run (its seed is derived from the format, `i` and --seed).

    python tests/fuzzing.py --per-format 10000          # `make fuzz`: every format, summary JSON
    python tests/fuzzing.py --replay pcd_binary 1234    # one case again, with its traceback

Hangs (no answer in 10 s) and peak memory are watched from a parent process; each format runs
in its own child process with an address-space limit. Crashing inputs are saved (--save) so
they can become regression files under tests/data/bad/.
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import functools
import hashlib
import io
import json
import os
import random
import resource
import signal
import sys
import tempfile
import time
import traceback
import warnings
from pathlib import Path

import numpy as np

TESTS = Path(__file__).resolve().parent
ROOT = TESTS.parent
CONFIGS = ROOT / "configs"
CASE_TIMEOUT_S = 10
MEMORY_LIMIT = 3 * 2**30  # address space of a fuzzing child (the readers must fail cleanly inside it)

INTERESTING_NUMBERS = ["0", "-1", "1", "2", "3", "7", "255", "256", "65535", "2147483647", "2147483648",
                       "4294967295", "4294967296", "9223372036854775807", "18446744073709551616", "-2147483649",
                       "1e308", "-1e308", "1e-320", "nan", "inf", "-inf", "0.5", "1000000000000", "00", "0x10", ""]
INTERESTING_BYTES = [0x00, 0xFF, 0x7F, 0x80, 0x0A, 0x20, 0x2D, 0x30, 0x39, 0x65]
YAML_VALUES = ["null", "[]", "{}", "[1, 2, 3]", "{a: 1}", "''", "'text'", "-1", "0", "1e308", ".nan", ".inf",
               "true", "2147483648", "[[1], [2]]", "!!binary aGVsbG8=", "&a [*a]", "*nope", "{x: {y: {z: 1}}}"]


# ---- seeds ----------------------------------------------------------------------------------------

def _cloud(n: int = 40, seed: int = 0):
    from grasptool.cloud import Cloud

    rng = np.random.default_rng(seed)
    pts = rng.uniform(-0.1, 0.1, (n, 3)) + [0, 0, 0.6]
    nrm = rng.normal(size=(n, 3))
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    return Cloud(pts, normals=nrm, colors=rng.uniform(0, 1, (n, 3)), viewpoint=[0.1, 0.2, 0.3])


def _write(writer, suffix: str, *args) -> bytes:
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / f"seed{suffix}"
        writer(path, *args)
        return path.read_bytes()


def _mcap_foxglove() -> bytes:
    from grasptool.io.mcaplog import McapLog

    c = _cloud()
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "seed.mcap"
        with McapLog(path) as log:
            log.cloud("/cloud", c.points, colors=c.colors, frame="camera", t=0.0)
        return path.read_bytes()


def _mcap_ros2(msg: dict | None = None) -> bytes:
    sys.path.insert(0, str(TESTS))
    from test_io_mcap import POINTCLOUD2, TFMESSAGE, _pc2, _tf  # noqa: F401 - the test's own writers
    from mcap_ros2.writer import Writer

    buf = io.BytesIO()
    w = Writer(buf)
    cloud = w.register_msgdef("sensor_msgs/msg/PointCloud2", POINTCLOUD2)
    tf = w.register_msgdef("tf2_msgs/msg/TFMessage", TFMESSAGE)
    w.write_message("/tf", tf, _tf("world", "camera_optical", (0.1, 0.2, 0.3)), log_time=0, publish_time=0)
    c = _cloud()
    w.write_message("/points", cloud, msg or _pc2(c.points, c.colors), log_time=1, publish_time=1)
    w.finish()
    return buf.getvalue()


@functools.lru_cache(maxsize=1)
def cloud_seeds() -> dict[str, tuple[list[bytes], str]]:
    """format -> (valid seed files, suffix)."""
    from grasptool.io.pcd import write_pcd
    from grasptool.io.ply import write_ply

    c, small = _cloud(), _cloud(5, seed=1)
    npy = []
    for arr in (c.points, np.hstack([c.points, c.normals]), c.points.astype(np.float32)):
        b = io.BytesIO()
        np.save(b, arr)
        npy.append(b.getvalue())
    rec = np.zeros(len(c), dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("red", "u1"), ("green", "u1"),
                                  ("blue", "u1")])
    rec["x"], rec["y"], rec["z"] = c.points.T
    b = io.BytesIO()
    np.save(b, rec)
    npy.append(b.getvalue())
    seeds = {f"pcd_{enc}": ([_write(write_pcd, ".pcd", x, enc) for x in (c, small)], ".pcd")
             for enc in ("ascii", "binary", "binary_compressed")}
    seeds["ply_ascii"] = ([_write(write_ply, ".ply", x, "ascii") for x in (c, small)], ".ply")
    seeds["ply_binary"] = ([_write(write_ply, ".ply", c, enc) for enc in ("binary_little_endian", "binary_big_endian")],
                           ".ply")
    seeds["npy"] = (npy, ".npy")
    seeds["mcap_foxglove"] = ([_mcap_foxglove()], ".mcap")
    seeds["mcap_ros2"] = ([_mcap_ros2()], ".mcap")
    return seeds


@functools.lru_cache(maxsize=1)
def config_loaders() -> dict[str, callable]:
    """configs/<kind>/ -> the function that reads such a file (what the tool calls)."""
    from grasptool.config import load_model

    def algorithm(name):
        def load(path):
            import importlib

            if name == "segment":
                from grasptool.perception.segment import SegmentConfig

                return load_model(SegmentConfig, path)
            mod = {"cshape": "cshape.config", "random": "baseline"}.get(name, name)
            return importlib.import_module(f"grasptool.grasping.{mod}").load_config(path)
        return load

    def kind(module, fn):
        def load(path):
            import importlib

            return getattr(importlib.import_module(module), fn)(path)
        return load

    def corpus(path):
        from grasptool.corpus.build import CorpusConfig

        return load_model(CorpusConfig, path)

    def eval_study(path):
        from grasptool.reports.eval_sensitivity import StudyConfig

        return load_model(StudyConfig, path)

    loaders = {f"algorithms/{p.stem}": algorithm(p.stem) for p in (CONFIGS / "algorithms").glob("*.yaml")}
    loaders.update({"grippers": kind("grasptool.grasp_types", "load_gripper"),
                    "cameras": kind("grasptool.perception.scan", "load_camera"),
                    "scenes": kind("grasptool.planning.scene", "load_scene"),
                    "robots": kind("grasptool.robots.robot", "load_robot"),
                    "benchmarks": kind("grasptool.planning.benchmark", "load_study"),
                    "sim/protocol": kind("grasptool.sim.protocol", "load_protocol"),
                    "sim/object": kind("grasptool.sim.protocol", "load_object_physics"),
                    "benchmarks/reference": kind("grasptool.config", "read_yaml"),  # the papers' tables: data
                    "corpus": corpus, "eval": eval_study})
    return loaders


def loader_for(path: Path, loaders: dict):
    rel = path.relative_to(CONFIGS)
    for key in (str(rel.with_suffix("")), str(rel.parent), rel.stem):
        if key in loaders:
            return loaders[key]
    return None


def yaml_seeds() -> list[Path]:
    return sorted(CONFIGS.rglob("*.yaml"))


# ---- mutations ------------------------------------------------------------------------------------

def _header_split(data: bytes) -> int:
    """End of a text header (PCD DATA line, PLY end_header, whole file for YAML)."""
    for marker in (b"end_header\n", b"end_header\r\n"):
        k = data.find(marker)
        if k >= 0:
            return k + len(marker)
    k = data.find(b"\nDATA ")
    if k >= 0:
        e = data.find(b"\n", k + 1)
        return len(data) if e < 0 else e + 1
    return len(data)


def mutate_text_lines(text: bytes, rng: random.Random, yaml: bool = False) -> bytes:
    lines = text.split(b"\n")
    for _ in range(rng.randint(1, 3)):
        if not lines:
            break
        k = rng.randrange(len(lines))
        op = rng.random()
        words = lines[k].split(b" ")
        if op < 0.45 and words:  # a number or word replaced
            w = rng.randrange(len(words))
            if yaml and b":" in lines[k] and rng.random() < 0.6:
                key = lines[k].split(b":", 1)[0]
                lines[k] = key + b": " + rng.choice(YAML_VALUES).encode()
            else:
                words[w] = rng.choice(INTERESTING_NUMBERS + ["x", "y", "z", "rgb", "F", "U", "I", "8", "binary",
                                                             "ascii", "vertex", "float", "uchar", "list"]).encode()
                lines[k] = b" ".join(words)
        elif op < 0.6:
            del lines[k]
        elif op < 0.75:
            lines.insert(k, lines[rng.randrange(len(lines))])
        elif op < 0.9:
            j = rng.randrange(len(lines))
            lines[k], lines[j] = lines[j], lines[k]
        else:
            lines[k] = lines[k] + b" " + rng.choice(INTERESTING_NUMBERS).encode()
    return b"\n".join(lines)


def mutate_bytes(data: bytes, rng: random.Random, other: bytes | None = None) -> bytes:
    b = bytearray(data)
    for _ in range(rng.randint(1, 4)):
        if not b:
            b = bytearray(rng.randbytes(rng.randint(1, 64)))
            continue
        op = rng.random()
        k = rng.randrange(len(b))
        if op < 0.3:
            for _ in range(rng.randint(1, 8)):
                j = rng.randrange(len(b))
                b[j] ^= 1 << rng.randrange(8)
        elif op < 0.45:
            b[k] = rng.choice(INTERESTING_BYTES)
        elif op < 0.55:  # a 32-bit little- or big-endian size field set to an extreme
            v = rng.choice([0, 1, 0x7FFFFFFF, 0xFFFFFFFF, 0x80000000, len(b), len(b) * 1000])
            b[k:k + 4] = v.to_bytes(4, rng.choice(["little", "big"]))
        elif op < 0.7:
            del b[k:k + rng.randint(1, max(1, len(b) // 8))]
        elif op < 0.8:
            j = rng.randrange(len(b))
            b[k:k] = b[j:j + rng.randint(1, 256)]
        elif op < 0.9:
            del b[rng.randrange(len(b) + 1):]
        elif other:
            j = rng.randrange(len(other))
            b[k:] = other[j:j + rng.randint(1, len(other))]
        else:
            b[k:k] = rng.randbytes(rng.randint(1, 32))
    return bytes(b)


def _ros2_structural(rng: random.Random) -> bytes:
    """A PointCloud2 whose layout fields lie (offsets, datatypes, counts, steps, sizes)."""
    sys.path.insert(0, str(TESTS))
    from test_io_mcap import _pc2

    c = _cloud(rng.randint(1, 40), seed=rng.randrange(1000))  # no points: the data cut to nothing below
    msg = _pc2(c.points, c.colors)
    ints = [0, 1, 2, 3, 4, 8, 12, 16, 255, 2**16, 2**31 - 1, 2**32 - 1]
    for _ in range(rng.randint(1, 3)):
        op = rng.randrange(7)
        if op == 0 and msg["fields"]:
            f = rng.choice(msg["fields"])
            f[rng.choice(["offset", "datatype", "count"])] = rng.choice(ints) % (256 if rng.random() < 0.5 else 2**32)
            f["datatype"] %= 256
        elif op == 1:
            msg[rng.choice(["point_step", "row_step", "height", "width"])] = rng.choice(ints)
        elif op == 2:
            msg["data"] = msg["data"][: rng.randrange(len(msg["data"]) + 1)]
        elif op == 3:
            msg["is_bigendian"] = not msg["is_bigendian"]
        elif op == 4 and msg["fields"]:
            msg["fields"].pop(rng.randrange(len(msg["fields"])))
        elif op == 5 and msg["fields"]:
            rng.choice(msg["fields"])["name"] = rng.choice(["x", "y", "z", "rgb", "rgba", "", "normal_x", "xx"])
        else:
            msg["header"]["frame_id"] = rng.choice(["", "/", "a" * 300, "world", "camera_optical"])
    try:
        return _mcap_ros2(msg)
    except Exception:  # noqa: BLE001 - the writer refuses some values: a byte mutation instead
        return mutate_bytes(_mcap_ros2(), rng)


def case_rng(fmt: str, i: int, seed: int) -> random.Random:
    h = hashlib.sha256(f"{seed}:{fmt}:{i}".encode()).digest()
    return random.Random(int.from_bytes(h[:8], "little"))


def make_cloud_case(fmt: str, i: int, seed: int, seeds: dict) -> tuple[bytes, str]:
    files, suffix = seeds[fmt]
    rng = case_rng(fmt, i, seed)
    if fmt == "mcap_ros2" and rng.random() < 0.35:
        return _ros2_structural(rng), suffix
    base = rng.choice(files)
    other = rng.choice(files)
    cut = _header_split(base)
    textual = fmt.startswith(("pcd", "ply"))
    r = rng.random()
    if textual and r < 0.45:
        data = mutate_text_lines(base[:cut], rng) + base[cut:]
    elif textual and r < 0.6 and cut < len(base):
        data = base[:cut] + mutate_bytes(base[cut:], rng, other[_header_split(other):])
    elif fmt.startswith("pcd_ascii") or fmt == "ply_ascii":
        data = mutate_text_lines(base, rng) if r < 0.8 else mutate_bytes(base, rng, other)
    else:
        data = mutate_bytes(base, rng, other)
    if rng.random() < 0.1:
        data = mutate_bytes(data, rng, other)
    return data, suffix


def make_yaml_case(i: int, seed: int, files: list[Path]) -> tuple[bytes, Path]:
    rng = case_rng("yaml", i, seed)
    src = files[i % len(files)]
    base = src.read_bytes()
    data = mutate_text_lines(base, rng, yaml=True) if rng.random() < 0.7 else mutate_bytes(base, rng)
    return data, src


# ---- running one case ----------------------------------------------------------------------------

class Hang(BaseException):
    pass


def _on_alarm(signum, frame):
    raise Hang()


def check_cloud(path: Path) -> str | None:
    """None when the reader behaved; else a one-line description of the defect."""
    from grasptool.errors import GraspToolError
    from grasptool.io.clouds import read_cloud

    try:
        cloud = read_cloud(path)
    except GraspToolError as exc:
        msg = str(exc)
        if "\n" in msg.strip():
            return f"multi-line error message: {msg[:200]!r}"
        if str(path) not in msg:
            return f"error message does not name the file: {msg[:200]!r}"
        return None
    pts = cloud.points
    if pts.ndim != 2 or pts.shape[1] != 3 or not len(pts) or not np.isfinite(pts).all():
        return f"reader returned a bad cloud: shape {pts.shape}"
    for name in ("normals", "colors"):
        arr = getattr(cloud, name)
        if arr is not None and arr.shape != pts.shape:
            return f"reader returned {name} of shape {arr.shape} for {pts.shape} points"
    return None


def check_config(path: Path, loader) -> str | None:
    from grasptool.errors import GraspToolError

    try:
        loader(path)
    except GraspToolError as exc:
        msg = str(exc)
        if "\n" in msg.strip():
            return f"multi-line error message: {msg[:200]!r}"
        return None
    return None


def run_case(kind: str, data: bytes, suffix: str, workdir: Path, loader=None) -> str | None:
    """Write the case and read it with a CASE_TIMEOUT_S alarm: None, 'hang', or the defect
    ('crash: <exception>' for anything that is not the tool's own error)."""
    path = workdir / f"case{suffix}"
    path.write_bytes(data)
    old = signal.signal(signal.SIGALRM, _on_alarm)
    signal.setitimer(signal.ITIMER_REAL, CASE_TIMEOUT_S)
    noise = io.StringIO()
    try:
        with contextlib.redirect_stderr(noise), contextlib.redirect_stdout(noise), \
                warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")  # recorded, also under pytest (which would capture them)
            defect = check_config(path, loader) if kind == "yaml" else check_cloud(path)
        for w in caught:
            noise.write(f"{Path(w.filename).name}:{w.lineno}: {w.category.__name__}: {w.message}\n")
        if defect is None and noise.getvalue().strip():  # a reader must not talk past its one error line
            defect = f"printed to stdout/stderr: {noise.getvalue().strip()[:160]!r}"
        return defect
    except Hang:
        return "hang"
    except Exception as exc:  # noqa: BLE001 - what we are looking for
        first = (str(exc).splitlines() or [""])[0][:160]
        where = traceback.extract_tb(exc.__traceback__)[-1]
        return f"crash: {exc.__class__.__name__}: {first} ({Path(where.filename).name}:{where.lineno})"
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def iter_cases(fmt: str, start: int, stop: int, seed: int):
    """(index, bytes, suffix, loader, source) for the cases [start, stop) of a format."""
    if fmt == "yaml":
        files, loaders = yaml_seeds(), config_loaders()
        for i in range(start, stop):
            data, src = make_yaml_case(i, seed, files)
            yield i, data, ".yaml", loader_for(src, loaders), src.relative_to(ROOT)
    else:
        seeds = cloud_seeds()
        for i in range(start, stop):
            data, suffix = make_cloud_case(fmt, i, seed, seeds)
            yield i, data, suffix, None, fmt


CLOUD_FORMATS = ("pcd_ascii", "pcd_binary", "pcd_binary_compressed", "ply_ascii", "ply_binary", "npy",
                 "mcap_foxglove", "mcap_ros2")
FORMATS = CLOUD_FORMATS + ("yaml",)


# ---- the driver (`make fuzz`) ------------------------------------------------------------------------

def _child(fmt, start, stop, seed, counter, crash_log):
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))
    with tempfile.TemporaryDirectory(prefix="fuzz-") as d:
        for i, data, suffix, loader, src in iter_cases(fmt, start, stop, seed):
            counter.value = i
            defect = run_case("yaml" if fmt == "yaml" else "cloud", data, suffix, Path(d), loader)
            if defect:
                with open(crash_log, "a") as fh:
                    fh.write(json.dumps({"format": fmt, "index": i, "source": str(src), "defect": defect}) + "\n")
    counter.value = stop
    os._exit(0)


def fuzz_format(fmt: str, n: int, seed: int, crash_log: Path, hang_s: float = CASE_TIMEOUT_S + 5) -> dict:
    """Run n cases of a format in child processes; a child that stops answering is killed and
    the case it was on is counted as a hang, the rest continue in a fresh child."""
    import multiprocessing as mp

    ctx = mp.get_context("fork")
    start, hangs, deaths, peak_kb = 0, [], [], 0
    t0 = time.monotonic()
    while start < n:
        counter = ctx.Value("q", start - 1)
        proc = ctx.Process(target=_child, args=(fmt, start, n, seed, counter, str(crash_log)))
        proc.start()
        last, seen = counter.value, time.monotonic()
        while proc.is_alive():
            proc.join(0.5)
            if counter.value != last:
                last, seen = counter.value, time.monotonic()
            elif time.monotonic() - seen > hang_s:
                proc.kill()
                proc.join()
                hangs.append(last)
                break
        usage = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
        peak_kb = max(peak_kb, usage)
        if counter.value >= n:
            break
        if proc.exitcode not in (0, None) and (not hangs or hangs[-1] != counter.value):
            deaths.append({"index": int(counter.value), "exit": proc.exitcode})
        start = int(counter.value) + 1
    defects = []
    if crash_log.exists():
        defects = [json.loads(ln) for ln in crash_log.read_text().splitlines() if ln.strip()]
        defects = [d for d in defects if d["format"] == fmt]
    kinds = collections.Counter(defect_kind(d["defect"]) for d in defects)
    return {"format": fmt, "cases": n, "defects": len(defects), "by_kind": dict(kinds), "hangs": len(hangs),
            "hang_cases": hangs,
            "child_deaths": deaths, "peak_rss_mb_any_child": round(peak_kb / 1024, 1),
            "time_s": round(time.monotonic() - t0, 1), "examples": defects[:20]}


def defect_kind(defect: str) -> str:
    """crash (an exception that is not the tool's error), hang, message (multi-line or not naming
    the file), noise (something printed besides the error), bad_cloud (a reader returned garbage)."""
    if defect.startswith("crash"):
        return "crash"
    if defect == "hang":
        return "hang"
    if defect.startswith("printed"):
        return "noise"
    if defect.startswith("reader returned"):
        return "bad_cloud"
    return "message"


def save_case(fmt: str, i: int, seed: int, out: Path) -> Path:
    (data, suffix, src) = next((d, s, src) for _, d, s, _, src in iter_cases(fmt, i, i + 1, seed))
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"fuzz_{fmt}_{seed}_{i}{suffix}"
    path.write_bytes(data)
    return path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--per-format", type=int, default=10_000)
    ap.add_argument("--formats", default=",".join(FORMATS))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "fuzz" / "summary.json")
    ap.add_argument("--save", type=Path, default=None, help="write each defective case into this folder")
    ap.add_argument("--replay", nargs=2, metavar=("FORMAT", "INDEX"), help="run one case in this process")
    args = ap.parse_args(argv)
    if args.replay:
        fmt, i = args.replay[0], int(args.replay[1])
        for _, data, suffix, loader, src in iter_cases(fmt, i, i + 1, args.seed):
            with tempfile.TemporaryDirectory() as d:
                path = Path(d) / f"case{suffix}"
                path.write_bytes(data)
                print(f"{fmt} case {i} from {src}: {len(data)} bytes")
                if fmt == "yaml":
                    print(check_config(path, loader))
                else:
                    print(check_cloud(path))
        return 0
    args.out.parent.mkdir(parents=True, exist_ok=True)
    crash_log = args.out.with_suffix(".defects.jsonl")
    crash_log.unlink(missing_ok=True)
    results = []
    for fmt in args.formats.split(","):
        r = fuzz_format(fmt, args.per_format, args.seed, crash_log)
        results.append(r)
        print(f"{fmt:24s} {r['cases']:6d} cases  {r['defects']:4d} defects {r['by_kind']}  {r['hangs']} hangs  "
              f"peak {r['peak_rss_mb_any_child']} MB  {r['time_s']} s", flush=True)
        if args.save:
            for ex in r["examples"]:
                save_case(fmt, ex["index"], args.seed, args.save)
    summary = {"seed": args.seed, "per_format": args.per_format, "case_timeout_s": CASE_TIMEOUT_S,
               "memory_limit_mb": MEMORY_LIMIT // 2**20,
               "total_cases": sum(r["cases"] for r in results), "total_defects": sum(r["defects"] for r in results),
               "total_hangs": sum(r["hangs"] for r in results), "formats": results}
    args.out.write_text(json.dumps(summary, indent=2) + "\n")
    print(f"total {summary['total_cases']} cases, {summary['total_defects']} defects, {summary['total_hangs']} hangs "
          f"-> {args.out}")
    serious = sum(n for r in results for kind, n in r["by_kind"].items() if kind != "noise") + summary["total_hangs"]
    summary["serious"] = serious  # noise (a printed warning) is counted, not failed
    args.out.write_text(json.dumps(summary, indent=2) + "\n")
    return 1 if serious else 0


if __name__ == "__main__":
    sys.exit(main())
