"""Server settings, read from the environment (prefix ``COHAND_``) with pydantic-settings.

Nothing here holds a secret: there is no default password and no signing key. Session tokens
are random (`secrets`) and stored hashed, so the server needs no key of its own.

The default database is one SQLite file per user, whatever the working directory:
``$XDG_DATA_HOME/cohand/cohand.db``, or ``~/.local/share/cohand/cohand.db`` when
``XDG_DATA_HOME`` is unset or not an absolute path (XDG Base Directory Specification 0.8).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Literal
from urllib.parse import urlsplit

from pydantic import Field, field_validator
from pydantic_settings import BaseSettings, NoDecode, SettingsConfigDict
from sqlalchemy.engine import make_url


def data_dir(environ: Mapping[str, str] | None = None) -> Path:
    """cohand's per-user data folder (see the module docstring); not created here."""
    env = os.environ if environ is None else environ
    base = env.get("XDG_DATA_HOME", "")
    root = Path(base) if base and Path(base).is_absolute() else Path.home() / ".local" / "share"
    return root / "cohand"


def default_database_url(environ: Mapping[str, str] | None = None) -> str:
    """``sqlite:///<data_dir>/cohand.db`` (an absolute path: four slashes in all)."""
    return f"sqlite:///{data_dir(environ) / 'cohand.db'}"


def sqlite_file(url: str) -> Path | None:
    """The file of a SQLite URL (None for another backend or an in-memory database)."""
    parsed = make_url(url)
    if parsed.get_backend_name() != "sqlite" or parsed.database in (None, "", ":memory:"):
        return None
    return Path(parsed.database).expanduser().resolve()


def describe_database(url: str) -> str:
    """Where the data lives, for a person: the SQLite file, or the URL without its password."""
    path = sqlite_file(url)
    if path is not None:
        return f"SQLite file {path}"
    return make_url(url).render_as_string(hide_password=True)


def prepare_database_location(url: str) -> None:
    """Create the folder of a SQLite file if it is missing (SQLite creates only the file)."""
    path = sqlite_file(url)
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)


MAX_DEFAULT_BODY_WORKERS = 4
"""The most body workers started by default (each an interpreter of about 45 MB at rest)."""


def default_body_workers() -> int:
    """As many body workers as the machine (or CPU set) has cores, up to
    `MAX_DEFAULT_BODY_WORKERS`, on two or more cores; none on one.

    One per core, not one fewer: the serving process spends much of a trial waiting (for the
    interpreter lock, the write lock, the disk), so on 2 cores two workers keep every body off
    its interpreter, which is what four labs posting at once queue on. Measured with
    `benchmarks/bench_api.py` (4 sessions posting at once, runs alternated): p99 38–48 ms in 5
    runs with two workers against 44–63 ms in 6 with one for MessagePack bodies, 50–61 ms
    against 60–73 ms for JSON, and less server CPU per trial."""
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        cores = os.cpu_count() or 1
    return min(cores, MAX_DEFAULT_BODY_WORKERS) if cores >= 2 else 0


