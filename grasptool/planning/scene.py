"""Planning scenes from YAML: obstacle primitives, and per robot its base pose, start and goal
(joint values or a tool pose solved by IK) and an optional tool orientation constraint."""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from grasptool.config import load_model, resolve_named
from grasptool.errors import InputError
from grasptool.robots.robot import pose_to_matrix
from grasptool.strict_model import StrictModel

IDENTITY_POSE = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]


class Obstacle(StrictModel):
    name: str
    type: Literal["box", "cylinder", "sphere"]
    pose: list[float] = Field(default_factory=lambda: list(IDENTITY_POSE), min_length=7, max_length=7)
    size: list[float] | None = Field(None, min_length=3, max_length=3)  # box: full extents x, y, z
    radius: float | None = Field(None, gt=0)                            # cylinder, sphere
    length: float | None = Field(None, gt=0)                            # cylinder (along local z)
    color: list[float] = Field(default_factory=lambda: [0.6, 0.6, 0.65, 1.0], min_length=4, max_length=4)

    @model_validator(mode="after")
    def _shape(self):
        need = {"box": ("size",), "cylinder": ("radius", "length"), "sphere": ("radius",)}[self.type]
        missing = [k for k in need if getattr(self, k) is None]
        if missing:
            raise ValueError(f"obstacle '{self.name}' ({self.type}) needs {', '.join(missing)}")
        if self.size is not None and min(self.size) <= 0:
            raise ValueError(f"obstacle '{self.name}': sizes must be positive")
        return self

    @property
    def matrix(self) -> np.ndarray:
        return pose_to_matrix(self.pose)


class StateSpec(StrictModel):
    """A start or goal: joint values, or a tool pose that IK turns into joint states.

    `ik_samples` (pose goals only) is how many distinct collision-free IK solutions form the goal
    region OMPL plans to (an OMPL GoalStates set): MoveIt samples a pose goal by IK up to its
    `max_goal_samples` (10) states. Without it a pose goal keeps up to 4 solutions."""

    joints: list[float] | None = None
    pose: list[float] | None = Field(None, min_length=7, max_length=7)  # tool frame x,y,z,qx,qy,qz,qw
    ik_samples: int | None = Field(None, ge=1, le=64)

    @model_validator(mode="after")
    def _one(self):
        if (self.joints is None) == (self.pose is None):
            raise ValueError("give exactly one of 'joints' or 'pose'")
        if self.ik_samples is not None and self.pose is None:
            raise ValueError("'ik_samples' needs a 'pose'")
        return self


class Constraint(StrictModel):
    link: str = "tcp"
    axis: list[float] = Field(min_length=3, max_length=3)       # in the link frame
    direction: list[float] = Field(min_length=3, max_length=3)  # in the world frame
    tolerance: float = Field(gt=0, le=3.1416)                   # radians


class Problem(StrictModel):
    base: list[float] = Field(default_factory=lambda: list(IDENTITY_POSE), min_length=7, max_length=7)
    start: StateSpec
    goal: StateSpec
    constraint: Constraint | None = None


class Scene(StrictModel):
    name: str
    description: str = ""
    source: str = ""                 # where in the thesis / papers the set-up comes from
    obstacles: list[Obstacle] = []
    padding: float = Field(0.0, ge=0)  # added to every robot sphere's radius
    problems: dict[str, Problem] = {}  # robot name -> problem

    def problem(self, robot: str) -> Problem:
        if robot not in self.problems:
            raise InputError(f"scene {self.name}: no problem for robot '{robot}' (has: {', '.join(sorted(self.problems)) or 'none'})")
        return self.problems[robot]


def load_scene(name_or_path: str | Path) -> Scene:
    return load_model(Scene, resolve_named("scenes", name_or_path))
