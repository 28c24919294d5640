"""Tests for experiment.protocol: the session state machine (1-based trial numbers)."""

from __future__ import annotations

import json
from collections.abc import Callable

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from experiment.protocol import (
    Phase,
    ProtocolConfig,
    ProtocolError,
    SessionProtocol,
    SessionStatus,
    Transition,
)


def running(n_trials: int = 5, n_priming: int = 2) -> SessionProtocol:
    proto = SessionProtocol(ProtocolConfig(n_trials=n_trials, n_priming=n_priming))
    proto.start()
    return proto


# ------------------------------------------------------------------------------------- config
def test_config_defaults_are_the_papers() -> None:
    cfg = ProtocolConfig()
    assert (cfg.n_trials, cfg.n_priming) == (50, 12)


def test_config_for_arms_primes_once_per_arm() -> None:
    cfg = ProtocolConfig.for_arms(12)
    assert cfg == ProtocolConfig(n_trials=50, n_priming=12)
    assert ProtocolConfig.for_arms(4, n_trials=9) == ProtocolConfig(9, 4)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"n_trials": 0}, "n_trials"),
        ({"n_trials": -3}, "n_trials"),
        ({"n_trials": 10.0}, "n_trials"),
        ({"n_trials": True}, "n_trials"),
        ({"n_priming": 0}, "n_priming"),
        ({"n_trials": 5, "n_priming": 6}, "n_priming"),
        ({"n_priming": "12"}, "n_priming"),
    ],
)
def test_config_rejects_bad_values(kwargs: dict, name: str) -> None:
    with pytest.raises(ValueError, match=f"^{name}"):
        ProtocolConfig(**kwargs)


def test_config_for_arms_rejects_more_arms_than_trials() -> None:
    with pytest.raises(ValueError, match=r"^n_arms"):
        ProtocolConfig.for_arms(13, n_trials=12)
    with pytest.raises(ValueError, match=r"^n_arms"):
        ProtocolConfig.for_arms(0)


def test_config_dict_round_trip_and_rejections() -> None:
    cfg = ProtocolConfig(20, 7)
    assert ProtocolConfig.from_dict(json.loads(json.dumps(cfg.to_dict()))) == cfg
    assert ProtocolConfig.from_dict({}) == ProtocolConfig()
    with pytest.raises(ValueError, match=r"^extra"):
        ProtocolConfig.from_dict({"n_trials": 5, "extra": 1})
    with pytest.raises(ValueError, match=r"^protocol"):
        ProtocolConfig.from_dict([5, 2])  # type: ignore[arg-type]


def test_phase_boundaries() -> None:
    proto = SessionProtocol()
    # n_priming = 12: trials 1..12 prime, 13..50 learn.
    assert proto.phase(1) is Phase.PRIMING
    assert proto.phase(12) is Phase.PRIMING
    assert proto.phase(13) is Phase.LEARNING
    assert proto.phase(50) is Phase.LEARNING
    for bad in (0, 51, -1):
        with pytest.raises(ValueError, match=r"^trial"):
            proto.phase(bad)
    assert Phase.PRIMING == "priming" and SessionStatus.RUNNING == "running"


# -------------------------------------------------------------------------------- transitions
def test_initial_state() -> None:
    proto = SessionProtocol()
    assert proto.status is SessionStatus.CREATED
    assert proto.next_trial == 1
    assert proto.completed_trials == 0
    assert proto.rewards == []
    assert proto.abort_reason is None
    assert proto.history == [Transition(SessionStatus.CREATED, 0)]


def test_full_session_with_pause() -> None:
    proto = running(n_trials=3, n_priming=1)
    proto.record(1, 0.5)
    proto.pause()
    assert proto.status is SessionStatus.PAUSED
    assert proto.next_trial == 2
    proto.resume()
    proto.record(2, 0.25)
    assert proto.status is SessionStatus.RUNNING
    proto.record(3, 1.0)
    assert proto.status is SessionStatus.COMPLETED
    assert proto.next_trial is None
    assert proto.completed_trials == 3
    assert proto.rewards == [0.5, 0.25, 1.0]
    assert proto.history == [
        Transition(SessionStatus.CREATED, 0),
        Transition(SessionStatus.RUNNING, 0),
        Transition(SessionStatus.PAUSED, 1),
        Transition(SessionStatus.RUNNING, 1),
        Transition(SessionStatus.COMPLETED, 3),
    ]


def test_rewards_is_a_copy() -> None:
    proto = running()
    proto.record(1, 0.3)
    proto.rewards.append(0.9)
    proto.history.clear()
    assert proto.rewards == [0.3]
    assert len(proto.history) == 2


