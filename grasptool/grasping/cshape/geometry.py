"""The C-shape of thesis section 6.2.1 (Eq 6.1-6.4) and the per-candidate geometry of steps 5-8.

C-shape frame (thesis Fig 6.2): x = the C-shape axis (the cylinder axis, gripper width w along
it), z = the approach normal pointing away from the object (towards the camera), y = z × x =
the closing direction. The C is the ring between the inner cylinder C_in (radius r1) and the outer
cylinder C_out (radius r2) for |x| <= w/2, minus the slot C_red = {|x| <= w/2, |y| <= r1,
-r2 <= z <= 0}, so its open side faces -z (the object) and its two horns (the fingertips) reach
down to z = -sqrt(r2² - r1²).

Everything here is vectorised over candidates (rows) and points (columns).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from grasptool.grasp_types import Gripper


@dataclass(frozen=True)
class CShape:
    """w: width along the C axis; r1 / r2: inner / outer radius (metres)."""

    w: float
    r1: float
    r2: float

    @staticmethod
    def from_gripper(g: Gripper) -> "CShape":
        """Derivation from the gripper config (the thesis gives the C but not its sizes):

        - r1 = max_opening / 2: the inner cylinder is the space between the open fingers, so an
          object cross-section fits in the C exactly when it fits between the finger pads;
        - r2 = r1 + finger_thickness: the ring is the finger material around that space;
        - w = finger_width: the extent of the fingers along the C axis (Eq 6.4, 0 <= s <= w).
        finger_depth does not shape the C (its horns reach sqrt(r2² - r1²) below the centre); it
        places the emitted grasp's finger boxes, which are checked separately (see cshape/__init__.py)."""
        r1 = g.max_opening / 2.0
        return CShape(w=g.finger_width, r1=r1, r2=r1 + g.finger_thickness)

    @property
    def tip_depth(self) -> float:
        """How far below the centre the horns reach: the outer circle meets |y| = r1 there."""
        return float(np.sqrt(self.r2**2 - self.r1**2))


def inside_cshape(y, z, x, c: CShape, zc=0.0, tol: float = 1e-9):
    """Eq 6.1: True where a point (x, y, z) in the C frame, C centre at (0, 0, zc), lies in
    C_c = C_out - C_in - C_red. Broadcasts over arrays. `tol` keeps the point that defines the
    centre (exactly on the inner circle) out of the C."""
    zz = z - zc
    rho2 = y * y + zz * zz
    in_slab = np.abs(x) <= c.w / 2
    in_ring = (rho2 > (c.r1 + tol) ** 2) & (rho2 <= c.r2**2)
    in_red = (np.abs(y) <= c.r1) & (zz >= -c.r2) & (zz <= 0)
    return in_slab & in_ring & ~in_red


def in_approach_path(y, z, x, c: CShape, zc=0.0):
    """True where a point lies in the corridor the C sweeps on its way in along -z but outside
    its final pose: above the C at r1 < |y| <= r2 (points at |y| <= r1 cannot be above it, the
    centre of Eq 6.9 stops the C at the first of them). The thesis tests the final pose only;
    a C that passed through the object to get there is rejected as a collision too."""
    yy = np.abs(y)
    side = (yy > c.r1) & (yy <= c.r2)
    return (np.abs(x) <= c.w / 2) & side & (z - zc > np.sqrt(np.maximum(c.r2**2 - y * y, 0.0)))


def circle_points(center, normal, r: float, t: np.ndarray) -> np.ndarray:
    """Eq 6.2-6.3: points of the circle of radius r about `center` in the plane with unit
    `normal` (rotate the XOY plane about X by a, about Y by β, translate to P). Used to draw the
    C-shape; (len(t), 3)."""
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    # a, β from the normal: Eq 6.2 maps the XOY plane's normal (0,0,1) to its third row
    # (cos a sin β, -sin a, cos a cos β), which must equal n.
    a = np.arcsin(np.clip(-n[1], -1, 1))
    beta = np.arctan2(n[0], n[2]) if abs(np.cos(a)) > 1e-12 else 0.0
    ca, sa, cb, sb = np.cos(a), np.sin(a), np.cos(beta), np.sin(beta)
    ct, st = np.cos(t), np.sin(t)
    x = center[0] + r * ct * cb + r * st * sa * sb
    y = center[1] + r * st * ca
    z = center[2] + r * st * sa * cb - r * ct * sb
    return np.column_stack([x, y, z])


