"""API benchmarks against a real uvicorn process on loopback (prints figures; not a test).

1. ``POST /api/sessions/{id}/trials/{n}`` of one trial with 10 s of 60 Hz signals (human and
   robot series at 60 Hz, two arm joints, a 7-joint robot): parsed, scored (Eqs. 2–13),
   stored with the policy state in one transaction, and answered with the next action.
   Latency per request, p50 and p99. Also with the robot at 1 kHz, for reference.
   And with 4 external sessions posting at once (one client process each, as four rigs would
   be; ``--clients threads``: one thread each of the benchmark's process), 400 posts each by
   default (``--concurrent-posts``: 1,600 latencies, so that p99 is not the 4th-slowest of
   400, which swings by tens of ms between runs here), each client its next trial as soon as
   it has its answer (``--pace back-to-back``: a load far above any lab's, the server never
   idle) or all four together once each has its answer to the last (``--pace together``:
   four rigs ending a handover at the same moment). Each series is run
   with the body as JSON and as MessagePack (``--forms json msgpack``, the same values). The
   clients post through httpx, or with ``--poster raw`` over a bare socket (`RawPoster`: about
   1 ms less of client CPU per request on the cores the server runs on).
2. ``POST /api/sessions/{id}/rescore`` with ``{}`` of a 50-trial session (robot at 1 kHz).
3. ``GET /api/export/studies/{id}.csv`` of 1,000 sessions × 50 trials (long format),
   streamed to the client: total wall time.
4. Stored size of the raw signals of a 50-trial simulated session (`--synthetic-trials`):
   the binary layout of `server.db.codec` (with the runner's settings and with the request
   path's) against the earlier zlib-compressed JSON and the first binary layout
   (`server.db.codec_v1`).

Every figure is printed with the machine's load averages, and the run between two figures of
the host's speed (`benchmarks.host_speed`: µs per MuJoCo step, before and after): on a shared
machine compare the server's CPU time per request (its body workers' included) more than wall
latency, and figures of runs made at the same host speed.

Usage: ``python benchmarks/bench_api.py [--posts 400] [--sessions 1000] [--only post rescore]
[--forms json msgpack] [--http h11] [--loop asyncio] [--body-workers N] [--poster raw]
[--pace back-to-back together]``; SQLite in a temporary
directory by default, or ``--database-url postgresql+psycopg://...``. ``--http`` picks
uvicorn's HTTP parser (default: uvicorn's own choice, httptools when it is installed) and
``--loop`` its event loop (default: its own choice, uvloop when it is installed);
``--body-workers`` the server's body worker processes (default: its own choice,
`server.settings.default_body_workers`).
"""

from __future__ import annotations

import argparse
import math
import multiprocessing
import os
import queue
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import httpx
import msgspec
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sqlalchemy import select  # noqa: E402

from benchmarks.host_speed import host_line  # noqa: E402
from server.db import codec_v1, migrate, models  # noqa: E402
from server.db.base import utcnow  # noqa: E402
from server.db.codec import (  # noqa: E402
    compress_json,
    decode_signals,
    encode_request_signals,
    encode_signals,
    stored_json,
    to_json_bytes,
)
from server.db.engine import Database  # noqa: E402
from server.security import Passwords  # noqa: E402
from server.users import create_user  # noqa: E402
from tests.support import (  # noqa: E402
    free_port,
    repo_pythonpath,
    start_process,
    stop_process,
    uvicorn_command,
    wait_until_up,
)

USER, PASSWORD = "bench", "benchmark password"
PARTS = ("storage", "post", "concurrent", "rescore", "export")
FORMS = {"json": "application/json", "msgpack": "application/msgpack"}


