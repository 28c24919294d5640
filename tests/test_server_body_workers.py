"""Body worker processes (`server.body_workers`): a trial body read and encoded in a worker is
stored and answered exactly as the serving process alone would store and answer it; refusals
stay the serving process's; a killed worker costs no trial and is replaced; the workers stop
with the app."""

from __future__ import annotations

import hashlib
import math
import os
import pickle
import queue
import signal
import threading
import time
from typing import Any

import msgspec
import pytest
from fastapi import HTTPException
from pydantic import ValidationError

from server.body_workers import MIN_BYTES, BodyWorkers, PreparedBody, _Worker, prepare, wanted
from server.db.codec import encode_request_signals
from server.routes.external import parse_trial_body
from server.settings import MAX_DEFAULT_BODY_WORKERS, Settings, default_body_workers
from tests.test_server_external import hand_signals
from tests.test_server_msgpack import stored_blobs

MSGPACK = {"content-type": "application/msgpack"}


def long_hand_signals(n: int = 600, t_human_start: float = 2.0) -> dict[str, Any]:
    """`hand_signals` sampled n times over the same 2 s: every sample is the same, so every
    metric is still the one worked by hand there (τ = 0.4, Λ = 1, C_physical = 1, E = 2 W ×
    2 s = 4 J), and the JSON is large enough to go to a worker."""
    base = hand_signals(t_human_start)
    t = [2.0 * k / (n - 1) for k in range(n)]
    out = {key: [base[key][0]] * n for key in ("head_pos", "head_quat", "object_pos")}
    out["joint_angles"] = {j: [q[0]] * n for j, q in base["joint_angles"].items()}
    out |= {"t": t, "robot_t": t, "robot_tau": [[1.0]] * n, "robot_qd": [[2.0]] * n}
    return {**base, **out}


def _raw(body: dict[str, Any], form: str) -> bytes:
    return msgspec.msgpack.encode(body) if form == "msgpack" else msgspec.json.encode(body)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie (exited, not yet reaped) still answers signal 0
    with open(f"/proc/{pid}/stat") as fh:
        return fh.read().rsplit(")", 1)[1].split()[0] != "Z"


@pytest.mark.parametrize("form", ["json", "msgpack"])
def test_prepare_gives_what_the_serving_process_would(form: str) -> None:
    raw = _raw(long_hand_signals(), form)
    assert len(raw) >= MIN_BYTES and wanted(raw)
    got = prepare(raw, form == "msgpack")
    assert got is not None
    here = parse_trial_body(raw, "application/msgpack" if form == "msgpack" else "application/json")
    assert here.signals is not None
    assert got.sha256 == here.sha256 == hashlib.sha256(raw).hexdigest()
    assert got.blob == encode_request_signals(here.signals)
    for key, value in here.signals.to_dict().items():
        assert got.signals.to_dict()[key] == value, key


@pytest.mark.parametrize(
    "body",
    [
        {"c_cognitive": 0.5, "c_physical": 0.5, "c_energy": 0.5, "meta": {"pad": "x" * MIN_BYTES}},
        {**long_hand_signals(), "t": ["0.0"] + long_hand_signals()["t"][1:]},  # a number as text
        {**long_hand_signals(), "surplus": 1},  # an unknown field
    ],
    ids=["scores", "text-number", "unknown-field"],
)
def test_prepare_leaves_every_other_body_to_the_checked_path(body: dict[str, Any]) -> None:
    assert prepare(_raw(body, "json"), False) is None
    assert prepare(_raw(body, "msgpack"), True) is None


def test_small_and_live_bodies_are_not_sent() -> None:
    assert not wanted(msgspec.json.encode(hand_signals()))  # 3 samples: read in place
    live = {**long_hand_signals(), "t_end": 3.0}
    assert not wanted(msgspec.json.encode(live))  # a live trial's robot series


