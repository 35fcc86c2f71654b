"""Grasp candidates on one concavity and their evaluation (thesis 5.2.5 - 5.2.6).

A candidate is a chord of the hand's width between a step point P and the boundary point Q the
circle of that radius cuts next. Its local frame: X along the chord, Z the chord's middle
perpendicular in the concavity plane (pointing into the concavity), Y = Z × X (the plane's
normal). The gripper approaches along Z as in Fig 5.21, or through the front / back faces of the
concavity's OBB (±Y, the "pair of parallel planes" of 5.2.3); for each approach a few depths are
tried. Each pose is checked against the whole cloud (manipulability: no point inside the open
fingers or the palm, points between the fingers), then the points between the fingers are
projected onto the local XOY plane, the two grasp sides of their outline are fitted with
lines (Eq 5.4) and the angle β between the lines is the force balance (0 = parallel sides).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from grasptool.grasping.quality import line_slope
from grasptool.grasp_types import Gripper


@dataclass
class Pose:
    origin: np.ndarray  # (K,3) fingertips' midpoint
    x: np.ndarray  # (K,3) closing
    z: np.ndarray  # (K,3) approach


@dataclass
class PoseCheck:
    collisions: np.ndarray  # (K,) cloud points inside the open gripper's boxes
    n_between: np.ndarray  # (K,) points between the fingers
    left: np.ndarray  # (K,) local x of each finger's first contact on the closing line, nan if none
    right: np.ndarray
    # with check_poses(..., between=True): the local (x, y) of the points between the fingers of
    # every collision-free pose (None for the others), for the force balance of 5.2.6
    between_xy: list | None = None


def chord_frames(P: np.ndarray, Q: np.ndarray, inward: np.ndarray, plane_normal: np.ndarray):
    """Local X (closing) and in-plane Z (middle perpendicular, towards `inward`) per chord."""
    x = Q - P
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    z = np.cross(plane_normal, x)
    flip = np.einsum("ij,ij->i", z, inward - (P + Q) / 2) < 0
    z[flip] = -z[flip]
    return x, z


def _cloud32(points: np.ndarray) -> np.ndarray:
    """(3, N) float32 coordinates of the cloud, the layout `_local` multiplies."""
    return np.ascontiguousarray(np.asarray(points, np.float32).T)


def _local(P: np.ndarray, pose: Pose, k) -> np.ndarray:
    """(K, 3, N) coordinates of the cloud `P` (from _cloud32) in the grasp frames of poses k (a
    slice or indices): one row per local axis, so each mask below runs over contiguous memory."""
    R = np.stack([pose.x[k], np.cross(pose.z[k], pose.x[k]), pose.z[k]], axis=-1)  # columns x, y, z
    # batched matmul (BLAS) is ~20x faster than the equivalent einsum here; float32 halves the
    # memory traffic (sub-micrometre rounding on coordinates of a few decimetres)
    R32 = R.astype(np.float32)
    offset = np.matmul(pose.origin[k][:, None, :].astype(np.float32), R32)  # (K, 1, 3)
    return np.matmul(R32.transpose(0, 2, 1), P) - offset.transpose(0, 2, 1)


def _masks(L: np.ndarray, gripper: Gripper, margin: float, line_band: float):
    """Per pose and point (K, N): inside the open gripper, between the fingers, on the closing line."""
    w, t = gripper.max_opening, gripper.finger_thickness
    fd, pd = gripper.finger_depth, gripper.palm_depth
    fy = gripper.finger_width / 2
    palm_x = max(gripper.outer_width, w + 2 * t) / 2
    palm_y = (gripper.palm_height or gripper.finger_width) / 2
    lx, ly, lz = L[:, 0], L[:, 1], L[:, 2]
    ax = np.abs(lx)
    ay = np.abs(ly)
    in_y = ay <= fy + margin
    finger = in_y & (ax >= w / 2 - margin) & (ax <= w / 2 + t + margin) & (lz <= margin) & (lz >= -fd - margin)
    palm = (ax <= palm_x + margin) & (ay <= palm_y + margin) & (lz <= -fd + margin) & (lz >= -fd - pd - margin)
    between = in_y & (ax < w / 2 - margin) & (lz <= 0) & (lz >= -fd)
    # the closing line through the fingertips' midpoint, where the contacts are
    line = between & (ay <= line_band) & (lz >= -line_band)
    return finger | palm, between, line


def check_poses(points: np.ndarray, pose: Pose, gripper: Gripper, margin: float, line_band: float,
                chunk: int = 48, between: bool = False, prescreen: int = 1) -> PoseCheck:
    """Cloud points in the open gripper (fingers at max opening, palm), between the fingers,
    and the first contacts on the fingertips' closing line, for all poses (chunked matmuls).
    With `between`, also the points between the fingers of each collision-free pose (the same
    local coordinates, so the force balance needs no second pass over the cloud).

    `prescreen` > 1: every pose is first tested against every prescreen-th point alone; a pose
    that already holds one of them is colliding whatever the rest says, and only the others
    are tested on the whole cloud. Most poses collide (of the screening poses 2-10 % survive),
    so this does a fraction of the work with the same verdicts; a rejected pose's `collisions`
    is then the count among the subset (>= 1), its other fields are those of no contact. Worth
    it where most poses collide (the coarse screening), not where most are free."""
    K = len(pose.origin)
    coll = np.zeros(K, int)
    nb = np.zeros(K, int)
    left = np.full(K, np.nan)
    right = np.full(K, np.nan)
    kept: list | None = [None] * K if between else None
    todo = np.arange(K)
    if prescreen > 1 and len(points) >= 4 * prescreen:
        # a slightly smaller margin: a point counted here is inside by more than the float32
        # rounding of its local coordinates, so it is counted on the whole cloud too
        hit = _collision_counts(points[::prescreen], pose, gripper, margin - 1e-6, chunk)
        coll[:] = hit
        todo = np.flatnonzero(hit == 0)
    P = _cloud32(points)
    for s in range(0, len(todo), chunk):
        rows = todo[s:s + chunk]
        L = _local(P, pose, rows)
        c, b, line = _masks(L, gripper, margin, line_band)
        coll[rows] = c.sum(axis=1)
        nb[rows] = b.sum(axis=1)
        if kept is not None:
            for i in np.flatnonzero(coll[rows] == 0):
                kept[rows[i]] = np.column_stack([L[i, 0, b[i]], L[i, 1, b[i]]])
        lx = L[:, 0]
        lo = np.where(line, lx, np.inf).min(axis=1)
        hi = np.where(line, lx, -np.inf).max(axis=1)
        has = np.isfinite(lo)
        left[rows] = np.where(has, lo, np.nan)
        right[rows] = np.where(has, hi, np.nan)
    return PoseCheck(coll, nb, left, right, kept)


def _collision_counts(points: np.ndarray, pose: Pose, gripper: Gripper, margin: float, chunk: int) -> np.ndarray:
    """Points inside the open gripper of every pose (the collision part of check_poses)."""
    K = len(pose.origin)
    out = np.zeros(K, int)
    P = _cloud32(points)
    for s in range(0, K, chunk):
        rows = np.arange(s, min(K, s + chunk))
        c, _, _ = _masks(_local(P, pose, rows), gripper, margin, 0.0)
        out[rows] = c.sum(axis=1)
    return out


def between_points(points: np.ndarray, pose: Pose, j: int, gripper: Gripper, margin: float) -> np.ndarray:
    """Local coordinates (n, 3) of the points between the fingers of pose j."""
    L = _local(_cloud32(points), pose, slice(j, j + 1))
    _, b, _ = _masks(L, gripper, margin, 0.0)
    return L[0][:, b[0]].T


@dataclass
class SideFit:
    beta: float  # angle between the two side lines (rad); 0 = parallel
    sigma: float  # |atan k_left| + |atan k_right|: how far each side leans from the fingers
    k_left: float
    k_right: float
    n_left: int
    n_right: int


def force_balance_sides(xy: np.ndarray, strip: float, min_strips: int = 3) -> SideFit | None:
    """Eq 5.4 line fits of the two grasp sides of the projected candidate cloud (local XOY:
    x = closing, y = along the finger pads). A side is the outline a finger pad meets: in every
    `strip`-wide band of y, the leftmost (rightmost) point, i.e. the left (right) side of the
    projection's hull under the pad. Sides run along y, so each is fitted as x = k y + b (Eq 5.4
    with the axes swapped: a side parallel to the fingers has k = 0, not an infinite slope)."""
    if len(xy) < 6 or np.ptp(xy[:, 1]) < strip:
        return None
    y0 = xy[:, 1].min()
    b = np.floor((xy[:, 1] - y0) / strip).astype(int)
    # per occupied strip (ascending) its leftmost and rightmost x: one stable sort and a
    # reduceat, not ufunc.at (several times slower on a few thousand points)
    order = np.argsort(b, kind="stable")
    bs = b[order]
    starts = np.flatnonzero(np.r_[True, bs[1:] != bs[:-1]])
    used = bs[starts]
    if len(used) < min_strips:
        return None
    xo = xy[order, 0]
    lo = np.minimum.reduceat(xo, starts).astype(float)
    hi = np.maximum.reduceat(xo, starts).astype(float)
    yc = y0 + (used + 0.5) * strip
    kl = line_slope(np.column_stack([yc, lo]))
    kr = line_slope(np.column_stack([yc, hi]))
    al, ar = np.arctan(kl), np.arctan(kr)
    return SideFit(float(abs(al - ar)), float(abs(al) + abs(ar)), kl, kr, len(used), len(used))


def contact_normal_angles(points: np.ndarray, normals: np.ndarray | None, tree: cKDTree,
                          contacts: np.ndarray, closing: np.ndarray, radius: float) -> np.ndarray:
    """Angle between each finger's push (+x at the left contact, -x at the right) and the
    surface's inward normal: the normal of the cloud point nearest each contact, or nan without
    normals or without a point within `radius`. One grasp: contacts (2,3), closing (3,) -> (2,);
    many: (K,2,3), (K,3) -> (K,2)."""
    contacts, closing = np.asarray(contacts, float), np.asarray(closing, float)
    one = contacts.ndim == 2
    contacts, closing = contacts.reshape(-1, 2, 3), closing.reshape(-1, 3)
    out = np.full((len(contacts), 2), np.nan)
    if normals is None:
        return out[0] if one else out
    d, i = tree.query(contacts.reshape(-1, 3), k=1, distance_upper_bound=radius)
    d, i = d.reshape(-1, 2), i.reshape(-1, 2)
    for r, sign in enumerate((1.0, -1.0)):
        hit = np.isfinite(d[:, r])
        n = normals[i[hit, r]]
        n = n / np.linalg.norm(n, axis=1, keepdims=True)
        push = sign * closing[hit]
        out[hit, r] = np.arccos(np.clip(-np.einsum("ij,ij->i", n, push), -1, 1))
    return out[0] if one else out


class ContactCaster:
    """The fingers' first contacts on the object's mesh: from either end of the opening, a ray
    along the closing line inwards (the mesh of 5.2.1, so the contact normals are the surface's,
    not a k-NN estimate)."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray):
        import open3d as o3d

        self._o3d = o3d
        self.scene = o3d.t.geometry.RaycastingScene()
        self.scene.add_triangles(o3d.core.Tensor(np.asarray(vertices, np.float32)),
                                 o3d.core.Tensor(np.asarray(faces, np.uint32)))
        # open3d builds the scene's BVH at the first query, unguarded: build it here, so the
        # regions' threads (analyse) only ever read it
        self.scene.cast_rays(o3d.core.Tensor(np.array([[0, 0, 0, 0, 0, 1]], np.float32)))

    def angles(self, tip: np.ndarray, closing: np.ndarray, width) -> np.ndarray:
        """Angle between each finger's push and the inward normal at its contact; nan when a
        ray misses or passes the opening's other end. One grasp: tip (3,), closing (3,), width
        -> (2,); many: (K,3), (K,3), (K,) -> (K,2), cast in one call."""
        tip, closing = np.asarray(tip, float), np.asarray(closing, float)
        one = tip.ndim == 1
        tip, closing = tip.reshape(-1, 3), closing.reshape(-1, 3)
        half = (np.broadcast_to(np.asarray(width, float), len(tip)) / 2)[:, None]
        # rows 2i and 2i+1: grasp i's left finger pushing along +x, its right along -x
        starts = np.stack([tip - closing * half, tip + closing * half], axis=1).reshape(-1, 3)
        dirs = np.stack([closing, -closing], axis=1).reshape(-1, 3)
        rays = np.hstack([starts, dirs]).astype(np.float32)
        hit = self.scene.cast_rays(self._o3d.core.Tensor(rays))
        t = hit["t_hit"].numpy()
        n = hit["primitive_normals"].numpy().astype(float)
        n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
        cosang = np.abs(np.einsum("ij,ij->i", n, dirs))  # winding-independent
        ang = np.arccos(np.clip(cosang, -1.0, 1.0))
        out = np.where(np.isfinite(t) & (t <= np.repeat(2 * half[:, 0], 2)), ang, np.nan).reshape(-1, 2)
        return out[0] if one else out
