"""A worked robot client for cohand's external mode: what a lab's Panda controller does.

It logs in, then for every trial of a session: asks cohand for the next action
(`GET /api/sessions/{id}/next`: β rad, d m, Δt s), executes it, and posts the trial
(`POST /api/sessions/{id}/trials/{n}`) with the robot's joint torques and velocities, and, for a
live session, the gripper's positions and release time; cohand answers with the trial's
metrics and the next action. It stops when the session is complete.

    python examples/lab_robot_client.py --url http://127.0.0.1:8000 --user alice --session 3
    python examples/lab_robot_client.py ... --stand-in-person     # also play the person

The robot here is cohand's own simulated Panda (MuJoCo), standing in for the lab's: the one
function to replace is `execute_on_robot` (marked below), which a lab writes around libfranka
or franka_ros (see docs/labs.md). Without a lab, `--stand-in-person` also plays the person of
a live session: it streams the simulated person's head pose and right-arm joint angles to
cohand's MVN receiver as Xsens MVN datagrams would arrive, and presses and releases button B
over HTTP, in real time. For an "external" (not live) session the client posts the whole
simulated TrialSignals instead.

Times in a live trial body (server/schemas/live.py): `t_robot_start` on the cohand server's
host clock, measured here by `clock_offset` from `GET /api/live/clock`; every other time in
seconds since the robot's start.

The password is read from COHAND_PASSWORD or asked for.
"""

from __future__ import annotations

import argparse
import getpass
import os
import socket
import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any
from urllib.parse import urlparse

import httpx
import numpy as np

from experiment.actions import Action, ActionSpace
from experiment.sensors.mvn_frames import MotionFrame, frame_datagrams
from experiment.signals import TrialSignals
from experiment.sim.interfaces import TrialEnvironment

Log = Callable[[str], None]


# ------------------------------------------------------------------------------ talking to cohand
def login(client: httpx.Client, username: str, password: str) -> None:
    """Log in; the token is sent as a bearer header from then on."""
    r = client.post("/api/auth/login", json={"username": username, "password": password})
    r.raise_for_status()
    client.headers["Authorization"] = f"Bearer {r.json()['token']}"


def clock_offset(client: httpx.Client, rounds: int = 7) -> tuple[float, float]:
    """(cohand host clock − our time.monotonic, round trip) from the quickest of `rounds`
    round trips to `GET /api/live/clock`: the server read its clock about half-way through."""
    best: tuple[float, float] | None = None
    for _ in range(rounds):
        a = time.monotonic()
        r = client.get("/api/live/clock")
        b = time.monotonic()
        r.raise_for_status()
        sample = (b - a, r.json()["t_host"] - 0.5 * (a + b))
        if best is None or sample[0] < best[0]:
            best = sample
    assert best is not None
    return best[1], best[0]


def mvn_port_of(client: httpx.Client, session_id: int, tries: int = 100) -> int:
    """The UDP port cohand's MVN receiver listens on for this session (GET /api/live/status)."""
    for _ in range(tries):
        r = client.get("/api/live/status")
        r.raise_for_status()
        for s in r.json()["sessions"]:
            if s["session_id"] == session_id and s.get("mvn") and s["mvn"]["address"]:
                return int(s["mvn"]["address"][1])
        time.sleep(0.1)
    raise RuntimeError(f"session {session_id}: cohand's MVN receiver is not listening")


# --------------------------------------------------------------------------- the stand-in robot
@dataclass(frozen=True)
class Execution:
    """What the robot (and, in simulation, the person) did in one trial; s since robot start."""

    signals: TrialSignals  # robot series + the simulated person's series
    t_release: float  # the gripper opened: the person took the mug
    t_place: float  # the mug arrived at D
    t_robot_end: float  # the robot was back home


def simulated_robot(action_space: ActionSpace, person_seed: int) -> TrialEnvironment:
    """cohand's simulated Panda and a synthetic person, as the stand-in for a lab's robot."""
    from experiment.sim.environment import SimulatedEnvironment
    from experiment.sim.human_source import SyntheticHumanSource
    from experiment.sim.participant import ParticipantConfig, SyntheticParticipant
    from experiment.sim.robot_backend import SimRobotBackend
    from experiment.sim.scene_config import SceneConfig

    scene = SceneConfig()
    person = SyntheticParticipant.draw(
        person_seed, "typical", config=ParticipantConfig.for_action_space(action_space)
    )
    return SimulatedEnvironment(
        scene, SimRobotBackend(scene), SyntheticHumanSource(person, scene), action_space
    )