def signals(
    rng: np.random.Generator, seconds: float = 10.0, rate: float = 60.0, robot_rate: float = 60.0
) -> bytes:
    """One trial's raw signals: head looking at the mug with a little noise, elbow and wrist
    moving through their ranges, a 7-joint robot with smooth torques and velocities."""
    t = np.arange(0.0, seconds, 1.0 / rate)
    n = t.size
    head = np.tile([1.05, 0.0, 0.55], (n, 1)) + rng.normal(0.0, 0.002, (n, 3))
    yaw = math.pi + rng.normal(0.0, 0.05, n)  # facing the robot (−x)
    quat = np.column_stack([np.cos(yaw / 2), np.zeros(n), np.zeros(n), np.sin(yaw / 2)])
    mug = np.column_stack([0.6 + 0.03 * t, 0.1 * np.sin(t), 0.3 + 0.01 * t])
    elbow = np.column_stack([1.2 + 0.3 * np.sin(t), 0.2 * np.cos(t)])
    wrist = np.column_stack([0.1 * np.sin(2 * t), 0.05 * np.cos(t)])
    rt = np.arange(0.0, seconds, 1.0 / robot_rate)
    phase = np.outer(rt, np.linspace(0.5, 1.5, 7))
    body = {
        "t": t.tolist(),
        "head_pos": head.tolist(),
        "head_quat": quat.tolist(),
        "object_pos": mug.tolist(),
        "joint_angles": {"right_elbow": elbow.tolist(), "right_wrist": wrist.tolist()},
        "robot_t": rt.tolist(),
        "robot_tau": (5.0 * np.sin(phase)).tolist(),
        "robot_qd": (0.4 * np.cos(phase)).tolist(),
        "t_robot_start": 0.0,
        "t_human_start": float(rng.uniform(2.5, 4.5)),
        "duration": 5.0,
    }
    return to_json_bytes(body)


def as_form(body: bytes, form: str) -> bytes:
    """A JSON body as sent in `form` (the same value as MessagePack)."""
    return msgspec.msgpack.encode(msgspec.json.decode(body)) if form == "msgpack" else body


class RawPoster:
    """The least a rig's client can do per trial, on one keep-alive HTTP/1.1 connection:
    write the request (head and body in one call), read the status line, the headers and
    `Content-Length` bytes of answer. For `bench_concurrent` ``--poster raw``: the clients
    share the server's 2 cores here, while a lab's rigs post from machines of their own, so
    the less CPU a client spends, the closer the figure is to what a lab sees."""

    def __init__(self, base_url: str, cookies: dict[str, str]) -> None:
        host, port = base_url.removeprefix("http://").split(":")
        self.sock = socket.create_connection((host, int(port)))
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.file = self.sock.makefile("rb")
        self.head = (
            f"Host: {host}:{port}\r\nCookie: "
            + "; ".join(f"{k}={v}" for k, v in cookies.items())
            + "\r\n"
        ).encode()

    def post(self, path: str, body: bytes, content_type: str) -> tuple[int, bytes]:
        self.sock.sendall(
            b"POST "
            + path.encode()
            + b" HTTP/1.1\r\n"
            + self.head
            + f"Content-Type: {content_type}\r\nContent-Length: {len(body)}\r\n\r\n".encode()
            + body
        )
        status = int(self.file.readline().split()[1])
        length = 0
        while (line := self.file.readline()) not in (b"\r\n", b""):
            name, _, value = line.partition(b":")
            if name.strip().lower() == b"content-length":
                length = int(value)
        return status, self.file.read(length)

    def close(self) -> None:
        self.file.close()
        self.sock.close()


def start_server(
    url: str,
    port: int,
    http: str | None = None,
    body_workers: int | None = None,
    loop: str | None = None,
    root: Path = ROOT,
) -> subprocess.Popen[bytes]:
    """cohand's server of the tree `root` (this checkout by default) on loopback `port`,
    serving the database `url`, once it answers."""
    env = {**os.environ, "COHAND_DATABASE_URL": url, "PYTHONPATH": repo_pythonpath(root)}
    if body_workers is not None:
        env["COHAND_BODY_WORKERS"] = str(body_workers)
    cmd = uvicorn_command(port) + ([] if http is None else ["--http", http])
    cmd += [] if loop is None else ["--loop", loop]
    proc = start_process(cmd, cwd=root, env=env)
    wait_until_up(f"http://127.0.0.1:{port}", proc, timeout_s=120.0)
    return proc


