"""Bandit policies that choose the next handover action (paper Sec. III-C, Eqs. 15–18).

`UCB1Tuned` is the paper's policy; `UCB1`, `EpsilonGreedy`, `GaussianThompson` and
`SlidingWindowUCB1Tuned` are baselines and variants. Build them by name with `make_policy` and
resume them with `policy_from_state`.
"""

from __future__ import annotations

from experiment.policies.base import Policy, argmax_random
from experiment.policies.epsilon_greedy import EpsilonGreedy
from experiment.policies.registry import (
    DEFAULT_POLICY,
    POLICIES,
    make_policy,
    policy_from_state,
    policy_params,
)
from experiment.policies.sliding_window import SlidingWindowUCB1Tuned
from experiment.policies.synthetic_bandit import SyntheticBandit, run_policy
from experiment.policies.thompson import GaussianThompson
from experiment.policies.ucb1 import UCB1
from experiment.policies.ucb1_tuned import UCB1Tuned

__all__ = [
    "DEFAULT_POLICY",
    "POLICIES",
    "UCB1",
    "EpsilonGreedy",
    "GaussianThompson",
    "Policy",
    "SlidingWindowUCB1Tuned",
    "SyntheticBandit",
    "UCB1Tuned",
    "argmax_random",
    "make_policy",
    "policy_from_state",
    "policy_params",
    "run_policy",
]
