"""Bounded buffers of timestamped samples, as the live streams fill them.

Every sample carries two times: `t_device`, the source's own clock (MVN's time code, an LSL
outlet's clock), and `t_host`, the host clock when it arrived (or, for LSL, the source time
already mapped to the host clock; see `experiment.sensors.lsl_inlet`). Both in seconds. The host
clock is the one the rest of the trial uses (time.monotonic by default). `experiment.sensors.
clock` turns the pairs into clock offsets when a trial is assembled.

Column layouts (all in cohand's world frame, metres, radians, quaternions (w, x, y, z)):
    POSE_COLUMNS   head centre position (3), head orientation world-from-head (4), right hand
                   (segment origin, at the wrist) position (3) and orientation (4): 14 columns.
    JOINT_COLUMNS  right_elbow flexion, right_elbow pronation_supination, right_wrist
                   flexion_extension, right_wrist radial_ulnar: 4 columns, with the sign
                   conventions of `experiment.metrics.rom.NORMATIVE_ROM`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from experiment import validation as v

Array = NDArray[np.float64]

POSE_COLUMNS: tuple[str, ...] = (
    "head_x",
    "head_y",
    "head_z",
    "head_qw",
    "head_qx",
    "head_qy",
    "head_qz",
    "hand_x",
    "hand_y",
    "hand_z",
    "hand_qw",
    "hand_qx",
    "hand_qy",
    "hand_qz",
)
HEAD_POS = slice(0, 3)
HEAD_QUAT = slice(3, 7)
HAND_POS = slice(7, 10)
HAND_QUAT = slice(10, 14)

JOINT_COLUMNS: tuple[str, ...] = (
    "right_elbow.flexion",
    "right_elbow.pronation_supination",
    "right_wrist.flexion_extension",
    "right_wrist.radial_ulnar",
)
JOINT_GROUPS: dict[str, slice] = {"right_elbow": slice(0, 2), "right_wrist": slice(2, 4)}
"""cohand joint name -> its columns in JOINT_COLUMNS (DoF order of NORMATIVE_ROM)."""

DEFAULT_CAPACITY = 1 << 17
"""Samples kept per buffer by default: 131072, about 9 minutes at MVN's 240 Hz."""


@dataclass(frozen=True)
class BufferedSamples:
    """A copy of some buffered samples, in arrival order.

    Attributes:
        columns: names of the value columns.
        t_device: (N,) source-clock times, s.
        t_host: (N,) host-clock times, s.
        values: (N, W) the samples.
    """

    columns: tuple[str, ...]
    t_device: Array
    t_host: Array
    values: Array

    def __len__(self) -> int:
        return int(self.t_device.shape[0])

    def take(self, mask_or_index: Any) -> BufferedSamples:
        """The samples selected by a boolean mask or an index array."""
        return BufferedSamples(
            self.columns,
            self.t_device[mask_or_index],
            self.t_host[mask_or_index],
            self.values[mask_or_index],
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (lists of floats)."""
        return {
            "columns": list(self.columns),
            "t_device": self.t_device.tolist(),
            "t_host": self.t_host.tolist(),
            "values": self.values.tolist(),
        }


class SampleBuffer:
    """A ring buffer of (t_device, t_host, values) rows; the oldest rows are overwritten.

    Args:
        columns: names of the W value columns.
        capacity: rows kept (≥ 1).
    """

    def __init__(self, columns: tuple[str, ...], capacity: int = DEFAULT_CAPACITY) -> None:
        if not columns or not all(isinstance(c, str) and c for c in columns):
            raise ValueError("columns: expected non-empty column names")
        if isinstance(capacity, bool) or not isinstance(capacity, int) or capacity < 1:
            raise ValueError(f"capacity: must be an integer >= 1, got {capacity!r}")
        self.columns = tuple(columns)
        self.capacity = capacity
        self._t_device = np.empty(capacity)
        self._t_host = np.empty(capacity)
        self._values = np.empty((capacity, len(columns)))
        self._next = 0
        self._count = 0
        self.overwritten = 0

    @property
    def width(self) -> int:
        """Number of value columns."""
        return len(self.columns)

    def __len__(self) -> int:
        return self._count

    def append(self, t_device: float, t_host: float, values: ArrayLike) -> None:
        """Add one sample; every value must be finite (ValueError otherwise, nothing added)."""
        td = v.finite_scalar("t_device", t_device)
        th = v.finite_scalar("t_host", t_host)
        row = v.finite_array("values", values, shape=(self.width,))
        i = self._next
        self._t_device[i] = td
        self._t_host[i] = th
        self._values[i] = row
        self._next = (i + 1) % self.capacity
        if self._count == self.capacity:
            self.overwritten += 1
        else:
            self._count += 1

    def snapshot(self) -> BufferedSamples:
        """Every buffered sample, oldest first (a copy)."""
        order = self._order()
        return BufferedSamples(
            self.columns,
            self._t_device[order],
            self._t_host[order],
            self._values[order],
        )

    def received_between(self, t_from: float, t_to: float) -> BufferedSamples:
        """The samples whose host time lies in [t_from, t_to], oldest first (a copy)."""
        lo = v.finite_scalar("t_from", t_from)
        hi = v.finite_scalar("t_to", t_to)
        order = self._order()
        th = self._t_host[order]
        keep = order[(th >= lo) & (th <= hi)]
        return BufferedSamples(
            self.columns, self._t_device[keep], self._t_host[keep], self._values[keep]
        )

    def clear(self) -> None:
        """Forget every sample."""
        self._next = 0
        self._count = 0

    def _order(self) -> NDArray[np.int64]:
        start = (self._next - self._count) % self.capacity
        return (start + np.arange(self._count)) % self.capacity


class MotionBuffers:
    """The pose and joint-angle buffers of one motion source.

    Args:
        source: the source's name, which selects its clock handling when a trial is assembled
            ("mvn" for the Xsens stream, "lsl" for a Lab Streaming Layer motion stream).
        capacity: rows kept per buffer.
    """

    def __init__(self, source: str, capacity: int = DEFAULT_CAPACITY) -> None:
        if not isinstance(source, str) or not source:
            raise ValueError("source: expected a non-empty name")
        self.source = source
        self.pose = SampleBuffer(POSE_COLUMNS, capacity)
        self.joints = SampleBuffer(JOINT_COLUMNS, capacity)
