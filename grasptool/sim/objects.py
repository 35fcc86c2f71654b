"""The object's mesh for the dynamics: loading, convex decomposition (cached), mass properties.

Convex meshes are used as one convex hull. Non-convex ones are decomposed once, by CoACD (default)
or pybullet's V-HACD (`decomposition.method`); the parts are cached as OBJ in the user's cache
folder (`grasptool cache info`; grasptool.cache), keyed by the mesh's sha256, scale, the method
and its parameters. `decomposition_fidelity` measures how far the parts
leave the true mesh (bench/bench_decomposition.py).
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from grasptool.cache import cache_dir
from grasptool.errors import InputError
from grasptool.io.meshes import load_mesh, read_obj_groups
from grasptool.sim.protocol import Decomposition, ObjectPhysics


@dataclass(frozen=True)
class CollisionMesh:
    """Files pybullet loads for one object, plus its mass properties in the mesh frame."""

    collision_file: Path  # OBJ: one convex hull, or several `o` parts (a compound)
    visual_file: Path
    n_parts: int
    convex: bool
    mass: float
    center_mass: np.ndarray  # (3,) in the mesh frame
    inertia_frame: np.ndarray  # (4,) xyzw: principal axes in the mesh frame
    inertia_diagonal: np.ndarray  # (3,) kg m^2
    extents: np.ndarray
    sha256: str


def sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def cache_dir_for(mesh_path: Path) -> Path:
    """The folder of the cached decompositions: the user's cache (grasptool.cache), never beside
    the mesh, which may sit in a read-only or installed folder. Files are keyed by the mesh's
    sha256, so one folder serves every mesh."""
    return cache_dir("meshes")


@contextlib.contextmanager
def quiet_stdout():
    """V-HACD prints its progress on the C stdout; keep the tool's stdout clean."""
    fd = os.dup(1)
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 1)
            yield
    finally:
        os.dup2(fd, 1)
        os.close(fd)


def decomposition_key(d: Decomposition) -> str:
    """The cache-file suffix naming the method and every parameter that changes its parts."""
    if d.method == "coacd":
        key = (f"coacd_t{d.threshold:g}_p{d.preprocess_resolution}_r{d.sample_resolution}"
               f"_m{d.mcts_iterations}_s{d.seed}")
        # named only when set, so the parts cached before these existed keep their names
        if d.max_convex_hull > 0:
            key += f"_h{d.max_convex_hull}"
        if d.max_ch_vertex is not None:
            key += f"_v{d.max_ch_vertex}"
        return key
    return f"vhacd_r{d.resolution}_c{d.concavity:g}_v{d.max_hulls_vertices}"


def decompose(src_obj: Path, out_obj: Path, params: Decomposition) -> None:
    """Write the convex parts of `src_obj` to `out_obj` (one `o` per part), by the configured method.
    Written to a temporary name first and renamed: parallel workers never read half a file."""
    tmp = out_obj.with_name(f".{out_obj.name}.{os.getpid()}.part.obj")
    try:
        (run_coacd if params.method == "coacd" else run_vhacd)(src_obj, tmp, params)
        if not tmp.exists() or tmp.stat().st_size == 0:
            raise InputError(f"{src_obj}: convex decomposition ({params.method}) produced no parts")
        os.replace(tmp, out_obj)
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink()


def run_vhacd(src_obj: Path, out_obj: Path, params: Decomposition) -> None:
    import pybullet

    fd, log = tempfile.mkstemp(suffix=".txt")
    os.close(fd)
    try:
        with quiet_stdout():
            pybullet.vhacd(str(src_obj), str(out_obj), log, resolution=params.resolution,
                           concavity=params.concavity, maxNumVerticesPerCH=params.max_hulls_vertices)
    finally:
        with contextlib.suppress(OSError):
            os.unlink(log)


def run_coacd(src_obj: Path, out_obj: Path, params: Decomposition) -> None:
    """CoACD (collision-aware: it cuts the mesh where a part's hull would leave the surface).
    Deterministic for a fixed seed."""
    try:
        import coacd
    except ImportError:
        raise InputError("decomposition.method 'coacd' needs the coacd package (pip install coacd), "
                         "or set decomposition.method: vhacd") from None
    import trimesh

    mesh = trimesh.load(src_obj, force="mesh", process=True)
    coacd.set_log_level("error")
    parts = coacd.run_coacd(coacd.Mesh(np.asarray(mesh.vertices), np.asarray(mesh.faces)),
                            threshold=params.threshold, preprocess_mode="auto",
                            preprocess_resolution=params.preprocess_resolution,
                            resolution=params.sample_resolution, mcts_iterations=params.mcts_iterations,
                            max_convex_hull=params.max_convex_hull if params.max_convex_hull > 0 else -1,
                            decimate=params.max_ch_vertex is not None,
                            max_ch_vertex=params.max_ch_vertex or 256, seed=params.seed)
    write_parts_obj(out_obj, [(np.asarray(v), np.asarray(f)) for v, f in parts])


