"""The campaign engine's fixed cost in ``cohand simulate``: what a study pays beyond its people.

Run: ``.venv/bin/python benchmarks/bench_simulate.py [--workers 2] [--persons 12] [--trials 50]
[--cli]``. Prints figures only (no assertions); note the load average printed beside them.

1. ``import distributed`` in a fresh interpreter.
2. A LocalCluster of --workers single-threaded worker processes as simulate starts it
   (`cohand.campaign.engine.connect`): from the call to a connected client, then one trivial
   task round trip, then closing it.
3. Per worker: importing the science code and building the robot model and the energy of
   every arm of the paper's grid (what each worker's first person pays, old pool or engine).
4. The store: writing --persons task results of --trials rows (one person per task, as
   simulate runs them) and reading them back with `person_results`.
5. With --split: what a worker spends its CPU on, the --persons people of the study run one
   after another in this process as one worker runs its share (`run_task`, one robot for all):
   robot model and arm energies, then per phase of the trials: MuJoCo stepping (`mujoco.rollout`),
   the robot's Python around it, the person's plan and observation, scoring (Eqs. 2-13), and
   the rest (policy, rows); physics steps and how many robot runs reused a whole trace.
6. With --cli: the wall time and the CPU seconds (the command's whole process tree, sampled
   from /proc) of ``cohand simulate --subjects P --trials T`` itself, between two figures of
   the host's speed (`benchmarks.host_speed`: µs per MuJoCo step, before and after).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.host_speed import host_line

ROOT = Path(__file__).resolve().parents[1]


def _load() -> str:
    one, five, fifteen = os.getloadavg()
    return f"(load {one:.2f} {five:.2f} {fifteen:.2f})"


def _import_distributed() -> float:
    code = (
        "import time; t = time.perf_counter(); import distributed; print(time.perf_counter() - t)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return float(out.stdout.strip())


def _warm(cell: Any) -> float:
    t = time.perf_counter()
    from experiment.campaign.execute import warm_robot

    warm_robot(cell)
    return time.perf_counter() - t


def _noop() -> int:
    return 0


def cluster(workers: int) -> None:
    from cohand.campaign.engine import connect
    from experiment.campaign.cells import cross
    from experiment.campaign.spec import study_spec

    (cell,) = cross(study_spec(["ucb1-tuned"], 1, 1, 7))
    t0 = time.perf_counter()
    with connect(None, workers) as client:
        t1 = time.perf_counter()
        client.submit(_noop, pure=False).result()
        t2 = time.perf_counter()
        warm = client.run(_warm, cell)
        t3 = time.perf_counter()
    t4 = time.perf_counter()
    print(f"LocalCluster of {workers} workers up and connected: {t1 - t0:.2f} s {_load()}")
    print(f"first trivial task round trip: {t2 - t1:.3f} s")
    per = ", ".join(f"{s:.2f}" for s in warm.values())
    print(
        f"science imports + robot model + arm energies per worker: {per} s ({t3 - t2:.2f} s wall)"
    )
    print(f"closing the cluster: {t4 - t3:.2f} s")


def store(persons: int, trials: int) -> None:
    from cohand.campaign.store import CampaignStore, person_results
    from experiment.campaign.execute import PERSON_FIELDS, TaskResult
    from experiment.study import TRIAL_KEYS

    text = {"policy", "person", "profile", "phase", "counts", "index_values"}
    ints = {"trial", "arm", "arm_count"}

    def trial(i: int, t: int) -> dict[str, Any]:
        row: dict[str, Any] = {"cell": "bench", "replicate": 7, "person_index": i, "regret": None}
        for k in TRIAL_KEYS:
            row[k] = "x" if k in text else (t + 1 if k in ints else 0.1 * t)
        return row

    def person(i: int) -> dict[str, Any]:
        row: dict[str, Any] = dict.fromkeys(PERSON_FIELDS)
        row.update(cell="bench", replicate=7, person_index=i, person=f"S{i + 1:02d}")
        row.update(profile="typical", person_seed=i, policy_seed=i, e_max=1.0, stated_arm=0)
        row.update(stated_beta=0.0, stated_distance=0.3, stated_duration=5.0)
        row.update(comfort_optimum_beta=0.0, comfort_optimum_distance=0.3)
        row.update(comfort_optimum_duration=5.0, arm_energies=[1.0] * 12)
        return row

    results = [
        TaskResult(
            key=f"k{i}",
            cell="bench",
            trials=[trial(i, t) for t in range(trials)],
            persons=[person(i)],
        )
        for i in range(persons)
    ]
    with tempfile.TemporaryDirectory() as tmp:
        st = CampaignStore(Path(tmp))
        t0 = time.perf_counter()
        for r in results:
            st.write_result(r)
        t1 = time.perf_counter()
        back = person_results(st, "bench")
        t2 = time.perf_counter()
    assert len(back) == persons
    print(
        f"store: {persons} task results of {trials} rows written in {t1 - t0:.3f} s "
        f"({(t1 - t0) / persons * 1e3:.1f} ms per task, 2 files each), read back in "
        f"{t2 - t1:.3f} s"
    )


class _CpuTimer:
    """Adds up this process's CPU seconds inside wrapped methods (outermost call only)."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}
        self._depth: dict[str, int] = {}

    def wrap(self, owner: Any, name: str, label: str) -> None:
        inner = getattr(owner, name)
        timer = self

        def timed(*args: Any, **kwargs: Any) -> Any:
            depth = timer._depth.get(label, 0)
            timer._depth[label] = depth + 1
            c0 = time.process_time()
            try:
                return inner(*args, **kwargs)
            finally:
                timer._depth[label] = depth
                if depth == 0:
                    timer.seconds[label] = timer.seconds.get(label, 0.0) + time.process_time() - c0

        setattr(owner, name, timed)


