"""The base class of every config model: unknown keys are errors and a loaded config is frozen.

It lives apart from grasptool.config so that reading paths and YAML does not import pydantic
(see there)."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict


class StrictModel(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
