#!/usr/bin/env bash
# Start (or reuse) a throw-away PostgreSQL cluster on loopback for cohand's database tests and
# print its SQLAlchemy URL (postgresql+psycopg://...) on stdout; everything else goes to stderr.
#
# - Installs Debian's `postgresql` with apt-get when no server binaries are present (as root).
# - The cluster runs as a non-root user (`postgres` if it exists, else a system user created
#   here), listens on 127.0.0.1 only, keeps its socket inside its own directory, and uses
#   scram-sha-256 with a random password kept (mode 600) next to the data directory.
# - Idempotent: a second run reuses the running cluster and the database.
# - fsync is off: the cluster holds test data only and is thrown away.
#
# Environment: COHAND_PG_PORT (54329), COHAND_PG_DIR (/tmp/cohand-pg-$PORT),
# COHAND_PG_DB (cohand_test), COHAND_PG_USER (cohand).
set -euo pipefail

PORT="${COHAND_PG_PORT:-54329}"
BASE="${COHAND_PG_DIR:-/tmp/cohand-pg-$PORT}"
DB="${COHAND_PG_DB:-cohand_test}"
ROLE="${COHAND_PG_USER:-cohand}"
DATA="$BASE/data"
PWFILE="$BASE/password"

log() { echo "postgres.sh: $*" >&2; }

find_bindir() {
    local d best=""
    for d in /usr/lib/postgresql/*/bin; do
        if [ -x "$d/initdb" ] && [ -x "$d/pg_ctl" ]; then best="$d"; fi
    done
    printf '%s' "$best"
}

BINDIR="$(find_bindir)"
if [ -z "$BINDIR" ]; then
    if [ "$(id -u)" -ne 0 ]; then
        log "PostgreSQL is not installed and installing it needs root"
        exit 1
    fi
    log "installing Debian's postgresql"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq >&2
    apt-get install -y -qq postgresql >&2
    BINDIR="$(find_bindir)"
    if [ -z "$BINDIR" ]; then
        log "postgresql installed but no server binaries found under /usr/lib/postgresql"
        exit 1
    fi
fi

# Run a command as the cluster's owner: PostgreSQL refuses to run as root.
if [ "$(id -u)" -eq 0 ]; then
    if id -u postgres >/dev/null 2>&1; then
        OWNER=postgres
    else
        OWNER=cohandpg
        id -u "$OWNER" >/dev/null 2>&1 || useradd --system --no-create-home --shell /bin/sh "$OWNER"
    fi
    as_owner() { runuser -u "$OWNER" -- "$@"; }
else
    OWNER="$(id -un)"
    as_owner() { "$@"; }
fi

mkdir -p "$BASE"
if [ "$(id -u)" -eq 0 ]; then chown "$OWNER" "$BASE"; fi
chmod 700 "$BASE"

if [ ! -s "$PWFILE" ]; then
    umask 077
    head -c 32 /dev/urandom | base64 | tr -dc 'A-Za-z0-9' | head -c 32 >"$PWFILE"
    if [ "$(id -u)" -eq 0 ]; then chown "$OWNER" "$PWFILE"; fi
fi
PASSWORD="$(cat "$PWFILE")"

if [ ! -f "$DATA/PG_VERSION" ]; then
    log "initialising a cluster in $DATA (owner $OWNER)"
    as_owner "$BINDIR/initdb" -D "$DATA" -U "$ROLE" --pwfile="$PWFILE" \
        --auth-local=scram-sha-256 --auth-host=scram-sha-256 -E UTF8 --locale=C.UTF-8 >&2 \
        || as_owner "$BINDIR/initdb" -D "$DATA" -U "$ROLE" --pwfile="$PWFILE" \
            --auth-local=scram-sha-256 --auth-host=scram-sha-256 -E UTF8 --no-locale >&2
fi

export PGPASSWORD="$PASSWORD"
if ! "$BINDIR/pg_isready" -q -h 127.0.0.1 -p "$PORT"; then
    log "starting PostgreSQL on 127.0.0.1:$PORT"
    as_owner "$BINDIR/pg_ctl" -D "$DATA" -l "$BASE/server.log" -w -t 60 \
        -o "-c listen_addresses=127.0.0.1 -p $PORT -k $BASE -c fsync=off" start >&2
fi

for _ in $(seq 1 60); do
    "$BINDIR/pg_isready" -q -h 127.0.0.1 -p "$PORT" && break
    sleep 0.5
done

PSQL=("$BINDIR/psql" -h 127.0.0.1 -p "$PORT" -U "$ROLE" -d postgres -v ON_ERROR_STOP=1 -tAq)
if [ "$("${PSQL[@]}" -c "SELECT 1 FROM pg_database WHERE datname = '$DB'")" != "1" ]; then
    log "creating database $DB"
    "${PSQL[@]}" -c "CREATE DATABASE \"$DB\"" >&2
fi

echo "postgresql+psycopg://$ROLE:$PASSWORD@127.0.0.1:$PORT/$DB"
