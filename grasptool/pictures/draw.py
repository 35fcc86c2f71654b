"""Static pictures of grasps on their cloud (matplotlib, headless Agg).

The gripper is drawn as its real outline: the palm and finger boxes of `Grasp.gripper_boxes`,
opened to the grasp's width, coloured by score (best drawn last, on top). An algorithm's
intermediate features come either from its MCAP log (`mcap_features.Layer`s: hulls, step
points, concavity colours, C-shapes, frames) or from its JSON's `extra.features`
({name: {"type": "points"|"polyline"|"polygon", "data": [[x,y,z],...]}}).
"""

from __future__ import annotations

import textwrap

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.cm import ScalarMappable  # noqa: E402
from matplotlib.colors import Normalize  # noqa: E402
from mpl_toolkits.mplot3d import proj3d  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection  # noqa: E402

from grasptool.grasp_types import Box, Grasp, Gripper  # noqa: E402
from grasptool.pictures.mcap_features import Layer  # noqa: E402

VIEWS = {"iso": (25.0, -60.0), "top": (90.0, -90.0), "front": (0.0, -90.0)}
# the 6 faces of a box as corner indices of Box.corners() (sign order x, y, z)
FACES = [(0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5)]
# its 12 edges (corners differing in one sign)
EDGES = [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]
MAX_CLOUD_POINTS = 20000
CMAP = "viridis"
CLOSING_COLOUR = (1.0, 0.0, 0.0, 1.0)


def box_faces(box: Box) -> list[np.ndarray]:
    c = box.corners()
    return [c[list(f)] for f in FACES]


def box_edges(corners: np.ndarray) -> np.ndarray:
    return np.array([[corners[a], corners[b]] for a, b in EDGES])


def _equal_aspect(ax, pts: np.ndarray) -> None:
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre, half = (lo + hi) / 2, max(float((hi - lo).max()) / 2, 1e-3)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1))


def json_feature_layers(features: dict | None) -> list[Layer]:
    """`extra.features` of a grasp JSON as layers."""
    layers = []
    for i, (name, feat) in enumerate((features or {}).items()):
        data = np.asarray(feat.get("data", []), float).reshape(-1, 3)
        if not len(data):
            continue
        colour = plt.get_cmap("tab10")(i % 10)
        kind = feat.get("type", "points")
        if kind == "points":
            layers.append(Layer(name.replace("_", " "), "points", data, colour))
        else:
            if kind == "polygon":
                data = np.vstack([data, data[:1]])
            layers.append(Layer(name.replace("_", " "), "lines", [data], colour))
    return layers


def _layer_extent(ly: Layer) -> np.ndarray | None:
    if ly.kind == "frame":
        return None
    if ly.kind in ("lines", "boxes"):
        return np.vstack(ly.data) if len(ly.data) else None
    arr = np.asarray(ly.data, float).reshape(-1, 3)
    return arr if len(arr) else None


def draw_layer(ax, ly: Layer, scale: float, z: float = 2.0) -> None:
    """One feature layer; `scale` (m) sizes the frame axes; `z` is its stacking order."""
    if ly.kind == "points":
        pts = np.asarray(ly.data, float).reshape(-1, 3)
        dense = ly.colors is not None and len(pts) > 300  # a per-point field (e.g. concavity)
        c = ly.colors if ly.colors is not None and len(ly.colors) == len(pts) else [ly.color]
        ax.scatter(pts[:, 0], pts[:, 1], pts[:, 2], s=3 if dense else 14, c=c, depthshade=False,
                   linewidths=0 if dense else 0.3, edgecolors="k", label=ly.label, zorder=z)
    elif ly.kind == "lines":
        for i, pl in enumerate(ly.data):
            ax.plot(pl[:, 0], pl[:, 1], pl[:, 2], lw=1.8, color=ly.color, label=ly.label if i == 0 else None, zorder=z)
    elif ly.kind == "segments":
        ax.add_collection3d(Line3DCollection(np.asarray(ly.data), colors=[ly.color], linewidths=0.7,
                                             label=ly.label, zorder=z))
    elif ly.kind == "boxes":
        edges = np.concatenate([box_edges(c) for c in ly.data])
        ax.add_collection3d(Line3DCollection(edges, colors=[ly.color], linewidths=0.5, alpha=0.6,
                                             label=ly.label, zorder=z))
    elif ly.kind == "arrows":
        ax.add_collection3d(Line3DCollection(np.asarray(ly.data), colors=[ly.color], linewidths=1.5,
                                             label=ly.label, zorder=z))
    elif ly.kind == "frame":
        m = np.asarray(ly.data, float)
        for k, col in enumerate(("red", "green", "blue")):
            seg = np.array([m[:3, 3], m[:3, 3] + m[:3, k] * scale])
            ax.plot(seg[:, 0], seg[:, 1], seg[:, 2], color=col, lw=2.5,
                    label=f"{ly.label} (x y z = r g b)" if k == 0 else None, zorder=z)