def load() -> str:
    """The machine's load averages over 1, 5 and 15 min, to read beside a figure."""
    return "load " + " ".join(f"{x:.2f}" for x in os.getloadavg())


def _own_cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _children(pid: int) -> list[int]:
    out: list[int] = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        out.extend(int(c) for c in (task / "children").read_text().split())
    return out


def cpu_seconds(pid: int) -> float:
    """User + system CPU time so far of process `pid` and its live descendants (the server
    and its body workers; Linux /proc), s."""
    total, todo = 0.0, [pid]
    while todo:
        p = todo.pop()
        try:
            total += _own_cpu_seconds(p)
            todo.extend(_children(p))
        except FileNotFoundError:  # exited meanwhile
            continue
    return total


def bench_post(
    c: httpx.Client,
    posts: int,
    robot_rate: float,
    label: str,
    server_pid: int | None,
    *,
    quiet: bool = False,
    latencies: list[float] | None = None,
    form: str = "json",
    poster: RawPoster | None = None,
    barrier: Any = None,
) -> list[int]:
    """`posts` trials posted into consecutive 50-trial sessions (the paper's protocol, 12 arms)
    of one participant; the first 10 posts warm up and are not counted. With a `barrier`
    (``threading.Barrier`` or multiprocessing's), each trial is posted once every party has
    reached it. Returns the ids of the sessions completed."""
    rng = np.random.default_rng(0)
    study = c.post("/api/studies", json={"name": f"bench-post-{label}"}).json()
    pid = c.post("/api/participants", json={"code": f"B-{label}"}).json()["id"]
    c.post(f"/api/participants/{pid}/consent", json={"date": "2026-01-01", "form_version": "1"})
    bodies = [as_form(signals(rng, robot_rate=robot_rate), form) for _ in range(16)]
    headers = {"content-type": FORMS[form]}
    latencies = [] if latencies is None else latencies
    completed: list[int] = []
    done = 0
    cpu0 = 0.0
    while done < posts + 10:
        s = c.post(
            "/api/sessions",
            json={
                "study_id": study["id"],
                "participant_id": pid,
                "seed": done,
                "human_source": {"kind": "external", "e_max": 400.0},
            },
        ).json()
        c.post(f"/api/sessions/{s['id']}/start").raise_for_status()
        for n in range(1, 51):
            if done >= posts + 10:
                c.post(f"/api/sessions/{s['id']}/abort", json={"reason": "benchmark done"})
                break
            body = bodies[done % len(bodies)]
            path = f"/api/sessions/{s['id']}/trials/{n}"
            if barrier is not None:
                barrier.wait()
            t0 = time.perf_counter()
            if poster is None:
                r = c.post(path, content=body, headers=headers)
                status, answer = r.status_code, r.content
            else:
                status, answer = poster.post(path, body, headers["content-type"])
            dt = time.perf_counter() - t0
            if status != 200:
                raise RuntimeError(answer.decode(errors="replace"))
            done += 1
            if n == 50:
                completed.append(s["id"])
            if done == 10 and server_pid is not None:
                cpu0 = cpu_seconds(server_pid)
            if done > 10:  # the first few warm caches and the connection
                latencies.append(dt * 1e3)
    if quiet or server_pid is None:
        return completed
    cpu = (cpu_seconds(server_pid) - cpu0) / len(latencies) * 1e3
    a = np.asarray(latencies)
    print(
        f"POST trial ({form}), 10 s of 60 Hz human signals, robot at {robot_rate:g} Hz "
        f"({len(bodies[0]) / 1024:.0f} KiB body), n={a.size}: "
        f"p50 {np.percentile(a, 50):.1f} ms, p99 {np.percentile(a, 99):.1f} ms, "
        f"max {a.max():.1f} ms; server CPU {cpu:.1f} ms per request ({load()})"
    )
    return completed


