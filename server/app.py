"""The app factory: `create_app(settings)` -> a FastAPI app with everything injected.

Start-up (lifespan) takes the database's runner lease (`server.lease`: one serving process per
database; a second one fails to start with `LeaseHeldError`), applies the migrations
(`alembic upgrade head`) and lets the session runner resume the sessions a previous process
left running; shutdown stops the workers between frames (their sessions stay running, to be
resumed next time), closes the engine and gives the lease up. The body workers
(`server.body_workers`) start before the runner resumes anything and stop at shutdown.

Middleware, outermost first: the body limit (413), then `BrowserGuardMiddleware` (security
headers, Origin / Sec-Fetch-Site check, JSON content type).
"""

from __future__ import annotations

import gc
from collections.abc import AsyncIterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import asynccontextmanager

from fastapi import Depends, FastAPI
from fastapi.concurrency import run_in_threadpool

from server import access, log_filters
from server.blas import single_threaded_blas
from server.body_limit import BodyLimitMiddleware
from server.body_workers import BodyWorkers
from server.db import migrate
from server.db.engine import Database
from server.deps import AppContext
from server.environments import EnvironmentFactory, resolve_factory
from server.errors import install_handlers
from server.lease import RunnerLease
from server.live.service import LiveService
from server.middleware import BrowserGuardMiddleware
from server.pubsub import EventHub
from server.rate_limit import CheckSlots, LoginLimiter
from server.routes import api_router, pages, results, study_members, ws
from server.routes import live as live_routes
from server.routes import rescore as rescore_routes
from server.routes import viewer as viewer_routes
from server.runner import SessionRunner
from server.security import Passwords
from server.settings import Settings
from server.viewer.service import ViewerService


def create_app(
    settings: Settings | None = None,
    *,
    environment_factory: EnvironmentFactory | None = None,
    viewer: ViewerService | None = None,
    lease: RunnerLease | None = None,
) -> FastAPI:
    """Build the app.

    Args:
        settings: server settings (default: read from the environment).
        environment_factory: builds the TrialEnvironment of a synthetic session from its
            SessionConfig (default: `server.environments.resolve_factory(settings)`).
        viewer: the live 3D view (`cohand serve` passes one); started and stopped with the
            app, fed by the runner, reached by the routes as ``app.state.viewer``. Without
            it the viewer routes answer 409.
        lease: the database's runner lease, possibly already held (`cohand serve` takes it
            before starting uvicorn, to refuse with one line); default: a new one, taken at
            start-up. Released at shutdown.
    """
    settings = settings if settings is not None else Settings()
    single_threaded_blas()
    database = Database(
        settings.database_url,
        busy_timeout_ms=settings.sqlite_busy_timeout_ms,
        sqlite_synchronous=settings.sqlite_synchronous,
        auth_cache_s=settings.auth_cache_s,
    )
    hub = EventHub(settings.ws_queue_size)
    runner = SessionRunner(
        database,
        hub,
        environment_factory if environment_factory is not None else resolve_factory(settings),
        shutdown_grace_s=settings.shutdown_grace_s,
    )
    ctx = AppContext(
        settings=settings,
        database=database,
        hub=hub,
        runner=runner,
        passwords=Passwords(
            settings.argon2_time_cost, settings.argon2_memory_kib, settings.argon2_parallelism
        ),
        limiter=LoginLimiter(
            settings.login_max_failures,
            settings.login_window_s,
            ip_max_failures=settings.login_ip_max_failures,
            account_max_failures=settings.login_account_max_failures,
        ),
        login_slots=CheckSlots(settings.login_max_concurrent),
        background=ThreadPoolExecutor(max_workers=2, thread_name_prefix="cohand-bg"),
        bodies=BodyWorkers(settings.body_workers),
    )
    if viewer is not None:
        viewer.attach(runner)
    # The live lab's receivers and button log (server.live), on the server's event loop.
    live = LiveService(database)
    lease = lease if lease is not None else RunnerLease(settings.database_url)

    @asynccontextmanager
    async def lifespan(_app: FastAPI) -> AsyncIterator[None]:
        log_filters.install()
        await run_in_threadpool(lease.acquire)
        try:
            await run_in_threadpool(migrate.upgrade, database.engine)
        except BaseException:
            lease.release()
            raise
        if viewer is not None:
            await run_in_threadpool(viewer.start)
        await run_in_threadpool(ctx.bodies.start)
        await run_in_threadpool(runner.recover)
        await live.start()
        # Everything alive now (modules, models, schemas) lives as long as the server: keep it
        # out of the cyclic collector's full passes, which otherwise add tens of ms to the
        # occasional request that triggers one.
        gc.collect()
        gc.freeze()
        try:
            yield
        finally:
            await live.stop()
            await run_in_threadpool(runner.shutdown)
            if viewer is not None:
                await run_in_threadpool(viewer.stop)
            ctx.background.shutdown(wait=True)
            await run_in_threadpool(ctx.bodies.stop)
            database.dispose()
            lease.release()

    app = FastAPI(
        title="cohand",
        summary="Lab console for adaptive robot-to-human handovers",
        version="0.1.0",
        lifespan=lifespan,
        docs_url=None,  # served offline by server.routes.pages
        redoc_url=None,
    )
    app.state.ctx = ctx
    app.state.viewer = viewer
    app.state.live = live
    app.state.lease = lease
    install_handlers(app)
    app.add_middleware(
        BrowserGuardMiddleware,
        viewer_port=settings.viewer_port,
        allowed_origins=settings.allowed_origins,
    )
    app.add_middleware(BodyLimitMiddleware, max_bytes=settings.max_body_bytes)
    # Every /api route: ids in the path and query must be the experimenter's (server.access).
    guarded = [Depends(access.guard)]
    app.include_router(api_router(), prefix="/api", dependencies=guarded)
    app.include_router(study_members.router, prefix="/api", dependencies=guarded)
    app.include_router(ws.router)
    app.include_router(live_routes.router, prefix="/api", dependencies=guarded)
    app.include_router(live_routes.ws_router)
    app.include_router(rescore_routes.router, prefix="/api", dependencies=guarded)
    app.include_router(results.router, prefix="/api", dependencies=guarded)
    app.include_router(viewer_routes.router, prefix="/api", dependencies=guarded)
    pages.install(app)
    return app
