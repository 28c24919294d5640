"""Worker processes that read, encode and score posted raw-signal trial bodies.

A trial POST of 10 s of 60 Hz signals costs the serving process about 12 ms of CPU, more than
half of it in steps that need nothing but the body and the session's scoring settings: reading
it into checked arrays (the fast paths of `server.schemas.signals_json` and
`server.schemas.signals_msgpack`), encoding them for storage (`server.db.codec`, the request
path's settings) and scoring them (`experiment.metrics.score_trial`). Python runs one thread
at a time per process, so with several labs posting at once every request would queue behind
the others on one core, however many the machine has. `BodyWorkers` runs those steps in worker
processes (`Settings.body_workers`) while the serving process records other trials; the
recording transaction itself (lock, policy update, store, commit) stays in the serving
process, which owns the sessions' engines.

`prepare(raw, msgpack, scoring)` is what a worker runs: the fast path and, when it accepts the
body, the stored encoding, the body's SHA-256 and, given the session's scoring configuration
(that of the engine kept for the session, `EngineCache.scoring_of`), the trial's metrics, with
the functions the serving process would call (so the same bytes and numbers; the recording
uses the metrics only if the engine that records the trial has that very configuration, else
it scores the signals itself). It gives None when the fast path is not sure of the body; the
route then reads the body itself on its checked path, which names what is wrong. So a worker
never decides a refusal, and every answer is the one the serving process alone would give.

`BodyWorkers.prepare` is called on a request's thread, inside `BodyWorkers.request()` (which
counts the trial posts being handled). A body goes to a worker only while another trial post is
being handled too: alone, the serving process reads it faster itself (sending a 60 Hz body and
its arrays through a pipe costs about 1–2 ms, which concurrency repays and a lone request does
not). It takes an idle worker and waits for its answer on a pipe (the thread releases the
interpreter while it waits). With every worker busy it waits up to `IDLE_WAIT_S` for one to
become idle (a worker reads a 10 s, 60 Hz body in about 3–8 ms), and only then gives None, so
that the serving process reads that body itself: its interpreter, which every post's recording
needs, takes a body only when the workers are that far behind. (Measured on 2 cores, two
workers, four sessions posting at once: p99 5–8 ms lower than reading a body in place as soon
as both workers are busy; `benchmarks/bench_api.py`.) Only bodies of at least `MIN_BYTES` go
to a worker (a three-scores body is read faster than it is sent), and none that spells
``t_end``: a live session's robot series (`LiveTrialBody`), which only the serving process can
read against its streams.

Workers are started with ``spawn`` (a fresh interpreter: the server's threads, locks and
database connections are not copied into it) when the app starts, and stopped when it stops.
``spawn`` imports the program's main module again in each worker, so a script that builds and
serves the app at import time must do so under ``if __name__ == "__main__":`` (`cohand serve`
and ``uvicorn server.app:create_app --factory`` do), or set ``COHAND_BODY_WORKERS=0``.
A worker that dies (killed, out of memory) or does not answer within `ANSWER_TIMEOUT_S` is
stopped; the request that met it is read in the serving process and a new worker is started in
the background for the next ones.
"""

from __future__ import annotations

import contextlib
import hashlib
import logging
import pickle
import queue
import signal
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from multiprocessing import get_context
from multiprocessing.connection import Connection
from multiprocessing.process import BaseProcess

from experiment.metrics import ScoringConfig, TrialMetrics, score_trial
from experiment.signals import TrialSignals
from server.blas import single_threaded_blas
from server.db.codec import encode_request_signals
from server.schemas.signals_json import fast_signals
from server.schemas.signals_msgpack import fast_signals_msgpack

log = logging.getLogger(__name__)

MIN_BYTES = 16 * 1024
"""Smaller bodies are read in the serving process (sending them costs more than reading)."""
LIVE_MARKER = b"t_end"
"""Bodies containing this text are read in the serving process (live trials' robot series)."""
IDLE_WAIT_S = 0.05
"""How long a trial post waits for a busy worker to become idle before reading its body itself."""
START_TIMEOUT_S = 60.0
ANSWER_TIMEOUT_S = 30.0
_READY = b"ready"