def project(ax, fig, points: np.ndarray) -> np.ndarray:
    """Pixel (column, row from the top) of 3-D points in the drawn figure (after a canvas draw)."""
    pts = np.asarray(points, float).reshape(-1, 3)
    x, y, _ = proj3d.proj_transform(pts[:, 0], pts[:, 1], pts[:, 2], ax.get_proj())
    disp = ax.transData.transform(np.column_stack([x, y]))
    height = fig.canvas.get_width_height()[1]
    return np.column_stack([disp[:, 0], height - disp[:, 1]])


def _draw_cloud(ax, cloud_points, cloud_colors) -> np.ndarray | None:
    """The cloud as small dots (an even stride above MAX_CLOUD_POINTS keeps it deterministic);
    returns the points drawn, or None."""
    if cloud_points is None or not len(cloud_points):
        return None
    pts = np.asarray(cloud_points, float)
    cols = cloud_colors
    if len(pts) > MAX_CLOUD_POINTS:
        step = int(np.ceil(len(pts) / MAX_CLOUD_POINTS))
        pts = pts[::step]
        cols = None if cols is None else np.asarray(cols)[::step]
    ax.scatter(pts[:, 0], pts[:, 1], pts[:, 2], s=1.5, c=cols if cols is not None else "0.6",
               depthshade=False, linewidths=0, zorder=1)
    return pts


def _draw_grippers(ax, grasps: list[Grasp], boxes_per_grasp, top: int):
    """Each grasp's gripper boxes coloured by score (best last, on top) and its closing line;
    returns (colour map, lowest score, highest score)."""
    cmap = plt.get_cmap(CMAP)
    scores = np.array([g.score for g in grasps]) if grasps else np.zeros(0)
    lo, hi = (float(scores.min()), float(scores.max())) if len(scores) else (0.0, 1.0)
    for rank in range(len(grasps) - 1, -1, -1):
        g, boxes = grasps[rank], boxes_per_grasp[rank]
        level = 1.0 if hi == lo else (g.score - lo) / (hi - lo)
        colour = cmap(0.25 + 0.75 * level)
        faces = [f for b in boxes for f in box_faces(b)]
        ax.add_collection3d(Poly3DCollection(faces, facecolor=colour, edgecolor="k",
                                             linewidths=0.6 if rank else 1.2, alpha=0.25 if rank else 0.5,
                                             zorder=top + 2 * (len(grasps) - rank)))
        closing = np.array([g.position - g.closing * g.width / 2, g.position + g.closing * g.width / 2])
        ax.add_collection3d(Line3DCollection([closing], colors=[CLOSING_COLOUR], linewidths=2.5,
                                             label="closing line" if rank == 0 else None,
                                             zorder=top + 2 * (len(grasps) - rank) + 1))
    return cmap, lo, hi


def _frame_axes(ax, extent: list, view: str, title: str) -> None:
    """Equal aspect over everything drawn, the view, axis labels and the title."""
    if extent:
        _equal_aspect(ax, np.vstack(extent))
    elev, azim = VIEWS[view]
    ax.view_init(elev=elev, azim=azim)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    if title:
        ax.set_title(textwrap.fill(title, 80), fontsize=9 if len(title) > 80 else 10)


