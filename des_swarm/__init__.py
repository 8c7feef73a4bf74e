"""des_swarm: sensor-based multi-agent exploration as a discrete-event simulation.

The Python API, for notebooks::

    import des_swarm as ds

    cfg = ds.load()  # the paper's scenario; or ds.load("my.toml", {"radio.loss": 0.5})
    result = ds.run(cfg, seed=3)
    result.summary["time_to_coverage_90"]
    ds.timeseries_frame(result)  # pandas DataFrame (nullable dtypes: never reached is <NA>)
    ds.write_run(result, "runs/seed3")

    sim = ds.Simulation(cfg, seed=3, reporters={"speed": lambda s: float(abs(s.v).mean())})
    sim.run_until(10.0)              # seconds; sim.time, sim.agents[i].map.m, sim.p
    result = sim.run()               # the same result as an uninterrupted run

    runs = ds.sweep("comm_degradation", out="runs/cd", workers=2,
                    overrides={"sim.t_max": 60}, replications=3)   # a DataFrame
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import TYPE_CHECKING, Any

from . import catalog
from .config import Config, ConfigError, as_seed
from .config import load as _load
from .provenance import MODEL_VERSION
from .provenance import version as _version

if TYPE_CHECKING:
    import pandas as pd

    from .results.output import (
        events_frame,
        messages_frame,
        summary_frame,
        targets_frame,
        timeseries_frame,
        tracks_frame,
    )
    from .sim.simulation import Result, Simulation, run

# Imported on first use, so that a command pays only for what it uses (pandas, the
# simulation engine and its compiled kernels are not needed to list keys or check a file).
_LAZY = {
    "events_frame": ".results.output",
    "messages_frame": ".results.output",
    "summary_frame": ".results.output",
    "targets_frame": ".results.output",
    "timeseries_frame": ".results.output",
    "tracks_frame": ".results.output",
    "Result": ".sim.simulation",
    "Simulation": ".sim.simulation",
    "run": ".sim.simulation",
}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'des_swarm' has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


__all__ = [
    "MODEL_VERSION",
    "Config",
    "ConfigError",
    "Result",
    "Simulation",
    "as_seed",
    "catalog",
    "events_frame",
    "load",
    "messages_frame",
    "run",
    "summary_frame",
    "sweep",
    "targets_frame",
    "timeseries_frame",
    "tracks_frame",
    "write_run",
]
__version__ = _version()


def load(path: str | Path | None = None, overrides: dict[str, Any] | None = None) -> Config:
    """Load a scenario: a TOML file or a shipped name (``"crowded"``); default: the paper's.

    Args:
        path: A scenario file, or a name from ``des_swarm.catalog.names("scenario")``.
        overrides: Dotted keys, e.g. ``{"radio.loss": 0.5}``.
    """
    return _load(None if path is None else catalog.resolve(path, "scenario"), overrides)


def sweep(
    experiment: Any,
    out: str | Path,
    workers: int = 2,
    overrides: dict[str, Any] | None = None,
    replications: int | None = None,
    **kwargs: Any,
) -> pd.DataFrame:
    """Run an experiment into ``out`` (resumable) and return its runs as a DataFrame.

    Args:
        experiment: An experiment file, a shipped experiment's name
            (``"comm_degradation"``) or a :class:`des_swarm.study.experiment.Experiment`.
        out: The output directory (reuse it to resume).
        workers: Local worker processes.
        overrides: Dotted keys for every run (``--set``), e.g. ``{"sim.t_max": 60}``.
        replications: Replications per level instead of the experiment's.
        **kwargs: The rest of :func:`des_swarm.study.sweep.sweep` (``scheduler``,
            ``dask_local``, ``progress``, ``report``, ``allow_mixed_versions``, ``parquet``).

    Returns:
        One row per run (runs.csv), with nullable dtypes.
    """
    from .study.sweep import sweep as _sweep

    return _sweep(
        experiment, out, workers=workers, overrides=overrides, replications=replications, **kwargs
    )


def write_run(result: Result, out: str | Path, figures: bool = True, replace: bool = True) -> Path:
    """Write a run's directory: its records, maps, summary and (by default) its figures.

    The directory is written whole or not at all; ``replace=False`` refuses to
    replace an earlier run, and a folder that is not a run is always refused.
    """
    from .results import output as _output

    if not figures:
        return _output.write_run(result, out, replace=replace)
    from .viz.plotting import plot_run

    return _output.write_run(result, out, figures=plot_run, replace=replace)