@dataclass(frozen=True)
class PreparedBody:
    """A raw-signals body read and encoded by a worker.

    Attributes:
        signals: the checked signals (as the fast path gives them).
        blob: their stored form (`encode_request_signals`).
        sha256: hex SHA-256 of the posted bytes (recognises a re-post).
        metrics: `score_trial(signals, scoring)` for the `scoring` given to `prepare`; None
            without one, or when the signals do not suit it (the recording then scores them
            and meets the error itself).
    """

    signals: TrialSignals
    blob: bytes
    sha256: str
    metrics: TrialMetrics | None = None


def prepare(raw: bytes, msgpack: bool, scoring: ScoringConfig | None = None) -> PreparedBody | None:
    """Read `raw` on the fast path (JSON, or MessagePack when `msgpack`), encode it for storage
    and score it with `scoring` if given; None when the fast path does not accept the body."""
    signals = fast_signals_msgpack(raw) if msgpack else fast_signals(raw)
    if signals is None:
        return None
    metrics = None
    if scoring is not None:
        with contextlib.suppress(ValueError):  # e.g. joints other than the configuration's
            metrics = score_trial(signals, scoring)
    return PreparedBody(
        signals, encode_request_signals(signals), hashlib.sha256(raw).hexdigest(), metrics
    )


def wanted(raw: bytes) -> bool:
    """Whether a body is worth sending to a worker (see the module doc)."""
    return len(raw) >= MIN_BYTES and LIVE_MARKER not in raw


def _serve(conn: Connection) -> None:
    """A worker's loop: a request is two messages, the pickled (msgpack, the scoring
    configuration's `to_dict()` or None) and the body; the answer is the pickled `prepare`
    result (None also when it failed: the serving process then meets the failure itself).
    Ends when the serving process closes its end."""
    single_threaded_blas()  # as in the serving process (the same sums, no spinning threads)
    # Ctrl-C in a terminal reaches the whole process group: the serving process stops its
    # workers itself (by closing their pipes) once its requests are done.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    conn.send_bytes(_READY)
    while True:
        try:
            msgpack, scoring = pickle.loads(conn.recv_bytes())
            raw = conn.recv_bytes()
        except (EOFError, OSError):
            return
        try:
            config = None if scoring is None else ScoringConfig.from_dict(scoring)
            answer = prepare(raw, msgpack, config)
        except Exception:  # the serving process reads the body again and meets it itself
            answer = None
        conn.send_bytes(pickle.dumps(answer, protocol=pickle.HIGHEST_PROTOCOL))


@dataclass
class _Worker:
    process: BaseProcess
    conn: Connection

    def stop(self) -> None:
        self.conn.close()
        self.process.join(timeout=5.0)
        if self.process.is_alive():
            self.process.kill()
            self.process.join(timeout=5.0)


def _spawn() -> _Worker:
    """Start one worker and wait until it is ready."""
    ctx = get_context("spawn")
    ours, theirs = ctx.Pipe(duplex=True)
    process = ctx.Process(target=_serve, args=(theirs,), name="cohand-body-worker", daemon=True)
    process.start()
    theirs.close()
    worker = _Worker(process, ours)
    try:
        if not ours.poll(START_TIMEOUT_S) or ours.recv_bytes() != _READY:
            raise RuntimeError("a body worker did not start")
    except BaseException:
        worker.stop()
        raise
    return worker