def test_the_default_count_follows_the_cores(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(os, "sched_getaffinity", lambda _pid: {0})
    assert default_body_workers() == 0
    monkeypatch.setattr(os, "sched_getaffinity", lambda _pid: {0, 1})
    assert default_body_workers() == 2
    monkeypatch.setattr(os, "sched_getaffinity", lambda _pid: {0, 1, 2})
    assert default_body_workers() == 3
    monkeypatch.setattr(os, "sched_getaffinity", lambda _pid: set(range(16)))
    assert default_body_workers() == MAX_DEFAULT_BODY_WORKERS == 4
    monkeypatch.setenv("COHAND_BODY_WORKERS", "3")
    assert Settings().body_workers == 3
    monkeypatch.setenv("COHAND_BODY_WORKERS", "-1")
    with pytest.raises(ValidationError, match="body_workers"):
        Settings()
    with pytest.raises(ValueError, match="count"):
        BodyWorkers(-1)


@pytest.fixture
def worker_client(make_client: Any) -> Any:
    """A logged-in client of an app with one body worker that reads every large body, even
    of a trial posted alone."""
    from server.users import create_user
    from tests.conftest import EXPERIMENTER

    c = make_client(body_workers=1)
    ctx = c.app.state.ctx
    ctx.bodies.share_from = 1  # these tests post one trial at a time
    create_user(ctx.database, ctx.passwords, *EXPERIMENTER)
    r = c.post("/api/auth/login", json={"username": EXPERIMENTER[0], "password": EXPERIMENTER[1]})
    assert r.status_code == 200, r.text
    return c


def _new_session(client: Any, code: str) -> int:
    study = client.post(
        "/api/studies",
        json={
            "name": f"study-{code}",
            "action_space": {"betas": [0.5236], "distances": [0.45], "durations": [5.0]},
            "protocol": {"n_trials": 5},
        },
    ).json()["id"]
    pid = client.post("/api/participants", json={"code": code}).json()["id"]
    consent = {"date": "2026-01-15", "form_version": "1"}
    client.post(f"/api/participants/{pid}/consent", json=consent)
    s = client.post(
        "/api/sessions",
        json={
            "study_id": study,
            "participant_id": pid,
            "seed": 7,
            "human_source": {"kind": "external", "e_max": 8.0},
        },
    ).json()["id"]
    assert client.post(f"/api/sessions/{s}/start").status_code == 200
    return s


def test_a_trial_read_by_a_worker_is_stored_and_scored_as_in_process(worker_client) -> None:
    c = worker_client
    bodies = worker_client.app.state.ctx.bodies
    assert len(bodies.pids()) == 1 and bodies.pids()[0] != os.getpid()
    for form in ("json", "msgpack"):
        s = _new_session(c, f"P-{form}")
        raws = [_raw(long_hand_signals(t_human_start=h), form) for h in (2.0, 1.0)]
        headers = MSGPACK if form == "msgpack" else {"content-type": "application/json"}
        sent = bodies.sent
        answers = []
        for n, raw in enumerate(raws, start=1):
            r = c.post(f"/api/sessions/{s}/trials/{n}", content=raw, headers=headers)
            assert r.status_code == 200, r.text
            answers.append(r.json())
        assert bodies.sent == sent + 2  # both read by the worker
        m = answers[0]["metrics"]
        assert m["tau"] == pytest.approx(0.4)  # (2 − 0) / 5 (Eq. 2)
        assert m["c_physical"] == pytest.approx(1.0)  # every DoF at mid-range (Eqs. 6, 7, 12)
        assert m["energy"] == pytest.approx(4.0)  # 2 W over 2 s (Eqs. 8, 9)
        assert answers[1]["metrics"]["tau"] == pytest.approx(0.2)
        # stored exactly as the serving process itself encodes the same body
        here = [parse_trial_body(raw, headers["content-type"]).signals for raw in raws]
        want = [encode_request_signals(x) for x in here if x is not None]
        assert stored_blobs(c, s) == want
        # a re-post of the same bytes is the same trial
        again = c.post(f"/api/sessions/{s}/trials/2", content=raws[1], headers=headers)
        assert again.status_code == 200 and again.json() == answers[1]
        other = c.post(f"/api/sessions/{s}/trials/2", content=raws[0], headers=headers)
        assert other.status_code == 409 and other.json()["code"] == "trial_conflict"


def test_a_refusal_is_the_serving_processs_own(worker_client, make_client) -> None:
    s = _new_session(worker_client, "P-bad")
    body = long_hand_signals()
    body["robot_qd"] = [[2.0]] * 599 + [[math.inf]]  # JSON cannot say inf: 1e400 below
    raw = msgspec.json.encode(body).replace(b"Infinity", b"1e400")
    sent = worker_client.app.state.ctx.bodies.sent
    r = worker_client.post(
        f"/api/sessions/{s}/trials/1", content=raw, headers={"content-type": "application/json"}
    )
    assert worker_client.app.state.ctx.bodies.sent == sent + 1  # the worker said "not sure"
    assert r.status_code == 422
    with pytest.raises(HTTPException) as here:
        parse_trial_body(raw)
    assert r.json()["detail"] == here.value.detail
    assert worker_client.get(f"/api/sessions/{s}").json()["completed_trials"] == 0


def test_a_killed_worker_costs_no_trial_and_is_replaced(worker_client) -> None:
    c = worker_client
    bodies = c.app.state.ctx.bodies
    s = _new_session(c, "P-kill")
    (pid,) = bodies.pids()
    os.kill(pid, signal.SIGKILL)
    deadline = time.monotonic() + 30
    while _alive(pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    raw = _raw(long_hand_signals(), "json")
    json_type = {"content-type": "application/json"}
    r = c.post(f"/api/sessions/{s}/trials/1", content=raw, headers=json_type)
    assert r.status_code == 200, r.text  # read in the serving process
    assert r.json()["metrics"]["energy"] == pytest.approx(4.0)
    assert bodies.restarts == 1
    deadline = time.monotonic() + 60
    while not bodies.pids() and time.monotonic() < deadline:
        time.sleep(0.05)
    (new_pid,) = bodies.pids()
    assert new_pid != pid
    sent = bodies.sent
    raw = _raw(long_hand_signals(t_human_start=1.0), "json")
    r = c.post(f"/api/sessions/{s}/trials/2", content=raw, headers=json_type)
    assert r.status_code == 200, r.text
    assert bodies.sent == sent + 1  # the new worker read it
    assert c.get(f"/api/sessions/{s}").json()["completed_trials"] == 2


def test_the_workers_stop_with_the_app(worker_client, make_client) -> None:
    pids = worker_client.app.state.ctx.bodies.pids()
    assert pids and all(_alive(p) for p in pids)
    make_client.close(worker_client)
    assert not any(_alive(p) for p in pids)


def test_a_lone_trial_post_is_read_in_place(worker_client) -> None:
    """By default a body goes to a worker only while another trial post is being handled."""
    bodies = worker_client.app.state.ctx.bodies
    bodies.share_from = 2
    raw = _raw(long_hand_signals(), "json")
    sent = bodies.sent
    with bodies.request():
        assert bodies.prepare(raw, False) is None  # alone: read in the serving process
        assert bodies.sent == sent
        with bodies.request():  # another trial post under way
            got = bodies.prepare(raw, False)
    assert got is not None and got.sha256 == hashlib.sha256(raw).hexdigest()
    assert bodies.sent == sent + 1


def test_a_worker_scores_a_body_for_the_sessions_kept_engine(worker_client, monkeypatch) -> None:
    """From the second trial on (an engine is kept for the session), the worker scores the body
    too: the serving process does not score it again, and the metrics are those worked by
    hand; a trial whose engine is rebuilt is scored in the serving process."""
    import experiment.session

    c = worker_client
    s = _new_session(c, "P-score")
    calls = []
    real = experiment.session.score_trial
    monkeypatch.setattr(experiment.session, "score_trial", lambda *a: calls.append(1) or real(*a))
    json_type = {"content-type": "application/json"}
    url = f"/api/sessions/{s}/trials"
    r = c.post(f"{url}/1", content=_raw(long_hand_signals(), "json"), headers=json_type)
    assert r.status_code == 200 and len(calls) == 1  # no engine kept yet: scored here
    r = c.post(
        f"{url}/2", content=_raw(long_hand_signals(t_human_start=1.0), "json"), headers=json_type
    )
    assert r.status_code == 200, r.text
    assert len(calls) == 1  # scored by the worker
    m = r.json()["metrics"]
    # exactly the metrics the serving process computes with the session's configuration
    body = parse_trial_body(_raw(long_hand_signals(t_human_start=1.0), "json")).signals
    assert body is not None
    here = real(body, c.app.state.ctx.trials.engines.scoring_of(s))
    assert {k: m[k] for k in here.to_dict() if k != "weights"} == {
        k: v for k, v in here.to_dict().items() if k != "weights"
    }
    assert m["tau"] == pytest.approx(0.2) and m["energy"] == pytest.approx(4.0)
    assert m["c_physical"] == pytest.approx(1.0)
    c.app.state.ctx.trials.engines.forget(s)  # the next trial rebuilds its engine
    r = c.post(
        f"{url}/3", content=_raw(long_hand_signals(t_human_start=3.0), "json"), headers=json_type
    )
    assert r.status_code == 200 and len(calls) == 2
    assert r.json()["metrics"]["tau"] == pytest.approx(0.6)


class _AnsweringConn:
    """The serving process's end of a worker's pipe, answering `prepare` itself."""

    def __init__(self) -> None:
        self.sent: list[bytes] = []

    def send_bytes(self, data: bytes) -> None:
        self.sent.append(data)

    def poll(self, timeout: float) -> bool:
        return True

    def recv_bytes(self) -> bytes:
        return pickle.dumps(prepare(self.sent[-1], False))


def _pool(wait_s: float, *, workers: int = 1) -> tuple[BodyWorkers, list[_Worker]]:
    """A pool of `workers` stand-in workers, all busy (none idle), and every post shared."""
    pool = BodyWorkers(workers, share_from=1, wait_s=wait_s)
    made = [_Worker(None, _AnsweringConn()) for _ in range(workers)]  # type: ignore[arg-type]
    pool._all.extend(made)
    return pool, made


def test_a_body_waits_for_a_busy_worker_to_become_idle() -> None:
    pool, (worker,) = _pool(wait_s=5.0)
    raw = _raw(long_hand_signals(), "json")
    timer = threading.Timer(0.05, pool._idle.put, [worker])  # the worker finishes its body
    timer.start()
    with pool.request():
        answer = pool.prepare(raw, False)
    timer.join()
    assert isinstance(answer, PreparedBody) and pool.sent == 1
    assert answer.sha256 == hashlib.sha256(raw).hexdigest()
    assert pool._idle.get_nowait() is worker  # given back for the next body


def test_a_body_is_read_in_place_when_no_worker_frees_up_in_time() -> None:
    pool, _ = _pool(wait_s=0.01)
    with pool.request():
        assert pool.prepare(_raw(long_hand_signals(), "json"), False) is None
    assert pool.sent == 0


class _NoWaiting:
    """An idle-worker queue that is empty and fails the test if anyone waits on it."""

    def get_nowait(self) -> Any:
        raise queue.Empty

    def get(self, timeout: float | None = None) -> Any:
        raise AssertionError(f"waited {timeout} s for a worker")


@pytest.mark.parametrize(("workers", "wait_s"), [(0, 5.0), (1, 0.0)])
def test_nothing_is_waited_for_without_a_running_worker_or_a_wait(
    workers: int, wait_s: float
) -> None:
    pool, _ = _pool(wait_s, workers=workers)
    pool._idle = _NoWaiting()  # type: ignore[assignment]
    with pool.request():
        assert pool.prepare(_raw(long_hand_signals(), "json"), False) is None


@pytest.mark.parametrize("wait_s", [-0.1, math.nan, 31.0])
def test_a_wait_outside_its_range_is_refused(wait_s: float) -> None:
    with pytest.raises(ValueError, match="wait_s"):
        BodyWorkers(1, wait_s=wait_s)
