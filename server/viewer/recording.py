"""How a trial's replay recording is stored: zlib-compressed, columnar JSON.

A `TrialRecording` (experiment.sim.interfaces) is a list of `Frame`s at a fixed rate. Stored
per field rather than per frame, the numbers of one kind sit together, which compresses about
twice as well and decodes into arrays at once. The JSON form (also what
``GET /api/sessions/{id}/trials/{n}/recording`` returns) is::

    {"rate_hz": 60.0, "body_joint_names": [...], "n_frames": N,
     "t": [N] s, "robot_q": [N][7] rad, "gripper_opening": [N] m,
     "mug_pos": [N][3] m, "mug_quat": [N][4] (w, x, y, z), "body_qpos": [N][K] rad,
     "head_pos": [N][3] m, "gaze_dir": [N][3] unit, "attention": [N] in [0, 1]}

World frame and units as in `experiment.sim.scene_config`; times in s since the robot's start.
Floats are written as the shortest text that reads back to the same double, so a decoded
recording is bit-identical to the one stored.
"""

from __future__ import annotations

import logging
import zlib
from typing import Any

import numpy as np
import pydantic_core
from numpy.typing import NDArray

from experiment import validation as v
from experiment.sim.interfaces import Frame, TrialRecording
from server.db.codec import compress_json, to_json_bytes

Array = NDArray[np.float64]
log = logging.getLogger("cohand.viewer")

# field -> width of one frame's value (None: a scalar per frame; 0: the body's width K)
FIELDS: dict[str, int | None] = {
    "t": None,
    "robot_q": 7,
    "gripper_opening": None,
    "mug_pos": 3,
    "mug_quat": 4,
    "body_qpos": 0,
    "head_pos": 3,
    "gaze_dir": 3,
    "attention": None,
}


def recording_to_dict(recording: TrialRecording) -> dict[str, Any]:
    """A TrialRecording as the columnar JSON form above (plain lists and floats)."""
    if not isinstance(recording, TrialRecording):
        raise ValueError(f"recording: expected a TrialRecording, got {type(recording).__name__}")
    frames = recording.frames
    rate = v.positive_scalar("recording.rate_hz", recording.rate_hz)
    n = len(frames)
    if n == 0:
        raise ValueError("recording.frames: must not be empty")
    widths = {np.asarray(f.body_qpos).size for f in frames}
    if len(widths) > 1:
        raise ValueError(f"recording.frames: body_qpos widths differ between frames: {widths}")
    k = widths.pop()
    out: dict[str, Any] = {
        "rate_hz": rate,
        "body_joint_names": [str(name) for name in recording.body_joint_names],
        "n_frames": n,
    }
    for name, width in FIELDS.items():
        values = [getattr(f, name) for f in frames]
        if width is None:
            col = np.asarray(values, dtype=np.float64).reshape(n)
        else:
            col = np.asarray(values, dtype=np.float64).reshape(n, width or k)
        if not np.all(np.isfinite(col)):
            raise ValueError(f"recording.frames: {name} contains NaN or infinite values")
        out[name] = col.tolist()
    return out


def encode_recording(recording: TrialRecording) -> bytes:
    """TrialRecording -> compressed bytes for `Trial.recording`."""
    return compress_json(to_json_bytes(recording_to_dict(recording)))


def recording_for_storage(recording: TrialRecording | None) -> bytes | None:
    """What the runner stores in `Trial.recording`: the encoded recording, or None when there
    is nothing to replay (no recording, no frames) or it cannot be stored (a frame with NaN;
    logged: a broken replay must not cost the trial)."""
    if recording is None or not getattr(recording, "frames", None):
        return None
    try:
        return encode_recording(recording)
    except ValueError:
        log.exception("recording: not stored")
        return None


def decode_recording_dict(blob: bytes) -> dict[str, Any]:
    """Compressed bytes -> the columnar JSON form (plain data, as stored)."""
    if not isinstance(blob, bytes | bytearray | memoryview):
        raise ValueError(f"blob: expected bytes, got {type(blob).__name__}")
    try:
        data = pydantic_core.from_json(zlib.decompress(bytes(blob)))
    except (zlib.error, ValueError) as exc:
        raise ValueError(f"blob: not a stored recording ({exc})") from None
    if not isinstance(data, dict):
        raise ValueError("blob: stored value is not an object")
    return data


def recording_from_dict(data: dict[str, Any]) -> TrialRecording:
    """The columnar JSON form -> TrialRecording, checking every shape and value."""
    if not isinstance(data, dict):
        raise ValueError(f"data: expected an object, got {type(data).__name__}")
    missing = [key for key in ("rate_hz", "body_joint_names", *FIELDS) if key not in data]
    if missing:
        raise ValueError(f"data: missing {', '.join(missing)}")
    rate = v.positive_scalar("data.rate_hz", data["rate_hz"])
    names = data["body_joint_names"]
    if not isinstance(names, list) or not all(isinstance(x, str) for x in names):
        raise ValueError("data.body_joint_names: expected a list of strings")
    t = v.timestamps("data.t", data["t"])
    n = t.shape[0]
    cols: dict[str, Array] = {"t": t}
    for name, width in FIELDS.items():
        if name == "t":
            continue
        shape = (n,) if width is None else (n, width or None)
        cols[name] = v.finite_array(f"data.{name}", data[name], shape=shape, allow_empty=True)
    if np.any(cols["gripper_opening"] < 0.0):
        raise ValueError("data.gripper_opening: must be >= 0")
    frames = [
        Frame(
            t=float(cols["t"][i]),
            robot_q=cols["robot_q"][i].copy(),
            gripper_opening=float(cols["gripper_opening"][i]),
            mug_pos=cols["mug_pos"][i].copy(),
            mug_quat=cols["mug_quat"][i].copy(),
            body_qpos=cols["body_qpos"][i].copy(),
            head_pos=cols["head_pos"][i].copy(),
            gaze_dir=cols["gaze_dir"][i].copy(),
            attention=float(cols["attention"][i]),
        )
        for i in range(n)
    ]
    return TrialRecording(rate_hz=rate, body_joint_names=tuple(names), frames=frames)


def decode_recording(blob: bytes) -> TrialRecording:
    """Compressed bytes -> TrialRecording."""
    return recording_from_dict(decode_recording_dict(blob))
