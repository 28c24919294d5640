"""ε-greedy, a baseline without confidence bounds.

After the priming round, each choice draws u ~ U[0, 1) from the policy's RNG: if u < ε it plays
an arm drawn uniformly from all K arms (exploration), otherwise the arm with the best mean μ̂_j
(Eq. 15), ties broken by the RNG (exploitation). The index shown is the mean itself.
"""

from __future__ import annotations

import numpy as np

from experiment import validation as v
from experiment.policies.base import Array, Policy, argmax_random


class EpsilonGreedy(Policy):
    """ε-greedy with a seeded priming round.

    Args:
        n_arms: number of arms K >= 1.
        epsilon: exploration probability ε ∈ [0, 1].
        seed: PCG64 seed (priming order, exploration draws, tie breaks).
    """

    name = "epsilon-greedy"

    def __init__(self, n_arms: int, epsilon: float = 0.1, seed: int = 0) -> None:
        self.epsilon = v.unit_interval("epsilon", epsilon)
        super().__init__(n_arms, seed)

    def _index_array(self) -> Array:
        return np.where(self._played(), self._means, np.inf)

    def _choose(self) -> int:
        if self._rng.random() < self.epsilon:
            return int(self._rng.integers(self.n_arms))
        return argmax_random(self._means, self._rng)
