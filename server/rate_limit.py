"""Failed-login limiter: at most N failures per (username, client address) in a sliding window.

Kept in memory: cohand serves from one process, and a restart forgetting failures costs an
attacker a restart per five guesses. The clock is injectable for tests.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable


class LoginLimiter:
    """Counts failures per key; `retry_after(key)` > 0 means the key is blocked for that long.

    Args:
        max_failures: failures allowed within the window; one more attempt is refused.
        window_s: the sliding window, s.
        clock: monotonic time source, s.
    """

    def __init__(
        self,
        max_failures: int = 5,
        window_s: float = 300.0,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        if max_failures < 1:
            raise ValueError("max_failures: must be >= 1")
        if not window_s > 0:
            raise ValueError("window_s: must be > 0")
        self.max_failures = max_failures
        self.window_s = window_s
        self._clock = clock
        self._failures: dict[tuple[str, str], deque[float]] = {}
        self._lock = threading.Lock()

    def _prune(self, key: tuple[str, str], now: float) -> deque[float]:
        q = self._failures.setdefault(key, deque())
        while q and now - q[0] >= self.window_s:
            q.popleft()
        return q

    def retry_after(self, username: str, client: str) -> float:
        """Seconds until another attempt is allowed (0 if allowed now)."""
        key = (username.casefold(), client)
        with self._lock:
            now = self._clock()
            q = self._prune(key, now)
            if len(q) < self.max_failures:
                if not q:
                    self._failures.pop(key, None)
                return 0.0
            return max(0.0, self.window_s - (now - q[0]))

    def failed(self, username: str, client: str) -> None:
        key = (username.casefold(), client)
        with self._lock:
            now = self._clock()
            self._prune(key, now).append(now)

    def succeeded(self, username: str, client: str) -> None:
        with self._lock:
            self._failures.pop((username.casefold(), client), None)
