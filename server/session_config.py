"""What a session fixes when it is created, as data the environment factory and runner use.

`SessionConfig` is read from a `Session` row; `environment_factory(config)` builds the trial
environment of a synthetic session from it. Units: SI, radians.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

from experiment.actions import ActionSpace
from experiment.metrics import NORMATIVE_ROM, JointRange, ScoringConfig
from experiment.policies.base import Policy
from experiment.policies.registry import make_policy
from experiment.protocol import ProtocolConfig
from server.db import models

HumanKind = Literal["synthetic", "external"]
Pace = Literal["fast", "realtime"]


@dataclass(frozen=True)
class HumanSourceConfig:
    """Where the person's signals come from.

    Attributes:
        kind: "synthetic" (a simulated person, run by the server) or "external" (a lab's own
            robot and sensors post each trial).
        profile: synthetic person's profile ("typical", "over_focused", "distracted").
        seed: synthetic person's seed.
    """

    kind: HumanKind
    profile: str | None = None
    seed: int | None = None


@dataclass(frozen=True)
class SessionConfig:
    """Everything fixed at a session's creation.

    Attributes:
        session_id: the session's id.
        participant_code: the participant's pseudonymous code.
        protocol: trials and priming round.
        action_space: the arms (β rad, d m, Δt s).
        policy_name, policy_params: the bandit and its parameters (without the seed).
        seed: the policy's seed.
        human: the human source.
        pace: "fast" (as fast as possible) or "realtime" (paced to the wall clock).
        scoring_params: ScoringConfig fields other than e_max and ranges (object_radius,
            gamma, gaze_pitch, weights).
        e_max: E_max (J) if already known (calibrated, or given by an external lab).
    """

    session_id: int
    participant_code: str
    protocol: ProtocolConfig
    action_space: ActionSpace
    policy_name: str
    policy_params: dict[str, Any]
    seed: int
    human: HumanSourceConfig
    pace: Pace
    scoring_params: dict[str, Any] = field(default_factory=dict)
    e_max: float | None = None

    @classmethod
    def from_row(cls, row: models.Session) -> SessionConfig:
        return cls(
            session_id=row.id,
            participant_code=row.participant.code,
            protocol=ProtocolConfig.from_dict(row.protocol),
            action_space=ActionSpace.from_dict(row.action_space),
            policy_name=row.policy_name,
            policy_params=dict(row.policy_params),
            seed=int(row.seed),
            human=HumanSourceConfig(row.human_source, row.human_profile, row.human_seed),  # type: ignore[arg-type]
            pace=row.pace,  # type: ignore[arg-type]
            scoring_params=dict(row.scoring_params),
            e_max=row.e_max,
        )

    def new_policy(self) -> Policy:
        """The session's policy before its first trial."""
        return make_policy(
            self.policy_name, self.action_space.n_arms, seed=self.seed, **self.policy_params
        )

    def scoring(
        self, e_max: float, ranges: Mapping[str, JointRange] | None = None
    ) -> ScoringConfig:
        """The ScoringConfig for this session given E_max (J) and the person's ranges of
        motion (default: the normative ones)."""
        return ScoringConfig(
            e_max=e_max, ranges=NORMATIVE_ROM if ranges is None else ranges, **self.scoring_params
        )
