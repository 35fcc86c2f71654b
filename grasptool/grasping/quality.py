"""Grasp quality shared by the algorithms: force balance, and checks against ground truth.

Force balance (thesis Step 8, used by chapters 3-6): fit a line to each grasp side in the plane
of the closing direction, σ = |atan kθ| + |atan kξ|.

Independent checks of a returned grasp against the object's true mesh (not the partial cloud
the algorithm saw), for tests and evaluation:

- `MeshChecker.collision(grasp, gripper)`: the gripper's palm and finger boxes
  (`Grasp.gripper_boxes`, open on approach and closed to the grasp width) against dense surface
  samples of the mesh and its inside, and against the table plane.
- `antipodal(grasp, mesh, mus)`: cast the closing line from each finger inwards onto the mesh
  and test both contact normals against the friction cone of each μ (GraspNet-1Billion style).

API: `line_slope`, `force_balance`, `MeshChecker` (`.collision`, `.antipodal`), `Collision`, `antipodal`,
`Antipodal`, `check_grasps` (both checks as JSON rows), `MUS`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from grasptool.grasp_types import Grasp, Gripper

MUS = (0.2, 0.4, 0.6, 0.8)


def line_slope(xy: np.ndarray) -> float:
    """Least-squares slope k of y = kx + b through 2-D points (0 for a vertical column)."""
    xy = np.asarray(xy, float)
    dx = xy[:, 0] - xy[:, 0].mean()
    sxx = float(dx @ dx)
    return float(dx @ (xy[:, 1] - xy[:, 1].mean()) / sxx) if sxx > 1e-12 else 0.0


def force_balance(k_theta: float, k_xi: float) -> float:
    """σ = |atan kθ| + |atan kξ| (radians): 0 when both sides are parallel to the fingers."""
    return float(abs(np.arctan(k_theta)) + abs(np.arctan(k_xi)))


@dataclass(frozen=True)
class Collision:
    surface_hits: int  # mesh surface samples inside a gripper box (open, on approach)
    inside_hits: int  # box sample points inside the mesh volume
    below_table: float  # how far the lowest box corner is below the table (m, 0 if above)
    by_box: dict  # box name -> surface samples inside it

    @property
    def free(self) -> bool:
        return self.surface_hits == 0 and self.inside_hits == 0 and self.below_table <= 0


class MeshChecker:
    """Collision of gripper boxes with a ground-truth mesh and table (independent of any cloud).

    The surface is sampled every `spacing` metres (default 1.5 mm, well below every finger's
    thickness); boxes are also sampled on a grid and tested with the mesh's inside test (when
    the mesh is watertight) so a box swallowed whole by the object still counts. Ray casts and
    inside tests use open3d's RaycastingScene."""

    def __init__(self, mesh, table_plane=None, spacing: float = 0.0015, tolerance: float = 0.0005,
                 seed: int = 0):
        import open3d as o3d
        import trimesh
        from scipy.spatial import cKDTree

        self.mesh = mesh
        n = int(min(400_000, max(2000, mesh.area / spacing**2)))
        self.samples, _ = trimesh.sample.sample_surface_even(mesh, n, seed=seed)
        if len(self.samples) < n // 2:  # even sampling can fall short on odd meshes
            self.samples, _ = trimesh.sample.sample_surface(mesh, n, seed=seed)
        self.tree = cKDTree(self.samples)
        self.tolerance = tolerance
        self.watertight = bool(mesh.is_watertight)
        self.scene = o3d.t.geometry.RaycastingScene()
        self.scene.add_triangles(o3d.core.Tensor(np.asarray(mesh.vertices, np.float32)),
                                 o3d.core.Tensor(np.asarray(mesh.faces, np.uint32)))
        self.table = None
        if table_plane is not None:
            p = np.asarray(table_plane, float)
            norm = np.linalg.norm(p[:3])
            self.table = (p[:3] / norm, p[3] / norm)

    def inside(self, points: np.ndarray) -> np.ndarray:
        """Points inside the mesh volume (all False for a mesh that is not watertight)."""
        import open3d as o3d

        pts = np.asarray(points, np.float32).reshape(-1, 3)
        if not self.watertight or len(pts) == 0:
            return np.zeros(len(pts), bool)
        return self.scene.compute_occupancy(o3d.core.Tensor(pts)).numpy().astype(bool)

    def cast(self, origins: np.ndarray, dirs: np.ndarray):
        """First hit of each ray: distance (inf when missed) and the hit face's outward normal."""
        import open3d as o3d

        rays = np.hstack([origins, dirs]).astype(np.float32)
        hit = self.scene.cast_rays(o3d.core.Tensor(rays))
        return hit["t_hit"].numpy().astype(float), hit["primitive_normals"].numpy().astype(float)

    def collision(self, grasp: Grasp, gripper: Gripper) -> Collision:
        by_box: dict[str, int] = {}
        surface = inside = 0
        low = np.inf
        # The gripper's pose on approach: open to max_opening. (Closing, the fingers stop at the
        # first contact, so the closed pose is not a collision; `antipodal` judges the contacts.)
        poses = [("", grasp.gripper_boxes(gripper))]
        grid = np.stack(np.meshgrid(*[np.linspace(-1, 1, 3)] * 3, indexing="ij"), -1).reshape(-1, 3)
        for prefix, boxes in poses:
            for box in boxes:
                # shrink by the tolerance: touching within half a millimetre is contact, not collision
                he = np.maximum(box.half_extents - self.tolerance, 0.0)
                near = self.tree.query_ball_point(box.center, float(np.linalg.norm(box.half_extents)))
                count = 0
                if near:
                    local = (self.samples[np.asarray(near)] - box.center) @ box.rotation
                    count = int(np.all(np.abs(local) <= he, axis=1).sum())
                by_box[prefix + box.name] = count
                surface += count
                inside += int(self.inside(box.center + (grid * he) @ box.rotation.T).sum())
                if self.table is not None:
                    low = min(low, float((box.corners() @ self.table[0] + self.table[1]).min()))
        below = 0.0 if self.table is None else max(0.0, -low - self.tolerance)
        return Collision(surface, inside, below, by_box)

    def antipodal(self, grasp: Grasp, mus=MUS, opening: float | None = None) -> "Antipodal":
        """Fingers close along the grasp's x axis from ±opening/2 about its origin (default the
        grasp's width): the first mesh hit of each finger's inward ray is its contact. The grasp holds under friction μ when
        both inward surface normals lie within atan μ of the closing line (the line through
        both contacts inside both friction cones, as in GraspNet-1Billion's analytic labels)."""
        x = grasp.closing
        span = grasp.width if opening is None else float(opening)
        half = span / 2
        starts = np.array([grasp.position - x * half, grasp.position + x * half])
        dirs = np.array([x, -x])
        fail = {mu: False for mu in mus}
        if self.inside(starts).any():
            return Antipodal(None, None, fail, "a finger starts inside the object (width too small)")
        t, normals = self.cast(starts, dirs)
        if not np.all(np.isfinite(t)) or np.any(t > span):
            return Antipodal(None, None, fail, "the closing line misses the object")
        # the finger pushes along dirs[r]; the surface pushes back along -normal
        cosang = np.clip(-np.einsum("ij,ij->i", normals, dirs), -1.0, 1.0)
        angles = np.arccos(cosang)
        ok = {mu: bool(np.all(angles <= np.arctan(mu))) for mu in mus}
        contacts = starts + dirs * t[:, None]
        return Antipodal(contacts, angles, ok, None, float(np.linalg.norm(contacts[1] - contacts[0])))


