"""Property tests over every policy: statistics, index bounds, round trips, valid choices."""

from __future__ import annotations

import json
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from experiment.policies import (
    POLICIES,
    GaussianThompson,
    SlidingWindowUCB1Tuned,
    UCB1Tuned,
    argmax_random,
    make_policy,
    policy_from_state,
)

rewards = st.floats(min_value=0.0, max_value=1.0, allow_nan=False)


@st.composite
def scripts(draw: st.DrawFn, min_plays: int = 0) -> tuple[int, list[tuple[int, float]]]:
    n_arms = draw(st.integers(1, 6))
    plays = draw(
        st.lists(st.tuples(st.integers(0, n_arms - 1), rewards), min_size=min_plays, max_size=60)
    )
    return n_arms, plays


def per_arm(n_arms: int, plays: list[tuple[int, float]]) -> list[list[float]]:
    out: list[list[float]] = [[] for _ in range(n_arms)]
    for arm, reward in plays:
        out[arm].append(reward)
    return out


@settings(max_examples=60, deadline=None)
@given(name=st.sampled_from(sorted(POLICIES)), script=scripts(), seed=st.integers(0, 2**32))
def test_counts_and_means_match_the_plays(
    name: str, script: tuple[int, list[tuple[int, float]]], seed: int
) -> None:
    n_arms, plays = script
    policy = make_policy(name, n_arms, seed=seed)
    for arm, reward in plays:
        policy.update(arm, reward)
    by_arm = per_arm(n_arms, plays)
    assert policy.counts == [len(r) for r in by_arm]
    assert policy.total_plays == len(plays)
    q = policy.index_values()
    for j, rs in enumerate(by_arm):
        if rs:
            assert math.isclose(policy.means[j], math.fsum(rs) / len(rs), abs_tol=1e-9)
            assert math.isfinite(q[j]) or name == "sw-ucb1-tuned"
        else:
            assert math.isnan(policy.means[j])
            assert q[j] == math.inf
    arm = policy.select()
    assert isinstance(arm, int) and 0 <= arm < n_arms
    if policy.is_priming:
        assert policy.counts[arm] == 0


@settings(max_examples=60, deadline=None)
@given(
    script=scripts(min_plays=1),
    c=st.floats(0.01, 5.0),
    variance=st.sampled_from(["auer", "paper"]),
)
def test_ucb1_tuned_bonus_is_bounded(
    script: tuple[int, list[tuple[int, float]]], c: float, variance: str
) -> None:
    n_arms, plays = script
    policy = UCB1Tuned(n_arms, c=c, variance=variance)
    for arm, reward in plays:
        policy.update(arm, reward)
    n = len(plays)
    by_arm = per_arm(n_arms, plays)
    for j, (q, mu, v) in enumerate(
        zip(policy.index_values(), policy.means, policy.variance_bounds(), strict=True)
    ):
        nj = len(by_arm[j])
        if nj == 0:
            continue
        # 0 <= Q − μ̂ <= c·sqrt(ln n / n_j · 1/4)
        cap = c * math.sqrt(math.log(n) / nj * 0.25)
        assert -1e-12 <= q - mu <= cap + 1e-12
        if variance == "auer":
            # V − sqrt(2 ln n / n_j) is the sample variance of the rewards
            sample_var = float(np.var(by_arm[j]))
            assert math.isclose(v - math.sqrt(2 * math.log(n) / nj), sample_var, abs_tol=1e-9)


@settings(max_examples=40, deadline=None)
@given(
    name=st.sampled_from(sorted(POLICIES)),
    script=scripts(),
    seed=st.integers(0, 2**63),
    n_next=st.integers(1, 15),
)
def test_json_round_trip_preserves_future_choices(
    name: str, script: tuple[int, list[tuple[int, float]]], seed: int, n_next: int
) -> None:
    n_arms, plays = script
    policy = make_policy(name, n_arms, seed=seed)
    for arm, reward in plays:
        policy.select()  # consume the RNG as a live session would
        policy.update(arm, reward)
    rebuilt = policy_from_state(json.loads(json.dumps(policy.state_dict(), allow_nan=False)))
    assert rebuilt.state_dict() == policy.state_dict()
    for step in range(n_next):
        a, b = policy.select(), rebuilt.select()
        assert a == b
        reward = ((a + 1) * 0.37 + step * 0.11) % 1.0
        policy.update(a, reward)
        rebuilt.update(b, reward)


@settings(max_examples=50, deadline=None)
@given(script=scripts(), window=st.integers(1, 25))
def test_sliding_window_uses_exactly_the_last_plays(
    script: tuple[int, list[tuple[int, float]]], window: int
) -> None:
    n_arms, plays = script
    policy = SlidingWindowUCB1Tuned(n_arms, window=window)
    for arm, reward in plays:
        policy.update(arm, reward)
    recent = plays[-window:] if plays else []
    assert policy.history == recent
    by_arm = per_arm(n_arms, recent)
    assert policy.window_counts == [len(r) for r in by_arm]
    for j, rs in enumerate(by_arm):
        if rs:
            assert math.isclose(policy.window_means[j], math.fsum(rs) / len(rs), abs_tol=1e-9)
        else:
            assert policy.index_values()[j] == math.inf


@settings(max_examples=50, deadline=None)
@given(script=scripts(min_plays=1), prior_mean=st.floats(-1, 2), prior_sd=st.floats(0.01, 3))
def test_thompson_posterior_mean_lies_between_prior_and_sample_mean(
    script: tuple[int, list[tuple[int, float]]], prior_mean: float, prior_sd: float
) -> None:
    n_arms, plays = script
    policy = GaussianThompson(n_arms, prior_mean=prior_mean, prior_sd=prior_sd)
    for arm, reward in plays:
        policy.update(arm, reward)
    mean, sd = policy.posterior()
    for j in range(n_arms):
        assert 0.0 < sd[j] <= prior_sd * (1 + 1e-12)
        if policy.counts[j]:
            lo, hi = sorted((prior_mean, policy.means[j]))
            assert lo - 1e-9 <= mean[j] <= hi + 1e-9


@settings(max_examples=80, deadline=None)
@given(
    values=st.lists(
        st.floats(allow_nan=False, min_value=-1e6, max_value=1e6) | st.just(math.inf),
        min_size=1,
        max_size=8,
    ),
    seed=st.integers(0, 1000),
)
def test_argmax_random_returns_a_maximum(values: list[float], seed: int) -> None:
    rng = np.random.Generator(np.random.PCG64(seed))
    i = argmax_random(values, rng)
    best = max(values)
    assert values[i] == best or (
        math.isfinite(best) and values[i] >= best - 1e-12 * max(1.0, abs(best))
    )
