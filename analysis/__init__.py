"""Reporting for parameter sweeps: statistics, tables and figures from a sweep directory.

The public functions of :mod:`analysis.report` are available here too
(``from analysis import load, summarise``); they are imported on first use, so
``python -m analysis.report DIR`` runs cleanly.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "Sweep",
    "coverage_curves",
    "load",
    "paired_differences",
    "summarise",
    "t_interval",
    "write_report",
]


def __getattr__(name: str) -> Any:
    if name in __all__:
        from . import report

        return getattr(report, name)
    raise AttributeError(f"module 'analysis' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *__all__])