def execute_on_robot(env: TrialEnvironment, trial: int, action: Action) -> Execution:
    """>>> A LAB'S CONTROLLER GOES HERE. <<<

    Run the handover for `action` (grasp the mug at A, approach C over action.duration s with
    the handle at action.beta, at action.distance m from the person's sternum, hold until the
    person pulls, release, return home) and log, from the robot's start: the joint torques
    (N·m, libfranka's tau_J_d or franka_ros's effort without gravity) and velocities (rad/s)
    of all 7 joints at the control rate, the gripper's position (world frame, m) while it holds
    the mug, and the release time. Here cohand's simulation computes all of that at once; a
    real robot is played in real time by `run_session`.
    """
    outcome = env.run_trial(trial, action, pace="fast")
    extra = outcome.signals.extra
    return Execution(
        outcome.signals,
        float(extra["t_release"]),
        float(extra["t_place"]),
        float(extra["t_robot_end"]),
    )


def live_body(run: Execution, t_robot_start_host: float, offset: tuple[float, float]) -> dict:
    """The live trial body (server/schemas/live.py) of one execution."""
    s = run.signals
    held = s.t <= run.t_release
    return {
        "robot_t": s.robot_t.tolist(),
        "robot_tau": s.robot_tau.tolist(),
        "robot_qd": s.robot_qd.tolist(),
        "t_robot_start": t_robot_start_host,
        "t_end": run.t_place,
        # While the gripper holds the mug its centre is where the gripper carries it
        # (the session's assembly.gripper_to_object is then 0).
        "gripper_t": s.t[held].tolist(),
        "gripper_pos": s.object_pos[held].tolist(),
        "release_time": run.t_release,
        "extra": {
            "controller": "cohand simulated Panda (examples/lab_robot_client.py)",
            "clock_offset": offset[0],
            "clock_round_trip": offset[1],
            "t_robot_end": run.t_robot_end,
        },
    }


# -------------------------------------------------------------------------- the stand-in person
class StandInPerson:
    """Streams a simulated person to cohand's MVN receiver at `rate` Hz and presses button B.

    Between trials it holds the last pose, as a seated person wearing the suit would; the MVN
    time code counts ms since the stream started, the board's clock is its own.
    """

    def __init__(self, client: httpx.Client, host: str, port: int, rate: float = 60.0) -> None:
        self.client = client
        self.address = (host, port)
        self.rate = rate
        self._lock = threading.Lock()
        self._script: tuple[float, TrialSignals] | None = None
        self._last: MotionFrame | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._stream, name="stand-in-person", daemon=True)
        self._t0 = time.monotonic()
        self.datagrams = 0

    def __enter__(self) -> StandInPerson:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(5.0)

    def play(self, t_start: float, signals: TrialSignals) -> None:
        """Follow `signals` (its human series) from local monotonic time `t_start` on."""
        with self._lock:
            self._script = (t_start, signals)

    def button(self, kind: str) -> None:
        board_ms = round(1000.0 * (time.monotonic() - self._t0))
        r = self.client.post(
            "/api/live/buttons", json={"button": "B", "kind": kind, "t_device_ms": board_ms}
        )
        r.raise_for_status()

    def _frame(self, now: float) -> MotionFrame | None:
        with self._lock:
            script = self._script
        if script is None:
            return self._last
        t_start, s = script
        i = int(np.searchsorted(s.t, now - t_start, side="right")) - 1
        if i < 0:
            return self._last
        i = min(i, len(s.t) - 1)
        elbow = s.joint_angles["right_elbow"][i]
        wrist = s.joint_angles["right_wrist"][i]
        self._last = MotionFrame(
            head_pos=s.head_pos[i],
            head_quat=s.head_quat[i],
            hand_pos=s.object_pos[i],  # the wrist carries the mug (assembly.hand_to_object 0)
            hand_quat=[1.0, 0.0, 0.0, 0.0],
            elbow=elbow[:2],
            wrist=wrist[:2],
        )
        return self._last

    def _stream(self) -> None:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
            k = 0
            while not self._stop.is_set():
                now = time.monotonic()
                frame = self._frame(now)
                if frame is not None:
                    code = round(1000.0 * (now - self._t0)) % 2**32
                    for datagram in frame_datagrams(frame, sample_counter=k, time_code_ms=code):
                        sock.sendto(datagram, self.address)
                        self.datagrams += 1
                    k += 1
                wait = self._t0 + (k + 1) / self.rate - time.monotonic()
                time.sleep(max(wait, 0.001))


