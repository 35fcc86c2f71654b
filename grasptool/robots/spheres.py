"""Collision spheres that cover a link's cylinders and boxes (conservatively: every point of the
primitive is inside some sphere; the spheres reach at most ~0.12 r past a cylinder's side and
~0.62 r past its caps)."""

from __future__ import annotations

import math

import numpy as np

from grasptool.robots.urdf_model import Primitive


def cylinder_spheres(radius: float, length: float, spacing: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Centres on the axis (local z) from r/2 inside each cap, at most `spacing`*r apart; radius
    sqrt(r^2 + (s/2)^2) with s = max(gap, r) covers the side between centres and the cap rims."""
    r = radius
    inner = max(length - r, 0.0)
    n = max(1, math.ceil(inner / (spacing * r)) + 1) if inner > 0 else 1
    z = np.linspace(-inner / 2, inner / 2, n) if n > 1 else np.zeros(1)
    gap = inner / (n - 1) if n > 1 else 0.0
    half_span = max(gap / 2, min(r, length) / 2)
    rs = math.sqrt(r * r + half_span * half_span)
    centers = np.column_stack([np.zeros(n), np.zeros(n), z])
    return centers, np.full(n, rs)


def box_spheres(size, spacing: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """A grid of spheres in the plane of the two largest sides, one layer through the thinnest."""
    half = np.asarray(size, float) / 2
    t = float(half.min())
    counts = np.maximum(1, np.ceil(2 * half / (spacing * 2 * t) - 1e-9)).astype(int)
    thin = int(np.argmin(half))
    counts[thin] = 1
    axes = []
    cell = 2 * half / counts
    for k in range(3):
        axes.append(-half[k] + cell[k] * (np.arange(counts[k]) + 0.5))
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    rs = float(np.linalg.norm(cell / 2))
    return grid, np.full(len(grid), rs)


def primitive_spheres(p: Primitive, spacing: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    if p.kind == "cylinder":
        c, r = cylinder_spheres(p.size[0], p.size[1], spacing)
    elif p.kind == "box":
        c, r = box_spheres(p.size, spacing)
    else:
        c, r = np.zeros((1, 3)), np.array([p.size[0]])
    c = c @ p.origin[:3, :3].T + p.origin[:3, 3]
    return c, r
