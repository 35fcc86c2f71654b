"""A strip of robot poses along a planned motion, with the scene's obstacles (matplotlib, Agg).

Reads a trajectory JSON of `plan-motion` (schema grasptool.trajectory/1): the robot is drawn
as its URDF collision primitives (cylinders, boxes, spheres) through the robot's own forward
kinematics at evenly spaced times of the time-parametrised path; the tool path runs through
every panel so each pose reads in context.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

from grasptool.pictures.draw import FACES, VIEWS, _equal_aspect  # noqa: E402
from grasptool.planning.planners import time_parametrize  # noqa: E402
from grasptool.planning.pybullet_check import densify  # noqa: E402
from grasptool.robots.robot import pose_to_matrix  # noqa: E402

ROBOT_COLOUR = (0.95, 0.55, 0.1, 0.9)
SIDES = 16  # polygon sides of a drawn cylinder


def _box_faces(m: np.ndarray, size) -> list[np.ndarray]:
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float) / 2
    c = (signs * np.asarray(size, float)) @ m[:3, :3].T + m[:3, 3]
    return [c[list(f)] for f in FACES]


def _cylinder_faces(m: np.ndarray, radius: float, length: float) -> list[np.ndarray]:
    a = np.linspace(0, 2 * np.pi, SIDES, endpoint=False)
    ring = np.column_stack([radius * np.cos(a), radius * np.sin(a), np.zeros(SIDES)])
    bottom = (ring - [0, 0, length / 2]) @ m[:3, :3].T + m[:3, 3]
    top = (ring + [0, 0, length / 2]) @ m[:3, :3].T + m[:3, 3]
    nxt = np.roll(np.arange(SIDES), -1)
    sides = np.stack([bottom, bottom[nxt], top[nxt], top], axis=1)
    # caps as fans of (degenerate) quads: every face has 4 corners, as matplotlib pads mixed
    # sizes with unset values that overflow in its projection
    caps = [np.stack([np.repeat(c.mean(0)[None], SIDES, 0), c, c[nxt], c[nxt]], axis=1) for c in (bottom, top)]
    return list(sides) + list(caps[0]) + list(caps[1])


def _sphere_faces(centre, radius: float) -> list[np.ndarray]:
    # a coarse UV sphere: enough to read as a ball at strip size
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 9), np.linspace(0, np.pi, 6))
    x = centre[0] + radius * np.cos(u) * np.sin(v)
    y = centre[1] + radius * np.sin(u) * np.sin(v)
    z = centre[2] + radius * np.cos(v)
    faces = []
    for i in range(v.shape[0] - 1):
        for j in range(u.shape[1] - 1):
            faces.append(np.array([[x[i, j], y[i, j], z[i, j]], [x[i, j + 1], y[i, j + 1], z[i, j + 1]],
                                   [x[i + 1, j + 1], y[i + 1, j + 1], z[i + 1, j + 1]], [x[i + 1, j], y[i + 1, j], z[i + 1, j]]]))
    return faces


def obstacle_faces(scene) -> list[tuple[list[np.ndarray], tuple]]:
    out = []
    for o in scene.obstacles:
        m = o.matrix
        if o.type == "box":
            faces = _box_faces(m, o.size)
        elif o.type == "cylinder":
            faces = _cylinder_faces(m, o.radius, o.length)
        else:
            faces = _sphere_faces(m[:3, 3], o.radius)
        out.append((faces, tuple(o.color)))
    return out


def robot_faces(robot, q, base: np.ndarray) -> list[np.ndarray]:
    """The robot's URDF collision primitives at joint values q, via its forward kinematics."""
    faces = []
    for m, p in robot.posed_primitives(q, base):
        if p.kind == "cylinder":
            faces += _cylinder_faces(m, p.size[0], p.size[1])
        elif p.kind == "box":
            faces += _box_faces(m, p.size)
        else:
            faces += _sphere_faces(m[:3, 3], p.size[0])
    return faces


