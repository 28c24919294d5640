"""Emit Xsens MVN network-stream datagrams from a recorded or synthetic motion.

For labs testing their set-up without the suit: point it at the machine running cohand (port
9763 by default) and cohand's MVN receiver sees what MVN Analyze would send, quaternion pose
(type 02) and joint angles (type 20), built from the specification by
`experiment.sensors.mvn_frames`.

    python examples/mvn_sender.py                          # 10 s of synthetic motion at 60 Hz
    python examples/mvn_sender.py --input trial.json       # a stored trial (TrialSignals JSON)
    python examples/mvn_sender.py --split 8 --props 1 --fingers 40   # multi-datagram samples

A recorded trial is a `TrialSignals.to_dict()` JSON object (a stored trial's raw signals): its
head pose is sent as the Head segment, its object position as the RightHand segment (upright)
and its "right_elbow"/"right_wrist" angles as jRightElbow/jRightWrist. The synthetic motion is a
seated person facing the robot whose head follows a slow sweep while the right hand reaches
forward and back, the elbow flexing with it. Time codes count ms from the first frame.
"""

from __future__ import annotations

import argparse
import json
import math
import socket
import sys
import time
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np

from experiment.sensors.mvn_frames import MotionFrame, frame_datagrams
from experiment.sensors.mvn_mapping import MvnMapping
from experiment.sensors.mvn_protocol import DEFAULT_PORT
from experiment.signals import TrialSignals

TimedFrame = tuple[float, MotionFrame]


def synthetic_frames(rate: float, duration: float) -> Iterator[TimedFrame]:
    """A seated person at x ≈ 1.05 m facing the robot (−x): head yaw sweeping ±0.3 rad around
    π with a 4 s period, the right hand reaching 0.25 m forward and back over 3 s."""
    n = max(1, round(rate * duration))
    for k in range(n):
        t = k / rate
        yaw = math.pi + 0.3 * math.sin(2 * math.pi * t / 4.0)
        reach = 0.5 - 0.5 * math.cos(2 * math.pi * t / 3.0)  # 0 -> 1 -> 0
        yield (
            t,
            MotionFrame(
                head_pos=[1.05, 0.0, 0.55],
                head_quat=[math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)],
                hand_pos=[0.85 - 0.25 * reach, 0.22 - 0.1 * reach, 0.02 + 0.2 * reach],
                hand_quat=[0.0, 0.0, 0.0, 1.0],  # facing the robot, like the head
                elbow=[math.radians(95.0 - 45.0 * reach), math.radians(10.0)],
                wrist=[math.radians(10.0 * reach), math.radians(5.0)],
            ),
        )


def recorded_frames(signals: TrialSignals) -> Iterator[TimedFrame]:
    """The frames of a stored trial, at its own sample times (from 0)."""
    elbow = signals.joint_angles.get("right_elbow")
    wrist = signals.joint_angles.get("right_wrist")
    t0 = float(signals.t[0])
    for i, t in enumerate(signals.t):
        yield (
            float(t) - t0,
            MotionFrame(
                head_pos=signals.head_pos[i],
                head_quat=signals.head_quat[i],
                hand_pos=signals.object_pos[i],
                hand_quat=[1.0, 0.0, 0.0, 0.0],
                elbow=_two(elbow, i),
                wrist=_two(wrist, i),
            ),
        )


def _two(series: np.ndarray | None, i: int) -> list[float]:
    if series is None:
        return [0.0, 0.0]
    row = list(series[i][:2])
    return [float(x) for x in row] + [0.0] * (2 - len(row))


def send(
    frames: Sequence[TimedFrame] | Iterator[TimedFrame],
    host: str = "127.0.0.1",
    port: int = DEFAULT_PORT,
    *,
    pace: bool = True,
    split: int | None = None,
    props: int = 0,
    fingers: int = 0,
    character: int = 0,
    mapping: MvnMapping | None = None,
) -> int:
    """Send every frame's datagrams over UDP; with `pace`, at the frames' own times.

    Returns:
        The number of datagrams sent.
    """
    sent = 0
    start = time.monotonic()
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        for counter, (t, frame) in enumerate(frames):
            if pace:
                wait = start + t - time.monotonic()
                if wait > 0:
                    time.sleep(wait)
            for datagram in frame_datagrams(
                frame,
                sample_counter=counter,
                time_code_ms=round(1000.0 * t),
                mapping=mapping,
                props=props,
                finger_segments=fingers,
                character_id=character,
                max_items_per_datagram=split,
            ):
                sock.sendto(datagram, (host, port))
                sent += 1
    return sent


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--host", default="127.0.0.1", help="receiver address (loopback)")
    parser.add_argument("--port", type=int, default=DEFAULT_PORT, help="receiver UDP port")
    parser.add_argument("--input", type=Path, help="a stored trial, TrialSignals JSON")
    parser.add_argument("--rate", type=float, default=60.0, help="synthetic frame rate, Hz")
    parser.add_argument("--duration", type=float, default=10.0, help="synthetic length, s")
    parser.add_argument("--split", type=int, help="at most this many items per datagram")
    parser.add_argument("--props", type=int, default=0, choices=range(5))
    parser.add_argument("--fingers", type=int, default=0, choices=(0, 40))
    parser.add_argument("--character", type=int, default=0)
    parser.add_argument("--cm", action="store_true", help="send positions in cm, not m")
    parser.add_argument("--no-pace", action="store_true", help="send as fast as possible")
    args = parser.parse_args(argv)
    if args.input is not None:
        try:
            signals = TrialSignals.from_dict(json.loads(args.input.read_text()))
        except (OSError, ValueError) as err:
            print(f"--input: {err}", file=sys.stderr)
            return 2
        frames: Iterator[TimedFrame] = recorded_frames(signals)
    else:
        if not (args.rate > 0 and args.duration > 0):
            print("--rate and --duration must be > 0", file=sys.stderr)
            return 2
        frames = synthetic_frames(args.rate, args.duration)
    mapping = MvnMapping(position_unit=0.01) if args.cm else MvnMapping()
    try:
        n = send(
            frames,
            args.host,
            args.port,
            pace=not args.no_pace,
            split=args.split,
            props=args.props,
            fingers=args.fingers,
            character=args.character,
            mapping=mapping,
        )
    except (OSError, ValueError) as err:
        print(f"sending failed: {err}", file=sys.stderr)
        return 1
    print(f"sent {n} datagrams to {args.host}:{args.port}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
