"""What a live session and a button device leave in the database, without a schema change.

- A live session is a Session row with human_source "external" and human_profile "live"
  (`server.session_config.is_live`); its `LiveSourceConfig` is the "live" entry of the detail
  of its "session.created" audit event, written in the creation transaction and never changed.
- A button device (a lab's microcontroller) is a "live.device.created" event whose detail holds
  its name and the SHA-256 of its token (the token itself is shown once and never stored); a
  "live.device.revoked" event with `target_id` = the device id (the creation event's id)
  revokes it.
"""

from __future__ import annotations

from dataclasses import dataclass
from datetime import datetime
from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session as DBSession

from server import audit
from server.db import models
from server.security import hash_token, same_digest
from server.session_config import LIVE_PROFILE, LiveSourceConfig

CREATED = "session.created"
DEVICE_CREATED = "live.device.created"
DEVICE_REVOKED = "live.device.revoked"
DEVICE_TARGET = "live_device"


def live_config_of(db: DBSession, session_id: int) -> LiveSourceConfig | None:
    """The live settings stored with a session's creation (None if it is not live)."""
    event = db.execute(
        select(models.Event)
        .where(
            models.Event.kind == CREATED,
            models.Event.target_type == "session",
            models.Event.target_id == session_id,
        )
        .order_by(models.Event.id)
        .limit(1)
    ).scalar_one_or_none()
    if event is None or not isinstance(event.detail, dict) or "live" not in event.detail:
        return None
    return LiveSourceConfig.from_dict(event.detail["live"])


def running_live_sessions(db: DBSession) -> dict[int, LiveSourceConfig]:
    """Every running live session and its settings."""
    ids = db.execute(
        select(models.Session.id).where(
            models.Session.status == "running",
            models.Session.human_source == "external",
            models.Session.human_profile == LIVE_PROFILE,
        )
    ).scalars()
    out: dict[int, LiveSourceConfig] = {}
    for sid in ids:
        config = live_config_of(db, sid)
        if config is not None:
            out[int(sid)] = config
    return out


@dataclass(frozen=True)
class Device:
    """A button device: id, name, who created it and when, revoked or not."""

    id: int
    name: str
    created_by: str
    created_at: datetime
    revoked: bool


def create_device(db: DBSession, actor: audit.Actor, name: str, token: str) -> Device:
    """Record a device with the hash of `token` (flushed, not committed)."""
    event = audit.record(
        db,
        actor,
        DEVICE_CREATED,
        target_type=DEVICE_TARGET,
        name=name,
        token_hash=hash_token(token),
    )
    db.flush()
    return Device(event.id, name, actor.name, event.created_at, False)


def _revoked_ids(db: DBSession) -> set[int]:
    rows = db.execute(
        select(models.Event.target_id).where(
            models.Event.kind == DEVICE_REVOKED, models.Event.target_type == DEVICE_TARGET
        )
    ).scalars()
    return {int(r) for r in rows if r is not None}


def _device_events(db: DBSession) -> list[models.Event]:
    return list(
        db.execute(
            select(models.Event)
            .where(models.Event.kind == DEVICE_CREATED, models.Event.target_type == DEVICE_TARGET)
            .order_by(models.Event.id)
        ).scalars()
    )


def list_devices(db: DBSession) -> list[Device]:
    """Every device ever created, oldest first."""
    revoked = _revoked_ids(db)
    return [
        Device(e.id, str(e.detail.get("name", "")), e.actor, e.created_at, e.id in revoked)
        for e in _device_events(db)
    ]


def revoke_device(db: DBSession, actor: audit.Actor, device_id: int) -> Device | None:
    """Revoke a device (None if unknown); revoking twice is harmless."""
    for device in list_devices(db):
        if device.id == device_id:
            if not device.revoked:
                audit.record(
                    db, actor, DEVICE_REVOKED, target_type=DEVICE_TARGET, target_id=device_id
                )
            return Device(device.id, device.name, device.created_by, device.created_at, True)
    return None


def device_for_token(db: DBSession, token: str) -> Device | None:
    """The active device whose token this is, else None (digests compared in constant time)."""
    digest = hash_token(token)
    revoked = _revoked_ids(db)
    for e in _device_events(db):
        stored = e.detail.get("token_hash") if isinstance(e.detail, dict) else None
        if isinstance(stored, str) and same_digest(stored, digest) and e.id not in revoked:
            return Device(e.id, str(e.detail.get("name", "")), e.actor, e.created_at, False)
    return None


def device_dict(device: Device) -> dict[str, Any]:
    return {
        "id": device.id,
        "name": device.name,
        "created_by": device.created_by,
        "created_at": device.created_at.isoformat(),
        "revoked": device.revoked,
    }