def split(persons: int, trials: int) -> None:
    from experiment.campaign import execute
    from experiment.campaign.cells import tasks
    from experiment.campaign.spec import study_spec
    from experiment.sim.human_source import SyntheticHumanSource
    from experiment.sim.robot_backend import SimRobotBackend

    c0 = time.process_time()
    import experiment.session as session

    todo = tasks(study_spec(["ucb1-tuned"], persons, trials, 7))
    c_import = time.process_time() - c0
    timer = _CpuTimer()
    timer.wrap(SimRobotBackend, "_rollout_raw", "stepping")
    timer.wrap(SimRobotBackend, "run", "robot")
    timer.wrap(SyntheticHumanSource, "plan", "person plan")
    timer.wrap(SyntheticHumanSource, "observe", "person observe")
    timer.wrap(session, "score_trial", "scoring")
    runs = {"robot runs": 0}
    run = SimRobotBackend.run

    def counted(self: SimRobotBackend, *args: Any, **kwargs: Any) -> Any:
        runs["robot runs"] += 1
        return run(self, *args, **kwargs)

    SimRobotBackend.run = counted  # type: ignore[method-assign]
    assembled = SimRobotBackend._simulate
    built = {"n": 0}

    def counted_assemble(self: SimRobotBackend, *args: Any, **kwargs: Any) -> Any:
        built["n"] += 1
        return assembled(self, *args, **kwargs)

    SimRobotBackend._simulate = counted_assemble  # type: ignore[method-assign]
    c0 = time.process_time()
    execute.warm_robot(todo[0].cell)
    c_warm = time.process_time() - c0
    (robot,) = execute._ROBOTS.values()
    warm_steps = robot.steps_simulated
    warm_stepping = timer.seconds.pop("stepping", 0.0)
    timer.seconds.clear()
    runs["robot runs"] = 0
    built["n"] = 0
    c0 = time.process_time()
    for t in todo:
        execute.run_task(t)
    c_people = time.process_time() - c0
    sec = timer.seconds
    stepping = sec.get("stepping", 0.0)
    robot_py = sec.get("robot", 0.0) - stepping
    person = sec.get("person plan", 0.0) + sec.get("person observe", 0.0)
    rest = c_people - stepping - robot_py - person - sec.get("scoring", 0.0)
    steps = robot.steps_simulated - warm_steps
    print(
        f"one worker's CPU, {persons} × {trials} in one process {_load()}: imports "
        f"{c_import:.2f} s; robot model + arm energies {c_warm:.2f} s ({warm_steps} steps, "
        f"{warm_stepping:.2f} s stepping); the people {c_people:.2f} s: stepping {stepping:.2f} s "
        f"({steps} steps, {1e6 * stepping / max(steps, 1):.1f} µs each), robot Python "
        f"{robot_py:.2f} s, person plan {sec.get('person plan', 0.0):.2f} s + observe "
        f"{sec.get('person observe', 0.0):.2f} s, scoring {sec.get('scoring', 0.0):.2f} s, "
        f"the rest {rest:.2f} s; {runs['robot runs']} robot runs, "
        f"{runs['robot runs'] - built['n']} of them a reused trace"
    )


