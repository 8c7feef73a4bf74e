"""A run's figures drawn in other processes while its records are written.

``des-swarm run`` of the paper scenario spent more time after the simulation
than in it: importing matplotlib, drawing ``map.png``, ``coverage.png`` and
``comm_timeline.png`` one after the other, and writing the CSVs. A
:class:`FigurePool` starts its worker processes when it is made, before the
simulation; each imports matplotlib and the figure code
(:mod:`des_swarm.viz.plotting`) at once, on a core the simulation does not
use. Given a run, the pool draws each figure in a worker while the parent
writes the records (:func:`des_swarm.results.output.write_run` waits for
them before it puts the directory in place, so the run stays all or
nothing). The figures are the same files :func:`plotting.plot_run` draws.

The workers are forked (the parent's imports come with them) and ignore
SIGINT: Ctrl-C stops the parent, which shuts them down.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
from concurrent.futures import Future, ProcessPoolExecutor
from pathlib import Path
from typing import Any

WORKERS = 2
"""Worker processes: the figures are three, and the parent writes the records meanwhile."""


def available() -> bool:
    """Whether a pool helps here: processes can be forked and a second core is free to use."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return "fork" in multiprocessing.get_all_start_methods() and (cores or 1) > 1


def _warm() -> None:
    """A worker's start: ignore Ctrl-C (the parent handles it) and import the figure code."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    from . import plotting  # noqa: F401  (matplotlib and the figure code, imported once)


def _draw(name: str, data: Any, out: Path) -> Path | None:
    """Draw one figure of :data:`plotting.FIGURES` into ``out``; None if the run has none."""
    from . import plotting

    return plotting.draw(name, data, out)


class FigurePool:
    """Worker processes that draw a run's figures (use as a context manager)."""

    def __init__(self, workers: int = WORKERS):
        self._pool = ProcessPoolExecutor(
            workers, mp_context=multiprocessing.get_context("fork"), initializer=_warm
        )
        for _ in range(workers):  # start the workers now, not at the first figure
            self._pool.submit(int)

    def __call__(self, data: Any, out: Path) -> list[Future]:
        """Start drawing each figure of the run ``data`` into ``out``: their paths, as futures."""
        from .plotting import FIGURES

        return [self._pool.submit(_draw, name, data, Path(out)) for name in FIGURES]

    def __enter__(self) -> FigurePool:
        return self

    def __exit__(self, *exc: object) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)
