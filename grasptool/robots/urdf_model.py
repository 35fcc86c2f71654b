"""A URDF read into a kinematic tree (links in parent-before-child order) with its collision
primitives, and forward kinematics in numpy. The same arrays feed the C++ checker."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from grasptool.errors import InputError


@dataclass(frozen=True)
class Primitive:
    kind: str                 # "cylinder" (axis = local z), "box", "sphere"
    origin: np.ndarray        # 4x4 in the link frame
    size: tuple[float, ...]   # cylinder (radius, length); box (x, y, z); sphere (radius,)


@dataclass
class URDFModel:
    name: str
    links: list[str]
    parents: list[int]              # parent link index, -1 for the root
    joint_names: list[str | None]   # joint connecting each link to its parent
    origins: np.ndarray             # (L, 4, 4) joint origin in the parent frame
    axes: np.ndarray                # (L, 3)
    q_index: list[int]              # movable joint index or -1
    prismatic: list[bool]
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    movable: list[str]              # movable joint names in q order
    collision: list[list[Primitive]] = field(default_factory=list)
    path: Path | None = None

    @property
    def dof(self) -> int:
        return len(self.movable)

    def link_index(self, name: str) -> int:
        try:
            return self.links.index(name)
        except ValueError:
            raise InputError(f"robot {self.name}: unknown link '{name}' (links: {', '.join(self.links)})") from None

    def forward(self, q, base: np.ndarray | None = None) -> np.ndarray:
        """World frames (L, 4, 4) of every link."""
        q = np.asarray(q, dtype=float)
        frames = np.empty((len(self.links), 4, 4))
        base = np.eye(4) if base is None else base
        for i, parent in enumerate(self.parents):
            t = (base if parent < 0 else frames[parent]) @ self.origins[i]
            k = self.q_index[i]
            if k >= 0:
                m = np.eye(4)
                if self.prismatic[i]:
                    m[:3, 3] = self.axes[i] * q[k]
                else:
                    m[:3, :3] = axis_rotation(self.axes[i], q[k])
                t = t @ m
            frames[i] = t
        return frames

    def forward_batch(self, q: np.ndarray, base: np.ndarray | None = None) -> np.ndarray:
        """World frames (B, L, 4, 4) for joint vectors q (B, dof)."""
        q = np.asarray(q, dtype=float)
        b = len(q)
        frames = np.empty((b, len(self.links), 4, 4))
        base = np.eye(4) if base is None else base
        for i, parent in enumerate(self.parents):
            t = (base @ self.origins[i])[None].repeat(b, 0) if parent < 0 else frames[:, parent] @ self.origins[i]
            k = self.q_index[i]
            if k >= 0:
                m = np.tile(np.eye(4), (b, 1, 1))
                if self.prismatic[i]:
                    m[:, :3, 3] = self.axes[i][None] * q[:, k:k + 1]
                else:
                    m[:, :3, :3] = axis_rotations(self.axes[i], q[:, k])
                t = t @ m
            frames[:, i] = t
        return frames


def axis_rotations(axis: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Rodrigues' formula for one unit axis and many angles: (B, 3, 3)."""
    x, y, z = axis
    c, s = np.cos(angles), np.sin(angles)
    v = 1.0 - c
    out = np.empty((len(angles), 3, 3))
    out[:, 0, 0], out[:, 0, 1], out[:, 0, 2] = c + x * x * v, x * y * v - z * s, x * z * v + y * s
    out[:, 1, 0], out[:, 1, 1], out[:, 1, 2] = y * x * v + z * s, c + y * y * v, y * z * v - x * s
    out[:, 2, 0], out[:, 2, 1], out[:, 2, 2] = z * x * v - y * s, z * y * v + x * s, c + z * z * v
    return out


def axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues' formula for a unit axis (cheaper than building a scipy Rotation per link)."""
    x, y, z = axis
    c, s = np.cos(angle), np.sin(angle)
    v = 1.0 - c
    return np.array([[c + x * x * v, x * y * v - z * s, x * z * v + y * s],
                     [y * x * v + z * s, c + y * y * v, y * z * v - x * s],
                     [z * x * v - y * s, z * y * v + x * s, c + z * z * v]])


def rotation_log(r: np.ndarray) -> np.ndarray:
    """Rotation vector of a rotation matrix (axis * angle)."""
    cos = np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0)
    angle = np.arccos(cos)
    w = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    if angle < 1e-6:
        return w / 2.0
    if np.pi - angle < 1e-4:  # near a half turn the skew part vanishes: use the symmetric part
        return Rotation.from_matrix(r).as_rotvec()
    return w * (angle / (2.0 * np.sin(angle)))


