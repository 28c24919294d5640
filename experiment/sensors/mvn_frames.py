"""Build the datagrams MVN would send for one frame of cohand-side motion (decoder inverse).

For the example sender (`examples/mvn_sender.py`) and tests: a `MotionFrame` (world frame,
metres, radians, cohand's joint columns) is turned back into MVN's frame, unit and joint axes by
`MvnMapping.unmap_pose` / `unmap_joints`, and packed as one quaternion-pose sample (every body
segment, then the props and finger segments declared; segments other than Head and RightHand at
the origin with identity orientation) and one joint-angle sample (jRightShoulder, jRightElbow,
jRightWrist and jLeftElbow; the joints other than the right elbow and wrist at zero). Point IDs
use local point 0 of each segment (the local IDs MVN uses are in its user manual; the decoder
matches joints by segment only).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from experiment import validation as v
from experiment.sensors.mvn_mapping import MvnMapping
from experiment.sensors.mvn_protocol import (
    BODY_SEGMENTS,
    JOINT_ANGLES,
    QUATERNION_POSE,
    build_sample,
    encode_joint_items,
    encode_pose_items,
    point_id,
)

Array = NDArray[np.float64]

_EXTRA_JOINTS = ((8, 9), (13, 14))  # jRightShoulder, jLeftElbow


@dataclass(frozen=True)
class MotionFrame:
    """One frame of the person's motion as cohand uses it.

    Attributes:
        head_pos: (3,) head centre, world, m.
        head_quat: (4,) world from head (w, x, y, z).
        hand_pos: (3,) right hand segment origin (wrist), world, m.
        hand_quat: (4,) world from right hand.
        elbow: (2,) right_elbow (flexion, pronation_supination), rad.
        wrist: (2,) right_wrist (flexion_extension, radial_ulnar), rad.
    """

    head_pos: ArrayLike
    head_quat: ArrayLike
    hand_pos: ArrayLike
    hand_quat: ArrayLike
    elbow: ArrayLike
    wrist: ArrayLike

    def __post_init__(self) -> None:
        for name, n in (
            ("head_pos", 3),
            ("head_quat", 4),
            ("hand_pos", 3),
            ("hand_quat", 4),
            ("elbow", 2),
            ("wrist", 2),
        ):
            arr = v.finite_array(name, getattr(self, name), shape=(n,))
            if n == 4:
                norm = float(np.linalg.norm(arr))
                if norm < 1e-9:
                    raise ValueError(f"{name}: a zero quaternion")
                arr = arr / norm
            object.__setattr__(self, name, arr)


def frame_datagrams(
    frame: MotionFrame,
    *,
    sample_counter: int,
    time_code_ms: int,
    mapping: MvnMapping | None = None,
    props: int = 0,
    finger_segments: int = 0,
    character_id: int = 0,
    max_items_per_datagram: int | None = None,
) -> list[bytes]:
    """The pose datagrams, then the joint-angle datagrams, of one frame (see the module doc)."""
    if not isinstance(frame, MotionFrame):
        raise ValueError("frame: expected a MotionFrame")
    m = MvnMapping() if mapping is None else mapping
    n = BODY_SEGMENTS + props + finger_segments
    ids = np.arange(1, n + 1)
    pos = np.zeros((n, 3))
    quat = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
    hp, hq, wp, wq = m.unmap_pose(frame.head_pos, frame.head_quat, frame.hand_pos, frame.hand_quat)
    pos[m.head_segment - 1], quat[m.head_segment - 1] = hp, hq
    pos[m.hand_segment - 1], quat[m.hand_segment - 1] = wp, wq
    header = {
        "sample_counter": sample_counter,
        "time_code_ms": time_code_ms,
        "character_id": character_id,
        "props": props,
        "finger_segments": finger_segments,
        "max_items_per_datagram": max_items_per_datagram,
    }
    out = build_sample(QUATERNION_POSE, encode_pose_items(ids, pos, quat), **header)
    joints = m.unmap_joints(frame.elbow, frame.wrist)
    parents = [point_id(p, 0) for p, _ in _EXTRA_JOINTS]
    children = [point_id(c, 0) for _, c in _EXTRA_JOINTS]
    payload = encode_joint_items(
        np.concatenate([joints.parent_points, parents]),
        np.concatenate([joints.child_points, children]),
        np.vstack([joints.angles, np.zeros((len(_EXTRA_JOINTS), 3))]),
    )
    out += build_sample(JOINT_ANGLES, payload, **header)
    return out
