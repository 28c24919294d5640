"""How fast this host steps MuJoCo right now, to print beside a benchmark's figures.

On a shared machine the same code's figures swing with the host's speed: one physics step of
the robot model took from 6.2 to 16 µs within minutes on the 2-core machines cohand is
measured on, and a trial POST's server CPU or ``cohand simulate``'s wall time swing with it.
`mujoco_step_us` times what ``cohand simulate`` mostly does: `mujoco.rollout` of the robot
model holding the mug (`SimRobotBackend.model_held`) at its initial pose, 20,000 steps of 1 ms;
read a figure beside the step time measured before and after it. Not a test.
"""

from __future__ import annotations

import functools
import statistics
import time
from typing import Any


@functools.cache
def _held_model() -> Any:
    """The robot model holding the mug, built once per process (the probe runs twice a run)."""
    from experiment.sim.robot_backend import SimRobotBackend
    from experiment.sim.scene_config import SceneConfig

    return SimRobotBackend(SceneConfig()).model_held


def mujoco_step_us(steps: int = 20_000, repeats: int = 3) -> float:
    """Median over `repeats` rollouts of `steps` physics steps: µs of wall time per step."""
    import mujoco
    import numpy as np
    from mujoco import rollout

    model = _held_model()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    kind = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.empty(mujoco.mj_stateSize(model, kind))
    mujoco.mj_getState(model, data, state, kind)
    control = np.tile(data.qpos[: model.nu], (1, steps, 1))  # hold the initial pose
    sensors = np.empty((1, steps, model.nsensordata))
    states = np.empty((1, steps, state.size))
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        rollout.rollout(
            [model],
            [data],
            state.reshape(1, -1),
            control,
            nstep=steps,
            sensordata=sensors,
            state=states,
            skip_checks=True,
        )
        times.append((time.perf_counter() - t0) / steps * 1e6)
    return statistics.median(times)


def host_line() -> str:
    """One line to print beside figures: this host's MuJoCo step time now."""
    return f"host: {mujoco_step_us():.1f} µs per MuJoCo step of the robot model"


if __name__ == "__main__":
    print(host_line())
