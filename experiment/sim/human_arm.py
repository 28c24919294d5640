"""Inverse kinematics of the synthetic person's right arm on its own body (analytic).

Frames and units: the torso frame of `experiment.sim.person_body` (origin at the sternum,
x forward, y to the person's left, z up), metres and radians. Joint order and signs are
`person_body.ARM_JOINTS`: q = (shoulder flexion, shoulder abduction, shoulder internal
rotation, elbow flexion, forearm rotation (+ supination), wrist flexion (+ flexion), wrist
deviation (+ ulnar)). The chain, in the torso frame, is

    R_upper   = Ry(−q1) Rx(−q2) Rz(q3)            (at the shoulder centre S)
    E         = S + R_upper (0, 0, −L_upper)         (elbow centre)
    R_forearm = R_upper Ry(−q4) Rz(−q5)
    W         = E + R_forearm (0, 0, −L_forearm)     (wrist centre)
    R_hand    = R_forearm Rx(q6) Ry(q7)
    P         = W + R_hand (0, 0, −palm_offset)      (palm centre, the grasp site)

which is the person's MuJoCo joint tree, so MuJoCo's forward kinematics of the model equal
`forward`. The hand frame's columns are (radial/thumb axis t, palm normal n, −long axis f).

Why analytic and not mink: the arm is a 7-DoF chain whose three distal axes (forearm rotation,
wrist flexion, wrist deviation) meet at the wrist centre, so a hand pose fixes the wrist centre,
the elbow angle follows from the triangle shoulder–elbow–wrist and the single redundant DoF is the
elbow's swivel about the shoulder–wrist line. Solving it in closed form is exact (the model's
FK reproduces the target to rounding), deterministic, vectorised (a grip search of 2,040 hand
rotations × 22 swivels takes 20–40 ms here; a person's postures for one handover geometry are
computed once and cached) and makes the redundancy an explicit, documented human choice: among
the swivel angles of a natural band and the hand rotations the grip allows, the person takes the
posture whose worst elbow/wrist DoF is furthest from its limits (the comfort of Eq. 6), less small
costs for holding the elbow out and for turning away from the plain grip; a posture with every
joint inside the person's ranges comes before any other.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from experiment import validation as v
from experiment.sim.person_body import ARM_JOINTS, METRIC_DOFS, PersonBody, rot_x, rot_y, rot_z

Array = NDArray[np.float64]

__all__ = [
    "ARM_JOINTS",
    "DEFAULT_SWIVELS",
    "N_ARM",
    "SCORED",
    "ArmFrames",
    "ArmSolution",
    "Candidates",
    "best_index",
    "choose_posture",
    "comfort",
    "forward",
    "hand_frame",
    "inverse",
    "limits_array",
    "metric_angles",
    "pick",
    "rot_x",
    "rot_y",
    "rot_z",
    "solve_candidates",
    "swivel_of",
]

N_ARM = len(ARM_JOINTS)
SCORED = tuple(ARM_JOINTS.index(name) for name in METRIC_DOFS)
"""Indices into q of the DoF the scorer measures (elbow flexion .. wrist deviation)."""

DEFAULT_SWIVELS = tuple(np.radians(np.arange(-30.0, 75.1, 5.0)))
"""Natural elbow swivel band, rad: 0 = elbow as low as it goes, positive = elbow out to the side."""


@dataclass(frozen=True)
class ArmFrames:
    """Forward kinematics of the right arm, torso frame, m; leading axes as the input q."""

    shoulder: Array
    elbow: Array
    wrist: Array
    palm: Array
    hand_rot: Array  # (..., 3, 3) torso from hand


@dataclass(frozen=True)
class ArmSolution:
    """One chosen arm posture for a hand target.

    Attributes:
        q: (7,) joint angles, rad, `ARM_JOINTS` order (clipped to the limits when none fits).
        position_error: distance from the palm (grasp site) to the target after clipping, m.
        within_limits: True when the unclipped solution kept every joint inside its range.
        comfort: worst Eq. 6 comfort ζ over the scored elbow/wrist DoF, in [0, 1].
        candidate: index of the chosen hand rotation among the candidates given.
        swivel: the elbow swivel chosen, rad.
    """

    q: Array
    position_error: float
    within_limits: bool
    comfort: float
    candidate: int
    swivel: float


def forward(body: PersonBody, q: ArrayLike) -> ArmFrames:
    """Shoulder, elbow, wrist and palm positions and the hand's rotation for q (..., 7), rad."""
    _check_body(body)
    qa = v.finite_array("q", q)
    if qa.shape[-1:] != (N_ARM,):
        raise ValueError(f"q: expected a last axis of {N_ARM}, got shape {qa.shape}")
    q1, q2, q3, q4, q5, q6, q7 = np.moveaxis(qa, -1, 0)
    s = np.broadcast_to(body.shoulder("right"), qa.shape[:-1] + (3,))
    r_up = rot_y(-q1) @ rot_x(-q2) @ rot_z(q3)
    elbow = s + r_up[..., :, 2] * -body.upper_arm
    r_fa = r_up @ rot_y(-q4) @ rot_z(-q5)
    wrist = elbow + r_fa[..., :, 2] * -body.forearm
    r_h = r_fa @ rot_x(q6) @ rot_y(q7)
    palm = wrist + r_h[..., :, 2] * -body.palm_offset
    return ArmFrames(shoulder=np.array(s), elbow=elbow, wrist=wrist, palm=palm, hand_rot=r_h)