def rotation_logs(r: np.ndarray) -> np.ndarray:
    """Rotation vectors of (B, 3, 3) rotation matrices."""
    cos = np.clip((np.trace(r, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0)
    angle = np.arccos(cos)
    w = np.stack([r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0], r[:, 1, 0] - r[:, 0, 1]], axis=1)
    sin = np.sin(angle)
    scale = np.where(angle < 1e-6, 0.5, angle / (2.0 * np.where(sin == 0, 1.0, sin)))
    out = w * scale[:, None]
    near_pi = np.pi - angle < 1e-4  # the skew part vanishes near a half turn
    if near_pi.any():
        out[near_pi] = Rotation.from_matrix(r[near_pi]).as_rotvec()
    return out


def _floats(text: str | None, n: int, default: float = 0.0) -> np.ndarray:
    if text is None:
        return np.full(n, default)
    vals = [float(v) for v in text.split()]
    if len(vals) != n:
        raise ValueError(f"expected {n} numbers, got {text!r}")
    return np.array(vals)


def _origin(elem) -> np.ndarray:
    t = np.eye(4)
    if elem is None:
        return t
    t[:3, :3] = Rotation.from_euler("xyz", _floats(elem.get("rpy"), 3)).as_matrix()
    t[:3, 3] = _floats(elem.get("xyz"), 3)
    return t


def load_urdf(path: str | Path) -> URDFModel:
    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise InputError(f"{path}: cannot read URDF ({exc})") from None
    link_elems = {e.get("name"): e for e in root.findall("link")}
    joints = root.findall("joint")
    child_of = {j.find("child").get("link"): j for j in joints}
    roots = [n for n in link_elems if n not in child_of]
    if len(roots) != 1:
        raise InputError(f"{path}: expected one root link, found {roots}")
    children: dict[str, list] = {}
    for j in joints:
        children.setdefault(j.find("parent").get("link"), []).append(j)

    links, parents, jnames, origins, axes, qidx, prism = [], [], [], [], [], [], []
    lower, upper, vel, movable, collision = [], [], [], [], []
    order = [(roots[0], -1, None)]
    while order:  # depth-first, parents first
        name, parent, joint = order.pop(0)
        idx = len(links)
        links.append(name)
        parents.append(parent)
        jnames.append(None if joint is None else joint.get("name"))
        if joint is None:
            origins.append(np.eye(4))
            axes.append(np.array([0.0, 0.0, 1.0]))
            qidx.append(-1)
            prism.append(False)
        else:
            origins.append(_origin(joint.find("origin")))
            ax = joint.find("axis")
            axes.append(_floats(None if ax is None else ax.get("xyz"), 3, 0.0) if ax is not None else np.array([1.0, 0, 0]))
            jtype = joint.get("type")
            if jtype in ("revolute", "continuous", "prismatic"):
                qidx.append(len(movable))
                movable.append(joint.get("name"))
                prism.append(jtype == "prismatic")
                lim = joint.find("limit")
                if jtype == "continuous" or lim is None:
                    lo, hi = -np.pi, np.pi
                else:
                    lo, hi = float(lim.get("lower", -np.pi)), float(lim.get("upper", np.pi))
                lower.append(lo)
                upper.append(hi)
                vel.append(float(lim.get("velocity", 1.0)) if lim is not None else 1.0)
            elif jtype == "fixed":
                qidx.append(-1)
                prism.append(False)
            else:
                raise InputError(f"{path}: joint type '{jtype}' is not supported")
        prims = []
        for c in link_elems[name].findall("collision"):
            o = _origin(c.find("origin"))
            g = c.find("geometry")
            if g.find("cylinder") is not None:
                e = g.find("cylinder")
                prims.append(Primitive("cylinder", o, (float(e.get("radius")), float(e.get("length")))))
            elif g.find("box") is not None:
                prims.append(Primitive("box", o, tuple(_floats(g.find("box").get("size"), 3))))
            elif g.find("sphere") is not None:
                prims.append(Primitive("sphere", o, (float(g.find("sphere").get("radius")),)))
            else:
                raise InputError(f"{path}: link {name}: only cylinder/box/sphere collision geometry is supported")
        collision.append(prims)
        order = [(j.find("child").get("link"), idx, j) for j in children.get(name, [])] + order
    return URDFModel(
        name=root.get("name"), links=links, parents=parents, joint_names=jnames, origins=np.array(origins),
        axes=np.array(axes), q_index=qidx, prismatic=prism, lower=np.array(lower), upper=np.array(upper),
        velocity=np.array(vel), movable=movable, collision=collision, path=path,
    )
