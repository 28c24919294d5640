"""FastAPI dependencies: the app's context, database sessions and the logged-in experimenter.

Nothing is global: `create_app` puts one `AppContext` on ``app.state.ctx`` and every route
reaches the settings, database, runner and hub through it.
"""

from __future__ import annotations

from collections.abc import Iterator
from concurrent.futures import Executor
from dataclasses import dataclass
from typing import Annotated

from fastapi import Depends, HTTPException, Request
from fastapi.concurrency import run_in_threadpool
from fastapi.security import APIKeyCookie, HTTPAuthorizationCredentials, HTTPBearer
from sqlalchemy import select
from sqlalchemy.orm import Session
from starlette.requests import HTTPConnection

from server import audit
from server.body_workers import BodyWorkers
from server.db import models
from server.db.base import utcnow
from server.db.engine import Database
from server.pubsub import EventHub
from server.rate_limit import CheckSlots, LoginLimiter
from server.runner import SessionRunner
from server.security import Passwords, hash_token
from server.services.trials import TrialService
from server.settings import Settings

COOKIE_NAME = "cohand_session"


@dataclass
class AppContext:
    settings: Settings
    database: Database
    hub: EventHub
    runner: SessionRunner
    passwords: Passwords
    limiter: LoginLimiter
    login_slots: CheckSlots  # password checks allowed at once
    background: Executor  # CPU work that releases the GIL (zlib), off the request thread
    bodies: BodyWorkers  # worker processes that read and encode posted trial bodies

    @property
    def trials(self) -> TrialService:
        """The one path that records a trial (the runner's own service)."""
        return self.runner.trials


@dataclass(frozen=True)
class Principal:
    """The experimenter behind a request."""

    user_id: int
    username: str
    auth_session_id: int
    is_admin: bool = False  # sees and acts on every study (server.access)

    @property
    def actor(self) -> audit.Actor:
        return audit.Actor.user(self.user_id, self.username)


def context_of(conn: HTTPConnection) -> AppContext:
    ctx: AppContext = conn.app.state.ctx
    return ctx


async def get_ctx(request: Request) -> AppContext:
    """(async: a dependency this cheap runs on the event loop, not in the thread pool)"""
    return context_of(request)


Ctx = Annotated[AppContext, Depends(get_ctx)]


def get_write_db(ctx: Ctx) -> Iterator[Session]:
    """A session whose transaction takes the write lock at BEGIN (SQLite). Handlers commit
    explicitly at the end; anything not committed is rolled back when the request ends."""
    db = ctx.database.write()
    try:
        yield db
    finally:
        db.close()


def get_read_db(ctx: Ctx) -> Iterator[Session]:
    db = ctx.database.read()
    try:
        yield db
    finally:
        db.close()


WriteDB = Annotated[Session, Depends(get_write_db)]
ReadDB = Annotated[Session, Depends(get_read_db)]


def token_from(conn: HTTPConnection) -> str | None:
    """The login token: ``Authorization: Bearer`` first, else the session cookie."""
    header = conn.headers.get("authorization")
    if header:
        scheme, _, value = header.partition(" ")
        if scheme.lower() == "bearer" and value.strip():
            return value.strip()
        return None
    return conn.cookies.get(COOKIE_NAME) or None


def principal_for(database: Database, token: str | None) -> Principal | None:
    """Look a login token up (hash, expiry, active user); None if it is not valid. A valid
    one is kept for a moment (`server.auth_cache`); an invalid one is looked up every time."""
    if not token:
        return None
    key = ("principal", hash_token(token))
    cache = database.auth_cache
    cached = cache.get(key)
    if cached is not None:
        return cached
    generation = cache.generation
    with database.read() as db:
        found = db.execute(
            select(models.AuthSession.id, models.AuthSession.expires_at, models.User)
            .join(models.User, models.User.id == models.AuthSession.user_id)
            .where(models.AuthSession.token_hash == key[1])
        ).one_or_none()
    if found is None:
        return None
    auth_session_id, expires_at, user = found
    if expires_at <= utcnow() or not user.is_active:
        return None
    principal = Principal(user.id, user.username, auth_session_id, bool(user.is_admin))
    cache.put(key, principal, generation, expires_at=expires_at)
    return principal


def known_principal(conn: HTTPConnection) -> Principal | bool | None:
    """The request's experimenter if it is known without asking the database (already looked
    up for this request, no token, or a verified login kept by `server.auth_cache`); False
    when `principal_of` has to look it up."""
    cached: object = getattr(conn.state, "cohand_principal", False)  # False: not looked up
    if cached is None or isinstance(cached, Principal):
        return cached
    token = token_from(conn)
    if not token:
        conn.state.cohand_principal = None
        return None
    kept = context_of(conn).database.auth_cache.get(("principal", hash_token(token)))
    if isinstance(kept, Principal):
        conn.state.cohand_principal = kept
        return kept
    return False


def principal_of(conn: HTTPConnection) -> Principal | None:
    """The request's experimenter, looked up once per request (cached on its state)."""
    cached: object = getattr(conn.state, "cohand_principal", False)  # False: not looked up
    if cached is None or isinstance(cached, Principal):
        return cached
    principal = principal_for(context_of(conn).database, token_from(conn))
    conn.state.cohand_principal = principal
    return principal


# Declared for the OpenAPI document only (`token_from` reads both): FastAPI lists an
# operation's security dependencies as alternatives, [{bearerAuth: []}, {cookieAuth: []}].
_bearer_scheme = HTTPBearer(
    auto_error=False,
    scheme_name="bearerAuth",
    description="The `token` that `POST /api/auth/login` returns.",
)
_cookie_scheme = APIKeyCookie(
    name=COOKIE_NAME,
    auto_error=False,
    scheme_name="cookieAuth",
    description="Set by `POST /api/auth/login` (HttpOnly; a browser sends it by itself).",
)


async def current_user(
    request: Request,
    _bearer: Annotated[HTTPAuthorizationCredentials | None, Depends(_bearer_scheme)],
    _cookie: Annotated[str | None, Depends(_cookie_scheme)],
) -> Principal:
    """The logged-in experimenter, else 401. On the event loop when the login is known
    without the database (`known_principal`); the database is asked in the thread pool."""
    principal = known_principal(request)
    if principal is False:
        principal = await run_in_threadpool(principal_of, request)
    assert not isinstance(principal, bool)
    if principal is None:
        raise HTTPException(
            status_code=401, detail="not logged in", headers={"WWW-Authenticate": "Bearer"}
        )
    return principal


CurrentUser = Annotated[Principal, Depends(current_user)]
