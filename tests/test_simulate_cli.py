"""`cohand simulate`: files written, byte-identical reruns, one-line errors with exit code 2."""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from experiment.columns import TRIAL_CORE
from experiment.study import TRIAL_COLUMNS


def _simulate(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "cohand", "simulate", "--quiet", *args],
        capture_output=True,
        text=True,
        timeout=600,
    )


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    a = tmp_path_factory.mktemp("run_a")
    b = tmp_path_factory.mktemp("run_b")
    for out in (a, b):
        res = _simulate("--subjects", "2", "--trials", "14", "--seed", "5", "--out", str(out))
        assert res.returncode == 0, res.stderr
    return a, b


@pytest.mark.slow
def test_writes_all_three_files(two_runs: tuple[Path, Path]) -> None:
    out, _ = two_runs
    rows = list(csv.DictReader((out / "trials.csv").open()))
    assert len(rows) == 2 * 14
    assert list(rows[0]) == list(TRIAL_COLUMNS)
    assert [r["phase"] for r in rows[:14]] == ["priming"] * 12 + ["learning"] * 2
    # The priming round plays each of the 12 arms once.
    assert sorted(int(r["arm"]) for r in rows[:12]) == list(range(12))
    # The shared column schema: units in the names, degrees rounded, the policy state after
    # each trial (every arm played once after the priming round).
    assert list(TRIAL_COLUMNS)[3:] == [c.name for c in TRIAL_CORE]
    for r in rows[:14]:
        assert float(r["beta_deg"]) == round(math.degrees(float(r["beta_rad"])), 6)
        counts = json.loads(r["counts"])
        assert sum(counts) == int(r["trial"]) and int(r["arm_count"]) == counts[int(r["arm"])]
        assert float(r["w_cognitive"]) + float(r["w_physical"]) + float(r["w_energy"]) > 0
    assert json.loads(rows[11]["counts"]) == [1] * 12
    assert None not in json.loads(rows[11]["index_values"])
    summary = json.loads((out / "summary.json").read_text())
    persons = summary["policies"]["ucb1-tuned"]["persons"]
    assert [p["person"] for p in persons] == ["S01", "S02"]
    for p in persons:
        assert set(p["stated"]) == {"beta", "distance", "duration"}
        assert set(p["convergence_trial"]) == {"beta", "distance", "duration"}
    assert summary["wall_time_s"] > 0
    page = (out / "report.html").read_text()
    assert page.count("data:image/png;base64,") == 4
    assert "Learned vs stated preference" in page


def test_summary_explains_what_each_person_learned(two_runs: tuple[Path, Path]) -> None:
    out, _ = two_runs
    summary = json.loads((out / "summary.json").read_text())
    assert summary["handle_yaw_at_a"] == 0.0 and summary["sensitivity"] is None
    assert summary["policy"] == "ucb1-tuned" and summary["robot_model"] == "builtin"
    study = summary["policies"]["ucb1-tuned"]["study"]
    assert (study["n_trials"], study["window"]) == (14, 14)
    for key in ("trials_until_two_converged", "learned_values", "stated_arm", "against_paper"):
        assert key in study
    assert "p_value" in study["stated_arm"]
    energies = [a["energy"] for a in study["setup"]["arm_energies"]]
    assert len(energies) == 12 and all(e > 0 for e in energies)
    assert study["setup"]["e_max"] == max(energies)
    for p in summary["policies"]["ucb1-tuned"]["persons"]:
        assert p["e_max"] == max(energies)
    assert len(study["against_paper"]) == 10
    for p in summary["policies"]["ucb1-tuned"]["persons"]:
        assert 0 <= p["stated_arm"] < 12 and 0 <= p["learned_arm"] < 12
        # Priming plays all 12 arms, so every arm has a per-arm mean.
        assert [a["arm"] for a in p["per_arm"]["arms"]] == list(range(12))
        assert set(p["per_arm"]["correlation_with_reward"]) == {
            "c_cognitive",
            "c_physical",
            "c_energy",
        }
    page = (out / "report.html").read_text()
    for section in (
        "Against the paper",
        "What the people learned",
        "people per value",
        "Set-up: the robot's energy per arm",
    ):
        assert section in page
    # The header states seed, policy and trials per person.
    assert "<th>seed</th>" in page and "<td>5</td>" in page
    assert "<th>trials per person</th>" in page and "<td>ucb1-tuned</td>" in page
    assert "Sensitivity" not in page


