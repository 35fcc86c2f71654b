"""Typed configs of the execution protocol (configs/sim/protocol.yaml) and of the object
physics (configs/sim/object.yaml)."""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import Field, field_validator

from grasptool.config import default_config_path, load_model
from grasptool.strict_model import StrictModel


# setPhysicsEngineParameter keys `engine_parameters` may set, with their types (pybullet takes
# the integer ones as int). The protocol's own (time step, solver iterations) are set by their fields.
ENGINE_PARAMETERS = {"solverResidualThreshold": float, "contactBreakingThreshold": float, "contactSlop": float,
                     "erp": float, "contactERP": float, "frictionERP": float, "globalCFM": float,
                     "warmStartingFactor": float, "articulatedWarmStartingFactor": float,
                     "splitImpulsePenetrationThreshold": float, "allowedCcdPenetration": float,
                     "restitutionVelocityThreshold": float, "enableConeFriction": int, "minimumSolverIslandSize": int,
                     "enableSAT": int, "useSplitImpulse": int, "numNonContactInnerIterations": int}


class Protocol(StrictModel):
    time_step: float = Field(1.0 / 120.0, gt=0, le=0.02)
    solver_iterations: int = Field(30, ge=1, le=500)
    check_every: float = Field(0.05, gt=0)
    # opt-in speed options (issue 21; their verdict changes: docs/execute.md). None / {}: off
    hold_check_every: float | None = Field(None, gt=0)  # s between checks in the hold; None: check_every
    engine_parameters: dict[str, float] = Field(default_factory=dict)  # more setPhysicsEngineParameter keys
    settle_time: float = Field(0.3, ge=0)
    pregrasp_offset: float = Field(0.10, ge=0)
    approach_speed: float = Field(0.15, gt=0)
    close_speed: float = Field(0.10, gt=0)
    close_time: float = Field(1.0, gt=0)
    lift_height: float = Field(0.15, ge=0)
    lift_speed: float = Field(0.10, gt=0)
    hold_time: float = Field(30.0, ge=0)
    base_max_force: float = Field(500.0, gt=0)
    shake_axes: list[Literal["x", "y", "z"]] = Field(default_factory=lambda: ["x", "y", "z"])
    shake_amplitude: float = Field(0.03, ge=0)
    shake_frequency: float = Field(2.0, gt=0)
    shake_cycles: int = Field(2, ge=0)
    finger_friction: float = Field(1.0, ge=0)
    approach_push_tolerance: float = Field(0.015, gt=0)
    approach_track_tolerance: float = Field(0.01, gt=0)
    table_contact_force: float = Field(1.0, ge=0)
    approach_contact_force: float = Field(5.0, ge=0)
    drop_slip: float = Field(0.2, gt=0)
    lost_contact_time: float = Field(0.1, ge=0)
    arm_base_offset: tuple[float, float, float] = (-0.45, 0.0, 0.0)
    arm_planner: str = "RRTConnect"
    arm_plan_time: float = Field(5.0, gt=0)
    arm_max_force: float = Field(200.0, gt=0)
    position_noise: float = Field(0.0, ge=0)
    rotation_noise: float = Field(0.0, ge=0)
    seed: int = 0

    @field_validator("engine_parameters")
    @classmethod
    def _known_engine_parameters(cls, v: dict) -> dict:
        unknown = sorted(set(v) - set(ENGINE_PARAMETERS))
        if unknown:
            raise ValueError(f"not a setPhysicsEngineParameter key the protocol passes on: {', '.join(unknown)} "
                             f"(known: {', '.join(ENGINE_PARAMETERS)})")
        return v

    def engine_keywords(self) -> dict:
        """`engine_parameters` as setPhysicsEngineParameter's keywords (integers where it wants them)."""
        return {k: ENGINE_PARAMETERS[k](v) for k, v in self.engine_parameters.items()}


class Decomposition(StrictModel):
    method: Literal["vhacd", "coacd"] = "coacd"
    # V-HACD (pybullet)
    max_hulls_vertices: int = Field(64, ge=4, le=1024)
    resolution: int = Field(1000000, ge=10000, le=16000000)
    concavity: float = Field(0.0025, ge=0, le=1)
    # CoACD
    threshold: float = Field(0.03, gt=0, le=1)  # concavity, relative to the mesh size
    preprocess_resolution: int = Field(50, ge=20, le=200)  # remeshing voxels, only for non-manifold input
    sample_resolution: int = Field(2000, ge=500, le=20000)  # surface samples for the concavity
    mcts_iterations: int = Field(150, ge=10, le=1000)
    seed: int = Field(0, ge=0)
    max_convex_hull: int = Field(-1, ge=-1)  # part cap: CoACD merges its parts down to this many; <= 0: none
    max_ch_vertex: int | None = Field(None, ge=4, le=1024)  # vertices per part (CoACD decimates); None = as cut


class ObjectPhysics(StrictModel):
    mass: float | None = Field(0.25, gt=0)
    density: float = Field(500.0, gt=0)
    lateral_friction: float = Field(0.8, ge=0)
    spinning_friction: float = Field(0.003, ge=0)
    rolling_friction: float = Field(0.0001, ge=0)
    restitution: float = Field(0.0, ge=0, le=1)
    table_friction: float = Field(0.6, ge=0)
    table_size: tuple[float, float, float] = (1.0, 1.0, 0.05)
    decomposition: Decomposition = Field(default_factory=Decomposition)


def load_protocol(path: str | Path | None = None, overrides: dict | None = None) -> Protocol:
    """The protocol YAML (default: configs/sim/protocol.yaml) with optional key overrides."""
    return load_model(Protocol, path or default_config_path("sim", "protocol"), overrides)


def load_object_physics(path: str | Path | None = None, overrides: dict | None = None) -> ObjectPhysics:
    return load_model(ObjectPhysics, path or default_config_path("sim", "object"), overrides)