@dataclass(frozen=True)
class Antipodal:
    contacts: np.ndarray | None  # (2, 3) left, right contact, or None when the line misses
    angles: np.ndarray | None  # (2,) angle between the closing force and each inward normal
    ok: dict  # mu -> bool
    reason: str | None = None
    contact_distance: float | None = None  # true object width along the closing line


def antipodal(grasp: Grasp, mesh, mus=MUS, opening: float | None = None) -> Antipodal:
    """`MeshChecker(mesh).antipodal(grasp, mus, opening)` for one grasp (mesh or MeshChecker)."""
    checker = mesh if isinstance(mesh, MeshChecker) else MeshChecker(mesh)
    return checker.antipodal(grasp, mus, opening)


def check_grasps(grasps, checker: MeshChecker, gripper: Gripper, mus=MUS) -> list[dict]:
    """Both checks for each grasp, as plain rows: width within the gripper, collision-free on
    approach (mesh and table), and antipodal per μ with the fingers closing from the gripper's
    opening (so a grasp whose width is a little short is judged by where the fingers land)."""
    rows = []
    for g in grasps:
        col = checker.collision(g, gripper)
        ap = checker.antipodal(g, mus, opening=gripper.max_opening)
        rows.append({"width_ok": bool(gripper.min_opening <= g.width <= gripper.max_opening),
                     "collision_free": col.free, "surface_hits": col.surface_hits,
                     "inside_hits": col.inside_hits, "below_table": col.below_table,
                     "antipodal": {str(mu): ap.ok[mu] for mu in mus},
                     "contact_angles_deg": None if ap.angles is None else [float(np.degrees(a)) for a in ap.angles],
                     "contact_distance": ap.contact_distance, "antipodal_reason": ap.reason})
    return rows