def _server_cpu(server_pid: int | None) -> tuple[float, float]:
    """CPU seconds so far of the server with its body workers, and of its main process alone
    (0, 0 without a server)."""
    if server_pid is None:
        return 0.0, 0.0
    return cpu_seconds(server_pid), _own_cpu_seconds(server_pid)


@contextmanager
def _session_client(
    base_url: str, cookies: dict[str, str], poster: str
) -> Iterator[tuple[httpx.Client, RawPoster | None]]:
    """One external session's clients: httpx (it sets the sessions up, and posts the trials
    unless `poster` is "raw") and, for "raw", the `RawPoster` that posts them."""
    raw = RawPoster(base_url, cookies) if poster == "raw" else None
    try:
        with httpx.Client(base_url=base_url, timeout=120, cookies=cookies) as ck:
            yield ck, raw
    finally:
        if raw is not None:
            raw.close()


def _client_posts(
    ck: httpx.Client,
    raw: RawPoster | None,
    posts: int,
    label: str,
    form: str,
    latencies: list[float],
    barrier: Any,
) -> None:
    """One concurrent client's trials (60 Hz bodies), their latencies appended to `latencies`."""
    bench_post(
        ck,
        posts,
        60.0,
        label,
        None,
        quiet=True,
        latencies=latencies,
        form=form,
        poster=raw,
        barrier=barrier,
    )


def _client_process(
    base_url: str,
    cookies: dict[str, str],
    posts: int,
    label: str,
    form: str,
    go: Any,
    out: Any,
    poster: str = "httpx",
    barrier: Any = None,
) -> None:
    """One external session's client in a process of its own: waits for `go`, then puts
    (latencies in ms, its CPU seconds) on `out`. Trials are posted by httpx, or by a
    `RawPoster` (`poster` "raw"; the sessions are still set up through httpx), each once
    every client has reached it when a `barrier` is given."""
    latencies: list[float] = []
    with _session_client(base_url, cookies, poster) as (ck, raw):
        go.wait()
        cpu0 = time.process_time()
        _client_posts(ck, raw, posts, label, form, latencies, barrier)
        out.put((latencies, time.process_time() - cpu0))


