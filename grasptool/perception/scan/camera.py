"""The virtual depth camera's model and where it stands: pinhole intrinsics with a seeded sensor
model (depth noise, dropout, disparity quantisation; configs/cameras/*.yaml), its pose, and the
views that place a camera around the objects (one camera, or the two-camera rig of Fig 3.17).

Camera frame: x right, y down, z forward (optical axis); depth = z in that frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np
from pydantic import Field, model_validator
from scipy.spatial.transform import Rotation

from grasptool.config import load_model, resolve_named
from grasptool.errors import InputError
from grasptool.perception.scan.tabletop import SceneObject, scene_center
from grasptool.strict_model import StrictModel


class DepthNoise(StrictModel):
    """Axial (depth) noise sigma(z) = a + b (z - z0)^2 metres, and lateral noise in pixels.

    Nguyen, Izadi, Lovell, "Modeling Kinect Sensor Noise for Improved 3D Reconstruction and
    Tracking", 3DIMPVT 2012: sigma_z = 0.0012 + 0.0019 (z - 0.4)^2 m for incidence angles
    below ~60 deg; lateral sigma about 0.8 px."""

    a: float = Field(0.0012, ge=0, description="noise floor (m)")
    b: float = Field(0.0019, ge=0, description="quadratic growth (1/m)")
    z0: float = Field(0.4, description="depth of the minimum (m)")
    lateral_px: float = Field(0.0, ge=0, description="lateral (image-plane) noise sigma in pixels")

    def sigma(self, z):
        return self.a + self.b * (np.asarray(z) - self.z0) ** 2


class Dropout(StrictModel):
    """Pixels a structured-light sensor loses."""

    random: float = Field(0.0, ge=0, lt=1, description="fraction of pixels lost at random")
    grazing_start_deg: float = Field(70.0, ge=0, le=90, description="incidence angle where loss begins")
    grazing_max_deg: float = Field(85.0, ge=0, le=90, description="incidence angle beyond which every pixel is lost")
    edge_jump: float = Field(0.02, ge=0, description="depth step to a neighbour pixel (m) that marks a depth edge; 0 = off")
    edge_dropout: float = Field(0.5, ge=0, le=1, description="probability of losing a pixel on a depth edge")

    @model_validator(mode="after")
    def _check(self):
        if self.grazing_start_deg > self.grazing_max_deg:
            raise ValueError("grazing_start_deg must not exceed grazing_max_deg")
        return self


class Quantization(StrictModel):
    """Disparity quantisation of a structured-light sensor: depth steps grow with z^2.
    Khoshelham & Elberink, "Accuracy and Resolution of Kinect Depth Data", Sensors 2012."""

    enabled: bool = False
    baseline: float = Field(0.075, gt=0, description="projector-camera baseline (m)")
    disparity_step_px: float = Field(0.125, gt=0, description="disparity resolution (pixels)")


class CameraModel(StrictModel):
    name: str
    description: str = ""
    width: int = Field(gt=0, le=8192)
    height: int = Field(gt=0, le=8192)
    fx: float = Field(gt=0)
    fy: float = Field(gt=0)
    cx: float
    cy: float
    min_range: float = Field(gt=0, description="nearest depth returned (m)")
    max_range: float = Field(gt=0, description="farthest depth returned (m)")
    noise: DepthNoise = DepthNoise()
    dropout: Dropout = Dropout()
    quantization: Quantization = Quantization()

    @model_validator(mode="after")
    def _check(self):
        if self.min_range >= self.max_range:
            raise ValueError(f"min_range ({self.min_range}) must be < max_range ({self.max_range})")
        return self

    @property
    def intrinsic_matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def intrinsics_dict(self) -> dict:
        return {k: getattr(self, k) for k in ("width", "height", "fx", "fy", "cx", "cy", "min_range", "max_range")}


def load_camera(name_or_path: str | Path) -> CameraModel:
    """A bundled camera by name (kinect, xtion, kinect_qvga, ...) or a YAML path."""
    return load_model(CameraModel, resolve_named("cameras", name_or_path))


@dataclass(frozen=True)
class CameraPose:
    """Camera position (3,) and rotation (3,3) whose columns are the camera axes in the world."""

    position: np.ndarray
    rotation: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "position", np.asarray(self.position, dtype=np.float64).reshape(3))
        R = np.asarray(self.rotation, dtype=np.float64).reshape(3, 3)
        if not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
            raise InputError("camera rotation is not a proper rotation matrix")
        object.__setattr__(self, "rotation", R)

    @classmethod
    def from_matrix(cls, T) -> "CameraPose":
        """From a 4x4 camera -> world transform."""
        T = np.asarray(T, dtype=np.float64)
        if T.shape != (4, 4) or not np.isfinite(T).all() or not np.allclose(T[3], [0, 0, 0, 1]):
            raise InputError("camera pose must be a finite 4x4 rigid transform (last row 0 0 0 1)")
        return cls(T[:3, 3], T[:3, :3])

    @property
    def matrix(self) -> np.ndarray:
        T = np.eye(4)
        T[:3, :3] = self.rotation
        T[:3, 3] = self.position
        return T

    @property
    def extrinsic(self) -> np.ndarray:
        """World -> camera (what open3d's create_rays_pinhole takes)."""
        T = np.eye(4)
        T[:3, :3] = self.rotation.T
        T[:3, 3] = -self.rotation.T @ self.position
        return T

    @property
    def quaternion(self) -> np.ndarray:
        """(x, y, z, w)."""
        return Rotation.from_matrix(self.rotation).as_quat()


def look_at(eye, target, up=(0.0, 0.0, 1.0)) -> CameraPose:
    """Camera at `eye` looking at `target`, image 'up' as close to `up` as possible."""
    eye = np.asarray(eye, dtype=np.float64)
    target = np.asarray(target, dtype=np.float64)
    z = target - eye
    dist = np.linalg.norm(z)
    if not np.isfinite(dist) or dist < 1e-9:
        raise InputError("camera position and look-at point coincide")
    z /= dist
    up = np.asarray(up, dtype=np.float64)
    x = np.cross(z, up)
    if np.linalg.norm(x) < 1e-6:  # looking along `up`: any perpendicular will do
        x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)  # image y points down, i.e. away from `up`
    if y @ up > 0:  # looking along `up`, the fallback's y can lean up by a hair: turn it about z
        x, y = -x, -y
    return CameraPose(eye, np.column_stack([x, y, z]))