def inverse(
    body: PersonBody, palm: ArrayLike, hand_rot: ArrayLike, swivel: ArrayLike
) -> tuple[Array, Array]:
    """Closed-form IK: joint angles that put the palm centre at `palm` with `hand_rot`.

    Args:
        body: the person.
        palm: (..., 3) palm-centre targets, torso frame, m.
        hand_rot: (..., 3, 3) torso-from-hand rotations (columns t, n, −f).
        swivel: (...) elbow swivel angles, rad (see `DEFAULT_SWIVELS`).
        The three broadcast against each other.

    Returns:
        q (..., 7) rad, and the wrist-centre shortfall (..., ) m: 0 when the wrist target is
        within reach, else how far the stretched (or folded) arm falls short of it.
    """
    _check_body(body)
    p = v.finite_array("palm", palm)
    r = v.finite_array("hand_rot", hand_rot)
    sw = v.finite_array("swivel", swivel)
    if p.shape[-1:] != (3,):
        raise ValueError(f"palm: expected a last axis of 3, got shape {p.shape}")
    if r.shape[-2:] != (3, 3):
        raise ValueError(f"hand_rot: expected trailing shape (3, 3), got {r.shape}")
    lead = np.broadcast_shapes(p.shape[:-1], r.shape[:-2], sw.shape)
    # Everything up to the swivel depends on the target alone: computed at the targets' own
    # shape (broadcast only against each other), then broadcast against the swivels. Each
    # element is the same arithmetic on the same numbers either way.
    target = np.broadcast_shapes(p.shape[:-1], r.shape[:-2])
    p = np.broadcast_to(p, target + (3,))
    r = np.broadcast_to(r, target + (3, 3))

    lu, lf = body.upper_arm, body.forearm
    s = body.shoulder("right")
    wrist = p + body.palm_offset * r[..., :, 2]
    dvec = wrist - s
    dist = np.linalg.norm(dvec, axis=-1)
    lo, hi = abs(lu - lf) + 1e-9, lu + lf - 1e-9
    reach = np.clip(dist, lo, hi)
    shortfall = np.abs(dist - reach)
    axis = dvec / np.maximum(dist, 1e-12)[..., None]
    wrist_reached = s + axis * reach[..., None]

    cos4 = np.clip((reach**2 - lu**2 - lf**2) / (2.0 * lu * lf), -1.0, 1.0)
    q4 = np.arccos(cos4)
    cos_a = np.clip((lu**2 + reach**2 - lf**2) / (2.0 * lu * reach), -1.0, 1.0)
    sin_a = np.sqrt(1.0 - cos_a**2)
    # Swivel reference: straight down, made perpendicular to the shoulder-wrist axis.
    down = np.array([0.0, 0.0, -1.0])
    e0 = down - (axis @ down)[..., None] * axis
    n0 = np.linalg.norm(e0, axis=-1)
    backward = np.array([-1.0, 0.0, 0.0])
    e0_alt = backward - (axis @ backward)[..., None] * axis
    e0 = np.where((n0 > 1e-6)[..., None], e0, e0_alt)
    e0 = e0 / np.linalg.norm(e0, axis=-1)[..., None]
    e1 = np.cross(axis, e0)
    bend = np.cos(sw)[..., None] * e0 - np.sin(sw)[..., None] * e1
    elbow = s + lu * (cos_a[..., None] * axis + sin_a[..., None] * bend)

    upper = (elbow - s) / lu
    q2 = np.arcsin(np.clip(-upper[..., 1], -1.0, 1.0))
    q1 = np.arctan2(upper[..., 0], -upper[..., 2])
    r12 = rot_y(-q1) @ rot_x(-q2)
    fore = (wrist_reached - elbow) / lf
    fl = np.einsum("...ji,...j->...i", r12, fore)
    q3 = np.where(np.sin(q4) > 1e-6, np.arctan2(fl[..., 1], fl[..., 0]), 0.0)
    r_fa = r12 @ rot_z(q3) @ rot_y(-q4)
    m = np.swapaxes(r_fa, -1, -2) @ r
    q5 = np.arctan2(m[..., 0, 1], m[..., 1, 1])
    q6 = np.arcsin(np.clip(m[..., 2, 1], -1.0, 1.0))
    q7 = np.arctan2(-m[..., 2, 0], m[..., 2, 2])
    q = np.stack([np.broadcast_to(x, lead) for x in (q1, q2, q3, q4, q5, q6, q7)], axis=-1)
    return q, np.array(np.broadcast_to(shortfall, lead))


