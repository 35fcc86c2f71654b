"""The scene context: where a cloud's sensor was, which way is up, and where the table is.

One typed object, the same for every grasp algorithm (DESIGN.md, "Scene context"). It is made
once per input by `resolve_scene` from, in this order of precedence:

1. the command line (`--camera-pose`, `--extrinsics`, `--scene FILE`),
2. the file (PCD VIEWPOINT, PLY comments, the MCAP TF tree),
3. `segment`'s sidecar beside the input (`<cloud>.segment.json`),
4. the data: the dominant supporting plane, oriented to the side the objects stand on.

Each field records where it came from (`given`, `extrinsics`, `tf`, `file`, `segment`,
`estimated`, `default`), and every grasp JSON carries the whole context.

Algorithms run in the scene's *working frame* (`SceneContext.working_frame`): z along up, the
origin on the table below the sensor, x along the sensor's horizontal viewing direction. The
frame depends only on the scene itself, so the same scene seen in a camera frame or a world frame
gives the same working cloud and the same grasps, mapped back.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from grasptool.cloud import Cloud
from grasptool.errors import InputError
from grasptool.geometry import rotations
from grasptool.geometry.planes import fit_plane_ransac

SCHEMA_ID = "grasptool.scene/1"
SOURCES = ("given", "extrinsics", "tf", "file", "segment", "estimated", "default", "none")


def quat_to_matrix(q) -> np.ndarray:
    """Rotation matrix of a unit quaternion (x, y, z, w)."""
    x, y, z, w = np.asarray(q, float) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def matrix_to_quat(r) -> np.ndarray:
    """Unit quaternion (x, y, z, w) of a rotation matrix, w >= 0."""
    q = rotations.matrix_to_quat(np.asarray(r, float))
    return -q if q[3] < 0 else q


def rigid(rotation, translation) -> np.ndarray:
    t = np.eye(4)
    t[:3, :3] = rotation
    t[:3, 3] = translation
    return t


def transform_cloud(cloud: Cloud, transform: np.ndarray, frame: str | None = None) -> Cloud:
    """The cloud with its points, normals and sensor pose mapped by the 4x4 `transform`."""
    r, t = transform[:3, :3], transform[:3, 3]
    return replace(
        cloud,
        # einsum, not `@`: a (N,3)x(3,3) product gains nothing from BLAS threads and on a busy
        # machine pays for them (10 M points: 1.5 s against 8 s measured)
        points=np.einsum("ij,nj->ni", r, cloud.points) + t,
        normals=None if cloud.normals is None else np.einsum("ij,nj->ni", r, cloud.normals),
        viewpoint=r @ cloud.viewpoint + t,
        viewpoint_rotation=matrix_to_quat(r @ quat_to_matrix(cloud.viewpoint_rotation)),
        frame=cloud.frame if frame is None else frame,
    )


@dataclass(frozen=True)
class SceneContext:
    """Everything an algorithm needs to know about the scene beyond the object's points.

    Attributes
    ----------
    frame : str
        Frame of the cloud the context belongs to; every vector below is in it.
    viewpoint : (3,) float
        Sensor origin (m).
    sensor_rotation : (4,) float
        Sensor orientation, quaternion (x, y, z, w), optical convention (z forward, y down).
    up : (3,) float or None
        Unit vector against gravity; None when nothing tells it.
    table : (4,) float or None
        Support plane [a, b, c, d], (a, b, c) the unit normal along `up`: a·x + b·y + c·z + d is
        the height above the table.
    units : str
        Always "m" once loaded; `scale` is the factor that was applied to the file's numbers.
    sources : dict
        Where each of viewpoint, up and table came from (see SOURCES).
    """

    frame: str = "camera"
    viewpoint: np.ndarray = field(default_factory=lambda: np.zeros(3))
    sensor_rotation: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 0.0, 1.0]))
    up: np.ndarray | None = None
    table: np.ndarray | None = None
    units: str = "m"
    scale: float = 1.0
    sources: dict = field(default_factory=lambda: {"viewpoint": "default", "up": "none", "table": "none"})

    def __post_init__(self):
        object.__setattr__(self, "viewpoint", np.asarray(self.viewpoint, float).reshape(3))
        object.__setattr__(self, "sensor_rotation", np.asarray(self.sensor_rotation, float).reshape(4))
        if self.up is not None:
            up = np.asarray(self.up, float).reshape(3)
            object.__setattr__(self, "up", up / np.linalg.norm(up))
        if self.table is not None:
            plane = np.asarray(self.table, float).reshape(4)
            plane = plane / np.linalg.norm(plane[:3])
            if self.up is not None and plane[:3] @ self.up < 0:
                plane = -plane
            object.__setattr__(self, "table", plane)

    def with_table(self, normal, offset: float, source: str) -> "SceneContext":
        """The context with a table found by `source` (its normal turned along up; up taken
        from the table when nothing else told it)."""
        p = np.r_[np.asarray(normal, float), float(offset)]
        up = self.up if self.up is not None else p[:3]
        if p[:3] @ up < 0:
            p = -p
        return replace(self, table=p, up=up, sources={**self.sources, "table": source,
                                                      "up": self.sources.get("up") if self.up is not None else source})

    @property
    def table_plane(self) -> list[float] | None:
        return None if self.table is None else [float(v) for v in self.table]

    def height(self, points: np.ndarray) -> np.ndarray:
        """Signed height of points above the table (m)."""
        return np.asarray(points) @ self.table[:3] + self.table[3]

    # -- frames -------------------------------------------------------------------------
    def working_frame(self) -> np.ndarray | None:
        """4x4 pose of the working frame in `frame` (None without a table): z = up, origin =
        the table point below the sensor, x = the sensor's viewing direction on the table."""
        if self.table is None:
            return None
        z = self.table[:3]
        origin = self.viewpoint - self.height(self.viewpoint[None])[0] * z
        r = quat_to_matrix(self.sensor_rotation)
        for axis in (r[:, 2], r[:, 0], np.eye(3)[int(np.argmin(np.abs(z)))]):
            x = axis - (axis @ z) * z
            if np.linalg.norm(x) > 0.05:  # a sensor looking straight down: take its x axis
                break
        x /= np.linalg.norm(x)
        return rigid(np.column_stack([x, np.cross(z, x), z]), origin)

    def transformed(self, transform: np.ndarray, frame: str) -> "SceneContext":
        """The same context expressed in another frame (`transform` maps old coordinates to new)."""
        r, t = transform[:3, :3], transform[:3, 3]
        table = None
        if self.table is not None:
            n = r @ self.table[:3]
            table = np.r_[n, self.table[3] - n @ t]
        return replace(self, frame=frame, viewpoint=r @ self.viewpoint + t,
                       sensor_rotation=matrix_to_quat(r @ quat_to_matrix(self.sensor_rotation)),
                       up=None if self.up is None else r @ self.up, table=table)

    # -- JSON ---------------------------------------------------------------------------
    def to_json(self) -> dict:
        def vec(v):
            return None if v is None else [round(float(x), 9) for x in v]

        return {"schema": SCHEMA_ID, "frame": self.frame, "viewpoint": vec(self.viewpoint),
                "sensor_rotation": vec(self.sensor_rotation), "up": vec(self.up), "table": vec(self.table),
                "units": self.units, "scale": self.scale, "sources": dict(self.sources)}

    @staticmethod
    def from_json(doc: dict) -> "SceneContext":
        if not isinstance(doc, dict) or doc.get("schema") != SCHEMA_ID:
            raise InputError(f"not a scene context (schema {doc.get('schema') if isinstance(doc, dict) else None!r}, "
                             f"expected {SCHEMA_ID!r})")
        unknown = {str(v) for v in (doc.get("sources") or {}).values()} - set(SOURCES)
        if unknown:
            raise InputError(f"scene context: unknown source(s) {', '.join(sorted(unknown))} (known: {', '.join(SOURCES)})")
        try:
            return SceneContext(
                frame=str(doc.get("frame", "camera")), viewpoint=doc.get("viewpoint") or [0, 0, 0],
                sensor_rotation=doc.get("sensor_rotation") or [0, 0, 0, 1], up=doc.get("up"), table=doc.get("table"),
                units=str(doc.get("units", "m")), scale=float(doc.get("scale", 1.0)),
                sources={"viewpoint": "default", "up": "none", "table": "none", **(doc.get("sources") or {})})
        except (TypeError, ValueError) as exc:
            raise InputError(f"invalid scene context: {exc}") from None