class BodyWorkers:
    """`count` worker processes for `prepare` (none with `count` 0: every body is read in the
    serving process). Thread-safe; `start` and `stop` bracket the app's life."""

    def __init__(self, count: int, share_from: int = 2, wait_s: float = IDLE_WAIT_S) -> None:
        """`share_from`: a body goes to a worker only while at least this many trial posts are
        being handled (`request`), its own included; 1: every body worth sending. `wait_s`:
        how long a body waits for a busy worker (0: it is read in place at once)."""
        if count < 0:
            raise ValueError(f"count: must be >= 0, got {count}")
        if share_from < 1:
            raise ValueError(f"share_from: must be >= 1, got {share_from}")
        if not 0.0 <= wait_s <= ANSWER_TIMEOUT_S:
            raise ValueError(f"wait_s: must lie in [0, {ANSWER_TIMEOUT_S}] s, got {wait_s}")
        self.count = count
        self.share_from = share_from
        self.wait_s = wait_s
        self._active = 0
        self.sent = 0  # bodies answered by a worker
        self.restarts = 0  # workers started anew after one died
        self._idle: queue.SimpleQueue[_Worker] = queue.SimpleQueue()
        self._all: list[_Worker] = []
        self._lock = threading.Lock()
        self._running = False

    def start(self) -> None:
        """Start the workers and wait until each is ready (so the first trial does not wait
        for an interpreter to start). Workers that cannot start are logged and left out."""
        with self._lock:
            self._running = True
        for _ in range(self.count):
            self._add()

    def _add(self) -> None:
        try:
            worker = _spawn()
        except Exception:
            log.exception("a body worker did not start; trial bodies are read in-process")
            return
        with self._lock:
            if not self._running:
                worker.stop()
                return
            self._all.append(worker)
        self._idle.put(worker)

    def stop(self) -> None:
        """Stop every worker (one reading a body finishes it first, within a few seconds)."""
        with self._lock:
            self._running = False
            workers, self._all = self._all, []
        while not self._idle.empty():
            self._idle.get_nowait()
        for worker in workers:
            worker.stop()

    def pids(self) -> list[int]:
        """The running workers' process ids."""
        with self._lock:
            return sorted(w.process.pid for w in self._all if w.process.pid is not None)

    @contextlib.contextmanager
    def request(self) -> Iterator[None]:
        """Bracket the handling of one trial post (counted for `share_from`)."""
        with self._lock:
            self._active += 1
        try:
            yield
        finally:
            with self._lock:
                self._active -= 1

    def prepare(
        self, raw: bytes, msgpack: bool, scoring: ScoringConfig | None = None
    ) -> PreparedBody | None:
        """`prepare(raw, msgpack, scoring)` in an idle worker, blocking until it answers; None
        when the request is the only one (`share_from`), no worker became idle within
        `wait_s` (none waited for when none is running), the body is not worth sending
        (`wanted`), the fast path did not accept it, or the worker failed (then a new one is
        started in the background)."""
        if self._active < self.share_from or not wanted(raw):
            return None
        try:
            worker = self._idle.get_nowait()
        except queue.Empty:
            # (`_all` read without the lock: at worst one post waits, or does not, in vain)
            if not self._all or self.wait_s <= 0.0:
                return None
            try:
                worker = self._idle.get(timeout=self.wait_s)
            except queue.Empty:
                return None
        # the configuration travels as its plain form (ScoringConfig holds a read-only mapping)
        header = (msgpack, None if scoring is None else scoring.to_dict())
        try:
            worker.conn.send_bytes(pickle.dumps(header, pickle.HIGHEST_PROTOCOL))
            worker.conn.send_bytes(raw)
            if not worker.conn.poll(ANSWER_TIMEOUT_S):
                raise TimeoutError("a body worker did not answer")
            answer = pickle.loads(worker.conn.recv_bytes())
        except (OSError, EOFError, TimeoutError, pickle.UnpicklingError):
            log.warning("a body worker failed; reading this trial body in-process")
            self._retire(worker)
            return None
        self._idle.put(worker)
        with self._lock:
            self.sent += 1
        assert answer is None or isinstance(answer, PreparedBody)
        return answer

    def _retire(self, worker: _Worker) -> None:
        with self._lock:
            if worker not in self._all:
                return
            self._all.remove(worker)
            running = self._running
            self.restarts += 1
        worker.stop()
        if running:
            threading.Thread(target=self._add, name="cohand-body-worker-start", daemon=True).start()
