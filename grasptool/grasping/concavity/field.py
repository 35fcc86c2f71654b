"""Shortest-path concavity (thesis 5.2.1): mesh, convex hull, free space between them, distances.

The free space between the object's mesh and a slightly enlarged convex hull is tetrahedralised
with TetGen (constrained Delaunay: the mesh and hull triangles are kept as faces, so no
tetrahedron crosses the object's surface), or, as a fallback, by an unconstrained Delaunay of
the same vertices whose tetrahedra are kept when their centroid lies outside the mesh.

Distances through that space are solved as the eikonal equation |∇T| = 1 on the tetrahedra, with
T fixed to the signed distance to the hull on every node on or outside the true convex hull.
The solver starts from Dijkstra on the tetrahedra's edges (scipy.sparse.csgraph; an upper bound,
a few percent too long because paths must follow edges) and relaxes it with the simplex update of
the fast-marching/fast-iterative methods (Hopf–Lax minimum over each opposite face and its edges
of the linearly interpolated arrival time plus the straight distance), restricted to the nodes
whose neighbours changed. That update is exact for planar fronts, which is what makes the value
inside a hole equal the straight distance to the hull plane rather than a zig-zag along edges.
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import ConvexHull, Delaunay, cKDTree

from grasptool.errors import InputError
from grasptool.isolation import ChildCrashed, run_in_child
from grasptool.memory import check_allocation


@dataclass
class FreeSpace:
    nodes: np.ndarray  # (N,3); the first n_mesh rows are the mesh vertices in order
    tets: np.ndarray  # (M,4) tetrahedra of the free space only
    n_mesh: int
    method: str  # "tetgen" or "delaunay"
    note: str | None = None  # why TetGen's tetrahedralisation was not used, when it was asked for


@dataclass
class ConcavityField:
    mesh_vertices: np.ndarray
    mesh_faces: np.ndarray
    vertex_values: np.ndarray  # concavity (m) per mesh vertex, >= 0
    hull_equations: np.ndarray  # (F,4) outward planes n.x + d <= 0 inside
    hull_vertices: np.ndarray
    free: FreeSpace
    sweeps: int  # relaxation sweeps used
    dijkstra_values: np.ndarray  # per mesh vertex, before relaxation (for comparison)


# ----------------------------------------------------------------------------------- mesh


def _check_solid(points: np.ndarray, rel: float = 1e-6) -> None:
    """InputError for a cloud with no volume (too few points, all on a line or in a plane): no
    surface encloses it, and Qhull inside the normal orientation would fail with a precision error."""
    if len(points) < 4:
        raise InputError(f"the cloud has {len(points)} point(s); concavity needs a full cloud of a solid")
    centred = points - points.mean(axis=0)
    sv = np.linalg.svd(centred[:: max(1, len(points) // 20000)], compute_uv=False)
    if sv[0] == 0 or sv[2] <= rel * sv[0]:
        shape = "on one line" if sv[1] <= rel * sv[0] else "in one plane"
        raise InputError(f"all points lie {shape}: concavity needs a full cloud of a solid "
                         "(boundary grasps flat objects)")


def reconstruct_mesh(points: np.ndarray, normals: np.ndarray | None, method: str, *,
                     poisson_depth: int = 7, poisson_linear_fit: bool = False, density_quantile: float = 0.0,
                     bpa_radii_factors=(1.0, 2.0, 4.0), normal_k: int = 20,
                     target_vertices: int = 3000, decimate: str = "cluster",
                     cluster_voxel: float = 0.005) -> tuple[np.ndarray, np.ndarray]:
    """Triangle mesh of a full cloud: open3d Poisson or ball pivoting, then decimated (the
    free-space solve scales with the mesh; the analysis runs on the cloud itself). "cluster"
    merges vertices per voxel: well-shaped triangles, which TetGen recovers quickly (quadric
    decimation leaves slivers that can make it take seconds or fail); "quadric" keeps about
    `target_vertices`. Returns (vertices, faces)."""
    import open3d as o3d

    _check_solid(points)
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    if normals is None:
        pcd.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(normal_k))
        # a full cloud has no single viewpoint: orient along a spanning tree of the surface
        pcd.orient_normals_consistent_tangent_plane(normal_k)
        # ... whose overall sign is arbitrary: make most normals point away from the centroid
        n = np.asarray(pcd.normals)
        if np.einsum("ij,ij->i", n, points - points.mean(axis=0)).mean() < 0:
            pcd.normals = o3d.utility.Vector3dVector(-n)
    else:
        pcd.normals = o3d.utility.Vector3dVector(normals)
    if method == "poisson":
        # one thread: open3d's parallel Poisson solve differs in the last bits from run to run
        # (more threads measured: no less CPU, and no less wall time on a busy machine)
        mesh, dens = o3d.geometry.TriangleMesh.create_from_point_cloud_poisson(
            pcd, depth=poisson_depth, linear_fit=poisson_linear_fit, n_threads=1)
        if density_quantile > 0:
            dens = np.asarray(dens)
            mesh.remove_vertices_by_mask(dens < np.quantile(dens, density_quantile))
    elif method == "ball_pivoting":
        spacing = float(np.median(cKDTree(points).query(points, k=2)[0][:, 1]))
        radii = o3d.utility.DoubleVector([spacing * f for f in bpa_radii_factors])
        mesh = o3d.geometry.TriangleMesh.create_from_point_cloud_ball_pivoting(pcd, radii)
    else:  # validated by the config model; kept for library callers
        raise ValueError(f"unknown mesh method {method!r}")
    if len(mesh.triangles) == 0:
        raise InputError(f"mesh reconstruction ({method}) produced no triangles")
    if decimate == "cluster" and cluster_voxel > 0:
        v, f = clean_mesh(*_arrays(mesh.simplify_vertex_clustering(cluster_voxel)))
        if _watertight(v, f) or not _watertight(*_arrays(mesh)):
            return v, f
        # merging vertices across a wall thinner than the voxel opens holes, and a hole lets
        # distances run through the solid: decimate that mesh by edge collapses instead
        decimate, target_vertices = "quadric", len(v)
    if decimate == "quadric" and len(mesh.triangles) > 2 * int(target_vertices):
        mesh = mesh.simplify_quadric_decimation(2 * int(target_vertices))
    return clean_mesh(*_arrays(mesh))


def _arrays(mesh):
    return np.asarray(mesh.vertices), np.asarray(mesh.triangles)


def _watertight(v, f) -> bool:
    """Closed: every edge shared by exactly two triangles (open3d's is_watertight also runs a
    self-intersection test that takes seconds on a Poisson mesh)."""
    e = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    _, counts = np.unique(e[:, 0] * (int(f.max()) + 1) + e[:, 1], return_counts=True)
    return bool(np.all(counts == 2))


def clean_mesh(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Drop degenerate/duplicate triangles and unreferenced vertices (TetGen rejects them)."""
    import open3d as o3d

    m = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(np.asarray(vertices, float)),
                                  o3d.utility.Vector3iVector(np.asarray(faces, np.int32)))
    m.remove_duplicated_vertices()
    m.remove_degenerate_triangles()
    m.remove_duplicated_triangles()
    m.remove_non_manifold_edges()
    m.remove_unreferenced_vertices()
    v, f = np.asarray(m.vertices), np.asarray(m.triangles)
    # zero-area slivers survive remove_degenerate_triangles (it only drops repeated indices)
    a = np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1)
    keep = a > 1e-14
    if not keep.all():
        m.remove_triangles_by_mask(~keep)
        m.remove_unreferenced_vertices()
        v, f = np.asarray(m.vertices), np.asarray(m.triangles)
    if len(f) < 4:
        raise InputError("the reconstructed mesh is degenerate (fewer than 4 triangles)")
    return v.copy(), f.astype(np.int64)