# -- estimation -----------------------------------------------------------------------------
@dataclass(frozen=True)
class SupportEstimate:
    """A candidate table of `estimate_support` and what it was judged by (not cshape's
    SupportPlane, the table its search uses)."""

    plane: np.ndarray  # [a, b, c, d], normal towards the side the objects stand on
    supported: int  # points standing on it (within reach above it, over its footprint)
    inliers: int


def _plane_axes(n):
    u = np.cross(n, np.eye(3)[int(np.argmin(np.abs(n)))])
    u /= np.linalg.norm(u)
    return u, np.cross(n, u)


def _supported(points, plane, inlier_pts, reach: float, min_extent: float = 0.25) -> int:
    """How many points stand on the plane: within `reach` above it, over its footprint; 0 unless
    the plane is a table around them: at least `min_extent` (m) across, 1.2 times the extent of
    what stands on it, and a surface filling its extent (a flat face, a strip of the object, or
    the lines where a plane cuts a curved object are not)."""
    n = plane[:3]
    h = points @ n + plane[3]
    u, v = _plane_axes(n)
    iu, iv = inlier_pts @ u, inlier_pts @ v
    (lo_u, hi_u), (lo_v, hi_v) = np.percentile(iu, [2, 98]), np.percentile(iv, [2, 98])
    if min(hi_u - lo_u, hi_v - lo_v) < min_extent:  # no sensor sees a table through a keyhole
        return 0
    pu, pv = points @ u, points @ v
    on = (h > 0.01) & (h < reach) & (pu >= lo_u) & (pu <= hi_u) & (pv >= lo_v) & (pv <= hi_v)
    if on.sum() < max(50, 0.005 * len(points)):
        return 0
    (su0, su1), (sv0, sv1) = np.percentile(pu[on], [2, 98]), np.percentile(pv[on], [2, 98])
    if (hi_u - lo_u) * (hi_v - lo_v) < 1.2 * (su1 - su0) * (sv1 - sv0):
        return 0
    cell = 0.01
    cols = np.floor((np.c_[iu, iv] - [lo_u, lo_v]) / cell).astype(np.int64)
    inside = (cols >= 0).all(axis=1) & (cols[:, 0] <= (hi_u - lo_u) / cell) & (cols[:, 1] <= (hi_v - lo_v) / cell)
    occupied = len(np.unique(cols[inside], axis=0))
    cells = (np.floor((hi_u - lo_u) / cell) + 1) * (np.floor((hi_v - lo_v) / cell) + 1)
    shadow = (su1 - su0) * (sv1 - sv0) / cell**2
    if occupied < 0.5 * max(cells - shadow, 1.0):
        return 0
    return int(on.sum())


