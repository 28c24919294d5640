"""Sliding-window UCB1-tuned: UCB1-tuned on the last `window` plays only.

People's preferences drift as they get used to the task (paper Sec. I), so old rewards may mislead.
This policy keeps the last W = `window` plays (arm, reward), of all arms together, and computes
Eqs. 16–17 (Auer's variance over rewards) from them alone:

    n = min(total plays, W);  n_j, μ̂_j, Σx² over arm j's plays inside the window;
    Q_j = μ̂_j + c · sqrt( (ln n / n_j) · min(1/4, V_j) ),                     (Eq. 16)
    V_j = Σx²/n_j − μ̂_j² + sqrt(2 ln n / n_j).                                (Eq. 17)

An arm with no play inside the window gets Q_j = +inf, so it is re-explored (several such arms: the
RNG picks one). The priming round, as for every policy, runs on all-time counts. The `counts`
and `means` properties are all-time (Eq. 15); `window_counts` and `window_means` are what the
index uses.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from experiment import validation as v
from experiment.policies import state_fields as sf
from experiment.policies.base import Array, Policy, argmax_random, check_count
from experiment.policies.ucb1_tuned import ucb1_tuned_indices


class SlidingWindowUCB1Tuned(Policy):
    """UCB1-tuned over the last `window` plays.

    Args:
        n_arms: number of arms K >= 1.
        window: W >= 1, how many of the most recent plays (all arms together) count.
        c: exploration scale of Eq. 16, finite and > 0.
        seed: PCG64 seed (priming order and tie breaks).
    """

    name = "sw-ucb1-tuned"

    def __init__(self, n_arms: int, window: int = 20, c: float = 0.1, seed: int = 0) -> None:
        self.window = check_count("window", window, low=1)
        self.c = v.positive_scalar("c", c)
        super().__init__(n_arms, seed)
        self._history: deque[tuple[int, float]] = deque(maxlen=self.window)

    @property
    def history(self) -> list[tuple[int, float]]:
        """The plays inside the window, oldest first, as (arm, reward)."""
        return list(self._history)

    @property
    def window_counts(self) -> list[int]:
        """n_j inside the window."""
        return [int(x) for x in self._window_stats()[0]]

    @property
    def window_means(self) -> list[float]:
        """μ̂_j inside the window; NaN for an arm with no play in it."""
        counts, means, _ = self._window_stats()
        return [float(m) if c > 0 else math.nan for c, m in zip(counts, means, strict=True)]

    def variance_bounds(self) -> list[float]:
        """V_j of Eq. 17 on the window's rewards; +inf for an arm with no play in the window."""
        counts, means, second = self._window_stats()
        return [
            float(x)
            for x in ucb1_tuned_indices(means, counts, second, len(self._history), self.c)[1]
        ]

    def _window_stats(self) -> tuple[NDArray[np.int64], Array, Array]:
        """(n_j, μ̂_j, Σx²/n_j) over the window; mean and moment are 0 where n_j = 0."""
        k = self.n_arms
        if not self._history:
            return np.zeros(k, dtype=np.int64), np.zeros(k), np.zeros(k)
        arms = np.fromiter((a for a, _ in self._history), dtype=np.int64, count=len(self._history))
        rewards = np.fromiter((r for _, r in self._history), dtype=np.float64, count=len(arms))
        counts = np.bincount(arms, minlength=k).astype(np.int64)
        safe = np.maximum(counts, 1)
        means = np.bincount(arms, weights=rewards, minlength=k) / safe
        second = np.bincount(arms, weights=rewards * rewards, minlength=k) / safe
        return counts, means, second

    def _index_array(self) -> Array:
        counts, means, second = self._window_stats()
        q, _ = ucb1_tuned_indices(means, counts, second, len(self._history), self.c)
        return q

    def _choose(self) -> int:
        return argmax_random(self._index_array(), self._rng)

    def _record(self, arm: int, reward: float) -> None:
        self._history.append((arm, reward))

    def _extra_state(self) -> dict[str, Any]:
        return {"history": [[a, r] for a, r in self._history]}

    def _load_extra(self, state: Mapping[str, Any]) -> None:
        sf.require_keys("state", state, ("history",))
        expected = min(self.total_plays, self.window)
        items = sf.sequence("state.history", state["history"], expected)
        history: deque[tuple[int, float]] = deque(maxlen=self.window)
        seen = np.zeros(self.n_arms, dtype=np.int64)
        for i, item in enumerate(items):
            pair = sf.sequence(f"state.history[{i}]", item, 2)
            arm = sf.integer(f"state.history[{i}][0]", pair[0], low=0, high=self.n_arms - 1)
            reward = sf.number(f"state.history[{i}][1]", pair[1], low=0.0, high=1.0, tol=0.0)
            seen[arm] += 1
            if seen[arm] > self._counts[arm]:
                raise ValueError(
                    f"state.history[{i}]: arm {arm} appears more often than its count "
                    f"{int(self._counts[arm])}"
                )
            history.append((arm, reward))
        self._history = history
