"""UCB1 (Auer, Cesa-Bianchi & Fischer 2002), a baseline for the paper's UCB1-tuned.

At total play count n (plays made so far, before the choice) the index of an arm j played
n_j >= 1 times with mean μ̂_j (Eq. 15) is

    Q_j = μ̂_j + c · sqrt(2 ln n / n_j),

the form of Eq. 16 with the variance term min(1/4, V_j) replaced by its worst case 2 (Auer's
original index has c = 1). The policy plays argmax_j Q_j (Eq. 18), ties broken by the RNG.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from experiment import validation as v
from experiment.policies.base import Array, Policy, argmax_random


def ucb1_indices(means: Array, counts: NDArray[np.int64], n: int, c: float) -> Array:
    """Q_j = μ̂_j + c·sqrt(2 ln n / n_j) for every arm; +inf where `counts` is 0."""
    played = counts > 0
    q = np.full(means.shape, np.inf)
    if not played.any():
        return q
    if n < 1:
        raise ValueError(f"n: must be >= 1 when an arm was played, got {n}")
    nj = counts[played].astype(np.float64)
    q[played] = means[played] + c * np.sqrt(2.0 * math.log(n) / nj)
    return q


class UCB1(Policy):
    """UCB1 with a seeded priming round.

    Args:
        n_arms: number of arms K >= 1.
        c: exploration scale, finite and > 0 (Auer: 1).
        seed: PCG64 seed (priming order and tie breaks).
    """

    name = "ucb1"

    def __init__(self, n_arms: int, c: float = 1.0, seed: int = 0) -> None:
        self.c = v.positive_scalar("c", c)
        super().__init__(n_arms, seed)

    def _index_array(self) -> Array:
        return ucb1_indices(self._means, self._counts, self.total_plays, self.c)

    def _choose(self) -> int:
        return argmax_random(self._index_array(), self._rng)
