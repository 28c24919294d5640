"""Studies: name and the protocol, grid, policy and scoring their sessions default to."""

from __future__ import annotations

import math
from datetime import datetime
from typing import Any

from pydantic import BaseModel, Field

from experiment.actions import PAPER_BETAS, PAPER_DISTANCES, PAPER_DURATIONS
from server.schemas.common import StrictModel


class ActionSpaceIn(StrictModel):
    """Parameter grids: β in rad (0..π, π/2 = handle at the person), d in m, Δt in s."""

    betas: list[float] = Field(default_factory=lambda: list(PAPER_BETAS), min_length=1)
    distances: list[float] = Field(default_factory=lambda: list(PAPER_DISTANCES), min_length=1)
    durations: list[float] = Field(default_factory=lambda: list(PAPER_DURATIONS), min_length=1)


class ProtocolIn(StrictModel):
    """Trials per session; `n_priming` defaults to the number of arms (one trial each)."""

    n_trials: int = Field(default=50, ge=1, le=10000)
    n_priming: int | None = Field(default=None, ge=1)


class PolicyIn(StrictModel):
    """A bandit by registry name and its parameters (the seed is the session's)."""

    name: str = "ucb1-tuned"
    params: dict[str, float | int | str | bool] = Field(default_factory=dict)


class ScoringIn(StrictModel):
    """ScoringConfig fields other than E_max and the ranges of motion.

    object_radius: r of Eq. 4, m. gamma: γ of Eq. 4. gaze_pitch: rad, gaze axis below the
    head's x axis. weights: Eq. 10's weights, three numbers (cognitive, physical, energy) or
    a mapping with those keys; default equal thirds.
    """

    object_radius: float = 0.07
    gamma: float = 0.4
    gaze_pitch: float = math.radians(10.0)
    weights: list[float] | dict[str, float] | None = None


class StudyCreate(StrictModel):
    name: str = Field(min_length=1, max_length=200)
    description: str = Field(default="", max_length=10000)
    protocol: ProtocolIn | None = None
    action_space: ActionSpaceIn | None = None
    policy: PolicyIn | None = None
    scoring: ScoringIn | None = None


class StudyOut(BaseModel):
    id: int
    name: str
    description: str
    protocol: dict[str, int]
    action_space: dict[str, list[float]]
    n_arms: int
    policy: dict[str, Any]
    scoring: dict[str, Any]
    created_at: datetime
    n_sessions: int
