"""Alembic, driven from code: no alembic.ini is needed, installed or editable.

The migration scripts live in the top-level `migrations` package (env.py, versions/), which is
installed with cohand, so `script_location` is found from the import system, not from the
current directory. Migrations run on a connection handed to env.py through
``Config.attributes["connection"]``, so the URL (and its password) never passes through
Alembic's ini interpolation.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

from alembic import command
from alembic.config import Config
from alembic.runtime.migration import MigrationContext
from alembic.script import ScriptDirectory
from sqlalchemy import Engine


def _is_ours(path: Path) -> bool:
    return (path / "env.py").is_file() and (path / "versions" / "0001_initial.py").is_file()


def script_location() -> Path:
    """The directory of cohand's `migrations` package (holds env.py and versions/).

    Looked up through the import system (an installed or editable cohand), else next to the
    `server` package (a source checkout run without installing).
    """
    spec = importlib.util.find_spec("migrations")
    if spec is not None and spec.submodule_search_locations:
        for location in spec.submodule_search_locations:
            if _is_ours(Path(location)):
                return Path(location)
    beside = Path(__file__).resolve().parents[2] / "migrations"
    if _is_ours(beside):
        return beside
    raise RuntimeError("migrations: cohand's migration scripts are not installed")


def alembic_config(url: str | None = None) -> Config:
    """An Alembic Config equivalent to an alembic.ini pointing at cohand's migrations.

    With `url`, command-line style use works too (e.g. `command.revision(cfg, autogenerate=True)`
    for a developer writing the next migration).
    """
    cfg = Config()
    cfg.set_main_option("script_location", str(script_location()))
    cfg.set_main_option("path_separator", "os")
    if url is not None:
        cfg.set_main_option("sqlalchemy.url", url.replace("%", "%%"))
    return cfg


def upgrade(engine: Engine, revision: str = "head") -> None:
    """`alembic upgrade <revision>` on `engine`, in one transaction."""
    with engine.begin() as conn:
        cfg = alembic_config()
        cfg.attributes["connection"] = conn
        command.upgrade(cfg, revision)


def downgrade(engine: Engine, revision: str = "base") -> None:
    """`alembic downgrade <revision>` on `engine`, in one transaction."""
    with engine.begin() as conn:
        cfg = alembic_config()
        cfg.attributes["connection"] = conn
        command.downgrade(cfg, revision)


def current_revision(engine: Engine) -> str | None:
    """The revision the database is at (None for an empty database)."""
    with engine.connect() as conn:
        return MigrationContext.configure(conn).get_current_revision()


def head_revision() -> str | None:
    """The newest revision among the installed migration scripts."""
    return ScriptDirectory.from_config(alembic_config()).get_current_head()
