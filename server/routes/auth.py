"""`POST /api/auth/login`, `POST /api/auth/logout`, `GET /api/auth/me`.

Login sets an HttpOnly, SameSite=Strict cookie and also returns the token for bearer use.
Failed attempts are limited per (username, client address); every login, failure, refusal
and logout is written to the audit trail.
"""

from __future__ import annotations

from datetime import timedelta

from fastapi import APIRouter, HTTPException, Request, Response
from sqlalchemy import delete, select

from server import audit
from server.db import models
from server.db.base import utcnow
from server.deps import COOKIE_NAME, AppContext, Ctx, CurrentUser, WriteDB
from server.schemas.auth import LoginIn, LoginOut, MeOut
from server.security import hash_token, new_token

router = APIRouter(prefix="/auth", tags=["auth"])


def _client(request: Request) -> str:
    return request.client.host if request.client else "unknown"


def _write_event(ctx: AppContext, kind: str, **detail: object) -> None:
    with ctx.database.write() as db:
        audit.record(db, audit.ANONYMOUS, kind, **detail)
        db.commit()


@router.post("/login", response_model=LoginOut)
def login(body: LoginIn, request: Request, response: Response, ctx: Ctx, db: WriteDB) -> LoginOut:
    client = _client(request)
    wait = ctx.limiter.retry_after(body.username, client)
    if wait > 0:
        _write_event(ctx, "login.refused", username=body.username, client=client)
        raise HTTPException(
            status_code=429,
            detail="too many failed logins; try again later",
            headers={"Retry-After": str(int(wait) + 1)},
        )
    user = db.execute(
        select(models.User).where(models.User.username == body.username)
    ).scalar_one_or_none()
    usable = user is not None and user.is_active
    if not ctx.passwords.verify(user.password_hash if usable else None, body.password):
        ctx.limiter.failed(body.username, client)
        db.rollback()
        _write_event(ctx, "login.failed", username=body.username, client=client)
        raise HTTPException(status_code=401, detail="wrong username or password")
    assert user is not None
    ctx.limiter.succeeded(body.username, client)
    now = utcnow()
    expires = now + timedelta(hours=ctx.settings.auth_session_hours)
    token = new_token()
    db.execute(
        delete(models.AuthSession).where(
            models.AuthSession.user_id == user.id, models.AuthSession.expires_at <= now
        )
    )
    db.add(models.AuthSession(user_id=user.id, token_hash=hash_token(token), expires_at=expires))
    audit.record(db, audit.Actor.user(user.id, user.username), "login", client=client)
    db.commit()
    response.set_cookie(
        COOKIE_NAME,
        token,
        max_age=int(ctx.settings.auth_session_hours * 3600),
        httponly=True,
        samesite="strict",
        secure=ctx.settings.cookie_secure,
        path="/",
    )
    return LoginOut(token=token, username=user.username, expires_at=expires)


@router.post("/logout", status_code=204)
def logout(user: CurrentUser, response: Response, db: WriteDB) -> Response:
    db.execute(delete(models.AuthSession).where(models.AuthSession.id == user.auth_session_id))
    audit.record(db, user.actor, "logout")
    db.commit()
    response = Response(status_code=204)
    response.delete_cookie(COOKIE_NAME, path="/", httponly=True, samesite="strict")
    return response


@router.get("/me", response_model=MeOut)
def me(user: CurrentUser) -> MeOut:
    return MeOut(id=user.user_id, username=user.username)
