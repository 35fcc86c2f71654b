"""Gripper, Grasp and GraspResult: the types every grasp algorithm shares.

Grasp frame (DESIGN.md): origin = midpoint between the fingertips at closing, x = closing
direction (finger to finger), z = approach direction (towards the object), y = z × x.
The fingers occupy z in [-finger_depth, 0] at x = ±(width/2 + finger_thickness/2); the palm sits
behind them, z in [-finger_depth - palm_depth, -finger_depth].
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from grasptool.config import load_model, resolve_named
from grasptool.geometry.rotations import matrix_to_quat, quat_to_matrix
from grasptool.strict_model import StrictModel


class Gripper(StrictModel):
    """Geometry of a two-finger gripper (metres). Parallel jaws or under-actuated fingers."""

    name: str
    kind: Literal["parallel", "underactuated"]
    description: str = ""
    max_opening: float = Field(gt=0, le=0.5, description="largest distance between the finger pads")
    min_opening: float = Field(0.0, ge=0, description="smallest distance between the finger pads")
    finger_width: float = Field(gt=0, le=0.2, description="finger size along the grasp y axis")
    finger_thickness: float = Field(gt=0, le=0.1, description="finger size along the closing (x) axis")
    finger_depth: float = Field(gt=0, le=0.3, description="finger length along the approach (z) axis")
    palm_depth: float = Field(gt=0, le=0.3, description="palm size along the approach axis")
    palm_width: float | None = Field(None, gt=0, description="palm size along x; default spans both fingers")
    palm_height: float | None = Field(None, gt=0, description="palm size along y; default = finger_width")
    max_force: float = Field(50.0, gt=0, description="closing force limit (N)")
    mass: float = Field(0.8, gt=0, description="kg, for simulation")
    phalanges: int = Field(1, ge=1, le=3, description="links per finger (under-actuated grippers)")

    @model_validator(mode="after")
    def _check(self):
        if self.min_opening >= self.max_opening:
            raise ValueError(f"min_opening ({self.min_opening}) must be < max_opening ({self.max_opening})")
        return self

    @property
    def outer_width(self) -> float:
        return self.palm_width or (self.max_opening + 2 * self.finger_thickness)

    def fits(self, width: float) -> bool:
        return self.min_opening <= width <= self.max_opening

    def tip_lead(self, width):
        """How much farther along the approach than the grasp pose the open fingertips reach
        when the grasp closes to `width` (scalar or array, m). Under-actuated fingers swing their
        tips back towards the palm as they close, by L (1 - cos θ) with sin θ = (max_opening -
        width) / 2L for straight fingers of length L, so the hand goes in that much deeper for the
        tips to close where the grasp says (grasptool.sim.execute does the same); parallel jaws: 0."""
        w = np.asarray(width, float)
        if self.kind == "parallel":
            return np.zeros_like(w)
        s = np.clip((self.max_opening - w) / (2 * self.finger_depth), 0.0, 1.0)
        return self.finger_depth * (1.0 - np.sqrt(1.0 - s * s))


def load_gripper(name_or_path: str | Path) -> Gripper:
    return load_model(Gripper, resolve_named("grippers", name_or_path))


@dataclass(frozen=True)
class Box:
    """An oriented box: centre (3,), rotation (3,3) columns = box axes in world, half extents (3,)."""

    center: np.ndarray
    rotation: np.ndarray
    half_extents: np.ndarray
    name: str = ""

    def corners(self) -> np.ndarray:
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
        return self.center + (signs * self.half_extents) @ self.rotation.T

    def contains(self, points: np.ndarray, margin: float = 0.0) -> np.ndarray:
        local = (np.asarray(points) - self.center) @ self.rotation
        return np.all(np.abs(local) <= self.half_extents + margin, axis=1)


def gripper_box_layout(gripper: Gripper, opening: float | None = None) -> list[tuple[str, list, list]]:
    """The palm and the two fingers in the grasp frame: (name, centre, half extents) each, the
    fingers opened to `opening` (default: the gripper's max opening)."""
    opening = gripper.max_opening if opening is None else opening
    t = gripper.finger_thickness
    fd, pd = gripper.finger_depth, gripper.palm_depth
    fy = gripper.finger_width
    return [
        ("finger_left", [-(opening / 2 + t / 2), 0.0, -fd / 2], [t / 2, fy / 2, fd / 2]),
        ("finger_right", [opening / 2 + t / 2, 0.0, -fd / 2], [t / 2, fy / 2, fd / 2]),
        (
            "palm",
            [0.0, 0.0, -fd - pd / 2],
            [max(gripper.outer_width, opening + 2 * t) / 2, (gripper.palm_height or fy) / 2, pd / 2],
        ),
    ]


@dataclass
class Grasp:
    position: np.ndarray
    quaternion: np.ndarray  # (x, y, z, w)
    width: float
    score: float
    metrics: dict = field(default_factory=dict)

    @staticmethod
    def from_axes(position, closing, approach, width, score, metrics=None) -> "Grasp":
        """Build from a closing (x) and approach (z) direction; they are orthogonalised."""
        x = np.asarray(closing, float)
        x = x / np.linalg.norm(x)
        z = np.asarray(approach, float)
        z = z - x * np.dot(z, x)
        z = z / np.linalg.norm(z)
        y = np.cross(z, x)
        rot = np.column_stack([x, y, z])
        q = matrix_to_quat(rot)
        if q[3] < 0:  # canonical sign so equal grasps serialise equally
            q = -q
        return Grasp(np.asarray(position, float), q, float(width), float(score), dict(metrics or {}))

    @staticmethod
    def many_from_axes(positions, closings, approaches, widths, scores) -> list["Grasp"]:
        """`from_axes` for many grasps at once (the same values: the axes are orthogonalised
        per grasp as there, and only the rotation conversion, the costly part, is batched)."""
        rots = []
        for x, z in zip(np.asarray(closings, float), np.asarray(approaches, float)):
            x = x / np.linalg.norm(x)
            z = z - x * np.dot(z, x)
            z = z / np.linalg.norm(z)
            rots.append(np.column_stack([x, np.cross(z, x), z]))
        if not rots:
            return []
        q = matrix_to_quat(np.stack(rots))
        q[q[:, 3] < 0] *= -1  # canonical sign, as from_axes
        return [Grasp(np.asarray(p, float), qi, float(w), float(s), {})
                for p, qi, w, s in zip(positions, q, widths, scores)]

    @property
    def rotation(self) -> np.ndarray:
        return quat_to_matrix(self.quaternion)

    @property
    def closing(self) -> np.ndarray:
        return self.rotation[:, 0]

    @property
    def approach(self) -> np.ndarray:
        return self.rotation[:, 2]

    def gripper_boxes(self, gripper: Gripper, opening: float | None = None, rotation: np.ndarray | None = None) -> list[Box]:
        """Palm and the two fingers as world-frame boxes, fingers opened to `opening`
        (default: the gripper's max opening, i.e. the pose on approach). `rotation`: this
        grasp's rotation matrix, when the caller has converted many at once."""
        rot = self.rotation if rotation is None else rotation
        return [
            Box(self.position + rot @ np.array(c), rot, np.array(h), name)
            for name, c, h in gripper_box_layout(gripper, opening)
        ]

    def lowest_on_approach(self, gripper: Gripper, plane, distance: float) -> float:
        """Least signed height above `plane` [a, b, c, d] of the open gripper's boxes while
        it comes in along the approach from `distance` back (the pre-grasp) to this pose.
        Heights change linearly along the straight approach, so the two ends bound it."""
        return lowest_on_approach(self.gripper_boxes(gripper), self.approach, plane, distance)

    def to_json(self) -> dict:
        return {
            "position": [float(v) for v in self.position],
            "quaternion": [float(v) for v in self.quaternion],
            "width": float(self.width),
            "score": float(self.score),
            "closing": [float(v) for v in self.closing],
            "approach": [float(v) for v in self.approach],
            "metrics": _jsonable(self.metrics),
        }

    @staticmethod
    def from_json(d: dict) -> "Grasp":
        return Grasp(
            np.asarray(d["position"], float),
            np.asarray(d["quaternion"], float),
            float(d["width"]),
            float(d["score"]),
            dict(d.get("metrics", {})),
        )


def _jsonable(v):
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, np.ndarray):
        return _jsonable(v.tolist())
    if isinstance(v, (np.floating,)):
        return float(v)
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (np.bool_,)):
        return bool(v)
    if isinstance(v, float) and not np.isfinite(v):
        return None
    return v


def lowest_on_approach(boxes: list[Box], approach: np.ndarray, plane, distance: float) -> float:
    """`Grasp.lowest_on_approach` from the grasp's boxes and approach direction."""
    plane = np.asarray(plane, float)
    norm = np.linalg.norm(plane[:3])
    n, d = plane[:3] / norm, plane[3] / norm
    lowest = min(float((b.corners() @ n).min()) for b in boxes) + d
    return lowest + min(0.0, -distance * float(n @ approach))


@dataclass
class GraspResult:
    """What an algorithm returns: ranked grasps (best first), or none with a reason.

    `features` holds the algorithm's intermediate geometry (hulls, normals, C-shapes, ...) for
    logs and pictures, as named numpy arrays or lists; it is not part of the grasp JSON."""

    algorithm: str
    grasps: list[Grasp]
    timing_s: dict[str, float] = field(default_factory=dict)
    reason: str | None = None
    features: dict = field(default_factory=dict)
    extra: dict = field(default_factory=dict)  # algorithm-level JSON (e.g. a camera move)

    @property
    def status(self) -> str:
        return "ok" if self.grasps else "no_grasp"