def write_parts_obj(path: Path, parts) -> None:
    """An OBJ with one `o` group per (vertices, faces) part; pybullet makes each one a convex hull."""
    lines, base = [], 1
    for i, (v, f) in enumerate(parts):
        lines.append(f"o part{i}")
        lines += [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in v]
        lines += [f"f {a + base} {b + base} {c + base}" for a, b, c in f]
        base += len(v)
    path.write_text("\n".join(lines) + "\n")


def read_parts_obj(path: Path) -> list[np.ndarray]:
    """The vertices of each `o`/`g` group of an OBJ: what pybullet turns into one convex hull each."""
    verts, groups, current = [], [], set()
    for line in Path(path).read_text().splitlines():
        tag, _, rest = line.partition(" ")
        if tag == "v":
            verts.append([float(x) for x in rest.split()[:3]])
        elif tag == "f":
            # OBJ indices are 1-based; negative ones count back from the last vertex read so far
            current.update(i - 1 if i > 0 else len(verts) + i for i in (int(t.split("/")[0]) for t in rest.split()))
        elif tag in ("o", "g") and current:
            groups.append(current)
            current = set()
    if current:
        groups.append(current)
    v = np.asarray(verts, float)
    return [v[sorted(g)] for g in groups]


_LOADED: dict[tuple, CollisionMesh] = {}  # this process's collision meshes, by file state and settings


def collision_mesh(mesh_path: str | Path, physics: ObjectPhysics, scale: float = 1.0) -> CollisionMesh:
    """The object's collision files and mass properties (decomposed and cached on first use).
    Kept for the process, keyed by the mesh file's path, size and mtime, the scale, the physics
    and the cache folder: `evaluate` builds a simulator per pose and algorithm. Made again when a cached file
    went missing."""
    if not Path(mesh_path).is_file():
        return _collision_mesh(Path(mesh_path), physics, scale)  # says what is wrong with it
    st = os.stat(mesh_path)
    key = (str(Path(mesh_path).resolve()), st.st_size, st.st_mtime_ns, float(scale), physics.model_dump_json(),
           str(cache_dir_for(Path(mesh_path))))
    hit = _LOADED.get(key)
    if hit is None or not (hit.collision_file.exists() and hit.visual_file.exists()):
        hit = _LOADED[key] = _collision_mesh(Path(mesh_path), physics, scale)
    return hit


def _collision_mesh(mesh_path: Path, physics: ObjectPhysics, scale: float) -> CollisionMesh:
    mesh_path = Path(mesh_path)
    mesh = load_mesh(mesh_path, scale)
    digest = sha256_file(mesh_path)
    d = physics.decomposition
    key = f"{digest[:24]}_s{scale:g}"
    cache = cache_dir_for(mesh_path)
    visual = cache / f"{key}.obj"
    if not visual.exists():
        tmp = visual.with_name(f".{visual.name}.{os.getpid()}.part.obj")
        mesh.export(tmp)
        os.replace(tmp, visual)
    # trimesh's is_convex needs a closed surface; an open scan mesh is decomposed instead
    convex = bool(mesh.is_watertight and mesh.is_convex)
    parts = None if convex else own_convex_parts(mesh_path, scale)
    solid = None
    if convex:
        coll, n_parts = visual, 1
    elif parts is not None:
        # the file is its own decomposition (pybullet collides each group as its hull)
        coll = cache / f"{key}_own_parts.obj"
        if not coll.exists():
            tmp = coll.with_name(f".{coll.name}.{os.getpid()}.part.obj")
            write_parts_obj(tmp, [(p.vertices, p.faces) for p in parts])
            os.replace(tmp, coll)
        n_parts = len(parts)
        solid = union_of_parts(parts)
    else:
        coll = cache / f"{key}_{decomposition_key(d)}.obj"
        if not coll.exists():
            decompose(visual, coll, d)
        n_parts = max(len(read_parts_obj(coll)), 1)
    mass, com, frame, diag = _mass_properties(solid if solid is not None else mesh, physics)
    return CollisionMesh(coll, visual, n_parts, convex, mass, com, frame, diag,
                         np.asarray(mesh.extents, float), digest)


