"""The forkserver that a LocalCluster's worker processes are forked from, startable first thing.

A local campaign's workers (`cohand simulate`, `cohand campaign run` without ``--scheduler``) are
forked, where the platform has it, from one ``forkserver`` process that imports
`FORKSERVER_PRELOAD` once, instead of each worker spawned afresh to import them again (about
2 CPU s a worker). Those imports take about a second and every worker waits for them, so the
sooner the forkserver starts, the sooner the workers run: `start_forkserver` starts it now, and
the command line calls it before it imports anything else for the commands that run a local
campaign (`cohand.cli.entry`). This module imports only the standard library, so calling it is
cheap. See https://docs.python.org/3/library/multiprocessing.html#contexts-and-start-methods.
"""

from __future__ import annotations

import multiprocessing
import os

BLAS_THREAD_VARS: tuple[str, ...] = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "BLIS_NUM_THREADS",
    "NUMEXPR_NUM_THREADS",
)

FORKSERVER_PRELOAD: tuple[str, ...] = (
    "distributed",
    "numpy",
    "experiment.campaign.execute",
    "experiment.sim.environment",
    "experiment.sim.human_source",
    "experiment.sim.robot_backend",
    "cohand.campaign.engine",
)
"""What the LocalCluster's worker processes import before they start (in the forkserver)."""


def single_thread_blas() -> None:
    """One BLAS thread per worker process: the workers already fill the cores, and a fixed
    summation order keeps results bit-identical across machines. Spawned workers inherit it."""
    for var in BLAS_THREAD_VARS:
        os.environ[var] = "1"


def no_opengl() -> None:
    """The campaign's workers never render, so MuJoCo need not load its OpenGL libraries
    (GLFW) on import: about 0.1 s of the forkserver's imports, which every worker waits for.
    A ``MUJOCO_GL`` already set is kept. Spawned workers inherit it."""
    os.environ.setdefault("MUJOCO_GL", "disable")


def start_forkserver() -> bool:
    """Start, now, the ``forkserver`` process that a LocalCluster's workers are forked from,
    importing `FORKSERVER_PRELOAD` (with one BLAS thread, as `single_thread_blas`, and no
    OpenGL, as `no_opengl`), so that its imports run on another core while this process sets
    the campaign up; otherwise the first worker would ask for it only then, and wait for its
    imports. Starting it again does
    nothing. False (and nothing started) where the platform has no forkserver. See
    https://docs.python.org/3/library/multiprocessing.html#multiprocessing.set_forkserver_preload.
    """
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return False
    from multiprocessing import forkserver

    single_thread_blas()
    no_opengl()
    multiprocessing.get_context("forkserver").set_forkserver_preload(list(FORKSERVER_PRELOAD))
    forkserver.ensure_running()
    return True
