"""External mode, for a lab's own robot and sensors.

- `GET /api/sessions/{id}/next`: the next trial's number (1-based) and action; the same answer
  until that trial is posted (the policy's choice is re-derived from the stored state).
- `POST /api/sessions/{id}/trials/{n}`: that trial's raw signals (TrialSignals fields) or its
  three scores, as JSON or as the same value in MessagePack (`Content-Type:
  application/msgpack`, `server.schemas.signals_msgpack`); answers (in JSON) with the full
  TrialMetrics and the next action. Posting trial n again
  with the same body (the same bytes, or the same JSON value) gives the same answer; with a
  different body, 409.
- Live sessions (`server.live`): the lab's robot posts its own series only (`LiveTrialBody`,
  recognised by its `t_end`); the person's series are cut out of the live streams for the
  window [t_R0, t_R0 + t_end], and the TrialSignals stored carry the raw streams and clock
  offsets (`server.live.trial`). 409 if the session's streams are not received, 422 (loc
  ["live", <stream>]) if they do not cover the trial.

A plainly well-formed raw-signals body is decoded straight into arrays by
`server.schemas.signals_json` (typed, strict), any other by pydantic-core and the pydantic
schemas, which name what is wrong; both accept the same bodies with the same numbers. The raw
signals are stored in the compact binary form of `server.db.codec` (bit-exact), and the
body's SHA-256 recognises a re-post (else the two are compared as values). While other trials
are being posted too, a large body is read and encoded in a body worker process when the
server has one idle (`server.body_workers`); else, and for the checked path and the recording
(`server.services.trials`), in the thread pool.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, replace
from functools import cached_property, partial
from typing import Any

import msgspec
import numpy as np
import pydantic_core
from fastapi import APIRouter, HTTPException, Request
from fastapi.concurrency import run_in_threadpool
from pydantic import ValidationError
from sqlalchemy.orm import Session as DBSession

from experiment.actions import Action
from experiment.metrics import ScoringConfig, TrialMetrics
from experiment.protocol import SessionStatus
from experiment.sensors.live_source import LiveHumanSeries
from experiment.session import SessionEngine
from experiment.signals import TrialSignals
from server import session_store
from server.body_workers import PreparedBody
from server.db import models
from server.db.codec import decode_signals, decode_signals_dict, encode_request_signals
from server.deps import AppContext, Ctx, CurrentUser, Principal, ReadDB
from server.errors import conflict, error_responses, invalid, invalid_from, invalid_many, not_found
from server.live.service import LiveService, LiveUnavailableError
from server.live.status import ReceiverStatus
from server.live.store import live_config_of
from server.live.trial import LiveTrialRequest, is_live_body, posted_value
from server.lookups import get_session
from server.media import JSON, MSGPACK, media_type
from server.params import SessionId, TrialNumber
from server.schemas import signals_msgpack
from server.schemas.bounds import check_robot_series, check_trial_signals
from server.schemas.common import ActionOut, find_nul, inline_schema
from server.schemas.external import SCORE_FIELDS, ScoresBody, SignalsBody, TrialAnswer
from server.schemas.live import LiveTrialBody
from server.schemas.sessions import NextTrialOut
from server.schemas.signals_json import fast_signals
from server.serializers import trial_out
from server.services.trials import (
    InvalidTrialError,
    RecordedTrial,
    Scores,
    SessionNotFoundError,
    TrialError,
    TrialSubmission,
    WrongSourceError,
)
from server.session_config import LiveSourceConfig, is_live
from server.session_store import load_engine

SIGNAL_NUMBER_FIELDS = (
    "t",
    "head_pos",
    "head_quat",
    "object_pos",
    "joint_angles",
    "robot_t",
    "robot_tau",
    "robot_qd",
    "t_robot_start",
    "t_human_start",
    "duration",
)
LIVE_NUMBER_FIELDS = (
    "robot_t",
    "robot_tau",
    "robot_qd",
    "t_robot_start",
    "t_end",
    "gripper_t",
    "gripper_pos",
    "release_time",
)

router = APIRouter(
    prefix="/sessions", tags=["external mode"], responses=error_responses(401, 404, 409, 413, 422)
)


@dataclass(frozen=True)
class ParsedTrial:
    """A checked trial body: `signals` for raw signals, `live` for a live session's robot
    series, else `scores`; `data` is the body's value (parsed again on demand when a fast
    path, `server.schemas.signals_json` or `server.schemas.signals_msgpack`, read the body);
    `msgpack`: `raw` is MessagePack, not JSON."""

    raw: bytes
    sha256: str
    signals: TrialSignals | None
    scores: ScoresBody | None
    live: LiveTrialRequest | None = None
    value: dict[str, Any] | None = None
    msgpack: bool = False
    blob: bytes | None = None  # the stored form of `signals`, when a body worker made it
    scored: tuple[ScoringConfig, TrialMetrics] | None = None  # a body worker's metrics

    @cached_property
    def data(self) -> dict[str, Any]:
        if self.value is not None:
            return self.value
        if self.msgpack:
            data = signals_msgpack.decode(self.raw)
        else:
            data = pydantic_core.from_json(self.raw, allow_inf_nan=False)
        assert isinstance(data, dict)  # the body was accepted as an object
        return data

    @property
    def kind(self) -> str:
        if self.live is not None:
            return "live"
        return "signals" if self.signals is not None else "scores"

    @property
    def source(self) -> str:
        """The stored trial's source (a live trial is stored as raw signals)."""
        return "signals" if self.kind == "live" else self.kind


