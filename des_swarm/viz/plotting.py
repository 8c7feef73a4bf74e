"""Figures of one run, from a live :class:`~des_swarm.sim.simulation.Result` or from its directory.

Every figure function takes a *run*: either a ``Result`` or a :class:`RunData`,
which :func:`load_run` builds from a run's output directory alone (no
re-simulation), so ``des-swarm plot DIR`` redraws exactly what ``des-swarm run``
drew. :func:`plot_map` and :func:`plot_snapshots` need only the attributes a
``Result`` and a ``RunData`` share (``config``, ``summary``, ``maps``,
``track_t``, ``track_p``); the time-series figures need the tables, which
:func:`as_run` builds from a ``Result`` when asked.

Figures are drawn on :class:`matplotlib.figure.Figure` with an Agg canvas:
no pyplot, no global backend switch, headless. Colours follow the paper's
Figs. 6-7 (identified cells yellow, unidentified blue, occupied grey: light,
dark and mid in greyscale). Agents and series get a colour from the
Okabe-Ito palette *and* a line style and marker, so they stay apart in
greyscale; tracks on the map have a white halo so they show on every cell
colour.
"""

from __future__ import annotations

from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import matplotlib as mpl
import numpy as np
import pandas as pd
from matplotlib import patheffects
from matplotlib.cm import ScalarMappable
from matplotlib.collections import LineCollection, PolyCollection
from matplotlib.colors import ListedColormap, Normalize
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle as CirclePatch
from matplotlib.patches import Patch
from matplotlib.patches import Polygon as PolygonPatch
from matplotlib.ticker import MaxNLocator

