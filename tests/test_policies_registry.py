"""The policy registry: names, parameters, building, resuming, malformed states."""

from __future__ import annotations

import copy
import json
import math
from typing import Any

import pytest

from experiment.policies import (
    POLICIES,
    UCB1,
    EpsilonGreedy,
    GaussianThompson,
    SlidingWindowUCB1Tuned,
    UCB1Tuned,
    make_policy,
    policy_from_state,
    policy_params,
)


def test_names() -> None:
    expected = {
        "ucb1-tuned": UCB1Tuned,
        "ucb1": UCB1,
        "epsilon-greedy": EpsilonGreedy,
        "thompson": GaussianThompson,
        "sw-ucb1-tuned": SlidingWindowUCB1Tuned,
    }
    assert expected == POLICIES
    for name, cls in POLICIES.items():
        assert cls.name == name


def test_policy_params_lists_defaults() -> None:
    # the seed is a session setting, passed to make_policy separately, so it is not listed
    assert policy_params("ucb1-tuned") == {"c": 0.1, "variance": "auer"}
    assert policy_params("ucb1") == {"c": 1.0}
    assert policy_params("epsilon-greedy") == {"epsilon": 0.1}
    assert policy_params("thompson") == {"prior_mean": 0.5, "prior_sd": 0.5, "noise_sd": 0.1}
    assert policy_params("sw-ucb1-tuned") == {"window": 20, "c": 0.1}
    for name in POLICIES:
        json.dumps(policy_params(name))


def test_make_policy_passes_parameters() -> None:
    policy = make_policy("ucb1-tuned", 12, c=0.3, variance="paper", seed=9)
    assert isinstance(policy, UCB1Tuned)
    assert (policy.n_arms, policy.c, policy.variance, policy.seed) == (12, 0.3, "paper", 9)
    assert policy.params == {"c": 0.3, "seed": 9, "variance": "paper"}


def test_make_policy_defaults_equal_policy_params() -> None:
    for name in POLICIES:
        assert make_policy(name, 3).params == {**policy_params(name), "seed": 0}
        # what a UI lists can be passed back together with a session seed
        policy = make_policy(name, 3, seed=8, **policy_params(name))
        assert policy.params == {**policy_params(name), "seed": 8}


@pytest.mark.parametrize("name", ["ucb2", "", "UCB1-tuned", None, 3])
def test_unknown_policy_name(name: Any) -> None:
    with pytest.raises(ValueError, match=r"^name"):
        make_policy(name, 3)
    with pytest.raises(ValueError, match=r"^name"):
        policy_params(name)


def test_unknown_parameter_is_named() -> None:
    with pytest.raises(ValueError, match=r"^epsilon: unknown parameter"):
        make_policy("ucb1", 3, epsilon=0.2)
    with pytest.raises(ValueError, match=r"^n_arms: unknown parameter"):
        make_policy("ucb1", 3, n_arms=4)


def test_invalid_parameter_value_is_named() -> None:
    with pytest.raises(ValueError, match=r"^c"):
        make_policy("ucb1-tuned", 3, c=-1.0)
    with pytest.raises(ValueError, match=r"^window"):
        make_policy("sw-ucb1-tuned", 3, window=0)


def played_state(name: str) -> dict[str, Any]:
    policy = make_policy(name, 3, seed=1)
    for arm, reward in [(0, 0.2), (1, 0.6), (2, 0.9), (1, 0.4), (2, 1.0)]:
        policy.update(arm, reward)
    return json.loads(json.dumps(policy.state_dict()))


@pytest.mark.parametrize("name", sorted(POLICIES))
def test_policy_from_state_dispatches_on_name(name: str) -> None:
    state = played_state(name)
    policy = policy_from_state(state)
    assert type(policy) is POLICIES[name]
    assert policy.state_dict() == state


def test_from_state_dict_of_the_wrong_class() -> None:
    state = played_state("ucb1")
    with pytest.raises(ValueError, match=r"^state.name"):
        UCB1Tuned.from_state_dict(state)


def broken(state: dict[str, Any], path: list[Any], value: Any) -> dict[str, Any]:
    out = copy.deepcopy(state)
    target = out
    for key in path[:-1]:
        target = target[key]
    if value is DELETE:
        del target[path[-1]]
    else:
        target[path[-1]] = value
    return out


