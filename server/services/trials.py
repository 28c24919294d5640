"""Recording one trial: the single path shared by the session runner, external mode and live.

`TrialService.record` does, in ONE write transaction:

1. lock the session row (``SELECT ... FOR UPDATE`` on PostgreSQL);
2. check the trial number against the protocol (`ProtocolCompleteError` past its end), a trial
   already stored (the submission's `same_as` decides between the stored answer and
   `TrialConflictError`), the session's status (`SessionNotRunningError`) and the order
   (`TrialOutOfOrderError`);
3. take the session's engine (the one that recorded its previous trial in this process when
   the stored state provably is what that engine wrote, `server.services.engine_cache`; else
   rebuilt from the stored policy and protocol state) and score the trial: raw signals with
   the session's ScoringConfig (Eqs. 2–13), or the three scores a lab computed itself with
   the session's own weights (Eq. 10);
4. store the trial, the policy state after it and the protocol state (and apply a pause asked
   for while the trial ran), then commit, and keep the engine for the session's next trial;

and only after the commit publishes the trial (and a status change) to the event hub.

On SQLite the service also queues its own write transactions on an in-process lock. SQLite
admits one writer at a time and a connection that finds the database locked polls for it,
sleeping 1, 2, 5, 10, ... up to 100 ms between tries (its default busy handler), so with several
external sessions posting at once a trial would wait for a poll long after the lock was
free; a lock of the process wakes the next trial as soon as the previous one committed. Other
writers (session starts, the live receivers) still meet the busy timeout as before.
PostgreSQL locks only the session's own row, so trials of different sessions commit side by
side there.

Errors are the exceptions below (all `TrialError`); the routes turn them into HTTP answers
with their codes, the runner drops a trial whose session stopped running.
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from datetime import datetime
from typing import Literal

from pydantic import JsonValue
from sqlalchemy.orm import Session as DBSession

from experiment.actions import Action
from experiment.metrics import ScoringConfig, TrialMetrics
from experiment.protocol import ProtocolConfig, SessionStatus
from experiment.session import SessionEngine, TrialResult
from experiment.signals import TrialSignals
from server import audit, session_store
from server.db import models
from server.db.engine import Database
from server.pubsub import EventHub
from server.serializers import JsonObject, status_payload, trial_payload
from server.services.engine_cache import EngineCache

TrialSource = Literal["simulated", "signals", "scores"]
SignalsFor = Callable[[DBSession, models.Session, Action], TrialSignals]
"""Makes a trial's raw signals once its action is known (a live trial is cut from the
streams for the planned duration), inside the recording transaction."""


class TrialError(Exception):
    """A trial that cannot be recorded; `str()` is the reason for a person, `code` the
    machine-readable one (`server.errors.ERROR_CODES`) and `fields` what goes with it."""

    code = "conflict"

    @property
    def fields(self) -> dict[str, JsonValue]:
        return {}


class SessionNotFoundError(TrialError):
    code = "not_found"

    def __init__(self, session_id: int) -> None:
        super().__init__(f"session {session_id} not found")
        self.session_id = session_id


class SessionNotRunningError(TrialError):
    code = "session_not_running"

    def __init__(self, session_id: int, status: str) -> None:
        super().__init__(f"session {session_id} is {status}, not running")
        self.status = status

    @property
    def fields(self) -> dict[str, JsonValue]:
        return {"status": self.status}


class TrialOutOfOrderError(TrialError):
    code = "trial_out_of_order"

    def __init__(self, next_trial: int | None) -> None:
        super().__init__(f"trials are posted in order: the next one is {next_trial}")
        self.next_trial = next_trial

    @property
    def fields(self) -> dict[str, JsonValue]:
        return {"next_trial": self.next_trial}


class ProtocolCompleteError(TrialError):
    code = "protocol_complete"

    def __init__(self, number: int, n_trials: int) -> None:
        super().__init__(f"trial {number} lies past the protocol (trials 1..{n_trials})")
        self.n_trials = n_trials

    @property
    def fields(self) -> dict[str, JsonValue]:
        return {"n_trials": self.n_trials}


class TrialConflictError(TrialError):
    code = "trial_conflict"

    def __init__(self, number: int) -> None:
        super().__init__(f"trial {number} is already recorded with a different body")


class WrongSourceError(TrialError):
    """The session does not take this kind of trial (e.g. raw posts to a synthetic session)."""

    code = "wrong_source"


class NotScorableError(TrialError):
    """Raw signals for a session that has no E_max."""

    code = "not_scorable"


class InvalidTrialError(TrialError):
    """The body is well-formed but the science refuses it; `error` names the field."""

    code = "validation_error"

    def __init__(self, error: ValueError) -> None:
        super().__init__(str(error))
        self.error = error


@dataclass(frozen=True)
class Scores:
    """Three comfort scores in [0, 1] (Eqs. 11–13) that a lab computed itself."""

    c_cognitive: float
    c_physical: float
    c_energy: float


@dataclass(frozen=True)
class TrialSubmission:
    """One trial to record: raw signals (or a maker of them), or three scores.

    Attributes:
        source: the stored trial's source.
        signals: the raw signals, or a `SignalsFor` called with the planned action.
        scores: the three scores (source "scores").
        blob: the stored form of the raw signals, or a callable giving it (computed lazily,
            e.g. compressed while the body is scored); encoded from `signals` when None.
        request_sha256: SHA-256 of the posted bytes, to recognise a re-post.
        started_at, ended_at: when the handover began and ended (as the lab's clock says).
        meta: a small free JSON object stored with the trial (controller version, ...).
        recording: a simulated trial's replay (`server.viewer.recording`).
        same_as: for a trial already stored: whether this submission says the same thing
            (then the stored trial is the answer); None: a stored trial is a conflict.
        scored: (scoring configuration, metrics) when the raw signals were scored already
            (by a body worker); used only if the recording engine has that very configuration
            (`SessionEngine.complete`).
    """

    source: TrialSource
    signals: TrialSignals | SignalsFor | None = None
    scores: Scores | None = None
    blob: bytes | Callable[[], bytes] | None = None
    request_sha256: str | None = None
    started_at: datetime | None = None
    ended_at: datetime | None = None
    meta: JsonObject | None = None
    recording: bytes | None = None
    same_as: Callable[[models.Trial], bool] | None = None
    scored: tuple[ScoringConfig, TrialMetrics] | None = None


@dataclass
class RecordedTrial:
    """What recording gave: the trial row, the session row after it, the engine after it (to
    plan the next trial), and whether the trial was already stored (a re-post)."""

    trial: models.Trial
    session: models.Session
    engine: SessionEngine
    replayed: bool = False
    events: list[JsonObject] = field(default_factory=list)


class TrialService:
    """Records trials (see the module doc) and publishes them after each commit."""

    def __init__(self, database: Database, hub: EventHub) -> None:
        self.database = database
        self.hub = hub
        self.engines = EngineCache()
        self._write_lock = threading.Lock()

    @contextlib.contextmanager
    def _writing(self) -> Iterator[DBSession]:
        """A write transaction; on SQLite, after the trial before it in this process."""
        with contextlib.ExitStack() as stack:
            if self.database.sqlite:
                stack.enter_context(self._write_lock)
            yield stack.enter_context(self.database.write())

    def record(
        self,
        session_id: int,
        number: int,
        submission: TrialSubmission,
        actor: audit.Actor,
        *,
        require_source: Literal["synthetic", "external"] | None = None,
    ) -> RecordedTrial:
        with self._writing() as db:
            row = session_store.lock_session(db, session_id)
            if row is None:
                raise SessionNotFoundError(session_id)
            if require_source is not None and row.human_source != require_source:
                raise WrongSourceError(
                    f"session {row.id} is {row.human_source}: its trials come from "
                    + ("the session runner" if row.human_source == "synthetic" else "the lab")
                )
            n_trials = ProtocolConfig.from_dict(row.protocol).n_trials
            if number > n_trials:
                raise ProtocolCompleteError(number, n_trials)
            existing_id, snapshot_id = session_store.trial_and_snapshot_ids(db, row.id, number)
            if existing_id is not None:
                existing = db.get(models.Trial, existing_id)
                assert existing is not None  # found in this transaction, the session locked
                if submission.same_as is None or not submission.same_as(existing):
                    raise TrialConflictError(number)
                engine = session_store.load_engine(db, row, after_trial=number)
                return RecordedTrial(existing, row, engine, replayed=True)
            if row.status != SessionStatus.RUNNING.value:
                raise SessionNotRunningError(row.id, row.status)
            # The engine that recorded the session's previous trial in this process, if the
            # stored session is still exactly what it wrote; else rebuilt from the database.
            engine = self.engines.take(row, snapshot_id)
            if engine is None:
                engine = session_store.load_engine(db, row)
            planned = engine.next()
            expected = engine.protocol.next_trial
            if planned is None or number != expected:
                raise TrialOutOfOrderError(expected)
            result, blob = self._score(db, row, engine, planned.action, number, submission)
            stored = session_store.record_result(
                db,
                row,
                engine,
                result,
                actor,
                source=submission.source,
                signals_blob=blob,
                request_sha256=submission.request_sha256,
                started_at=submission.started_at,
                ended_at=submission.ended_at,
                meta=submission.meta,
                recording=submission.recording,
            )
            trial = stored.trial
            if row.pending_action == "pause" and engine.protocol.status is SessionStatus.RUNNING:
                session_store.transition(db, row, "pause", audit.SYSTEM)
                engine.protocol.pause()
            db.commit()
            # Plan the next trial now (the policy draws its choice once per trial), so that
            # the kept engine is never planned by two requests at once.
            engine.next()
            self.engines.keep(row, stored.snapshot_id, engine)
            events = [trial_payload(row, trial, result, [int(c) for c in engine.policy.counts])]
            if row.status != SessionStatus.RUNNING.value:
                events.append(status_payload(row))
        for event in events:
            self.hub.publish(session_id, event)
        return RecordedTrial(trial, row, engine, events=events)

    @staticmethod
    def _score(
        db: DBSession,
        row: models.Session,
        engine: SessionEngine,
        action: Action,
        number: int,
        submission: TrialSubmission,
    ) -> tuple[TrialResult, bytes | None]:
        try:
            if submission.scores is not None:
                s = submission.scores
                weights = session_store.session_weights(row)
                result = engine.complete_scores(
                    number, s.c_cognitive, s.c_physical, s.c_energy, weights
                )
                return result, None
            if submission.signals is None:
                raise InvalidTrialError(
                    ValueError("body: expected raw signals or the three scores")
                )
            if engine.scoring is None:
                raise NotScorableError(
                    f"session {row.id} has no E_max, so raw signals cannot be scored; "
                    "create the session with human_source.e_max or post the three scores"
                )
            signals = submission.signals
            if not isinstance(signals, TrialSignals):
                signals = signals(db, row, action)
            result = engine.complete(number, signals, submission.scored)
        except ValueError as exc:
            raise InvalidTrialError(exc) from None
        blob = submission.blob
        if callable(blob):
            blob = blob()
        if blob is None:
            blob = session_store.encode_stored_signals(signals)
        return result, blob