def _422(exc: ValidationError) -> HTTPException:
    return invalid_many(
        [
            {"type": e["type"], "loc": ["body", *e["loc"]], "msg": e["msg"]}
            for e in exc.errors(include_input=False, include_url=False)
        ]
    )


_SIGNAL_FIELDS = frozenset(SignalsBody.model_fields)
_NUMBER_KINDS = frozenset("fiu")


def _as_arrays(
    raw: bytes, data: dict[str, Any], fields: tuple[str, ...]
) -> tuple[bool, dict[str, Any]]:
    """(loose, data with its number lists as numpy arrays). `loose`: the body might carry a
    number as text or a boolean (JSON `true`/`false`) where a number belongs; then the strict
    schema checks it and names the field (numpy would read "0.5" as 0.5 and true as 1.0).
    The arrays are what TrialSignals validates, so the lists are converted only once."""
    loose = b"true" in raw or b"false" in raw
    out = dict(data)

    def convert(v: Any) -> Any:
        nonlocal loose
        if isinstance(v, str):
            loose = True
        if not isinstance(v, list):
            return v
        try:
            a = np.asarray(v)
        except ValueError:  # ragged: the science names the field
            return v
        if a.dtype.kind not in _NUMBER_KINDS:
            loose = True
            return v
        return a

    for name in fields:
        value = data.get(name)
        if value is None:
            continue
        if name == "joint_angles" and isinstance(value, dict):
            out[name] = {k: convert(q) for k, q in value.items()}
        else:
            out[name] = convert(value)
    return loose, out


def _loose_numbers(raw: bytes, data: dict[str, Any], fields: tuple[str, ...]) -> bool:
    return _as_arrays(raw, data, fields)[0]


def _signals(raw: bytes, data: dict[str, Any]) -> TrialSignals:
    """TrialSignals from a JSON object, checked by the science core itself (shapes, finite
    values, increasing times) and against physical bounds (`server.schemas.bounds`). When it
    refuses, pydantic's strict schema names the field if it can (wrong type, missing or
    unknown field), else the core's message does."""
    problem: Exception
    if not set(data) <= _SIGNAL_FIELDS:
        problem = ValueError("body: unknown field")
    else:
        loose, arrays = _as_arrays(raw, data, SIGNAL_NUMBER_FIELDS)
        if loose:
            try:  # strict: names a number sent as text or a boolean
                SignalsBody.model_validate(data)
            except ValidationError as exc:
                raise _422(exc) from None
        try:
            signals = TrialSignals.from_dict(arrays)
            check_trial_signals(signals)
            return signals
        except (ValueError, TypeError) as exc:
            problem = exc
    try:
        SignalsBody.model_validate(data)
    except ValidationError as exc:
        raise _422(exc) from None
    if isinstance(problem, ValueError):
        raise invalid_from(problem, ["body"]) from None
    raise invalid(["body"], str(problem)) from None


