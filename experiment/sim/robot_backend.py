"""`SimRobotBackend`: the simulated Panda executing handover trajectories at 1 kHz.

One trial, times in s since the robot's start (t_R0 = 0):

    [0, Δt]            approach: the robot starts at A holding the mug and moves lift-then-C
                       (two overlapping minimum-jerk submovements, `trajectory.via_trajectory`);
    [Δt, t_release]    hold at C until the person's hand closes on the handle;
    t_release          the gripper lets go: the mug's mass leaves the arm;
    [t_release, t_end] return over Δt: up to the retreat pose above C, then home
                       (t_end = t_release + Δt). The return takes as long as the approach: the
                       paper's participants reacted to slow returns, so its speed is part of the
                       arm's character, and its energy counts.

How the hand holds the mug (the grasp yaw, chosen per arm to keep joint 7's travel over the
cycle home → A → C → home smallest) and the waypoints come from `experiment.sim.ik`.

The arm is driven by joint impedance with gravity compensation (`controller`), realised by
MuJoCo actuators, so each segment is one open-loop `mujoco.rollout` over a precomputed
command array: the whole 1 kHz loop runs in C. The model is robot-only (Panda, the mug as a
payload in the hand, table; no person, no contacts).

What is simulated once and reused
---------------------------------
A segment is reused only where it starts from a bit-identical physics state with the same
commands, so a reused trace equals (``np.array_equal``) one computed from scratch:

* the approach of each arm: it always starts from the same settled state at the arm's grasp;
* the hold at C: it does not depend on when the person will grasp; the cached hold grows as
  longer holds are asked for, each piece carrying on the constraint solver's warm start (a
  rollout starts it at zero), so the hold is the same however it was grown;
* the return, per arm and per hold length in physics steps: the hold's end state, and so the
  whole return, is fixed by those two; and with it the whole trace of the trial (`run` hands
  the same read-only `RobotTrace` to every trial of that arm and hold). The synthetic person
  often reaches C before the robot and then takes a fixed time to close the hand, so many
  trials of an arm share a hold length (measured: 198 distinct (arm, hold) pairs over the
  612 robot runs of a 12 × 50 study in one process, the 12 energy runs included); the most
  recent `RETURN_CACHE_SIZE` traces are kept;
* with a `shared` `experiment.sim.trace_store.TraceStore`, the trace of an (arm, hold) is read
  from the store if another process (or this one, after its memory let it go) has written it,
  and written there once simulated: its sensor rows bit for bit, so it is the same trace.

Energy (Eqs. 8–9) and torque
----------------------------
The torque of Eq. 8 is the joint torque the impedance controller commands **on top of the
robot's own gravity model**, τ = K(q_d − q) + D(q̇_d − q̇) (`controller`), i.e. what a Franka
torque controller sends as libfranka's ``tau_J_d`` while the robot adds g(q) itself. The gravity
model includes the links, the hand and the held mug's load (as a Franka does with its load
set); after the release the mug is massless in the model. It is recorded at every physics step
(``RobotTrace.tau``) with the joint velocities, and E = ∫ Σ_j |τ_j q̇_j| dt. The joints have
Gaz et al.'s dry friction (`panda.FRICTION_PHI1`), so τ is the inertial effort plus the friction
it overcomes. Were gravity in τ, gravity work along the path would swamp the speed dependence
(Δt = 5 s and 8 s then differ by under 0.5 %) that the paper's Sec. II-C means energy to see.
"""

from __future__ import annotations

import functools
import hashlib
import os
import time
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Literal

import mujoco
import numpy as np
from mujoco import rollout
from numpy.typing import NDArray

