"""Robot joint power and the energy of a trial (paper Eqs. 8–9 and the integral of Eq. 13).

Units: torques N·m, joint velocities rad/s, power W, times s, energy J. Rows are samples, columns
the M robot joints (the paper's M; here J columns).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from experiment import validation as v

Array = NDArray[np.float64]


def joint_power(tau: ArrayLike, qd: ArrayLike) -> Array:
    """Total mechanical power P(t) = Σ_j |τ_j(t) q̇_j(t)| (Eqs. 8 and 9).

    Args:
        tau: (M, J) applied joint torques, N·m.
        qd: (M, J) joint velocities, rad/s, same shape as `tau`.

    Returns:
        (M,) power, W, ≥ 0.
    """
    torque, velocity = _series(tau, qd)
    return _power(torque, velocity)


def energy(t: ArrayLike, tau: ArrayLike, qd: ArrayLike) -> float:
    """E = ∫ P(t) dt over the samples (the integral of Eq. 13), trapezoid rule, J.

    Args:
        t: (M,) sample times, s, strictly increasing, M ≥ 2 (one sample spans no time).
        tau: (M, J) applied joint torques, N·m.
        qd: (M, J) joint velocities, rad/s.

    Returns:
        Energy, J, ≥ 0.
    """
    times = v.timestamps("t", t, min_len=2)
    torque, velocity = _series(tau, qd)
    v.same_length("tau", torque, times.shape[0], "t")
    power = _power(torque, velocity)
    # trapezoid rule: Σ_k (t_{k+1} − t_k) (P_k + P_{k+1}) / 2
    return float(0.5 * np.dot(np.diff(times), power[1:] + power[:-1]))


def _power(torque: Array, velocity: Array) -> Array:
    # Row sums as a product with ones: much faster than .sum(axis=1) for few columns.
    return np.abs(torque * velocity) @ np.ones(torque.shape[1])


def _series(tau: ArrayLike, qd: ArrayLike) -> tuple[Array, Array]:
    torque = v.finite_array("tau", tau, shape=(None, None))
    velocity = v.finite_array("qd", qd, shape=(None, None))
    if velocity.shape != torque.shape:
        raise ValueError(f"qd: has shape {velocity.shape} but tau has {torque.shape}")
    return torque, velocity
