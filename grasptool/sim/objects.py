"""The object's mesh for the dynamics: loading, convex decomposition (cached), mass properties.

Convex meshes are used as one convex hull. Non-convex ones go through pybullet's V-HACD once;
the parts are cached as OBJ in `.grasptool-cache/` next to the mesh (or in the user cache when
that folder is not writable), keyed by the mesh's sha256 and the decomposition parameters.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from grasptool.errors import InputError
from grasptool.io.meshes import load_mesh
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
    """`.grasptool-cache/` beside the mesh, else the user's cache folder."""
    here = mesh_path.resolve().parent / ".grasptool-cache"
    with contextlib.suppress(OSError):
        here.mkdir(exist_ok=True)
        if os.access(here, os.W_OK):
            return here
    home = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "grasptool" / "meshes"
    home.mkdir(parents=True, exist_ok=True)
    return home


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


def run_vhacd(src_obj: Path, out_obj: Path, params: Decomposition) -> None:
    import pybullet

    fd, log = tempfile.mkstemp(suffix=".txt")
    os.close(fd)
    tmp = out_obj.with_name(f".{out_obj.name}.{os.getpid()}.part.obj")
    try:
        with quiet_stdout():
            pybullet.vhacd(str(src_obj), str(tmp), log, resolution=params.resolution,
                           concavity=params.concavity, maxNumVerticesPerCH=params.max_hulls_vertices)
        if not tmp.exists() or tmp.stat().st_size == 0:
            raise InputError(f"{src_obj}: convex decomposition (V-HACD) produced no parts")
        os.replace(tmp, out_obj)  # atomic: parallel workers never read half a file
    finally:
        with contextlib.suppress(OSError):
            os.unlink(log)
        with contextlib.suppress(OSError):
            tmp.unlink()


def collision_mesh(mesh_path: str | Path, physics: ObjectPhysics, scale: float = 1.0) -> CollisionMesh:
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
    if convex:
        coll, n_parts = visual, 1
    else:
        coll = cache / f"{key}_vhacd_r{d.resolution}_c{d.concavity:g}_v{d.max_hulls_vertices}.obj"
        if not coll.exists():
            run_vhacd(visual, coll, d)
        n_parts = max(coll.read_text().count("\no "), 1)
    mass, com, frame, diag = _mass_properties(mesh, physics)
    return CollisionMesh(coll, visual, n_parts, convex, mass, com, frame, diag,
                         np.asarray(mesh.extents, float), digest)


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
