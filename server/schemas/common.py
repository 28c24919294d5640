"""Shapes shared by several resources."""

from __future__ import annotations

import math

from pydantic import BaseModel, ConfigDict

from experiment.actions import Action


class StrictModel(BaseModel):
    """Request bodies: unknown fields and NaN/inf are refused (422)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class ActionOut(BaseModel):
    """One arm: β (rad; `beta_deg` for people), d (m), Δt (s)."""

    index: int
    beta: float
    beta_deg: float
    distance: float
    duration: float

    @classmethod
    def of(cls, action: Action) -> ActionOut:
        return cls(
            index=action.index,
            beta=action.beta,
            beta_deg=math.degrees(action.beta),
            distance=action.distance,
            duration=action.duration,
        )
