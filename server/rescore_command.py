"""`cohand rescore SESSION --config FILE.json [--out FILE]`: a stored session scored again.

The config is a JSON object of ScoringConfig fields (`experiment.metrics.ScoringConfig.to_dict`
form: e_max J, object_radius m, gamma, gaze_pitch rad, ranges {joint: {dofs, q_min, q_max} rad},
weights); fields left out keep the session's stored values, so ``{}`` reproduces the stored
metrics exactly and ``{"weights": [1, 0, 0]}`` changes only the weights. Nothing is written to
the database (`server.rescore`). The result goes to --out (CSV when the name ends in .csv,
else JSON) or, without --out, as JSON to standard output. The database is COHAND_DATABASE_URL
(default ./cohand.db) unless --database-url names another.

`register(subparsers)` adds the command to the cohand CLI (cohand.cli.COMMAND_MODULES).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from server.settings import Settings


def register(subparsers: Any) -> None:
    """Add `rescore` to an argparse subparsers object."""
    p = subparsers.add_parser(
        "rescore",
        help="score a stored session again with other settings (writes nothing)",
        description=__doc__.split("\n\n")[1] if __doc__ else None,
    )
    p.add_argument("session", type=int, help="the session's id")
    p.add_argument("--config", type=Path, required=True, help="JSON object of ScoringConfig fields")
    p.add_argument("--out", type=Path, help="output file: .csv for CSV, else JSON")
    p.add_argument("--database-url", help="SQLAlchemy URL (default: COHAND_DATABASE_URL)")
    p.set_defaults(func=run_rescore)


def _read_config(path: Path) -> dict[str, Any]:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ValueError(f"--config: cannot read {path}: {exc.strerror or exc}") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"--config: {path} is not JSON ({exc.msg}, line {exc.lineno})") from None
    if not isinstance(data, dict):
        raise ValueError(f"--config: {path} must hold a JSON object of ScoringConfig fields")
    return data


def rescore(
    session_id: int, changes: dict[str, Any], *, database_url: str | None = None
) -> dict[str, Any]:
    """The rescored session (see `server.rescore.rescore_session`), from the database."""
    from sqlalchemy import inspect

    from server.db.engine import Database
    from server.rescore import rescore_session

    settings = Settings() if database_url is None else Settings(database_url=database_url)
    database = Database(settings.database_url)
    try:
        if "sessions" not in inspect(database.engine).get_table_names():
            raise ValueError(f"--database-url: no cohand database at {settings.database_url}")
        with database.read() as db:
            return rescore_session(db, session_id, changes)
    finally:
        database.dispose()


def run_rescore(args: argparse.Namespace) -> int:
    from server.rescore import UnknownSessionError, to_csv

    try:
        changes = _read_config(args.config)
        result = rescore(args.session, changes, database_url=args.database_url)
    except (ValueError, UnknownSessionError) as exc:
        print(f"cohand rescore: {exc}", file=sys.stderr)
        return 1
    if args.out is None:
        json.dump(result, sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    text = to_csv(result) if args.out.suffix.lower() == ".csv" else json.dumps(result, indent=2)
    try:
        args.out.write_text(text, encoding="utf-8")
    except OSError as exc:
        print(f"cohand rescore: --out: cannot write {args.out}: {exc.strerror}", file=sys.stderr)
        return 1
    n = len(result["trials"])
    print(f"rescored {n} trial(s) of session {args.session} -> {args.out}", file=sys.stderr)
    return 0