from ..config import Config
from ..results.reader import RunData, RunLike, as_run, load_run
from .style import (
    AGENT_ORDER,
    KEY_LIMIT,
    LINESTYLES,
    MARKERS,
    PALETTE,
    STYLE,
    TEAM_CMAP,
    agent_colours,
    agent_style,
    new_figure,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.image import AxesImage

    from ..sim.simulation import Result

# Map values -1, 0, 1 -> occupied (grey), unidentified (blue), identified (yellow).
MAP_COLOURS = ("#8c8c8c", "#1f3b73", "#f2d94e")
MAP_CMAP = ListedColormap(list(MAP_COLOURS))
CELL_HANDLES = [
    Patch(fc=MAP_COLOURS[2], ec="black", lw=0.5, label="identified"),
    Patch(fc=MAP_COLOURS[1], ec="black", lw=0.5, label="unidentified"),
    Patch(fc=MAP_COLOURS[0], ec="black", lw=0.5, label="occupied"),
]
AGENT_COLOURS = tuple(PALETTE[i] for i in AGENT_ORDER)
AGENT_LINESTYLES = LINESTYLES
AGENT_MARKERS = MARKERS
HALO = [patheffects.Stroke(linewidth=2.8, foreground="white"), patheffects.Normal()]
TEAM_COLOUR = "#000000"

# Outcomes of a reception in messages.csv; drops by reason, each with its own hatch.
DELIVERED_STYLE = {"color": "#009E73", "hatch": None, "label": "delivered"}
REASON_STYLES = {
    "out_of_range": {"color": "#E69F00", "hatch": "//"},
    "lost": {"color": "#D55E00", "hatch": "xx"},
    "queue": {"color": "#CC79A7", "hatch": ".."},
    "blocked": {"color": "#56B4E9", "hatch": "\\\\"},
    "blackout": {"color": "#000000", "hatch": "--"},
    "radio_failed": {"color": "#666666", "hatch": "++"},
}
OTHER_REASON = {"color": "#999999", "hatch": "oo"}
DISCONNECTED = "#555555"

FIGURES = ("map.png", "snapshots.png", "coverage.png", "comm_timeline.png")
"""What :func:`plot_run` writes (``snapshots.png`` only if the run kept snapshots)."""


# -- drawing blocks ---------------------------------------------------------------------------


def triangle(p: np.ndarray, heading: np.ndarray, size: float = 2.5) -> np.ndarray:
    """Vertices (3, 2) of an agent's triangle at ``p`` pointing along ``heading``."""
    angle = np.arctan2(heading[1], heading[0]) if np.any(heading) else 0.0
    tri = np.array([[1.0, 0.0], [-0.6, 0.55], [-0.6, -0.55]]) * size
    c, s = np.cos(angle), np.sin(angle)
    return p + tri @ np.array([[c, s], [-s, c]])


def headings(track_p: np.ndarray) -> np.ndarray:
    """Direction of motion (T, n, 2) from consecutive positions (the last step held)."""
    h = np.zeros_like(track_p)
    if len(track_p) > 1:
        h[1:] = track_p[1:] - track_p[:-1]
        h[0] = h[1]
    return h


def draw_map(ax: Axes, m: np.ndarray, cfg: Config) -> AxesImage:
    """Draw an information map (values -1, 0, 1) on the EA's coordinates, with the obstacles.

    Returns:
        The image, whose ``set_data`` a replay uses to update it.
    """
    (x0, x1), (y0, y1) = cfg.world.x_range, cfg.world.y_range
    im = ax.imshow(
        m,
        origin="lower",
        extent=(x0, x1, y0, y1),
        cmap=MAP_CMAP,
        vmin=-1.5,
        vmax=1.5,
        interpolation="nearest",
    )
    for ob in cfg.world.obstacles:
        if ob.kind == "circle":
            patch = CirclePatch(ob.center, ob.radius, fill=False, ec="white", lw=0.8, ls="--")
        else:
            patch = PolygonPatch(ob.vertices, closed=True, fill=False, ec="white", lw=0.8, ls="--")
        ax.add_patch(patch)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    return im


def draw_agents(ax: Axes, track_p: np.ndarray, upto: int | None = None, size: float = 2.5) -> Any:
    """Trajectories and agents as oriented white triangles (the paper's Figs. 6-7).

    Each track has its agent's colour (:func:`des_swarm.viz.style.agent_colours`:
    the palette with a line style each up to :data:`KEY_LIMIT` agents, a colour
    map beyond) over a white halo; a small open marker shows where it
    started. Drawn as three collections whatever the team's size, so 100
    agents cost about what 3 do.

    Returns:
        The tracks' :class:`~matplotlib.collections.LineCollection` (for a colour bar).
    """
    upto = len(track_p) if upto is None else upto
    if upto == 0:
        return None
    path = track_p[:upto]
    n = path.shape[1]
    colours = agent_colours(n)
    small = n <= KEY_LIMIT
    segments = [path[:, i] for i in range(n)]
    width = 1.5 if n <= 20 else 0.9
    ax.add_collection(LineCollection(segments, colors="white", linewidths=width + 1.3, zorder=3))
    tracks = LineCollection(
        segments,
        colors=colours,
        linewidths=width,
        linestyles=[agent_style(i)["linestyle"] for i in range(n)] if small else "solid",
        zorder=4,
    )
    ax.add_collection(tracks)
    ax.scatter(
        path[0, :, 0],
        path[0, :, 1],
        s=22 if small else 8,
        facecolors="white",
        edgecolors=colours,
        linewidths=1.0,
        zorder=5,
    )
    heading = path[-1] - path[-2] if len(path) > 1 else np.tile([1.0, 0.0], (n, 1))
    tri = [triangle(path[-1, i], heading[i], size if n <= 20 else 0.7 * size) for i in range(n)]
    ax.add_collection(
        PolyCollection(tri, facecolors="white", edgecolors="black", linewidths=0.6, zorder=6)
    )
    return tracks


def _agent_key(fig: Figure, ax: Axes, n: int, tracks: Any) -> list[Line2D]:
    """The agents' key: legend handles for a small team, a colour bar for a large one."""
    if n <= KEY_LIMIT or tracks is None:
        return _agent_handles(n)
    mappable = ScalarMappable(norm=Normalize(-0.5, n - 0.5), cmap=TEAM_CMAP)
    bar = fig.colorbar(mappable, ax=ax, fraction=0.04, pad=0.02)
    bar.set_label(f"agent (0-{n - 1}): track colour")
    bar.locator = MaxNLocator(integer=True)
    bar.update_ticks()
    return []


def _now_handle() -> Line2D:
    return Line2D(
        [], [], marker=(3, 0, -90), ls="none", mfc="white", mec="black", ms=9, label="agent now"
    )


def snapshot_times(maps: dict[str, np.ndarray]) -> list[float]:
    """Times of the team-map snapshots stored in a run's maps (keys ``team_t<seconds>``)."""
    return sorted(float(k[len("team_t") :]) for k in maps if k.startswith("team_t"))


def _save(fig: Figure, file: IO[bytes] | str | Path, **kwargs: Any) -> None:
    fig.savefig(file, format="png", **kwargs)


# -- the figures --------------------------------------------------------------------------------


def plot_snapshots(result: RunLike, file: IO[bytes] | str | Path) -> None:
    """snapshots.png: the team map and tracks at the chosen times (the paper's Fig. 7)."""
    cfg = result.config
    times = snapshot_times(result.maps)
    if not times:
        raise ValueError("the run kept no snapshots; allowed: a run with --snapshots T1,T2,...")
    n = result.track_p.shape[1]
    with mpl.rc_context(STYLE):
        fig = new_figure(4.2 * len(times) + (0.8 if n > KEY_LIMIT else 0), 4.9)
        axes = fig.subplots(1, len(times), squeeze=False)[0]
        tracks = None
        for ax, t in zip(axes, times, strict=True):
            draw_map(ax, result.maps[f"team_t{t:g}"], cfg)
            upto = int(np.searchsorted(result.track_t, t, side="right"))
            tracks = draw_agents(ax, result.track_p, upto=upto) or tracks
            known = float(np.mean(result.maps[f"team_t{t:g}"] != 0))
            ax.set_title(f"t = {t:g} s: coverage {known:.3f}", fontsize=11)
        handles = CELL_HANDLES + _agent_key(fig, list(axes), n, tracks) + [_now_handle()]
        fig.legend(handles=handles, loc="lower center", ncol=min(len(handles), 7), fontsize=9)
        fig.tight_layout(rect=(0, 0.07 if len(handles) <= 7 else 0.12, 1, 1))
        _save(fig, file)


def _agent_handles(n: int) -> list[Line2D]:
    return [
        Line2D(
            [],
            [],
            color=agent_style(i)["color"],
            linestyle=agent_style(i)["linestyle"],
            marker="o",
            mfc="white",
            lw=1.3,
            label=f"agent {i}",
        )
        for i in range(n)
    ]


AGENT_PANELS_UP_TO = 6
"""map.png draws each agent's own map beside the team map up to this many agents."""


def plot_map(
    result: RunLike, file: IO[bytes] | str | Path, agent_panels: bool | None = None
) -> None:
    """map.png: the team's merged final map with tracks (Figs. 6-7 style), and each agent's map.

    Args:
        result: The run.
        file: Where to write the PNG.
        agent_panels: Draw each agent's own map M_i beside the team map; default:
            only for teams of up to :data:`AGENT_PANELS_UP_TO` agents.

    The agents' key is a legend for up to :data:`KEY_LIMIT` agents and a
    colour bar (agent index) beyond, so the figure keeps its size for 100 agents.
    """
    cfg = result.config
    n = result.track_p.shape[1]
    panels = n <= AGENT_PANELS_UP_TO if agent_panels is None else bool(agent_panels)
    cols = (2 if n > 1 else 1) if n <= 12 else int(np.ceil(np.sqrt(n)))
    rows = max(2, -(-n // cols))
    with mpl.rc_context(STYLE):
        if panels:
            side = 2.4 * cols if n <= 12 else 7.0
            fig = new_figure(7.5 + side, 7.0)
            grid = fig.add_gridspec(rows, 2 + cols, width_ratios=[1.7 * cols / 2] * 2 + [1] * cols)
            ax = fig.add_subplot(grid[:, :2])
        else:
            fig = new_figure(7.8 if n > KEY_LIMIT else 7.0, 7.4)
            ax = fig.add_subplot()
        draw_map(ax, result.maps["team"], cfg)
        tracks = draw_agents(ax, result.track_p)
        s = result.summary
        ax.set_title(
            f"team map at t = {s['sim_time']:.1f} s: coverage {s['coverage']:.3f}, {n} agents",
            fontsize=12,
        )
        if panels:
            for i in range(n):
                sub = fig.add_subplot(grid[i // cols, 2 + i % cols])
                draw_map(sub, result.maps[f"agent_{i}"], cfg)
                own = float(np.mean(result.maps[f"agent_{i}"] != 0))
                sub.set_title(f"M_{i}: {own:.2f}", fontsize=9 if n <= 12 else 6)
                sub.tick_params(labelsize=7, **({} if n <= 12 else {"labelbottom": False}))
                if n > 12:
                    sub.tick_params(labelleft=False)
                sub.set_xlabel("")
                sub.set_ylabel("")
        handles = CELL_HANDLES + _agent_key(fig, ax, n, tracks) + [_now_handle()]
        ncol = min(len(handles), 4 if n <= 4 else 5)
        fig.legend(handles=handles, loc="lower center", ncol=ncol, fontsize=9)
        rows_of_key = -(-len(handles) // ncol)
        fig.tight_layout(rect=(0, 0.035 * rows_of_key, 1, 1))
        _save(fig, file)


def _event_lines(ax: Axes, events: pd.DataFrame, kinds: tuple[str, ...] = ("recognised",)) -> None:
    """Dotted vertical lines at the chosen events, labelled in the band above coverage 1.

    Successive labels alternate between two heights so that close events do not collide.
    """
    if events is None or not len(events):
        return
    sel = events[events["kind"].isin(kinds)]
    x_max = ax.get_xlim()[1]
    for k, (_, e) in enumerate(sel.iterrows()):
        late = e["t"] > 0.6 * x_max  # label on the line's left, inside the axes
        ax.plot([e["t"], e["t"]], [0, 1.01], color="#444444", ls=":", lw=1.0)
        shape = str(e.get("detail", "")).split(" ")[0] or str(e["kind"])
        ax.text(
            e["t"],
            1.135 if k % 2 == 0 else 1.075,
            f" {shape} recognised (agent {int(e['agent'])}) ",
            va="top",
            ha="right" if late else "left",
            fontsize=8,
            color="#333333",
        )


def plot_coverage(run: RunData | Result, file: IO[bytes] | str | Path) -> None:
    """coverage.png: the team's coverage (union of maps) and each agent's own map over time.

    Coverage is a fraction of the area's cells (0-1), as in every table. Up to
    :data:`KEY_LIMIT` agents each own map is a line; beyond, their median and
    the band from the least to the most informed agent.
    """
    run = as_run(run)
    ts = run.timeseries
    with mpl.rc_context(STYLE):
        fig = new_figure(8.0, 4.8, layout="constrained")
        ax = fig.add_subplot()
        if len(ts):
            t = ts["t"].to_numpy(float)
            every = max(1, len(t) // 10)
            ax.plot(t, ts["coverage"], color=TEAM_COLOUR, lw=2.4, label="team (union of maps)")
            if "accessible_coverage" in ts:
                ax.plot(
                    t,
                    ts["accessible_coverage"],
                    color="#666666",
                    lw=1.6,
                    ls=(0, (6, 2)),
                    label="team, cells outside obstacles",
                )
            own = [f"coverage_{i}" for i in range(run.n) if f"coverage_{i}" in ts]
            if len(own) > KEY_LIMIT:
                m = ts[own].to_numpy(float)
                colour = PALETTE[0]
                ax.fill_between(
                    t, m.min(axis=1), m.max(axis=1), color=colour, alpha=0.2, lw=0,
                    label=f"agents' own maps: least to most informed ({len(own)} agents)",
                )  # fmt: skip
                ax.plot(t, np.median(m, axis=1), color=colour, lw=1.6, label="agents' median")
            else:
                for col in own:
                    i = int(col.removeprefix("coverage_"))
                    ax.plot(
                        t,
                        ts[col],
                        lw=1.4,
                        ms=5,
                        mfc="white",
                        markevery=((i * every) // max(run.n, 1), every),
                        label=f"agent {i}'s own map",
                        **agent_style(i),
                    )
            ax.set_xlim(0, max(float(t[-1]), 1e-9))
            _event_lines(ax, run.events)
        ax.set_ylim(0, 1.15)  # the band above 1 holds the event labels
        ax.set_yticks(np.linspace(0, 1, 6))
        ax.set_xlabel("time (s)")
        ax.set_ylabel("coverage (fraction of the area's cells)")
        ax.set_title("Coverage: identified or occupied cells")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="lower right", framealpha=0.9)
        _save(fig, file)


def message_counts(messages: pd.DataFrame, n: int, t_end: float, bin_s: float = 1.0) -> dict:
    """Per sender and time bin: messages handed to the radio, receptions by outcome and reason.

    Args:
        messages: ``messages.csv`` rows (one per message and addressed receiver).
        n: Number of agents.
        t_end: End of the run (s).
        bin_s: Bin width (s).

    Returns:
        ``edges`` (B + 1,), ``sent`` (n, B) messages (each counted once),
        ``delivered`` (n, B) receptions, ``dropped`` {reason: (n, B)} receptions;
        bins are by ``t_end`` for receptions and ``t_sent`` for sent messages.
    """
    nb = max(1, int(np.ceil(t_end / bin_s - 1e-9)))
    edges = np.arange(nb + 1) * bin_s
    out: dict[str, Any] = {
        "edges": edges,
        "sent": np.zeros((n, nb)),
        "delivered": np.zeros((n, nb)),
    }
    out["dropped"] = {}
    if not len(messages):
        return out

    def counts(frame: pd.DataFrame, time: str) -> np.ndarray:
        b = np.clip((frame[time].to_numpy(float) / bin_s).astype(int), 0, nb - 1)
        c = np.zeros((n, nb))
        np.add.at(c, (frame["sender"].to_numpy(int), b), 1)
        return c

    first = messages.drop_duplicates(["sender", "seq"])
    out["sent"] = counts(first, "t_sent")
    out["delivered"] = counts(messages[messages["outcome"] == "delivered"], "t_end")
    dropped = messages[messages["outcome"] != "delivered"]
    for reason, rows in dropped.groupby(dropped["reason"].fillna("").astype(str), sort=True):
        out["dropped"][reason or "unknown"] = counts(rows, "t_end")
    return out


def _disconnected_spans(ts: pd.DataFrame) -> list[tuple[float, float]]:
    """Intervals (s) in which the team's radio graph was not connected (column ``connected``)."""
    if "connected" not in ts or not len(ts):
        return []
    t = ts["t"].to_numpy(float)
    off = ~ts["connected"].astype(str).str.lower().isin(["true", "1", "1.0"]).to_numpy()
    spans, start = [], None
    for k, o in enumerate(off):
        if o and start is None:
            start = t[k]
        if not o and start is not None:
            spans.append((start, t[k]))
            start = None
    if start is not None:
        spans.append((start, t[-1]))
    return spans


def plot_comm_timeline(
    run: RunData | Result, file: IO[bytes] | str | Path, bin_s: float = 1.0
) -> None:
    """comm_timeline.png: what each agent sent and what became of it, per ``bin_s`` bin.

    One panel per sending agent: stacked bars of its receptions (one per
    message and addressed receiver) delivered and dropped by reason (colour
    and hatch), and a line for the messages it handed to its radio. Past
    :data:`KEY_LIMIT` agents: one panel of the team's totals, and a heat map
    of the messages each agent sent per bin. Grey
    shading: the team's radio graph was not connected (if the time series
    has ``connected``). Without ``messages.csv`` (``metrics.log_messages =
    false``) the team's totals from ``timeseries.csv`` are shown instead.
    """
    run = as_run(run)
    t_end = float(run.summary.get("sim_time") or (run.track_t[-1] if len(run.track_t) else 1.0))
    t_end = max(t_end, bin_s)
    with mpl.rc_context(STYLE):
        if not len(run.messages):
            _team_traffic(run, file, t_end, bin_s)
            return
        c = message_counts(run.messages, run.n, t_end, bin_s)
        edges = c["edges"]
        spans = _disconnected_spans(run.timeseries)
        reasons = sorted(c["dropped"])
        team = run.n > KEY_LIMIT  # one panel for the team, and a heat map of who sent
        if team:
            panels = [
                (
                    f"team ({run.n})",
                    c["delivered"].sum(axis=0),
                    {r: c["dropped"][r].sum(axis=0) for r in reasons},
                    c["sent"].sum(axis=0),
                )
            ]
            fig = new_figure(9.0, 7.0, layout="constrained")
            axes = list(fig.subplots(2, 1, sharex=True, height_ratios=[1, 1.2]))
        else:
            panels = [
                (
                    f"agent {i}",
                    c["delivered"][i],
                    {r: c["dropped"][r][i] for r in reasons},
                    c["sent"][i],
                )
                for i in range(run.n)
            ]
            fig = new_figure(9.0, 1.2 + 2.1 * run.n, layout="constrained")
            axes = list(fig.subplots(run.n, 1, sharex=True, squeeze=False)[:, 0])
        for i, (name, delivered, dropped, sent) in enumerate(panels):
            ax = axes[i]
            base = np.zeros(len(edges) - 1)
            layers = [("delivered", delivered, DELIVERED_STYLE)]
            layers += [
                (f"dropped: {r}", dropped[r], REASON_STYLES.get(r, OTHER_REASON)) for r in reasons
            ]
            for label, values, st in layers:
                ax.stairs(
                    base + values,
                    edges,
                    baseline=base.copy(),
                    fill=True,
                    facecolor=st["color"],
                    edgecolor="#333333" if st["hatch"] else st["color"],
                    hatch=st["hatch"],
                    lw=0.0,
                    label=label if i == 0 else None,
                    zorder=2,
                )
                base = base + values
            ax.stairs(
                sent,
                edges,
                color="black",
                lw=1.4,
                ls="-",
                label="messages sent" if i == 0 else None,
                zorder=3,
            )
            ax.set_ylabel(f"{name}\nper {bin_s:g} s")
            ax.grid(True, axis="y", alpha=0.3)
            ax.set_xlim(0, edges[-1])
            top = 1.18 * max(float(base.max()), float(sent.max()), 1.0)
            ax.set_ylim(0, top)
            for a, b in spans:  # a strip along the top: the team's radio graph was split
                ax.axvspan(a, b, ymin=0.9, ymax=1.0, color=DISCONNECTED, lw=0, zorder=1)
        if team:
            heat = axes[1].imshow(
                c["sent"],
                aspect="auto",
                origin="lower",
                extent=(edges[0], edges[-1], -0.5, run.n - 0.5),
                cmap="Greys",
                interpolation="nearest",
            )
            axes[1].set_ylabel("sending agent")
            axes[1].yaxis.set_major_locator(MaxNLocator(integer=True))
            fig.colorbar(heat, ax=axes[1], label=f"messages sent per {bin_s:g} s")
        axes[-1].set_xlabel("time (s)")
        axes[0].set_title(
            "Radio traffic by sender: receptions (message x receiver) delivered or dropped"
        )
        handles, labels = axes[0].get_legend_handles_labels()
        if spans:
            handles.append(Patch(fc=DISCONNECTED, label="team not connected"))
            labels.append("team not connected")
        fig.legend(handles, labels, loc="outside lower center", ncol=min(len(labels), 4))
        _save(fig, file)


def _team_traffic(run: RunData, file: IO[bytes] | str | Path, t_end: float, bin_s: float) -> None:
    """The team's traffic per bin from the cumulative counters of ``timeseries.csv``."""
    ts = run.timeseries
    fig = new_figure(9.0, 3.6, layout="constrained")
    ax = fig.add_subplot()
    nb = max(1, int(np.ceil(t_end / bin_s - 1e-9)))
    edges = np.arange(nb + 1) * bin_s
    series = (
        ("messages_sent", "messages sent", "black", "-"),
        ("messages_delivered", "receptions delivered", DELIVERED_STYLE["color"], "--"),
        ("messages_dropped", "receptions dropped", REASON_STYLES["lost"]["color"], ":"),
    )
    for col, label, colour, ls in series:
        if col in ts and len(ts):
            cum = np.interp(edges, ts["t"].to_numpy(float), ts[col].to_numpy(float))
            ax.stairs(np.diff(cum), edges, color=colour, ls=ls, lw=1.6, label=label)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"per {bin_s:g} s")
    ax.set_title("Team radio traffic (no messages.csv: metrics.log_messages was off)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right")
    _save(fig, file)


def plot_run(run: RunData | Result | str | Path, out: str | Path | None = None) -> list[Path]:
    """Write every figure of a run (see :data:`FIGURES`) and return their paths.

    Args:
        run: A run directory, a :class:`RunData` or a ``Result``.
        out: Directory for the figures (default: the run directory).

    Raises:
        ValueError: No output directory: ``run`` is not a directory and ``out`` is not given.
    """
    from ..results.output import atomic_write

    data = load_run(run) if isinstance(run, str | Path) else as_run(run)
    target = Path(out) if out is not None else data.path
    if target is None:
        raise ValueError("plot_run needs out= for a run that was not loaded from a directory")
    jobs = [("map.png", plot_map), ("coverage.png", plot_coverage)]
    if snapshot_times(data.maps):
        jobs.insert(1, ("snapshots.png", plot_snapshots))
    jobs.append(("comm_timeline.png", plot_comm_timeline))
    written = []
    for name, fn in jobs:
        atomic_write(target / name, lambda f, fn=fn: fn(data, f), binary=True)
        written.append(target / name)
    return written