def swivel_of(body: PersonBody, q: ArrayLike) -> Array:
    """The elbow swivel angle (rad) of postures q (..., 7), as `inverse` defines it."""
    fr = forward(body, q)
    dvec = fr.wrist - fr.shoulder
    axis = dvec / np.linalg.norm(dvec, axis=-1)[..., None]
    down = np.array([0.0, 0.0, -1.0])
    e0 = down - (axis @ down)[..., None] * axis
    e0 = e0 / np.linalg.norm(e0, axis=-1)[..., None]
    e1 = np.cross(axis, e0)
    rel = fr.elbow - fr.shoulder
    return np.arctan2(-np.einsum("...i,...i->...", rel, e1), np.einsum("...i,...i->...", rel, e0))


def hand_frame(finger_dir: ArrayLike, thumb_dir: ArrayLike) -> Array:
    """Torso-from-hand rotation for a hand whose fingers point along `finger_dir` with the thumb
    (radial side) towards `thumb_dir`, re-orthogonalised (thumb made perpendicular to fingers).
    Right-hand convention: fingers f = n × t, so the palm normal is n = t × f."""
    f = v.finite_array("finger_dir", finger_dir, shape=(3,))
    t = v.finite_array("thumb_dir", thumb_dir, shape=(3,))
    f = f / _norm("finger_dir", f)
    t = t - float(t @ f) * f
    t = t / _norm("thumb_dir", t)
    n = np.cross(t, f)
    return np.stack([t, n, -f], axis=1)


