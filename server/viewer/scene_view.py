"""One viser server's scene: the selected session's MuJoCo view model (through mjviser's
`ViserMujocoScene`), the overlays, and the replay timeline.

A `SceneView` runs one thread that ticks at `tick_hz`. Each tick it

1. rebuilds the scene when the hub's selection changed (another session, or live <-> replay):
   the compiled view model comes from the per-session `ViewModelCache`;
2. live: draws the newest frame the runner published for the selected session, if it is new
   (a real-time session publishes 60 frames/s, so the view follows at up to 60 Hz; a fast
   session publishes far faster, and the view simply shows the newest frame each tick);
3. replay: advances the playback clock (at the recording's rate) or follows the timeline
   slider and the play/pause button.

Drawing a frame = `experiment.sim.scene.apply_frame` (joints, mug pose, forward kinematics)
then `ViserMujocoScene.update_from_mjdata` and the overlay updates, in one atomic viser
message group. The view's world frame is the scene's (z up, m); mjviser's camera tracking is
switched off so the overlays, drawn in world coordinates, sit where they belong.
"""

from __future__ import annotations

import copy
import dataclasses
import logging
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from experiment.sim.interfaces import Frame
from experiment.sim.scene import apply_frame
from server.viewer.hub import Mode, Selection, TrialContext, ViewerHub
from server.viewer.overlays import Overlays
from server.viewer.view_models import ViewModel, ViewModelCache

if TYPE_CHECKING:
    import viser

log = logging.getLogger("cohand.viewer")

DEFAULT_TICK_HZ = 90.0  # above the 60 Hz of a real-time session, so no new frame waits long
RATE_WINDOW_S = 2.0  # the update rate is measured over this window
CAMERA_POSITION = (1.75, -1.45, 0.95)  # m, world: at the robot's right, over the table
CAMERA_LOOK_AT = (0.62, 0.05, 0.12)


@dataclass(frozen=True)
class ViewState:
    """What the view shows now, for `GET /api/viewer`.

    Attributes:
        session_id: the selected session (None: nothing selected).
        mode: "live" or "replay".
        trial: the replayed trial's number (replay), else the trial of the newest live frame.
        update_rate_hz: frames drawn per second over the last `RATE_WINDOW_S` seconds.
        frames_drawn: frames drawn since the view started.
    """

    session_id: int | None
    mode: Mode
    trial: int | None
    update_rate_hz: float
    frames_drawn: int


def qpos_width(model: mujoco.MjModel, joint_names: tuple[str, ...]) -> int:
    """How many `Frame.body_qpos` values the named joints take (ball 4, free 7, else 1)."""
    width = 0
    for name in joint_names:
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if jid < 0:
            raise ValueError(f"joint_names: the model has no joint {name!r}")
        jtype = int(model.jnt_type[jid])
        if jtype == mujoco.mjtJoint.mjJNT_FREE:
            width += 7
        elif jtype == mujoco.mjtJoint.mjJNT_BALL:
            width += 4
        else:
            width += 1
    return width


