"""The viewer hub: the newest frame of each session wins, trial context, the selection."""

from __future__ import annotations

import threading

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from experiment.actions import Action, ActionSpace
from experiment.sim.interfaces import Frame, TrialRecording
from server.viewer.hub import Replay, TrialContext, ViewerHub
from server.viewer.view_models import ViewSpec

ARM = Action(4, 1.5707963267948966, 0.45, 5.0)


def frame(t: float) -> Frame:
    return Frame(
        t=t,
        robot_q=np.full(7, t),
        gripper_opening=0.08,
        mug_pos=np.array([0.4, -0.35, 0.05]),
        mug_quat=np.array([1.0, 0.0, 0.0, 0.0]),
        body_qpos=np.zeros(12),
        head_pos=np.array([1.05, 0.0, 0.55]),
        gaze_dir=np.array([-1.0, 0.0, 0.0]),
        attention=0.5,
    )


def spec(session_id: int) -> ViewSpec:
    return ViewSpec(session_id, "synthetic", 3, "typical", "P001", ActionSpace())


def test_latest_frame_wins_and_sessions_are_kept_apart() -> None:
    hub = ViewerHub()
    assert hub.latest(1) is None
    frames = [frame(k / 60.0) for k in range(5)]
    for f in frames:
        hub.publish_frame(1, f)
    hub.publish_frame(2, frames[0])
    live = hub.latest(1)
    assert live is not None and live.frame is frames[-1]  # the reference itself, no copy
    assert hub.latest(2).frame is frames[0]  # type: ignore[union-attr]
    # seq grows with every publication, over all sessions: 5 for session 1, then 1 for 2
    assert live.seq == 5 and hub.latest(2).seq == 6  # type: ignore[union-attr]
    hub.forget(1)
    assert hub.latest(1) is None and hub.latest(2) is not None


def test_frames_carry_the_trial_they_belong_to() -> None:
    hub = ViewerHub()
    hub.publish_frame(1, frame(0.0))
    assert hub.latest(1).context is None  # type: ignore[union-attr]
    hub.begin_trial(1, 3, ARM)
    hub.publish_frame(1, frame(0.1))
    assert hub.latest(1).context == TrialContext(3, ARM)  # type: ignore[union-attr]
    hub.begin_trial(2, 1, ARM)
    assert hub.latest(1).context.trial == 3  # type: ignore[union-attr]


def test_selection_versions_and_modes() -> None:
    hub = ViewerHub()
    s0 = hub.selection()
    assert (s0.version, s0.session_id, s0.mode) == (0, None, "live")
    s1 = hub.select(spec(7))
    assert (s1.version, s1.session_id, s1.mode) == (1, 7, "live")
    rec = TrialRecording(60.0, (), [frame(0.0), frame(1 / 60)])
    s2 = hub.replay(spec(7), Replay(TrialContext(2, ARM), rec))
    assert (s2.version, s2.mode, s2.replay.context.trial) == (2, "replay", 2)  # type: ignore[union-attr]
    s3 = hub.select(spec(8))
    assert (s3.version, s3.session_id, s3.mode) == (3, 8, "live")
    assert hub.selection() is s3


def test_bad_arguments_are_refused() -> None:
    hub = ViewerHub()
    with pytest.raises(ValueError, match=r"^spec"):
        hub.select(7)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^replay"):
        hub.replay(spec(1), "trial 1")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^recording"):
        Replay(TrialContext(1, ARM), TrialRecording(60.0, (), []))
    with pytest.raises(ValueError, match=r"^trial"):
        TrialContext(0, ARM)
    with pytest.raises(ValueError, match=r"^session_id"):
        hub.begin_trial("1", 1, ARM)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^session_id"):
        ViewSpec(True, "synthetic", 1, "typical", "P", ActionSpace())  # type: ignore[arg-type]


@given(st.lists(st.integers(min_value=1, max_value=4), min_size=1, max_size=60))
def test_the_newest_frame_of_each_session_is_the_last_published(sessions: list[int]) -> None:
    hub = ViewerHub()
    last: dict[int, Frame] = {}
    for k, sid in enumerate(sessions):
        f = frame(float(k))
        hub.publish_frame(sid, f)
        last[sid] = f
    for sid, f in last.items():
        assert hub.latest(sid).frame is f  # type: ignore[union-attr]
    seqs = [hub.latest(sid).seq for sid in last]  # type: ignore[union-attr]
    assert len(set(seqs)) == len(seqs)


def test_concurrent_publishers_leave_each_session_its_own_last_frame() -> None:
    hub = ViewerHub()
    finals: dict[int, Frame] = {sid: frame(1000.0 + sid) for sid in range(4)}

    def work(sid: int) -> None:
        for k in range(2000):
            hub.publish_frame(sid, frame(float(k)))
        hub.publish_frame(sid, finals[sid])

    threads = [threading.Thread(target=work, args=(sid,)) for sid in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for sid in range(4):
        assert hub.latest(sid).frame is finals[sid]  # type: ignore[union-attr]
    seqs = sorted(hub.latest(sid).seq for sid in range(4))  # type: ignore[union-attr]
    assert len(set(seqs)) == 4 and seqs[-1] == 4 * 2001
