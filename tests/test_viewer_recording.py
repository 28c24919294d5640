"""Stored replay recordings: columnar JSON, compressed, read back bit for bit."""

from __future__ import annotations

import zlib

import numpy as np
import pydantic_core
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from experiment.sim.interfaces import Frame, TrialRecording
from server.viewer.recording import (
    decode_recording,
    decode_recording_dict,
    encode_recording,
    recording_for_storage,
    recording_from_dict,
    recording_to_dict,
)

NAMES = ("person_trunk_flexion", "person_head_yaw")


def make(n: int, k: int = 2, seed: int = 0, rate: float = 60.0) -> TrialRecording:
    rng = np.random.default_rng(seed)
    frames = [
        Frame(
            t=i / rate,
            robot_q=rng.normal(size=7),
            gripper_opening=float(rng.uniform(0.0, 0.08)),
            mug_pos=rng.normal(size=3),
            mug_quat=rng.normal(size=4),
            body_qpos=rng.normal(size=k),
            head_pos=rng.normal(size=3),
            gaze_dir=rng.normal(size=3),
            attention=float(rng.uniform()),
        )
        for i in range(n)
    ]
    return TrialRecording(rate, NAMES[:k], frames)


def same(a: TrialRecording, b: TrialRecording) -> bool:
    if (a.rate_hz, a.body_joint_names, len(a.frames)) != (
        b.rate_hz,
        b.body_joint_names,
        len(b.frames),
    ):
        return False
    for fa, fb in zip(a.frames, b.frames, strict=True):
        for name in ("t", "gripper_opening", "attention"):
            if getattr(fa, name) != getattr(fb, name):
                return False
        for name in ("robot_q", "mug_pos", "mug_quat", "body_qpos", "head_pos", "gaze_dir"):
            if not np.array_equal(getattr(fa, name), getattr(fb, name)):
                return False
    return True


def test_the_stored_form_is_columnar_json() -> None:
    rec = make(3)
    data = recording_to_dict(rec)
    assert data["rate_hz"] == 60.0 and data["n_frames"] == 3
    assert data["body_joint_names"] == list(NAMES)
    # frame k at k/60 s: 0, 1/60, 2/60
    assert data["t"] == [0.0, 1 / 60, 2 / 60]
    assert len(data["robot_q"]) == 3 and len(data["robot_q"][0]) == 7
    assert data["robot_q"][1] == rec.frames[1].robot_q.tolist()
    blob = encode_recording(rec)
    assert pydantic_core.from_json(zlib.decompress(blob)) == data
    assert decode_recording_dict(blob) == data


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(min_value=1, max_value=40),
    k=st.integers(min_value=0, max_value=2),
    seed=st.integers(min_value=0, max_value=2**32 - 1),
    rate=st.sampled_from([30.0, 60.0, 120.0]),
)
def test_round_trip_is_bit_for_bit(n: int, k: int, seed: int, rate: float) -> None:
    rec = make(n, k, seed, rate)
    assert same(decode_recording(encode_recording(rec)), rec)


def test_storage_skips_empty_or_broken_recordings() -> None:
    assert recording_for_storage(None) is None
    assert recording_for_storage(TrialRecording(60.0, (), [])) is None
    rec = make(3)
    rec.frames[1] = Frame(**{**rec.frames[1].__dict__, "attention": float("nan")})
    assert recording_for_storage(rec) is None
    good = make(4)
    blob = recording_for_storage(good)
    assert blob is not None and same(decode_recording(blob), good)


def test_encoding_refuses_bad_recordings() -> None:
    with pytest.raises(ValueError, match=r"^recording: expected a TrialRecording"):
        recording_to_dict("frames")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^recording.frames: must not be empty"):
        recording_to_dict(TrialRecording(60.0, (), []))
    mixed = make(2)
    mixed.frames[1] = Frame(**{**mixed.frames[1].__dict__, "body_qpos": np.zeros(3)})
    with pytest.raises(ValueError, match=r"^recording.frames: body_qpos widths differ"):
        recording_to_dict(mixed)
    with pytest.raises(ValueError, match=r"^recording.rate_hz"):
        recording_to_dict(TrialRecording(0.0, (), make(1).frames))


def test_decoding_refuses_bad_data() -> None:
    good = recording_to_dict(make(3))
    with pytest.raises(ValueError, match=r"^data: missing gaze_dir"):
        recording_from_dict({k: v for k, v in good.items() if k != "gaze_dir"})
    with pytest.raises(ValueError, match=r"^data.t: timestamps must be strictly increasing"):
        recording_from_dict({**good, "t": [0.0, 0.0, 0.1]})
    with pytest.raises(ValueError, match=r"^data.robot_q: expected shape"):
        recording_from_dict({**good, "robot_q": [[0.0] * 6] * 3})
    with pytest.raises(ValueError, match=r"^data.attention: expected shape"):
        recording_from_dict({**good, "attention": [0.5, 0.5]})
    with pytest.raises(ValueError, match=r"^data.mug_pos: contains NaN"):
        recording_from_dict({**good, "mug_pos": [[float("nan"), 0.0, 0.0]] * 3})
    with pytest.raises(ValueError, match=r"^data.gripper_opening: must be >= 0"):
        recording_from_dict({**good, "gripper_opening": [0.0, -0.01, 0.0]})
    with pytest.raises(ValueError, match=r"^data.body_joint_names"):
        recording_from_dict({**good, "body_joint_names": "trunk"})
    with pytest.raises(ValueError, match=r"^data.rate_hz"):
        recording_from_dict({**good, "rate_hz": -60.0})
    with pytest.raises(ValueError, match=r"^blob: not a stored recording"):
        decode_recording_dict(b"not zlib")
    with pytest.raises(ValueError, match=r"^blob: stored value is not an object"):
        decode_recording_dict(zlib.compress(b"[1, 2]"))
