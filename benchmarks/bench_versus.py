"""This checkout against another git revision, run by turns on the same host (prints figures).

On a shared machine a wall-clock figure is comparable only with one taken in the same minutes:
the host's speed (`benchmarks.host_speed`, µs per MuJoCo step) swings by a factor of two and
more between quiet and busy hours. A speed target stated against a figure measured earlier
("today 20–22 s") is checked here by running the code it was measured on and this checkout one
after the other, several times, and comparing the two: the ratio of their medians carries over
to the host speed the earlier figure was taken at, where a single figure does not.

Run: ``.venv/bin/python benchmarks/bench_versus.py --rev COMMIT [--runs 3]
[--only simulate concurrent] [--subjects 12] [--trials 50] [--posts 400] [--form json]``.
--rev is checked out into a temporary git worktree (removed at the end); both trees run on this
interpreter, so with the same installed packages. Per run it prints the figure with the host
speed before it; then, per figure, each tree's median and the ratio of the medians
(other revision / this checkout: above 1, this checkout is faster).

- ``simulate``: the wall time of ``python -m cohand simulate --quiet --subjects S --trials T``
  run in each tree (into a temporary directory).
- ``concurrent``: `bench_api.bench_concurrent` (4 external sessions posting at once, this
  checkout's client processes) against a uvicorn server of each tree on a fresh SQLite file,
  set up by that tree's own code (migrations, the benchmark's user): p50 and p99 latency and
  the server's CPU per request. The other revision must serve the same trial API (login,
  studies, participants, consent, sessions, trial post); a refused request stops the run.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import httpx

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks import bench_api  # noqa: E402
from benchmarks.host_speed import mujoco_step_us  # noqa: E402
from tests.support import free_port, repo_pythonpath, stop_process  # noqa: E402

PARTS = ("simulate", "concurrent")


def resolve(rev: str) -> str | None:
    """The commit `rev` names in this repository, or None."""
    out = subprocess.run(
        ["git", "-C", str(ROOT), "rev-parse", "--verify", "--quiet", f"{rev}^{{commit}}"],
        capture_output=True,
        text=True,
    )
    if out.returncode != 0:
        return None
    return out.stdout.strip() or None


@contextmanager
def worktree(commit: str) -> Iterator[Path]:
    """`commit` checked out (detached) in a temporary git worktree of this repository, removed
    afterwards (after a killed run, ``git worktree prune`` forgets it)."""
    parent = Path(tempfile.mkdtemp(prefix="cohand-versus-"))
    tree = parent / "tree"
    subprocess.run(
        ["git", "-C", str(ROOT), "worktree", "add", "--detach", "--quiet", str(tree), commit],
        check=True,
    )
    try:
        yield tree
    finally:
        subprocess.run(
            ["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)], check=False
        )
        shutil.rmtree(parent, ignore_errors=True)


def _env(tree: Path) -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": repo_pythonpath(tree)}


def simulate_wall(tree: Path, subjects: int, trials: int) -> dict[str, float]:
    """Wall time (s) of ``cohand simulate`` run from `tree`."""
    with tempfile.TemporaryDirectory() as out:
        cmd = [sys.executable, "-m", "cohand", "simulate", "--quiet"]
        cmd += ["--subjects", str(subjects), "--trials", str(trials), "--out", out]
        t0 = time.perf_counter()
        subprocess.run(cmd, cwd=tree, env=_env(tree), check=True, stdout=subprocess.DEVNULL)
        return {"wall_s": time.perf_counter() - t0}


_SETUP = (
    "import sys\n"
    "from server.db import migrate\n"
    "from server.db.engine import Database\n"
    "from server.security import Passwords\n"
    "from server.users import create_user\n"
    "db = Database(sys.argv[1])\n"
    "migrate.upgrade(db.engine)\n"
    "create_user(db, Passwords(), sys.argv[2], sys.argv[3])\n"
    "db.dispose()\n"
)


def concurrent_figures(tree: Path, posts: int, form: str) -> dict[str, float]:
    """`bench_api.bench_concurrent` against a server of `tree` on a fresh database."""
    with tempfile.TemporaryDirectory() as tmp:
        url = f"sqlite:///{tmp}/bench.db"
        subprocess.run(
            [sys.executable, "-c", _SETUP, url, bench_api.USER, bench_api.PASSWORD],
            cwd=tree,
            env=_env(tree),
            check=True,
        )
        port = free_port()
        proc = bench_api.start_server(url, port, root=tree)
        try:
            base = f"http://127.0.0.1:{port}"
            with httpx.Client(base_url=base, timeout=120) as c:
                c.post(
                    "/api/auth/login",
                    json={"username": bench_api.USER, "password": bench_api.PASSWORD},
                ).raise_for_status()
                return bench_api.bench_concurrent(base, posts, c.cookies, proc.pid, form=form)
        finally:
            stop_process(proc)


def compare(
    label: str,
    trees: dict[str, Path],
    measure: Callable[[Path], dict[str, float]],
    runs: int,
) -> None:
    """`measure` each tree by turns, `runs` times; print every run and the medians."""
    got: dict[str, list[dict[str, float]]] = {name: [] for name in trees}
    for k in range(runs):
        order = list(trees) if k % 2 == 0 else list(reversed(trees))  # neither always first
        for name in order:
            host = mujoco_step_us()
            figures = measure(trees[name])
            got[name].append(figures)
            shown = ", ".join(f"{key} {value:.2f}" for key, value in figures.items())
            print(f"{label} run {k + 1}, {name}: {shown} (host {host:.1f} µs/step before)")
    first, second = list(trees)
    for key in got[first][0]:
        a = statistics.median(f[key] for f in got[first])
        b = statistics.median(f[key] for f in got[second])
        ratio = a / b if b else float("nan")
        print(f"{label} {key}: median {first} {a:.2f}, {second} {b:.2f}; ratio {ratio:.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rev", required=True, help="the other revision (a commit, tag or branch)")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--only", nargs="+", choices=PARTS, default=list(PARTS))
    ap.add_argument("--subjects", type=int, default=12)
    ap.add_argument("--trials", type=int, default=50)
    ap.add_argument("--posts", type=int, default=400, help="trials per client (concurrent)")
    ap.add_argument("--form", choices=list(bench_api.FORMS), default="json")
    args = ap.parse_args()
    if args.runs < 1:
        ap.error("--runs: must be at least 1")
    commit = resolve(args.rev)
    if commit is None:
        ap.error(f"--rev: {args.rev!r} names no commit of this repository")
    with worktree(commit) as other:
        trees = {args.rev: other, "this checkout": ROOT}
        if "simulate" in args.only:
            compare(
                "simulate", trees, lambda t: simulate_wall(t, args.subjects, args.trials), args.runs
            )
        if "concurrent" in args.only:
            compare(
                "concurrent",
                trees,
                lambda t: concurrent_figures(t, args.posts, args.form),
                args.runs,
            )


if __name__ == "__main__":
    main()
