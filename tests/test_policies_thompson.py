"""Gaussian Thompson sampling: conjugate posterior by hand, sampling, convergence."""

from __future__ import annotations

import math

import numpy as np
import pytest

from experiment.policies import GaussianThompson, SyntheticBandit, run_policy

SCRIPT_S = [(0, 0.6), (1, 0.5), (2, 1.0), (0, 0.8), (2, 0.2), (2, 0.6)]


def scripted() -> GaussianThompson:
    policy = GaussianThompson(3, prior_mean=0.5, prior_sd=0.5, noise_sd=0.1, seed=1)
    for arm, reward in SCRIPT_S:
        policy.update(arm, reward)
    return policy


def test_posterior_by_hand() -> None:
    policy = scripted()
    # prior precision 1/0.5² = 4, noise precision 1/0.1² = 100
    # arm 0: n = 2, μ̂ = 0.7: precision 4 + 200 = 204, mean (4·0.5 + 100·2·0.7)/204 = 142/204
    #   = 0.6960784, sd 1/sqrt(204) = 0.0700140
    # arm 1: n = 1, μ̂ = 0.5: precision 104, mean (2 + 50)/104 = 0.5, sd 1/sqrt(104) = 0.0980581
    # arm 2: n = 3, μ̂ = 0.6: precision 304, mean (2 + 180)/304 = 0.5986842, sd 0.0573539
    mean, sd = policy.posterior()
    assert mean == pytest.approx([0.6960784, 0.5, 0.5986842], abs=1e-6)
    assert sd == pytest.approx([0.0700140, 0.0980581, 0.0573539], abs=1e-6)
    assert policy.index_values() == pytest.approx(mean, abs=1e-15)


def test_unplayed_arm_posterior_is_the_prior() -> None:
    policy = GaussianThompson(2, prior_mean=0.3, prior_sd=0.2)
    mean, sd = policy.posterior()
    assert mean == [0.3, 0.3]
    assert sd == pytest.approx([0.2, 0.2])
    assert policy.index_values() == [math.inf, math.inf]


def test_select_plays_the_largest_posterior_draw() -> None:
    policy = scripted()
    mean, sd = policy.posterior()
    twin = np.random.Generator(np.random.PCG64())
    twin.bit_generator.state = policy.state_dict()["rng"]
    for _ in range(40):
        expected = int(np.argmax(twin.normal(mean, sd)))
        assert policy.select() == expected


def test_choice_frequencies_follow_the_posteriors() -> None:
    policy = scripted()
    picks = np.bincount([policy.select() for _ in range(4000)], minlength=3) / 4000
    # arm 0's posterior N(0.696, 0.070²) beats arm 2's N(0.599, 0.057²) with probability
    # Φ(0.0974/sqrt(0.0700² + 0.0574²)) = Φ(1.076) ≈ 0.86, and beats arm 1's N(0.5, 0.098²)
    # with Φ(0.196/0.120) = Φ(1.63) ≈ 0.95, so arm 0 wins about 0.81–0.86 of the draws
    assert 0.75 < picks[0] < 0.90
    assert picks[0] > picks[2] > picks[1]


@pytest.mark.parametrize("seed", range(4))
def test_converges_on_noisy_rewards(seed: int) -> None:
    policy = GaussianThompson(4, seed=seed)
    bandit = SyntheticBandit([0.2, 0.5, 0.8, 0.35], noise="gaussian", sd=0.1, seed=500 + seed)
    history = run_policy(policy, bandit, 300)
    last = [arm for arm, _ in history[-100:]]
    assert last.count(2) >= 95


@pytest.mark.parametrize("seed", range(4))
def test_converges_on_bernoulli_rewards_with_matching_noise(seed: int) -> None:
    policy = GaussianThompson(4, noise_sd=0.5, seed=seed)
    bandit = SyntheticBandit([0.2, 0.5, 0.8, 0.35], seed=600 + seed)
    history = run_policy(policy, bandit, 400)
    last = [arm for arm, _ in history[-100:]]
    assert last.count(2) >= 80


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"prior_mean": math.nan}, "prior_mean"),
        ({"prior_mean": math.inf}, "prior_mean"),
        ({"prior_sd": 0.0}, "prior_sd"),
        ({"prior_sd": -1.0}, "prior_sd"),
        ({"noise_sd": 0.0}, "noise_sd"),
        ({"noise_sd": math.inf}, "noise_sd"),
    ],
)
def test_bad_parameters(kwargs: dict[str, float], field: str) -> None:
    with pytest.raises(ValueError, match=rf"^{field}"):
        GaussianThompson(3, **kwargs)