def _tree_cpu(root: int, seen: dict[int, float]) -> None:
    """Record in `seen` the CPU seconds (user + system) so far of `root` and every process
    under it, from /proc (Linux)."""
    tick = os.sysconf("SC_CLK_TCK")
    parents: dict[int, int] = {}
    cpu: dict[int, float] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat", encoding="ascii", errors="replace") as fh:
                fields = fh.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        parents[int(entry)] = int(fields[1])
        cpu[int(entry)] = (int(fields[11]) + int(fields[12])) / tick
    for pid, value in cpu.items():
        p = pid
        while p in parents and p != root:
            p = parents[p]
        if p == root:
            seen[pid] = value


def cli(persons: int, trials: int, workers: int) -> None:
    """The command's wall time, and the CPU of its whole process tree: the command, the
    forkserver and the worker processes forked from it are sampled from /proc every 0.1 s
    (the workers are not the command's reaped children, so rusage would miss them), each
    process's last sample counted."""
    with tempfile.TemporaryDirectory() as tmp:
        before = host_line()
        load = _load()
        seen: dict[int, float] = {}
        t0 = time.perf_counter()
        proc = subprocess.Popen(
            [sys.executable, "-m", "cohand", "simulate", "--quiet", "--subjects", str(persons),
             "--trials", str(trials), "--jobs", str(workers), "--out", tmp],
            cwd=ROOT,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
        )  # fmt: skip
        while proc.poll() is None:
            _tree_cpu(proc.pid, seen)
            time.sleep(0.1)
        wall = time.perf_counter() - t0
        if proc.returncode != 0:
            raise SystemExit(f"cohand simulate failed: {proc.stderr.read().decode()[-500:]}")
    print(
        f"cohand simulate --subjects {persons} --trials {trials}: {wall:.1f} s wall, "
        f"{sum(seen.values()):.1f} CPU s in {len(seen)} processes (command, forkserver, "
        f"workers) {load} -> {_load()}"
    )
    print(f"{before} (before), {host_line().removeprefix('host: ')} (after)")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--persons", type=int, default=12)
    ap.add_argument("--trials", type=int, default=50)
    ap.add_argument("--cli", action="store_true")
    ap.add_argument("--split", action="store_true")
    ap.add_argument("--cli-only", action="store_true", help="only the --cli figure")
    args = ap.parse_args()
    if args.cli_only:
        cli(args.persons, args.trials, args.workers)
        return
    print(f"import distributed: {_import_distributed():.2f} s {_load()}")
    cluster(args.workers)
    store(args.persons, args.trials)
    if args.split:
        from cohand.campaign.engine import single_thread_blas_here

        with single_thread_blas_here():
            split(args.persons, args.trials)
    if args.cli:
        cli(args.persons, args.trials, args.workers)


if __name__ == "__main__":
    main()