class _Shown:
    """The scene of one selection: model, mjviser scene, overlays, replay controls."""

    def __init__(self, server: viser.ViserServer, selection: Selection, vm: ViewModel | None):
        from mjviser import ViserMujocoScene

        self.selection = selection
        self.vm = vm
        self.last_seq = -1
        self.context: TrialContext | None = None
        self.mj: Any = None
        self.data: mujoco.MjData | None = None
        self.width = 0
        # replay state
        self.index = -1
        self.playing = False
        self.play_t0 = 0.0
        self.play_i0 = 0
        self.slider: Any = None
        self.button: Any = None
        self.clock_text: Any = None
        self.seek: int | None = None
        self.toggle = False
        self.lock = threading.Lock()

        if vm is not None:
            # mjviser scales the model's visual settings in place: give it its own copy.
            self.mj = ViserMujocoScene(server, copy.copy(vm.model), num_envs=1)
            self.mj.camera_tracking_enabled = False
            self.data = mujoco.MjData(vm.model)
            self.width = qpos_width(vm.model, vm.body_joint_names)
        self.overlays = Overlays(server, vm.scene) if vm is not None else None
        if self.overlays is None:
            server.gui.add_markdown("**No session selected.** Choose one on the dashboard.")
        replay = selection.replay
        if replay is not None:
            n = len(replay.recording.frames)
            with server.gui.add_folder("Replay"):
                self.button = server.gui.add_button("Play", icon=None)
                self.slider = server.gui.add_slider(
                    "Frame",
                    min=0,
                    max=max(n - 1, 1),
                    step=1,
                    initial_value=0,
                    disabled=n < 2,
                )
                self.clock_text = server.gui.add_markdown(_clock(0.0, replay.recording.frames))

            @self.slider.on_update
            def _(event: Any) -> None:
                if event.client is None:  # our own playback moved it
                    return
                with self.lock:
                    self.seek = round(float(self.slider.value))

            @self.button.on_click
            def _(_event: Any) -> None:
                with self.lock:
                    self.toggle = True


def _clock(t: float, frames: list[Frame]) -> str:
    return f"t = {t:.2f} s of {frames[-1].t:.2f} s"