# ----------------------------------------------------------------------------------- hull


def outer_hull(vertices: np.ndarray, margin: float, max_edge: float):
    """The convex hull (equations, for the signed distance) and a "proper outer" copy pushed
    out by `margin` and subdivided to `max_edge` (so the hull surface has nodes to start from).
    The margin keeps the hull's triangles off the mesh's: coplanar touching facets are what
    makes a constrained tetrahedralisation fail."""
    import trimesh

    hull = ConvexHull(vertices)
    hv = vertices[hull.vertices]
    c = hv.mean(axis=0)
    # push each hull vertex out along its direction from the centre so every face moves >= margin
    d = hv - c
    inner = -(c @ hull.equations[:, :3].T + hull.equations[:, 3]).max()  # centre-to-face minimum
    scale = 1.0 + margin / max(inner, 1e-9)
    outer = c + d * scale
    faces = np.searchsorted(hull.vertices, hull.simplices)
    ov, of = trimesh.remesh.subdivide_to_size(outer, faces, max_edge=max_edge, max_iter=12)
    return hull, np.asarray(ov, float), np.asarray(of, np.int64)


def hull_signed_distance(points: np.ndarray, equations: np.ndarray, hull: ConvexHull | None = None) -> np.ndarray:
    """Euclidean distance to the hull's boundary, positive inside, negative outside. With the
    `hull` itself it is exact (open3d ray-casting scene on its triangles: O(log F) per point);
    from the plane equations alone it is exact inside and a lower bound outside."""
    if hull is None:
        return -(points @ equations[:, :3].T + equations[:, 3]).max(axis=1)
    import open3d as o3d

    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(hull.points.astype(np.float32)),
                        o3d.core.Tensor(hull.simplices.astype(np.uint32)))
    q = o3d.core.Tensor(np.asarray(points, np.float32))
    d = scene.compute_distance(q).numpy().astype(float)
    inside = -(points @ equations[:, :3].T + equations[:, 3]).max(axis=1) if len(equations) < 64 else None
    if inside is None:  # the sign from the planes costs N x F; the ray-parity test is cheaper
        inside_mask = scene.compute_occupancy(q, nsamples=1).numpy() > 0.5
    else:
        inside_mask = inside > 0
    return np.where(inside_mask, d, -d)