def pick_poses(doc: dict, robot, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """n joint vectors at even times along the (densified, time-parametrised) path, their times,
    and the whole densified path."""
    wp = np.asarray(doc.get("waypoints") or [], float).reshape(-1, robot.dof)
    if not len(wp):
        start = doc.get("start")
        wp = np.asarray([start], float) if start is not None else robot.home[None]
    dense = densify(wp, 0.02)
    times = time_parametrize(dense, robot.model.velocity, doc.get("velocity_scale", 0.5))
    want = np.linspace(times[0], times[-1], max(1, n)) if len(dense) > 1 else times[:1]
    idx = np.unique(np.searchsorted(times, want - 1e-9).clip(0, len(dense) - 1))
    return dense[idx], times[idx], dense


def draw_trajectory(path, doc: dict, robot, scene, n_poses: int = 5, view: str = "iso", panel_px: int = 360,
                    title: str = "") -> dict:
    """Write the strip PNG; returns {"times": drawn times, "size": (w, h)}."""
    base = pose_to_matrix(doc.get("base") or [0, 0, 0, 0, 0, 0, 1])
    qs, times, dense = pick_poses(doc, robot, n_poses)
    tool_path = np.array([robot.tool_pose(q, base)[:3, 3] for q in dense])
    obstacles = obstacle_faces(scene)
    robots = [robot_faces(robot, q, base) for q in qs]
    # frame the robot and its path (a large table would shrink the arm to a few pixels); the
    # obstacles are clipped to each panel
    extent = np.vstack([np.vstack(r) for r in robots] + [tool_path])
    lo, hi = extent.min(0), extent.max(0)
    extent = np.vstack([lo - 0.1 * (hi - lo), hi + 0.1 * (hi - lo)])
    fig = plt.figure(figsize=(panel_px * len(qs) / 100, panel_px * 1.1 / 100), dpi=100)
    elev, azim = VIEWS[view]
    for k, (q, t, faces) in enumerate(zip(qs, times, robots)):
        ax = fig.add_subplot(1, len(qs), k + 1, projection="3d")
        # frame first, then draw with autoscaling off: the limits stay the robot's box
        _equal_aspect(ax, extent)
        ax.set_box_aspect((1, 1, 1), zoom=1.5)  # the axes are off: use the panel's margins
        ax.set_proj_type("ortho")  # obstacles reach past the framed box: no perspective blow-up
        ax.view_init(elev=elev, azim=azim)
        ax.set_axis_off()
        ax.set_autoscale_on(False)
        for ofaces, col in obstacles:
            ax.add_collection3d(Poly3DCollection(ofaces, facecolor=col[:3], alpha=0.45 * col[3],
                                                 edgecolor=(0, 0, 0, 0.15), linewidths=0.3), autolim=False)
        ax.add_collection3d(Poly3DCollection(faces, facecolor=ROBOT_COLOUR, edgecolor=(0.3, 0.15, 0, 0.5),
                                             linewidths=0.3), autolim=False)
        ax.plot(tool_path[:, 0], tool_path[:, 1], tool_path[:, 2], color="tab:blue", lw=1.2, scalex=False,
                scaley=False)
        tip = robot.tool_pose(q, base)[:3, 3]
        ax.scatter([tip[0]], [tip[1]], [tip[2]], color="tab:blue", s=12, depthshade=False)
        name = "start · " if k == 0 else "goal · " if k == len(qs) - 1 and k else ""
        ax.set_title(f"{name}t = {t:.2f} s", fontsize=9)
    fig.text(0.5, 0.015, title or f"{doc.get('robot')} · {doc.get('scene')} · {doc.get('planner')} · {doc.get('status')}",
             ha="center", va="bottom", fontsize=10)
    fig.subplots_adjust(left=0, right=1, bottom=0.07, top=0.92, wspace=0)
    fig.canvas.draw()
    size = fig.canvas.get_width_height()
    fig.savefig(path, dpi=100, format="png")
    plt.close(fig)
    return {"times": times, "size": size}
