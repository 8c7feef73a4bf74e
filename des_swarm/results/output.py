"""Results on disk and as pandas DataFrames (the edge where pandas lives).

A run directory is all-or-nothing: :func:`write_run` writes the whole run into
a fresh temporary directory next to the target and then puts it in place in
one step (``renameat2(RENAME_EXCHANGE)`` on Linux, else two renames), so
whenever the process dies the target is either the old complete run or the
new complete one, and none of the old run's files survive next to the new.
:func:`check_run_dir` makes the checks that need no simulation (the target is
not a file, not someone's folder, writable) before a run starts.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import errno
import io
import json
import os
import shutil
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


RUN_FILES = frozenset(
    {
        "config.toml",
        "summary.json",
        "timeseries.csv",
        "messages.csv",
        "targets.csv",
        "events.csv",
        "tracks.csv",
        "maps.npz",
        "replay.npz",
    }
)
"""What :func:`write_run` writes (figures aside: ``*.png``, and ``des-swarm animate``'s video)."""

_VIDEO_SUFFIXES = (".png", ".gif", ".mp4")


class RunDirError(ValueError):
    """The output directory cannot take a run; the message says why and what is allowed."""


def is_run_dir(path: Path) -> bool:
    """Whether ``path`` is a directory holding a des_swarm run and nothing else.

    A run has its ``config.toml`` or ``summary.json``; besides them only the files a
    run writes (:data:`RUN_FILES`, figures, a replay video) are allowed.
    """
    if not path.is_dir():
        return False
    names = {p.name for p in path.iterdir()}
    if not names & {"config.toml", "summary.json"}:
        return False
    return all(n in RUN_FILES or n.endswith(_VIDEO_SUFFIXES) for n in names)


def check_run_dir(out: str | Path, replace: bool) -> Path:
    """Refuse, before any simulation, an output directory a run cannot go to.

    Args:
        out: The target directory.
        replace: Whether an earlier run there may be replaced (``--force``, or the
            default scratch directory).

    Raises:
        RunDirError: ``out`` is empty, a file, a folder that is not a des_swarm run,
            an earlier run without ``replace``, or its parent is not writable.
    """
    if str(out) == "":
        raise RunDirError("--out '' names no directory; allowed: a directory path")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise RunDirError(f"--out {out} is a file; allowed: a new directory or an earlier run's")
    if out.is_dir() and any(out.iterdir()):
        if not is_run_dir(out):
            extra = sorted(
                p.name
                for p in out.iterdir()
                if not (p.name in RUN_FILES or p.name.endswith(_VIDEO_SUFFIXES))
            )
            shown = ", ".join(extra[:3]) + (", ..." if len(extra) > 3 else "")
            raise RunDirError(
                f"--out {out} is a folder that is not a des_swarm run "
                f"({shown or 'no config.toml or summary.json'}); allowed: a new or empty "
                "directory, or an earlier run's"
            )
        if not replace:
            raise RunDirError(
                f"--out {out} holds an earlier run; allowed: --force to replace it, or "
                "another directory"
            )
    parent = out.absolute().parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise RunDirError(f"--out {out}: cannot create it in {parent} (permission denied)")
    return out


_RENAME_EXCHANGE = 2
_libc = None


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (Linux ``renameat2``); False where that is not available."""
    global _libc
    if _libc is None:
        try:
            _libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
            _libc.renameat2  # noqa: B018 - probe: glibc >= 2.28
        except (OSError, AttributeError):
            _libc = False
    if not _libc:
        return False
    at_fdcwd = -100
    rc = _libc.renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), _RENAME_EXCHANGE)
    if rc == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(b))


def _put_in_place(tmp: Path, out: Path) -> None:
    """Move the finished directory ``tmp`` to ``out``, replacing whatever run was there."""
    if not out.exists():
        os.rename(tmp, out)
        return
    if _exchange(tmp, out):  # tmp now holds the old run
        shutil.rmtree(tmp, ignore_errors=True)
        return
    old = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.old-"))
    os.rename(out, old / "run")  # fallback: out is briefly absent (old run kept in old/run)
    os.rename(tmp, out)
    shutil.rmtree(old, ignore_errors=True)


def _clear_leftovers(out: Path) -> None:
    """Remove temporary siblings that a killed earlier write left (``.NAME.tmp-*``, ``.old-*``)."""
    if not out.parent.is_dir():
        return
    for p in out.parent.glob(f".{out.name}.*-*"):
        if p.is_dir() and p.name.rsplit("-", 1)[0] in (f".{out.name}.tmp", f".{out.name}.old"):
            shutil.rmtree(p, ignore_errors=True)


def write_run(
    result: Result,
    out: str | Path,
    figures: Callable[[Any, Path], Any] | None = None,
    replace: bool = True,
) -> Path:
    """Write a run's output directory (see the README for the files), all or nothing.

    Args:
        result: The run.
        out: The directory: new, empty, or an earlier run (replaced whole).
        figures: Draws the run's figures (given a :class:`~des_swarm.results.reader.RunData`
            of the run) into the directory, e.g.
            :func:`des_swarm.viz.plotting.plot_run`; the figures live in a higher
            layer, so they are passed in (``des_swarm.write_run`` passes them).
        replace: Whether an earlier run in ``out`` may be replaced.

    Raises:
        RunDirError: see :func:`check_run_dir`; nothing is written then.
    """
    out = check_run_dir(out, replace)
    out.parent.mkdir(parents=True, exist_ok=True)
    _clear_leftovers(out)
    tmp = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.tmp-"))
    try:
        os.chmod(tmp, 0o777 & ~_umask())
        _write_files(result, tmp, figures)
        _put_in_place(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out


def _write_files(result: Result, out: Path, figures: Callable[[Any, Path], Any] | None) -> None:
    made_by = provenance()
    cfg_text = f"# made by {describe(made_by)}\n" + result.config.to_toml()
    atomic_write(out / "config.toml", lambda f: f.write(cfg_text))
    from .reader import RunData  # reader builds on this module

    data = RunData.from_result(result)  # the frames the CSVs and the figures share
    atomic_write(out / "timeseries.csv", _csv(data.timeseries))
    atomic_write(out / "messages.csv", _csv(data.messages))
    atomic_write(out / "targets.csv", _csv(targets_frame(result)))
    atomic_write(out / "events.csv", _csv(data.events))
    atomic_write(out / "tracks.csv", _csv(tracks_frame(result)))
    atomic_write(out / "maps.npz", lambda f: np.savez_compressed(f, **result.maps), binary=True)
    if result.replay:
        atomic_write(
            out / "replay.npz", lambda f: np.savez_compressed(f, **result.replay), binary=True
        )
    if figures is not None:
        figures(data, out)
    summary = _jsonable(result.summary) | {"provenance": made_by}
    atomic_write(out / "summary.json", lambda f: json.dump(summary, f, indent=2))


def _jsonable(d: dict[str, Any]) -> dict[str, Any]:
    out = {}
    for k, v in d.items():
        if isinstance(v, np.generic):
            v = v.item()
        if isinstance(v, float) and not np.isfinite(v):
            v = None
        out[k] = v
    return out
