"""SessionEngine: the learning loop shared by `cohand simulate` and the server's runner."""

from __future__ import annotations

import json

import numpy as np
import pytest

from experiment.actions import ActionSpace
from experiment.metrics import ScoringConfig
from experiment.policies.registry import make_policy
from experiment.protocol import Phase, ProtocolConfig
from experiment.session import SessionEngine
from experiment.signals import TrialSignals

SPACE = ActionSpace([0.5, 1.5], [0.3], [5.0, 8.0])  # 4 arms


def _engine(n_trials: int = 6, seed: int = 3) -> SessionEngine:
    policy = make_policy("ucb1-tuned", SPACE.n_arms, seed=seed)
    config = ProtocolConfig(n_trials=n_trials, n_priming=SPACE.n_arms)
    engine = SessionEngine.create(SPACE, policy, config, ScoringConfig(e_max=10.0))
    engine.start()
    return engine


def _signals(energy_power: float) -> TrialSignals:
    # Head at the origin looking along +x with the gaze pitched 10° down; the object sits on the
    # gaze axis, so Λ = 1 throughout. Joints at mid-range: ζ̄ = 1. τ = (3 − 0)/5 = 0.6.
    t = np.linspace(0.0, 1.0, 11)
    pitch = np.radians(10.0)
    obj = np.tile([np.cos(pitch), 0.0, -np.sin(pitch)], (11, 1))
    rt = np.linspace(0.0, 1.0, 101)
    return TrialSignals(
        t=t,
        head_pos=np.zeros((11, 3)),
        head_quat=np.tile([1.0, 0.0, 0.0, 0.0], (11, 1)),
        object_pos=obj,
        joint_angles={
            "right_elbow": np.tile([np.radians(75.0), 0.0], (11, 1)),
            "right_wrist": np.tile([np.radians(5.0), np.radians(5.0)], (11, 1)),
        },
        robot_t=rt,
        robot_tau=np.tile([energy_power, 0, 0, 0, 0, 0, 0], (101, 1)),
        robot_qd=np.tile([1.0, 0, 0, 0, 0, 0, 0], (101, 1)),
        t_robot_start=0.0,
        t_human_start=3.0,
        duration=5.0,
    )


def test_complete_scores_the_signals_and_updates_policy():
    engine = _engine()
    planned = engine.next()
    assert planned is not None and planned.trial == 1 and planned.phase is Phase.PRIMING
    assert engine.next() == planned  # stable until completed
    # P = |2 N·m × 1 rad/s| = 2 W for 1 s -> E = 2 J; C_energy = 1 − 2/10 = 0.8.
    # C_cog = ½[(1 − 0.6) + 1] = 0.7; C_phys = 1; reward = (0.7 + 1 + 0.8)/3 = 0.8333...
    result = engine.complete(1, _signals(2.0))
    assert result.metrics is not None
    assert result.metrics.energy == pytest.approx(2.0)
    assert result.reward == pytest.approx(2.5 / 3)
    assert engine.policy.counts[planned.action.index] == 1
    assert engine.protocol.completed_trials == 1
    assert result.index_values[planned.action.index] != float("inf")


def test_complete_takes_metrics_scored_elsewhere_only_with_its_own_config():
    """Metrics computed before the trial was recorded (by another process) are used when they
    were scored with the engine's own configuration object, else the signals are scored."""
    import dataclasses

    from experiment.metrics import score_trial

    engine = _engine()
    signals = _signals(2.0)
    # metrics of other signals (E = 4 J): the reward they give shows which metrics were used
    other = score_trial(_signals(4.0), engine.scoring)
    assert other.reward != pytest.approx(2.5 / 3)
    used = engine.complete(1, signals, (engine.scoring, other))
    assert used.metrics == other and used.reward == other.reward
    # an equal configuration that is not the engine's own: scored again (reward 0.8333...)
    twin = dataclasses.replace(engine.scoring)
    assert twin == engine.scoring and twin is not engine.scoring
    scored = engine.complete(2, signals, (twin, other))
    assert scored.reward == pytest.approx(2.5 / 3)
    assert scored.metrics == score_trial(signals, engine.scoring)


def test_complete_scores_from_a_lab_uses_equal_weights():
    engine = _engine()
    result = engine.complete_scores(1, 0.6, 0.9, 0.3)
    assert result.reward == pytest.approx((0.6 + 0.9 + 0.3) / 3)
    assert result.metrics is None


def test_out_of_order_and_post_completion_trials_are_refused():
    engine = _engine(n_trials=4)
    with pytest.raises(ValueError, match="trial: the next trial is 1, got 2"):
        engine.complete_scores(2, 0.5, 0.5, 0.5)
    for n in range(1, 5):
        engine.complete_scores(n, 0.5, 0.5, 0.5)
    assert engine.next() is None
    with pytest.raises(ValueError, match="no trial left"):
        engine.complete_scores(5, 0.5, 0.5, 0.5)
    with pytest.raises(ValueError, match="c_energy: must lie in"):
        _engine().complete_scores(1, 0.5, 0.5, 1.5)


def test_state_round_trip_reproduces_the_next_choices():
    rng = np.random.default_rng(0)
    a = _engine(n_trials=30)
    for n in range(1, 11):
        a.complete_scores(n, *rng.uniform(0, 1, 3))
    b = SessionEngine.from_state_dict(SPACE, json.loads(json.dumps(a.state_dict())), a.scoring)
    for n in range(11, 31):
        scores = rng.uniform(0, 1, 3)
        ra, rb = a.complete_scores(n, *scores), b.complete_scores(n, *scores)
        assert ra.action == rb.action
    assert a.next() is None and b.next() is None


def test_policy_and_space_must_agree():
    with pytest.raises(ValueError, match="policy: has 12 arms but the action space has 4"):
        SessionEngine.create(
            SPACE, make_policy("ucb1", 12), ProtocolConfig(4, 4), ScoringConfig(e_max=1.0)
        )
