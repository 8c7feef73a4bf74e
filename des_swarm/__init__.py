"""des_swarm: sensor-based multi-agent exploration as a discrete-event simulation.

The Python API, for notebooks::

    import des_swarm as ds

    cfg = ds.load()  # the paper's scenario; or ds.load("my.toml", {"radio.loss": 0.5})
    result = ds.run(cfg, seed=3)
    result.summary["time_to_coverage_90"]
    ds.timeseries_frame(result)  # pandas DataFrame
    ds.write_run(result, "runs/seed3")
"""

from .config import Config, ConfigError, load
from .output import (
    events_frame,
    messages_frame,
    summary_frame,
    targets_frame,
    timeseries_frame,
    tracks_frame,
    write_run,
)
from .simulation import Result, Simulation, run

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
