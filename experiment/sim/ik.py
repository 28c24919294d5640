"""Inverse kinematics for the handover waypoints with mink (solver "daqp").

The IK drives the **mug frame** (site ``mug_frame`` of the robot model: origin at the held mug's
centre, z up along its axis, x towards the handle; see `experiment.sim.scene`) to a target pose
with the mug upright, which makes every waypoint a top grasp with the gripper pointing down.

Waypoints (world frame, m and rad; DESIGN §3–4):
    grasp     the mug standing at A (centre at A + h/2 up), handle yawed to `handle_yaw_at_a`;
              the same for every action, the trajectory's fixed starting point (paper Sec. IV-B);
    lift      `scene.lift_height` straight above the grasp;
    handover  mug centre at C (``handover_geometry(...).mug_centre``), handle along
              ``handle_direction`` (yaw atan2(u_y, u_x) = π/2 − β): β is carried mostly by joint 7;
    retreat   `retreat_height` straight above the handover pose (the hand lets go and moves up
              before turning home, clear of the mug in the person's hand);
    home      `scene.home_q`.

Each solve starts from a fixed seed (home, then the previous waypoint), so solutions are
deterministic; the solver keeps every joint `margin` rad inside its limits, and a target that
cannot be met within tolerance is reported as unreachable.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mink
import mujoco
import numpy as np
from numpy.typing import NDArray

from experiment import validation as v
from experiment.actions import Action
from experiment.sim.interfaces import handover_geometry
from experiment.sim.panda import N_JOINTS, limit_margin
from experiment.sim.scene import MUG_SITE, MugGrasp, build_robot_model
from experiment.sim.scene_config import SceneConfig

Array = NDArray[np.float64]

SOLVER = "daqp"


def yaw_matrix(yaw: float) -> Array:
    """Rotation by `yaw` rad about the world z axis."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_angle(r_a: Array, r_b: Array) -> float:
    """The angle (rad) of the rotation taking frame a to frame b."""
    c = 0.5 * (float(np.trace(r_a.T @ r_b)) - 1.0)
    return math.acos(max(-1.0, min(1.0, c)))


@dataclass(frozen=True)
class IKSolution:
    """One IK result: joint angles (rad), residual errors (m, rad) and iterations used."""

    q: Array
    position_error: float
    orientation_error: float
    iterations: int
    limit_margin: float


@dataclass(frozen=True)
class Waypoints:
    """Joint configurations (7,) rad for one (β, d): see the module docstring."""

    grasp: Array
    lift: Array
    handover: Array
    retreat: Array
    home: Array


def describe_action(action: Action) -> str:
    """'arm i (β = …°, d = … m, Δt = … s)', for error messages."""
    return (
        f"arm {action.index} (β = {math.degrees(action.beta):.1f}°, d = {action.distance:.3f} m, "
        f"Δt = {action.duration:.2f} s)"
    )


