"""Lab Streaming Layer: outlets created in the test feed the inlets on loopback."""

from __future__ import annotations

import os
import time
from collections.abc import Callable

import numpy as np
import pylsl
import pytest

from experiment.sensors.buffers import MotionBuffers
from experiment.sensors.buttons import ButtonLog
from experiment.sensors.live_source import LiveTrialAssembler
from experiment.sensors.lsl_inlet import (
    MOTION_CHANNELS,
    LslMarkerInlet,
    LslMotionInlet,
    channel_labels,
    marker_stream_info,
    motion_stream_info,
    resolve_stream,
)

HOST_SHIFT = 1000.0  # the injected host clock runs 1000 s ahead of LSL's local clock
TAG = f"{os.getpid()}"


def host_clock() -> float:
    return time.monotonic() + HOST_SHIFT


def pull_until(pull: Callable[[], object], done: Callable[[], bool], limit: float = 5.0) -> None:
    end = time.monotonic() + limit
    while not done() and time.monotonic() < end:
        pull()
        time.sleep(0.01)


def test_marker_outlet_feeds_the_marker_inlet() -> None:
    outlet = pylsl.StreamOutlet(marker_stream_info(f"cohand_test_markers_{TAG}", f"m{TAG}"))
    info = resolve_stream(name=f"cohand_test_markers_{TAG}", stream_type="Markers", timeout=5.0)
    log = ButtonLog()
    inlet = LslMarkerInlet(info, log, host_clock=host_clock)
    t0 = pylsl.local_clock()
    stamps = [t0, t0 + 0.1, t0 + 0.2]
    for marker, ts in zip(["B:press", "no colon", "B:release"], stamps, strict=True):
        outlet.push_sample([marker], ts)
    pull_until(inlet.pull, lambda: len(log) >= 2 and inlet.dropped >= 1)
    inlet.close()
    events = log.events()
    assert [(e.button, e.kind, e.source) for e in events] == [
        ("B", "press", "lsl"),
        ("B", "release", "lsl"),
    ]
    assert inlet.dropped == 1
    # t_device is the sender's stamp exactly; t_host = stamp + time_correction + (host - local)
    assert [e.t_device for e in events] == [stamps[0], stamps[2]]
    for e in events:
        shift = e.t_host - e.t_device
        assert shift == pytest.approx(inlet.time_correction + inlet.host_minus_local, abs=1e-4)
        # on one machine LSL's correction is ~0 and the host clock is 1000 s ahead
        assert shift == pytest.approx(HOST_SHIFT, abs=0.5)


def test_motion_outlet_feeds_the_motion_inlet_and_a_trial_assembles() -> None:
    name = f"cohand_test_motion_{TAG}"
    info_out = motion_stream_info(name, f"p{TAG}", nominal_rate=10.0)
    assert info_out.channel_count() == len(MOTION_CHANNELS) == 18
    outlet = pylsl.StreamOutlet(info_out)
    markers = pylsl.StreamOutlet(marker_stream_info(f"{name}_markers", f"pm{TAG}"))
    assert channel_labels(info_out) == list(MOTION_CHANNELS)
    info = resolve_stream(name=name, timeout=5.0)
    buffers = MotionBuffers("lsl")
    motion = LslMotionInlet(info, buffers, host_clock=host_clock)
    log = ButtonLog()
    marker_inlet = LslMarkerInlet(
        resolve_stream(name=f"{name}_markers", timeout=5.0), log, host_clock=host_clock
    )
    t0 = pylsl.local_clock()
    rows = []
    for k in range(11):
        row = [1.0, 0.01 * k, 0.5, 2.0, 0.0, 0.0, 0.0, 0.8, 0.2, 0.1, 1.0, 0.0, 0.0, 0.0]
        row += [0.1 * k, -0.2, 0.3, 0.05]
        rows.append(row)
        outlet.push_sample(row, t0 + 0.1 * k)
    outlet.push_sample([0.0] * 18, t0 + 1.05)  # zero quaternions: dropped
    markers.push_sample(["B:release"], t0 + 0.35)
    pull_until(motion.pull, lambda: motion.pulled + motion.dropped >= 12)
    pull_until(marker_inlet.pull, lambda: len(log) >= 1)
    motion.close()
    marker_inlet.close()
    assert motion.pulled == 11 and motion.dropped == 1
    pose = buffers.pose.snapshot()
    np.testing.assert_allclose(pose.t_device, t0 + 0.1 * np.arange(11), atol=1e-9)
    # head quaternion (2, 0, 0, 0) arrives normalised to (1, 0, 0, 0)
    np.testing.assert_allclose(pose.values[:, 3:7], np.tile([1.0, 0, 0, 0], (11, 1)))
    np.testing.assert_allclose(pose.values[:, 1], 0.01 * np.arange(11), atol=1e-7)
    np.testing.assert_allclose(
        buffers.joints.snapshot().values[:, 0], 0.1 * np.arange(11), atol=1e-6
    )
    # assemble: the window is the stream's own host-mapped times; B released 0.35 s in
    shift = float(pose.t_host[0] - pose.t_device[0])
    start = t0 + shift
    out = LiveTrialAssembler(buffers, log).assemble(start - 0.01, start + 1.01)
    # the clock corrections are re-measured at each pull: µs apart between chunks
    np.testing.assert_allclose(out.t, 0.01 + 0.1 * np.arange(11), atol=1e-4)
    assert out.t_human_start == pytest.approx(0.36, abs=1e-3)


def test_a_motion_stream_labelled_otherwise_is_refused() -> None:
    info_out = pylsl.StreamInfo(
        f"cohand_test_other_{TAG}", "MoCap", 18, 10.0, pylsl.cf_float32, f"o{TAG}"
    )
    channels = info_out.desc().append_child("channels")
    for k in range(18):
        channels.append_child("channel").append_child_value("label", f"c{k}")
    outlet = pylsl.StreamOutlet(info_out)
    info = resolve_stream(name=f"cohand_test_other_{TAG}", timeout=5.0)
    with pytest.raises(ValueError, match=r"^info: channel labels"):
        LslMotionInlet(info, MotionBuffers("lsl"))
    del outlet


def test_resolve_errors_and_layout_checks() -> None:
    with pytest.raises(TimeoutError):
        resolve_stream(name=f"cohand_no_such_stream_{TAG}", timeout=0.2)
    with pytest.raises(ValueError, match=r"^name"):
        resolve_stream(timeout=0.2)
    with pytest.raises(ValueError, match=r"^stream_type"):
        resolve_stream(stream_type="a'b", timeout=0.2)
    bad = pylsl.StreamInfo("x", "MoCap", 3, 10.0, pylsl.cf_float32, "x")
    with pytest.raises(ValueError, match=r"^info"):
        LslMotionInlet(bad, MotionBuffers("lsl"))
    with pytest.raises(ValueError, match=r"^info"):
        LslMarkerInlet(bad, ButtonLog())