@pytest.mark.slow
def test_sensitivity_reruns_the_cohort_for_each_handle_yaw(tmp_path: Path) -> None:
    res = _simulate(
        "--subjects",
        "2",
        "--trials",
        "12",
        "--handle-yaw",
        "1.5708",
        "--sensitivity-handle-yaw",
        "0,1.5708",
        "--person",
        "misreport_beta=1.0",
        "--person",
        "misreport_distance=0",
        "--out",
        str(tmp_path),
    )
    assert res.returncode == 0, res.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["handle_yaw_at_a"] == 1.5708
    # The person model is stored: every stated β is a misreport of the true optimum, no stated
    # d is.
    assert summary["person_model"]["file"] is None
    assert summary["person_model"]["overrides"] == ["misreport_beta=1.0", "misreport_distance=0"]
    assert summary["person_model"]["config"]["misreport_beta"] == 1.0
    for p in summary["policies"]["ucb1-tuned"]["persons"]:
        assert p["stated"]["beta"] != p["true_optimum"]["beta"]
        assert p["stated"]["distance"] == p["true_optimum"]["distance"]
    runs = summary["sensitivity"]["runs"]
    assert [r["handle_yaw_at_a"] for r in runs] == [0.0, 1.5708]
    for r in runs:
        assert r["e_max"] > 0
        assert sum(c for _, c in r["learned_values"]["beta"]["counts"]) == 2
        assert sum(c for _, c in r["learned_arms"]) == 2
    # The run at the main yaw is the main run's cohort.
    main = summary["policies"]["ucb1-tuned"]
    assert runs[1]["learned_values"] == main["study"]["learned_values"]
    # trials.csv holds only the main run.
    assert len(list(csv.DictReader((tmp_path / "trials.csv").open()))) == 2 * 12
    assert "Sensitivity to the handle" in (tmp_path / "report.html").read_text()


@pytest.mark.slow
def test_seat_sensitivity_reruns_the_cohort_for_each_seat(tmp_path: Path) -> None:
    res = _simulate(
        "--subjects", "2", "--trials", "12", "--seat-distance", "0.95",
        "--sensitivity-seat-distance", "0.88,0.95", "--out", str(tmp_path),
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["seat_distance"] == 0.95 and summary["sensitivity"] is None
    runs = summary["seat_sensitivity"]["runs"]
    assert [r["seat_distance"] for r in runs] == [0.88, 0.95]
    # The run at the main seat is the main run; the other seat changes the robot's energies
    # (E_max) but not the people, who state the same preferences wherever they sit.
    main = summary["policies"]["ucb1-tuned"]
    assert runs[1]["learned_values"] == main["study"]["learned_values"]
    assert runs[1]["e_max"] == main["study"]["setup"]["e_max"]
    assert runs[0]["e_max"] != runs[1]["e_max"]
    setup = main["study"]["setup"]
    assert len(setup["arm_energies"]) == 12
    # Per person: the same people (optimum and stated arm do not depend on the seat), and the
    # main seat's learned arms are the main run's.
    learned = {p["person"]: p["learned_arm"] for p in main["persons"]}
    for r in runs:
        assert [p["person"] for p in r["persons"]] == list(learned)
        assert r["n_known"] == 2
    for a, b in zip(runs[0]["persons"], runs[1]["persons"], strict=True):
        assert (a["true_optimum_arm"], a["stated_arm"]) == (b["true_optimum_arm"], b["stated_arm"])
    assert {p["person"]: p["learned_arm"] for p in runs[1]["persons"]} == learned
    page = (tmp_path / "report.html").read_text()
    assert "Sensitivity to where the person sits" in page
    assert "0.88 m" in page and "Sensitivity to the handle" not in page
    assert "Who learned what" in page and "learned at 0.88 m" in page


def test_same_seed_gives_a_byte_identical_trials_csv(two_runs: tuple[Path, Path]) -> None:
    a, b = two_runs
    assert (a / "trials.csv").read_bytes() == (b / "trials.csv").read_bytes()


@pytest.mark.slow
def test_compare_policies_runs_the_same_cohort_under_each(tmp_path: Path) -> None:
    res = _simulate(
        "--subjects",
        "1",
        "--trials",
        "13",
        "--compare-policies",
        "ucb1-tuned,thompson",
        "--out",
        str(tmp_path),
    )
    assert res.returncode == 0, res.stderr
    assert "thompson" in res.stdout and "ucb1-tuned" in res.stdout
    rows = list(csv.DictReader((tmp_path / "trials.csv").open()))
    assert {r["policy"] for r in rows} == {"ucb1-tuned", "thompson"}
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert [c["policy"] for c in summary["comparison"]] == ["ucb1-tuned", "thompson"]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--policy", "nope"], "unknown policy 'nope'"),
        (["--subjects", "0"], "--subjects: must be at least 1"),
        (["--trials", "0"], "--trials: must be at least 1"),
        (["--compare-policies", "ucb1,ucb1"], "a policy is named twice"),
        (["--subjects", "abc"], "argument --subjects: invalid int value: 'abc'"),
        (["--handle-yaw", "abc"], "--handle-yaw: expected an angle in rad, got 'abc'"),
        (["--handle-yaw", "nan"], "--handle-yaw: expected a finite angle"),
        (["--sensitivity-handle-yaw", "0,,1"], "--sensitivity-handle-yaw: an empty entry"),
        (["--sensitivity-handle-yaw", "0,0.0"], "an angle is named twice"),
        (["--sensitivity-handle-yaw", ""], "give at least one angle"),
        (["--sensitivity-handle-yaw", "0,x"], "expected an angle in rad, got 'x'"),
        (["--handle-yaw", "90"], "--handle-yaw: handle_yaw_at_a: expected radians in [-2π, 2π]"),
        (["--sensitivity-handle-yaw", "0,-7"], "--sensitivity-handle-yaw: handle_yaw_at_a"),
        (["--seat-distance", "near"], "--seat-distance: expected a distance in m, got 'near'"),
        (["--seat-distance", "-1"], "--seat-distance: seat_distance: must be > 0"),
        (["--seat-distance", "3"], "--seat-distance: seat_distance: expected metres below 2"),
        (["--sensitivity-seat-distance", "0.9,,1"], "--sensitivity-seat-distance: an empty"),
        (["--sensitivity-seat-distance", "0.9,0.90"], "a distance is named twice"),
        (["--sensitivity-seat-distance", ""], "give at least one distance"),
        (["--person", "nope=1"], "--person: nope: unknown parameter"),
        (["--person", "misreport_beta=2"], "--person: misreport_beta: must lie in [0, 1]"),
        (["--person", "tau_floor"], "--person: override: expected 'name=value'"),
        (["--person-model", "/nonexistent/p.toml"], "--person-model: person model: cannot read"),
    ],
)
def test_bad_arguments_end_with_one_line_and_exit_code_2(
    tmp_path: Path, args: list[str], message: str
) -> None:
    res = _simulate(*args, "--out", str(tmp_path))
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0]