# ----------------------------------------------------------------------------- free space


def free_space_samples(mv, mf, hull: ConvexHull, spacing: float, seed: int = 0) -> np.ndarray:
    """Jittered grid points inside the hull and outside the object, at least spacing/3 from the
    surface: extra nodes for the tetrahedralisation so long slivers between far-apart surface
    vertices do not dominate the distances (the update's error grows with element size)."""
    import open3d as o3d

    if spacing <= 0:
        return np.zeros((0, 3))
    lo, hi = mv.min(axis=0), mv.max(axis=0)
    axes = [np.arange(lo[i] + spacing / 2, hi[i], spacing) for i in range(3)]
    g = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    rng = np.random.default_rng(seed)
    g = g + rng.uniform(-0.2, 0.2, g.shape) * spacing  # jitter avoids co-spherical degeneracies
    g = g[hull_signed_distance(g, hull.equations, hull) > spacing / 3]
    if len(g) == 0:
        return g
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(mv.astype(np.float32)), o3d.core.Tensor(mf.astype(np.uint32)))
    sd = scene.compute_signed_distance(o3d.core.Tensor(g.astype(np.float32)), nsamples=3).numpy()
    return g[sd > spacing / 3]


@contextlib.contextmanager
def _quiet_stdout():
    """TetGen's C++ side prints "parsing switches" / "success" to the process's stdout even with
    the Q switch; keep it off ours (which may carry a command's output)."""
    sys.stdout.flush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)


@contextlib.contextmanager
def _scratch_cwd():
    """TetGen dumps the faces it rejects as tetgen-tmpfile_skipped.* into the working directory:
    run it in a throw-away one (commands run jobs in processes, not threads, so this is safe)."""
    here = os.getcwd()
    with tempfile.TemporaryDirectory(prefix="grasptool-tetgen-") as scratch:
        os.chdir(scratch)
        try:
            yield
        finally:
            os.chdir(here)


def free_space_tetgen(mv, mf, hv, hf, switches: str, extra: np.ndarray | None = None) -> FreeSpace:
    nm = len(mv)
    V = np.vstack([mv, hv] + ([extra] if extra is not None and len(extra) else []))
    F = np.vstack([mf, hf + nm]).astype(np.int32)
    with _scratch_cwd():
        nodes, elems = run_forked(_tetrahedralize, V, F, switches)
    nodes = np.asarray(nodes, float)
    elems = np.asarray(elems, np.int64)
    if len(elems) == 0:
        raise _TetgenFailed("no tetrahedra")
    if len(nodes) < len(V) or not np.allclose(nodes[:nm], mv):
        raise _TetgenFailed("input vertices were not kept in order")
    # The object's inside is what the ray-parity occupancy of the tetrahedra's centroids says,
    # not TetGen's region flood fill: a reconstruction with a small hole would let the flood run
    # into a wall and make paths through the solid (a mug's floor reached from below).
    return FreeSpace(nodes, elems[~_inside_mesh(mv, mf, nodes[elems].mean(axis=1))], nm, "tetgen")


