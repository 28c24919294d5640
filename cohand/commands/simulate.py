"""`cohand simulate`: a whole synthetic study, headless, on all cores.

Writes to --out: trials.csv (one row per trial), summary.json (per person and study figures, paper
Sec. V-A) and report.html (the paper's figures). The same seed gives a byte-identical trials.csv.
"""

from __future__ import annotations

import argparse
import csv
import json
import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from experiment.actions import ActionSpace
from experiment.policies.registry import POLICIES
from experiment.study import (
    TRIAL_COLUMNS,
    PersonResult,
    StudySpec,
    person_specs,
    run_person,
    summarise_study,
)

_BLAS_THREAD_VARS = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "BLIS_NUM_THREADS",
    "NUMEXPR_NUM_THREADS",
)


class UsageError(Exception):
    """A bad command-line value: reported on one line, exit code 2."""


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "simulate",
        help="run a whole synthetic study headless and write trials.csv, summary.json, report.html",
        description=__doc__,
    )
    p.add_argument("--subjects", type=int, default=12, help="number of synthetic people (12)")
    p.add_argument("--trials", type=int, default=50, help="trials per person (50)")
    p.add_argument("--policy", default="ucb1-tuned", help=f"one of {', '.join(POLICIES)}")
    p.add_argument(
        "--compare-policies",
        default=None,
        metavar="A,B,...",
        help="run the same cohort under each policy and tabulate them side by side",
    )
    p.add_argument("--seed", type=int, default=7, help="study seed (cohort, policies, noise)")
    p.add_argument("--out", type=Path, default=Path("out"), help="output directory (./out)")
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="worker processes")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument(
        "--robot-model",
        choices=("builtin", "menagerie"),
        default="builtin",
        help="the simulated Panda: cohand's built-in model (default, offline) or the MuJoCo "
        "Menagerie one (needs the mujoco-menagerie package with its files, or MENAGERIE_ROOT)",
    )
    p.set_defaults(func=run)


def _check(args: argparse.Namespace) -> list[str]:
    if args.subjects < 1:
        raise UsageError(f"--subjects: must be at least 1, got {args.subjects}")
    if args.trials < 1:
        raise UsageError(f"--trials: must be at least 1, got {args.trials}")
    if args.jobs < 1:
        raise UsageError(f"--jobs: must be at least 1, got {args.jobs}")
    names = (
        [n.strip() for n in args.compare_policies.split(",") if n.strip()]
        if args.compare_policies
        else [args.policy]
    )
    if not names:
        raise UsageError("--compare-policies: give at least one policy name")
    for n in names:
        if n not in POLICIES:
            raise UsageError(f"unknown policy {n!r}; choose from {', '.join(POLICIES)}")
    if len(set(names)) != len(names):
        raise UsageError("--compare-policies: a policy is named twice")
    try:
        args.out.mkdir(parents=True, exist_ok=True)
        probe = args.out / ".cohand-write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise UsageError(f"--out: cannot write to {args.out} ({exc.strerror})") from None
    if args.robot_model == "menagerie":
        _check_menagerie()
    return names


def _check_menagerie() -> None:
    """Build the Menagerie robot model once here, so a missing or unfit model is one line."""
    from experiment.sim.menagerie import MenagerieUnavailableError
    from experiment.sim.menagerie_robot import build_menagerie_robot_model
    from experiment.sim.scene import MugGrasp
    from experiment.sim.scene_config import SceneConfig

    scene = SceneConfig()
    try:
        build_menagerie_robot_model(scene, MugGrasp.for_scene(scene))
    except (MenagerieUnavailableError, ValueError) as exc:
        raise UsageError("--robot-model menagerie: " + " ".join(str(exc).split())) from None