@pytest.mark.parametrize("from_status", ["created", "running", "paused"])
def test_abort_from_every_live_state(from_status: str) -> None:
    proto = SessionProtocol(ProtocolConfig(4, 2))
    if from_status != "created":
        proto.start()
        proto.record(1, 0.7)
    if from_status == "paused":
        proto.pause()
    proto.abort("  participant felt unwell ")
    assert proto.status is SessionStatus.ABORTED
    assert proto.abort_reason == "participant felt unwell"
    assert proto.next_trial is None
    assert proto.history[-1].status is SessionStatus.ABORTED


def test_abort_needs_a_reason() -> None:
    proto = running()
    for bad in ("", "   ", None, 3):
        with pytest.raises(ValueError, match=r"^reason"):
            proto.abort(bad)  # type: ignore[arg-type]
    assert proto.status is SessionStatus.RUNNING


def _in_state(state: str) -> SessionProtocol:
    proto = SessionProtocol(ProtocolConfig(2, 1))
    if state == "created":
        return proto
    proto.start()
    if state == "paused":
        proto.pause()
    elif state == "completed":
        proto.record(1, 0.1)
        proto.record(2, 0.2)
    elif state == "aborted":
        proto.abort("stop")
    return proto


ILLEGAL = [
    ("running", "start"),
    ("paused", "start"),
    ("completed", "start"),
    ("aborted", "start"),
    ("created", "pause"),
    ("paused", "pause"),
    ("completed", "pause"),
    ("aborted", "pause"),
    ("created", "resume"),
    ("running", "resume"),
    ("completed", "resume"),
    ("aborted", "resume"),
    ("completed", "abort"),
    ("aborted", "abort"),
]


@pytest.mark.parametrize(("state", "action"), ILLEGAL)
def test_illegal_transitions_name_action_and_state(state: str, action: str) -> None:
    proto = _in_state(state)
    before = proto.state_dict()
    call = getattr(proto, action)
    with pytest.raises(ProtocolError, match=f"^cannot {action}: session is {state}$") as info:
        call("why") if action == "abort" else call()
    assert info.value.action == action
    assert info.value.status == state
    assert isinstance(info.value, ValueError)
    assert proto.state_dict() == before


@pytest.mark.parametrize("state", ["created", "paused", "completed", "aborted"])
def test_record_only_while_running(state: str) -> None:
    proto = _in_state(state)
    with pytest.raises(ProtocolError, match=f"session is {state}$"):
        proto.record(proto.completed_trials + 1, 0.5)


def test_record_refuses_post_completion_trial() -> None:
    proto = _in_state("completed")
    with pytest.raises(ProtocolError, match=r"^cannot record trial 3: session is completed$"):
        proto.record(3, 0.5)


def test_record_refuses_duplicate() -> None:
    proto = running()
    proto.record(1, 0.5)
    with pytest.raises(ProtocolError, match=r"trial 1 is already recorded"):
        proto.record(1, 0.6)
    assert proto.rewards == [0.5]


def test_record_refuses_out_of_order() -> None:
    proto = running()
    with pytest.raises(ProtocolError, match=r"next one is 1"):
        proto.record(2, 0.5)
    with pytest.raises(ProtocolError, match=r"numbered 1\.\.5"):
        proto.record(0, 0.5)
    with pytest.raises(ProtocolError, match=r"numbered 1\.\.5"):
        proto.record(6, 0.5)
    assert proto.completed_trials == 0


@pytest.mark.parametrize("reward", [-0.01, 1.01, float("nan"), float("inf"), "x", True])
def test_record_refuses_bad_reward(reward: object) -> None:
    proto = running()
    with pytest.raises(ValueError, match=r"^reward"):
        proto.record(1, reward)  # type: ignore[arg-type]
    assert proto.completed_trials == 0


@pytest.mark.parametrize("trial", [1.0, "1", True, None])
def test_record_refuses_non_integer_trial(trial: object) -> None:
    proto = running()
    with pytest.raises(ValueError, match=r"^trial_index"):
        proto.record(trial, 0.5)  # type: ignore[arg-type]


def test_reward_bounds_are_accepted() -> None:
    proto = running(n_trials=2, n_priming=1)
    proto.record(1, 0.0)
    proto.record(2, 1)
    assert proto.rewards == [0.0, 1.0]


def test_config_argument_is_checked() -> None:
    with pytest.raises(ValueError, match=r"^config"):
        SessionProtocol({"n_trials": 3})  # type: ignore[arg-type]


# ------------------------------------------------------------------------------ persistence
def test_state_dict_round_trip_mid_session() -> None:
    proto = running(n_trials=6, n_priming=2)
    proto.record(1, 0.2)
    proto.record(2, 0.4)
    proto.pause()
    state = json.loads(json.dumps(proto.state_dict()))
    back = SessionProtocol.from_state_dict(state)
    assert back.state_dict() == proto.state_dict()
    assert back.status is SessionStatus.PAUSED
    assert back.next_trial == 3
    back.resume()
    back.record(3, 0.6)
    assert back.rewards == [0.2, 0.4, 0.6]


