"""`grasptool compare OLD.json NEW.json`: do two grasp files agree within tolerances?

Exit 0 when they agree, 1 with a table of the differences when they drift, 2 on bad input.
Grasps are paired by rank (or, with --any-order, by the cheapest one-to-one matching). A
two-finger grasp turned 180 degrees about its approach axis is the same grasp.
"""

from __future__ import annotations

import math
import re

import click
import lazy_loader as lazy
import numpy as np

from grasptool import io  # lazy package: io.grasps (and its schema check) loads when a file is read
from grasptool.commands.common import top_k_option

optimize = lazy.load("scipy.optimize", suppress_warning=True)  # --any-order's matching only

EXIT_AGREE, EXIT_DRIFT = 0, 1


def parse_angle(text: str) -> float:
    """'5deg', '5°', '5' (degrees) or '0.1rad' -> radians."""
    m = re.fullmatch(r"\s*([0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)\s*(deg|°|rad)?\s*", str(text))
    if not m:
        raise click.BadParameter(f"angle must look like 5deg or 0.1rad, got {text!r}")
    value = float(m.group(1))
    return value if m.group(2) == "rad" else math.radians(value)


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of (..., 4) quaternions in (x, y, z, w) order."""
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack([
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ], axis=-1)


def rotation_angles(q_old: np.ndarray, q_new: np.ndarray) -> np.ndarray:
    """Pairwise angle (radians) between grasp orientations, (M,4) x (K,4) -> (M,K), taking the
    flip of a two-finger grasp about its approach (z) axis as the same grasp."""
    a = np.asarray(q_old, float).reshape(-1, 4)
    b = np.asarray(q_new, float).reshape(-1, 4)
    a = a / np.linalg.norm(a, axis=1, keepdims=True)
    b = b / np.linalg.norm(b, axis=1, keepdims=True)
    flipped = _quat_mul(b, np.array([0.0, 0.0, 1.0, 0.0]))  # b then 180 deg about its own z
    best = np.maximum(np.abs(a @ b.T), np.abs(a @ flipped.T))
    return 2.0 * np.arccos(np.clip(best, 0.0, 1.0))


def compare_docs(old: dict, new: dict, old_grasps, new_grasps, *, pos_tol: float, angle_tol: float,
                 width_tol: float, top: int | None = None, any_order: bool = False) -> dict:
    """Differences between two grasp documents: {'problems': [...], 'rows': [...], 'n': int}."""
    problems = []
    if old["algorithm"] != new["algorithm"]:
        problems.append(f"algorithm differs: {old['algorithm']} vs {new['algorithm']}")
    if old["status"] != new["status"]:
        problems.append(f"status differs: {old['status']} vs {new['status']}")
    if top is not None:
        old_grasps, new_grasps = old_grasps[:top], new_grasps[:top]
    if len(old_grasps) != len(new_grasps):
        problems.append(f"number of grasps differs: {len(old_grasps)} vs {len(new_grasps)}")
    rows = []
    if old_grasps and new_grasps:
        p_old = np.array([g.position for g in old_grasps])
        p_new = np.array([g.position for g in new_grasps])
        w_old = np.array([g.width for g in old_grasps])
        w_new = np.array([g.width for g in new_grasps])
        dpos = np.linalg.norm(p_old[:, None, :] - p_new[None, :, :], axis=2)
        dang = rotation_angles([g.quaternion for g in old_grasps], [g.quaternion for g in new_grasps])
        dwid = np.abs(w_old[:, None] - w_new[None, :])
        if any_order:
            # cost in units of each tolerance, so a match is cheap when all three agree
            cost = dpos / max(pos_tol, 1e-12) + dang / max(angle_tol, 1e-12) + dwid / max(width_tol, 1e-12)
            ia, ib = optimize.linear_sum_assignment(cost)
        else:
            k = min(len(old_grasps), len(new_grasps))
            ia = ib = np.arange(k)
        for i, j in zip(ia, ib):
            ok = dpos[i, j] <= pos_tol and dang[i, j] <= angle_tol and dwid[i, j] <= width_tol
            rows.append({"old_rank": int(i) + 1, "new_rank": int(j) + 1, "position": float(dpos[i, j]),
                         "angle": float(dang[i, j]), "width": float(dwid[i, j]), "ok": bool(ok)})
    return {"problems": problems, "rows": rows, "n": len(rows)}


def _report(diff: dict, old_path, new_path, pos_tol, angle_tol, width_tol, show_all: bool) -> int:
    from rich.console import Console  # here: rich is only for the comparison's table, not --help
    from rich.table import Table

    console = Console(highlight=False)
    bad = [r for r in diff["rows"] if not r["ok"]]
    drift = bool(diff["problems"] or bad)
    for p in diff["problems"]:
        console.print(f"drift: {p}", soft_wrap=True)
    shown = diff["rows"] if show_all else bad
    if shown:
        table = Table(title=None if show_all else "grasps outside tolerance")
        for col in ("old rank", "new rank", "Δposition (mm)", "Δangle (deg)", "Δwidth (mm)", ""):
            table.add_column(col, justify="right")
        for r in shown:
            table.add_row(str(r["old_rank"]), str(r["new_rank"]), _fmt(r["position"] * 1e3, pos_tol * 1e3),
                          _fmt(math.degrees(r["angle"]), math.degrees(angle_tol)),
                          _fmt(r["width"] * 1e3, width_tol * 1e3), "ok" if r["ok"] else "DRIFT")
        console.print(table)
    tol = (f"position {pos_tol * 1e3:g} mm, angle {math.degrees(angle_tol):g} deg, "
           f"width {width_tol * 1e3:g} mm")
    if drift:
        console.print(f"{new_path} drifts from {old_path}: {len(bad)} of {diff['n']} grasp(s) outside ({tol})", soft_wrap=True)
        return EXIT_DRIFT
    console.print(f"{new_path} agrees with {old_path}: {diff['n']} grasp(s) within {tol}", soft_wrap=True)
    return EXIT_AGREE


def _fmt(value: float, tol: float) -> str:
    return f"{value:.3f}" + (" !" if value > tol else "")


@click.command("compare")
@click.argument("old", type=click.Path(dir_okay=True))
@click.argument("new", type=click.Path(dir_okay=True))
@click.option("--pos-tol", type=click.FloatRange(min=0), default=0.005, show_default=True,
              help="Largest position difference (metres).")
@click.option("--angle-tol", default="5deg", show_default=True, callback=lambda ctx, param, v: parse_angle(v),
              help="Largest orientation difference (e.g. 5deg, 0.1rad).")
@click.option("--width-tol", type=click.FloatRange(min=0), default=None,
              help="Largest opening-width difference (metres; default: --pos-tol).")
@top_k_option("top", help="Compare only the K best grasps of each.")
@click.option("--any-order", is_flag=True, help="Pair grasps by best match instead of by rank.")
@click.option("--all", "show_all", is_flag=True, help="List every compared pair, not only the drifting ones.")
def compare(old, new, pos_tol, angle_tol, width_tol, top, any_order, show_all):
    """Compare grasp files OLD.json and NEW.json (exit 0 agree, 1 drift, 2 bad input)."""
    angle = angle_tol  # radians, parsed by the option's callback
    width_tol = pos_tol if width_tol is None else width_tol
    old_doc, old_grasps = io.grasps.read_grasps(old)
    new_doc, new_grasps = io.grasps.read_grasps(new)
    diff = compare_docs(old_doc, new_doc, old_grasps, new_grasps, pos_tol=pos_tol, angle_tol=angle,
                        width_tol=width_tol, top=top, any_order=any_order)
    return _report(diff, old, new, pos_tol, angle, width_tol, show_all)