def comfort(q: ArrayLike, limits: ArrayLike) -> Array:
    """Worst Eq. 6 comfort over the scored elbow/wrist DoF for postures q (..., 7).

    `limits` is (7, 2) rad in `ARM_JOINTS` order. ζ = 2 min(q − lo, hi − q) / (hi − lo) inside a
    range and 0 at or beyond it (Eq. 6), the same value the scorer computes.
    """
    qa = np.asarray(q, dtype=np.float64)
    lim = np.asarray(limits, dtype=np.float64)
    idx = list(SCORED)
    lo, hi = lim[idx, 0], lim[idx, 1]
    x = qa[..., idx]
    z = 2.0 * np.minimum(x - lo, hi - x) / (hi - lo)
    return np.clip(z, 0.0, None).min(axis=-1)


@dataclass(frozen=True)
class Candidates:
    """The best posture for each of K candidate hand rotations (over the swivel candidates).

    Attributes:
        q: (K, 7) rad, unclipped.
        swivel: (K,) rad.
        comfort: (K,) worst scored-DoF comfort of q (Eq. 6).
        score: (K,) comfort less the penalties; −inf where infeasible.
        feasible: (K,) reachable with every joint inside its limits.
        badness: (K,) limit violation (rad, summed) + 10 × reach shortfall (m).
        palm: (K, 3) the palm targets, torso frame, m.
    """

    q: Array
    swivel: Array
    comfort: Array
    score: Array
    feasible: Array
    badness: Array
    palm: Array


def solve_candidates(
    body: PersonBody,
    palm: ArrayLike,
    hand_rots: ArrayLike,
    limits: ArrayLike,
    swivels: ArrayLike = DEFAULT_SWIVELS,
    penalty: ArrayLike | None = None,
    swivel_cost: float = 0.1,
) -> Candidates:
    """Solve every (hand rotation, swivel) pair in closed form and keep each rotation's best.

    Args:
        body: the person.
        palm: (3,) or (K, 3) palm-centre target(s), torso frame, m (one per hand rotation, or
            one for all).
        hand_rots: (K, 3, 3) candidate hand rotations (the grip's freedom).
        limits: (7, 2) joint limits, rad, `ARM_JOINTS` order.
        swivels: (M,) elbow swivel candidates, rad.
        penalty: (K,) comfort given up for each hand rotation (e.g. for turning away from the
            plain grip); None = 0.
        swivel_cost: comfort given up per π/2 rad of |swivel| (holding the elbow out is effort).

    A candidate is feasible when it is reachable with every joint inside its limits; its score is
    `comfort` less the penalties.
    """
    rots = v.finite_array("hand_rots", hand_rots)
    if rots.ndim == 2:
        rots = rots[None]
    if rots.ndim != 3 or rots.shape[1:] != (3, 3):
        raise ValueError(f"hand_rots: expected shape (K, 3, 3), got {rots.shape}")
    k = rots.shape[0]
    pen = np.zeros(k) if penalty is None else v.finite_array("penalty", penalty, shape=(k,))
    p = v.finite_array("palm", palm)
    if p.shape == (3,):
        p = np.broadcast_to(p, (k, 3))
    if p.shape != (k, 3):
        raise ValueError(f"palm: expected shape (3,) or ({k}, 3), got {p.shape}")
    lim = v.finite_array("limits", limits, shape=(N_ARM, 2))
    if np.any(lim[:, 1] <= lim[:, 0]):
        raise ValueError("limits: every max must exceed its min")
    sw = v.finite_array("swivels", swivels, shape=(None,))
    scost = v.nonnegative_scalar("swivel_cost", swivel_cost)

    q, short = inverse(body, p[:, None, :], rots[:, None, :, :], sw[None, :])  # (K, M, ...)
    violation = np.sum(np.maximum(lim[:, 0] - q, 0.0) + np.maximum(q - lim[:, 1], 0.0), axis=-1)
    feasible = (short < 1e-6) & (violation == 0.0)
    com = comfort(q, lim)
    score = com - pen[:, None] - scost * np.abs(sw)[None, :] / (math.pi / 2)
    score = np.where(feasible, score, -np.inf)
    badness = violation + 10.0 * short
    any_ok = feasible.any(axis=1)
    j = np.where(any_ok, np.argmax(score, axis=1), np.argmin(badness, axis=1))
    rows = np.arange(k)
    return Candidates(
        q=q[rows, j],
        swivel=sw[j],
        comfort=com[rows, j],
        score=score[rows, j],
        feasible=any_ok,
        badness=badness[rows, j],
        palm=np.array(p),
    )


