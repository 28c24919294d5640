"""Fixtures for the server tests (tests/test_server_*.py) only.

Database tests take their URL from `database_url`: a fresh SQLite file per test, or, with
``COHAND_TEST_DATABASE_URL`` set (e.g. the URL `.ci/postgres.sh` prints), a fresh database on
that PostgreSQL server per test, dropped afterwards.
"""

from __future__ import annotations

import os
import uuid
from collections.abc import Callable, Iterator
from typing import Any

import pytest
from sqlalchemy import create_engine, text
from sqlalchemy.engine import make_url

TEST_DATABASE_ENV = "COHAND_TEST_DATABASE_URL"
EXPERIMENTER = ("alice", "correct horse battery staple")


@pytest.fixture
def database_url(tmp_path: Any) -> Iterator[str]:
    server_url = os.environ.get(TEST_DATABASE_ENV)
    if not server_url:
        yield f"sqlite:///{tmp_path / 'cohand.db'}"
        return
    base = make_url(server_url)
    name = f"cohand_t_{uuid.uuid4().hex[:12]}"
    admin = create_engine(base.set(database="postgres"), isolation_level="AUTOCOMMIT")
    with admin.connect() as conn:
        conn.execute(text(f'CREATE DATABASE "{name}"'))
    try:
        yield base.set(database=name).render_as_string(hide_password=False)
    finally:
        with admin.connect() as conn:
            conn.execute(text(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)'))
        admin.dispose()


@pytest.fixture
def server_settings(database_url: str) -> Any:
    from server.settings import Settings

    # Cheap argon2 parameters keep the suite fast; production uses the library defaults.
    # No body worker processes: one per test app would start an interpreter per test
    # (tests/test_server_body_workers.py runs the app with them).
    return Settings(
        database_url=database_url,
        argon2_time_cost=1,
        argon2_memory_kib=64,
        argon2_parallelism=1,
        shutdown_grace_s=30.0,
        body_workers=0,
    )


@pytest.fixture
def make_client(server_settings: Any) -> Iterator[Callable[..., Any]]:
    """make_client(environment_factory=None, **settings_overrides) -> a started TestClient
    (lifespan entered: migrations applied, runner recovered), closed at teardown."""
    from fastapi.testclient import TestClient

    from server.app import create_app

    opened: list[Any] = []

    def make(environment_factory: Any = None, **overrides: Any) -> Any:
        s = server_settings.model_copy(update=overrides) if overrides else server_settings
        app = create_app(s, environment_factory=environment_factory)
        client = TestClient(app, raise_server_exceptions=False)
        client.__enter__()
        opened.append(client)
        return client

    def close(client: Any) -> None:
        """Stop one client's app before teardown (one app per database holds the lease)."""
        opened.remove(client)
        client.__exit__(None, None, None)

    make.close = close  # type: ignore[attr-defined]  # a function attribute, read by tests
    yield make
    for client in reversed(opened):
        client.__exit__(None, None, None)


@pytest.fixture
def environment_factory() -> Any:
    """The trial environment factory of `anon_client`/`client`; None = cohand's simulation.
    A test module overrides this fixture to run synthetic sessions on its own environment."""
    return None


@pytest.fixture
def anon_client(make_client: Callable[..., Any], environment_factory: Any) -> Any:
    """A client on a fresh database where the experimenter account exists; not logged in."""
    from server.users import create_user

    c = make_client(environment_factory)
    ctx = c.app.state.ctx
    create_user(ctx.database, ctx.passwords, *EXPERIMENTER)
    return c


@pytest.fixture
def client(anon_client: Any) -> Any:
    """A logged-in experimenter's client (login cookie set) on a fresh database."""
    r = anon_client.post(
        "/api/auth/login", json={"username": EXPERIMENTER[0], "password": EXPERIMENTER[1]}
    )
    assert r.status_code == 200, r.text
    return anon_client


SMALL_GRID = {
    "betas": [0.5235987755982988, 1.5707963267948966, 2.6179938779914944],
    "distances": [0.45],
    "durations": [5.0],
}


@pytest.fixture
def new_session(client: Any) -> Callable[..., dict[str, Any]]:
    """new_session(human_source=..., n_trials=5, seed=7, start=True, code=None, **extra) ->
    the created session (JSON). Makes a study on a 3-arm grid and a consenting participant
    when not given (`study_id`, `participant_id` in `extra`)."""
    counter = iter(range(1, 10_000))

    def make(
        human_source: dict[str, Any] | None = None,
        *,
        n_trials: int = 5,
        seed: int = 7,
        start: bool = True,
        **extra: Any,
    ) -> dict[str, Any]:
        k = next(counter)
        if "study_id" not in extra:
            r = client.post(
                "/api/studies",
                json={
                    "name": f"study-{k}",
                    "action_space": SMALL_GRID,
                    "protocol": {"n_trials": n_trials},
                },
            )
            assert r.status_code == 201, r.text
            extra["study_id"] = r.json()["id"]
        if "participant_id" not in extra:
            r = client.post("/api/participants", json={"code": f"P{k:03d}"})
            assert r.status_code == 201, r.text
            pid = r.json()["id"]
            r = client.post(
                f"/api/participants/{pid}/consent",
                json={"date": "2026-01-15", "form_version": "v1"},
            )
            assert r.status_code == 200, r.text
            extra["participant_id"] = pid
        body = {
            "human_source": human_source or {"kind": "external", "e_max": 8.0},
            "seed": seed,
            **extra,
        }
        r = client.post("/api/sessions", json=body)
        assert r.status_code == 201, r.text
        session = r.json()
        if start:
            r = client.post(f"/api/sessions/{session['id']}/start")
            assert r.status_code == 200, r.text
            session = r.json()
        return session

    return make
