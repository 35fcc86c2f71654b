"""Draw a scene (obstacles and each robot's start and goal) as a PNG with matplotlib (headless).
`python -m grasptool.planning.draw configs/scenes/*.yaml -o docs/planning` redraws the docs."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from grasptool.io.atomic import atomic_path
from grasptool.planning.checker import make_checker
from grasptool.planning.planners import resolve_states
from grasptool.planning.scene import load_scene
from grasptool.robots.robot import load_robot, pose_to_matrix

_CUBE = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
_EDGES = [(a, b) for a in range(8) for b in range(a + 1, 8) if np.sum(_CUBE[a] != _CUBE[b]) == 1]


def _box_edges(m, half):
    pts = (_CUBE * half) @ m[:3, :3].T + m[:3, 3]
    return [pts[[a, b]] for a, b in _EDGES]


def _cylinder_edges(m, r, length, n=16):
    th = np.linspace(0, 2 * np.pi, n + 1)
    out = []
    for z in (-length / 2, length / 2):
        ring = np.column_stack([r * np.cos(th), r * np.sin(th), np.full_like(th, z)]) @ m[:3, :3].T + m[:3, 3]
        out.append(ring)
    for k in range(0, n, 4):
        seg = np.array([[r * np.cos(th[k]), r * np.sin(th[k]), -length / 2], [r * np.cos(th[k]), r * np.sin(th[k]), length / 2]])
        out.append(seg @ m[:3, :3].T + m[:3, 3])
    return out


def draw_scene(scene, path, robots=None, seed: int = 0) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt


    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(111, projection="3d")
    for o in scene.obstacles:
        m = o.matrix
        if o.type == "box":
            lines = _box_edges(m, np.asarray(o.size) / 2)
        elif o.type == "cylinder":
            lines = _cylinder_edges(m, o.radius, o.length)
        else:
            lines = _cylinder_edges(m, o.radius, 2 * o.radius)
        for seg in lines:
            ax.plot(*seg.T, color=o.color[:3], lw=0.8)
    colors = {"start": "tab:green", "goal": "tab:blue"}
    for name in robots or list(scene.problems):
        robot = load_robot(name)
        pr = scene.problem(name)
        base = pose_to_matrix(pr.base)
        chk = make_checker(robot, scene, base=base, constraint=pr.constraint)
        try:
            start = resolve_states(robot, pr.start, chk, base=base, seed=seed, max_solutions=1, what="start")[0]
            goal = resolve_states(robot, pr.goal, chk, base=base, seed=seed + 1, reference=start, max_solutions=1,
                                  what="goal")[0]
        except Exception as exc:  # draw what there is; say why a state is missing
            ax.text2D(0.02, 0.02, f"{name}: {exc}", transform=ax.transAxes, fontsize=7)
            continue
        for label, q in (("start", start), ("goal", goal)):
            pts = chk.sphere_centers(q)
            ax.scatter(*pts.T, s=6, color=colors[label], alpha=0.6, label=f"{name} {label}")
            frames = robot.forward(q, base)
            ax.plot(*frames[:, :3, 3].T, color=colors[label], lw=1.5)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_box_aspect((1, 1, 0.6))
    ax.set_xlim(-0.8, 0.9)
    ax.set_ylim(-0.85, 0.85)
    ax.set_zlim(-0.05, 1.0)
    ax.view_init(elev=28, azim=-135)
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title(f"{scene.name}: {scene.description}", fontsize=8)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=90)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("scenes", nargs="+")
    ap.add_argument("-o", "--out", default="docs/planning")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for s in args.scenes:
        scene = load_scene(s)
        draw_scene(scene, out / f"{scene.name}.png")
        print(out / f"{scene.name}.png")


if __name__ == "__main__":  # pragma: no cover
    main()