def _tetrahedralize(V: np.ndarray, F: np.ndarray, switches: str):
    import tetgen

    try:
        with _quiet_stdout():
            nodes, elems, _, _ = tetgen.TetGen(V, F).tetrahedralize(switches=switches)
    except RuntimeError as exc:  # TetGen's own error exits ("Internal TetGen error within ...")
        raise _TetgenFailed(str(exc)) from None
    return np.asarray(nodes), np.asarray(elems)


def run_forked(fn, *args):
    """fn(*args) in a forked child process; a crash there raises _TetgenFailed here.

    Why: TetGen (-pY) gives up on 57 of the 240 evaluation clouds' surfaces (26 self-intersecting
    reconstructions, 30 internal errors in its boundary recovery), and on one of them
    (oatmeal_box, pose 2) it segfaults instead of reporting the error. No check of the input
    separates that one: its mesh and its hull each pass TetGen's self-intersection test, the
    hull alone meshes, and the hull with the interior samples fails although either half of a
    failing subset of them succeeds. The fork copies the inputs for free and the child sends
    back the same arrays, so nothing changes where TetGen works."""
    try:
        return run_in_child(fn, *args)
    except _TetgenFailed:
        raise
    except ChildCrashed as exc:
        raise _TetgenFailed(f"TetGen crashed ({exc.how})") from None
    except Exception as exc:  # anything else is a bug, not a mesh TetGen cannot handle
        raise RuntimeError(f"in the TetGen process: {type(exc).__name__}: {exc}") from exc


def _inside_mesh(mv, mf, points) -> np.ndarray:
    import open3d as o3d

    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(mv.astype(np.float32)), o3d.core.Tensor(mf.astype(np.uint32)))
    return scene.compute_occupancy(o3d.core.Tensor(np.asarray(points, np.float32)), nsamples=3).numpy() > 0.5


class _TetgenFailed(Exception):
    pass


def free_space_delaunay(mv, mf, hv, extra: np.ndarray | None = None) -> FreeSpace:
    """Unconstrained Delaunay of mesh + hull vertices; tetrahedra whose centroid is inside the
    mesh (open3d ray-casting occupancy) are the object and are dropped."""
    nm = len(mv)
    nodes = np.vstack([mv, hv] + ([extra] if extra is not None and len(extra) else []))
    tets = Delaunay(nodes).simplices.astype(np.int64)
    return FreeSpace(nodes, tets[~_inside_mesh(mv, mf, nodes[tets].mean(axis=1))], nm, "delaunay")


# ------------------------------------------------------------------------------ distances