def parse_trial_body(raw: bytes, media: str = JSON) -> ParsedTrial:
    """Bytes -> raw signals or three scores, checked (422 with the field's path otherwise).

    A plainly well-formed raw-signals body takes the fast path (`fast_signals`: typed
    decoding straight into arrays); any other body, and any the fast path is not sure of,
    takes the checked path (`parse_checked`), which gives the same answer for the bodies
    both accept and explains every refusal. `media` MSGPACK: the body is MessagePack
    (`parse_msgpack`).
    """
    if media == MSGPACK:
        return parse_msgpack(raw)
    signals = fast_signals(raw) if raw else None
    if signals is not None:
        return ParsedTrial(raw, hashlib.sha256(raw).hexdigest(), signals, None)
    return parse_checked(raw)


def parse_msgpack(raw: bytes) -> ParsedTrial:
    """A MessagePack body, answered as its JSON twin is (`server.schemas.signals_msgpack`):
    the fast path for plainly well-formed raw signals, else the value is written as JSON and
    read by `parse_checked`. A malformed, truncated or over-long body, or one holding what
    JSON cannot (binary data, extension types, NaN, non-string keys), is a 422 at its path.
    The SHA-256 that recognises a re-post is the MessagePack bytes'."""
    sha = hashlib.sha256(raw).hexdigest()
    signals = signals_msgpack.fast_signals_msgpack(raw) if raw else None
    if signals is not None:
        return ParsedTrial(raw, sha, signals, None, msgpack=True)
    if not raw:
        raise invalid(["body"], "expected a MessagePack map: raw signals or the three scores")
    try:
        text = signals_msgpack.msgpack_as_json(raw)
    except msgspec.DecodeError as exc:
        raise invalid(["body"], f"MessagePack decode error: {exc}") from None
    except signals_msgpack.NotJsonValueError as exc:
        raise invalid(["body", *exc.path], str(exc)) from None
    if not text.startswith(b"{"):
        raise invalid(["body"], "expected a MessagePack map: raw signals or the three scores")
    return replace(parse_checked(text), raw=raw, sha256=sha, msgpack=True)


def parse_checked(raw: bytes) -> ParsedTrial:
    """The checked path of `parse_trial_body`: the JSON is parsed by pydantic-core (NaN and
    infinities refused) and the signals are checked by `TrialSignals` itself; the pydantic
    schema (`SignalsBody`, `ScoresBody`, `LiveTrialBody`) explains what is wrong when a body
    is refused.
    """
    if not raw:
        raise invalid(["body"], "expected a JSON object: raw signals or the three scores")
    try:
        data = pydantic_core.from_json(raw, allow_inf_nan=False)
    except ValueError as exc:
        raise invalid(["body"], f"JSON decode error: {exc}") from None
    if not isinstance(data, dict):
        raise invalid(["body"], "expected a JSON object: raw signals or the three scores")
    # In JSON a NUL can only be written escaped, so bodies without "\u0000" are not walked.
    nul = find_nul(data) if b"\\u0000" in raw else None
    if nul is not None:
        raise invalid(["body", *nul], "text must not contain NUL (\\u0000) characters")
    sha = hashlib.sha256(raw).hexdigest()
    if any(k in data for k in SCORE_FIELDS):
        try:
            scores = ScoresBody.model_validate_json(raw)
        except ValidationError as exc:
            raise _422(exc) from None
        return ParsedTrial(raw, sha, None, scores, value=data)
    if is_live_body(data):
        return ParsedTrial(raw, sha, None, None, _live(raw, data), value=data)
    return ParsedTrial(raw, sha, _signals(raw, data), None, value=data)


def _live(raw: bytes, data: dict[str, Any]) -> LiveTrialRequest:
    if _loose_numbers(raw, data, LIVE_NUMBER_FIELDS):
        try:  # strict: names a number sent as text or a boolean
            LiveTrialBody.model_validate(data)
        except ValidationError as exc:
            raise _422(exc) from None
    try:
        request = LiveTrialRequest.parse(data)
        check_robot_series(data)
        return request
    except ValueError as exc:
        problem = exc
    try:
        LiveTrialBody.model_validate(data)
    except ValidationError as exc:
        raise _422(exc) from None
    raise invalid_from(problem, ["body"]) from None