from experiment import validation as v
from experiment.actions import Action
from experiment.metrics.energy import energy as trial_energy
from experiment.quaternions import axis_quat, quat_multiply
from experiment.sim.controller import ImpedanceGains, actuator_command
from experiment.sim.ik import HandoverIK, Waypoints, describe_action
from experiment.sim.interfaces import RobotTrace
from experiment.sim.panda import DQ_MAX, N_JOINTS
from experiment.sim.scene import MUG_MASS, TIMESTEP, MugGrasp, build_robot_model
from experiment.sim.scene_config import SceneConfig
from experiment.sim.trace_store import TraceStore
from experiment.sim.trajectory import JointTrajectory, via_trajectory

Array = NDArray[np.float64]

_STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS
# Sensor layout of the robot model (scene.robot_model_spec).
_Q, _QD, _TAU = slice(0, 7), slice(7, 14), slice(14, 21)
_MUG_POS, _MUG_QUAT = slice(21, 24), slice(24, 28)

ROBOT_MODELS = ("builtin", "menagerie")  # the robot_model choices of SimRobotBackend
MAX_HOLD = 60.0  # s, the longest the robot waits at C for the person
HOLD_CHUNK = 0.25  # s, the cached hold at C grows by at least this much at a time
RETURN_CACHE_SIZE = 48  # traces kept for reuse (each ~2–4 MB)
SHARED_WAIT = 20.0  # s, the longest `arm_energies` waits for other processes' claimed runs


@dataclass(frozen=True)
class ActionPlan:
    """Everything about one action that does not depend on the person.

    Attributes:
        action: the arm.
        waypoints: IK configurations (grasp at A, lift, handover, retreat, home), rad.
        approach: desired joint trajectory over [0, Δt], lift then C.
    """

    action: Action
    waypoints: Waypoints
    approach: JointTrajectory

    def return_path(
        self, t_release: float, windows: tuple[tuple[float, float], ...]
    ) -> JointTrajectory:
        """Desired joint trajectory from the handover pose at `t_release` (s) back home over Δt."""
        w = self.waypoints
        return via_trajectory(
            [w.handover, w.retreat, w.home], t_release, self.action.duration, windows
        )


@dataclass(frozen=True)
class _Segment:
    sensors: Array  # (N, nsensordata) at t0, t0 + dt, ..., t0 + (N − 1) dt
    final_state: Array  # full physics state at t0 + N dt


def _key(action: Action) -> tuple[float, float, float]:
    return (float(action.beta), float(action.distance), float(action.duration))


