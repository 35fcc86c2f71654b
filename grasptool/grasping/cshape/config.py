"""Typed config of the C-shape algorithm (configs/algorithms/cshape.yaml documents each key)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from grasptool.strict_model import StrictModel


class UnseenConfig(StrictModel):
    enabled: bool = True
    pixel: float = Field(0.004, gt=0, description="image pixel size at the cloud's depth (m)")
    depth: float | None = Field(None, ge=0, description="ray extension (m); null = largest cloud extent")
    max_depth: float = Field(0.2, gt=0, description="cap on the automatic depth (m)")
    step: float = Field(0.008, gt=0, description="spacing of the manmade points along a ray (m)")


class TableConfig(StrictModel):
    mode: Literal["auto", "plane", "none"] = "auto"
    plane: tuple[float, float, float, float] | None = None
    up: tuple[float, float, float] | None = (0.0, 0.0, 1.0)
    max_tilt_deg: float = Field(25.0, gt=0, le=90)
    ransac_threshold: float = Field(0.005, gt=0)
    ransac_iterations: int = Field(300, ge=1)
    min_inlier_fraction: float = Field(0.15, ge=0, le=1)
    support_fallback: bool = True
    clearance: float = Field(0.003, ge=0)


class CShapeConfig(StrictModel):
    mode: Literal["first", "best"] = "first"
    rank: Literal["sigma", "gravity", "gravity-sigma", "learned"] = "sigma"
    gravity_shortlist: int = Field(5, ge=1, description="rank gravity-sigma: the most central candidates "
                                   "(smallest gravity arm) that are re-ordered by σ")
    learned_model: str | None = Field(None, description="rank learned: the model JSON (null = "
                                      "configs/models/cshape_ranker.json)")
    top_k: int = Field(5, ge=1)
    seed: int = 0
    delta_deg: float = Field(15.0, gt=0, le=180)
    normal_k: int = Field(16, ge=3)
    axis_k: int = Field(64, ge=3)
    normal_voxel: float = Field(0.02, gt=0)
    max_normals: int | None = Field(None, ge=1)
    collision_voxel: float = Field(0.004, ge=0)
    geometry_voxel: float = Field(0.0, ge=0)
    min_enclosed: int = Field(8, ge=1)
    width_margin: float = Field(0.004, ge=0)
    side_band: float = Field(0.004, gt=0)
    min_side_points: int = Field(3, ge=2)
    variance_threshold: float = Field(0.004, gt=0)
    max_sigma: float = Field(0.35, gt=0, le=3.1416)
    contact_band: float = Field(0.0005, ge=0)
    min_grasp_depth: float = Field(0.003, ge=0)
    round_tolerance: float = Field(0.0015, ge=0)
    check_gripper_boxes: bool = True
    approach_distance: float = Field(0.10, ge=0)
    all_candidates: bool = False
    include_rejected: bool = False
    unseen: UnseenConfig = UnseenConfig()
    table: TableConfig = TableConfig()


def load_config(path=None, overrides: dict | None = None) -> CShapeConfig:
    """configs/algorithms/cshape.yaml (or `path`) with optional dotted-key overrides."""
    from grasptool.config import default_config_path, load_model

    return load_model(CShapeConfig, path or default_config_path("algorithms", "cshape"), overrides)
