"""A robot: its URDF, collision spheres, self-collision pairs, forward kinematics and a
numerical inverse kinematics (damped least squares with seeded random restarts)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
from pydantic import Field
from scipy.spatial.transform import Rotation

from grasptool.config import load_model, resolve_named
from grasptool.errors import InputError
from grasptool.robots.spheres import primitive_spheres
from grasptool.robots.urdf_model import URDFModel, load_urdf, rotation_logs
from grasptool.strict_model import StrictModel

URDF_DIR = Path(__file__).resolve().parent / "urdf"


class RobotConfig(StrictModel):
    name: str
    description: str = ""
    urdf: str
    tool_link: str = "tcp"
    home: list[float]
    lower: list[float] | None = None
    upper: list[float] | None = None
    sphere_spacing: float = Field(1.0, gt=0.1, le=4.0)
    allowed_collisions: list[tuple[str, str]] = []


def pose_to_matrix(pose) -> np.ndarray:
    """x, y, z, qx, qy, qz, qw -> 4x4."""
    pose = np.asarray(pose, dtype=float)
    if pose.shape != (7,) or not np.all(np.isfinite(pose)):
        raise InputError(f"a pose needs 7 finite numbers x,y,z,qx,qy,qz,qw (got {pose.tolist()})")
    if np.linalg.norm(pose[3:]) < 1e-9:
        raise InputError("pose quaternion has zero length")
    t = np.eye(4)
    t[:3, :3] = Rotation.from_quat(pose[3:]).as_matrix()
    t[:3, 3] = pose[:3]
    return t


def matrix_to_pose(t: np.ndarray) -> list[float]:
    return [*map(float, t[:3, 3]), *map(float, Rotation.from_matrix(t[:3, :3]).as_quat())]


@dataclass
class IKResult:
    solutions: np.ndarray      # (K, dof), best (closest to the reference) first
    position_error: np.ndarray
    rotation_error: np.ndarray
    attempts: int


class Robot:
    def __init__(self, cfg: RobotConfig, source: Path | None = None):
        self.cfg = cfg
        urdf = Path(cfg.urdf)
        if not urdf.is_absolute() and not urdf.exists():
            urdf = URDF_DIR / cfg.urdf
        if not urdf.exists():
            raise InputError(f"robot {cfg.name}: URDF '{cfg.urdf}' not found")
        self.model: URDFModel = load_urdf(urdf)
        self.urdf_path = urdf
        self.source = source
        n = self.model.dof
        self.lower = np.array(cfg.lower, float) if cfg.lower is not None else self.model.lower.copy()
        self.upper = np.array(cfg.upper, float) if cfg.upper is not None else self.model.upper.copy()
        if len(self.lower) != n or len(self.upper) != n or len(cfg.home) != n:
            raise InputError(f"robot {cfg.name}: home/lower/upper need {n} values (one per joint)")
        self.home = np.array(cfg.home, float)
        self.tool_index = self.model.link_index(cfg.tool_link)
        for a, b in cfg.allowed_collisions:
            self.model.link_index(a), self.model.link_index(b)

    @property
    def name(self) -> str:
        return self.cfg.name

    @property
    def dof(self) -> int:
        return self.model.dof

    @property
    def joint_names(self) -> list[str]:
        return list(self.model.movable)

    @cached_property
    def spheres(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(link index (S,), centre in link frame (S, 3), radius (S,))."""
        links, centers, radii = [], [], []
        for i, prims in enumerate(self.model.collision):
            for p in prims:
                c, r = primitive_spheres(p, self.cfg.sphere_spacing)
                links.extend([i] * len(c))
                centers.append(c)
                radii.append(r)
        return np.array(links, int), np.vstack(centers), np.concatenate(radii)

    def _body(self, i: int) -> int:
        """The link that owns `i` once fixed joints are merged."""
        while self.model.q_index[i] < 0 and self.model.parents[i] >= 0:
            i = self.model.parents[i]
        return i

    @cached_property
    def self_pairs(self) -> list[tuple[int, int]]:
        """Link pairs checked for self-collision: all pairs of links with spheres, except links
        of one body, adjacent bodies and the configured allowed pairs."""
        has = sorted(set(self.spheres[0].tolist()))
        allowed = {frozenset((self.model.link_index(a), self.model.link_index(b))) for a, b in self.cfg.allowed_collisions}
        pairs = []
        for x in range(len(has)):
            for y in range(x + 1, len(has)):
                i, j = has[x], has[y]
                bi, bj = self._body(i), self._body(j)
                if bi == bj:
                    continue
                pi_, pj = self.model.parents[bi], self.model.parents[bj]
                if (pi_ >= 0 and self._body(pi_) == bj) or (pj >= 0 and self._body(pj) == bi):
                    continue
                if frozenset((i, j)) in allowed:
                    continue
                pairs.append((i, j))
        return pairs

    def self_pair_names(self) -> list[tuple[str, str]]:
        return [(self.model.links[i], self.model.links[j]) for i, j in self.self_pairs]

    # -- kinematics -----------------------------------------------------------------------
    def forward(self, q, base: np.ndarray | None = None) -> np.ndarray:
        return self.model.forward(q, base)

    def tool_pose(self, q, base: np.ndarray | None = None) -> np.ndarray:
        return self.forward(q, base)[self.tool_index]

    def posed_primitives(self, q, base: np.ndarray | None = None):
        """(pose (4, 4) in the world, primitive) of every URDF collision primitive at joint values
        q: what a picture or a log of the robot draws."""
        frames = self.forward(q, base)
        for i, prims in enumerate(self.model.collision):
            for p in prims:
                yield frames[i] @ p.origin, p

    @cached_property
    def _chain(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Links whose joints move the tool: link indices, their q indices, prismatic flags."""
        idx = [i for i, k in enumerate(self.model.q_index) if k >= 0 and self._is_ancestor(i, self.tool_index)]
        return (np.array(idx, int), np.array([self.model.q_index[i] for i in idx], int),
                np.array([self.model.prismatic[i] for i in idx], bool))

    def jacobian(self, q, base: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Geometric Jacobian (6, dof) of the tool frame [linear; angular] and the tool pose."""
        frames = self.forward(q, base)
        tool = frames[self.tool_index]
        idx, qk, prism = self._chain
        jac = np.zeros((6, self.dof))
        axes = np.einsum("nij,nj->ni", frames[idx, :3, :3], self.model.axes[idx])
        lin = np.cross(axes, tool[:3, 3] - frames[idx, :3, 3])
        lin[prism] = axes[prism]
        ang = np.where(prism[:, None], 0.0, axes)
        jac[:3, qk] = lin.T
        jac[3:, qk] = ang.T
        return jac, tool

    def _is_ancestor(self, a: int, b: int) -> bool:
        while b >= 0:
            if a == b:
                return True
            b = self.model.parents[b]
        return False

    def jacobian_batch(self, q: np.ndarray, base: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Jacobians (B, 6, dof) and tool poses (B, 4, 4) for joint vectors (B, dof)."""
        frames = self.model.forward_batch(q, base)
        tool = frames[:, self.tool_index]
        idx, qk, prism = self._chain
        axes = np.einsum("bnij,nj->bni", frames[:, idx, :3, :3], self.model.axes[idx])
        lin = np.cross(axes, tool[:, None, :3, 3] - frames[:, idx][:, :, :3, 3])
        lin[:, prism] = axes[:, prism]
        ang = np.where(prism[None, :, None], 0.0, axes)
        jac = np.zeros((len(q), 6, self.dof))
        jac[:, :3, qk] = lin.transpose(0, 2, 1)
        jac[:, 3:, qk] = ang.transpose(0, 2, 1)
        return jac, tool

    def ik(self, target: np.ndarray, *, seed: int = 0, restarts: int = 48, max_iter: int = 150,
           base: np.ndarray | None = None, reference=None, valid=None, max_solutions: int = 8,
           position_tol: float = 1e-4, rotation_tol: float = 1e-3, damping: float = 0.05) -> IKResult:
        """Joint vectors whose tool frame reaches `target` (4x4, world): damped least squares run
        from the reference (default: home) and from seeded random states within the limits, all
        at once (vectorised over the restarts). `valid(q) -> bool` filters solutions (e.g. the
        collision checker). Solutions are sorted by distance to the reference."""
        rng = np.random.default_rng(seed)
        ref = self.home if reference is None else np.clip(np.asarray(reference, float), self.lower, self.upper)
        q = np.vstack([ref[None], rng.uniform(self.lower, self.upper, size=(max(restarts, 1) - 1, self.dof))])
        active = np.ones(len(q), bool)
        converged = np.zeros(len(q), bool)
        perr = np.full(len(q), np.inf)
        rerr = np.full(len(q), np.inf)
        eye = (damping ** 2) * np.eye(6)
        for it in range(max_iter):
            ids = np.flatnonzero(active)
            if len(ids) == 0:
                break
            jac, tool = self.jacobian_batch(q[ids], base)
            dp = target[None, :3, 3] - tool[:, :3, 3]
            dr = rotation_logs(target[None, :3, :3] @ tool[:, :3, :3].transpose(0, 2, 1))
            perr[ids] = np.linalg.norm(dp, axis=1)
            rerr[ids] = np.linalg.norm(dr, axis=1)
            done = (perr[ids] < position_tol) & (rerr[ids] < rotation_tol)
            converged[ids[done]] = True
            stuck = perr[ids] > 0.05 if it == max_iter // 3 else np.zeros(len(ids), bool)  # limit or singularity
            active[ids[done | stuck]] = False
            keep = ~(done | stuck)
            ids, jac, err = ids[keep], jac[keep], np.concatenate([dp, dr], axis=1)[keep]
            if len(ids) == 0:
                break
            jjt = jac @ jac.transpose(0, 2, 1) + eye
            dq = np.einsum("bji,bj->bi", jac, np.linalg.solve(jjt, err[..., None])[..., 0])
            step = np.abs(dq).max(axis=1, keepdims=True)
            dq *= np.minimum(1.0, 0.5 / np.maximum(step, 1e-12))  # keep the linearisation honest
            q[ids] = np.clip(q[ids] + dq, self.lower, self.upper)
        found, pe, re = [], [], []
        for k in np.flatnonzero(converged):  # in restart order: the reference first
            if valid is not None and not valid(q[k]):
                continue
            if any(np.abs(q[k] - f).max() < 1e-3 for f in found):
                continue
            found.append(q[k].copy())
            pe.append(perr[k])
            re.append(rerr[k])
            if len(found) >= max_solutions:
                break
        if not found:
            return IKResult(np.zeros((0, self.dof)), np.zeros(0), np.zeros(0), len(q))
        sols = np.array(found)
        order = np.argsort(np.linalg.norm(sols - ref, axis=1), kind="stable")
        return IKResult(sols[order], np.array(pe)[order], np.array(re)[order], len(q))


def load_robot(name_or_path: str | Path) -> Robot:
    path = resolve_named("robots", name_or_path)
    cfg = load_model(RobotConfig, path)
    return Robot(cfg, source=path)