DELETE = object()

COMMON_BREAKAGES = [
    (["name"], DELETE, "state.name"),
    (["name"], "nope", "state.name"),
    (["name"], 7, "state.name"),
    (["version"], 99, "state.version"),
    (["n_arms"], 0, "state.n_arms"),
    (["n_arms"], 4, "state.priming_order"),
    (["params"], "c=1", "state.params"),
    (["params", "bogus"], 1, "state.params.bogus"),
    (["params", "seed"], DELETE, "state.params.seed"),
    (["params", "seed"], -2, "state.params.seed"),
    (["priming_order"], [0, 0, 1], "state.priming_order"),
    (["priming_order"], [0, 1], "state.priming_order"),
    (["counts"], [1, 2], "state.counts"),
    (["counts", 0], -1, "state.counts[0]"),
    (["counts", 0], 1.5, "state.counts[0]"),
    (["counts", 0], True, "state.counts[0]"),
    (["means", 1], math.nan, "state.means[1]"),
    (["means", 1], 1.5, "state.means[1]"),
    (["means", 1], "0.5", "state.means[1]"),
    (["means"], None, "state.means"),
    (["rng"], DELETE, "state.rng"),
    (["rng"], [1, 2], "state.rng"),
    (["rng", "bit_generator"], "MT19937", "state.rng.bit_generator"),
    (["rng", "state", "state"], -5, "state.rng.state.state"),
    (["rng", "state", "inc"], "x", "state.rng.state.inc"),
    (["rng", "has_uint32"], DELETE, "state.rng"),
]


@pytest.mark.parametrize("name", sorted(POLICIES))
@pytest.mark.parametrize(("path", "value", "field"), COMMON_BREAKAGES)
def test_malformed_state_raises_naming_the_field(
    name: str, path: list[Any], value: Any, field: str
) -> None:
    state = broken(played_state(name), path, value)
    with pytest.raises(ValueError, match="^" + field.replace("[", r"\[").replace(".", r"\.")):
        policy_from_state(state)


@pytest.mark.parametrize("state", [None, [], "state", 3])
def test_state_that_is_not_an_object(state: Any) -> None:
    with pytest.raises(ValueError, match=r"^state"):
        policy_from_state(state)


def test_unplayed_arm_with_a_mean_is_rejected() -> None:
    policy = make_policy("ucb1", 3)
    policy.update(0, 0.5)
    state = broken(policy.state_dict(), ["means", 2], 0.4)
    with pytest.raises(ValueError, match=r"^state\.means\[2\]"):
        policy_from_state(state)


@pytest.mark.parametrize(
    ("path", "value", "field"),
    [
        (["sum_sq_rewards"], DELETE, "state.sum_sq_rewards"),
        (["sum_sq_rewards", 0], -0.1, "state.sum_sq_rewards[0]"),
        (["sum_sq_rewards", 0], 5.0, "state.sum_sq_rewards[0]"),  # above its count, 1
        (["sum_sq_means"], [0.0], "state.sum_sq_means"),
        (["params", "variance"], "other", "state.params.variance"),
    ],
)
def test_malformed_ucb1_tuned_state(path: list[Any], value: Any, field: str) -> None:
    state = broken(played_state("ucb1-tuned"), path, value)
    with pytest.raises(ValueError, match="^" + field.replace("[", r"\[").replace(".", r"\.")):
        policy_from_state(state)


@pytest.mark.parametrize(
    ("path", "value", "field"),
    [
        (["history"], DELETE, "state.history"),
        (["history"], [[0, 0.2]], "state.history"),  # 5 plays < window 20: all 5 are needed
        (["history", 0], [0], "state.history[0]"),
        (["history", 0], [3, 0.2], "state.history[0][0]"),
        (["history", 0], [0, 1.2], "state.history[0][1]"),
        (["history", 0], [2, 0.2], "state.history[4]"),  # arm 2's third entry; played twice
        (["params", "window"], 0, "state.params.window"),
    ],
)
def test_malformed_sliding_window_state(path: list[Any], value: Any, field: str) -> None:
    state = broken(played_state("sw-ucb1-tuned"), path, value)
    with pytest.raises(ValueError, match="^" + field.replace("[", r"\[").replace(".", r"\.")):
        policy_from_state(state)
