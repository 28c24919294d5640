"""Log lines that a flood of bad input cannot multiply: at most one line per reason per interval.

A sensor that sends garbage at 240 Hz would otherwise write 240 warnings a second. Each reason
(e.g. "truncated") is logged the first time it occurs and then at most once every `interval`
seconds, with the number of occurrences suppressed since its last line. Times are whatever clock
the caller passes (the host clock of the receiver), in seconds, so the behaviour is deterministic.
"""

from __future__ import annotations

import logging

from experiment import validation as v


class RateLimitedLog:
    """Rate-limited warnings, keyed by a short reason string.

    Args:
        logger: where the lines go.
        interval: minimum time between two lines of the same reason, s (> 0).
        level: logging level of the lines.
    """

    def __init__(
        self, logger: logging.Logger, interval: float = 5.0, level: int = logging.WARNING
    ) -> None:
        self._logger = logger
        self._interval = v.positive_scalar("interval", interval)
        self._level = level
        self._last: dict[str, float] = {}
        self._suppressed: dict[str, int] = {}
        self.lines_written = 0

    def warn(self, reason: str, message: str, t: float) -> bool:
        """Log `message` under `reason` at time `t` (s) unless that reason logged recently.

        Returns:
            True when a line was written, False when it was suppressed (and counted).
        """
        last = self._last.get(reason)
        if last is not None and t - last < self._interval and t >= last:
            self._suppressed[reason] = self._suppressed.get(reason, 0) + 1
            return False
        skipped = self._suppressed.pop(reason, 0)
        suffix = f" ({skipped} more suppressed)" if skipped else ""
        self._logger.log(self._level, "%s: %s%s", reason, message, suffix)
        self._last[reason] = t
        self.lines_written += 1
        return True

    def suppressed(self, reason: str) -> int:
        """Occurrences of `reason` not logged since its last line."""
        return self._suppressed.get(reason, 0)
