"""des_swarm: sensor-based multi-agent exploration as a discrete-event simulation.

The Python API, for notebooks::

    import des_swarm as ds

    cfg = ds.load()  # the paper's scenario; or ds.load("my.toml", {"radio.loss": 0.5})
    result = ds.run(cfg, seed=3)
    result.summary["time_to_coverage_90"]
    ds.timeseries_frame(result)  # pandas DataFrame
    ds.write_run(result, "runs/seed3")
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import TYPE_CHECKING

from .config import Config, ConfigError, load

if TYPE_CHECKING:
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


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'des_swarm' has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


__all__ = [
    "Config",
    "ConfigError",
    "Result",
    "Simulation",
    "events_frame",
    "load",
    "messages_frame",
    "run",
    "summary_frame",
    "targets_frame",
    "timeseries_frame",
    "tracks_frame",
    "write_run",
]
__version__ = "0.1.0"


def write_run(result: Result, out: str | Path, figures: bool = True) -> Path:
    """Write a run's directory: its records, maps, summary and (by default) its figures."""
    from .results import output as _output

    if not figures:
        return _output.write_run(result, out)
    from .viz.plotting import plot_run

    return _output.write_run(result, out, figures=plot_run)
