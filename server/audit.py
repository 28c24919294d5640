"""The audit trail: every login, state change and export becomes an `Event` row.

Events are added to the caller's transaction, so an event exists exactly when the change it
describes was committed. Failed logins are the exception: they are written on their own,
since the request that caused them fails.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from sqlalchemy.orm import Session

from server.db.models import Event


@dataclass(frozen=True)
class Actor:
    """Who did something: an experimenter, the participant (questionnaire), or the system."""

    name: str
    user_id: int | None = None

    @classmethod
    def user(cls, user_id: int, username: str) -> Actor:
        return cls(f"user:{username}", user_id)


SYSTEM = Actor("system")
PARTICIPANT = Actor("participant")
ANONYMOUS = Actor("anonymous")


def record(
    db: Session,
    actor: Actor,
    kind: str,
    *,
    target_type: str | None = None,
    target_id: int | None = None,
    **detail: Any,
) -> Event:
    """Add an event to `db`'s current transaction (committed with it)."""
    event = Event(
        actor=actor.name,
        user_id=actor.user_id,
        kind=kind,
        target_type=target_type,
        target_id=target_id,
        detail=detail,
    )
    db.add(event)
    return event
