"""Minimum-jerk timing law, joint trajectories and the impedance-law helpers."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from experiment.sim.controller import ImpedanceGains, actuator_command, impedance_torque
from experiment.sim.trajectory import (
    JointTrajectory,
    Submovement,
    min_jerk,
    min_jerk_accel,
    min_jerk_rate,
    via_trajectory,
)


def test_min_jerk_values_by_hand() -> None:
    # s(τ) = 10τ³ − 15τ⁴ + 6τ⁵: s(0) = 0; s(1) = 10 − 15 + 6 = 1;
    # s(½) = 10/8 − 15/16 + 6/32 = 1.25 − 0.9375 + 0.1875 = 0.5.
    np.testing.assert_allclose(min_jerk([0.0, 0.5, 1.0]), [0.0, 0.5, 1.0], atol=1e-15)
    # s(¼) = 10/64 − 15/256 + 6/1024 = 0.15625 − 0.05859375 + 0.005859375 = 0.103515625
    assert float(min_jerk(0.25)) == pytest.approx(0.103515625, abs=1e-15)
    # ds/dτ = 30τ²(1 − τ)²: 0 at both ends, 30 · ¼ · ¼ = 1.875 at τ = ½ (the peak).
    np.testing.assert_allclose(min_jerk_rate([0.0, 0.5, 1.0]), [0.0, 1.875, 0.0], atol=1e-15)
    # d²s/dτ² = 60τ(1 − τ)(1 − 2τ): 0 at 0, ½ and 1.
    np.testing.assert_allclose(min_jerk_accel([0.0, 0.5, 1.0]), [0.0, 0.0, 0.0], atol=1e-15)
    # Outside [0, 1] the progress is clipped: at rest before and after.
    np.testing.assert_allclose(min_jerk([-1.0, 2.0]), [0.0, 1.0])
    np.testing.assert_allclose(min_jerk_rate([-1.0, 2.0]), [0.0, 0.0])


@given(st.floats(0.0, 1.0))
def test_min_jerk_is_symmetric_and_monotone(tau: float) -> None:
    assert float(min_jerk(tau) + min_jerk(1.0 - tau)) == pytest.approx(1.0, abs=1e-12)
    assert float(min_jerk_rate(tau)) >= 0.0
    assert 0.0 <= float(min_jerk(tau)) <= 1.0


@given(st.floats(0.01, 0.99))
def test_min_jerk_derivatives_match_finite_differences(tau: float) -> None:
    h = 1e-6
    rate = (min_jerk(tau + h) - min_jerk(tau - h)) / (2 * h)
    accel = (min_jerk_rate(tau + h) - min_jerk_rate(tau - h)) / (2 * h)
    assert float(min_jerk_rate(tau)) == pytest.approx(float(rate), abs=1e-6)
    assert float(min_jerk_accel(tau)) == pytest.approx(float(accel), abs=1e-5)


def test_single_segment_by_hand() -> None:
    # One joint 0 -> 1 rad over 2 s: at 1 s, q = s(½) = 0.5 rad and q̇ = 1.875 / 2 = 0.9375 rad/s.
    traj = JointTrajectory(np.zeros(1), (Submovement(0.0, 2.0, np.ones(1)),))
    q, qd, qdd = traj.sample([0.0, 1.0, 2.0, 3.0])
    np.testing.assert_allclose(q[:, 0], [0.0, 0.5, 1.0, 1.0], atol=1e-15)
    np.testing.assert_allclose(qd[:, 0], [0.0, 0.9375, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(qdd[:, 0], [0.0, 0.0, 0.0, 0.0], atol=1e-15)
    assert traj.end_time == 2.0 and traj.start_time == 0.0


def test_via_trajectory_blends_through_the_via_point() -> None:
    a, b, c = np.zeros(7), np.full(7, 0.2), np.full(7, -0.3)
    traj = via_trajectory([a, b, c], 1.0, 4.0, ((0.0, 0.4), (0.25, 1.0)))
    q, qd, qdd = traj.sample([1.0, 5.0, 6.0])
    np.testing.assert_allclose(q[0], a)
    np.testing.assert_allclose(q[1], c, atol=1e-15)
    np.testing.assert_allclose(q[2], c, atol=1e-15)
    np.testing.assert_allclose(qd, 0.0, atol=1e-15)
    np.testing.assert_allclose(qdd, 0.0, atol=1e-15)
    np.testing.assert_allclose(traj.q_end, c)
    # In the overlap the motion does not stop: at t = 1 + 0.3·4 = 2.2 s both submovements move.
    _, qd_mid, _ = traj.sample(2.2)
    assert np.all(np.abs(qd_mid) > 0.0)


@settings(max_examples=30, deadline=None)
@given(st.floats(0.0, 1.0), st.floats(0.5, 10.0))
def test_trajectory_velocity_is_the_derivative(frac: float, duration: float) -> None:
    traj = via_trajectory(
        [np.zeros(7), np.linspace(0.1, 0.7, 7), np.linspace(-0.5, 0.5, 7)],
        0.0,
        duration,
        ((0.0, 0.35), (0.2, 1.0)),
    )
    t = frac * duration
    h = 1e-6 * duration
    q_plus, _, _ = traj.sample(t + h)
    q_minus, _, _ = traj.sample(t - h)
    _, qd, _ = traj.sample(t)
    np.testing.assert_allclose(qd[0], (q_plus[0] - q_minus[0]) / (2 * h), atol=1e-5)


def test_trajectory_validation() -> None:
    with pytest.raises(ValueError, match=r"^duration:"):
        Submovement(0.0, 0.0, np.ones(7))
    with pytest.raises(ValueError, match=r"^submovements"):
        JointTrajectory(np.zeros(7), ())
    with pytest.raises(ValueError, match=r"^submovements\[0\]:"):
        JointTrajectory(np.zeros(7), (Submovement(0.0, 1.0, np.ones(6)),))
    with pytest.raises(ValueError, match=r"^points:"):
        via_trajectory([np.zeros(7)], 0.0, 1.0, ())
    with pytest.raises(ValueError, match=r"^windows:"):
        via_trajectory([np.zeros(7), np.ones(7)], 0.0, 1.0, ((0.0, 0.5), (0.5, 1.0)))
    with pytest.raises(ValueError, match=r"^windows\[0\]:"):
        via_trajectory([np.zeros(7), np.ones(7)], 0.0, 1.0, ((0.5, 0.5),))
    with pytest.raises(ValueError, match=r"^windows\[0\]:"):
        via_trajectory([np.zeros(7), np.ones(7)], 0.0, 1.0, ((0.1, 1.0),))
    with pytest.raises(ValueError, match=r"^t:"):
        via_trajectory([np.zeros(7), np.ones(7)], 0.0, 1.0, ((0.0, 1.0),)).sample([np.nan])
    with pytest.raises(ValueError, match=r"^points\[1\]:"):
        via_trajectory([np.zeros(7), np.ones(6)], 0.0, 1.0, ((0.0, 1.0),))


# --- impedance law ---------------------------------------------------------------------------


def test_actuator_command_by_hand() -> None:
    # u = q_d + (D/K) q̇_d: joint 1: 0.1 + (50/600)·0.6 = 0.1 + 0.05 = 0.15;
    # joint 7: −0.2 + (15/50)·1.0 = −0.2 + 0.3 = 0.1.
    gains = ImpedanceGains.franka()
    q_d = np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.0, -0.2])
    qd_d = np.array([0.6, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
    u = actuator_command(q_d, qd_d, gains)[0]
    assert u[0] == pytest.approx(0.15) and u[6] == pytest.approx(0.1)
    # The affine actuator's K u − K q − D q̇ then equals K(q_d − q) + D(q̇_d − q̇) for any q, q̇.
    q, qd = np.full(7, 0.05), np.full(7, -0.1)
    via_actuator = gains.stiffness * (u - q) - gains.damping * qd
    np.testing.assert_allclose(via_actuator, impedance_torque(q, qd, q_d, qd_d, gains)[0])


def test_impedance_torque_by_hand() -> None:
    # Joint 5: K = 250, D = 30; q_d − q = 0.01, q̇_d − q̇ = −0.2, g = 1.5:
    # τ = 250·0.01 + 30·(−0.2) + 1.5 = 2.5 − 6 + 1.5 = −2.0 N·m.
    gains = ImpedanceGains.franka()
    q = np.zeros(7)
    q_d = np.zeros(7)
    q_d[4] = 0.01
    qd = np.zeros(7)
    qd[4] = 0.2
    g = np.zeros(7)
    g[4] = 1.5
    tau = impedance_torque(q, qd, q_d, np.zeros(7), gains, g)[0]
    assert tau[4] == pytest.approx(-2.0)
    np.testing.assert_allclose(np.delete(tau, 4), 0.0)


def test_gains_validation() -> None:
    np.testing.assert_allclose(
        ImpedanceGains.franka().stiffness, [600, 600, 600, 600, 250, 150, 50]
    )
    np.testing.assert_allclose(ImpedanceGains.franka().damping, [50, 50, 50, 50, 30, 25, 15])
    with pytest.raises(ValueError, match=r"^stiffness:"):
        ImpedanceGains(np.zeros(7), np.ones(7))
    with pytest.raises(ValueError, match=r"^damping:"):
        ImpedanceGains(np.ones(7), -np.ones(7))
    with pytest.raises(ValueError, match=r"^stiffness:"):
        ImpedanceGains(np.ones(6), np.ones(7))
    with pytest.raises(ValueError, match=r"^qd_des:"):
        actuator_command(np.zeros((2, 7)), np.zeros((3, 7)), ImpedanceGains.franka())
