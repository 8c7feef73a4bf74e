"""des_swarm: sensor-based multi-agent exploration as a discrete-event simulation.

The Python API, for notebooks::

    import des_swarm as ds

    cfg = ds.load()  # the paper's scenario; or ds.load("my.toml", {"radio.loss": 0.5})
    result = ds.run(cfg, seed=3)
    result.summary["time_to_coverage_90"]
    ds.timeseries_frame(result)  # pandas DataFrame
    ds.write_run(result, "runs/seed3")
"""

from pathlib import Path

from .config import Config, ConfigError, load
from .results import output as _output
from .results.output import (
    events_frame,
    messages_frame,
    summary_frame,
    targets_frame,
    timeseries_frame,
    tracks_frame,
)
from .sim.simulation import Result, Simulation, run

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


def write_run(result: Result, out: str | Path, figures: bool = True, replace: bool = True) -> Path:
    """Write a run's directory: its records, maps, summary and (by default) its figures.

    The directory is written whole or not at all; ``replace=False`` refuses to
    replace an earlier run, and a folder that is not a run is always refused.
    """
    if not figures:
        return _output.write_run(result, out, replace=replace)
    from .viz.plotting import plot_run

    return _output.write_run(result, out, figures=plot_run, replace=replace)
