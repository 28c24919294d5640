"""The live lab: a live session's settings, a live trial body, button events, devices, status."""

from __future__ import annotations

from datetime import datetime
from typing import Any, Literal

from pydantic import BaseModel, Field

from server.schemas.common import StrictModel

ButtonSourceName = Literal["board", "keyboard", "lsl"]


class LiveSourceIn(StrictModel):
    """A lab's robot posts each trial (external mode); the person's series come from the live
    streams the server receives (Xsens MVN over UDP or LSL, and the button board).

    e_max: the lab's E_max (J, Eq. 13), needed to score the assembled signals. `mapping` holds
    `MvnMapping` fields (position_unit, calibration {rotation (w, x, y, z), translation m},
    head_centre_offset, joint signs); `assembly` holds `AssemblyConfig` fields (start_button,
    hand_to_object, gripper_to_object, lookbacks, max_latency, clock_methods). Missing fields
    take their defaults.
    """

    kind: Literal["live"]
    e_max: float = Field(gt=0.0)
    motion: Literal["mvn", "lsl"] = "mvn"
    mvn_host: str = "0.0.0.0"
    mvn_port: int = Field(default=9763, ge=0, le=65535)
    mvn_character: int = Field(default=0, ge=0, le=255)
    mapping: dict[str, Any] | None = None
    lsl_motion_stream: str | None = None
    lsl_marker_stream: str | None = None
    button_sources: list[ButtonSourceName] = Field(default_factory=lambda: ["board", "keyboard"])
    assembly: dict[str, Any] | None = None

    def settings(self) -> dict[str, Any]:
        """The `LiveSourceConfig.from_dict` input (everything but kind and e_max)."""
        return self.model_dump(exclude={"kind", "e_max"}, exclude_none=True)


class LiveTrialBody(StrictModel):
    """One trial of a live session, as the lab's robot controller posts it.

    Times: `t_robot_start` is t_R0 on the cohand server's host clock (s; `GET /api/live/clock`
    gives its current value, so a robot on another machine adds its measured offset). Every
    other time is in seconds since the robot's start (t_R0 = 0), on the robot's own clock.
    The server cuts the person's series for [t_R0, t_R0 + t_end] out of the live streams.

    robot_t (M,), robot_tau (M, J) N·m, robot_qd (M, J) rad/s: the whole robot motion of the
    trial. gripper_t (K,) and gripper_pos (K, 3) (world frame, m): where the gripper held the
    mug until the release. release_time: when the gripper let go (the person took the mug).
    t_end: the mug's arrival at D. extra: the lab's own notes (stored with the trial).
    """

    robot_t: list[float]
    robot_tau: list[list[float]]
    robot_qd: list[list[float]]
    t_robot_start: float
    t_end: float = Field(gt=0.0)
    gripper_t: list[float] | None = None
    gripper_pos: list[list[float]] | None = None
    release_time: float | None = Field(default=None, ge=0.0)
    extra: dict[str, Any] = Field(default_factory=dict)


class ButtonEventIn(StrictModel):
    """A press or release of a button (the board's message). Give exactly one of t_device
    (s, the board's clock) and t_device_ms (integer ms, e.g. Arduino's millis())."""

    button: str = Field(min_length=1, max_length=32)
    kind: Literal["press", "release"]
    t_device: float | None = None
    t_device_ms: int | None = None
    source: ButtonSourceName = "board"


class ButtonAck(BaseModel):
    """The logged event, with the host time it was stamped with (s, host clock)."""

    ok: bool
    button: str
    kind: str
    source: str
    t_device: float
    t_host: float


class DeviceIn(StrictModel):
    name: str = Field(min_length=1, max_length=100)


class DeviceOut(BaseModel):
    id: int
    name: str
    created_by: str
    created_at: datetime
    revoked: bool


class DeviceCreated(DeviceOut):
    """A new device and its token: shown once, stored only as its SHA-256."""

    token: str


class ClockOut(BaseModel):
    """The server's host clock (s): the clock live trials and streams are stamped with."""

    t_host: float
