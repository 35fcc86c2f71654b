"""Static pictures of grasps on their cloud (matplotlib, headless Agg).

The gripper is drawn as its real outline: the palm and finger boxes of `Grasp.gripper_boxes`,
opened to the grasp's width, coloured by score. Intermediate features an algorithm puts in its
JSON under `extra.features` ({name: {"type": "points"|"polyline"|"polygon", "data": [[x,y,z],...]}})
are drawn too.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection  # noqa: E402

from grasptool.grasping.types import Box, Grasp, Gripper  # noqa: E402

VIEWS = {"iso": (25.0, -60.0), "top": (90.0, -90.0), "front": (0.0, -90.0)}
# the 6 faces of a box as corner indices of Box.corners() (sign order x, y, z)
FACES = [(0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5)]
MAX_CLOUD_POINTS = 20000


def box_faces(box: Box) -> list[np.ndarray]:
    c = box.corners()
    return [c[list(f)] for f in FACES]


def _equal_aspect(ax, pts: np.ndarray) -> None:
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre, half = (lo + hi) / 2, max(float((hi - lo).max()) / 2, 1e-3)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1))


def draw_grasps(path, grasps: list[Grasp], gripper: Gripper, cloud_points: np.ndarray | None = None,
                cloud_colors: np.ndarray | None = None, features: dict | None = None, view: str = "iso",
                title: str = "", size_px: int = 900) -> None:
    """Write a PNG of the cloud with the gripper at each grasp (best drawn last, on top)."""
    fig = plt.figure(figsize=(size_px / 100, size_px / 100), dpi=100)
    ax = fig.add_subplot(projection="3d")
    extent = []
    if cloud_points is not None and len(cloud_points):
        pts = np.asarray(cloud_points, float)
        cols = cloud_colors
        if len(pts) > MAX_CLOUD_POINTS:  # an even stride keeps the picture deterministic
            step = int(np.ceil(len(pts) / MAX_CLOUD_POINTS))
            pts = pts[::step]
            cols = None if cols is None else np.asarray(cols)[::step]
        ax.scatter(pts[:, 0], pts[:, 1], pts[:, 2], s=1.5, c=cols if cols is not None else "0.45",
                   depthshade=False, linewidths=0)
        extent.append(pts)
    for name, feat in (features or {}).items():
        data = np.asarray(feat.get("data", []), float).reshape(-1, 3)
        if not len(data):
            continue
        kind = feat.get("type", "points")
        if kind == "points":
            ax.scatter(data[:, 0], data[:, 1], data[:, 2], s=8, label=name, depthshade=False)
        else:
            if kind == "polygon":
                data = np.vstack([data, data[:1]])
            ax.plot(data[:, 0], data[:, 1], data[:, 2], lw=1.5, label=name)
        extent.append(data)
    cmap = plt.get_cmap("viridis")
    scores = np.array([g.score for g in grasps]) if grasps else np.zeros(0)
    lo, hi = (scores.min(), scores.max()) if len(scores) else (0.0, 1.0)
    for rank in range(len(grasps) - 1, -1, -1):
        g = grasps[rank]
        level = 1.0 if hi == lo else (g.score - lo) / (hi - lo)
        colour = cmap(0.25 + 0.75 * level)
        boxes = g.gripper_boxes(gripper, opening=min(max(g.width, gripper.min_opening), gripper.max_opening))
        faces = [f for b in boxes for f in box_faces(b)]
        ax.add_collection3d(Poly3DCollection(faces, facecolor=colour, edgecolor="k",
                                             linewidths=0.6 if rank else 1.2, alpha=0.35 if rank else 0.6))
        closing = np.array([g.position - g.closing * g.width / 2, g.position + g.closing * g.width / 2])
        ax.add_collection3d(Line3DCollection([closing], colors="red", linewidths=2.0))
        extent.append(np.vstack([b.corners() for b in boxes]))
    if extent:
        _equal_aspect(ax, np.vstack(extent))
    elev, azim = VIEWS[view]
    ax.view_init(elev=elev, azim=azim)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    if title:
        ax.set_title(title, fontsize=10)
    if features:
        ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100, format="png")
    plt.close(fig)