def estimate_support(points: np.ndarray, seed: int = 0, max_planes: int = 3, reach: float = 0.35,
                     min_fraction: float = 0.15, threshold: float = 0.006,
                     viewpoint: np.ndarray | None = None) -> SupportEstimate | None:
    """The dominant supporting plane of a scene and the side objects stand on.

    Up to `max_planes` planes are found by sequential RANSAC; each is scored by the points that
    stand on it: within `reach` above it, over its footprint, on either side. The plane with the
    most such points wins and its normal is turned to their side. A wall behind the objects
    scores few (they stand away from it). With a known `viewpoint` only the side facing the
    sensor counts (a sensor sees a table's top). A table holds at least `min_fraction` of the
    points and half as many as stand on it; an object cloud without a table gets None."""
    pts = np.asarray(points, float)
    if len(pts) > 60000:  # the estimate needs the shape, not every point
        pts = pts[np.random.default_rng(seed).choice(len(pts), 60000, replace=False)]
    rng = np.random.default_rng(seed)
    remaining = np.ones(len(pts), bool)
    best: SupportEstimate | None = None
    for _ in range(max_planes):
        idx = np.flatnonzero(remaining)
        if len(idx) < max(50, min_fraction * len(pts)):
            break
        # segmentation's table fit (perception/segment.py: TableRemoval's defaults), 600 hypotheses
        fit = fit_plane_ransac(pts[idx], threshold, 600, rng, towards=pts[idx].mean(axis=0))
        if fit is None:
            break
        plane = fit.plane
        h = pts @ plane.normal + plane.offset
        inl = remaining & (np.abs(h) <= threshold)
        if inl.sum() < min_fraction * len(pts):
            break
        remaining &= ~inl
        p = np.r_[plane.normal, plane.offset]
        if viewpoint is not None and np.asarray(viewpoint) @ p[:3] + p[3] < 0:
            p = -p
        above = _supported(pts, p, pts[inl], reach)
        below = 0 if viewpoint is not None else _supported(pts, -p, pts[inl], reach)
        cand = SupportEstimate(p if above >= below else -p, int(max(above, below)), int(inl.sum()))
        if cand.inliers < 0.5 * cand.supported:
            continue
        if cand.supported and (best is None or cand.supported > best.supported):
            best = cand
    return best


