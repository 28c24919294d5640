"""External mode: what a lab posts for one trial, and what it gets back."""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, Field

from server.schemas.common import StrictModel
from server.schemas.sessions import MetricsOut, NextTrialOut

SCORE_FIELDS = ("c_cognitive", "c_physical", "c_energy")


class SignalsBody(StrictModel):
    """One trial's raw signals: the fields of `experiment.signals.TrialSignals`.

    Times in s; positions in m, world frame (robot base, z up); quaternions (w, x, y, z)
    world-from-head; joint angles in rad, per joint (T,) or (T, D) with D ≤ 3; robot torques
    N·m and joint velocities rad/s on their own time base.
    """

    t: list[float]
    head_pos: list[list[float]]
    head_quat: list[list[float]]
    object_pos: list[list[float]]
    joint_angles: dict[str, list[list[float]] | list[float]]
    robot_t: list[float]
    robot_tau: list[list[float]]
    robot_qd: list[list[float]]
    t_robot_start: float
    t_human_start: float
    duration: float
    extra: dict[str, Any] = Field(default_factory=dict)


class ScoresBody(StrictModel):
    """The three comfort scores a lab computed itself (Eqs. 11–13), each in [0, 1]."""

    c_cognitive: float = Field(ge=0.0, le=1.0)
    c_physical: float = Field(ge=0.0, le=1.0)
    c_energy: float = Field(ge=0.0, le=1.0)


class TrialAnswer(BaseModel):
    """The stored trial's metrics (full TrialMetrics when raw signals were posted) and the
    next trial's action (null once the session is complete)."""

    session_id: int
    trial: int
    phase: str
    arm: int
    source: str
    metrics: MetricsOut
    weights: list[float]
    status: str
    next: NextTrialOut | None
