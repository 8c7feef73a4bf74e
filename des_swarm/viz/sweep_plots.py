"""Figures for a sweep report, drawn with matplotlib's Agg canvas (no pyplot, no GUI).

Figures come from the one style (:mod:`des_swarm.viz.style`): an Agg canvas,
no pyplot state, the Okabe-Ito palette *and* a line style and marker per line.
"""

from __future__ import annotations

import io
import math
from collections.abc import Mapping, Sequence
from typing import Any

import matplotlib as mpl
import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from .style import GRID_STYLE, PALETTE, new_figure, series_styles
from .style import save_png as _save_png

COLOURS = PALETTE
STYLE = GRID_STYLE
"""The one style (des_swarm.viz.style), with a light grid for the sweep plots."""


def styles(n: int) -> list[dict[str, Any]]:
    """``n`` distinct (colour, line style, marker) combinations (:func:`style.series_styles`)."""
    return series_styles(n)


def _figure(width: float = 7.5, height: float = 4.8) -> Figure:
    return new_figure(width, height, dpi=100, layout="constrained")


def save_png(fig: Figure, file: io.IOBase | Any, dpi: int = 150) -> None:
    """Write ``fig`` as PNG to a binary file object or path."""
    _save_png(fig, file, dpi=dpi)


def _legend(fig: Figure, ax: Any, n: int, title: str | None = None) -> None:
    if n <= 6:
        ax.legend(loc="lower right", title=title, framealpha=0.9)
    else:
        fig.legend(loc="outside right upper", title=title, ncols=1 if n <= 16 else 2)


