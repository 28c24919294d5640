"""TrialSignals validation and JSON round trip; ActionSpace grids, indices and round trip."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from experiment.actions import ActionSpace
from experiment.signals import TrialSignals


def _signals(**overrides):
    T, M = 6, 4
    base = dict(
        t=np.arange(T) * 0.1,
        head_pos=np.zeros((T, 3)),
        head_quat=np.tile([2.0, 0.0, 0.0, 0.0], (T, 1)),
        object_pos=np.ones((T, 3)),
        joint_angles={"right_elbow": np.zeros((T, 2)), "right_wrist": np.zeros(T)},
        robot_t=np.arange(M) * 0.001,
        robot_tau=np.ones((M, 7)),
        robot_qd=np.ones((M, 7)),
        t_robot_start=0.0,
        t_human_start=3.0,
        duration=5.0,
    )
    base.update(overrides)
    return TrialSignals(**base)


def test_signals_normalise_quaternions_and_promote_1d_joints():
    s = _signals()
    assert np.allclose(s.head_quat[:, 0], 1.0)
    assert s.joint_angles["right_wrist"].shape == (6, 1)


def test_signals_json_round_trip_is_exact():
    s = _signals(extra={"t_arrive": 5.0})
    again = TrialSignals.from_dict(json.loads(json.dumps(s.to_dict())))
    assert again.to_dict() == s.to_dict()


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        (
            "t",
            np.array([0.0, 0.2, 0.1, 0.3, 0.4, 0.5]),
            "t: timestamps must be strictly increasing",
        ),
        ("t", np.array([]), "t: must not be empty"),
        ("head_pos", np.zeros((6, 2)), "head_pos: expected shape (N, 3)"),
        ("head_pos", np.zeros((5, 3)), "head_pos: has 5 samples but t has 6"),
        ("object_pos", np.full((6, 3), np.nan), "object_pos: contains NaN"),
        ("head_quat", np.zeros((6, 4)), "head_quat: contains a zero quaternion"),
        ("joint_angles", {}, "joint_angles: expected a non-empty mapping"),
        ("joint_angles", {"w": np.zeros((6, 4))}, "joint_angles['w']: a joint has 1 to 3 DoF"),
        ("robot_qd", np.ones((4, 6)), "robot_qd: has 6 joints but robot_tau has 7"),
        ("robot_tau", np.ones((3, 7)), "robot_tau: has 3 samples but robot_t has 4"),
        ("duration", 0.0, "duration: must be > 0"),
        ("t_human_start", math.inf, "t_human_start: must be finite"),
    ],
)
def test_signals_reject_bad_input_naming_the_field(field, value, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        _signals(**{field: value})


def test_signals_from_dict_reports_missing_field():
    d = _signals().to_dict()
    del d["robot_qd"]
    with pytest.raises(ValueError, match="robot_qd: missing"):
        TrialSignals.from_dict(d)


def test_paper_action_space_has_twelve_arms_in_beta_major_order():
    space = ActionSpace.paper()
    assert space.n_arms == 12
    # index = (i_beta * n_d + i_d) * n_dt + i_dt; arm 7 = (1*2 + 1)*2 + 1: β=π/2, d=0.45, Δt=8.
    a = space.action(7)
    assert (a.beta, a.distance, a.duration) == (math.pi / 2, 0.45, 8.0)
    assert space.index_of(math.pi / 2, 0.45, 8.0) == 7
    assert [space.index_of(x.beta, x.distance, x.duration) for x in space] == list(range(12))


def test_action_space_json_round_trip():
    space = ActionSpace([0.5, 1.0], [0.3], [4.0, 6.0, 9.0])
    again = ActionSpace.from_json(space.to_json())
    assert again == space and again.n_arms == 6


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"betas": []}, "betas: must hold at least one value"),
        ({"betas": [4.0]}, r"betas\[0\]: must lie in \[0"),
        ({"distances": [0.3, 0.3]}, "distances: values must be distinct"),
        ({"durations": [-1.0]}, r"durations\[0\]: must lie in \(0"),
        ({"durations": [float("nan")]}, r"durations\[0\]: must be finite"),
        ({"distances": "0.3"}, "distances: expected a list of numbers"),
    ],
)
def test_action_space_rejects_bad_grids(kwargs, message):
    with pytest.raises(ValueError, match=message):
        ActionSpace(**kwargs)


def test_action_lookup_errors():
    space = ActionSpace.paper()
    with pytest.raises(ValueError, match=r"index: must lie in \[0, 11\]"):
        space.action(12)
    with pytest.raises(ValueError, match=r"distance: 0\.4 is not on the grid"):
        space.index_of(math.pi / 2, 0.4, 5.0)
    with pytest.raises(ValueError, match="action_space: not valid JSON"):
        ActionSpace.from_json("{")
    with pytest.raises(ValueError, match="colour: unknown field"):
        ActionSpace.from_dict({**space.to_dict(), "colour": 1})