def bench_concurrent(
    base_url: str,
    posts: int,
    cookies: httpx.Cookies,
    server_pid: int | None = None,
    n_clients: int = 4,
    form: str = "json",
    clients: str = "processes",
    poster: str = "httpx",
    pace: str = "back-to-back",
) -> dict[str, float]:
    """`n_clients` external sessions (one participant and client each) posting at once, on
    one login (logging in four times at once would meet the login rate limit). Each client
    is a process of its own (`clients` "processes", as separate rigs would be: no client
    waits for another's interpreter lock to read its answer) or a thread of this one
    ("threads", as figures before the option were measured). Each posts its trials through
    httpx or, with `poster` "raw", a `RawPoster`: each its next trial as soon as it has its
    answer (`pace` "back-to-back": the server is never idle, a load far above a lab's) or
    all together, once every client has its answer to the last ("together": four rigs
    finishing a handover at the same moment, the most a lab's trials coincide). The
    server's CPU time is counted over the whole run (session set-up included) per trial
    posted. Returns the figures it prints: p50_ms, p99_ms, max_ms and, with `server_pid`,
    server_cpu_ms (per request)."""
    results: list[list[float]] = []
    client_cpu = 0.0
    jar = {c.name: c.value for c in cookies.jar if c.value is not None}
    if clients == "threads":
        results = [[] for _ in range(n_clients)]
        barrier = threading.Barrier(n_clients) if pace == "together" else None
        cpu0, main0 = _server_cpu(server_pid)
        own0 = time.process_time()

        def run(k: int) -> None:
            with _session_client(base_url, jar, poster) as (ck, raw):
                _client_posts(ck, raw, posts, f"conc{k}-{form}-{pace}", form, results[k], barrier)

        threads = [threading.Thread(target=run, args=(k,)) for k in range(n_clients)]
        for th in threads:
            th.start()
        for th in threads:
            th.join()
        client_cpu = time.process_time() - own0
    else:
        ctx = multiprocessing.get_context("spawn")
        go, out = ctx.Event(), ctx.Queue()
        barrier = ctx.Barrier(n_clients) if pace == "together" else None
        procs = [
            ctx.Process(
                target=_client_process,
                args=(base_url, jar, posts, f"c{k}-{form}-{pace}", form, go, out, poster, barrier),
            )
            for k in range(n_clients)
        ]
        for proc in procs:
            proc.start()
        time.sleep(3.0)  # let every client import and connect before they start together
        cpu0, main0 = _server_cpu(server_pid)
        go.set()
        while len(results) < n_clients:
            try:
                latencies, cpu = out.get(timeout=1.0)
            except queue.Empty:
                failed = [p.exitcode for p in procs if p.exitcode not in (None, 0)]
                if failed:  # a client died (its traceback is above): the others would wait
                    for proc in procs:
                        proc.terminate()
                    raise RuntimeError(f"a client failed (exit code {failed[0]})") from None
                continue
            results.append(latencies)
            client_cpu += cpu
        for proc in procs:
            proc.join()
    a = np.asarray([x for r in results for x in r])
    figures = {
        "p50_ms": float(np.percentile(a, 50)),
        "p99_ms": float(np.percentile(a, 99)),
        "max_ms": float(a.max()),
    }
    cpu = ""
    if server_pid is not None:
        n_posts = n_clients * (posts + 10)
        cpu1, main1 = _server_cpu(server_pid)
        per_post = (cpu1 - cpu0) / n_posts * 1e3
        main = (main1 - main0) / n_posts * 1e3
        client = client_cpu / n_posts * 1e3
        figures["server_cpu_ms"] = per_post
        cpu = (
            f"; server CPU {per_post:.1f} ms ({main:.1f} ms of it in its main process), the "
            f"clients' {client:.1f} ms per request"
        )
    print(
        f"POST trial ({form}), {n_clients} external sessions posting at once (60 Hz, client "
        f"{clients}, {poster}, {pace}), n={a.size}: "
        f"p50 {figures['p50_ms']:.1f} ms, p99 {figures['p99_ms']:.1f} ms, "
        f"max {figures['max_ms']:.1f} ms{cpu} ({load()})"
    )
    return figures


def bench_rescore(c: httpx.Client, session_id: int, db: Database, server_pid: int) -> None:
    with db.read() as s:
        blobs = [
            b
            for (b,) in s.execute(
                select(models.Trial.signals).where(models.Trial.session_id == session_id)
            )
        ]
    times = []
    cpu = []
    for _ in range(3):
        cpu0 = cpu_seconds(server_pid)
        t0 = time.perf_counter()
        r = c.post(f"/api/sessions/{session_id}/rescore", json={})
        times.append(time.perf_counter() - t0)
        cpu.append(cpu_seconds(server_pid) - cpu0)
        r.raise_for_status()
    n = len(r.json()["trials"])
    stored = sum(len(b) for b in blobs)
    legacy = sum(len(compress_json(stored_json(b))) for b in blobs)
    print(
        f"rescore {{}} of a {n}-trial session (robot at 1 kHz): best {min(times):.2f} s, "
        f"worst {max(times):.2f} s, server CPU best {min(cpu):.2f} s; "
        f"its signals stored {stored / 2**20:.1f} MiB "
        f"(as compressed JSON: {legacy / 2**20:.1f} MiB, {legacy / stored:.1f}x)"
    )


