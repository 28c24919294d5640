"""Package hygiene: the science core stays free of web, database and thread imports; the CLI."""

from __future__ import annotations

import subprocess
import sys

FORBIDDEN = (
    "fastapi",
    "starlette",
    "uvicorn",
    "sqlalchemy",
    "alembic",
    "psycopg",
    "threading",
    "viser",
    "server",
)


def test_import_experiment_pulls_in_no_web_database_or_threads():
    code = (
        "import sys, experiment, experiment.metrics, experiment.policies, experiment.actions, "
        "experiment.protocol, experiment.analysis, experiment.questionnaires, experiment.session; "
        f"bad = [m for m in {FORBIDDEN!r} if m in sys.modules]; print(','.join(bad))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_cli_help_lists_the_commands():
    out = subprocess.run(
        [sys.executable, "-m", "cohand", "--help"], capture_output=True, text=True, check=True
    )
    assert "commands" in out.stdout