def orbit_pose(target, distance: float, azimuth_deg: float, elevation_deg: float) -> CameraPose:
    """Camera on a sphere around `target` (azimuth from +x about +z, elevation above the table)."""
    az, el = np.radians(azimuth_deg), np.radians(elevation_deg)
    offset = distance * np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    target = np.asarray(target, dtype=np.float64)
    return look_at(target + offset, target)


class View(StrictModel):
    """Where a camera looks from: on a sphere around the objects' bounding-box centre."""

    name: str = "camera"
    camera: str = Field("kinect", description="camera config name or YAML path")
    distance: float = Field(0.8, gt=0, description="metres from the look-at point")
    azimuth_deg: float = Field(180.0, description="about +z from +x (180 = looking along +x)")
    elevation_deg: float = Field(35.0, ge=-89, le=89, description="above the table plane")
    target_offset: tuple[float, float, float] = Field((0.0, 0.0, 0.0), description="look-at point minus the bounding-box centre")

    def pose(self, objects: Sequence[SceneObject]) -> CameraPose:
        target = scene_center(objects) + np.asarray(self.target_offset)
        return orbit_pose(target, self.distance, self.azimuth_deg, self.elevation_deg)


class Rig(StrictModel):
    """The two-camera set-up of thesis Fig 3.17 (PR2 / Baxter): a head camera looking down over
    the table and a hand (eye-in-hand) camera closer, from the side."""

    head: View = View(name="head", camera="kinect", distance=1.0, azimuth_deg=180.0, elevation_deg=45.0)
    hand: View = View(name="hand", camera="xtion", distance=0.65, azimuth_deg=270.0, elevation_deg=20.0)