class SceneView:
    """The viewer thread and its viser scene (see the module docstring).

    Args:
        server: the viser server to draw into.
        hub: where the selection and the live frames come from.
        models: the per-session cache of compiled view models.
        tick_hz: how often the thread looks for work, Hz.
        clock: monotonic clock, s (tests may pass their own).
    """

    def __init__(
        self,
        server: viser.ViserServer,
        hub: ViewerHub,
        models: ViewModelCache,
        *,
        tick_hz: float = DEFAULT_TICK_HZ,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        if not (isinstance(tick_hz, int | float) and 0.0 < tick_hz <= 1000.0):
            raise ValueError(f"tick_hz: must lie in (0, 1000], got {tick_hz!r}")
        self.server = server
        self.hub = hub
        self.models = models
        self.tick_hz = float(tick_hz)
        self.clock = clock
        self._shown: _Shown | None = None
        self._draw_times: deque[float] = deque()
        self._frames_drawn = 0
        self._state_lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._failed_version: int | None = None
        server.scene.set_up_direction("+z")
        server.initial_camera.position = CAMERA_POSITION
        server.initial_camera.look_at = CAMERA_LOOK_AT

    # ------------------------------------------------------------------ thread
    def start(self) -> None:
        if self._thread is not None:
            return
        self._stop.clear()
        self._thread = threading.Thread(target=self._loop, name="cohand-viewer", daemon=True)
        self._thread.start()

    def stop(self, timeout: float = 5.0) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout)
            self._thread = None

    def _loop(self) -> None:
        period = 1.0 / self.tick_hz
        next_t = self.clock()
        while not self._stop.is_set():
            try:
                self.step()
            except Exception:  # the view must keep running whatever one selection does
                version = self.hub.selection().version
                if self._failed_version != version:
                    log.exception("viewer: drawing selection %s failed", version)
                    self._failed_version = version
            next_t += period
            delay = next_t - self.clock()
            if delay < 0.0:
                next_t = self.clock()
                delay = 0.0
            self._stop.wait(delay)

    # -------------------------------------------------------------------- tick
    def step(self) -> bool:
        """One tick: follow the selection, draw a new frame if there is one; True if drawn."""
        selection = self.hub.selection()
        shown = self._shown
        if shown is None or shown.selection.version != selection.version:
            shown = self._show(selection)
            return True
        if shown.vm is None:
            return False
        if selection.replay is not None:
            return self._step_replay(shown)
        live = self.hub.latest(shown.vm.spec.session_id)
        if live is None or live.seq == shown.last_seq:
            return False
        shown.last_seq = live.seq
        shown.context = live.context
        self._draw(shown, live.frame, live.context, observed=True)
        return True

    def _show(self, selection: Selection) -> _Shown:
        vm = self.models.get(selection.spec) if selection.spec is not None else None
        with self.server.atomic():
            self.server.scene.reset()
            self.server.gui.reset()
            shown = _Shown(self.server, selection, vm)
        self._shown = shown
        if vm is None:
            return shown
        if selection.replay is not None:
            shown.context = selection.replay.context
            shown.playing, shown.play_t0, shown.play_i0 = True, self.clock(), 0
            self._step_replay(shown)
            return shown
        live = self.hub.latest(vm.spec.session_id)
        if live is not None:
            shown.last_seq = live.seq
            shown.context = live.context
            self._draw(shown, live.frame, live.context, observed=True)
        else:
            self._draw(shown, vm.rest_frame, None, observed=False)
        return shown

    def _step_replay(self, shown: _Shown) -> bool:
        replay = shown.selection.replay
        assert replay is not None
        frames = replay.recording.frames
        n = len(frames)
        now = self.clock()
        with shown.lock:
            seek, toggle = shown.seek, shown.toggle
            shown.seek, shown.toggle = None, False
        index = max(shown.index, 0)
        if seek is not None:
            index = min(max(seek, 0), n - 1)
            shown.playing = False
        if toggle:
            if shown.playing:
                shown.playing = False
            else:
                if index >= n - 1:
                    index = 0
                shown.playing, shown.play_t0, shown.play_i0 = True, now, index
        if shown.playing:
            index = shown.play_i0 + int((now - shown.play_t0) * replay.recording.rate_hz)
            if index >= n - 1:
                index, shown.playing = n - 1, False
        label = "Pause" if shown.playing else "Play"
        if shown.button is not None and shown.button.label != label:
            shown.button.label = label
        if index == shown.index:
            return False
        shown.index = index
        self._draw(shown, frames[index], replay.context, observed=True)
        if shown.slider is not None:
            shown.slider.value = index
        if shown.clock_text is not None:
            shown.clock_text.content = _clock(frames[index].t, frames)
        return True

    def _draw(
        self, shown: _Shown, frame: Frame, context: TrialContext | None, *, observed: bool
    ) -> None:
        vm, data = shown.vm, shown.data
        assert vm is not None and data is not None and shown.overlays is not None
        if np.asarray(frame.body_qpos).size != shown.width:
            # A source without this person's joints (e.g. live sensors without a body
            # model): show the person at rest rather than fail.
            frame = dataclasses.replace(frame, body_qpos=vm.rest_frame.body_qpos)
        with self.server.atomic():
            apply_frame(vm.model, data, frame, vm.body_joint_names)
            shown.mj.update_from_mjdata(data)
            shown.overlays.show_target(context.action if context is not None else None)
            shown.overlays.show_gaze(frame if observed else None)
            shown.overlays.show_caption(context, shown.selection.mode, shown.selection.session_id)
        now = self.clock()
        with self._state_lock:
            self._frames_drawn += 1
            self._draw_times.append(now)
            while self._draw_times and self._draw_times[0] < now - RATE_WINDOW_S:
                self._draw_times.popleft()

    # ------------------------------------------------------------------- state
    def update_rate_hz(self) -> float:
        """Frames drawn per second over the last `RATE_WINDOW_S` s (0 if fewer than two)."""
        now = self.clock()
        with self._state_lock:
            times = [t for t in self._draw_times if t >= now - RATE_WINDOW_S]
        if len(times) < 2 or times[-1] <= times[0]:
            return 0.0
        return (len(times) - 1) / (times[-1] - times[0])

    def state(self) -> ViewState:
        selection = self.hub.selection()
        shown = self._shown
        if selection.replay is not None:
            trial: int | None = selection.replay.context.trial
        elif shown is not None and shown.selection.version == selection.version:
            trial = shown.context.trial if shown.context is not None else None
        else:
            trial = None
        with self._state_lock:
            drawn = self._frames_drawn
        return ViewState(selection.session_id, selection.mode, trial, self.update_rate_hz(), drawn)