def pick(body: PersonBody, cands: Candidates, index: int, limits: ArrayLike) -> ArmSolution:
    """Candidate `index` as the posture taken: clipped to the limits, with its palm error."""
    lim = v.finite_array("limits", limits, shape=(N_ARM, 2))
    i = int(index)
    if not 0 <= i < cands.q.shape[0]:
        raise ValueError(f"index: must lie in [0, {cands.q.shape[0] - 1}], got {index}")
    qi = np.clip(cands.q[i], lim[:, 0], lim[:, 1])
    err = float(np.linalg.norm(forward(body, qi).palm - cands.palm[i]))
    return ArmSolution(
        q=qi,
        position_error=err,
        within_limits=bool(cands.feasible[i]),
        comfort=float(comfort(qi, lim)),
        candidate=i,
        swivel=float(cands.swivel[i]),
    )


def best_index(cands: Candidates) -> int:
    """The candidate a person takes: the best-scoring feasible one, else the least violating."""
    if np.any(cands.feasible):
        return int(np.argmax(cands.score))
    return int(np.argmin(cands.badness))


def choose_posture(
    body: PersonBody,
    palm: ArrayLike,
    hand_rots: ArrayLike,
    limits: ArrayLike,
    swivels: ArrayLike = DEFAULT_SWIVELS,
    penalty: ArrayLike | None = None,
    swivel_cost: float = 0.1,
) -> ArmSolution:
    """The posture the person takes for a hand target with some freedom of grip.

    Arguments as `solve_candidates`. Feasible candidates come first; among them the person takes
    the highest score. When none fits, the one with the least limit violation is taken and
    clipped to the limits (the person stops at their range; the palm then misses by
    `position_error`).
    """
    cands = solve_candidates(body, palm, hand_rots, limits, swivels, penalty, swivel_cost)
    return pick(body, cands, best_index(cands), limits)


def metric_angles(q: ArrayLike) -> dict[str, Array]:
    """Arm joint series (T, 7) -> the scorer's joint angles (`experiment.metrics.rom` names).

    "right_elbow" = (elbow flexion, forearm rotation) and "right_wrist" = (wrist flexion,
    wrist deviation): the MJCF joints' own values, whose signs already follow NORMATIVE_ROM.
    """
    qa = v.finite_array("q", q, shape=(None, N_ARM))
    out: dict[str, list[int]] = {}
    for name, (joint, col) in METRIC_DOFS.items():
        out.setdefault(joint, [0, 0])[col] = ARM_JOINTS.index(name)
    return {joint: np.ascontiguousarray(qa[:, cols]) for joint, cols in out.items()}


def limits_array(body: PersonBody) -> Array:
    """The person's arm joint limits as a (7, 2) array, rad, `ARM_JOINTS` order."""
    lim = body.joint_limits()
    return np.array([lim[name] for name in ARM_JOINTS])


def _norm(name: str, x: Array) -> float:
    n = float(np.linalg.norm(x))
    if n < 1e-9:
        raise ValueError(f"{name}: must not be a zero vector")
    return n


def _check_body(body: PersonBody) -> None:
    if not isinstance(body, PersonBody):
        raise ValueError(f"body: expected a PersonBody, got {type(body).__name__}")
