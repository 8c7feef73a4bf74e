"""Reading a run directory back: everything the figures and the replay need.

:func:`load_run` builds a :class:`RunData` from a run's output directory alone
(no re-simulation), so ``des-swarm plot DIR`` redraws exactly what
``des-swarm run`` drew; :meth:`RunData.from_result` builds the same from a
live :class:`~des_swarm.sim.simulation.Result`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
import pandas as pd

from ..config import Config
from .output import events_frame, messages_frame, timeseries_frame
from .records import EVENT_COLUMNS, MESSAGE_COLUMNS

if TYPE_CHECKING:
    from ..sim.simulation import Result


class RunLike(Protocol):
    """What the map figures read: a ``Result`` and a ``RunData`` both have it."""

    config: Config
    summary: dict[str, Any]
    maps: dict[str, np.ndarray]
    track_t: np.ndarray
    track_p: np.ndarray


@dataclass
class RunData:
    """Everything the figures and the replay read, as arrays and DataFrames.

    Attributes:
        config: The resolved scenario.
        summary: ``summary.json`` (or, for an unfinished run, what the time series gives).
        maps: ``maps.npz``: ``team``, ``truth``, ``agent_i``, ``team_t<seconds>``.
        track_t: Sample times (T,), s.
        track_p: Agent positions (T, n, 2), m.
        timeseries: One row per ``metrics.period``, the columns of ``timeseries.csv``.
        messages: One row per message and addressed receiver (``messages.csv``).
        events: Circumnavigation, recognition and shape events (``events.csv``).
        path: The run directory, if loaded from one.
    """

    config: Config
    summary: dict[str, Any]
    maps: dict[str, np.ndarray]
    track_t: np.ndarray
    track_p: np.ndarray
    timeseries: pd.DataFrame
    messages: pd.DataFrame
    events: pd.DataFrame
    path: Path | None = field(default=None)

    @property
    def n(self) -> int:
        """Number of agents."""
        return int(self.track_p.shape[1])

    @classmethod
    def from_result(cls, result: Result) -> RunData:
        """The same data from a live result (no files)."""
        return cls(
            config=result.config,
            summary=dict(result.summary),
            maps=dict(result.maps),
            track_t=np.asarray(result.track_t, dtype=float),
            track_p=np.asarray(result.track_p, dtype=float),
            timeseries=timeseries_frame(result),
            messages=messages_frame(result),
            events=events_frame(result),
        )


def as_run(run: RunData | Result) -> RunData:
    """``run`` as a :class:`RunData` (a ``Result`` is converted, a ``RunData`` returned as is)."""
    return run if isinstance(run, RunData) else RunData.from_result(run)


def load_run(directory: str | Path) -> RunData:
    """Read what the figures need from a run's output directory.

    Needs ``config.toml``, ``maps.npz``, ``tracks.csv`` and ``timeseries.csv``;
    ``summary.json``, ``messages.csv`` and ``events.csv`` may be missing (an
    interrupted run, ``metrics.log_messages = false``).

    Raises:
        ValueError: The directory or one of the files it needs is missing.
    """
    from ..config import load

    d = Path(directory)
    if not d.is_dir():
        raise ValueError(
            f"run directory {str(d)!r} does not exist; allowed: a des-swarm run --out DIR"
        )
    missing = [
        f
        for f in ("config.toml", "maps.npz", "tracks.csv", "timeseries.csv")
        if not (d / f).is_file()
    ]
    if missing:
        raise ValueError(
            f"run directory {str(d)!r} lacks {', '.join(missing)}; allowed: a directory written "
            "by des-swarm run"
        )
    cfg = load(d / "config.toml")
    with np.load(d / "maps.npz") as z:
        maps = {k: z[k] for k in z.files}
    ts = pd.read_csv(d / "timeseries.csv")
    tracks = pd.read_csv(d / "tracks.csv")
    track_t, track_p = _tracks_array(tracks, _n_agents(maps, tracks))
    messages = _read_optional(d / "messages.csv", MESSAGE_COLUMNS)
    events = _read_optional(d / "events.csv", EVENT_COLUMNS)
    if (d / "summary.json").is_file():
        summary = json.loads((d / "summary.json").read_text())
    else:
        last = ts.iloc[-1] if len(ts) else {}
        summary = {
            "sim_time": float(last.get("t", 0.0)) if len(ts) else 0.0,
            "coverage": float(last.get("coverage", 0.0)) if len(ts) else 0.0,
        }
    return RunData(cfg, summary, maps, track_t, track_p, ts, messages, events, path=d)


def _read_optional(path: Path, columns: tuple[str, ...]) -> pd.DataFrame:
    if not path.is_file() or path.stat().st_size == 0:
        return pd.DataFrame(columns=list(columns))
    frame = pd.read_csv(path)
    for col in ("reason", "detail"):  # empty text fields read as NaN
        if col in frame:
            frame[col] = frame[col].astype(object).where(frame[col].notna(), "")
    return frame


def _n_agents(maps: dict[str, np.ndarray], tracks: pd.DataFrame) -> int:
    n = sum(1 for k in maps if k.startswith("agent_"))
    if len(tracks):
        n = max(n, int(tracks["agent"].max()) + 1)
    return n


def _tracks_array(tracks: pd.DataFrame, n: int) -> tuple[np.ndarray, np.ndarray]:
    """tracks.csv (t, agent, x, y) as times (T,) and positions (T, n, 2)."""
    if not len(tracks) or n == 0:
        return np.zeros(0), np.zeros((0, n, 2))
    tr = tracks.sort_values(["t", "agent"], kind="stable")
    t = tr["t"].to_numpy(float)[::n]
    p = tr[["x", "y"]].to_numpy(float).reshape(-1, n, 2)
    return t, p


__all__ = ["RunData", "RunLike", "as_run", "load_run"]
