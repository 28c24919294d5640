"""Speed of the science core: each bench prints µs per call (median of repeats).

Run from the repository root: ``python benchmarks/bench_science.py`` (or
``python -m benchmarks.bench_science``). Not a test: figures depend on the machine.

Add a bench by writing a function that returns a `BenchResult` and appending it to `BENCHES`.
"""

from __future__ import annotations

import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np

from experiment.metrics import NORMATIVE_ROM, ScoringConfig, score_trial
from experiment.signals import TrialSignals

SEED = 20230508


@dataclass(frozen=True)
class BenchResult:
    """One benchmark's outcome: median wall time per call over `repeats` timed batches."""

    name: str
    median_us: float
    repeats: int
    calls_per_repeat: int


def time_call(
    name: str, fn: Callable[[], object], *, repeats: int = 15, number: int = 20
) -> BenchResult:
    """Median over `repeats` batches of `number` calls of `fn`, in µs per call (one warm-up)."""
    fn()
    per_call: list[float] = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(number):
            fn()
        per_call.append((time.perf_counter() - start) / number * 1e6)
    return BenchResult(name, statistics.median(per_call), repeats, number)


def synthetic_trial(
    seed: int = SEED, human_s: float = 10.0, human_hz: float = 60.0, robot_hz: float = 1000.0
) -> TrialSignals:
    """A plausible trial: a person facing the robot watching the mug come closer, with noise.

    Human series at `human_hz` (head pose, mug position, right elbow and wrist, 2 joints × 2 DoF),
    robot series at `robot_hz` for 7 joints, both over `human_s` seconds.
    """
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, human_s, 1.0 / human_hz)
    n = t.shape[0]
    head = np.array([1.05, 0.0, 0.55]) + rng.normal(0.0, 0.005, size=(n, 3))
    yaw = np.pi + rng.normal(0.0, 0.1, size=n)  # facing the robot (−x of the world)
    pitch = 0.3 + rng.normal(0.0, 0.05, size=n)  # looking down towards the table
    head_quat = np.stack(
        [
            np.cos(yaw / 2) * np.cos(pitch / 2),
            -np.sin(yaw / 2) * np.sin(pitch / 2),
            np.cos(yaw / 2) * np.sin(pitch / 2),
            np.sin(yaw / 2) * np.cos(pitch / 2),
        ],
        axis=1,
    )
    s = np.clip(t / 8.0, 0.0, 1.0)[:, None]
    mug = (1.0 - s) * np.array([0.40, -0.35, 0.10]) + s * np.array([0.68, 0.0, 0.30])
    joints = {
        name: rng.uniform(0.5 * lo, 0.5 * hi, size=(n, len(rom.dofs)))
        for name, rom in NORMATIVE_ROM.items()
        for lo, hi in [(np.asarray(rom.q_min), np.asarray(rom.q_max))]
    }
    robot_t = np.arange(0.0, human_s, 1.0 / robot_hz)
    m = robot_t.shape[0]
    robot_qd = np.sin(np.outer(robot_t, np.linspace(0.3, 1.0, 7))) * 0.5
    robot_tau = rng.normal(0.0, 5.0, size=(m, 7)) + np.array([0, -20, 0, 15, 0, 2, 0])
    return TrialSignals(
        t=t,
        head_pos=head,
        head_quat=head_quat,
        object_pos=mug,
        joint_angles=joints,
        robot_t=robot_t,
        robot_tau=robot_tau,
        robot_qd=robot_qd,
        t_robot_start=0.0,
        t_human_start=6.0,
        duration=8.0,
    )


def bench_score_trial() -> BenchResult:
    """`score_trial` on 10 s of 60 Hz human signals (2 joints) and 10 s of 1 kHz robot series."""
    signals = synthetic_trial()
    config = ScoringConfig(e_max=200.0)
    return time_call(
        "score_trial (600 human, 10000x7 robot samples)", lambda: score_trial(signals, config)
    )


BENCHES: list[Callable[[], BenchResult]] = [bench_score_trial]


def main() -> None:
    for bench in BENCHES:
        result = bench()
        print(
            f"{result.name}: {result.median_us:.1f} µs per call "
            f"(median of {result.repeats} × {result.calls_per_repeat})"
        )
    from benchmarks.bench_policies import bench_policies

    for name, micros in bench_policies():
        print(f"{name} select + update (12 arms): {micros:.1f} µs per call")


if __name__ == "__main__":
    main()
