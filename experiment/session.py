"""One session's learning loop as pure data: policy + protocol + scoring, no I/O.

`SessionEngine` is what both `cohand simulate` and the server's session runner drive:

    engine = SessionEngine.create(space, policy, ProtocolConfig(...), scoring)
    engine.start()
    while (planned := engine.next()) is not None:
        signals = <run the trial for planned.action>          # robot + person, or a lab's system
        result = engine.complete(planned.trial, signals)      # reward (Eqs. 2–14), update (Eq. 15)

Every step is deterministic given the policy's seed, and `state_dict()` holds everything needed to
resume exactly (policy RNG included).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from experiment import validation as v
from experiment.actions import Action, ActionSpace
from experiment.metrics import ScoringConfig, TrialMetrics, score_trial
from experiment.metrics.coefficiency import coefficiency, validate_weights
from experiment.policies.base import Policy
from experiment.policies.registry import policy_from_state
from experiment.protocol import Phase, ProtocolConfig, SessionProtocol
from experiment.signals import TrialSignals


@dataclass(frozen=True)
class PlannedTrial:
    """The next trial to run: its 1-based number, phase and the arm the policy chose."""

    trial: int
    phase: Phase
    action: Action


@dataclass(frozen=True)
class TrialResult:
    """A finished trial: what ran, its metrics and reward, and the policy state after it."""

    trial: int
    phase: Phase
    action: Action
    metrics: TrialMetrics | None
    scores: dict[str, float]
    reward: float
    index_values: list[float]
    policy_state: dict[str, Any]


class SessionEngine:
    """Chooses arms, scores trials and updates the policy, refusing anything out of order."""

    def __init__(
        self,
        space: ActionSpace,
        policy: Policy,
        protocol: SessionProtocol,
        scoring: ScoringConfig | None,
    ) -> None:
        if policy.n_arms != space.n_arms:
            raise ValueError(
                f"policy: has {policy.n_arms} arms but the action space has {space.n_arms}"
            )
        self.space = space
        self.policy = policy
        self.protocol = protocol
        self.scoring = scoring
        self._planned: PlannedTrial | None = None

    @classmethod
    def create(
        cls,
        space: ActionSpace,
        policy: Policy,
        config: ProtocolConfig,
        scoring: ScoringConfig | None,
    ) -> SessionEngine:
        return cls(space, policy, SessionProtocol(config), scoring)

    def start(self) -> None:
        self.protocol.start()

    def next(self) -> PlannedTrial | None:
        """The next trial and its action; the same answer until that trial is completed."""
        trial = self.protocol.next_trial
        if trial is None:
            return None
        if self._planned is None or self._planned.trial != trial:
            arm = self.policy.select()
            self._planned = PlannedTrial(trial, self.protocol.phase(trial), self.space.action(arm))
        return self._planned

    def complete(
        self,
        trial: int,
        signals: TrialSignals,
        scored: tuple[ScoringConfig, TrialMetrics] | None = None,
    ) -> TrialResult:
        """Score the trial's raw signals (score_trial) and learn from its reward.

        `scored`: (config, metrics) when `score_trial(signals, config)` was computed already
        (e.g. in another process); the metrics are used only if `config` is this engine's
        own scoring configuration (the same object: it is frozen), else the signals are
        scored again."""
        if self.scoring is None:
            raise ValueError("scoring: this session has no scoring configuration (E_max unset)")
        planned = self._expect(trial)
        if scored is not None and scored[0] is self.scoring:
            metrics = scored[1]
        else:
            metrics = score_trial(signals, self.scoring)
        scores = {
            "c_cognitive": metrics.c_cognitive,
            "c_physical": metrics.c_physical,
            "c_energy": metrics.c_energy,
        }
        return self._learn(planned, metrics, scores, metrics.reward)

    def complete_scores(
        self,
        trial: int,
        c_cognitive: float,
        c_physical: float,
        c_energy: float,
        weights: Sequence[float] | None = None,
    ) -> TrialResult:
        """Learn from three scores a lab computed itself (Eq. 10 with the session's weights).

        The weights are the scoring configuration's when the engine has one (E_max known);
        otherwise `weights` (the session's own, w_c, w_p, w_e), else equal thirds.
        """
        planned = self._expect(trial)
        scores = {
            "c_cognitive": v.unit_interval("c_cognitive", c_cognitive),
            "c_physical": v.unit_interval("c_physical", c_physical),
            "c_energy": v.unit_interval("c_energy", c_energy),
        }
        weights = validate_weights(self.scoring.weights if self.scoring is not None else weights)
        reward = coefficiency(
            scores["c_cognitive"], scores["c_physical"], scores["c_energy"], weights
        )
        return self._learn(planned, None, scores, reward)

    def state_dict(self) -> dict[str, Any]:
        return {"policy": self.policy.state_dict(), "protocol": self.protocol.state_dict()}

    @classmethod
    def from_state_dict(
        cls, space: ActionSpace, state: dict[str, Any], scoring: ScoringConfig | None
    ) -> SessionEngine:
        if not isinstance(state, dict) or "policy" not in state or "protocol" not in state:
            raise ValueError("state: expected an object with 'policy' and 'protocol'")
        return cls(
            space,
            policy_from_state(state["policy"]),
            SessionProtocol.from_state_dict(state["protocol"]),
            scoring,
        )

    def _expect(self, trial: int) -> PlannedTrial:
        planned = self.next()
        if planned is None:
            raise ValueError(f"trial: the session has no trial left to run (got {trial})")
        if trial != planned.trial:
            raise ValueError(f"trial: the next trial is {planned.trial}, got {trial}")
        return planned

    def _learn(
        self,
        planned: PlannedTrial,
        metrics: TrialMetrics | None,
        scores: dict[str, float],
        reward: float,
    ) -> TrialResult:
        self.protocol.record(planned.trial, reward)
        self.policy.update(planned.action.index, reward)
        self._planned = None
        return TrialResult(
            trial=planned.trial,
            phase=planned.phase,
            action=planned.action,
            metrics=metrics,
            scores=scores,
            reward=reward,
            index_values=self.policy.index_values(),
            policy_state=self.policy.state_dict(),
        )