# ----------------------------------------------------------------------------------- the loop
def run_session(
    client: httpx.Client,
    session_id: int,
    *,
    stand_in_person: bool = False,
    mvn_host: str = "127.0.0.1",
    mvn_port: int | None = None,
    person_seed: int = 1,
    log: Log = print,
) -> list[dict[str, Any]]:
    """Play the robot for every remaining trial of a running session; returns the answers."""
    r = client.get(f"/api/sessions/{session_id}")
    r.raise_for_status()
    session = r.json()
    kind = session["human_source"]["kind"]
    if kind not in ("live", "external"):
        raise RuntimeError(f"session {session_id} is {kind}: the server runs its trials itself")
    space = ActionSpace.from_dict(session["action_space"])
    env = simulated_robot(space, person_seed)
    offset = clock_offset(client) if kind == "live" else (0.0, 0.0)
    person: StandInPerson | None = None
    if kind == "live" and stand_in_person:
        port = mvn_port if mvn_port is not None else mvn_port_of(client, session_id)
        person = StandInPerson(client, mvn_host, port).__enter__()
        time.sleep(0.5)  # let cohand see the stream before the first trial
    answers: list[dict[str, Any]] = []
    try:
        while True:
            r = client.get(f"/api/sessions/{session_id}/next")
            if r.status_code == 409:  # completed, paused or aborted
                log(f"session {session_id}: {r.json()['detail']}")
                break
            r.raise_for_status()
            nxt = r.json()
            action = space.action(nxt["action"]["index"])
            run = execute_on_robot(env, nxt["trial"], action)
            live = kind == "live"
            body = _play_live(run, offset, person) if live else run.signals.to_dict()
            r = client.post(f"/api/sessions/{session_id}/trials/{nxt['trial']}", json=body)
            if r.status_code != 200:
                raise RuntimeError(f"trial {nxt['trial']}: {r.status_code} {r.text}")
            answer = r.json()
            answers.append(answer)
            m = answer["metrics"]
            log(
                f"trial {answer['trial']:>2} arm {answer['arm']:>2} "
                f"(β {nxt['action']['beta_deg']:.0f}°, d {action.distance:.2f} m, "
                f"Δt {action.duration:.1f} s): C_HR {m['reward']:.3f}"
            )
            if answer["next"] is None:
                break
    finally:
        if person is not None:
            person.__exit__(None, None, None)
    return answers


def _play_live(run: Execution, offset: tuple[float, float], person: StandInPerson | None) -> dict:
    """Execute in real time: the robot's start, the person's button, the end of the trial."""
    if person is not None:
        person.button("press")
    t0 = time.monotonic()  # the robot starts: t_R0
    if person is not None:
        person.play(t0, run.signals)
        _sleep_until(t0 + run.signals.t_human_start)
        person.button("release")  # t_H0
    _sleep_until(t0 + max(run.t_place, run.t_robot_end) + 0.05)
    return live_body(run, t0 + offset[0], offset)


def _sleep_until(t: float) -> None:
    wait = t - time.monotonic()
    if wait > 0:
        time.sleep(wait)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--url", default="http://127.0.0.1:8000", help="cohand's address")
    parser.add_argument("--user", required=True, help="experimenter login")
    parser.add_argument("--session", type=int, required=True, help="the session's id")
    parser.add_argument("--start", action="store_true", help="start the session first")
    parser.add_argument("--stand-in-person", action="store_true", help="also play the person")
    parser.add_argument("--mvn-host", help="where to send MVN datagrams (default: --url's host)")
    parser.add_argument("--mvn-port", type=int, help="MVN UDP port (default: from live status)")
    parser.add_argument("--person-seed", type=int, default=1, help="the simulated person")
    args = parser.parse_args(argv)
    password = os.environ.get("COHAND_PASSWORD") or getpass.getpass("Password: ")
    with httpx.Client(base_url=args.url, timeout=60.0) as client:
        try:
            login(client, args.user, password)
            if args.start:
                client.post(f"/api/sessions/{args.session}/start").raise_for_status()
            answers = run_session(
                client,
                args.session,
                stand_in_person=args.stand_in_person,
                mvn_host=args.mvn_host or urlparse(args.url).hostname or "127.0.0.1",
                mvn_port=args.mvn_port,
                person_seed=args.person_seed,
            )
        except (httpx.HTTPError, RuntimeError) as exc:
            print(f"lab_robot_client: {exc}", file=sys.stderr)
            return 1
    print(f"posted {len(answers)} trial(s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
