"""Trials keep their replay: a nullable, compressed `recording` column on `trials`.

Written from Alembic's autogenerate output and reviewed by hand: one nullable binary column
(BLOB on SQLite, BYTEA on PostgreSQL), so existing rows need no default and external-mode
trials stay NULL. SQLite (3.35 and later) drops the column in place on downgrade.

Revision ID: 0002
Revises: 0001
Create Date: 2026-12-13
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0002"
down_revision: str | None = "0001"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    op.add_column("trials", sa.Column("recording", sa.LargeBinary(), nullable=True))


def downgrade() -> None:
    op.drop_column("trials", "recording")
