"""The viewer hub: the newest frame of every running session and what the view shows.

The session runner's worker threads publish into the hub (`begin_trial` before each trial,
`publish_frame` for every rendered frame); the viewer thread reads the newest frame of the
selected session at its own rate. Publishing a frame only stores a reference (one dict item
set, atomic in CPython), so a fast session is never held up by the view: frames the view
has no time for are simply replaced by newer ones ("latest frame wins").

The selection (which session, live or replay) changes on the experimenter's request; each
change gets a new `version`, which the viewer thread compares to rebuild its scene.
"""

from __future__ import annotations

import itertools
import threading
from dataclasses import dataclass
from typing import Literal

from experiment.actions import Action
from experiment.sim.interfaces import Frame, TrialRecording
from server.viewer.view_models import ViewSpec

Mode = Literal["live", "replay"]


@dataclass(frozen=True)
class TrialContext:
    """The trial a frame belongs to: its 1-based number and its arm (β rad, d m, Δt s)."""

    trial: int
    action: Action

    def __post_init__(self) -> None:
        if isinstance(self.trial, bool) or not isinstance(self.trial, int) or self.trial < 1:
            raise ValueError(f"trial: expected a 1-based trial number, got {self.trial!r}")
        if not isinstance(self.action, Action):
            raise ValueError(f"action: expected an Action, got {type(self.action).__name__}")


@dataclass(frozen=True)
class LiveFrame:
    """One published frame: `seq` grows with every frame published to the hub."""

    seq: int
    frame: Frame
    context: TrialContext | None


@dataclass(frozen=True)
class Replay:
    """A stored trial to play back: its trial and the recording's frames."""

    context: TrialContext
    recording: TrialRecording

    def __post_init__(self) -> None:
        if not isinstance(self.recording, TrialRecording) or not self.recording.frames:
            raise ValueError("recording: expected a TrialRecording with at least one frame")


@dataclass(frozen=True)
class Selection:
    """What the view shows. `spec` is None until the experimenter selects a session."""

    version: int
    spec: ViewSpec | None = None
    replay: Replay | None = None

    @property
    def session_id(self) -> int | None:
        return None if self.spec is None else self.spec.session_id

    @property
    def mode(self) -> Mode:
        return "replay" if self.replay is not None else "live"


class ViewerHub:
    """Thread-safe holder of the newest frames and the selection (see the module docstring)."""

    def __init__(self) -> None:
        self._seq = itertools.count(1)
        self._frames: dict[int, LiveFrame] = {}
        self._trials: dict[int, TrialContext] = {}
        self._lock = threading.Lock()
        self._selection = Selection(version=0)

    # ---------------------------------------------------------------- runner side
    def begin_trial(self, session_id: int, trial: int, action: Action) -> None:
        """A session's next trial is about to run (its frames carry this context)."""
        self._trials[_session_id(session_id)] = TrialContext(trial, action)

    def publish_frame(self, session_id: int, frame: Frame) -> None:
        """Store `frame` as the newest of `session_id` (a reference, no copy, no lock)."""
        self._frames[session_id] = LiveFrame(next(self._seq), frame, self._trials.get(session_id))

    def forget(self, session_id: int) -> None:
        """Drop what the hub holds of a session (e.g. when it is deleted)."""
        self._frames.pop(session_id, None)
        self._trials.pop(session_id, None)

    # ---------------------------------------------------------------- viewer side
    def latest(self, session_id: int) -> LiveFrame | None:
        """The newest frame published for `session_id`, or None."""
        return self._frames.get(session_id)

    def select(self, spec: ViewSpec) -> Selection:
        """Show `spec`'s session live (leaves any replay)."""
        if not isinstance(spec, ViewSpec):
            raise ValueError(f"spec: expected a ViewSpec, got {type(spec).__name__}")
        with self._lock:
            self._selection = Selection(self._selection.version + 1, spec, None)
            return self._selection

    def replay(self, spec: ViewSpec, replay: Replay) -> Selection:
        """Show `spec`'s session and play back `replay`."""
        if not isinstance(spec, ViewSpec):
            raise ValueError(f"spec: expected a ViewSpec, got {type(spec).__name__}")
        if not isinstance(replay, Replay):
            raise ValueError(f"replay: expected a Replay, got {type(replay).__name__}")
        with self._lock:
            self._selection = Selection(self._selection.version + 1, spec, replay)
            return self._selection

    def selection(self) -> Selection:
        with self._lock:
            return self._selection


def _session_id(value: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError(f"session_id: expected an integer, got {value!r}")
    return value
