"""The one figure style: palette, line styles, markers, rc settings, figure factory.

Every figure (run figures, the animation, sweep and tuning figures) is a
:class:`matplotlib.figure.Figure` on its own Agg canvas from
:func:`new_figure`: no pyplot, no global backend switch, headless, and a
notebook displays the returned figure. Colours are the Okabe-Ito palette
(colour-blind safe); each series also gets a line style and a marker, so
series stay apart in greyscale. Teams larger than :data:`KEY_LIMIT` are
coloured along a continuous colour map (:data:`TEAM_CMAP`) with a colour
bar instead of one legend entry per agent.
"""

from __future__ import annotations

from itertools import cycle
from typing import IO, Any

import matplotlib as mpl
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

PALETTE = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000")
"""Okabe-Ito: blue, vermilion, green, purple, orange, sky blue, black."""

AGENT_ORDER = (1, 2, 6, 0, 3, 4, 5)
"""Agents take the palette in this order: the colours most visible on the map's yellow
(identified) and dark blue (unidentified) cells first."""

LINESTYLES = ("-", "--", ":", "-.", (0, (5, 1, 1, 1)), (0, (1, 1)))
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")

KEY_LIMIT = 10
"""Up to this many agents, a legend entry each; beyond, a colour bar (a compact key)."""

TEAM_CMAP = "cool"
"""Colour map for agents of a large team (agent index -> colour): cyan to magenta, neither
of which is lost on the map's yellow (identified) or dark blue (unidentified) cells."""

STYLE = {
    "font.size": 11,
    "axes.titlesize": 12,
    "axes.labelsize": 11,
    "legend.fontsize": 9,
    "xtick.labelsize": 10,
    "ytick.labelsize": 10,
    "hatch.linewidth": 0.6,
}
"""rc settings of every figure (used as ``matplotlib.rc_context(STYLE)``)."""

GRID_STYLE = {**STYLE, "axes.grid": True, "grid.alpha": 0.3}
"""STYLE with a light grid: the sweep and tuning figures."""


def new_figure(width: float, height: float, dpi: int = 110, **kwargs: Any) -> Figure:
    """A figure on its own Agg canvas (no pyplot state)."""
    fig = Figure(figsize=(width, height), dpi=dpi, **kwargs)
    FigureCanvasAgg(fig)
    return fig


def save_png(fig: Figure, file: IO[bytes] | Any, dpi: float | None = None, **kwargs: Any) -> None:
    """Write ``fig`` as PNG to a binary file object or path."""
    with mpl.rc_context(STYLE):
        fig.savefig(file, format="png", **({} if dpi is None else {"dpi": dpi}), **kwargs)


def series_styles(n: int) -> list[dict[str, Any]]:
    """``n`` distinct (colour, line style, marker) combinations.

    The three cycles have coprime-ish lengths (7, 6, 8), so the first 168
    combinations are all distinct even when two series share a colour in grey.
    """
    return [
        {"color": c, "linestyle": ls, "marker": m}
        for c, ls, m, _ in zip(cycle(PALETTE), cycle(LINESTYLES), cycle(MARKERS), range(n))
    ]


def agent_style(i: int) -> dict[str, Any]:
    """Colour, line style and marker of agent ``i`` (distinct in colour and in greyscale)."""
    return {
        "color": PALETTE[AGENT_ORDER[i % len(AGENT_ORDER)]],
        "linestyle": LINESTYLES[i % len(LINESTYLES)],
        "marker": MARKERS[i % len(MARKERS)],
    }


def agent_colours(n: int) -> list[Any]:
    """Colours of ``n`` agents: the palette for a small team, a colour map for a large one."""
    if n <= KEY_LIMIT:
        return [agent_style(i)["color"] for i in range(n)]
    cmap = mpl.colormaps[TEAM_CMAP]
    return [cmap(i / max(n - 1, 1)) for i in range(n)]


__all__ = [
    "AGENT_ORDER",
    "GRID_STYLE",
    "KEY_LIMIT",
    "LINESTYLES",
    "MARKERS",
    "PALETTE",
    "STYLE",
    "TEAM_CMAP",
    "agent_colours",
    "agent_style",
    "new_figure",
    "save_png",
    "series_styles",
]
