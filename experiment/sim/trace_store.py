"""Robot traces shared on disk by the processes of one machine (`TraceStore`).

`experiment.sim.robot_backend.SimRobotBackend` simulates each (arm, hold length) once per
process; the worker processes of one campaign on one machine would otherwise each simulate the
same traces again. A `TraceStore` is a directory they all see: a process that has simulated a
part of an arm's motion writes its float64 arrays there, and another process reads them instead
of simulating them: a trial's sensor rows (part ``"hold=N"``: MuJoCo ``sensordata`` before each
1 ms physics step, joint positions rad, velocities rad/s, commanded torques N·m, the mug's
position m and orientation in the world frame; the whole run released on arrival, N = 0, else
the return after the hold of N steps) or an approach's rows and final physics state (part
``"approach"``). The arrays are stored bit for bit, so what is read back equals
(``np.array_equal``) what was simulated.

A file is named and keyed by the store's *namespace* (a hash of everything that decides the
physics: robot models, gains, mug mass, windows, settle time, MuJoCo and code versions; see
`SimRobotBackend.physics_fingerprint`), the arm (β rad, d m, Δt s) and the part. It is written
to a temporary name and renamed into place (readers see a whole file or none), read whole, and
used only if its key, array names and shapes are the ones asked for; a file that cannot be read
or does not match is ignored (the part is simulated instead) and written over. Nothing is ever
required of the store: a directory that cannot be written just shares nothing. `claim` lets
processes that start the same work at the same time divide it (the robot's arm energies).
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import tempfile
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
ArmKey = tuple[float, float, float]

_SUFFIX = ".trace.npz"


class TraceStore:
    """A directory of robot traces shared by the processes that see it.

    Args:
        directory: an existing directory (its files are written by `save`).
        namespace: what decides the physics of the traces (`SimRobotBackend.physics_fingerprint`
            plus the code version); traces of another namespace are never used.

    Raises:
        ValueError: `directory` is not an existing directory, or `namespace` is empty.
    """

    def __init__(self, directory: str | os.PathLike[str], namespace: str) -> None:
        path = Path(directory)
        if not path.is_dir():
            raise ValueError(f"directory: {path} is not an existing directory")
        if not isinstance(namespace, str) or not namespace:
            raise ValueError("namespace: expected a non-empty string")
        self.directory = path
        self.namespace = namespace
        self.loaded = 0
        self.saved = 0

    def key(self, arm: ArmKey, part: str) -> str:
        """The full key of `part` (e.g. ``"hold=137"``, ``"approach"``) of `arm` (β rad, d m,
        Δt s)."""
        beta, distance, duration = (float(x) for x in arm)
        return f"{self.namespace}|{beta!r}|{distance!r}|{duration!r}|{part}"

    def path(self, arm: ArmKey, part: str) -> Path:
        digest = hashlib.sha256(self.key(arm, part).encode("utf-8")).hexdigest()[:32]
        return self.directory / f"{digest}{_SUFFIX}"

    def load(
        self, arm: ArmKey, part: str, shapes: dict[str, tuple[int, ...]]
    ) -> dict[str, Array] | None:
        """The stored float64 arrays of `part` of `arm`, by name, each of the shape `shapes`
        gives it; None if there is no such file, or it cannot be read, or its key, names or
        shapes are not the ones asked for."""
        try:
            with np.load(self.path(arm, part), allow_pickle=False) as stored:
                if set(stored.files) != {"key", *shapes}:
                    return None
                if str(stored["key"][()]) != self.key(arm, part):
                    return None
                arrays = {name: stored[name] for name in shapes}
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
            return None
        for name, shape in shapes.items():
            a = arrays[name]
            if a.dtype != np.float64 or a.shape != tuple(shape):
                return None
        self.loaded += 1
        return arrays

    def save(self, arm: ArmKey, part: str, arrays: dict[str, Array]) -> None:
        """Store the float64 arrays of `part` of `arm`: written under a temporary name, then
        renamed into place. A write that fails leaves nothing behind and raises nothing."""
        final = self.path(arm, part)
        tmp: str | None = None
        try:
            fd, tmp = tempfile.mkstemp(dir=self.directory, suffix=".tmp")
            payload: dict[str, Any] = {"key": np.array(self.key(arm, part)), **arrays}
            with os.fdopen(fd, "wb") as fh:
                np.savez(fh, **payload)
            os.replace(tmp, final)
            tmp = None
            self.saved += 1
        except OSError:
            pass  # a full or read-only disk: this part is just not shared
        finally:
            if tmp is not None:
                with contextlib.suppress(OSError):
                    os.unlink(tmp)

    def claim(self, arm: ArmKey, part: str) -> bool:
        """True if this process is the first to claim `part` of `arm` (it then simulates and
        saves it; the others can wait for the file), False if another process has. A claim
        that cannot be recorded counts as granted: nothing waits on it."""
        try:
            fd = os.open(
                self.path(arm, part).with_suffix(".claim"), os.O_CREAT | os.O_EXCL | os.O_WRONLY
            )
        except FileExistsError:
            return False
        except OSError:
            return True
        os.close(fd)
        return True
