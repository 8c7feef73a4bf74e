"""Which code made a result: the package version, the model version, the git commit.

Every result des_swarm writes carries :func:`provenance` (``config.toml`` as
comment lines, ``summary.json``, a sweep's ``experiment.toml`` and
``runs.csv``), so a number can be traced to the code that produced it.

:data:`MODEL_VERSION` is part of a sweep's ``run_id``
(:func:`des_swarm.study.experiment.run_id`): bump it in any change that
would change a run's results for the same config and seed (the physics, the
controllers, the radio, the metrics), and a resumed sweep will rerun every
run instead of mixing old results with new ones. A change that leaves every
result identical (a figure, a report, a refactoring) leaves it alone.
"""

from __future__ import annotations

import functools
import subprocess
from importlib import metadata
from pathlib import Path
from typing import Any

MODEL_VERSION = 3
"""Changes whenever the same config and seed would give different results (see above).

3: cells narrow mouths close off that a reachable point senses stay targets
(``recognition.settle_views``), narrow mouths are sent to teammates, and corner chords
wait for their pockets, sensed from the corners' views (``recognition.corner_views``).

2: the hull closure's cluster exception tests the whole unsampled stretch, and corner
chords need one foot a side (``recognition.chord_one_foot``). Version 1 also covered
the earlier changes of non-convex identification, which did not bump it.
"""

PACKAGE = "des_swarm"


def version() -> str:
    """The installed package version (``0.0.0+unknown`` when it is not installed)."""
    try:
        return metadata.version(PACKAGE)
    except metadata.PackageNotFoundError:
        return "0.0.0+unknown"


@functools.cache
def git_state() -> tuple[str | None, bool | None]:
    """(commit, dirty) of the git checkout the package is imported from; (None, None) if none.

    ``dirty``: the checkout has changes (tracked files) that are not committed.
    A wheel installed into site-packages has no checkout: both are None.
    """
    root = Path(__file__).resolve().parent
    try:
        top = _git(root, "rev-parse", "--show-toplevel")
        if top is None or not (Path(top) / "pyproject.toml").is_file():
            return None, None
        commit = _git(root, "rev-parse", "HEAD")
        status = _git(root, "status", "--porcelain", "--untracked-files=no")
    except OSError:  # no git executable
        return None, None
    if commit is None:
        return None, None
    return commit, bool(status)


def _git(cwd: Path, *args: str) -> str | None:
    done = subprocess.run(
        ["git", *args], cwd=cwd, capture_output=True, text=True, timeout=10, check=False
    )
    return done.stdout.strip() if done.returncode == 0 else None


def provenance() -> dict[str, Any]:
    """``des_swarm_version``, ``model_version``, ``git_commit``, ``git_dirty`` (None: unknown)."""
    commit, dirty = git_state()
    return {
        "des_swarm_version": version(),
        "model_version": MODEL_VERSION,
        "git_commit": commit,
        "git_dirty": dirty,
    }


def describe(p: dict[str, Any] | None = None) -> str:
    """One line, e.g. ``des_swarm 0.1.0, model version 1, git 3f2a1c9d0b1e (dirty)``."""
    p = provenance() if p is None else p
    text = f"des_swarm {p['des_swarm_version']}, model version {p['model_version']}"
    if p.get("git_commit"):
        text += f", git {p['git_commit'][:12]}" + (" (dirty)" if p.get("git_dirty") else "")
    return text


__all__ = ["MODEL_VERSION", "describe", "git_state", "provenance", "version"]
