"""The MVN stream decoder: datagrams in, buffered head pose and joint angles out.

`MvnDecoder.feed(datagram, t_host)` is the single entry point for received bytes. It parses the
datagram (`mvn_protocol`), joins multi-datagram samples (`mvn_samples`), maps complete samples to
cohand's frame and columns (`mvn_mapping`) and appends them to `MotionBuffers` (source "mvn"):
pose samples (type 02) to `buffers.pose`, joint-angle samples (type 20) to `buffers.joints`, each
with t_device = MVN's time code (s) and t_host = the arrival time of the sample's first datagram.

Nothing raises out of `feed`: every datagram that cannot be used is counted in `drops`
(`DropCounts`) under its reason and logged, at most one line per reason per `log_interval`
seconds. Every received datagram is either accepted (`stats.accepted`) or counted in exactly one
datagram-level counter, so ``stats.received == stats.accepted + drops.datagrams()``.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

from experiment.sensors.buffers import MotionBuffers
from experiment.sensors.mvn_mapping import MissingItemError, MvnMapping
from experiment.sensors.mvn_protocol import (
    BODY_SEGMENTS,
    DropCounts,
    JointItems,
    PoseItems,
    RejectedDatagramError,
    parse_datagram,
)
from experiment.sensors.mvn_samples import MvnSample, SampleAssembler
from experiment.sensors.ratelimit import RateLimitedLog

LOG = logging.getLogger("cohand.sensors.mvn")


@dataclass
class DecoderStats:
    """Counts of what the decoder did.

    Attributes:
        received: datagrams fed.
        accepted: datagrams parsed and taken by the sample assembler.
        pose_samples: complete pose samples buffered.
        joint_samples: complete joint-angle samples buffered.
        restarts: times the sender's sample counter restarted.
    """

    received: int = 0
    accepted: int = 0
    pose_samples: int = 0
    joint_samples: int = 0
    restarts: int = 0


class MvnDecoder:
    """Decodes an MVN datagram stream into `MotionBuffers` (see the module docstring).

    Args:
        mapping: frames, units and joint signs; defaults to `MvnMapping()`.
        buffers: where samples go; a new `MotionBuffers("mvn")` when None.
        character_id: the MVN character followed; datagrams of others are dropped.
        body_segments: body segment count expected in headers (23).
        sample_timeout: longest wait for the missing datagrams of a sample, s.
        max_pending: samples kept waiting per message type.
        log_interval: at most one log line per drop reason per this many seconds.
        logger: where drop lines go.
    """

    def __init__(
        self,
        mapping: MvnMapping | None = None,
        buffers: MotionBuffers | None = None,
        *,
        character_id: int = 0,
        body_segments: int = BODY_SEGMENTS,
        sample_timeout: float = 0.5,
        max_pending: int = 8,
        log_interval: float = 5.0,
        logger: logging.Logger | None = None,
    ) -> None:
        self.mapping = MvnMapping() if mapping is None else mapping
        if not isinstance(self.mapping, MvnMapping):
            raise ValueError("mapping: expected an MvnMapping")
        self.buffers = MotionBuffers("mvn") if buffers is None else buffers
        if not isinstance(self.buffers, MotionBuffers):
            raise ValueError("buffers: expected MotionBuffers")
        for name, value in (("character_id", character_id), ("body_segments", body_segments)):
            if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= 255:
                raise ValueError(f"{name}: must be an integer in [0, 255], got {value!r}")
        self.character_id = character_id
        self.body_segments = body_segments
        self.assembler = SampleAssembler(timeout=sample_timeout, max_pending=max_pending)
        self.drops = DropCounts()
        self.stats = DecoderStats()
        self._log = RateLimitedLog(logger or LOG, interval=log_interval)
        self._last_t = -math.inf

    def feed(self, datagram: bytes, t_host: float) -> list[MvnSample]:
        """Take one received datagram, arrived at host time `t_host` (s).

        Returns:
            The samples it completed (usually zero or one); never raises.
        """
        self.stats.received += 1
        try:
            t = float(t_host)
            if not math.isfinite(t):
                raise RejectedDatagramError("internal_error", f"host time {t_host!r} is not finite")
            self._last_t = t
            self._expire(t)
            if not isinstance(datagram, bytes | bytearray | memoryview):
                raise RejectedDatagramError(
                    "internal_error", f"expected bytes, got {type(datagram).__name__}"
                )
            parsed = parse_datagram(bytes(datagram), body_segments=self.body_segments)
            if parsed.header.character_id != self.character_id:
                raise RejectedDatagramError(
                    "other_character",
                    f"character {parsed.header.character_id}, following {self.character_id}",
                )
            result = self.assembler.add(parsed, t)
        except RejectedDatagramError as err:
            self.drops.add(err.reason)
            self._log.warn(err.reason, f"dropped MVN datagram: {err.detail}", self._last_t)
            return []
        except Exception as err:  # a bug must not stop the stream: count, log, go on
            self.drops.add("internal_error")
            if self._log.warn("internal_error", f"dropped MVN datagram: {err!r}", self._last_t):
                LOG.debug("internal error decoding an MVN datagram", exc_info=True)
            return []
        self.stats.accepted += 1
        if result.restarted:
            self.stats.restarts += 1
            self._log.warn("restart", "MVN sample counter restarted", t)
        self._count_incomplete(result.incomplete_dropped, t)
        for sample in result.samples:
            self._buffer(sample, t)
        return result.samples

    def expire(self, t_host: float) -> int:
        """Drop samples waiting too long at host time `t_host`; returns how many (counted)."""
        try:
            return self._expire(float(t_host))
        except Exception:
            return 0

    def _expire(self, t: float) -> int:
        n = self.assembler.expire(t)
        self._count_incomplete(n, t)
        return n

    def _count_incomplete(self, n: int, t: float) -> None:
        if n:
            self.drops.add("incomplete_sample", n)
            self._log.warn("incomplete_sample", f"{n} MVN sample(s) with datagrams missing", t)

    def _buffer(self, sample: MvnSample, t: float) -> None:
        try:
            if isinstance(sample.items, PoseItems):
                row = self.mapping.map_pose(sample.items)
                self.buffers.pose.append(sample.t_device, sample.t_host, row)
                self.stats.pose_samples += 1
            elif isinstance(sample.items, JointItems):
                row = self.mapping.map_joints(sample.items)
                self.buffers.joints.append(sample.t_device, sample.t_host, row)
                self.stats.joint_samples += 1
        except MissingItemError as err:
            reason = "missing_segment" if isinstance(sample.items, PoseItems) else "missing_joint"
            self.drops.add(reason)
            self._log.warn(reason, f"MVN sample {sample.sample_counter}: {err}", t)
        except Exception as err:
            self.drops.add("rejected_sample")
            self._log.warn("rejected_sample", f"MVN sample {sample.sample_counter}: {err!r}", t)
