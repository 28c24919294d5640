"""A synthetic study: run a cohort of synthetic participants through whole sessions, summarise it.

Pure functions over data (no threads, no files): `cohand simulate` maps `run_person` over the
cohort on all cores and writes what `summarise_study` returns. Trial rows are plain dicts with the
columns of `TRIAL_COLUMNS` (SI units; β in rad).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from experiment import analysis
from experiment.actions import PARAMETERS, ActionSpace
from experiment.session import TrialResult

TRIAL_COLUMNS: tuple[str, ...] = (
    "policy",
    "person",
    "profile",
    "trial",
    "phase",
    "arm",
    "beta",
    "distance",
    "duration",
    "tau",
    "mean_attention",
    "min_posture",
    "energy",
    "c_cognitive",
    "c_physical",
    "c_energy",
    "reward",
)


def trial_row(policy: str, person: str, profile: str, result: TrialResult) -> dict[str, Any]:
    """One row of trials.csv from a finished trial."""
    m = result.metrics
    if m is None:
        raise ValueError("result: a simulated trial always has metrics")
    return {
        "policy": policy,
        "person": person,
        "profile": profile,
        "trial": result.trial,
        "phase": str(result.phase.value),
        "arm": result.action.index,
        "beta": result.action.beta,
        "distance": result.action.distance,
        "duration": result.action.duration,
        "tau": m.tau,
        "mean_attention": m.mean_attention,
        "min_posture": m.min_posture,
        "energy": m.energy,
        "c_cognitive": m.c_cognitive,
        "c_physical": m.c_physical,
        "c_energy": m.c_energy,
        "reward": m.reward,
    }


@dataclass
class PersonResult:
    """One synthetic person's whole session."""

    person: str
    profile: str
    seed: int
    stated: dict[str, float]
    e_max: float
    rows: list[dict[str, Any]] = field(default_factory=list)


def summarise_person(
    result: PersonResult, space: ActionSpace, window: int = 25, run_length: int = 5
) -> dict[str, Any]:
    """Learned values (mode of the last `window` trials), weighted averages and convergence trials
    per parameter (paper Sec. V-A), with the person's stated preferences."""
    out: dict[str, Any] = {
        "person": result.person,
        "profile": result.profile,
        "seed": result.seed,
        "e_max": result.e_max,
        "stated": dict(result.stated),
        "learned": {},
        "weighted_average": {},
        "normalised_distance": {},
        "convergence_trial": {},
    }
    arms = [int(r["arm"]) for r in result.rows]
    out["learned_arm"] = int(analysis.learned_value(arms, window=window))
    for p in PARAMETERS:
        sel = [float(r[p]) for r in result.rows]
        learned = analysis.learned_value(sel, window=window)
        avg = analysis.weighted_average(sel, window=window)
        out["learned"][p] = learned
        out["weighted_average"][p] = avg
        out["normalised_distance"][p] = analysis.normalised_distance(learned, avg, space.grid(p))
        out["convergence_trial"][p] = analysis.convergence_trial(
            sel, result.stated[p], run_length=run_length
        )
    converged = sorted(t for t in out["convergence_trial"].values() if t is not None)
    out["trials_until_two_converged"] = converged[1] if len(converged) >= 2 else None
    out["mean_reward"] = _mean([float(r["reward"]) for r in result.rows])
    return out


def summarise_study(
    persons: Sequence[PersonResult], space: ActionSpace, window: int = 25
) -> dict[str, Any]:
    """Per-person summaries and the study figures of paper Sec. V-A.

    `trials_until_two_converged` is, per person, the trial at which the second of the three
    parameters converged; the study figure is its mean over the persons for whom two converged
    (the paper: 21.1 trials), with how many those were.
    """
    people = [summarise_person(p, space, window=window) for p in persons]
    converged = {
        p: sum(1 for s in people if s["convergence_trial"][p] is not None) for p in PARAMETERS
    }
    two = [s["trials_until_two_converged"] for s in people if s["trials_until_two_converged"]]
    rows = [row for p in persons for row in p.rows]
    try:
        stats: dict[str, Any] = analysis.study_statistics(rows, space, window=window)
    except ValueError as exc:  # too few people for a signed-rank test
        stats = {"error": str(exc)}
    return {
        "persons": people,
        "study": {
            "n_persons": len(people),
            "converged": converged,
            "persons_with_two_converged": len(two),
            "mean_trials_until_two_converged": _mean(two) if two else None,
            "mean_reward": _mean([float(r["reward"]) for r in rows]),
            "mean_normalised_distance": {
                p: _mean([s["normalised_distance"][p] for s in people]) for p in PARAMETERS
            },
            "statistics": stats,
        },
    }


def _mean(values: Sequence[float]) -> float:
    return math.fsum(values) / len(values) if values else math.nan