def same_body(trial: models.Trial, parsed: ParsedTrial) -> bool:
    """Whether a re-posted body says the same as the one trial `trial` was stored from.

    Identical bytes are the same body; otherwise the two are compared as values, so key
    order, spacing, number spelling (1 vs 1.0) and the body's form (JSON or MessagePack) do
    not matter.
    """
    if trial.request_sha256 == parsed.sha256:
        return True
    if parsed.live is not None:
        return (
            trial.signals is not None
            and posted_value(decode_signals_dict(trial.signals)) == parsed.data
        )
    if parsed.kind != trial.source:
        return False
    if parsed.scores is not None:
        sc = parsed.scores
        return (
            trial.c_cognitive,
            trial.c_physical,
            trial.c_energy,
            trial.started_at,
            trial.ended_at,
            trial.meta,
        ) == (sc.c_cognitive, sc.c_physical, sc.c_energy, sc.started_at, sc.ended_at, sc.meta)
    if trial.signals is None or parsed.signals is None:
        return False
    return decode_signals(trial.signals).to_dict() == parsed.signals.to_dict()


def trial_http_error(exc: TrialError) -> HTTPException:
    """A TrialError as its HTTP answer: 404 for an unknown session, 422 for a body the science
    refuses (the field's path), else 409, each with its `code`."""
    if isinstance(exc, SessionNotFoundError):
        return not_found("session", exc.session_id)
    if isinstance(exc, InvalidTrialError):
        return invalid_from(exc.error, ["body"])
    return conflict(str(exc), exc.code, **exc.fields)


def _require_external(row: models.Session) -> None:
    if row.human_source != "external":
        raise conflict(
            f"session {row.id} is {row.human_source}: its trials come from the session runner",
            "wrong_source",
        )


def _next_out(session_id: int, engine: SessionEngine) -> NextTrialOut | None:
    planned = engine.next()
    if planned is None:
        return None
    return NextTrialOut(
        session_id=session_id,
        trial=planned.trial,
        phase=planned.phase.value,
        action=ActionOut.of(planned.action),
    )


@router.get("/{session_id}/next", response_model=NextTrialOut, responses=error_responses(404, 409))
def next_trial(session_id: SessionId, user: CurrentUser, db: ReadDB) -> NextTrialOut:
    row = get_session(db, session_id)
    _require_external(row)
    if row.status != SessionStatus.RUNNING.value:
        raise conflict(
            f"session {row.id} is {row.status}, not running",
            "session_not_running",
            status=row.status,
        )
    out = _next_out(row.id, load_engine(db, row))
    if out is None:  # pragma: no cover - a running protocol always has a next trial
        raise conflict(f"session {row.id} has no trial left", "protocol_complete")
    return out


def _answer(recorded: RecordedTrial) -> TrialAnswer:
    row, trial = recorded.session, recorded.trial
    out = trial_out(trial)
    return TrialAnswer(
        session_id=row.id,
        trial=trial.number,
        phase=trial.phase,
        arm=trial.arm,
        source=trial.source,
        metrics=out.metrics,
        weights=out.weights,
        started_at=out.started_at,
        ended_at=out.ended_at,
        meta=out.meta,
        status=row.status,
        next=_next_out(row.id, recorded.engine),
    )


def _submission(parsed: ParsedTrial, live: LiveAssembly | None) -> TrialSubmission:
    """What the trial service records for a parsed body."""
    same = partial(same_body, parsed=parsed)
    if parsed.scores is not None:
        sc = parsed.scores
        return TrialSubmission(
            source="scores",
            scores=Scores(sc.c_cognitive, sc.c_physical, sc.c_energy),
            request_sha256=parsed.sha256,
            started_at=sc.started_at,
            ended_at=sc.ended_at,
            meta=sc.meta,
            same_as=same,
        )
    if parsed.live is not None:
        request = parsed.live

        def cut(db: DBSession, row: models.Session, action: Action) -> TrialSignals:
            if not is_live(row) or live is None:
                raise WrongSourceError(f"session {row.id} is not live: post TrialSignals or scores")
            return request.signals(live.series, action.duration, live.config, live.receiver)

        return TrialSubmission(
            source="signals", signals=cut, request_sha256=parsed.sha256, same_as=same
        )
    assert parsed.signals is not None
    # Encoded before the session is locked, so the write transaction stays short.
    blob = parsed.blob
    if blob is None:
        blob = encode_request_signals(parsed.signals)
    return TrialSubmission(
        source="signals",
        signals=parsed.signals,
        scored=parsed.scored,
        blob=blob,
        request_sha256=parsed.sha256,
        same_as=same,
    )