def _edges(tets: np.ndarray) -> np.ndarray:
    e = np.vstack([tets[:, [i, j]] for i in range(4) for j in range(i + 1, 4)])
    e.sort(axis=1)
    # duplicates would add up in a sparse matrix; a 1-D key is much faster than unique(axis=0)
    n = int(tets.max()) + 1
    key = np.unique(e[:, 0] * n + e[:, 1])
    return np.column_stack([key // n, key % n])


def dijkstra_from(nodes: np.ndarray, tets: np.ndarray, sources: np.ndarray) -> np.ndarray:
    """Shortest edge-path length from any source node (multi-source via a virtual root)."""
    n = len(nodes)
    e = _edges(tets)
    w = np.linalg.norm(nodes[e[:, 0]] - nodes[e[:, 1]], axis=1)
    src = np.flatnonzero(sources)
    rows = np.concatenate([e[:, 0], e[:, 1], np.full(len(src), n)])
    cols = np.concatenate([e[:, 1], e[:, 0], src])
    # the root's edges weigh ~0 (an explicit 0 would be dropped as "no edge")
    vals = np.concatenate([w, w, np.full(len(src), 1e-15)])
    g = sp.csr_matrix((vals, (rows, cols)), shape=(n + 1, n + 1))
    return dijkstra(g, directed=True, indices=n)[:n]


def _dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Row-wise dot products of (M,3) arrays, summed x + y + z in that order (the same values
    as (u * v).sum(1) and np.linalg.norm's squares, without the (M,3) product array)."""
    return u[:, 0] * v[:, 0] + u[:, 1] * v[:, 1] + u[:, 2] * v[:, 2]


class _LocalSolver:
    """Precomputed geometry of every (tetrahedron, target vertex) pair for the simplex update."""

    def __init__(self, nodes: np.ndarray, tets: np.ndarray, entries: np.ndarray | None = None):
        # entry k = (tet, local vertex j): target t, opposite face (a, b, c); with `entries`,
        # only those of the 4M entries (each computed as it would be among all of them)
        opp = np.array([[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]])
        self.t = tets.T.reshape(-1)  # entries grouped by local vertex
        face = np.concatenate([tets[:, opp[j]] for j in range(4)])
        if entries is not None:
            self.t, face = self.t[entries], face[entries]
        self.a, self.b, self.c = face[:, 0], face[:, 1], face[:, 2]
        xt, xa, xb, xc = nodes[self.t], nodes[self.a], nodes[self.b], nodes[self.c]
        e1, e2, v = xb - xa, xc - xa, xt - xa
        g11, g12, g22 = _dot(e1, e1), _dot(e1, e2), _dot(e2, e2)
        det = g11 * g22 - g12 * g12
        ok = det > 1e-30 * np.maximum(g11 * g22, 1e-300)
        det = np.where(ok, det, 1.0)
        self.i11, self.i12, self.i22 = g22 / det, -g12 / det, g11 / det
        self.w1, self.w2 = _dot(e1, v), _dot(e2, v)
        nrm = np.cross(e1, e2)
        nn = np.sqrt(_dot(nrm, nrm))
        self.h = np.abs(_dot(nrm, v)) / np.where(nn > 0, nn, 1.0)  # height of t over the face
        self.face_ok = ok & (self.h > 0)
        # barycentric coordinates of t's foot on the face plane
        self.beta1 = self.i11 * self.w1 + self.i12 * self.w2
        self.beta2 = self.i12 * self.w1 + self.i22 * self.w2
        # edges (a,b), (a,c), (b,c) of the face seen from t: length, foot, height, and the
        # straight distances from t to the edge's start and end (the vertex updates: fixed
        # geometry, so computed once here rather than in every sweep)
        self.edges = []
        for xp, xq in ((xa, xb), (xa, xc), (xb, xc)):
            e = xq - xp
            w = xt - xp
            L = np.sqrt(_dot(e, e))
            s = _dot(w, e) / np.maximum(L, 1e-300)
            hh = np.sqrt(np.maximum(_dot(w, w) - s * s, 0.0))
            self.edges.append((L, s, hh, np.hypot(hh, s), np.hypot(hh, L - s)))
        # every candidate of an entry is at least min(ta, tb, tc) + h (a point of the face, whose
        # interpolated time is >= the smallest of its corners', plus a path at least the height
        # long); `bound_ok` marks the entries whose rounding stays far below half that height
        # (faces not slivers, tetrahedra not flat), so a sweep may skip them on that bound
        longest = np.sqrt(np.maximum(np.maximum(g11, g22), _dot(xc - xb, xc - xb)))
        self.bound_ok = ok & (det > 1e-8 * g11 * g22) & (self.h > 1e-6 * longest)

    def update(self, T: np.ndarray, k: np.ndarray) -> np.ndarray:
        """Candidate arrival time at the target of the entries `k` (inf when none)."""
        ta, tb, tc = T[self.a[k]], T[self.b[k]], T[self.c[k]]
        best = np.full(len(k), np.inf)
        with np.errstate(invalid="ignore", over="ignore"):
            for (tp, tq), (L, s, hh, to_p, to_q) in zip(((ta, tb), (ta, tc), (tb, tc)), self.edges):
                Lk, sk, hk = L[k], s[k], hh[k]
                # vertex updates (cover one-sided known edges)
                best = np.minimum(best, tp + to_p[k])
                best = np.minimum(best, tq + to_q[k])
                cc = (tq - tp) / Lk
                inner = np.abs(cc) < 1
                root = np.sqrt(np.maximum(1 - cc * cc, 1e-300))
                st = np.clip(sk - cc * hk / root, 0.0, Lk)
                val = tp + cc * st + np.hypot(hk, sk - st)
                best = np.where(inner & (val < best), val, best)
            d1, d2 = tb - ta, tc - ta
            i11, i12, i22 = self.i11[k], self.i12[k], self.i22[k]
            a1 = i11 * d1 + i12 * d2
            a2 = i12 * d1 + i22 * d2
            qn = a1 * d1 + a2 * d2  # |g_parallel|^2
            rt = np.sqrt(np.maximum(1 - qn, 1e-300))
            hk = self.h[k]
            sback = hk / rt
            l1 = self.beta1[k] - sback * a1
            l2 = self.beta2[k] - sback * a2
            val = ta + a1 * self.w1[k] + a2 * self.w2[k] + rt * hk
            ok = self.face_ok[k] & (qn < 1) & (l1 >= 0) & (l2 >= 0) & (l1 + l2 <= 1)
            best = np.where(ok & (val < best), val, best)
        return np.where(np.isnan(best), np.inf, best)


def eikonal_distance(nodes: np.ndarray, tets: np.ndarray, fixed: np.ndarray, fixed_values: np.ndarray,
                     initial: np.ndarray, lower: np.ndarray | None = None, max_sweeps: int = 200,
                     tol: float = 1e-9) -> tuple[np.ndarray, int]:
    """Relax `initial` (an upper bound, e.g. Dijkstra) to the solution of |∇T| = 1 on the
    tetrahedra with T = fixed_values on `fixed` nodes. Only entries touching a node that changed
    in the previous sweep are recomputed (fast iterative method).

    `lower` is a known lower bound (the straight-line distance to the hull): where two fronts
    meet (e.g. the middle of a hole, reached from above and below) linear interpolation across
    the ridge under-estimates, and the bound stops that error from spreading."""
    T = np.where(fixed, fixed_values, initial).astype(float)
    lower = np.full(len(nodes), -np.inf) if lower is None else np.where(fixed, -np.inf, lower)
    # only entries whose target is free are ever updated: the solver holds those alone
    solver = _LocalSolver(nodes, tets, np.flatnonzero(~fixed[tets.T.reshape(-1)]))
    changed = np.ones(len(nodes), bool)
    sweeps = 0
    for sweeps in range(1, max_sweeps + 1):
        active = np.flatnonzero(changed[solver.a] | changed[solver.b] | changed[solver.c])
        if active.size == 0:
            sweeps -= 1
            break
        active = _may_improve(solver, T, active)
        cand = solver.update(T, active)
        new = T.copy()
        np.minimum.at(new, solver.t[active], cand)
        new = np.maximum(new, lower)
        changed = new < T - tol
        T = new
        if not changed.any():
            break
    return T, sweeps


def _may_improve(solver: _LocalSolver, T: np.ndarray, k: np.ndarray) -> np.ndarray:
    """The entries of `k` that can lower their target's time: not those whose bound
    min(ta, tb, tc) + h/2 (see `_LocalSolver.bound_ok`) is above it already. Skipping those
    leaves every sweep's minimum, so T, exactly."""
    tmin = np.minimum(np.minimum(T[solver.a[k]], T[solver.b[k]]), T[solver.c[k]])
    tt = T[solver.t[k]]
    with np.errstate(invalid="ignore"):
        skip = solver.bound_ok[k] & (tmin + 0.5 * solver.h[k] > tt + 1e-12 * np.abs(tt))
    return k[~skip]


def _check_memory(vertices: np.ndarray, max_edge: float, spacing: float) -> None:
    """Refuse (exit 2) a hull subdivision or a free-space grid that cannot fit in memory: both
    grow with the object's size over a length in metres (a millimetre cloud: a million times)."""
    extent = np.ptp(vertices, axis=0)
    # the hull's area is at most the bounding box's; a subdivided triangle covers >= max_edge^2 / 10,
    # and each becomes a few tetrahedra, nodes and graph edges downstream (~1 kB in all)
    box_area = 2 * (extent[0] * extent[1] + extent[1] * extent[2] + extent[0] * extent[2])
    check_allocation("concavity", box_area / (0.1 * max_edge ** 2), 1000,
                     f"an outer hull of extent {np.round(extent, 3).tolist()} subdivided to {max_edge:g} edges")
    if spacing > 0:  # the jittered grid, its signed distances and the ray-casting copies (~200 B/point)
        check_allocation("concavity", float(np.prod(extent / spacing + 1)), 200,
                         f"a free-space grid of spacing {spacing:g} over extent {np.round(extent, 3).tolist()}")


def concavity_field(mesh_vertices: np.ndarray, mesh_faces: np.ndarray, *, hull_margin: float,
                    hull_max_edge: float, free_space: str = "tetgen", tetgen_switches: str = "pYQO0",
                    max_sweeps: int = 200, sample_spacing: float = 0.0, seed: int = 0,
                    timing: dict | None = None) -> ConcavityField:
    """Concavity of every mesh vertex: shortest distance from the convex hull through the free
    space (thesis 5.2.1). `timing` (if given) receives hull / tetrahedralisation / fast_marching."""
    import time

    timing = {} if timing is None else timing
    _check_memory(mesh_vertices, hull_max_edge, sample_spacing)
    t0 = time.perf_counter()
    hull, hv, hf = outer_hull(mesh_vertices, hull_margin, hull_max_edge)
    timing["hull"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    extra = free_space_samples(mesh_vertices, mesh_faces, hull, sample_spacing, seed)
    free, note = None, None
    if free_space == "tetgen":
        try:
            free = free_space_tetgen(mesh_vertices, mesh_faces, hv, hf, tetgen_switches, extra)
        except _TetgenFailed as exc:
            # e.g. a self-intersecting reconstruction, or TetGen crashed: fall back, say so
            note = str(exc)
    if free is None:
        free = free_space_delaunay(mesh_vertices, mesh_faces, hv, extra)
        if free_space == "tetgen":
            free.method, free.note = "delaunay (tetgen failed)", note
    timing["tetrahedralisation"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    phi = hull_signed_distance(free.nodes, hull.equations, hull)
    scale = float(np.ptp(mesh_vertices, axis=0).max())
    fixed = phi <= 1e-6 * scale  # on or outside the true hull: concavity is the (signed) hull distance
    init = dijkstra_from(free.nodes, free.tets, fixed)
    T, sweeps = eikonal_distance(free.nodes, free.tets, fixed, np.minimum(phi, 0.0), init, phi, max_sweeps)
    nm = free.n_mesh
    vals = T[:nm]
    # vertices no free tetrahedron reaches (closed inner cavities) are not concave from outside
    vals = np.where(np.isfinite(vals), np.maximum(vals, 0.0), 0.0)
    dij = np.where(np.isfinite(init[:nm]), init[:nm], 0.0)
    timing["fast_marching"] = time.perf_counter() - t0
    return ConcavityField(mesh_vertices, mesh_faces, vals, hull.equations, hull.points[hull.vertices],
                          free, sweeps, dij)


def values_at(points: np.ndarray, vertices: np.ndarray, faces: np.ndarray, values: np.ndarray,
              with_normals: bool = False):
    """Concavity of surface points: the value at the closest point of the mesh, interpolated
    over its triangle. (Nearest vertices would mix the two faces of a wall thinner than the
    mesh's edges, e.g. a mug's floor into its underside.) With `with_normals`, also that
    triangle's normal (outward for a consistently wound mesh)."""
    import open3d as o3d

    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(vertices.astype(np.float32)), o3d.core.Tensor(faces.astype(np.uint32)))
    ans = scene.compute_closest_points(o3d.core.Tensor(np.asarray(points, np.float32)))
    tri = ans["primitive_ids"].numpy().astype(np.int64)
    uv = ans["primitive_uvs"].numpy().astype(float)
    f = faces[tri]
    w0 = 1.0 - uv[:, 0] - uv[:, 1]
    vals = w0 * values[f[:, 0]] + uv[:, 0] * values[f[:, 1]] + uv[:, 1] * values[f[:, 2]]
    if not with_normals:
        return vals
    n = np.cross(vertices[f[:, 1]] - vertices[f[:, 0]], vertices[f[:, 2]] - vertices[f[:, 0]])
    return vals, n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