def centre_height(y, z, slab, c: CShape):
    """Step 5 / Eq 6.9 for every candidate row: Zc_max = max over slab points with |y| <= r1
    of z - sqrt(r1² - y²) (the lower intersection of the r1 circle about the point with the Z
    axis). The thesis takes these over the vertices of the convex hull of the YOZ projection;
    the function is convex in (y, z), so its maximum over the points equals its maximum over the
    hull vertices and no hull is needed. Rows without such a point get -inf."""
    ok = slab & (np.abs(y) <= c.r1)
    zc = z - np.sqrt(np.maximum(c.r1**2 - y * y, 0.0))
    return np.where(ok, zc, -np.inf).max(axis=-1)


def fit_lines(x, y, mask, min_points: int):
    """Least-squares y = kx + b per row over the masked points (Step 8); returns k, b, the mean
    distance of the points to the line (Step 7's local variance) and the point count."""
    m = mask.astype(float)
    n = m.sum(axis=-1)
    safe = np.maximum(n, 1)
    mx = (m * x).sum(axis=-1) / safe
    my = (m * y).sum(axis=-1) / safe
    dx = (x - mx[..., None]) * m
    dy = (y - my[..., None]) * m
    sxx = (dx * dx).sum(axis=-1)
    sxy = (dx * dy).sum(axis=-1)
    # a side with no spread along x is a single column of points: treat it as parallel to x
    k = np.where(sxx > 1e-12, sxy / np.maximum(sxx, 1e-12), 0.0)
    b = my - k * mx
    resid = np.abs(y - (k[..., None] * x + b[..., None])) / np.sqrt(1 + k[..., None] ** 2)
    dist = (resid * m).sum(axis=-1) / safe
    return k, b, dist, n.astype(int), n >= min_points


def outline(c: CShape, n_arc: int = 24) -> np.ndarray:
    """(n_arc + 2, 2) points (y, z) of the C's outer boundary about its centre: the outer arc
    from one horn tip over the back to the other, and the two inner tip corners. Every point of
    C_c lies in the convex hull of these at |x| <= w/2 (used for the table test and drawing)."""
    h = c.tip_depth
    phi_max = np.arccos(-h / c.r2)
    phi = np.linspace(-phi_max, phi_max, n_arc)
    # vertices pushed out so the polygon's edges circumscribe the arc (a conservative bound)
    r = c.r2 / np.cos((phi[1] - phi[0]) / 2)
    arc = np.column_stack([r * np.sin(phi), r * np.cos(phi)])
    return np.vstack([[-c.r1, -h], arc, [c.r1, -h]])


def c_polygon(c: CShape, n_arc: int = 16) -> np.ndarray:
    """Closed (y, z) outline of C_c for drawing: the outer arc from one horn tip to the other,
    up the slot edge, the inner arc back over the top, and down the other slot edge."""
    h = c.tip_depth
    phi_max = np.arccos(-h / c.r2)
    phi = np.linspace(-phi_max, phi_max, n_arc)  # the horn tips are at (±r1, -h) on the outer circle
    outer = np.column_stack([c.r2 * np.sin(phi), c.r2 * np.cos(phi)])  # left tip -> back -> right tip
    inner_t = np.linspace(np.pi / 2, -np.pi / 2, n_arc)  # from (r1, 0) over the top to (-r1, 0)
    inner = np.column_stack([c.r1 * np.sin(inner_t), c.r1 * np.cos(inner_t)])
    return np.vstack([outer, inner, [[-c.r1, -h]]])