class _Progress:
    def __init__(self, total: int, quiet: bool) -> None:
        self.total, self.done, self.quiet, self.t0 = total, 0, quiet, time.perf_counter()

    def step(self, label: str) -> None:
        self.done += 1
        if self.quiet:
            return
        width = 30
        filled = int(width * self.done / self.total)
        elapsed = time.perf_counter() - self.t0
        sys.stderr.write(
            f"\r[{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} "
            f"{label:<28} {elapsed:6.1f} s"
        )
        if self.done == self.total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def run(args: argparse.Namespace) -> int:
    try:
        names = _check(args)
    except UsageError as exc:
        print(f"cohand simulate: error: {exc}", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    space = ActionSpace.paper()
    study = StudySpec(
        n_subjects=args.subjects,
        n_trials=args.trials,
        seed=args.seed,
        space=space,
        robot_model=args.robot_model,
    )
    jobs: list[tuple[str, int]] = []
    specs = {name: person_specs(study, name) for name in names}
    for name in names:
        jobs += [(name, i) for i in range(len(specs[name]))]
    progress = _Progress(len(jobs), args.quiet)
    results: dict[str, list[PersonResult | None]] = {n: [None] * len(specs[n]) for n in names}
    # One BLAS thread per worker: the workers already fill the cores, and a fixed summation
    # order keeps trials.csv byte-identical whatever machine runs it. Spawned workers import
    # numpy afresh, so they see these settings.
    for var in _BLAS_THREAD_VARS:
        os.environ[var] = "1"
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=min(args.jobs, len(jobs)), mp_context=context) as pool:
        futures = {pool.submit(run_person, specs[n][i]): (n, i) for n, i in jobs}
        for fut in as_completed(futures):
            n, i = futures[fut]
            results[n][i] = fut.result()
            progress.step(f"{n} person {i + 1}")
    wall = time.perf_counter() - t0

    all_rows = [row for n in names for p in results[n] if p is not None for row in p.rows]
    with open(args.out / "trials.csv", "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(TRIAL_COLUMNS), lineterminator="\n")
        writer.writeheader()
        for row in all_rows:
            writer.writerow({k: _csv_value(row[k]) for k in TRIAL_COLUMNS})

    summaries = {n: summarise_study([p for p in results[n] if p is not None], space) for n in names}
    comparison = [_compare_row(n, summaries[n]) for n in names]
    summary: dict[str, Any] = {
        "seed": args.seed,
        "subjects": args.subjects,
        "trials": args.trials,
        "action_space": space.to_dict(),
        "wall_time_s": wall,
        "policies": summaries,
        "comparison": comparison,
    }
    (args.out / "summary.json").write_text(
        json.dumps(summary, indent=2, allow_nan=False) + "\n",
        encoding="utf-8",
    )
    from cohand.report import render_report

    sections = {
        n: (summaries[n], [r for p in results[n] if p is not None for r in p.rows]) for n in names
    }
    (args.out / "report.html").write_text(
        render_report(sections, space, comparison if len(names) > 1 else None), encoding="utf-8"
    )
    if len(names) > 1:
        _print_comparison(comparison)
    print(f"wrote {args.out / 'trials.csv'}, summary.json, report.html in {wall:.1f} s")
    return 0


def _csv_value(value: Any) -> Any:
    if isinstance(value, float):
        return repr(value)
    return value


def _compare_row(policy: str, summary: dict[str, Any]) -> dict[str, Any]:
    s = summary["study"]
    return {
        "policy": policy,
        "beta_converged": s["converged"]["beta"],
        "distance_converged": s["converged"]["distance"],
        "duration_converged": s["converged"]["duration"],
        "mean_trials_until_two_converged": s["mean_trials_until_two_converged"],
        "mean_reward": s["mean_reward"],
    }


def _print_comparison(rows: list[dict[str, Any]]) -> None:
    keys = list(rows[0])
    widths = [max(len(k), *(len(_cell(r[k])) for r in rows)) for k in keys]
    print("  ".join(k.ljust(w) for k, w in zip(keys, widths, strict=True)))
    for r in rows:
        print("  ".join(_cell(r[k]).ljust(w) for k, w in zip(keys, widths, strict=True)))


def _cell(v: Any) -> str:
    if v is None:
        return "-"
    return f"{v:.3f}" if isinstance(v, float) else str(v)