def test_person_model_file_errors_name_the_key(tmp_path: Path) -> None:
    model = tmp_path / "people.toml"
    model.write_text("[reaction]\ntau_floor = -1.0\n")
    res = _simulate("--person-model", str(model), "--out", str(tmp_path))
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("cohand simulate: error: --person-model: ")
    assert "tau_floor" in lines[0]


def test_unwritable_out_dir_is_refused(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    res = _simulate("--out", str(blocker / "sub"))
    assert res.returncode == 2
    assert "--out: cannot write to" in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1


_SERIAL_RUN = """
import argparse, sys
from dataclasses import replace
from cohand.commands import simulate
from experiment.study import StudySpec, person_specs, run_person

parser = argparse.ArgumentParser()
simulate.register(parser.add_subparsers())
args = parser.parse_args(["simulate", *sys.argv[1:]])
names = simulate._check(args)
study = StudySpec(n_subjects=args.subjects, n_trials=args.trials, seed=args.seed,
                  participant_config=args.person_config, scene=args.scene)
results = {n: [run_person(s) for s in person_specs(study, n)] for n in names}
for yaw in args.sensitivity_yaws:
    if yaw != args.scene.handle_yaw_at_a:
        other = replace(study, scene=replace(study.scene, handle_yaw_at_a=yaw))
        results[simulate._yaw_key(yaw)] = [run_person(s) for s in person_specs(other, names[0])]
simulate.write_outputs(args, names, results, wall=0.0)
"""


@pytest.mark.slow
def test_the_campaign_engine_writes_what_a_serial_run_of_every_person_writes(
    tmp_path: Path,
) -> None:
    """simulate runs a campaign (one cell per run) on Dask; run every person instead one after
    another in one process (`experiment.study.run_person` over `person_specs`, single-threaded
    BLAS as on the workers), write the same three files, and compare: trials.csv byte for
    byte, summary.json but for its wall time."""
    import os

    from cohand.campaign.forkserver import BLAS_THREAD_VARS

    flags = [
        "--subjects", "2", "--trials", "13", "--seed", "5",
        "--compare-policies", "ucb1-tuned,thompson",
        "--handle-yaw", "0.5", "--sensitivity-handle-yaw", "0.5,1.5708",
        "--person", "misreport_beta=0.5",
    ]  # fmt: skip
    engine_out, serial_out = tmp_path / "engine", tmp_path / "serial"
    res = _simulate(*flags, "--jobs", "2", "--out", str(engine_out))
    assert res.returncode == 0, res.stderr
    env = dict(os.environ) | dict.fromkeys(BLAS_THREAD_VARS, "1")
    ref = subprocess.run(
        [sys.executable, "-c", _SERIAL_RUN, *flags, "--out", str(serial_out)],
        capture_output=True,
        text=True,
        timeout=600,
        env=env,
    )
    assert ref.returncode == 0, ref.stderr

    assert (engine_out / "trials.csv").read_bytes() == (serial_out / "trials.csv").read_bytes()
    got = json.loads((engine_out / "summary.json").read_text())
    want = json.loads((serial_out / "summary.json").read_text())
    assert got.pop("wall_time_s") > 0.0
    want.pop("wall_time_s")
    assert got == want
    assert [r["handle_yaw_at_a"] for r in got["sensitivity"]["runs"]] == [0.5, 1.5708]
    assert got["person_model"]["config"]["misreport_beta"] == 0.5
    # The campaign's Parquet store lived in a temporary directory: --out holds the three files.
    assert sorted(p.name for p in engine_out.iterdir()) == [
        "report.html",
        "summary.json",
        "trials.csv",
    ]