def bench_synthetic_storage(n_trials: int) -> None:
    """Raw signals of `n_trials` simulated trials (paper grid, one synthetic person)."""
    from experiment.actions import ActionSpace
    from experiment.protocol import ProtocolConfig
    from server.environments import simulated_environment
    from server.session_config import HumanSourceConfig, SessionConfig

    space = ActionSpace.paper()
    config = SessionConfig(
        1,
        "P-bench",
        ProtocolConfig(n_trials=n_trials, n_priming=space.n_arms),
        space,
        "ucb1-tuned",
        {},
        1,
        HumanSourceConfig(kind="synthetic", profile="typical", seed=3),
        "fast",
    )
    env = simulated_environment(config)
    trials = [
        env.run_trial(k + 1, space.action(k % space.n_arms), pace="fast", on_frame=None).signals
        for k in range(n_trials)
    ]
    legacy = sum(len(compress_json(to_json_bytes(s.to_dict()))) for s in trials)
    layout1 = sum(len(codec_v1.encode_v1(s)) for s in trials)
    for label, encode in (("runner", encode_signals), ("request path", encode_request_signals)):
        binary = 0
        enc = dec = 0.0
        for s in trials:
            t0 = time.perf_counter()
            blob = encode(s)
            t1 = time.perf_counter()
            decode_signals(blob)
            dec += time.perf_counter() - t1
            enc += t1 - t0
            binary += len(blob)
        print(
            f"stored raw signals of {n_trials} simulated trials ({label}): binary "
            f"{binary / 2**20:.2f} MiB, compressed JSON {legacy / 2**20:.2f} MiB "
            f"({legacy / binary:.2f}x smaller), layout 1 {layout1 / 2**20:.2f} MiB "
            f"({legacy / layout1:.2f}x); encode {enc / n_trials * 1e3:.1f} ms, "
            f"decode {dec / n_trials * 1e3:.1f} ms per trial ({load()})"
        )


def fill_study(db: Database, n_sessions: int, n_trials: int, owner: str | None = None) -> int:
    """A study of `n_sessions` completed sessions × `n_trials` scored trials (bulk insert),
    owned by the user named `owner` if given (else only an administrator sees it)."""
    rng = np.random.default_rng(1)
    now = utcnow()
    with db.write() as s:
        study = models.Study(
            name="bench-export",
            protocol={"n_trials": n_trials, "n_priming": 12},
            action_space={
                "betas": [0.5236, 1.5708, 2.618],
                "distances": [0.3, 0.45],
                "durations": [5.0, 8.0],
            },
            policy_name="ucb1-tuned",
            policy_params={},
            scoring_params={"weights": [1 / 3] * 3},
        )
        s.add(study)
        s.flush()
        if owner is not None:
            user_id = s.execute(select(models.User.id).where(models.User.username == owner))
            s.add(models.StudyMember(study_id=study.id, user_id=user_id.scalar_one(), role="owner"))
        participants = [models.Participant(code=f"E{i:05d}") for i in range(n_sessions)]
        s.add_all(participants)
        s.flush()
        sessions = [
            models.Session(
                study_id=study.id,
                participant_id=p.id,
                status="completed",
                protocol=study.protocol,
                action_space=study.action_space,
                policy_name="ucb1-tuned",
                policy_params={},
                seed=i,
                human_source="external",
                pace="fast",
                scoring_params=study.scoring_params,
                e_max=300.0,
                protocol_state={},
                finished_at=now,
            )
            for i, p in enumerate(participants)
        ]
        s.add_all(sessions)
        s.flush()
        rows = []
        for sess in sessions:
            x = rng.uniform(0, 1, (n_trials, 7))
            for k in range(n_trials):
                rows.append(
                    {
                        "session_id": sess.id,
                        "number": k + 1,
                        "phase": "priming" if k < 12 else "learning",
                        "arm": k % 12,
                        "beta": 0.5236,
                        "distance": 0.3,
                        "duration": 5.0,
                        "source": "signals",
                        "tau_raw": float(x[k, 0]),
                        "tau": float(x[k, 0]),
                        "mean_attention": float(x[k, 1]),
                        "min_posture": float(x[k, 2]),
                        "t_min_posture": 1.5,
                        "energy": 100.0 * float(x[k, 3]),
                        "energy_cost_raw": float(x[k, 4]),
                        "c_cognitive": float(x[k, 5]),
                        "c_physical": float(x[k, 2]),
                        "c_energy": float(x[k, 4]),
                        "reward": float(x[k, 6]),
                        "weights": [1 / 3, 1 / 3, 1 / 3],
                        "finished_at": now,
                    }
                )
        s.execute(models.Trial.__table__.insert(), rows)
        s.commit()
        return study.id


