"""Bounded sample buffers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from experiment.sensors.buffers import JOINT_COLUMNS, POSE_COLUMNS, MotionBuffers, SampleBuffer


def test_ring_buffer_keeps_the_newest_in_order() -> None:
    buf = SampleBuffer(("a", "b"), capacity=3)
    for k in range(5):
        buf.append(float(k), 10.0 + k, [k, -k])
    snap = buf.snapshot()
    assert len(buf) == 3 and buf.overwritten == 2
    assert snap.t_device.tolist() == [2.0, 3.0, 4.0]
    assert snap.values.tolist() == [[2, -2], [3, -3], [4, -4]]
    got = buf.received_between(12.5, 14.0)
    assert got.t_host.tolist() == [13.0, 14.0]
    assert got.to_dict()["columns"] == ["a", "b"]
    buf.clear()
    assert len(buf) == 0 and len(buf.snapshot()) == 0


def test_bad_rows_are_refused_and_nothing_is_added() -> None:
    buf = SampleBuffer(("a", "b"), capacity=3)
    with pytest.raises(ValueError, match=r"^values"):
        buf.append(0.0, 0.0, [1.0])
    with pytest.raises(ValueError, match=r"^values"):
        buf.append(0.0, 0.0, [1.0, math.nan])
    with pytest.raises(ValueError, match=r"^t_host"):
        buf.append(0.0, math.inf, [1.0, 2.0])
    assert len(buf) == 0
    with pytest.raises(ValueError, match=r"^capacity"):
        SampleBuffer(("a",), capacity=0)


def test_motion_buffers_layout() -> None:
    m = MotionBuffers("mvn", capacity=4)
    assert m.pose.width == len(POSE_COLUMNS) == 14
    assert m.joints.width == len(JOINT_COLUMNS) == 4
    with pytest.raises(ValueError, match=r"^source"):
        MotionBuffers("")


@settings(max_examples=50, deadline=None)
@given(capacity=st.integers(1, 20), n=st.integers(0, 60))
def test_snapshot_is_the_last_capacity_rows(capacity: int, n: int) -> None:
    buf = SampleBuffer(("x",), capacity=capacity)
    for k in range(n):
        buf.append(float(k), float(k), [float(k)])
    want = list(range(max(0, n - capacity), n))
    np.testing.assert_array_equal(buf.snapshot().values[:, 0], want)