def own_convex_parts(mesh_path: Path, scale: float = 1.0, max_groups: int = 512):
    """The parts of an OBJ made of several closed convex `o`/`g` groups (as pybullet_data's
    random_urdfs are, and as pybullet collides them: one hull per group), scaled, as
    trimesh meshes; None for any other mesh, which is decomposed as usual. Such a mesh is its own
    convex decomposition, exact where CoACD would take 20-90 s per object and only approximate it."""
    import trimesh

    if Path(mesh_path).suffix.lower() != ".obj":
        return None
    text = Path(mesh_path).read_text(encoding="utf-8", errors="replace")
    n_groups = sum(1 for line in text.splitlines() if line[:2] in ("o ", "g "))
    if not 2 <= n_groups <= max_groups:
        return None
    parts = []
    for v, f in read_obj_groups(Path(mesh_path)):
        part = trimesh.Trimesh(v * scale, f, process=True)
        if not (part.is_watertight and part.is_convex):
            return None
        parts.append(part)
    return parts if len(parts) >= 2 else None


def union_of_parts(parts):
    """The solid the overlapping parts make together (their boolean union), for the mass
    properties: the parts' summed volumes would count each overlap twice."""
    import trimesh

    try:
        solid = trimesh.boolean.union(list(parts), engine="manifold")
    except Exception:  # noqa: BLE001 - no union: the concatenated parts still give a mass estimate
        return trimesh.util.concatenate(list(parts))
    return solid if solid.is_watertight and solid.volume > 0 else trimesh.util.concatenate(list(parts))


@dataclass(frozen=True)
class Fidelity:
    """How far a decomposition's parts leave the true mesh (what a grasp checked on the true mesh
    may hit in the simulation). Distances in metres, volumes relative to the mesh's volume."""

    n_parts: int
    outward_max: float  # largest distance of a part-surface point outside the mesh to its surface
    outward_p99: float  # 99th percentile over all part-surface samples (inside ones count 0)
    volume_ratio: float  # volume of the union of the parts / volume of the mesh
    volume_outside: float  # part volume outside the mesh / mesh volume
    volume_missed: float  # mesh volume no part covers / mesh volume


def winding_number(mesh, points: np.ndarray, chunk: int = 2000) -> np.ndarray:
    """Generalised winding number (Jacobson et al. 2013): ~1 inside, ~0 outside, and still
    meaningful for a mesh with holes or open seams, where ray parity is not."""
    tri = np.asarray(mesh.triangles, float)
    out = np.empty(len(points))
    for i in range(0, len(points), chunk):
        a, b, c = (tri[None, :, k, :] - points[i:i + chunk, None, :] for k in range(3))
        la, lb, lc = (np.linalg.norm(x, axis=-1) for x in (a, b, c))
        det = np.einsum("...i,...i", a, np.cross(b, c))
        den = la * lb * lc + np.einsum("...i,...i", a, b) * lc + np.einsum("...i,...i", b, c) * la \
            + np.einsum("...i,...i", c, a) * lb
        out[i:i + chunk] = np.arctan2(det, den).sum(axis=1) / (2 * np.pi)
    return out


class _MeshQuery:
    """Inside tests and surface distances against the true mesh."""

    def __init__(self, mesh):
        import open3d as o3d

        self.mesh = mesh
        self.scene = o3d.t.geometry.RaycastingScene()
        self.scene.add_triangles(o3d.core.Tensor(np.asarray(mesh.vertices, np.float32)),
                                 o3d.core.Tensor(np.asarray(mesh.faces, np.uint32)))
        self._o3d = o3d

    def inside(self, points: np.ndarray) -> np.ndarray:
        if self.mesh.is_watertight:  # ray parity is exact and fast on a closed surface
            q = self._o3d.core.Tensor(np.asarray(points, np.float32))
            return self.scene.compute_occupancy(q, nsamples=3).numpy() > 0.5
        return winding_number(self.mesh, np.asarray(points, float)) > 0.5

    def distance(self, points: np.ndarray) -> np.ndarray:
        q = self._o3d.core.Tensor(np.asarray(points, np.float32))
        return self.scene.compute_distance(q).numpy().astype(float)