def coverage_figure(curves: pd.DataFrame, order: Sequence[str] | None = None) -> Figure:
    """Mean coverage (fraction of the area, 0-1) over time per level, with its 95 % band.

    Args:
        curves: :func:`des_swarm.study.report.coverage_curves` output.
        order: Level labels in the order to draw them (default: first appearance).

    Returns:
        The figure. The band is clipped to [0, 1] (it is already inside it).
    """
    labels = list(order) if order is not None else list(dict.fromkeys(curves["level"]))
    labels = [lab for lab in labels if (curves["level"] == lab).any()]
    with mpl.rc_context(STYLE):
        fig = _figure(width=7.5 if len(labels) <= 6 else 10.0)  # room for an outside legend
        ax = fig.add_subplot()
        for label, st in zip(labels, styles(len(labels)), strict=True):
            c = curves[curves["level"] == label]
            t = c["t"].to_numpy(float)
            mean = c["mean"].to_numpy(float)
            lo = np.clip(c["ci_low"].to_numpy(float), 0, 1)
            hi = np.clip(c["ci_high"].to_numpy(float), 0, 1)
            every = max(1, len(t) // 8)
            ax.plot(
                t,
                mean,
                color=st["color"],
                linestyle=st["linestyle"],
                marker=st["marker"],
                markevery=(labels.index(label) % every, every),
                markersize=5,
                linewidth=1.8,
                label=label,
            )
            ax.fill_between(t, lo, hi, color=st["color"], alpha=0.15, linewidth=0)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("coverage (fraction of the area, 0-1)")
        ax.set_ylim(0, 1.02)
        if len(curves):
            ax.set_xlim(0, float(curves["t"].max()))
        ax.set_title("Mean coverage over time\n(band: 95 % CI across replications)")
        _legend(fig, ax, len(labels), title="level")
    return fig


def _positions(x_levels: Sequence[Any]) -> tuple[np.ndarray, bool]:
    """Numeric positions of the levels if they are all finite numbers, else 0, 1, 2, ..."""
    try:
        values = np.array([float(v) for v in x_levels])
    except (TypeError, ValueError):
        values = None
    numeric = (
        values is not None
        and not any(isinstance(v, bool | np.bool_) for v in x_levels)
        and bool(np.all(np.isfinite(values)))
    )
    return (values, True) if numeric else (np.arange(len(x_levels), dtype=float), False)


def _level_text(v: Any) -> str:
    if isinstance(v, bool | np.bool_):
        return str(bool(v)).lower()
    if isinstance(v, float | np.floating):
        return f"{float(v):g}"
    return str(v)


def metric_figure(
    lines: Sequence[Mapping[str, Any]],
    *,
    x_levels: Sequence[Any],
    xlabel: str,
    ylabel: str,
    note: str = "",
    censorable: bool = False,
    bounds: tuple[float | None, float | None] = (None, None),
) -> Figure:
    """Mean with 95 % CI error bars against a factor's levels, one line per series.

    Args:
        lines: Each with ``label`` (None for a single line), ``x`` (indices into
            ``x_levels``), ``mean``, ``ci_low``, ``ci_high`` and ``censored``
            (bool per point: the mean includes runs censored at t_max).
        x_levels: The factor's levels, in order.
        xlabel: Axis label of the factor, with units.
        ylabel: Axis label of the metric, with units.
        note: Shown under the title (e.g. which factors are held at base).
        censorable: Whether to explain hollow markers (time metrics).
        bounds: The metric's feasible range (low, high; None: open): error bars and
            the axis are clipped to it, e.g. (0, 1) for coverage, (0, t_max) for times.

    Returns:
        The figure. Numeric levels are placed at their values, others evenly;
        lines are offset slightly sideways so their error bars do not overlap.
    """
    pos, numeric = _positions(x_levels)
    span = float(np.ptp(pos)) if len(pos) > 1 else 1.0
    step = (0.012 * span) if numeric else 0.06
    with mpl.rc_context(STYLE):
        fig = _figure()
        ax = fig.add_subplot()
        any_censored = False
        for i, (line, st) in enumerate(zip(lines, styles(len(lines)), strict=True)):
            if not len(line["x"]):
                continue
            x = pos[np.asarray(line["x"], dtype=int)] + (i - (len(lines) - 1) / 2) * step
            mean = np.asarray(line["mean"], float)
            lo, hi = np.asarray(line["ci_low"], float), np.asarray(line["ci_high"], float)
            lo = np.clip(lo, bounds[0], bounds[1]) if bounds != (None, None) else lo
            hi = np.clip(hi, bounds[0], bounds[1]) if bounds != (None, None) else hi
            err = np.vstack([np.nan_to_num(mean - lo), np.nan_to_num(hi - mean)])
            ax.errorbar(
                x,
                mean,
                yerr=err,
                color=st["color"],
                linestyle=st["linestyle"],
                marker=st["marker"],
                markersize=6,
                linewidth=1.6,
                capsize=4,
                label=line["label"],
            )
            cens = np.asarray(line["censored"], bool)
            if cens.any():
                any_censored = True
                ax.plot(
                    x[cens],
                    mean[cens],
                    linestyle="none",
                    marker=st["marker"],
                    markersize=9,
                    markerfacecolor="white",
                    markeredgecolor=st["color"],
                    markeredgewidth=1.6,
                )
        ax.set_xticks(pos, [_level_text(v) for v in x_levels])
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        title = f"{ylabel.split(' (')[0]} vs {xlabel.split(' (')[0]} (mean, 95 % CI)"
        ax.set_title(title + (f"\n{note}" if note else ""))
        labelled = [ln for ln in lines if ln["label"] is not None]
        handles, names = ax.get_legend_handles_labels()
        if censorable and any_censored:
            handles.append(
                Line2D(
                    [],
                    [],
                    linestyle="none",
                    marker="o",
                    markerfacecolor="white",
                    markeredgecolor="black",
                    markersize=8,
                )
            )
            names.append("hollow: includes runs censored\nat t_max (mean is a lower bound)")
        if handles:
            if len(handles) <= 6:
                ax.legend(handles, names, loc="best", framealpha=0.9)
            else:
                fig.legend(handles, names, loc="outside right upper")
        if not labelled and not (censorable and any_censored) and ax.get_legend():
            ax.get_legend().remove()
        if not math.isfinite(span):
            ax.autoscale()
        low, high = ax.get_ylim()
        pad = 0.03 * (high - low)
        ax.set_ylim(
            low if bounds[0] is None else max(low, bounds[0] - pad),
            high if bounds[1] is None else min(high, bounds[1] + pad),
        )
    return fig
