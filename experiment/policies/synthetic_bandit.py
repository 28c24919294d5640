"""A seeded stationary bandit with rewards in [0, 1], to exercise policies without a person.

Arm j pays either a Bernoulli reward (1 with probability p_j, else 0) or a normal reward around
p_j with sd `sd`, clipped to [0, 1]. It stands in for the coefficiency score only in tests and
benchmarks; the study itself gets rewards from the synthetic participant or a real one.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from experiment import validation as v
from experiment.policies.base import Policy, check_seed

Noise = Literal["bernoulli", "gaussian"]


@dataclass
class SyntheticBandit:
    """Arms with expected rewards `p` (each in [0, 1]).

    Args:
        p: expected reward of every arm.
        noise: "bernoulli" or "gaussian" (normal around p_j, sd `sd`, clipped to [0, 1]).
        sd: sd of the gaussian noise, >= 0.
        seed: PCG64 seed of the reward draws.
    """

    p: Sequence[float]
    noise: Noise = "bernoulli"
    sd: float = 0.1
    seed: int = 0
    _rng: np.random.Generator = field(init=False, repr=False)

    def __post_init__(self) -> None:
        probs = v.finite_array("p", self.p, shape=(None,))
        for j, x in enumerate(probs):
            v.unit_interval(f"p[{j}]", x)
        self.p = tuple(float(x) for x in probs)
        if self.noise not in ("bernoulli", "gaussian"):
            raise ValueError(f"noise: expected 'bernoulli' or 'gaussian', got {self.noise!r}")
        self.sd = v.nonnegative_scalar("sd", self.sd)
        self.seed = check_seed(self.seed)
        self._rng = np.random.Generator(np.random.PCG64(self.seed))

    @property
    def n_arms(self) -> int:
        return len(self.p)

    @property
    def best_arm(self) -> int:
        """The arm with the highest expected reward (the first, if several share it)."""
        return int(np.argmax(self.p))

    def pull(self, arm: int) -> float:
        """One reward of `arm`, in [0, 1]."""
        if isinstance(arm, bool) or not isinstance(arm, int | np.integer):
            raise ValueError(f"arm: expected an integer arm index, got {arm!r}")
        if not 0 <= int(arm) < self.n_arms:
            raise ValueError(f"arm: must lie in [0, {self.n_arms - 1}], got {arm}")
        pj = self.p[int(arm)]
        if self.noise == "bernoulli":
            return float(self._rng.random() < pj)
        return float(np.clip(self._rng.normal(pj, self.sd), 0.0, 1.0))


def run_policy(policy: Policy, bandit: SyntheticBandit, n_trials: int) -> list[tuple[int, float]]:
    """Play `n_trials` rounds of select → pull → update; returns the (arm, reward) of each round."""
    if policy.n_arms != bandit.n_arms:
        raise ValueError(f"bandit: has {bandit.n_arms} arms but the policy has {policy.n_arms}")
    if isinstance(n_trials, bool) or not isinstance(n_trials, int) or n_trials < 0:
        raise ValueError(f"n_trials: expected an integer >= 0, got {n_trials!r}")
    out: list[tuple[int, float]] = []
    for _ in range(n_trials):
        arm = policy.select()
        reward = bandit.pull(arm)
        policy.update(arm, reward)
        out.append((arm, reward))
    return out
