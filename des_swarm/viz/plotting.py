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
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle as CirclePatch
from matplotlib.patches import Patch
from matplotlib.patches import Polygon as PolygonPatch

from ..config import Config
from ..results.reader import RunData, RunLike, as_run, load_run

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
# Okabe-Ito (colour-blind safe), most visible on yellow and dark blue first.
AGENT_COLOURS = ("#D55E00", "#009E73", "#000000", "#0072B2", "#CC79A7", "#E69F00", "#56B4E9")
AGENT_LINESTYLES = ("-", "--", ":", "-.", (0, (5, 1, 1, 1)), (0, (1, 1)))
AGENT_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")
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

STYLE = {
    "font.size": 11,
    "axes.titlesize": 12,
    "axes.labelsize": 11,
    "legend.fontsize": 9,
    "xtick.labelsize": 10,
    "ytick.labelsize": 10,
    "hatch.linewidth": 0.6,
}

FIGURES = ("map.png", "snapshots.png", "coverage.png", "comm_timeline.png")
"""What :func:`plot_run` writes (``snapshots.png`` only if the run kept snapshots)."""


# -- drawing blocks ---------------------------------------------------------------------------


def new_figure(width: float, height: float, dpi: int = 110, **kwargs: Any) -> Figure:
    """A figure on its own Agg canvas (no pyplot state)."""
    fig = Figure(figsize=(width, height), dpi=dpi, **kwargs)
    FigureCanvasAgg(fig)
    return fig


def agent_style(i: int) -> dict[str, Any]:
    """Colour, line style and marker of agent ``i`` (distinct in colour and in greyscale)."""
    return {
        "color": AGENT_COLOURS[i % len(AGENT_COLOURS)],
        "linestyle": AGENT_LINESTYLES[i % len(AGENT_LINESTYLES)],
        "marker": AGENT_MARKERS[i % len(AGENT_MARKERS)],
    }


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


def draw_agents(ax: Axes, track_p: np.ndarray, upto: int | None = None, size: float = 2.5) -> None:
    """Trajectories and agents as oriented white triangles (the paper's Figs. 6-7).

    Each track has its agent's colour and line style over a white halo; a
    small open marker shows where it started.
    """
    upto = len(track_p) if upto is None else upto
    if upto == 0:
        return
    for i in range(track_p.shape[1]):
        path = track_p[:upto, i]
        st = agent_style(i)
        ax.plot(
            path[:, 0],
            path[:, 1],
            color=st["color"],
            linestyle=st["linestyle"],
            lw=1.5,
            label=f"agent {i}",
            path_effects=HALO,
        )
        ax.plot(*path[0], marker=st["marker"], ms=5, mfc="white", mec=st["color"], mew=1.2)
        heading = path[-1] - path[-2] if len(path) > 1 else np.array([1.0, 0.0])
        ax.add_patch(
            PolygonPatch(
                triangle(path[-1], heading, size), closed=True, fc="white", ec="black", lw=0.7
            )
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
    with mpl.rc_context(STYLE):
        fig = new_figure(4.2 * len(times), 4.9)
        axes = fig.subplots(1, len(times), squeeze=False)[0]
        for ax, t in zip(axes, times, strict=True):
            draw_map(ax, result.maps[f"team_t{t:g}"], cfg)
            upto = int(np.searchsorted(result.track_t, t, side="right"))
            draw_agents(ax, result.track_p, upto=upto)
            known = 100 * float(np.mean(result.maps[f"team_t{t:g}"] != 0))
            ax.set_title(f"t = {t:g} s: coverage {known:.1f} %", fontsize=11)
        handles = CELL_HANDLES + _agent_handles(result.track_p.shape[1])
        fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=9)
        fig.tight_layout(rect=(0, 0.07, 1, 1))
        _save(fig, file)


def _agent_handles(n: int) -> list[Line2D]:
    return [
        Line2D(
            [],
            [],
            color=agent_style(i)["color"],
            linestyle=agent_style(i)["linestyle"],
            marker=agent_style(i)["marker"],
            mfc="white",
            lw=1.3,
            label=f"agent {i}",
        )
        for i in range(n)
    ]


