"""The shipped scenarios, experiments and tunings, by name.

The project's files in ``experiments/`` are package data (the package
reaches them through ``des_swarm/experiments``), so after a plain
``pip install`` ``des-swarm sweep comm_degradation``, ``des-swarm run
crowded`` and ``des-swarm tune tune_recalculation`` work without a clone.
A name is a file's stem; a path that exists always wins over a name.

==========  =======================================================================
kind        files
==========  =======================================================================
scenario    ``experiments/*.toml`` without ``[factors]`` or ``[space]`` (``paper``,
            ``large``) and ``experiments/scenarios/*.toml``
experiment  ``experiments/*.toml`` with ``[factors]``
tuning      ``experiments/*.toml`` with ``[space]``
==========  =======================================================================
"""

from __future__ import annotations

import functools
import tomllib
from importlib import resources
from pathlib import Path

from .config import ConfigError

KINDS = ("scenario", "experiment", "tuning")


def root() -> Path:
    """The shipped files' directory (inside the installed package)."""
    return Path(str(resources.files("des_swarm").joinpath("experiments")))


@functools.cache
def _index() -> dict[str, dict[str, Path]]:
    out: dict[str, dict[str, Path]] = {k: {} for k in KINDS}
    base = root()
    for path in sorted(base.glob("*.toml")):
        data = tomllib.loads(path.read_text(encoding="utf-8"))
        kind = "experiment" if "factors" in data else "tuning" if "space" in data else "scenario"
        out[kind][path.stem] = path
    for path in sorted(base.glob("scenarios/*.toml")):
        out["scenario"].setdefault(path.stem, path)
    return out


def names(kind: str) -> list[str]:
    """The shipped names of one kind (``scenario``, ``experiment`` or ``tuning``)."""
    if kind not in KINDS:
        raise ValueError(f"kind = {kind!r}; allowed: {', '.join(KINDS)}")
    return list(_index()[kind])


def resolve(name_or_path: str | Path, kind: str) -> Path:
    """A file path: ``name_or_path`` itself if it exists, else the shipped file of that name.

    Raises:
        ConfigError: Neither a file nor a shipped name, naming the shipped ones.
    """
    path = Path(name_or_path)
    if path.is_file():
        return path
    shipped = _index()[kind] if kind in KINDS else {}
    key = path.name.removesuffix(".toml") if len(path.parts) == 1 else None
    if key in shipped:
        return shipped[key]
    raise ConfigError(
        f"{kind} '{name_or_path}': no such file and no shipped {kind} of that name; allowed: "
        f"a path to a TOML file or one of {', '.join(shipped) or '(none)'}"
    )


__all__ = ["names", "resolve", "root"]