class Settings(BaseSettings):
    """Everything the app factory and the commands need; one instance per app.

    Attributes:
        database_url: SQLAlchemy URL. By default the per-user SQLite file of
            `default_database_url()`; PostgreSQL as
            ``postgresql+psycopg://user:password@host:port/db`` (psycopg 3).
        host, port: where `cohand serve` listens (API and pages).
        public_url: the address other devices reach the console at, e.g.
            ``http://192.168.1.20:8000`` (scheme, host, optional port; no path). Questionnaire
            links and their QR codes use it; unset, they use the address the experimenter's
            browser opened.
        viewer_port: port of the live 3D view (viser), served on the same host; the viewer has
            no login of its own, so keep `host` on loopback or behind the lab's firewall.
        max_body_bytes: largest accepted request body; larger ones get 413.
        auth_session_hours: lifetime of a login (cookie and bearer token), hours.
        auth_cache_s: how long this process trusts a verified login or visibility check
            without asking the database again, s (`server.auth_cache`; changes made through
            this server take effect at once, changes made elsewhere after at most this; 0:
            ask every time).
        cookie_secure: mark the login cookie Secure (set it when served over HTTPS).
        login_max_failures, login_window_s: more than `login_max_failures` failed logins for
            one username from one client address within `login_window_s` seconds -> 429.
        login_ip_max_failures: failed logins allowed from one client address (any usernames)
            within `login_window_s`; more -> 429 for that address.
        login_account_max_failures: failed logins allowed for one username (from any address)
            within `login_window_s`; more -> 429 for that username. This trades a temporary
            lock-out of the account for protection against guessing from many addresses.
        login_max_concurrent: password checks (argon2) running at once; a login beyond that
            gets 429 with Retry-After, so a flood of logins cannot take every core.
        trusted_proxies: addresses of reverse proxies whose X-Forwarded-For / X-Forwarded-Proto
            headers are believed (comma-separated, e.g. "10.0.0.5,10.0.0.6"). Empty (default):
            no forwarding header is trusted, not even from loopback; the client address is the
            TCP peer's.
        questionnaire_token_days: how long a questionnaire link stays valid after it was
            issued, days (410 afterwards; issuing the session's link again starts anew).
        allowed_origins: extra browser origins (``https://console.lab.example``) allowed to
            send cookie-authenticated requests, besides the server's own (the Host header's).
        argon2_time_cost, argon2_memory_kib, argon2_parallelism: password hashing cost
            (argon2id; the defaults are argon2-cffi's, RFC 9106's low-memory profile).
        sqlite_busy_timeout_ms: how long SQLite waits for a lock before failing.
        sqlite_synchronous: "FULL" (default: every commit is on disk before it is answered,
            so a power cut loses nothing committed) or "NORMAL" (faster commits; in WAL mode
            still safe against a crash of the process, but a power cut may lose the last
            commits).
        environment_factory: optional ``module:callable`` that builds the trial environment
            of synthetic sessions (default: cohand's MuJoCo simulation).
        robot_model: the Panda model of cohand's simulation: "builtin" (default, offline) or
            "menagerie" (the MuJoCo Menagerie Panda; needs the mujoco-menagerie package with its
            files, or ``MENAGERIE_ROOT``; checked when a synthetic session is created).
        ws_queue_size: events buffered per WebSocket client before it is disconnected.
        shutdown_grace_s: how long shutdown waits for a worker to finish its trial.
        body_workers: processes, besides the serving one, that read posted raw-signal trial
            bodies and encode them for storage (`server.body_workers`), so that several labs
            posting at once use more than one core. Default (`default_body_workers`): one per
            core, up to 4, on a machine (or CPU set) of two or more cores, else 0; 0: the
            serving process reads every body itself.
    """

    model_config = SettingsConfigDict(env_prefix="COHAND_", extra="ignore")

    database_url: str = Field(default_factory=default_database_url)
    host: str = "127.0.0.1"
    port: int = Field(default=8000, ge=1, le=65535)
    public_url: str | None = None
    viewer_port: int = Field(default=8080, ge=1, le=65535)
    max_body_bytes: int = Field(default=32 * 1024 * 1024, ge=1024)
    auth_session_hours: float = Field(default=12.0, gt=0.0, le=24.0 * 30)
    auth_cache_s: float = Field(default=1.0, ge=0.0, le=60.0)
    cookie_secure: bool = False
    login_max_failures: int = Field(default=5, ge=1)
    login_window_s: float = Field(default=300.0, gt=0.0)
    login_ip_max_failures: int = Field(default=20, ge=1)
    login_account_max_failures: int = Field(default=20, ge=1)
    login_max_concurrent: int = Field(default=2, ge=1)
    trusted_proxies: Annotated[list[str], NoDecode] = Field(default_factory=list)
    allowed_origins: Annotated[list[str], NoDecode] = Field(default_factory=list)
    questionnaire_token_days: float = Field(default=14.0, gt=0.0)
    argon2_time_cost: int = Field(default=3, ge=1)
    argon2_memory_kib: int = Field(default=65536, ge=8)
    argon2_parallelism: int = Field(default=4, ge=1)
    sqlite_busy_timeout_ms: int = Field(default=10000, ge=0)
    sqlite_synchronous: Literal["FULL", "NORMAL"] = "FULL"
    environment_factory: str | None = None
    robot_model: Literal["builtin", "menagerie"] = "builtin"
    ws_queue_size: int = Field(default=1000, ge=1)
    shutdown_grace_s: float = Field(default=30.0, ge=0.0)
    body_workers: int = Field(default_factory=default_body_workers, ge=0, le=16)

    @field_validator("database_url")
    @classmethod
    def _known_backend(cls, value: str) -> str:
        if not value.startswith(("sqlite", "postgresql")):
            raise ValueError("database_url: only sqlite and postgresql URLs are supported")
        return value

    @field_validator("trusted_proxies", "allowed_origins", mode="before")
    @classmethod
    def _comma_list(cls, value: object) -> object:
        if isinstance(value, str):
            return [part.strip() for part in value.split(",") if part.strip()]
        return value

    @field_validator("allowed_origins")
    @classmethod
    def _origins(cls, value: list[str]) -> list[str]:
        for origin in value:
            if not origin.startswith(("http://", "https://")) or origin.count("/") != 2:
                raise ValueError(
                    f"allowed_origins: {origin!r} is not an origin like https://host[:port]"
                )
        return [o.lower() for o in value]

    @field_validator("public_url")
    @classmethod
    def _public_url(cls, value: str | None) -> str | None:
        if value is None or not value.strip():
            return None
        text = value.strip()
        try:
            parts = urlsplit(text)
            port = parts.port  # raises on a port that is not a number in 0..65535
        except ValueError as exc:
            raise ValueError(f"public_url: {exc}") from None
        if parts.scheme not in ("http", "https") or not parts.hostname:
            raise ValueError(
                "public_url: expected http://HOST[:PORT] or https://HOST[:PORT], "
                f"e.g. http://192.168.1.20:8000, got {text!r}"
            )
        if parts.path not in ("", "/") or parts.query or parts.fragment or parts.username:
            raise ValueError(f"public_url: expected no path, query or user name, got {text!r}")
        host = f"[{parts.hostname}]" if ":" in parts.hostname else parts.hostname
        return f"{parts.scheme}://{host}" + (f":{port}" if port is not None else "")

    @field_validator("environment_factory")
    @classmethod
    def _import_path(cls, value: str | None) -> str | None:
        if value is not None and (value.count(":") != 1 or value.startswith(":")):
            raise ValueError("environment_factory: expected 'package.module:callable'")
        return value
