"""The synthetic participant: preferences, discomfort, reaction, glances, profiles, ranges."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from experiment.actions import Action, ActionSpace
from experiment.metrics.rom import NORMATIVE_ROM
from experiment.sim.participant import (
    GLANCE_TARGETS,
    STREAM_OBSERVE,
    STREAM_PLAN,
    Behaviour,
    ParameterValues,
    ParticipantConfig,
    SyntheticParticipant,
)

SPACE = ActionSpace()
PI = math.pi


def _person(profile: str = "typical", **config: object) -> SyntheticParticipant:
    """A person with hand-set preferences and behaviour (the draws replaced)."""
    base = SyntheticParticipant.draw(3, profile, ParticipantConfig(**config))  # type: ignore[arg-type]
    return dataclasses.replace(
        base,
        preferred=ParameterValues(PI / 2, 0.30, 5.0),
        sensitivity=ParameterValues(0.5, 0.25, 0.25),
        behaviour=Behaviour(
            tau_comfortable=0.75,
            tau_discomfort=0.15,
            familiarity_gain=0.08,
            familiarity_trials=3.0,
            reach_duration=0.8,
            carry_duration=1.0,
            pursuit_lag=0.2,
            glance_rate_base=0.05,
            glance_rate_discomfort=0.3,
            glance_rate_slow=0.1,
        ),
    )


def _action(beta: float, d: float, dt: float) -> Action:
    return SPACE.action(SPACE.index_of(beta, d, dt))


def test_discomfort_worked_example() -> None:
    p = _person()
    # Preferred (π/2, 0.30 m, 5 s), sensitivities (0.5, 0.25, 0.25), spans (2π/3, 0.15 m, 3 s).
    # Action (π/6, 0.45, 8): δ = 0.5 (π/3)/(2π/3) + 0.25 (0.15/0.15) + 0.25 (3/3)
    #                         = 0.25 + 0.25 + 0.25 = 0.75.
    assert p.discomfort(_action(PI / 6, 0.45, 8.0)) == pytest.approx(0.75)
    # Action (5π/6, 0.30, 5): δ = 0.5 × 0.5 = 0.25.
    assert p.discomfort(_action(5 * PI / 6, 0.30, 5.0)) == pytest.approx(0.25)
    assert p.discomfort(_action(PI / 2, 0.30, 5.0)) == 0.0


@settings(max_examples=50, deadline=None)
@given(st.integers(0, 10_000))
def test_discomfort_lies_in_the_unit_interval(seed: int) -> None:
    p = SyntheticParticipant.draw(seed)
    values = [p.discomfort(a) for a in SPACE]
    assert all(0.0 <= x <= 1.0 for x in values)
    # At the hidden preference itself, no discomfort.
    at_pref = Action(0, p.preferred.beta, p.preferred.distance, p.preferred.duration)
    assert p.discomfort(at_pref) == pytest.approx(0.0, abs=1e-12)
    w = [p.sensitivity.beta, p.sensitivity.distance, p.sensitivity.duration]
    assert sum(w) == pytest.approx(1.0) and min(w) > 0.0


def test_preferences_are_drawn_in_the_grid_span() -> None:
    for seed in range(30):
        p = SyntheticParticipant.draw(seed)
        assert PI / 6 <= p.preferred.beta <= 5 * PI / 6
        assert 0.30 <= p.preferred.distance <= 0.45
        assert 5.0 <= p.preferred.duration <= 8.0


def test_stated_preferences_are_the_nearest_grid_values() -> None:
    p = dataclasses.replace(_person(), preferred=ParameterValues(1.2, 0.33, 6.9))
    # β: |1.2 − π/2| = 0.371 < |1.2 − π/6| = 0.676; d: |0.33 − 0.30| = 0.03 < 0.12;
    # Δt: |6.9 − 8| = 1.1 < |6.9 − 5| = 1.9.
    assert p.stated_preferences(SPACE) == {"beta": PI / 2, "distance": 0.30, "duration": 8.0}
    custom = ActionSpace([0.2, 0.9, 1.4], [0.35], [4.0, 6.0])  # |1.2 − 1.4| = 0.2 < 0.3
    assert p.stated_preferences(custom) == {"beta": 1.4, "distance": 0.35, "duration": 6.0}


def test_reaction_share_worked_example() -> None:
    p = _person()
    far = _action(PI / 6, 0.45, 8.0)  # δ = 0.75
    # Trial 0: τ = 0.75 + 0.15 × 0.75 − 0 = 0.8625.
    assert p.reaction_share(far, 0) == pytest.approx(0.8625)
    # Trial 3: familiarity 0.08 (1 − e^−1) = 0.050570 -> τ = 0.811930.
    assert p.reaction_share(far, 3) == pytest.approx(0.8625 - 0.08 * (1 - math.exp(-1.0)))
    # At the preference, trial 0: τ = 0.75.
    assert p.reaction_share(_action(PI / 2, 0.30, 5.0), 0) == pytest.approx(0.75)


def test_discomfort_delays_and_familiarity_advances_release() -> None:
    p = _person()
    near, far = _action(PI / 2, 0.30, 5.0), _action(5 * PI / 6, 0.45, 8.0)
    assert p.reaction_share(far, 5) > p.reaction_share(near, 5) + 0.05
    shares = [p.reaction_share(near, n) for n in range(40)]
    assert all(b < a for a, b in itertools.pairwise(shares))
    # Saturating: the first trial advances by ≈ g / n_f, the 39th by almost nothing.
    assert shares[0] - shares[1] > 0.02
    assert shares[38] - shares[39] < 1e-6


def test_reaction_noise_comes_from_the_trial_generator() -> None:
    p = _person()
    a = _action(PI / 2, 0.45, 5.0)
    x = p.reaction_share(a, 4, p.trial_rng(4, STREAM_PLAN))
    y = p.reaction_share(a, 4, p.trial_rng(4, STREAM_PLAN))
    z = p.reaction_share(a, 4, p.trial_rng(5, STREAM_PLAN))
    assert x == y
    assert x != z
    noisy = [p.reaction_share(a, 4, p.trial_rng(k, STREAM_OBSERVE)) for k in range(400)]
    # Trial-to-trial sd of τ is 0.05 (400 draws: the sample sd within ±15 %).
    assert np.std(noisy) == pytest.approx(0.05, rel=0.15)
    assert p.reaction_share(a, 0, p.trial_rng(0, STREAM_PLAN)) >= p.config.tau_floor


def test_legibility_worked_examples() -> None:
    p = _person()
    # Slowness (Δt − 5)/3 and facing 1 − |β − π/2| / (π/3), averaged.
    assert p.legibility(_action(PI / 2, 0.30, 8.0)) == pytest.approx(1.0)
    assert p.legibility(_action(PI / 6, 0.30, 5.0)) == pytest.approx(0.0)
    assert p.legibility(_action(PI / 2, 0.45, 5.0)) == pytest.approx(0.5)
    # β = 5π/6 faces away (0), Δt = 6.5 s is half-way (0.5): 0.25.
    assert p.legibility(Action(0, 5 * PI / 6, 0.3, 6.5)) == pytest.approx(0.25)


def test_glance_rate_worked_example() -> None:
    p = _person()
    # λ = 0.05 + 0.3 δ + 0.1 s: at (π/6, 0.45, 8) δ = 0.75 and s = 1: 0.05 + 0.225 + 0.1 = 0.375.
    assert p.glance_rate(_action(PI / 6, 0.45, 8.0)) == pytest.approx(0.375)
    assert p.glance_rate(_action(PI / 2, 0.30, 5.0)) == pytest.approx(0.05)


def test_glances_are_a_poisson_train_of_separate_looks() -> None:
    p = _person()
    a = _action(PI / 6, 0.45, 8.0)  # λ = 0.375 /s
    g1 = p.glances(a, 2000.0, np.random.default_rng(1))
    g2 = p.glances(a, 2000.0, np.random.default_rng(1))
    assert g1 == g2
    for x, y in itertools.pairwise(g1):
        assert y.start > x.end  # one glance at a time
    assert all(0.3 <= x.duration <= 1.5 and x.target in GLANCE_TARGETS for x in g1)
    assert all(0.0 < x.start < 2000.0 for x in g1)
    # Renewal process: expected count = T / (1/λ + mean duration) = 2000 / (2.667 + 0.9) = 561.
    assert len(g1) == pytest.approx(561, rel=0.1)
    assert {x.target for x in g1} == set(GLANCE_TARGETS)


def test_over_focused_profile_acts_the_same_whatever_the_action() -> None:
    p = _person("over_focused")
    shares = {p.reaction_share(a, n) for a in SPACE for n in (0, 5, 30)}
    assert shares == {0.75}
    assert all(p.glance_rate(a) == 0.0 for a in SPACE)
    assert p.glances(SPACE.action(0), 100.0, np.random.default_rng(0)) == []
    assert not p.follows_handle
    assert p.familiarity(20) == 0.0


def test_distracted_profile_responds_to_legibility_not_to_discomfort() -> None:
    p = _person("distracted")
    legible = _action(PI / 2, 0.45, 8.0)  # legibility 1, δ = 0.5 · 0 + 0.25 + 0.25 = 0.5
    plain = _action(PI / 6, 0.30, 5.0)  # legibility 0, δ = 0.25
    # τ = 0.75 + 0.15 × legibility: 0.9 vs 0.75, although the legible arm is less comfortable
    # for her only in d and Δt.
    assert p.reaction_share(legible, 0) == pytest.approx(0.9)
    assert p.reaction_share(plain, 0) == pytest.approx(0.75)
    assert p.glance_rate(legible) > p.glance_rate(plain)
    # The same person with other preferences behaves the same: her drive is legibility.
    q = dataclasses.replace(p, preferred=ParameterValues(5 * PI / 6, 0.45, 8.0))
    assert q.reaction_share(legible, 0) == p.reaction_share(legible, 0)
    typical = dataclasses.replace(p, profile="typical")
    assert typical.reaction_share(legible, 0) == pytest.approx(0.75 + 0.15 * 0.5)


def test_ranges_are_the_person_scaled_normative_ones() -> None:
    p = SyntheticParticipant.draw(9)
    r = p.ranges()
    assert set(r) == {"right_elbow", "right_wrist"}
    assert r["right_elbow"] == NORMATIVE_ROM["right_elbow"].scaled(p.body.rom_elbow)
    assert r["right_wrist"] == NORMATIVE_ROM["right_wrist"].scaled(p.body.rom_wrist)
    lim = p.body.joint_limits()
    assert lim["person_r_wrist_deviation"] == pytest.approx(
        (r["right_wrist"].q_min[1], r["right_wrist"].q_max[1])
    )


def test_draw_is_deterministic() -> None:
    assert SyntheticParticipant.draw(17) == SyntheticParticipant.draw(17)
    a, b = SyntheticParticipant.draw(17), SyntheticParticipant.draw(18)
    assert a.preferred != b.preferred
    assert a.body != b.body
    r1 = a.trial_rng(3, STREAM_OBSERVE).standard_normal(4)
    r2 = a.trial_rng(3, STREAM_OBSERVE).standard_normal(4)
    r3 = a.trial_rng(3, STREAM_PLAN).standard_normal(4)
    assert np.array_equal(r1, r2)
    assert not np.array_equal(r1, r3)


def test_config_for_an_action_space_takes_its_spans() -> None:
    space = ActionSpace([0.4, 1.0, 2.0], [0.25, 0.40], [4.0, 9.0])
    cfg = ParticipantConfig.for_action_space(space, tau_noise_sd=0.0)
    assert cfg.beta_span == (0.4, 2.0)
    assert cfg.distance_span == (0.25, 0.40)
    assert cfg.duration_span == (4.0, 9.0)
    assert cfg.tau_noise_sd == 0.0
    single = ParticipantConfig.for_action_space(ActionSpace([1.0], [0.3], [5.0]))
    p = SyntheticParticipant.draw(1, config=single)
    assert p.discomfort(Action(0, 1.0, 0.3, 5.0)) == 0.0  # no span, no discomfort


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"beta_span": (2.0, 1.0)}, "beta_span"),
        ({"beta_span": (0.0, 4.0)}, "beta_span"),
        ({"distance_span": (0.0, 0.3)}, "distance_span"),
        ({"reach_duration": (1.0, 0.5)}, "reach_duration"),
        ({"tau_noise_sd": -0.1}, "tau_noise_sd"),
        ({"sample_rate": 0.0}, "sample_rate"),
        ({"gaze_noise": float("nan")}, "gaze_noise"),
        ({"grasp_yaw_limit": 3.0}, "grasp_yaw_limit"),
        ({"pregrasp_fraction": 1.5}, "pregrasp_fraction"),
        ({"rom_sd": 0.5}, "rom_sd"),
    ],
)
def test_bad_config_raises(kwargs: dict[str, object], name: str) -> None:
    with pytest.raises(ValueError, match=rf"^{name}"):
        ParticipantConfig(**kwargs)  # type: ignore[arg-type]


def test_bad_inputs_name_the_argument() -> None:
    p = _person()
    with pytest.raises(ValueError, match=r"^seed"):
        SyntheticParticipant.draw(-1)
    with pytest.raises(ValueError, match=r"^seed"):
        SyntheticParticipant.draw(1.5)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^profile"):
        SyntheticParticipant.draw(1, "sleepy")
    with pytest.raises(ValueError, match=r"^config"):
        SyntheticParticipant.draw(1, config={})  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^action"):
        p.discomfort((1.0, 0.3, 5.0))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^action_space"):
        p.stated_preferences([1, 2])  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^trial"):
        p.trial_rng(-2, STREAM_PLAN)
    with pytest.raises(ValueError, match=r"^trial"):
        p.reaction_share(SPACE.action(0), True)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^rng"):
        p.reaction_share(SPACE.action(0), 0, rng=7)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^t_end"):
        p.glances(SPACE.action(0), 0.0, np.random.default_rng(0))
    with pytest.raises(ValueError, match=r"^sensitivity"):
        dataclasses.replace(p, sensitivity=ParameterValues(0.5, 0.5, 0.5))
    with pytest.raises(ValueError, match=r"^parameter"):
        p.preferred.value("speed")
    with pytest.raises(ValueError, match=r"^fieldx"):
        ParticipantConfig.for_action_space(SPACE, fieldx=1)
