"""Initial schema: users and logins, studies, participants, sessions, trials, policy snapshots,
questionnaire tokens and responses, and the audit trail.

Written from Alembic's autogenerate output and reviewed by hand: constraint names follow
`server.db.base.NAMING_CONVENTION`; timestamps are stored timezone-aware (UTC); floats are
double precision; the partial unique index allows one running session per participant.

Revision ID: 0001
Revises:
Create Date: 2026-12-12
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0001"
down_revision: str | None = None
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def _ts(name: str, *, nullable: bool) -> sa.Column:
    return sa.Column(name, sa.DateTime(timezone=True), nullable=nullable)


def upgrade() -> None:
    op.create_table(
        "users",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("username", sa.String(length=64), nullable=False),
        sa.Column("password_hash", sa.String(length=255), nullable=False),
        sa.Column("is_active", sa.Boolean(), nullable=False),
        _ts("created_at", nullable=False),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_users")),
        sa.UniqueConstraint("username", name=op.f("uq_users_username")),
    )
    op.create_table(
        "participants",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("code", sa.String(length=32), nullable=False),
        sa.Column("notes", sa.Text(), nullable=False),
        sa.Column("consent_date", sa.Date(), nullable=True),
        sa.Column("consent_form_version", sa.String(length=64), nullable=True),
        _ts("consent_recorded_at", nullable=True),
        _ts("created_at", nullable=False),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_participants")),
        sa.UniqueConstraint("code", name=op.f("uq_participants_code")),
    )
    op.create_table(
        "auth_sessions",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("user_id", sa.Integer(), nullable=False),
        sa.Column("token_hash", sa.String(length=64), nullable=False),
        _ts("created_at", nullable=False),
        _ts("expires_at", nullable=False),
        sa.ForeignKeyConstraint(
            ["user_id"],
            ["users.id"],
            name=op.f("fk_auth_sessions_user_id_users"),
            ondelete="CASCADE",
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_auth_sessions")),
        sa.UniqueConstraint("token_hash", name=op.f("uq_auth_sessions_token_hash")),
    )
    op.create_index(op.f("ix_auth_sessions_user_id"), "auth_sessions", ["user_id"])

    op.create_table(
        "events",
        sa.Column("id", sa.Integer(), nullable=False),
        _ts("created_at", nullable=False),
        sa.Column("actor", sa.String(length=100), nullable=False),
        sa.Column("user_id", sa.Integer(), nullable=True),
        sa.Column("kind", sa.String(length=64), nullable=False),
        sa.Column("target_type", sa.String(length=32), nullable=True),
        sa.Column("target_id", sa.Integer(), nullable=True),
        sa.Column("detail", sa.JSON(), nullable=False),
        sa.ForeignKeyConstraint(
            ["user_id"], ["users.id"], name=op.f("fk_events_user_id_users"), ondelete="SET NULL"
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_events")),
    )
    op.create_index(op.f("ix_events_created_at"), "events", ["created_at"])
    op.create_index(op.f("ix_events_kind"), "events", ["kind"])
    op.create_index("ix_events_target", "events", ["target_type", "target_id"])

    op.create_table(
        "studies",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("name", sa.String(length=200), nullable=False),
        sa.Column("description", sa.Text(), nullable=False),
        sa.Column("protocol", sa.JSON(), nullable=False),
        sa.Column("action_space", sa.JSON(), nullable=False),
        sa.Column("policy_name", sa.String(length=64), nullable=False),
        sa.Column("policy_params", sa.JSON(), nullable=False),
        sa.Column("scoring_params", sa.JSON(), nullable=False),
        _ts("created_at", nullable=False),
        sa.Column("created_by", sa.Integer(), nullable=True),
        sa.ForeignKeyConstraint(
            ["created_by"],
            ["users.id"],
            name=op.f("fk_studies_created_by_users"),
            ondelete="SET NULL",
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_studies")),
        sa.UniqueConstraint("name", name=op.f("uq_studies_name")),
    )

    op.create_table(
        "sessions",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("study_id", sa.Integer(), nullable=False),
        sa.Column("participant_id", sa.Integer(), nullable=False),
        sa.Column("status", sa.String(length=16), nullable=False),
        sa.Column("protocol", sa.JSON(), nullable=False),
        sa.Column("action_space", sa.JSON(), nullable=False),
        sa.Column("policy_name", sa.String(length=64), nullable=False),
        sa.Column("policy_params", sa.JSON(), nullable=False),
        sa.Column("seed", sa.BigInteger(), nullable=False),
        sa.Column("human_source", sa.String(length=16), nullable=False),
        sa.Column("human_profile", sa.String(length=32), nullable=True),
        sa.Column("human_seed", sa.BigInteger(), nullable=True),
        sa.Column("pace", sa.String(length=16), nullable=False),
        sa.Column("scoring_params", sa.JSON(), nullable=False),
        sa.Column("scoring", sa.JSON(), nullable=True),
        sa.Column("e_max", sa.Double(), nullable=True),
        sa.Column("protocol_state", sa.JSON(), nullable=False),
        sa.Column("pending_action", sa.String(length=16), nullable=True),
        sa.Column("last_error", sa.Text(), nullable=True),
        _ts("created_at", nullable=False),
        _ts("started_at", nullable=True),
        _ts("finished_at", nullable=True),
        _ts("updated_at", nullable=False),
        sa.Column("created_by", sa.Integer(), nullable=True),
        sa.CheckConstraint(
            "status IN ('created', 'running', 'paused', 'completed', 'aborted')",
            name=op.f("ck_sessions_status"),
        ),
        sa.CheckConstraint(
            "human_source IN ('synthetic', 'external')", name=op.f("ck_sessions_human_source")
        ),
        sa.CheckConstraint("pace IN ('fast', 'realtime')", name=op.f("ck_sessions_pace")),
        sa.CheckConstraint(
            "pending_action IS NULL OR pending_action IN ('pause')",
            name=op.f("ck_sessions_pending_action"),
        ),
        sa.ForeignKeyConstraint(
            ["study_id"],
            ["studies.id"],
            name=op.f("fk_sessions_study_id_studies"),
            ondelete="RESTRICT",
        ),
        sa.ForeignKeyConstraint(
            ["participant_id"],
            ["participants.id"],
            name=op.f("fk_sessions_participant_id_participants"),
            ondelete="RESTRICT",
        ),
        sa.ForeignKeyConstraint(
            ["created_by"],
            ["users.id"],
            name=op.f("fk_sessions_created_by_users"),
            ondelete="SET NULL",
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_sessions")),
    )
    op.create_index(op.f("ix_sessions_study_id"), "sessions", ["study_id"])
    op.create_index(op.f("ix_sessions_participant_id"), "sessions", ["participant_id"])
    op.create_index(op.f("ix_sessions_status"), "sessions", ["status"])
    op.create_index(
        "uq_sessions_running_participant",
        "sessions",
        ["participant_id"],
        unique=True,
        sqlite_where=sa.text("status = 'running'"),
        postgresql_where=sa.text("status = 'running'"),
    )

    op.create_table(
        "trials",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("session_id", sa.Integer(), nullable=False),
        sa.Column("number", sa.Integer(), nullable=False),
        sa.Column("phase", sa.String(length=16), nullable=False),
        sa.Column("arm", sa.Integer(), nullable=False),
        sa.Column("beta", sa.Double(), nullable=False),
        sa.Column("distance", sa.Double(), nullable=False),
        sa.Column("duration", sa.Double(), nullable=False),
        sa.Column("source", sa.String(length=16), nullable=False),
        sa.Column("signals", sa.LargeBinary(), nullable=True),
        sa.Column("tau_raw", sa.Double(), nullable=True),
        sa.Column("tau", sa.Double(), nullable=True),
        sa.Column("mean_attention", sa.Double(), nullable=True),
        sa.Column("min_posture", sa.Double(), nullable=True),
        sa.Column("t_min_posture", sa.Double(), nullable=True),
        sa.Column("energy", sa.Double(), nullable=True),
        sa.Column("energy_cost_raw", sa.Double(), nullable=True),
        sa.Column("c_cognitive", sa.Double(), nullable=False),
        sa.Column("c_physical", sa.Double(), nullable=False),
        sa.Column("c_energy", sa.Double(), nullable=False),
        sa.Column("reward", sa.Double(), nullable=False),
        sa.Column("weights", sa.JSON(), nullable=False),
        sa.Column("request_sha256", sa.String(length=64), nullable=True),
        _ts("started_at", nullable=True),
        _ts("finished_at", nullable=False),
        sa.CheckConstraint("number >= 1", name=op.f("ck_trials_number_positive")),
        sa.CheckConstraint(
            "source IN ('simulated', 'signals', 'scores')", name=op.f("ck_trials_source")
        ),
        sa.ForeignKeyConstraint(
            ["session_id"],
            ["sessions.id"],
            name=op.f("fk_trials_session_id_sessions"),
            ondelete="CASCADE",
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_trials")),
        sa.UniqueConstraint("session_id", "number", name="uq_trials_session_number"),
    )

    op.create_table(
        "policy_snapshots",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("session_id", sa.Integer(), nullable=False),
        sa.Column("after_trial", sa.Integer(), nullable=False),
        sa.Column("state", sa.JSON(), nullable=False),
        sa.Column("index_values", sa.JSON(), nullable=False),
        sa.Column("counts", sa.JSON(), nullable=False),
        _ts("created_at", nullable=False),
        sa.ForeignKeyConstraint(
            ["session_id"],
            ["sessions.id"],
            name=op.f("fk_policy_snapshots_session_id_sessions"),
            ondelete="CASCADE",
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_policy_snapshots")),
        sa.UniqueConstraint("session_id", "after_trial", name="uq_policy_snapshots_session_trial"),
    )

    op.create_table(
        "questionnaire_tokens",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("session_id", sa.Integer(), nullable=False),
        sa.Column("token_hash", sa.String(length=64), nullable=False),
        _ts("created_at", nullable=False),
        _ts("spent_at", nullable=True),
        sa.ForeignKeyConstraint(
            ["session_id"],
            ["sessions.id"],
            name=op.f("fk_questionnaire_tokens_session_id_sessions"),
            ondelete="CASCADE",
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_questionnaire_tokens")),
        sa.UniqueConstraint("session_id", name=op.f("uq_questionnaire_tokens_session_id")),
        sa.UniqueConstraint("token_hash", name=op.f("uq_questionnaire_tokens_token_hash")),
    )

    op.create_table(
        "questionnaire_responses",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("session_id", sa.Integer(), nullable=False),
        sa.Column("instrument", sa.String(length=32), nullable=False),
        sa.Column("item", sa.String(length=64), nullable=False),
        sa.Column("value", sa.JSON(), nullable=False),
        _ts("submitted_at", nullable=False),
        sa.ForeignKeyConstraint(
            ["session_id"],
            ["sessions.id"],
            name=op.f("fk_questionnaire_responses_session_id_sessions"),
            ondelete="CASCADE",
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_questionnaire_responses")),
        sa.UniqueConstraint(
            "session_id", "instrument", "item", name="uq_questionnaire_responses_item"
        ),
    )
    op.create_index(
        op.f("ix_questionnaire_responses_session_id"), "questionnaire_responses", ["session_id"]
    )


def downgrade() -> None:
    op.drop_index(
        op.f("ix_questionnaire_responses_session_id"), table_name="questionnaire_responses"
    )
    op.drop_table("questionnaire_responses")
    op.drop_table("questionnaire_tokens")
    op.drop_table("policy_snapshots")
    op.drop_table("trials")
    op.drop_index("uq_sessions_running_participant", table_name="sessions")
    op.drop_index(op.f("ix_sessions_status"), table_name="sessions")
    op.drop_index(op.f("ix_sessions_participant_id"), table_name="sessions")
    op.drop_index(op.f("ix_sessions_study_id"), table_name="sessions")
    op.drop_table("sessions")
    op.drop_table("studies")
    op.drop_index("ix_events_target", table_name="events")
    op.drop_index(op.f("ix_events_kind"), table_name="events")
    op.drop_index(op.f("ix_events_created_at"), table_name="events")
    op.drop_table("events")
    op.drop_index(op.f("ix_auth_sessions_user_id"), table_name="auth_sessions")
    op.drop_table("auth_sessions")
    op.drop_table("participants")
    op.drop_table("users")