class SimRobotBackend:
    """The simulated Panda (implements `experiment.sim.interfaces.RobotBackend`).

    Args:
        scene: the scene configuration.
        gains: joint impedance gains (Franka's example gains if None).
        mug_mass: the held mug's mass, kg.
        ik_margin: every waypoint keeps each joint this far inside its limits, rad.
        retreat_height: how far the hand rises above C after letting go, m.
        approach_windows: (start, end) fractions of Δt of the lift and of the move to C.
        return_windows: (start, end) fractions of Δt of the retreat and of the move home.
        settle_time: how long the arm settles at A under the mug's weight before t = 0, s.
        robot_model: "builtin" (the Panda generated in `experiment.sim.panda`, offline) or
            "menagerie" (the MuJoCo Menagerie Panda adapted by `experiment.sim.menagerie_robot`;
            same joints, actuators and sensors, so everything below runs unchanged).
        menagerie_root: a mujoco_menagerie checkout for "menagerie" (default
            ``$MENAGERIE_ROOT``, else the ``mujoco-menagerie`` package).

    Raises:
        ValueError: a bad argument (named), or a Menagerie model that does not fit the Panda.
        MenagerieUnavailableError: "menagerie" is asked for but cannot be loaded (names the fix).
    """

    def __init__(
        self,
        scene: SceneConfig,
        *,
        gains: ImpedanceGains | None = None,
        mug_mass: float = MUG_MASS,
        ik_margin: float = 0.05,
        retreat_height: float = 0.08,
        approach_windows: tuple[tuple[float, float], ...] = ((0.0, 0.35), (0.2, 1.0)),
        return_windows: tuple[tuple[float, float], ...] = ((0.0, 0.3), (0.15, 1.0)),
        settle_time: float = 1.0,
        robot_model: Literal["builtin", "menagerie"] = "builtin",
        menagerie_root: str | os.PathLike[str] | None = None,
    ) -> None:
        if not isinstance(scene, SceneConfig):
            raise ValueError("scene: expected a SceneConfig")
        self.scene = scene
        self.gains = gains if gains is not None else ImpedanceGains.franka()
        if not isinstance(self.gains, ImpedanceGains):
            raise ValueError("gains: expected ImpedanceGains")
        self.mug_mass = v.nonnegative_scalar("mug_mass", mug_mass)
        self.grasp = MugGrasp.for_scene(scene)
        self.ik = HandoverIK(
            scene,
            self.grasp,
            margin=ik_margin,
            retreat_height=retreat_height,
        )
        self._ik_params = (float(ik_margin), float(retreat_height))
        self.approach_windows = _check_windows("approach_windows", approach_windows)
        self.return_windows = _check_windows("return_windows", return_windows)
        self.settle_time = v.nonnegative_scalar("settle_time", settle_time)
        self.timestep = TIMESTEP
        if robot_model not in ROBOT_MODELS:
            raise ValueError(f"robot_model: expected one of {ROBOT_MODELS}, got {robot_model!r}")
        self.robot_model = robot_model
        if robot_model == "menagerie":
            from experiment.sim.menagerie_robot import build_menagerie_robot_model

            build = functools.partial(build_menagerie_robot_model, root=menagerie_root)
        else:
            build = build_robot_model
        self.model_held = build(
            scene, self.grasp, gains=self.gains, mug_mass=self.mug_mass, holding=True
        )
        self.model_released = build(
            scene, self.grasp, gains=self.gains, mug_mass=self.mug_mass, holding=False
        )
        self._data = mujoco.MjData(self.model_held)
        self._nstate = mujoco.mj_stateSize(self.model_held, _STATE)
        self._plans: dict[tuple[float, float, float], ActionPlan] = {}
        self._approach: dict[tuple[float, float, float], _Segment] = {}
        self._hold: dict[tuple[float, float, float], tuple[Array, Array, Array]] = {}
        self._return_cmd: dict[tuple[float, float, float], Array] = {}
        self._traces: dict[tuple[tuple[float, float, float], int], RobotTrace] = {}
        self._start_states: dict[bytes, Array] = {}
        self.steps_simulated = 0
        self.reuse = True  # reuse returns and traces (False: simulate every return afresh)
        self._fingerprint: str | None = None
        self.shared: TraceStore | None = None
        """Traces shared with other processes (read before simulating, written after), or
        None; used only with `reuse`. Its namespace must include `physics_fingerprint()`."""

    def physics_fingerprint(self) -> str:
        """A hash (hex) of everything of this backend that decides a trace: both MuJoCo models
        (robot, gains, mug mass, scene), the IK settings, the windows, the settle time, the
        time step and the MuJoCo version. (The code itself is not in it: a `TraceStore`'s
        namespace adds the code version.) Computed once: none of these changes."""
        if self._fingerprint is not None:
            return self._fingerprint
        h = hashlib.sha256()
        for model in (self.model_held, self.model_released):
            buf = np.zeros(mujoco.mj_sizeModel(model), dtype=np.uint8)
            mujoco.mj_saveModel(model, None, buf)
            h.update(buf.tobytes())
        settings = (
            self.robot_model,
            self.scene,
            self.gains,
            self.mug_mass,
            self._ik_params,
            self.approach_windows,
            self.return_windows,
            self.settle_time,
            TIMESTEP,
            mujoco.__version__,
        )
        h.update(repr(settings).encode("utf-8"))
        self._fingerprint = h.hexdigest()
        return self._fingerprint

    # --- set-up ------------------------------------------------------------------------------

    def plan(self, action: Action) -> ActionPlan:
        """IK waypoints and the approach trajectory for `action` (cached).

        Raises:
            ValueError: naming the arm (index and parameters) if its handover pose is out of
                reach, or its desired joint speeds exceed the Panda's limits.
        """
        if not isinstance(action, Action):
            raise ValueError(f"action: expected an Action, got {type(action).__name__}")
        key = _key(action)
        cached = self._plans.get(key)
        if cached is not None:
            return cached
        wp = self.ik.waypoints(action)
        approach = via_trajectory(
            [wp.grasp, wp.lift, wp.handover], 0.0, action.duration, self.approach_windows
        )
        plan = ActionPlan(action, wp, approach)
        for name, traj in (
            ("approach", approach),
            ("return", plan.return_path(0.0, self.return_windows)),
        ):
            t = np.arange(0.0, traj.end_time + 0.5 * TIMESTEP, 10 * TIMESTEP)
            _, qd, _ = traj.sample(t)
            ratio = np.max(np.abs(qd), axis=0) / np.asarray(DQ_MAX)
            if np.any(ratio > 1.0):
                j = int(np.argmax(ratio))
                raise ValueError(
                    f"actions: {describe_action(action)}: the {name} needs joint {j + 1} at "
                    f"{ratio[j] * DQ_MAX[j]:.2f} rad/s, above its limit {DQ_MAX[j]} rad/s"
                )
        self._plans[key] = plan
        return plan

    def prepare(self, actions: Iterable[Action]) -> None:
        """Plan every action and simulate its approach once (set-up; raises as `plan`)."""
        for action in actions:
            self._approach_segment(self.plan(action))

    # --- running -----------------------------------------------------------------------------

    def run(self, action: Action, release_time: float) -> RobotTrace:
        """The whole robot motion of one trial, releasing the mug at `release_time` (s).

        `release_time` must not come before the arrival at C (Δt) and is rounded to the 1 ms
        physics grid; the trace reports the time actually used.
        """
        plan = self.plan(action)
        dt_app = float(action.duration)
        t_rel = v.finite_scalar("release_time", release_time)
        if t_rel < dt_app - 1e-9:
            raise ValueError(
                f"release_time: {t_rel} s is before the arrival at C (Δt = {dt_app} s)"
            )
        if t_rel > dt_app + MAX_HOLD:
            raise ValueError(
                f"release_time: must be within {MAX_HOLD} s of the arrival, got {t_rel}"
            )
        n_hold = round((t_rel - dt_app) / TIMESTEP)
        key = (_key(action), n_hold)
        cached = self._traces.get(key) if self.reuse else None
        if cached is not None:
            self._traces[key] = self._traces.pop(key)  # now the most recent
            return cached
        n_app = round(dt_app / TIMESTEP)  # the approach's steps, as `_approach_segment`'s
        n_ret = n_app + 1  # the return's steps (`_return_commands`)
        shared = self.shared if self.reuse else None
        part = f"hold={n_hold}"
        # Stored: a run released on arrival whole (the arm energies, which processes divide);
        # a held trial only its return (under half the rows: writing is most of what sharing
        # costs), as the approach is shared on its own and the hold is this process's, grown
        # as it needs it (bit-identical however grown).
        name, first = ("sensors", 0) if n_hold == 0 else ("return", n_app + n_hold)
        shapes = {name: (n_app + n_hold + n_ret - first, self.model_held.nsensordata)}
        stored = None if shared is None else shared.load(key[0], part, shapes)
        if stored is not None and n_hold == 0:
            sensors = stored["sensors"]
        else:
            returned = None if stored is None else stored["return"]
            sensors = self._simulate(plan, self._approach_segment(plan), n_hold, returned)
            if shared is not None and stored is None:
                shared.save(key[0], part, {name: sensors[first:]})
        trace = self._trace(plan, sensors, n_app, n_hold)
        if self.reuse:
            if len(self._traces) >= RETURN_CACHE_SIZE:
                del self._traces[next(iter(self._traces))]  # the oldest
            self._traces[key] = trace
        return trace

    def _simulate(
        self, plan: ActionPlan, approach: _Segment, n_hold: int, returned: Array | None = None
    ) -> Array:
        """The sensor rows of `plan` released after a hold of `n_hold` steps at C: the
        approach, the hold and the return, simulated or reused (the return's rows
        `returned`, when another process stored them)."""
        n_ret = round(float(plan.action.duration) / TIMESTEP)
        parts = [approach.sensors]
        state = approach.final_state
        if n_hold > 0:
            hold_sensors, hold_states = self._hold_segment(plan, n_hold)
            parts.append(hold_sensors[:n_hold])
            state = hold_states[n_hold - 1]
        if returned is None:
            returned = self._return_segment(plan, n_hold, state, n_ret)
        parts.append(returned)
        return np.concatenate(parts, axis=0)

    def _trace(self, plan: ActionPlan, sensors: Array, n_app: int, n_hold: int) -> RobotTrace:
        """The trace of the sensor rows `sensors` of `plan` (an approach of `n_app` steps, a
        hold of `n_hold`, then the return), with the mug's pose in the hand. Its arrays are
        read-only: a reused trace is handed to every trial that asks for it."""
        t_arrive = n_app * TIMESTEP
        t_release = (n_app + n_hold) * TIMESTEP
        n = sensors.shape[0]
        t = TIMESTEP * np.arange(n)
        i_rel = n_app + n_hold
        # After the release the mug is in the person's hand, which this model does not hold:
        # keep it where it was let go (the person's trace carries it on). The model's mug frame
        # is the reference mounting; the mug is held turned by the grasp yaw about its own axis
        # (experiment.sim.ik). The product is row by row, so it is taken up to the release only.
        mug_pos = sensors[:, _MUG_POS].copy()
        mug_pos[i_rel:] = mug_pos[i_rel]
        mug_quat = np.empty((n, 4))
        mug_quat[: i_rel + 1] = quat_multiply(
            sensors[: i_rel + 1, _MUG_QUAT], axis_quat("z", plan.waypoints.grasp_yaw)
        )
        mug_quat[i_rel + 1 :] = mug_quat[i_rel]
        for arr in (sensors, t, mug_pos, mug_quat):
            arr.flags.writeable = False
        return RobotTrace(
            t=t,
            q=sensors[:, _Q],
            qd=sensors[:, _QD],
            tau=sensors[:, _TAU],
            mug_pos=mug_pos,
            mug_quat=mug_quat,
            t_arrive=t_arrive,
            t_release=t_release,
            t_end=float(t[-1]),
        )

    def desired(self, action: Action, trace: RobotTrace) -> tuple[Array, Array]:
        """Desired joint positions and velocities (rad, rad/s) at the trace's sample times."""
        plan = self.plan(action)
        t = np.asarray(trace.t)
        q_a, qd_a, _ = plan.approach.sample(t)
        q_r, qd_r, _ = plan.return_path(trace.t_release, self.return_windows).sample(t)
        after = (t >= trace.t_release - 0.5 * TIMESTEP)[:, None]
        return np.where(after, q_r, q_a), np.where(after, qd_r, qd_a)

    @staticmethod
    def energy(trace: RobotTrace) -> float:
        """E = ∫ Σ_j |τ_j q̇_j| dt over the whole trace (Eqs. 8–9), J."""
        return trial_energy(trace.t, trace.tau, trace.qd)

    def arm_energies(self, actions: list[Action]) -> list[float]:
        """The energy (J, Eqs. 8–9) of one run of every action, released on arrival at C.

        In the order given; raises as `plan` for an arm the robot cannot play. With a `shared`
        store, processes that ask at the same time divide the arms: each simulates the arms it
        claims first and reads the others' runs from the store (waiting for them up to
        `SHARED_WAIT` s, else simulating them too); the energies are the same either way.
        """
        acts = list(actions)
        for a in acts:
            self.plan(a)
        shared = self.shared if self.reuse else None
        if shared is not None:
            waiting = []
            for a in acts:
                if (_key(a), 0) in self._traces or shared.path(_key(a), "hold=0").exists():
                    continue  # run already: `run` hands it out or reads it below
                if shared.claim(_key(a), "hold=0"):
                    self.run(a, float(a.duration))  # simulated and saved
                else:
                    waiting.append(shared.path(_key(a), "hold=0"))
            deadline = time.monotonic() + SHARED_WAIT
            for path in waiting:
                while not path.exists() and time.monotonic() < deadline:
                    time.sleep(0.005)
        return [self.energy(self.run(a, float(a.duration))) for a in acts]

    def calibrate_e_max(self, actions: list[Action]) -> float:
        """E_max (J): the largest of `arm_energies` (every action released on arrival)."""
        acts = list(actions)
        if not acts:
            raise ValueError("actions: needs at least one action")
        return max(self.arm_energies(acts))

    # --- internals ---------------------------------------------------------------------------

    def _rollout(self, model: mujoco.MjModel, state: Array, controls: Array) -> _Segment:
        sensors, states = self._rollout_states(model, state, controls)
        return _Segment(sensors, states[-1].copy())

    def _rollout_states(
        self, model: mujoco.MjModel, state: Array, controls: Array
    ) -> tuple[Array, Array]:
        """One open-loop rollout: sensors before each step and the state after it."""
        sensors, states = self._rollout_raw(model, state, controls, keep_states=True)
        assert states is not None
        return sensors, states

    def _rollout_raw(
        self,
        model: mujoco.MjModel,
        state: Array,
        controls: Array,
        *,
        keep_states: bool,
        warmstart: Array | None = None,
    ) -> tuple[Array, Array | None]:
        """One rollout from `state`. The constraint solver's warm start is zero at its first
        step unless `warmstart` (qacc, (nv,)) is given; after it, `self._data.qacc_warmstart`
        holds the warm start of the step that would follow, so a rollout continued with it is
        bit-identical to one longer rollout."""
        n = controls.shape[0]
        ctrl = np.ascontiguousarray(controls, dtype=np.float64).reshape(1, n, N_JOINTS)
        states = np.empty((1, n, self._nstate)) if keep_states else None
        sensors = np.empty((1, n, model.nsensordata))
        rollout.rollout(
            [model],
            [self._data],
            state.reshape(1, -1),
            ctrl,
            nstep=n,
            state=states,
            sensordata=sensors,
            initial_warmstart=None if warmstart is None else warmstart.reshape(1, -1),
            skip_checks=True,
        )
        self.steps_simulated += n
        return sensors[0], None if states is None else states[0]

    def _initial_state(self, q_a: Array) -> Array:
        """The arm at rest at the grasp pose `q_a`, settled under the mug's weight, at t = 0."""
        key = np.asarray(q_a, dtype=np.float64).tobytes()
        start = self._start_states.get(key)
        if start is None:
            data = self._data
            mujoco.mj_resetData(self.model_held, data)
            data.qpos[:] = q_a
            mujoco.mj_forward(self.model_held, data)
            state = np.empty(self._nstate)
            mujoco.mj_getState(self.model_held, data, state, _STATE)
            n = round(self.settle_time / TIMESTEP)
            if n > 0:
                state = self._rollout(
                    self.model_held, state, np.broadcast_to(q_a, (n, N_JOINTS))
                ).final_state
            state[0] = 0.0  # the state's time entry: the approach starts at t = 0
            start = self._start_states[key] = state
        return start

    def _hold_segment(self, plan: ActionPlan, n_hold: int) -> tuple[Array, Array]:
        """At least `n_hold` steps of holding at C after the approach: sensors (≥ n, ns) from
        t = Δt on, and the state after each step (≥ n, nstate). The hold does not depend on
        when the person grasps, so it is simulated once per action and extended on demand;
        each extension carries on the solver's warm start, so the cached hold is bit-identical
        to one rollout of its whole length, however it was grown."""
        key = _key(plan.action)
        cached = self._hold.get(key)
        have = 0 if cached is None else cached[0].shape[0]
        if cached is None or have < n_hold:
            more = max(n_hold - have, round(HOLD_CHUNK / TIMESTEP))
            if cached is None:
                start, warm = self._approach_segment(plan).final_state, None
            else:
                start, warm = cached[1][-1], cached[2]
            u = np.broadcast_to(plan.waypoints.handover, (more, N_JOINTS))
            sensors, states = self._rollout_raw(
                self.model_held, start, u, keep_states=True, warmstart=warm
            )
            assert states is not None
            warm_end = self._data.qacc_warmstart.copy()
            if cached is not None:
                sensors = np.concatenate([cached[0], sensors])
                states = np.concatenate([cached[1], states])
            cached = (sensors, states, warm_end)
            self._hold[key] = cached
        return cached[0], cached[1]

    def _return_commands(self, plan: ActionPlan, n_ret: int) -> Array:
        """Actuator commands of the return at t_release + k·dt, k = 0..n_ret (the last one
        lands home). The return is the same motion whenever it starts, so it is cached."""
        key = _key(plan.action)
        cmd = self._return_cmd.get(key)
        if cmd is None:
            t = TIMESTEP * np.arange(n_ret + 1)
            q_d, qd_d, _ = plan.return_path(0.0, self.return_windows).sample(t)
            cmd = actuator_command(q_d, qd_d, self.gains)
            self._return_cmd[key] = cmd
        return cmd

    def _return_segment(self, plan: ActionPlan, n_hold: int, state: Array, n_ret: int) -> Array:
        """Sensors of the return from `state`, the end of a hold of `n_hold` steps. (A return
        is reused with the whole trace of its (arm, hold), see `run`.)"""
        sensors, _ = self._rollout_raw(
            self.model_released, state, self._return_commands(plan, n_ret), keep_states=False
        )
        return sensors

    def _approach_segment(self, plan: ActionPlan) -> _Segment:
        """The approach of `plan` from the settled start: simulated once, or read from the
        `shared` store (its sensor rows and final state, bit for bit)."""
        key = _key(plan.action)
        seg = self._approach.get(key)
        if seg is None:
            n = round(plan.action.duration / TIMESTEP)
            shared = self.shared if self.reuse else None
            shapes = {"sensors": (n, self.model_held.nsensordata), "final_state": (self._nstate,)}
            stored = None if shared is None else shared.load(key, "approach", shapes)
            if stored is not None:
                seg = _Segment(stored["sensors"], stored["final_state"])
            else:
                t = TIMESTEP * np.arange(n)
                q_d, qd_d, _ = plan.approach.sample(t)
                seg = self._rollout(
                    self.model_held,
                    self._initial_state(plan.waypoints.grasp),
                    actuator_command(q_d, qd_d, self.gains),
                )
                if shared is not None:
                    shared.save(
                        key, "approach", {"sensors": seg.sensors, "final_state": seg.final_state}
                    )
            self._approach[key] = seg
        return seg


def _check_windows(
    name: str, windows: tuple[tuple[float, float], ...]
) -> tuple[tuple[float, float], ...]:
    """The two (start, end) windows as floats, checked."""
    if len(windows) != 2:
        raise ValueError(f"{name}: expected two (start, end) windows")
    out: list[tuple[float, float]] = []
    for i, w in enumerate(windows):
        if len(w) != 2:
            raise ValueError(f"{name}[{i}]: expected (start, end) fractions")
        a = v.unit_interval(f"{name}[{i}][0]", w[0])
        b = v.unit_interval(f"{name}[{i}][1]", w[1])
        if not a < b:
            raise ValueError(f"{name}[{i}]: start {a} must be < end {b}")
        out.append((a, b))
    if out[0][0] != 0.0 or out[1][1] != 1.0:
        raise ValueError(f"{name}: the first window must open at 0 and the last close at 1")
    return tuple(out)
