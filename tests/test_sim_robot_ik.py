"""Waypoint IK with mink: reachability of the paper's grid, accuracy, determinism, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from experiment.actions import ActionSpace
from experiment.sim.ik import HandoverIK, rotation_angle, yaw_matrix
from experiment.sim.interfaces import handover_geometry
from experiment.sim.panda import limit_margin
from experiment.sim.robot_backend import SimRobotBackend
from experiment.sim.scene import MugGrasp
from experiment.sim.scene_config import SceneConfig

SCENE = SceneConfig()


@pytest.fixture(scope="module")
def ik() -> HandoverIK:
    return HandoverIK(SCENE, MugGrasp.for_scene(SCENE))


def _handle_direction(ik: HandoverIK, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    pos, rot = ik.mug_pose(q)
    return pos, rot[:, 0], rot[:, 2]  # mug x = towards the handle, mug z = its axis


def test_every_paper_arm_is_reachable_with_margin(ik: HandoverIK) -> None:
    for action in ActionSpace.paper():
        wp = ik.waypoints(action)
        geo = handover_geometry(SCENE, action)
        pos, handle, axis = _handle_direction(ik, wp.handover)
        assert np.linalg.norm(pos - geo.mug_centre) < 0.005, action
        angle = math.degrees(math.acos(np.clip(handle @ geo.handle_direction, -1.0, 1.0)))
        assert angle < 3.0, action
        assert axis[2] > math.cos(math.radians(1.0))  # upright: the gripper points down
        for q in (wp.grasp, wp.lift, wp.handover, wp.retreat, wp.home):
            assert limit_margin(q) >= ik.margin - 1e-9, action


def test_beta_is_carried_mostly_by_joint_7(ik: HandoverIK) -> None:
    # β = π/6 and 5π/6 at d = 0.45 differ by 120° of handle yaw; joint 7 turns by most of it.
    space = ActionSpace.paper()
    low = ik.waypoints(space.action(space.index_of(math.pi / 6, 0.45, 5.0))).handover
    high = ik.waypoints(space.action(space.index_of(5 * math.pi / 6, 0.45, 5.0))).handover
    dq = high - low
    assert abs(dq[6]) > 0.5 * math.radians(120.0)
    assert abs(dq[6]) == pytest.approx(np.max(np.abs(dq)))


def test_grasp_at_a_and_lift(ik: HandoverIK) -> None:
    grasp, lift = ik.start_solutions()
    a = np.asarray(SCENE.place_a)
    # The mug stands on the table at A: its centre is h/2 = 0.0475 m above the table top.
    pos, handle, _ = _handle_direction(ik, grasp.q)
    np.testing.assert_allclose(pos, a + [0, 0, 0.0475], atol=1e-4)
    # The handle at A points along +x (handle_yaw_at_a = 0).
    np.testing.assert_allclose(handle, [1.0, 0.0, 0.0], atol=1e-3)
    lifted, _, _ = _handle_direction(ik, lift.q)
    np.testing.assert_allclose(lifted, a + [0, 0, 0.0475 + SCENE.lift_height], atol=1e-4)


def test_waypoints_are_deterministic_and_cached(ik: HandoverIK) -> None:
    action = ActionSpace.paper().action(5)
    first = ik.waypoints(action)
    solves = ik.solves
    assert ik.waypoints(action) is first
    assert ik.solves == solves
    fresh = HandoverIK(SCENE, MugGrasp.for_scene(SCENE)).waypoints(action)
    for name in ("grasp", "lift", "handover", "retreat", "home"):
        np.testing.assert_array_equal(getattr(fresh, name), getattr(first, name))


def test_unreachable_grid_names_the_arm() -> None:
    # d = 0.15 m puts C at x = 1.03 − 0.15 = 0.88 m, z = 0.30. With the hand pointing down the
    # flange is 0.0325 + 0.1034 = 0.136 m above the mug centre, at z = 0.436, and wrist J6 is
    # 0.107 m above the flange and at best a7 = 0.088 m nearer the base: J6 = (0.792, 0, 0.543),
    # √(0.792² + 0.210²) = 0.819 m from the shoulder J2 at z = 0.333. But J2 -> J6 spans at most
    # √(0.316² + 0.0825²) + √(0.384² + 0.0825²) = 0.327 + 0.393 = 0.719 m: out of reach.
    # (d = 1.5 m puts C at x = −0.47 m, behind the base, which the arm reaches by leaning back.)
    space = ActionSpace(betas=(math.pi / 2,), distances=(0.45, 0.15), durations=(5.0,))
    backend = SimRobotBackend(SCENE)
    with pytest.raises(ValueError, match=r"^actions: arm 1 \(β = 90\.0°, d = 0\.150 m"):
        backend.prepare(list(space))


def test_solve_validates_inputs(ik: HandoverIK) -> None:
    with pytest.raises(ValueError, match=r"^position:"):
        ik.solve(np.zeros(2), 0.0, np.asarray(SCENE.home_q))
    with pytest.raises(ValueError, match=r"^seed:"):
        ik.solve(np.zeros(3), 0.0, np.zeros(6))
    with pytest.raises(ValueError, match=r"^yaw:"):
        ik.solve(np.zeros(3), math.nan, np.asarray(SCENE.home_q))
    with pytest.raises(ValueError, match=r"^margin:"):
        HandoverIK(SCENE, MugGrasp.for_scene(SCENE), margin=-0.1)
    with pytest.raises(ValueError, match=r"^max_iterations:"):
        HandoverIK(SCENE, MugGrasp.for_scene(SCENE), max_iterations=0)


def test_rotation_helpers_by_hand() -> None:
    # Rz(30°) against Rz(75°): a 45° turn.
    assert rotation_angle(yaw_matrix(math.radians(30)), yaw_matrix(math.radians(75))) == (
        pytest.approx(math.radians(45))
    )
    np.testing.assert_allclose(
        yaw_matrix(math.pi / 2) @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-15
    )