def plot_map(result: RunLike, file: IO[bytes] | str | Path) -> None:
    """map.png: the team's merged final map with tracks (Figs. 6-7 style), and each agent's map."""
    cfg = result.config
    n = result.track_p.shape[1]
    cols = 2 if n > 1 else 1
    rows = max(2, -(-n // cols))
    with mpl.rc_context(STYLE):
        fig = new_figure(7.5 + 2.4 * cols, 7.0)
        grid = fig.add_gridspec(rows, 2 + cols, width_ratios=[1.7, 1.7] + [1] * cols)
        ax = fig.add_subplot(grid[:, :2])
        draw_map(ax, result.maps["team"], cfg)
        draw_agents(ax, result.track_p)
        s = result.summary
        ax.set_title(
            f"team map at t = {s['sim_time']:.1f} s: coverage {100 * s['coverage']:.1f} %",
            fontsize=12,
        )
        for i in range(n):
            sub = fig.add_subplot(grid[i // cols, 2 + i % cols])
            draw_map(sub, result.maps[f"agent_{i}"], cfg)
            own = 100 * float(np.mean(result.maps[f"agent_{i}"] != 0))
            sub.set_title(f"M_{i} (agent {i}): {own:.0f} %", fontsize=9)
            sub.tick_params(labelsize=7)
            sub.set_xlabel("")
            sub.set_ylabel("")
        handles = CELL_HANDLES + _agent_handles(n)
        handles.append(
            Line2D([], [], marker=(3, 0, -90), ls="none", mfc="white", mec="black", ms=9)
        )
        handles[-1].set_label("agent now")
        fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=9)
        fig.tight_layout(rect=(0, 0.06, 1, 1))
        _save(fig, file, bbox_inches="tight")


def _event_lines(ax: Axes, events: pd.DataFrame, kinds: tuple[str, ...] = ("recognised",)) -> None:
    """Dotted vertical lines at the chosen events, labelled in the band above 100 %.

    Successive labels alternate between two heights so that close events do not collide.
    """
    if events is None or not len(events):
        return
    sel = events[events["kind"].isin(kinds)]
    x_max = ax.get_xlim()[1]
    for k, (_, e) in enumerate(sel.iterrows()):
        late = e["t"] > 0.6 * x_max  # label on the line's left, inside the axes
        ax.plot([e["t"], e["t"]], [0, 101], color="#444444", ls=":", lw=1.0)
        shape = str(e.get("detail", "")).split(" ")[0] or str(e["kind"])
        ax.text(
            e["t"],
            113.5 if k % 2 == 0 else 107.5,
            f" {shape} recognised (agent {int(e['agent'])}) ",
            va="top",
            ha="right" if late else "left",
            fontsize=8,
            color="#333333",
        )


def plot_coverage(run: RunData | Result, file: IO[bytes] | str | Path) -> None:
    """coverage.png: the team's coverage (union of maps) and each agent's own map over time."""
    run = as_run(run)
    ts = run.timeseries
    with mpl.rc_context(STYLE):
        fig = new_figure(8.0, 4.8, layout="constrained")
        ax = fig.add_subplot()
        if len(ts):
            t = ts["t"].to_numpy(float)
            every = max(1, len(t) // 10)
            ax.plot(
                t, 100 * ts["coverage"], color=TEAM_COLOUR, lw=2.4, label="team (union of maps)"
            )
            if "accessible_coverage" in ts:
                ax.plot(
                    t,
                    100 * ts["accessible_coverage"],
                    color="#666666",
                    lw=1.6,
                    ls=(0, (6, 2)),
                    label="team, cells outside obstacles",
                )
            for i in range(run.n):
                col = f"coverage_{i}"
                if col not in ts:
                    continue
                st = agent_style(i)
                ax.plot(
                    t,
                    100 * ts[col],
                    lw=1.4,
                    ms=5,
                    mfc="white",
                    markevery=((i * every) // max(run.n, 1), every),
                    label=f"agent {i}'s own map",
                    **st,
                )
            ax.set_xlim(0, max(float(t[-1]), 1e-9))
            _event_lines(ax, run.events)
        ax.set_ylim(0, 115)  # the band above 100 % holds the event labels
        ax.set_yticks(np.arange(0, 101, 20))
        ax.set_xlabel("time (s)")
        ax.set_ylabel("coverage (% of the area's cells)")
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
    and hatch), and a line for the messages it handed to its radio. Grey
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
        fig = new_figure(9.0, 1.2 + 2.1 * run.n, layout="constrained")
        axes = fig.subplots(run.n, 1, sharex=True, squeeze=False)[:, 0]
        reasons = sorted(c["dropped"])
        for i, ax in enumerate(axes):
            base = np.zeros(len(edges) - 1)
            layers = [("delivered", c["delivered"][i], DELIVERED_STYLE)]
            layers += [
                (f"dropped: {r}", c["dropped"][r][i], REASON_STYLES.get(r, OTHER_REASON))
                for r in reasons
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
                c["sent"][i],
                edges,
                color="black",
                lw=1.4,
                ls="-",
                label="messages sent" if i == 0 else None,
                zorder=3,
            )
            ax.set_ylabel(f"agent {i}\nper {bin_s:g} s")
            ax.grid(True, axis="y", alpha=0.3)
            ax.set_xlim(0, edges[-1])
            top = 1.18 * max(float(base.max()), float(c["sent"][i].max()), 1.0)
            ax.set_ylim(0, top)
            for a, b in spans:  # a strip along the top: the team's radio graph was split
                ax.axvspan(a, b, ymin=0.9, ymax=1.0, color=DISCONNECTED, lw=0, zorder=1)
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