class HandoverIK:
    """Solves and caches the handover waypoints for a scene.

    Args:
        scene: where A, C and home are.
        grasp: how the hand holds the mug.
        handle_yaw_at_a: world yaw of the handle of the mug standing at A, rad (0: the handle
            points along +x, at the person, i.e. the β = π/2 direction).
        margin: every joint stays at least this far inside its limits, rad.
        retreat_height: how far the hand rises above C after the release, m.
        position_tolerance: largest accepted mug-centre error, m.
        orientation_tolerance: largest accepted mug orientation error, rad.
        max_iterations: IK iterations per waypoint.
    """

    def __init__(
        self,
        scene: SceneConfig,
        grasp: MugGrasp,
        *,
        handle_yaw_at_a: float = 0.0,
        margin: float = 0.05,
        retreat_height: float = 0.08,
        position_tolerance: float = 1e-3,
        orientation_tolerance: float = math.radians(0.5),
        max_iterations: int = 200,
    ) -> None:
        self.scene = scene
        self.grasp = grasp
        self.handle_yaw_at_a = v.finite_scalar("handle_yaw_at_a", handle_yaw_at_a)
        self.margin = v.nonnegative_scalar("margin", margin)
        self.retreat_height = v.nonnegative_scalar("retreat_height", retreat_height)
        self.position_tolerance = v.positive_scalar("position_tolerance", position_tolerance)
        self.orientation_tolerance = v.positive_scalar(
            "orientation_tolerance", orientation_tolerance
        )
        if isinstance(max_iterations, bool) or not isinstance(max_iterations, int):
            raise ValueError(f"max_iterations: expected an integer, got {max_iterations!r}")
        if max_iterations < 1:
            raise ValueError(f"max_iterations: must be >= 1, got {max_iterations}")
        self.max_iterations = max_iterations
        self.home = v.finite_array("scene.home_q", scene.home_q, shape=(N_JOINTS,))
        if limit_margin(self.home) < 0.0:
            raise ValueError("scene.home_q: outside the Panda's joint limits")
        self.model = build_robot_model(scene, grasp)
        self._data = mujoco.MjData(self.model)
        self._site = self.model.site(MUG_SITE).id
        self._limits = [mink.ConfigurationLimit(self.model, min_distance_from_limits=self.margin)]
        self._posture = mink.PostureTask(self.model, cost=1e-3)
        self._posture.set_target(self.home)
        self._task = mink.FrameTask(
            MUG_SITE, "site", position_cost=1.0, orientation_cost=1.0, lm_damping=1e-3
        )
        self._pair: dict[tuple[float, float], Waypoints] = {}
        self._start: tuple[IKSolution, IKSolution] | None = None
        self.solves = 0

    # --- single solves -----------------------------------------------------------------------

    def mug_pose(self, q: Array) -> tuple[Array, Array]:
        """Mug-frame position (3,) and rotation (3, 3) in the world at joint angles q."""
        self._data.qpos[:] = v.finite_array("q", q, shape=(N_JOINTS,))
        mujoco.mj_kinematics(self.model, self._data)
        return (
            self._data.site_xpos[self._site].copy(),
            self._data.site_xmat[self._site].reshape(3, 3).copy(),
        )

    def solve(self, position: Array, yaw: float, seed: Array) -> IKSolution:
        """Joint angles that put the mug centre at `position` (m) upright with handle yaw `yaw`."""
        p = v.finite_array("position", position, shape=(3,))
        y = v.finite_scalar("yaw", yaw)
        q0 = v.finite_array("seed", seed, shape=(N_JOINTS,))
        rot = yaw_matrix(y)
        self._task.set_target(mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(rot), p))
        config = mink.Configuration(self.model, q0.copy())
        dt = 0.01
        iterations = 0
        pos_err = ori_err = math.inf
        for iterations in range(1, self.max_iterations + 1):  # noqa: B007 (used after the loop)
            vel = mink.solve_ik(
                config, [self._task, self._posture], dt, SOLVER, damping=1e-3, limits=self._limits
            )
            config.integrate_inplace(vel, dt)
            pos, mat = self.mug_pose(config.q)
            pos_err = float(np.linalg.norm(pos - p))
            ori_err = rotation_angle(rot, mat)
            if pos_err < 1e-5 and ori_err < 1e-5:
                break
        self.solves += 1
        q = config.q.copy()
        return IKSolution(q, pos_err, ori_err, iterations, limit_margin(q))

    def _accept(self, sol: IKSolution) -> bool:
        return (
            sol.position_error <= self.position_tolerance
            and sol.orientation_error <= self.orientation_tolerance
            and sol.limit_margin >= self.margin - 1e-6
        )

    def _reason(self, what: str, sol: IKSolution) -> str:
        return (
            f"{what} out of reach: mug centre {1e3 * sol.position_error:.1f} mm and "
            f"{math.degrees(sol.orientation_error):.1f}° off, joint-limit margin "
            f"{sol.limit_margin:.3f} rad (needs {self.margin:.3f})"
        )

    # --- waypoints ---------------------------------------------------------------------------

    def start_solutions(self) -> tuple[IKSolution, IKSolution]:
        """The grasp at A and the lift above it (the same for every action)."""
        if self._start is None:
            a = np.asarray(self.scene.place_a, dtype=np.float64)
            centre = a + np.array([0.0, 0.0, 0.5 * self.scene.mug_height])
            grasp = self.solve(centre, self.handle_yaw_at_a, self.home)
            if not self._accept(grasp):
                raise ValueError("scene.place_a: " + self._reason("the grasp at A is", grasp))
            lift_at = centre + np.array([0.0, 0.0, self.scene.lift_height])
            lift = self.solve(lift_at, self.handle_yaw_at_a, grasp.q)
            if not self._accept(lift):
                raise ValueError("scene.lift_height: " + self._reason("the lift above A is", lift))
            self._start = (grasp, lift)
        return self._start

    def waypoints(self, action: Action) -> Waypoints:
        """All waypoints for `action`, cached per (β, d).

        Raises:
            ValueError: naming the arm, if the handover or retreat pose is out of reach.
        """
        key = (float(action.beta), float(action.distance))
        cached = self._pair.get(key)
        if cached is not None:
            return cached
        grasp, lift = self.start_solutions()
        geo = handover_geometry(self.scene, action)
        u = geo.handle_direction
        yaw = math.atan2(float(u[1]), float(u[0]))
        hand = self.solve(geo.mug_centre, yaw, lift.q)
        if not self._accept(hand):
            raise ValueError(
                f"actions: {describe_action(action)}: "
                + self._reason("the handover pose at C is", hand)
            )
        up = geo.mug_centre + np.array([0.0, 0.0, self.retreat_height])
        retreat = self.solve(up, yaw, hand.q)
        if not self._accept(retreat):
            raise ValueError(
                f"actions: {describe_action(action)}: "
                + self._reason("the retreat above C is", retreat)
            )
        wp = Waypoints(grasp.q, lift.q, hand.q, retreat.q, self.home.copy())
        self._pair[key] = wp
        return wp
