"""Offsets between a source's clock and the host clock, from (t_device, t_host) pairs.

A source stamps each sample with its own clock, t_device; the host stamps its arrival, t_host.
Then t_host = t_device + offset + delay with delay ≥ 0 (network, buffering, scheduling). Over a
window of pairs the smallest t_host − t_device is the offset plus the smallest delay: the
tightest estimate that never puts a sample after its own arrival, and robust to delays, which
only ever push pairs up ("min_delay"). Drift between the clocks (tens of ppm) is negligible over
the window of one trial. Sources whose t_host is already the source time mapped exactly to the
host clock (Lab Streaming Layer after its time correction, a keyboard stamped by the host) use
"host_stamp": their t_host is taken as is, and the offset is still recorded.

A source's clock can restart (MVN's time code counts from the start of each recording; a
microcontroller reboots). `clock_epochs` splits the pairs wherever t_device steps back, or
t_host − t_device falls more than `jump` below its running minimum (the device clock leapt
ahead); each epoch gets its own offset. Delays never start an epoch, since they only raise
t_host − t_device. Times in seconds.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from experiment import validation as v

Array = NDArray[np.float64]
ClockMethod = Literal["min_delay", "host_stamp"]
CLOCK_METHODS: tuple[ClockMethod, ...] = ("min_delay", "host_stamp")


@dataclass(frozen=True)
class ClockOffset:
    """The offset of one source's clock (one epoch of it) over a window of pairs.

    Attributes:
        source: the stream's name (e.g. "mvn.pose", "board").
        offset: host − device, s: host time = t_device + offset.
        method: "min_delay" (offset used to map t_device) or "host_stamp" (t_host used as is;
            offset recorded for reference).
        n_pairs: pairs it was estimated from.
        spread: median minus minimum of t_host − t_device, s: the typical extra delay (jitter).
        t_host_first: host time of the first pair used, s.
        t_host_last: host time of the last pair used, s.
        epoch: index of the clock epoch within the window (0 unless the clock restarted).
    """

    source: str
    offset: float
    method: ClockMethod
    n_pairs: int
    spread: float
    t_host_first: float
    t_host_last: float
    epoch: int = 0

    def __post_init__(self) -> None:
        if not isinstance(self.source, str) or not self.source:
            raise ValueError("source: expected a non-empty name")
        v.finite_scalar("offset", self.offset)
        if self.method not in CLOCK_METHODS:
            raise ValueError(f"method: expected one of {CLOCK_METHODS}, got {self.method!r}")
        if isinstance(self.n_pairs, bool) or not isinstance(self.n_pairs, int) or self.n_pairs < 1:
            raise ValueError(f"n_pairs: must be an integer >= 1, got {self.n_pairs!r}")
        v.nonnegative_scalar("spread", self.spread)
        v.finite_scalar("t_host_first", self.t_host_first)
        v.finite_scalar("t_host_last", self.t_host_last)
        if isinstance(self.epoch, bool) or not isinstance(self.epoch, int) or self.epoch < 0:
            raise ValueError(f"epoch: must be an integer >= 0, got {self.epoch!r}")

    def to_host(self, t_device: ArrayLike) -> Array:
        """Source times mapped to the host clock: t_device + offset."""
        return np.asarray(t_device, dtype=np.float64) + self.offset

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict."""
        return {
            "source": self.source,
            "offset": self.offset,
            "method": self.method,
            "n_pairs": self.n_pairs,
            "spread": self.spread,
            "t_host_first": self.t_host_first,
            "t_host_last": self.t_host_last,
            "epoch": self.epoch,
        }

    @classmethod
    def from_dict(cls, data: Any) -> ClockOffset:
        """Rebuild from `to_dict` output."""
        if not isinstance(data, dict):
            raise ValueError("clock offset: expected an object")
        return cls(**data)


def estimate_offset(
    source: str, t_device: ArrayLike, t_host: ArrayLike, method: ClockMethod = "min_delay"
) -> ClockOffset:
    """The offset over all given pairs (one clock epoch): min of t_host − t_device.

    Args:
        source: stream name, recorded.
        t_device: (N,) source-clock times, s, N ≥ 1.
        t_host: (N,) host-clock arrival times, s.
        method: recorded with the offset (see `ClockOffset.method`).
    """
    td, th = _pairs(t_device, t_host)
    if method not in CLOCK_METHODS:
        raise ValueError(f"method: expected one of {CLOCK_METHODS}, got {method!r}")
    d = th - td
    low = float(np.min(d))
    return ClockOffset(
        source=source,
        offset=low,
        method=method,
        n_pairs=int(d.shape[0]),
        spread=max(0.0, float(np.median(d)) - low),
        t_host_first=float(np.min(th)),
        t_host_last=float(np.max(th)),
    )


def clock_epochs(t_device: ArrayLike, t_host: ArrayLike, *, jump: float = 1.0) -> NDArray[np.int64]:
    """Epoch index (0, 1, …) of each pair, in the given (arrival) order; see the module docstring.

    Args:
        t_device: (N,) source-clock times, s.
        t_host: (N,) host-clock times, s.
        jump: how far, s, t_host − t_device may fall below its running minimum before the
            device clock counts as having leapt ahead (> 0).
    """
    td, th = _pairs(t_device, t_host)
    tol = v.positive_scalar("jump", jump)
    d = th - td
    n = d.shape[0]
    starts = [0, *(np.flatnonzero(np.diff(td) < 0.0) + 1).tolist()]
    boundaries: list[int] = []
    for k, start in enumerate(starts):
        stop = starts[k + 1] if k + 1 < len(starts) else n
        s = start
        while s < stop:
            boundaries.append(s)
            running = np.minimum.accumulate(d[s:stop])
            leaps = np.flatnonzero(d[s + 1 : stop] < running[:-1] - tol)
            if leaps.size == 0:
                break
            s = s + 1 + int(leaps[0])
    labels = np.zeros(n, dtype=np.int64)
    for b in boundaries[1:]:
        labels[b:] += 1
    return labels


def map_to_host(
    source: str,
    t_device: ArrayLike,
    t_host: ArrayLike,
    *,
    method: ClockMethod = "min_delay",
    jump: float = 1.0,
) -> tuple[Array, list[ClockOffset]]:
    """Host-clock times of samples, and the offsets used, one per clock epoch.

    With "min_delay" each sample's time is t_device + the offset of its epoch; with
    "host_stamp" it is t_host. Pairs in arrival order.

    Returns:
        ((N,) host-clock times, s; the `ClockOffset` of every epoch, in order).
    """
    td, th = _pairs(t_device, t_host)
    if method not in CLOCK_METHODS:
        raise ValueError(f"method: expected one of {CLOCK_METHODS}, got {method!r}")
    labels = clock_epochs(td, th, jump=jump)
    mapped = th.copy() if method == "host_stamp" else np.empty_like(td)
    offsets: list[ClockOffset] = []
    for epoch in range(int(labels[-1]) + 1):
        sel = labels == epoch
        est = estimate_offset(source, td[sel], th[sel], method)
        est = ClockOffset(**{**est.to_dict(), "epoch": epoch})
        offsets.append(est)
        if method == "min_delay":
            mapped[sel] = td[sel] + est.offset
    return mapped, offsets


def _pairs(t_device: ArrayLike, t_host: ArrayLike) -> tuple[Array, Array]:
    td = v.finite_array("t_device", t_device, shape=(None,))
    th = v.finite_array("t_host", t_host, shape=(None,))
    v.same_length("t_host", th, td.shape[0], "t_device")
    return td, th
