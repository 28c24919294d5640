"""cohand's Alembic migrations (env.py, versions/), installed with the package.

Run them with `server.db.migrate.upgrade(engine)`; `cohand serve` does so at start.
"""
