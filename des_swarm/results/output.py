"""Results on disk and as pandas DataFrames (the edge where pandas lives).

Every file is written atomically (to a temporary file in the same directory,
then ``os.replace``), so an interrupted run never leaves a half-written file,
and ``summary.json`` is written last: its presence marks a finished run.
"""

from __future__ import annotations

import io
import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..provenance import describe, provenance
from ..sim.simulation import Result
from .records import (
    EVENT_COLUMNS,
    MESSAGE_COLUMNS,
    TARGET_COLUMNS,
    TRACK_COLUMNS,
    nullable,
    records_frame,
)


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


_FILE_MODE = 0o666 & ~_umask()


def atomic_write(path: Path, write: Callable[[io.IOBase], None], binary: bool = False) -> None:
    """Write ``path`` through ``write(file)`` atomically.

    The data goes to a temporary file in the same directory, then ``os.replace``;
    the file gets the usual permissions (``0o666`` less the umask), not mkstemp's 0600.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.chmod(tmp, _FILE_MODE)
    try:
        with os.fdopen(fd, "wb" if binary else "w", **({} if binary else {"newline": ""})) as f:
            write(f)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def timeseries_frame(result: Result) -> pd.DataFrame:
    """Coverage and the other metrics over time, one row per sample (nullable dtypes)."""
    return nullable(pd.DataFrame.from_records(result.timeseries))


def messages_frame(result: Result) -> pd.DataFrame:
    """One row per (message, receiver): delivered or dropped, with reason, size and latency."""
    return records_frame(result.messages, MESSAGE_COLUMNS)


def targets_frame(result: Result) -> pd.DataFrame:
    """One row per target choice: time, agent, the criterion that fired, the new target."""
    return records_frame(result.targets, TARGET_COLUMNS)


def events_frame(result: Result) -> pd.DataFrame:
    """Circumnavigation starts and ends, recognitions, received shapes: t, agent, kind, obstacle."""
    return records_frame(result.events, EVENT_COLUMNS)


def tracks_frame(result: Result) -> pd.DataFrame:
    """Agent positions at every sample: columns t, agent, x, y."""
    t, p = result.track_t, result.track_p
    n = p.shape[1] if p.ndim == 3 else 0
    return pd.DataFrame(
        {
            "t": np.repeat(t, n),
            "agent": np.tile(np.arange(n), len(t)),
            "x": p[..., 0].ravel(),
            "y": p[..., 1].ravel(),
        },
        columns=list(TRACK_COLUMNS),
    )


def summary_frame(result: Result) -> pd.DataFrame:
    """The summary as a one-row DataFrame (nullable dtypes: a time never reached is <NA>)."""
    return nullable(pd.DataFrame([result.summary]))


def _csv(frame: pd.DataFrame) -> Callable[[io.IOBase], None]:
    return lambda f: frame.to_csv(f, index=False)


def write_run(
    result: Result, out: str | Path, figures: Callable[[Result, Path], Any] | None = None
) -> Path:
    """Write a run's output directory (see the README for the files).

    Args:
        result: The run.
        out: The directory.
        figures: Draws the run's figures into the directory, e.g.
            :func:`des_swarm.viz.plotting.plot_run`; the figures live in a higher
            layer, so they are passed in (``des_swarm.write_run`` passes them).
    """
    out = Path(out)
    made_by = provenance()
    cfg_text = f"# made by {describe(made_by)}\n" + result.config.to_toml()
    atomic_write(out / "config.toml", lambda f: f.write(cfg_text))
    atomic_write(out / "timeseries.csv", _csv(timeseries_frame(result)))
    atomic_write(out / "messages.csv", _csv(messages_frame(result)))
    atomic_write(out / "targets.csv", _csv(targets_frame(result)))
    atomic_write(out / "events.csv", _csv(events_frame(result)))
    atomic_write(out / "tracks.csv", _csv(tracks_frame(result)))
    atomic_write(out / "maps.npz", lambda f: np.savez_compressed(f, **result.maps), binary=True)
    if result.replay:
        atomic_write(
            out / "replay.npz", lambda f: np.savez_compressed(f, **result.replay), binary=True
        )
    if figures is not None:
        figures(result, out)
    summary = _jsonable(result.summary) | {"provenance": made_by}
    atomic_write(out / "summary.json", lambda f: json.dump(summary, f, indent=2))
    return out


def _jsonable(d: dict[str, Any]) -> dict[str, Any]:
    out = {}
    for k, v in d.items():
        if isinstance(v, np.generic):
            v = v.item()
        if isinstance(v, float) and not np.isfinite(v):
            v = None
        out[k] = v
    return out