def bench_export(c: httpx.Client, study_id: int, n_rows: int) -> None:
    t0 = time.perf_counter()
    size = 0
    lines = 0
    with c.stream("GET", f"/api/export/studies/{study_id}.csv") as r:
        r.raise_for_status()
        for chunk in r.iter_bytes():
            size += len(chunk)
            lines += chunk.count(b"\n")
    dt = time.perf_counter() - t0
    assert lines == n_rows + 1, (lines, n_rows)
    print(f"CSV export of {n_rows:,} trial rows ({size / 2**20:.1f} MiB): {dt:.2f} s")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--database-url", default=None)
    ap.add_argument("--posts", type=int, default=400)
    ap.add_argument("--sessions", type=int, default=1000)
    ap.add_argument("--trials", type=int, default=50)
    ap.add_argument("--concurrent-posts", type=int, default=400)
    ap.add_argument("--synthetic-trials", type=int, default=50)
    ap.add_argument("--only", nargs="+", choices=PARTS, default=list(PARTS))
    ap.add_argument("--forms", nargs="+", choices=list(FORMS), default=list(FORMS))
    ap.add_argument("--http", choices=["h11", "httptools"], default=None)
    ap.add_argument("--loop", choices=["asyncio", "uvloop"], default=None)
    ap.add_argument("--clients", choices=["processes", "threads"], default="processes")
    ap.add_argument(
        "--poster",
        choices=["httpx", "raw"],
        default="httpx",
        help="how the concurrent clients post trials (raw: `RawPoster`, the least client CPU)",
    )
    ap.add_argument(
        "--pace",
        nargs="+",
        choices=["back-to-back", "together"],
        default=["back-to-back"],
        help="when the concurrent clients post (see bench_concurrent); several run in turn",
    )
    ap.add_argument(
        "--body-workers", type=int, default=None, help="the server's (default: its own choice)"
    )
    args = ap.parse_args()
    only = set(args.only)
    if args.synthetic_trials and "storage" in only:
        bench_synthetic_storage(args.synthetic_trials)
    if not only - {"storage"}:
        return
    tmp = tempfile.TemporaryDirectory()
    url = args.database_url or f"sqlite:///{tmp.name}/bench.db"
    db = Database(url)
    migrate.upgrade(db.engine)
    create_user(db, Passwords(), USER, PASSWORD)
    study_id = fill_study(db, args.sessions, args.trials, owner=USER) if "export" in only else 0
    port = free_port()
    proc = start_server(url, port, args.http, args.body_workers, args.loop)
    workers = "the default" if args.body_workers is None else args.body_workers
    print(f"server: body workers {workers}")
    print(host_line(), "(before)")
    try:
        with httpx.Client(base_url=f"http://127.0.0.1:{port}", timeout=120) as c:
            c.post(
                "/api/auth/login", json={"username": USER, "password": PASSWORD}
            ).raise_for_status()
            if "post" in only:
                for form in args.forms:
                    bench_post(c, args.posts, 60.0, f"60hz-{form}", proc.pid, form=form)
            done: list[int] = []
            if only & {"post", "rescore"}:
                for form in args.forms:
                    done = bench_post(
                        c, max(50, args.posts // 8), 1000.0, f"1khz-{form}", proc.pid, form=form
                    )
            if "concurrent" in only:
                for pace in args.pace:
                    for form in args.forms:
                        bench_concurrent(
                            f"http://127.0.0.1:{port}",
                            args.concurrent_posts,
                            c.cookies,
                            proc.pid,
                            form=form,
                            clients=args.clients,
                            poster=args.poster,
                            pace=pace,
                        )
            if done and "rescore" in only:
                bench_rescore(c, done[0], db, proc.pid)
            if "export" in only:
                bench_export(c, study_id, args.sessions * args.trials)
        print(host_line(), "(after)")
    finally:
        stop_process(proc, timeout_s=60.0)
        db.dispose()
        tmp.cleanup()


if __name__ == "__main__":
    main()