def _record(
    ctx: AppContext,
    user: Principal,
    session_id: int,
    number: int,
    parsed: ParsedTrial,
    live: LiveAssembly | None = None,
) -> TrialAnswer:
    submission = _submission(parsed, live)
    try:
        recorded = ctx.trials.record(
            session_id, number, submission, user.actor, require_source="external"
        )
    except TrialError as exc:
        raise trial_http_error(exc) from None
    return _answer(recorded)


_BODY_SCHEMA = {
    "oneOf": [
        inline_schema(SignalsBody),
        inline_schema(ScoresBody),
        inline_schema(LiveTrialBody),
    ]
}
# The same body as JSON or as MessagePack (`server.schemas.signals_msgpack`).
_BODY_DOC = {
    "requestBody": {
        "required": True,
        "content": {JSON: {"schema": _BODY_SCHEMA}, MSGPACK: {"schema": _BODY_SCHEMA}},
    }
}


@router.post(
    "/{session_id}/trials/{number}",
    response_model=TrialAnswer,
    openapi_extra=_BODY_DOC,
    responses=error_responses(404, 409, 413, 422),
)
async def post_trial(
    session_id: SessionId,
    number: TrialNumber,
    request: Request,
    user: CurrentUser,
    ctx: Ctx,
) -> TrialAnswer:
    raw = await request.body()
    media = MSGPACK if media_type(request.headers.get("content-type")) == MSGPACK else JSON
    service = getattr(request.app.state, "live", None)
    return await run_in_threadpool(_post, ctx, user, session_id, number, raw, service, media)


def _prepared(
    raw: bytes, media: str, prepared: PreparedBody, scoring: ScoringConfig | None
) -> ParsedTrial:
    """A body a worker read on the fast path (the same `ParsedTrial` as `parse_trial_body`
    would give, with the stored form already encoded and, given `scoring`, the metrics)."""
    scored = None
    if scoring is not None and prepared.metrics is not None:
        scored = (scoring, prepared.metrics)
    return ParsedTrial(
        raw,
        prepared.sha256,
        prepared.signals,
        None,
        msgpack=media == MSGPACK,
        blob=prepared.blob,
        scored=scored,
    )


def _post(
    ctx: AppContext,
    user: Principal,
    session_id: int,
    number: int,
    raw: bytes,
    service: LiveService | None = None,
    media: str = JSON,
) -> TrialAnswer:
    """Read a posted trial's body (in a body worker while other trials are posted too, when
    one is idle) and record it."""
    with ctx.bodies.request():
        scoring = ctx.trials.engines.scoring_of(session_id)
        prepared = ctx.bodies.prepare(raw, media == MSGPACK, scoring)
        if prepared is None:
            parsed = parse_trial_body(raw, media)
        else:
            parsed = _prepared(raw, media, prepared, scoring)
        live = _assemble(ctx, service, session_id, number, parsed.live)
        answer = _record(ctx, user, session_id, number, parsed, live)
    if service is not None and parsed.live is not None and answer.status != "running":
        service.request_sync()  # the session ended: release its receivers now
    return answer


@dataclass(frozen=True)
class LiveAssembly:
    """A live trial's human series cut from the streams, with the session's live settings and
    the receiver's counts at the time."""

    series: LiveHumanSeries
    config: LiveSourceConfig
    receiver: ReceiverStatus | None


def _assemble(
    ctx: AppContext,
    service: LiveService | None,
    session_id: int,
    number: int,
    request: LiveTrialRequest | None,
) -> LiveAssembly | None:
    """Cut a live trial's human series out of the streams, unless recording will answer
    without it (unknown session, trial already stored, session not running)."""
    if request is None:
        return None
    with ctx.database.read() as db:
        row = db.get(models.Session, session_id)
        if row is None or row.status != SessionStatus.RUNNING.value:
            return None
        if not is_live(row):
            raise conflict(
                f"session {row.id} is not live: post TrialSignals or scores", "wrong_source"
            )
        if session_store.find_trial(db, row.id, number) is not None:
            return None
        config = live_config_of(db, row.id)
        if config is None:  # pragma: no cover - a live session always has its settings
            raise conflict(f"session {row.id} has no live settings", "live_unavailable")
    if service is None:
        raise conflict("the live service is not running in this server", "live_unavailable")
    try:
        series, receiver = service.assemble(session_id, **request.host_times())
    except LiveUnavailableError as exc:
        raise conflict(str(exc), "live_unavailable") from None
    except ValueError as exc:
        raise invalid_from(exc, ["live"]) from None
    return LiveAssembly(series, config, receiver)
