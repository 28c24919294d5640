"""`cohand campaign run` on a real Dask cluster: a scheduler and two workers on loopback.

The same spec and seeds give bit-identical trial rows on that cluster and on a LocalCluster; a
changed spec runs only its new tasks; a campaign killed mid-way resumes to a complete dataset
with no task missing and none twice. Kept small (2 arms of 3 s, 4 trials, one arm probe) so the file
runs in about a minute on a loaded 2-core machine.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from cohand.campaign.engine import run_campaign
from cohand.campaign.store import CampaignStore
from cohand.commands.campaign import load_spec

ROOT = Path(__file__).resolve().parents[1]

SPEC = """
[campaign]
name = "dask-test"
arm_probe_trials = 1

[[policies]]
name = "ucb1-tuned"

[[policies]]
name = "epsilon-greedy"
params = {{ epsilon = 0.2 }}

[[protocols]]
label = "two-arm"
trials = 4
grid = {{ betas_deg = [90], distances = [0.30, 0.45], durations = [3.0] }}

[[cohorts]]
label = "pair"
size = 2

[replicates]
seeds = [{seeds}]

[report]
power_n = [2]
bootstrap = 20
"""


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        env[var] = "1"
    return env


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _stop(proc: subprocess.Popen[bytes]) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=10)


@pytest.fixture(scope="module")
def scheduler(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """A `dask scheduler` and two single-threaded `dask worker` processes on loopback."""
    from distributed import Client

    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    logs = tmp_path_factory.mktemp("dask-logs")
    procs: list[subprocess.Popen[bytes]] = []
    common = {"env": _env(), "cwd": str(ROOT), "start_new_session": True}
    try:
        procs.append(
            subprocess.Popen(
                [sys.executable, "-m", "dask", "scheduler", "--host", "127.0.0.1"]
                + ["--port", str(port), "--no-dashboard"],
                stdout=open(logs / "scheduler.log", "wb"),  # noqa: SIM115
                stderr=subprocess.STDOUT,
                **common,  # type: ignore[arg-type]
            )
        )
        for i in range(2):
            procs.append(
                subprocess.Popen(
                    [sys.executable, "-m", "dask", "worker", address, "--nthreads", "1"]
                    + ["--nworkers", "1", "--no-dashboard", "--name", f"w{i}"]
                    + ["--host", "127.0.0.1"],
                    stdout=open(logs / f"worker{i}.log", "wb"),  # noqa: SIM115
                    stderr=subprocess.STDOUT,
                    **common,  # type: ignore[arg-type]
                )
            )
        client = Client(address, timeout="60s")
        try:
            client.wait_for_workers(2, timeout=90)
        finally:
            client.close()
        yield address
    finally:
        for proc in reversed(procs):
            _stop(proc)


def _run(spec: Path, out: Path, *extra: str, timeout: float = 300) -> None:
    res = subprocess.run(
        [sys.executable, "-m", "cohand", "campaign", "run", str(spec), "--out", str(out)]
        + ["--quiet", *extra],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=_env(),
        cwd=str(ROOT),
    )
    assert res.returncode == 0, res.stderr


def _rows(out: Path, dataset: str) -> list[dict[str, object]]:
    rows = CampaignStore(out).read(dataset).to_pylist()
    key = ("cell", "replicate", "person_index", "trial")
    return sorted(rows, key=lambda r: tuple(r.get(k, 0) for k in key))  # type: ignore[arg-type]


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory, scheduler: str) -> tuple[Path, Path, Path]:
    tmp = tmp_path_factory.mktemp("campaign")
    spec = tmp / "spec.toml"
    spec.write_text(SPEC.format(seeds="3"))
    local, remote = tmp / "local", tmp / "remote"
    # In this process (one interpreter start less each); the CLI path is run below.
    parsed, text = load_spec(spec)
    a = run_campaign(parsed, local, spec_text=text, workers=2, stream=None)
    b = run_campaign(parsed, remote, spec_text=text, scheduler=scheduler, stream=None)
    assert (a.ran, a.failed, b.ran, b.failed) == (4, [], 4, [])
    return spec, local, remote


def test_scheduler_and_local_cluster_give_bit_identical_trials(
    runs: tuple[Path, Path, Path],
) -> None:
    _, local, remote = runs
    a, b = _rows(local, "trials"), _rows(remote, "trials")
    assert len(a) == 2 * 2 * 4  # two policies, two people, four trials
    assert a == b
    assert _rows(local, "persons") == _rows(remote, "persons")
    # Partitioned by cell: one directory per cell in each dataset.
    for dataset in ("trials", "persons", "cells"):
        assert len(list((local / dataset).glob("cell=*"))) == 2


def test_killed_campaign_resumes_with_no_task_missing_or_twice(
    runs: tuple[Path, Path, Path], scheduler: str, tmp_path: Path
) -> None:
    _, _, remote = runs
    store = CampaignStore(remote)
    before = {p: p.stat().st_mtime_ns for p in (remote / "persons").rglob("*.parquet")}
    spec = tmp_path / "more.toml"
    spec.write_text(SPEC.format(seeds="3, 4, 5, 6"))  # 12 new tasks, 4 stored
    cmd = [sys.executable, "-m", "cohand", "campaign", "run", str(spec), "--out", str(remote)]
    killed_tmp = tmp_path / "tmp"  # the killed client's trace directory stays in there
    killed_tmp.mkdir()
    proc = subprocess.Popen(
        [*cmd, "--quiet", "--scheduler", scheduler],
        env={**_env(), "TMPDIR": str(killed_tmp)},
        cwd=str(ROOT),
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline:
            if len(list((remote / "persons").rglob("*.parquet"))) >= len(before) + 2:
                break
            time.sleep(0.2)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    stored = len(list((remote / "persons").rglob("*.parquet")))
    assert len(before) + 2 <= stored < 16, "the kill should land mid-campaign"
    # What a kill can leave behind: a temporary file, and a task whose trials file was
    # written but whose persons file (its done marker) was not.
    cell_dir = next((remote / "trials").glob("cell=*"))
    (cell_dir / ".tmp-half.parquet-1-deadbeef").write_bytes(b"PAR1 truncated")
    orphan = next(p for p in (remote / "persons").rglob("*.parquet") if p not in before)
    orphan.unlink()

    _run(spec, remote, "--scheduler", scheduler)

    persons = _rows(remote, "persons")
    ids = [(r["cell"], r["replicate"], r["person_index"]) for r in persons]
    assert len(ids) == len(set(ids)) == 2 * 4 * 2  # cells × seeds × people
    trials = _rows(remote, "trials")
    tids = [(r["cell"], r["replicate"], r["person_index"], r["trial"]) for r in trials]
    assert len(tids) == len(set(tids)) == 2 * 4 * 2 * 4
    # The four tasks stored before the spec changed were not rerun.
    for path, mtime in before.items():
        assert path.stat().st_mtime_ns == mtime
    # Every stored file is a whole Parquet file, and the done set is exactly the spec's.
    for path in (remote / "trials").rglob("*.parquet"):
        if not path.name.startswith("."):
            pq.read_metadata(path)
    assert sum(len(store.done_keys(c.name[5:])) for c in (remote / "persons").iterdir()) == 16


def test_report_of_a_dask_run(runs: tuple[Path, Path, Path]) -> None:
    import json

    _, local, _ = runs
    res = subprocess.run(
        [sys.executable, "-m", "cohand", "campaign", "report", str(local)],
        capture_output=True,
        text=True,
        timeout=120,
        env=_env(),
        cwd=str(ROOT),
    )
    assert res.returncode == 0, res.stderr
    summary = json.loads((local / "summary.json").read_text())
    assert [c["policy_label"] for c in summary["cells"]] == ["ucb1-tuned", "epsilon-greedy"]
    for c in summary["cells"]:
        assert c["n_persons"] == 2
        assert set(c["converged_stated"]) == {"beta", "distance", "duration"}
        assert len(c["regret_curve"]) == 4
        assert c["power"][0]["n"] == 2
    (group,) = summary["comparisons"]
    assert len(group["ranking"]) == 2
    # One replicate cannot resolve a difference.
    assert group["differences"][0]["mean_reward"]["resolved"] is False
    page = (local / "report.html").read_text()
    assert "<svg" in page and "Power" in page and "ucb1-tuned" in page


def test_ctrl_c_stops_cleanly_and_keeps_what_finished(scheduler: str, tmp_path: Path) -> None:
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC.format(seeds="7, 8, 9"))  # 12 tasks
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "cohand", "campaign", "run", str(spec), "--out", str(out)]
    # Ctrl-C as from a terminal: a test run started in the background (``nohup ... &``) ignores
    # SIGINT, and a child would inherit that (Python keeps an inherited SIG_IGN). A handled
    # signal is reset to its default across exec, so the child starts with SIGINT live.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        proc = subprocess.Popen(
            [*cmd, "--scheduler", scheduler],
            env=_env(),
            cwd=str(ROOT),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
    finally:
        signal.signal(signal.SIGINT, previous)
    try:
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and proc.poll() is None:
            if list((out / "persons").rglob("*.parquet")):
                break
            time.sleep(0.1)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
    assert proc.returncode == 130, err
    assert "interrupted:" in err and "run the same command again to resume" in err
    done = list((out / "persons").rglob("*.parquet"))
    assert 1 <= len(done) < 12
    assert not [p for p in out.rglob(".tmp-*")]
    for path in done:
        pq.read_metadata(path)