def _legend(fig, ax) -> list[str]:
    """One legend entry per name (merged layers, many candidates), below the axes where it hides
    nothing; returns the labels."""
    handles, labels = ax.get_legend_handles_labels()
    unique = dict(zip(labels, handles))
    labels = list(unique)
    if labels:
        fig.legend(unique.values(), labels, loc="lower center", ncol=3, fontsize=7, frameon=False)
    return labels


def _ticks(ax) -> None:
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.get_major_formatter().set_useOffset(False)
        axis.set_major_locator(matplotlib.ticker.MaxNLocator(5))
    ax.tick_params(labelsize=8)


def _score_bar(fig, ax, n_grasps: int, cmap, lo: float, hi: float) -> None:
    """The colour scale as drawn: cmap(0.25 .. 1.0) over the scores lo .. hi."""
    sm = ScalarMappable(norm=Normalize(lo - (hi - lo) / 3, hi), cmap=cmap)
    cb = fig.colorbar(sm, ax=ax, shrink=0.45, pad=0.08, boundaries=np.linspace(lo, hi, 65))
    cb.set_label(f"grasp score (top {n_grasps})", fontsize=8)
    cb.ax.yaxis.set_major_locator(matplotlib.ticker.MaxNLocator(5))
    cb.ax.yaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%.6g"))
    cb.ax.tick_params(labelsize=7)


def draw_grasps(path, grasps: list[Grasp], gripper: Gripper, cloud_points: np.ndarray | None = None,
                cloud_colors: np.ndarray | None = None, features: dict | None = None, view: str = "iso",
                title: str = "", size_px: int = 900, layers: list[Layer] | None = None) -> dict:
    """Write a PNG of the cloud, the feature layers and the gripper at each grasp.

    Returns where things landed in the picture: {"grasp_pixels": (K,2) column/row of each grasp
    position, "finger_pixels": (K,2,2) of its two finger-box centres, "size": (width, height),
    "labels": legend labels}."""
    fig = plt.figure(figsize=(size_px / 100, size_px / 100), dpi=100)
    ax = fig.add_subplot(projection="3d")
    ax.computed_zorder = False  # draw order = stacking order: cloud, features, then grippers on top
    extent = []
    drawn = _draw_cloud(ax, cloud_points, cloud_colors)
    if drawn is not None:
        extent.append(drawn)
    all_layers = json_feature_layers(features) + list(layers or [])
    extent.extend(e for e in map(_layer_extent, all_layers) if e is not None)
    boxes_per_grasp = [g.gripper_boxes(gripper, opening=min(max(g.width, gripper.min_opening), gripper.max_opening))
                       for g in grasps]
    extent.extend(np.vstack([b.corners() for b in bs]) for bs in boxes_per_grasp)
    span = float(np.ptp(np.vstack(extent), axis=0).max()) if extent else 0.1
    for i, ly in enumerate(all_layers):
        draw_layer(ax, ly, 0.25 * span, z=2 + i)
    cmap, lo, hi = _draw_grippers(ax, grasps, boxes_per_grasp, top=3 + len(all_layers))
    _frame_axes(ax, extent, view, title)
    labels = _legend(fig, ax)
    _ticks(ax)
    if len(grasps) > 1 and hi > lo:
        _score_bar(fig, ax, len(grasps), cmap, lo, hi)
    rows = -(-len(labels) // 3)
    fig.tight_layout(rect=(0, min((13 * rows + 8) / size_px, 0.4), 1, 1))  # room for the legend rows
    fig.canvas.draw()
    info = {"size": fig.canvas.get_width_height(), "labels": labels,
            "grasp_pixels": project(ax, fig, np.array([g.position for g in grasps]).reshape(-1, 3)),
            "finger_pixels": project(ax, fig, np.array([[b.center for b in bs[:2]] for bs in boxes_per_grasp]
                                                        ).reshape(-1, 3)).reshape(-1, 2, 2)}
    fig.savefig(path, dpi=100, format="png")
    plt.close(fig)
    return info
