"""The live policy engines of running sessions, kept between trials in one server process.

Recording a trial needs the session's `SessionEngine` as of its last stored trial. Rebuilding
it means decoding the newest policy snapshot and replaying the protocol state
(`server.session_store.load_engine`); the engine that recorded the previous trial in this
process already is that engine, so `TrialService` keeps it here and uses it again only when
the stored session provably still is what that engine saw:

- the session row has the same creation time, action space, scoring configuration, policy
  name and parameters, and the same protocol state (status, rewards, history) as the engine
  wrote;
- the newest policy snapshot of the session is the row the engine wrote (its id).

Any other write (a trial recorded by another process or another app on the same database, a
pause or resume, a rescore, a re-created session that reuses the id) changes one of them, and
the engine is rebuilt from the stored state. An engine is taken out of the cache while its
trial is recorded and put back only after that trial's transaction committed, so a failed or
rolled-back transaction never leaves an advanced engine behind.

Entries are per process and bounded (least recently used first out); only running sessions
are kept.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from dataclasses import dataclass
from datetime import datetime
from typing import Any

from experiment.metrics import ScoringConfig
from experiment.session import SessionEngine
from experiment.session_status import SessionStatus
from server.db import models

DEFAULT_CAPACITY = 256


@dataclass(frozen=True)
class _Stored:
    """What the session looked like in the database right after the engine's commit."""

    created_at: datetime
    snapshot_id: int
    protocol_state: dict[str, Any]
    action_space: dict[str, Any]
    scoring: dict[str, Any] | None
    policy_name: str
    policy_params: dict[str, Any]

    @classmethod
    def of(cls, row: models.Session, snapshot_id: int) -> _Stored:
        return cls(
            row.created_at,
            snapshot_id,
            row.protocol_state,
            row.action_space,
            row.scoring,
            row.policy_name,
            row.policy_params,
        )


class EngineCache:
    """Engines by session id; `take` before recording a trial, `keep` after its commit."""

    def __init__(self, capacity: int = DEFAULT_CAPACITY) -> None:
        self.capacity = capacity
        self._entries: OrderedDict[int, tuple[_Stored, SessionEngine]] = OrderedDict()
        self._lock = threading.Lock()
        self.hits = 0
        self.misses = 0

    def take(self, row: models.Session, snapshot_id: int | None) -> SessionEngine | None:
        """The kept engine of `row`'s session if it matches the stored state (`row` freshly
        read and locked, `snapshot_id` the id of its newest policy snapshot), else None.
        Either way the entry leaves the cache: the caller owns the engine until `keep`."""
        with self._lock:
            entry = self._entries.pop(row.id, None)
        if entry is not None and snapshot_id is not None:
            stored, engine = entry
            if stored == _Stored.of(row, snapshot_id):
                self.hits += 1
                return engine
        self.misses += 1
        return None

    def keep(self, row: models.Session, snapshot_id: int, engine: SessionEngine) -> None:
        """Keep `engine` after a committed trial: `row` as committed, `snapshot_id` the id of
        the snapshot that trial wrote. Sessions no longer running are not kept."""
        running = SessionStatus.RUNNING.value
        if self.capacity <= 0 or row.status != running or engine.protocol.status.value != running:
            return
        with self._lock:
            self._entries[row.id] = (_Stored.of(row, snapshot_id), engine)
            self._entries.move_to_end(row.id)
            while len(self._entries) > self.capacity:
                self._entries.popitem(last=False)

    def scoring_of(self, session_id: int) -> ScoringConfig | None:
        """The scoring configuration of the session's kept engine, if one is kept (for scoring
        a body before the session is locked; `SessionEngine.complete` uses such metrics only
        if the engine that records the trial has that very configuration)."""
        with self._lock:
            entry = self._entries.get(session_id)
        return None if entry is None else entry[1].scoring

    def forget(self, session_id: int) -> None:
        with self._lock:
            self._entries.pop(session_id, None)

    def __len__(self) -> int:
        return len(self._entries)
