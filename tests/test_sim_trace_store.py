"""Robot traces shared on disk (`experiment.sim.trace_store`) are the traces simulated afresh.

Two robots sharing one directory (as two worker processes of a campaign do) hand out traces
equal, array for array, to those of a robot that reuses nothing; a file that is corrupt, of
another physics, or of another shape is never used.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from experiment.actions import Action, ActionSpace
from experiment.campaign import execute
from experiment.campaign.cells import cross
from experiment.campaign.spec import study_spec
from experiment.sim.interfaces import RobotTrace
from experiment.sim.robot_backend import HOLD_CHUNK, SimRobotBackend
from experiment.sim.scene_config import SceneConfig
from experiment.sim.trace_store import TraceStore

_FIELDS = ("t", "q", "qd", "tau", "mug_pos", "mug_quat")


def _same(a: RobotTrace, b: RobotTrace) -> bool:
    times = ("t_arrive", "t_release", "t_end")
    return all(np.array_equal(getattr(a, f), getattr(b, f)) for f in _FIELDS) and all(
        getattr(a, f) == getattr(b, f) for f in times
    )


@pytest.fixture(scope="module")
def arm() -> Action:
    return ActionSpace(betas=(math.pi / 2,), distances=(0.30,), durations=(5.0,)).action(0)


@pytest.fixture(scope="module")
def fresh(arm: Action) -> dict[int, RobotTrace]:
    """Traces of a robot that simulates every return afresh, by hold length in steps."""
    robot = SimRobotBackend(SceneConfig())
    robot.reuse = False
    return {n: robot.run(arm, arm.duration + n * robot.timestep) for n in (0, 137, 400)}


def _shared_robot(directory: Path) -> SimRobotBackend:
    robot = SimRobotBackend(SceneConfig())
    robot.shared = TraceStore(directory, robot.physics_fingerprint())
    return robot


def test_two_robots_sharing_a_store_give_the_traces_of_a_robot_that_reuses_nothing(
    tmp_path: Path, arm: Action, fresh: dict[int, RobotTrace]
) -> None:
    first, second = _shared_robot(tmp_path), _shared_robot(tmp_path)
    for n in (0, 400):
        assert _same(first.run(arm, arm.duration + n * first.timestep), fresh[n])
    # The approach, the run released on arrival, and the held trial's return rows.
    assert first.shared is not None and first.shared.saved == 3
    n_ret = round(arm.duration / first.timestep) + 1
    held = np.load(first.shared.path((arm.beta, arm.distance, arm.duration), "hold=400"))
    assert held["return"].shape == (n_ret, first.model_held.nsensordata)
    steps = second.steps_simulated
    for n in (400, 0, 137):  # the first two from the first robot's files, one simulated
        assert _same(second.run(arm, arm.duration + n * second.timestep), fresh[n])
    assert second.shared is not None
    assert second.shared.loaded == 3  # the approach, two runs
    assert second.shared.saved == 1
    # Simulated: the hold under the stored return (grown once, to 400 steps, which 137
    # reuses) and the third one's return.
    hold = max(400, round(HOLD_CHUNK / second.timestep))
    assert second.steps_simulated - steps == hold + n_ret
    loaded = second.run(arm, arm.duration)
    assert not loaded.q.flags.writeable and not loaded.mug_quat.flags.writeable


def test_the_physics_fingerprint_names_what_decides_the_physics() -> None:
    a = SimRobotBackend(SceneConfig())
    assert a.physics_fingerprint() == SimRobotBackend(SceneConfig()).physics_fingerprint()
    assert (
        a.physics_fingerprint()
        != SimRobotBackend(SceneConfig(), mug_mass=0.4).physics_fingerprint()
    )
    assert (
        a.physics_fingerprint()
        != SimRobotBackend(SceneConfig(), settle_time=0.5).physics_fingerprint()
    )
    yawed = SceneConfig(handle_yaw_at_a=0.5)
    assert a.physics_fingerprint() != SimRobotBackend(yawed).physics_fingerprint()


def test_a_corrupt_foreign_or_misshapen_file_is_not_used(
    tmp_path: Path, arm: Action, fresh: dict[int, RobotTrace]
) -> None:
    robot = _shared_robot(tmp_path)
    store = robot.shared
    assert store is not None
    shape = {"sensors": (fresh[0].t.shape[0], robot.model_held.nsensordata)}
    good = np.zeros(shape["sensors"])
    key = (arm.beta, arm.distance, arm.duration)
    path = store.path(key, "hold=0")

    path.write_bytes(b"not a trace at all")  # corrupt
    assert store.load(key, "hold=0", shape) is None
    foreign = TraceStore(tmp_path, "another physics")
    foreign.save(key, "hold=0", {"sensors": good})
    foreign.path(key, "hold=0").replace(path)  # foreign key
    assert store.load(key, "hold=0", shape) is None
    store.save(key, "hold=0", {"sensors": good[:-1]})  # one row short
    assert store.load(key, "hold=0", shape) is None
    store.save(key, "hold=0", {"sensors": good, "extra": good})  # another layout
    assert store.load(key, "hold=0", shape) is None
    store.save(key, "hold=0", {"sensors": good.astype(np.float32)})  # another type
    assert store.load(key, "hold=0", shape) is None
    assert store.loaded == 0

    assert _same(robot.run(arm, arm.duration), fresh[0])
    assert store.loaded == 0  # simulated, and the bad file written over
    again = store.load(key, "hold=0", shape)
    assert again is not None and np.array_equal(again["sensors"][:, :7], fresh[0].q)


def test_a_store_needs_an_existing_directory_and_a_namespace(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="directory"):
        TraceStore(tmp_path / "missing", "x")
    with pytest.raises(ValueError, match="namespace"):
        TraceStore(tmp_path, "")


def test_a_write_that_fails_raises_nothing_and_shares_nothing(tmp_path: Path) -> None:
    gone = tmp_path / "gone"
    gone.mkdir()
    store = TraceStore(gone, "x")
    gone.rmdir()  # the campaign ended and removed it
    store.save((0.0, 0.3, 5.0), "hold=0", {"sensors": np.zeros((3, 2))})
    assert store.saved == 0
    assert store.load((0.0, 0.3, 5.0), "hold=0", {"sensors": (3, 2)}) is None
    assert store.claim((0.0, 0.3, 5.0), "hold=0")  # nothing will wait on it


def test_a_claim_is_granted_once(tmp_path: Path) -> None:
    a, b = TraceStore(tmp_path, "x"), TraceStore(tmp_path, "x")
    assert a.claim((0.0, 0.3, 5.0), "hold=0")
    assert not b.claim((0.0, 0.3, 5.0), "hold=0")
    assert not a.claim((0.0, 0.3, 5.0), "hold=0")
    assert b.claim((0.0, 0.3, 5.0), "hold=1")


def test_campaign_people_sharing_a_trace_directory_get_the_rows_of_people_who_do_not(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    space = ActionSpace(betas=(math.pi / 2, 5 * math.pi / 6), distances=(0.30,), durations=(5.0,))
    (cell,) = cross(study_spec(["ucb1-tuned"], 2, 4, 7, space=space))

    def person(index: int, trace_dir: str | None) -> object:
        monkeypatch.setattr(execute, "_ROBOTS", {})  # a fresh worker process
        monkeypatch.setattr(execute, "_ENERGIES", {})
        return execute.run_campaign_person(cell, 7, index, trace_dir)

    alone = [person(i, None) for i in range(2)]
    shared = [person(i, str(tmp_path)) for i in range(2)]
    assert shared == alone
    assert any(tmp_path.iterdir())
    assert person(0, str(tmp_path / "elsewhere")) == alone[0]  # not seen: shares nothing
    (robot,) = execute._ROBOTS.values()
    assert robot.shared is None


def test_robots_computing_arm_energies_together_divide_the_arms(tmp_path: Path) -> None:
    space = ActionSpace(betas=(math.pi / 2, 5 * math.pi / 6), distances=(0.30,), durations=(5.0,))
    alone = SimRobotBackend(SceneConfig())
    alone.reuse = False
    expected = alone.arm_energies(list(space))
    first, second = _shared_robot(tmp_path), _shared_robot(tmp_path)
    assert first.shared is not None and second.shared is not None
    # The second has claimed arm 1 and run it, as if it had started from the other end.
    assert second.shared.claim((5 * math.pi / 6, 0.30, 5.0), "hold=0")
    second.run(space.action(1), 5.0)
    assert first.arm_energies(list(space)) == expected
    assert first.shared.loaded == 1 and first.shared.saved == 2  # arm 0 and its approach
    assert first.steps_simulated == alone.steps_simulated // 2
    assert second.arm_energies(list(space)) == expected
    assert second.steps_simulated == alone.steps_simulated // 2
