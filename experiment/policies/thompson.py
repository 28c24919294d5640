"""Gaussian Thompson sampling, a Bayesian baseline.

Each arm's expected reward θ_j has a normal prior N(m₀, s₀²); each reward is modelled as
x ~ N(θ_j, σ²) with a known noise sd σ. After n_j rewards with mean μ̂_j (Eq. 15) the conjugate
posterior is N(m_j, s_j²) with

    1/s_j² = 1/s₀² + n_j/σ²,        m_j = s_j² · (m₀/s₀² + n_j μ̂_j/σ²).

After the priming round, `select` draws one θ_j from every posterior and plays the largest (ties,
which have probability zero, broken by the RNG). The index shown is the posterior mean m_j.
"""

from __future__ import annotations

import numpy as np

from experiment import validation as v
from experiment.policies.base import Array, Policy, argmax_random


class GaussianThompson(Policy):
    """Thompson sampling with independent normal–normal posteriors.

    Args:
        n_arms: number of arms K >= 1.
        prior_mean: m₀, the prior mean of every arm's expected reward (finite).
        prior_sd: s₀ > 0, the prior sd.
        noise_sd: σ > 0, the assumed sd of a reward around its arm's expected reward.
        seed: PCG64 seed (priming order and posterior draws).
    """

    name = "thompson"

    def __init__(
        self,
        n_arms: int,
        prior_mean: float = 0.5,
        prior_sd: float = 0.5,
        noise_sd: float = 0.1,
        seed: int = 0,
    ) -> None:
        self.prior_mean = v.finite_scalar("prior_mean", prior_mean)
        self.prior_sd = v.positive_scalar("prior_sd", prior_sd)
        self.noise_sd = v.positive_scalar("noise_sd", noise_sd)
        super().__init__(n_arms, seed)

    def posterior(self) -> tuple[list[float], list[float]]:
        """(posterior means m_j, posterior sds s_j) of every arm; the prior for unplayed arms."""
        mean, sd = self._posterior()
        return [float(x) for x in mean], [float(x) for x in sd]

    def _posterior(self) -> tuple[Array, Array]:
        prior_prec = 1.0 / self.prior_sd**2
        noise_prec = 1.0 / self.noise_sd**2
        prec = prior_prec + self._counts * noise_prec
        mean = (prior_prec * self.prior_mean + noise_prec * self._counts * self._means) / prec
        return mean, 1.0 / np.sqrt(prec)

    def _index_array(self) -> Array:
        mean, _ = self._posterior()
        return np.where(self._played(), mean, np.inf)

    def _choose(self) -> int:
        mean, sd = self._posterior()
        return argmax_random(self._rng.normal(mean, sd), self._rng)