def _origin_plausible(points: np.ndarray, viewpoint: np.ndarray, plane: np.ndarray | None) -> bool:
    """Whether a sensor could stand at `viewpoint`: above the table and not among the points."""
    if plane is not None and viewpoint @ plane[:3] + plane[3] <= 0.02:
        return False
    # one query point: a scan of squared distances, axis by axis (a k-d tree of 10 M points
    # would take longer to build than the whole segmentation)
    d2 = np.zeros(len(points))
    for j in range(3):
        d2 += (points[:, j] - viewpoint[j]) ** 2
    return bool(d2.min() > 0.1 ** 2) if len(points) else True


def resolve_scene(cloud: Cloud, *, scene: SceneContext | None = None, sidecar: dict | None = None,
                  estimate: bool = True, seed: int = 0, warn=None) -> SceneContext:
    """The scene context of `cloud`, from (in order) a given context, the cloud's own frame data
    and `segment`'s sidecar, else estimated from the points.

    Parameters
    ----------
    cloud : Cloud
        The input cloud, already in its final frame (after any camera pose or TF).
    scene : SceneContext, optional
        A context given on the command line (`--scene`); used as it is, in its frame.
    sidecar : dict, optional
        The `grasptool.segment/1` document written beside the cloud; its `scene` is used.
    estimate : bool
        Estimate up and the table from the points when nothing else tells them.
    warn : callable, optional
        Called with one line for each assumption made from the data.
    """
    warn = warn or (lambda msg: None)
    if scene is not None:
        return scene
    if sidecar is not None and isinstance(sidecar.get("scene"), dict):
        got = SceneContext.from_json(sidecar["scene"])
        if got.frame == cloud.frame:
            return replace(got, sources={**got.sources, "table": "segment" if got.table is not None else "none",
                                         "up": got.sources.get("up") if got.up is not None else "none"})
    vp_source = getattr(cloud, "viewpoint_source", "default")
    if vp_source == "default" and (np.any(cloud.viewpoint != 0) or np.any(cloud.viewpoint_rotation[:3] != 0)):
        vp_source = "file"  # an in-memory cloud (a render, a library caller) that has one
    up, up_source = getattr(cloud, "frame_up", None), getattr(cloud, "frame_up_source", "none")
    ctx = SceneContext(frame=cloud.frame, viewpoint=cloud.viewpoint, sensor_rotation=cloud.viewpoint_rotation,
                       up=up, units="m", scale=float(getattr(cloud, "scale", 1.0)),
                       sources={"viewpoint": vp_source, "up": up_source if up is not None else "none", "table": "none"})
    if not estimate or len(cloud) < 100:
        return ctx
    support = estimate_support(cloud.points, seed=seed, viewpoint=None if vp_source == "default" else cloud.viewpoint)
    if support is None:
        if vp_source == "default" and not _origin_plausible(cloud.points, cloud.viewpoint, None):
            warn(f"{cloud.source or 'cloud'}: no sensor viewpoint in the file and the origin lies among the points, "
                 f"so it cannot be the sensor; pass --viewpoint X,Y,Z (or --camera-pose) for algorithms that use it")
        return ctx
    plane = support.plane
    if up is not None:
        # the frame tells up: keep the plane only when it is level, oriented along up
        if abs(plane[:3] @ up) < math.cos(math.radians(25)):
            return ctx
        if plane[:3] @ up < 0:
            plane = -plane
        return replace(ctx, table=plane, sources={**ctx.sources, "table": "estimated"})
    if vp_source != "default":
        # a known sensor sees the table's top: turn the normal towards it
        if cloud.viewpoint @ plane[:3] + plane[3] < 0:
            plane = -plane
        return replace(ctx, up=plane[:3], table=plane, sources={**ctx.sources, "up": "estimated", "table": "estimated"})
    # no viewpoint in the file: up is the side the objects stand on; the origin is kept as the
    # sensor only where a sensor could be
    ctx = replace(ctx, up=plane[:3], table=plane, sources={**ctx.sources, "up": "estimated", "table": "estimated"})
    if not _origin_plausible(cloud.points, cloud.viewpoint, plane):
        above = cloud.points[cloud.points @ plane[:3] + plane[3] > 0.01]
        centre = (above if len(above) else cloud.points).mean(axis=0)
        vp = centre + 0.8 * plane[:3]
        warn(f"{cloud.source or 'cloud'}: no sensor viewpoint in the file and the origin cannot be one "
             f"(below the table or among the points); up and the table estimated from the data, viewpoint "
             f"assumed 0.8 m above the objects (pass --viewpoint or --camera-pose to set it)")
        return replace(ctx, viewpoint=vp, sources={**ctx.sources, "viewpoint": "estimated"})
    warn(f"{cloud.source or 'cloud'}: no sensor pose in the file; up and the table estimated from the data "
         f"(the side the objects stand on); pass --camera-pose or --extrinsics to set them")
    return ctx
