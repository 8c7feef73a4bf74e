"""Figures in the style of the paper's Figs. 6-7 (matplotlib, headless).

Colours follow the paper: identified cells yellow, unidentified blue,
occupied grey; they stay distinct in greyscale (light, dark, mid).
"""

from __future__ import annotations

from typing import IO

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402
from matplotlib.patches import Circle as CirclePatch  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402
from matplotlib.patches import Polygon as PolygonPatch  # noqa: E402

from .config import Config  # noqa: E402

# Map values -1, 0, 1 -> occupied (grey), unidentified (blue), identified (yellow).
MAP_CMAP = ListedColormap(["#8c8c8c", "#1f3b73", "#f2d94e"])
AGENT_COLOURS = plt.get_cmap("tab10").colors
CELL_HANDLES = [
    Patch(fc="#f2d94e", ec="black", lw=0.5, label="identified"),
    Patch(fc="#1f3b73", ec="black", lw=0.5, label="unidentified"),
    Patch(fc="#8c8c8c", ec="black", lw=0.5, label="occupied"),
]


def draw_map(ax, m: np.ndarray, cfg: Config) -> None:
    """Draw an information map (values -1, 0, 1) on the EA's coordinates."""
    (x0, x1), (y0, y1) = cfg.world.x_range, cfg.world.y_range
    ax.imshow(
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


def draw_agents(ax, track_p: np.ndarray, upto: int | None = None, size: float = 2.5) -> None:
    """Trajectories and agents as oriented triangles (the paper's white triangles)."""
    upto = len(track_p) if upto is None else upto
    for i in range(track_p.shape[1]):
        path = track_p[:upto, i]
        colour = AGENT_COLOURS[i % len(AGENT_COLOURS)]
        ax.plot(path[:, 0], path[:, 1], color=colour, lw=1.0, label=f"agent {i}")
        heading = path[-1] - path[-2] if len(path) > 1 else np.array([1.0, 0.0])
        angle = np.arctan2(heading[1], heading[0])
        tri = np.array([[1.0, 0.0], [-0.6, 0.55], [-0.6, -0.55]]) * size
        rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
        ax.add_patch(
            PolygonPatch(path[-1] + tri @ rot.T, closed=True, fc="white", ec="black", lw=0.6)
        )


def snapshot_times(maps: dict[str, np.ndarray]) -> list[float]:
    """Times of the team-map snapshots stored in a run's maps (keys ``team_t<seconds>``)."""
    return sorted(float(k[len("team_t") :]) for k in maps if k.startswith("team_t"))


def plot_snapshots(result, file: IO[bytes] | str) -> None:
    """snapshots.png: the team map and tracks at chosen times (the paper's Fig. 7)."""
    cfg = result.config
    times = snapshot_times(result.maps)
    fig, axes = plt.subplots(1, len(times), figsize=(4.2 * len(times), 4.6), dpi=110, squeeze=False)
    for ax, t in zip(axes[0], times, strict=True):
        draw_map(ax, result.maps[f"team_t{t:g}"], cfg)
        upto = int(np.searchsorted(result.track_t, t, side="right"))
        if upto:
            draw_agents(ax, result.track_p, upto=upto)
        ax.set_title(f"t = {t:g} s", fontsize=11)
    fig.legend(handles=CELL_HANDLES, loc="lower center", ncol=3, fontsize=9)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    fig.savefig(file, format="png")
    plt.close(fig)


def plot_map(result, file: IO[bytes] | str) -> None:
    """map.png: the team's merged final map with tracks (Fig. 6 style), and each agent's map."""
    cfg = result.config
    n = result.track_p.shape[1]
    cols = 2 if n > 1 else 1
    rows = max(2, -(-n // cols))
    fig = plt.figure(figsize=(7.5 + 2.2 * cols, 6.5), dpi=110)
    grid = fig.add_gridspec(rows, 2 + cols, width_ratios=[1.7, 1.7] + [1] * cols)
    ax = fig.add_subplot(grid[:, :2])
    draw_map(ax, result.maps["team"], cfg)
    draw_agents(ax, result.track_p)
    s = result.summary
    ax.set_title(
        f"team map at t = {s['sim_time']:.1f} s: coverage {100 * s['coverage']:.1f} %", fontsize=11
    )
    ax.legend(loc="lower left", fontsize=8, framealpha=0.8)
    for i in range(n):
        sub = fig.add_subplot(grid[i // cols, 2 + i % cols])
        draw_map(sub, result.maps[f"agent_{i}"], cfg)
        sub.set_title(f"M_{i} (agent {i})", fontsize=9)
        sub.tick_params(labelsize=6)
        sub.set_xlabel("")
        sub.set_ylabel("")
    fig.legend(handles=CELL_HANDLES, loc="lower right", ncol=3, fontsize=9)
    fig.savefig(file, format="png", bbox_inches="tight")
    plt.close(fig)
