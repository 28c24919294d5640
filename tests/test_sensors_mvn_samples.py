"""Multi-datagram MVN samples: reassembly in any order, and what is dropped when."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from experiment.sensors.mvn_protocol import (
    PoseItems,
    RejectedDatagramError,
    build_datagram,
    build_sample,
    encode_joint_items,
    encode_pose_items,
    parse_datagram,
)
from experiment.sensors.mvn_samples import SampleAssembler

IDS = np.arange(1, 24)


def pose_parts(counter: int, per: int = 10, time_code: int = 0) -> list[bytes]:
    """One pose sample of the 23 body segments, segment k at position (k, 0, 0)."""
    pos = np.column_stack([IDS.astype(float), np.zeros(23), np.zeros(23)])
    payload = encode_pose_items(IDS, pos, np.tile([1.0, 0.0, 0.0, 0.0], (23, 1)))
    return build_sample(
        2, payload, sample_counter=counter, max_items_per_datagram=per, time_code_ms=time_code
    )


@pytest.mark.parametrize("order", list(itertools.permutations(range(3))))
def test_three_datagrams_in_any_order_make_one_sample(order: tuple[int, ...]) -> None:
    parts = pose_parts(4)  # 10 + 10 + 3 items
    asm = SampleAssembler()
    done = []
    for k, i in enumerate(order):
        res = asm.add(parse_datagram(parts[i]), t_host=10.0 + k)
        done.extend(res.samples)
        assert res.incomplete_dropped == 0
        assert len(done) == (1 if k == 2 else 0)
    sample = done[0]
    assert sample.datagrams == 3 and sample.sample_counter == 4
    assert sample.t_host == 10.0  # the first datagram's arrival
    assert isinstance(sample.items, PoseItems)
    assert sample.items.segment_ids.tolist() == IDS.tolist()  # index order, whatever arrived first
    np.testing.assert_array_equal(sample.items.positions[:, 0], IDS)
    assert asm.pending() == 0


def test_a_newer_complete_sample_drops_the_older_incomplete_one() -> None:
    asm = SampleAssembler()
    a = pose_parts(1)
    b = pose_parts(2)
    asm.add(parse_datagram(a[0]), 0.0)
    asm.add(parse_datagram(a[2]), 0.0)  # index 1 of sample 1 lost
    results = [asm.add(parse_datagram(p), 0.01) for p in b]
    assert [len(r.samples) for r in results] == [0, 0, 1]
    assert results[-1].incomplete_dropped == 1
    with pytest.raises(RejectedDatagramError) as err:
        asm.add(parse_datagram(a[1]), 0.02)  # too late now
    assert err.value.reason == "late"


def test_timeout_drops_a_pending_sample() -> None:
    asm = SampleAssembler(timeout=0.5)
    asm.add(parse_datagram(pose_parts(1)[0]), 10.0)
    assert asm.expire(10.4) == 0
    assert asm.expire(10.6) == 1  # 0.6 s > 0.5 s
    assert asm.pending() == 0


def test_duplicate_and_inconsistent_datagrams_are_rejected_without_changing_state() -> None:
    asm = SampleAssembler()
    parts = pose_parts(3, time_code=100)
    asm.add(parse_datagram(parts[0]), 0.0)
    with pytest.raises(RejectedDatagramError) as err:
        asm.add(parse_datagram(parts[0]), 0.0)
    assert err.value.reason == "duplicate"
    other = pose_parts(3, time_code=101)  # same counter, another time code
    with pytest.raises(RejectedDatagramError) as err:
        asm.add(parse_datagram(other[1]), 0.0)
    assert err.value.reason == "inconsistent"
    # a second "last" datagram at another index
    single = pose_parts(3, per=23, time_code=100)[0]  # index 0 marked last
    asm2 = SampleAssembler()
    asm2.add(parse_datagram(parts[2]), 0.0)  # index 2, last
    with pytest.raises(RejectedDatagramError) as err:
        asm2.add(parse_datagram(single), 0.0)
    assert err.value.reason in ("duplicate", "inconsistent")
    # the rejected datagrams did not disturb the first sample: finish it
    asm.add(parse_datagram(parts[1]), 0.0)
    assert len(asm.add(parse_datagram(parts[2]), 0.0).samples) == 1


def test_too_many_pending_samples_drop_the_oldest() -> None:
    asm = SampleAssembler(max_pending=2)
    drops = [asm.add(parse_datagram(pose_parts(c)[0]), 0.0).incomplete_dropped for c in (1, 2, 3)]
    assert drops == [0, 0, 1]
    assert asm.pending() == 2


def test_a_counter_far_behind_is_a_restart_not_late() -> None:
    asm = SampleAssembler(restart_gap=1000)
    for p in pose_parts(5000, per=23):
        asm.add(parse_datagram(p), 0.0)
    with pytest.raises(RejectedDatagramError):
        asm.add(parse_datagram(pose_parts(4500, per=23)[0]), 0.1)  # 500 behind: late
    res = asm.add(parse_datagram(pose_parts(3, per=23)[0]), 0.2)  # 4997 behind: restart
    assert res.restarted and len(res.samples) == 1


def test_pose_and_joint_streams_share_counters_without_interfering() -> None:
    asm = SampleAssembler()
    joint = build_datagram(
        20,
        encode_joint_items(np.array([2304]), np.array([2560]), [[0.0, 0.0, 0.1]]),
        item_count=1,
        sample_counter=8,
    )
    assert len(asm.add(parse_datagram(pose_parts(8, per=23)[0]), 0.0).samples) == 1
    assert len(asm.add(parse_datagram(joint), 0.0).samples) == 1


def test_bad_settings() -> None:
    with pytest.raises(ValueError, match=r"^timeout"):
        SampleAssembler(timeout=0.0)
    with pytest.raises(ValueError, match=r"^max_pending"):
        SampleAssembler(max_pending=0)
    with pytest.raises(ValueError, match=r"^restart_gap"):
        SampleAssembler(restart_gap=0)
