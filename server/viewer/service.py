"""The viewer service: the viser server of `cohand serve`, its scene thread and its hub.

`cohand serve` builds one `ViewerService(host, port)` and hands it to `create_app`, which
starts it with the app and stops it at shutdown, attaches its hub to the session runner (every
frame a worker's environment renders goes to `hub.publish_frame`), and puts it on
``app.state.viewer`` for `server.routes.viewer`. viser is imported only when the service
starts, so an app built without a viewer never loads it.
"""

from __future__ import annotations

import logging
import threading
from typing import TYPE_CHECKING, Any

from server.viewer.hub import Replay, Selection, ViewerHub
from server.viewer.view_models import DEFAULT_CACHE_SIZE, ViewModelCache, ViewSpec

if TYPE_CHECKING:
    from server.runner import SessionRunner
    from server.viewer.scene_view import ViewState

log = logging.getLogger("cohand.viewer")


class ViewerService:
    """Start/stop the live 3D view and route selections to it.

    Args:
        host, port: where the viser server listens (its page and websocket).
        tick_hz: the scene thread's tick rate (see `server.viewer.scene_view`).
        cache_size: how many sessions' compiled view models are kept.
    """

    def __init__(
        self,
        host: str = "127.0.0.1",
        port: int = 8080,
        *,
        tick_hz: float | None = None,
        cache_size: int = DEFAULT_CACHE_SIZE,
    ) -> None:
        if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
            raise ValueError(f"port: expected 0..65535, got {port!r}")
        self.host = host
        self.requested_port = port
        self.tick_hz = tick_hz
        self.hub = ViewerHub()
        self.models = ViewModelCache(cache_size)
        self._server: Any = None
        self._view: Any = None
        self._lock = threading.Lock()

    @property
    def running(self) -> bool:
        return self._view is not None

    @property
    def port(self) -> int:
        """The port the viser server listens on (viser may move off a busy one)."""
        if self._server is None:
            raise RuntimeError("viewer: not running")
        return int(self._server.get_port())

    def start(self) -> None:
        import viser

        from server.viewer.scene_view import DEFAULT_TICK_HZ, SceneView

        with self._lock:
            if self._view is not None:
                return
            server = viser.ViserServer(
                host=self.host, port=self.requested_port, label="cohand", verbose=False
            )
            try:
                view = SceneView(
                    server,
                    self.hub,
                    self.models,
                    tick_hz=self.tick_hz if self.tick_hz is not None else DEFAULT_TICK_HZ,
                )
                view.start()
            except Exception:
                server.stop()
                raise
            self._server, self._view = server, view
        log.info("viewer: live 3D view on port %s", self.port)

    def stop(self) -> None:
        with self._lock:
            view, server = self._view, self._server
            self._view = self._server = None
        if view is not None:
            view.stop()
        if server is not None:
            server.stop()

    def attach(self, runner: SessionRunner) -> None:
        """Let `runner`'s workers publish their trials and frames into the hub."""
        runner.trial_listeners.append(self.hub.begin_trial)
        runner.frame_listeners.append(self.hub.publish_frame)

    def select(self, spec: ViewSpec) -> Selection:
        """Show `spec`'s session live."""
        return self.hub.select(spec)

    def replay(self, spec: ViewSpec, replay: Replay) -> Selection:
        """Play a stored trial of `spec`'s session back."""
        return self.hub.replay(spec, replay)

    def state(self) -> ViewState:
        if self._view is None:
            raise RuntimeError("viewer: not running")
        state: ViewState = self._view.state()
        return state