def test_state_dict_round_trip_aborted() -> None:
    proto = running()
    proto.record(1, 0.9)
    proto.abort("robot fault")
    back = SessionProtocol.from_state_dict(json.loads(json.dumps(proto.state_dict())))
    assert back.abort_reason == "robot fault"
    assert back.state_dict() == proto.state_dict()


def _state() -> dict:
    proto = running(n_trials=3, n_priming=1)
    proto.record(1, 0.5)
    proto.pause()
    return proto.state_dict()


@pytest.mark.parametrize(
    ("mutate", "name"),
    [
        (lambda s: s.pop("rewards"), "state.rewards"),
        (lambda s: s.update(version=2), "state.version"),
        (lambda s: s.update(bogus=1), "state.bogus"),
        (lambda s: s.update(status="running"), "state.status"),
        (lambda s: s.update(status="asleep"), "state.status"),
        (lambda s: s.update(rewards=[0.5, 0.7]), "state.history"),
        (lambda s: s.update(rewards=[1.5]), r"state.rewards\[0\]"),
        (lambda s: s.update(rewards=[]), "state.history"),
        (lambda s: s.update(abort_reason="x"), "state.abort_reason"),
        (lambda s: s.update(history=[]), "state.history"),
        (lambda s: s.update(history=[["running", 0]]), "state.history"),
        (lambda s: s["history"].append(["completed", 1]), "state.history"),
        (lambda s: s["history"].append(["created", 1]), "state.history"),
        (lambda s: s["history"].__setitem__(2, ["paused", 0]), "state.history"),
        (lambda s: s["history"].__setitem__(2, ["paused", -1]), r"state.history\[2\]"),
        (lambda s: s["history"].__setitem__(2, ["nap", 1]), r"state.history\[2\]"),
        (lambda s: s["history"].__setitem__(2, "paused"), r"state.history\[2\]"),
        (lambda s: s.update(config={"n_trials": 0}), "n_trials"),
    ],
)
def test_from_state_dict_rejects_inconsistent_state(
    mutate: Callable[[dict], object], name: str
) -> None:
    state = _state()
    mutate(state)
    with pytest.raises(ValueError, match=f"^{name}"):
        SessionProtocol.from_state_dict(state)


def test_from_state_dict_rejects_aborted_without_reason() -> None:
    proto = running()
    proto.abort("x")
    state = proto.state_dict()
    state["abort_reason"] = None
    with pytest.raises(ValueError, match=r"^state.abort_reason"):
        SessionProtocol.from_state_dict(state)


def test_from_state_dict_rejects_reward_recorded_while_paused() -> None:
    # History says: started, paused after trial 0, and two rewards exist -> they were
    # recorded while paused, which no legal sequence of calls produces.
    state = {
        "version": 1,
        "config": {"n_trials": 5, "n_priming": 2},
        "status": "paused",
        "rewards": [0.1, 0.2],
        "abort_reason": None,
        "history": [["created", 0], ["running", 0], ["paused", 0]],
    }
    with pytest.raises(ValueError, match=r"session is paused"):
        SessionProtocol.from_state_dict(state)


# ----------------------------------------------------------------------- property: vs model
OPS = st.lists(
    st.one_of(
        st.just(("start",)),
        st.just(("pause",)),
        st.just(("resume",)),
        st.just(("abort",)),
        st.tuples(st.just("record"), st.integers(-1, 8), st.floats(0.0, 1.0)),
    ),
    max_size=30,
)


@settings(max_examples=200, deadline=None)
@given(n_trials=st.integers(1, 6), ops=OPS)
def test_random_call_sequences_match_a_simple_model(n_trials: int, ops: list) -> None:
    proto = SessionProtocol(ProtocolConfig(n_trials, 1))
    status, rewards = "created", []
    legal = {
        "start": ({"created"}, "running"),
        "pause": ({"running"}, "paused"),
        "resume": ({"paused"}, "running"),
        "abort": ({"created", "running", "paused"}, "aborted"),
    }
    for op in ops:
        if op[0] == "record":
            _, trial, reward = op
            ok = status == "running" and trial == len(rewards) + 1
            if ok:
                proto.record(trial, reward)
                rewards.append(reward)
                if len(rewards) == n_trials:
                    status = "completed"
            else:
                with pytest.raises(ProtocolError):
                    proto.record(trial, reward)
        else:
            allowed, target = legal[op[0]]
            call = getattr(proto, op[0])
            if status in allowed:
                call("r") if op[0] == "abort" else call()
                status = target
            else:
                with pytest.raises(ProtocolError):
                    call("r") if op[0] == "abort" else call()
        assert proto.status == status
        assert proto.rewards == rewards
        done = status in ("completed", "aborted")
        assert proto.next_trial == (None if done else len(rewards) + 1)
        assert proto.history[-1].status == status
        back = SessionProtocol.from_state_dict(json.loads(json.dumps(proto.state_dict())))
        assert back.state_dict() == proto.state_dict()
