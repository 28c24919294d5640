"""Join the datagrams of one MVN sample into a complete sample (MV0305P §2.4.1.3).

MVN may split the data of one sampling instant over several datagrams that share its sample
counter and carry indices 0, 1, …, the last one flagged. `SampleAssembler` keeps the parts of
each pending sample, per (character, message type), and yields the sample once every index up to
the flagged one is present, joined in index order. A pending sample is dropped as incomplete
when a newer sample of its stream completes, when it has waited longer than `timeout` seconds of
host time, or when more than `max_pending` samples are pending. A sample counter far below the
last completed one (more than `restart_gap` behind) is taken as MVN restarting its stream (or
the u32 counter wrapping): the stream's state is reset rather than every datagram dropped as late.

Times are host-clock seconds as passed in by the caller.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from experiment import validation as v
from experiment.sensors.mvn_protocol import (
    Items,
    MvnDatagram,
    RejectedDatagramError,
    concat_items,
)


@dataclass(frozen=True)
class MvnSample:
    """One complete sample of one message type.

    Attributes:
        message_type: 2 (pose) or 20 (joint angles).
        sample_counter: MVN's sample counter.
        time_code_ms: MVN's time code, ms since the start of its recording (the device clock).
        character_id: the character it belongs to.
        t_host: host time at which its first datagram arrived, s.
        items: the joined items of all its datagrams.
        datagrams: how many datagrams it came in.
    """

    message_type: int
    sample_counter: int
    time_code_ms: int
    character_id: int
    t_host: float
    items: Items
    datagrams: int

    @property
    def t_device(self) -> float:
        """The time code in seconds."""
        return self.time_code_ms / 1000.0


@dataclass(frozen=True)
class AssemblyResult:
    """What one datagram produced: completed samples and how many pending ones were dropped."""

    samples: list[MvnSample]
    incomplete_dropped: int
    restarted: bool = False


@dataclass
class _Pending:
    first_t: float
    time_code_ms: int
    counts: tuple[int, int, int]
    parts: dict[int, Items] = field(default_factory=dict)
    last_index: int | None = None


@dataclass
class _Stream:
    last_completed: int | None = None
    pending: dict[int, _Pending] = field(default_factory=dict)


class SampleAssembler:
    """Reassembles multi-datagram samples (see the module docstring).

    Args:
        timeout: longest wait for a sample's missing datagrams, s of host time (> 0).
        max_pending: most samples kept pending per stream (≥ 1).
        restart_gap: a sample counter this far (or more) below the last completed one means
            the sender restarted.
    """

    def __init__(self, timeout: float = 0.5, max_pending: int = 8, restart_gap: int = 1000) -> None:
        self.timeout = v.positive_scalar("timeout", timeout)
        if isinstance(max_pending, bool) or not isinstance(max_pending, int) or max_pending < 1:
            raise ValueError(f"max_pending: must be an integer >= 1, got {max_pending!r}")
        if isinstance(restart_gap, bool) or not isinstance(restart_gap, int) or restart_gap < 1:
            raise ValueError(f"restart_gap: must be an integer >= 1, got {restart_gap!r}")
        self.max_pending = max_pending
        self.restart_gap = restart_gap
        self._streams: dict[tuple[int, int], _Stream] = {}

    def pending(self) -> int:
        """Samples currently waiting for datagrams, over all streams."""
        return sum(len(s.pending) for s in self._streams.values())

    def add(self, datagram: MvnDatagram, t_host: float) -> AssemblyResult:
        """Take one parsed datagram received at host time `t_host` (s).

        Raises:
            RejectedDatagramError: "late", "duplicate" or "inconsistent"; the assembler's state is
                unchanged by a rejected datagram.
        """
        h = datagram.header
        key = (h.character_id, h.message_type)
        stream = self._streams.setdefault(key, _Stream())
        counter = h.sample_counter
        dropped = 0
        restarted = False
        if stream.last_completed is not None and counter <= stream.last_completed:
            if stream.last_completed - counter >= self.restart_gap:
                dropped += len(stream.pending)
                stream.pending.clear()
                stream.last_completed = None
                restarted = True
            else:
                raise RejectedDatagramError(
                    "late",
                    f"sample {counter} arrived after sample {stream.last_completed} completed",
                )
        counts = (h.body_segments, h.props, h.finger_segments)
        pend = stream.pending.get(counter)
        idx = h.datagram_index
        if pend is not None:
            if pend.time_code_ms != h.time_code_ms or pend.counts != counts:
                raise RejectedDatagramError(
                    "inconsistent", f"sample {counter}: header differs from its first datagram"
                )
            if idx in pend.parts:
                raise RejectedDatagramError("duplicate", f"sample {counter}: datagram {idx} again")
            if h.is_last and (pend.last_index is not None or max(pend.parts) > idx):
                raise RejectedDatagramError(
                    "inconsistent", f"sample {counter}: last datagram {idx} conflicts"
                )
            if not h.is_last and pend.last_index is not None and idx > pend.last_index:
                raise RejectedDatagramError(
                    "inconsistent", f"sample {counter}: datagram {idx} after the last one"
                )
        else:
            while len(stream.pending) >= self.max_pending:
                del stream.pending[min(stream.pending)]
                dropped += 1
            pend = _Pending(first_t=t_host, time_code_ms=h.time_code_ms, counts=counts)
            stream.pending[counter] = pend
        pend.parts[idx] = datagram.items
        if h.is_last:
            pend.last_index = idx
        if pend.last_index is None or len(pend.parts) != pend.last_index + 1:
            return AssemblyResult([], dropped, restarted)
        del stream.pending[counter]
        stream.last_completed = counter
        older = [c for c in stream.pending if c < counter]
        for c in older:
            del stream.pending[c]
        dropped += len(older)
        sample = MvnSample(
            message_type=h.message_type,
            sample_counter=counter,
            time_code_ms=h.time_code_ms,
            character_id=h.character_id,
            t_host=pend.first_t,
            items=concat_items([pend.parts[i] for i in range(pend.last_index + 1)]),
            datagrams=pend.last_index + 1,
        )
        return AssemblyResult([sample], dropped, restarted)

    def expire(self, t_host: float) -> int:
        """Drop samples pending for longer than `timeout` at host time `t_host`; return how many."""
        dropped = 0
        for stream in self._streams.values():
            stale = [c for c, p in stream.pending.items() if t_host - p.first_t > self.timeout]
            for c in stale:
                del stream.pending[c]
            dropped += len(stale)
        return dropped