def decomposition_fidelity(mesh, parts_file: Path, n_surface: int = 20000, n_volume: int = 200000,
                           seed: int = 0) -> Fidelity:
    """Sample the parts' convex hulls (as pybullet builds them) and measure how far they leave `mesh`."""
    import trimesh
    from scipy.spatial import ConvexHull

    hull_pts = read_parts_obj(parts_file)
    hulls = [trimesh.convex.convex_hull(v) for v in hull_pts]
    query = _MeshQuery(mesh)
    surface = trimesh.util.concatenate(hulls)
    pts, _ = trimesh.sample.sample_surface(surface, n_surface, seed=seed)
    outward = np.where(query.inside(pts), 0.0, query.distance(pts))
    # volumes by Monte Carlo over the common bounding box: union of hulls vs the mesh
    lo = np.minimum(surface.bounds[0], mesh.bounds[0])
    hi = np.maximum(surface.bounds[1], mesh.bounds[1])
    grid = np.random.default_rng(seed).uniform(lo, hi, (n_volume, 3))
    in_parts = np.zeros(n_volume, bool)
    for v in hull_pts:
        eq = ConvexHull(v).equations  # n.x + d <= 0 inside
        in_parts |= (grid @ eq[:, :3].T + eq[:, 3] <= 1e-9).all(axis=1)
    in_mesh = query.inside(grid)
    n_mesh = max(int(in_mesh.sum()), 1)
    return Fidelity(len(hulls), float(outward.max()), float(np.percentile(outward, 99)),
                    float(in_parts.sum() / n_mesh), float((in_parts & ~in_mesh).sum() / n_mesh),
                    float((in_mesh & ~in_parts).sum() / n_mesh))


def _mass_properties(mesh, physics: ObjectPhysics):
    """Mass, centre of mass and principal inertia. Open meshes use their convex hull's volume."""
    from scipy.spatial.transform import Rotation

    solid = mesh if (mesh.is_watertight and mesh.volume > 0) else mesh.convex_hull
    volume = float(solid.volume)
    mass = physics.mass if physics.mass is not None else physics.density * volume
    com = np.asarray(solid.center_mass, float)
    inertia = np.asarray(solid.moment_inertia, float) * (mass / max(float(solid.mass), 1e-12))
    vals, vecs = np.linalg.eigh(inertia)
    if np.linalg.det(vecs) < 0:
        vecs[:, 0] = -vecs[:, 0]
    vals = np.maximum(vals, 1e-8)
    return float(mass), com, Rotation.from_matrix(vecs).as_quat(), vals


def add_table(p, physics: ObjectPhysics, xy, top_z: float, visual: bool = False) -> int:
    """The table box (top face at `top_z`, centred under `xy`) in pybullet client `p`."""
    size = np.asarray(physics.table_size, float)
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=(size / 2).tolist())
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=(size / 2).tolist(), rgbaColor=[0.6, 0.5, 0.4, 1]) \
        if visual else -1
    table = p.createMultiBody(0, col, vis, basePosition=[float(xy[0]), float(xy[1]), top_z - size[2] / 2])
    p.changeDynamics(table, -1, lateralFriction=physics.table_friction)
    return table


def add_object(p, m: CollisionMesh, physics: ObjectPhysics, position, quaternion, visual: bool = False) -> int:
    """The object as a rigid body whose mesh frame is at `position`/`quaternion` (xyzw), with its
    mass properties and friction. pybullet then reports the body's pose as its inertial frame."""
    col = p.createCollisionShape(p.GEOM_MESH, fileName=str(m.collision_file))
    vis = p.createVisualShape(p.GEOM_MESH, fileName=str(m.visual_file), rgbaColor=[0.2, 0.5, 0.8, 1]) \
        if visual else -1
    body = p.createMultiBody(m.mass, col, vis, basePosition=[float(v) for v in position],
                             baseOrientation=[float(v) for v in quaternion],
                             baseInertialFramePosition=m.center_mass.tolist(),
                             baseInertialFrameOrientation=m.inertia_frame.tolist())
    p.changeDynamics(body, -1, lateralFriction=physics.lateral_friction, spinningFriction=physics.spinning_friction,
                     rollingFriction=physics.rolling_friction, restitution=physics.restitution,
                     localInertiaDiagonal=m.inertia_diagonal.tolist())
    return body


def mesh_pose(p, body: int, m: CollisionMesh):
    """The body's mesh-frame pose (position, xyzw): pybullet reports a body's inertial frame."""
    pos, orn = p.getBasePositionAndOrientation(body)
    inv_p, inv_q = p.invertTransform(m.center_mass.tolist(), m.inertia_frame.tolist())
    return p.multiplyTransforms(pos, orn, inv_p, inv_q)
