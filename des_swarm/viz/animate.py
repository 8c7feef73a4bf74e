"""A replay of a run from its output directory: ``des-swarm animate DIR --out FILE.gif``.

Each frame shows the run at one instant: the team map filling in, the
agents as oriented white triangles with their trails, the radio links
(pairs within ``radio.range``, in line of sight with ``radio.line_of_sight``,
both radios on), the messages of the frame's time window (a delivery: a
green line sender -> receiver and a green ring on the receiver, thicker for
map and shape messages than for beacons; a drop: a red dashed line and a
red cross, on the sender for drops at the transmitter), each agent's
navigation mode and its latest circumnavigation or recognition event as a
label, a star where an obstacle was recognised, and a clock.

Two sources, in this order:

* ``replay.npz`` (recorded by :mod:`des_swarm.sim.replay`, read by
  :mod:`des_swarm.results.replay`): the team map at every sample, positions,
  velocities (headings) and navigation modes.
* otherwise ``maps.npz`` and ``tracks.csv``: positions every
  ``metrics.period``, headings from consecutive positions, modes from
  ``events.csv``, and the team map only at the snapshot times and at the end
  (the caption says so).

Frame k shows time ``min(k * speed / fps, t_end)``, and a last frame shows
``t_end``: a 120 s mission at 6 x and 15 fps is 301 frames, 20 s of video.
Frames are rendered by updating artists (``set_data``, ``set_offsets``,
``set_segments``), never by redrawing the axes. GIFs are written with a
:class:`~matplotlib.animation.PillowWriter` that keeps each frame as a
palette image (1 byte per pixel, not 3); MP4 needs ffmpeg on the PATH.
"""

from __future__ import annotations

import math
import os
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np
import pandas as pd
from matplotlib import animation, patheffects
from matplotlib.collections import LineCollection
from matplotlib.lines import Line2D
from matplotlib.patches import Polygon as PolygonPatch
from PIL import Image

from ..clock import ticks
from ..comm.radio import link_pairs
from ..results import replay as replay_mod
from ..results.reader import RunData, load_run
from ..results.records import EVENT_COLUMNS
from .plotting import (
    CELL_HANDLES,
    HALO,
    agent_style,
    draw_map,
    headings,
    new_figure,
    snapshot_times,
    triangle,
)

GREEN = "#009E73"
RED = "#D62728"
LINK = "white"
LINK_HALO = [patheffects.Stroke(linewidth=2.6, foreground="#222222"), patheffects.Normal()]
AT_SENDER = {"queue", "blackout", "radio_failed"}
OUT_OF_RANGE = "out_of_range"
CROSS_OFFSET = np.array([2.2, -2.2])
"""A drop's cross sits beside the agent (m), so the triangle stays visible."""
"""Drop reasons decided at the transmitter: marked on the sender."""
EVENT_TEXT = {
    "circumnavigation_start": "circumnavigation starts",
    "circumnavigation_leave": "leaves the obstacle",
    "circumnavigation_reverse": "reverses its sense",
    "irregular": "irregular: not recognised",
    "shape_received": "shape received",
}
"""Event labels; follow and round show as the agent's mode instead."""
EVENT_MODE = {
    "circumnavigation_start": "follow",
    "circumnavigation_follow": "follow",
    "circumnavigation_round": "round",
    "circumnavigation_leave": "track",
}


@dataclass(frozen=True)
class AnimationInfo:
    """What :func:`animate` wrote."""

    path: Path
    frames: int
    fps: int
    speed: float
    t_end: float
    source: str
    render_seconds: float


class Timeline:
    """The run's state at any time: positions, headings, modes and the team map's frames.

    Args:
        run: The run's data (:func:`des_swarm.results.reader.load_run`).
        replay: The arrays of ``replay.npz``, or ``None`` to use the tracks and snapshots.
    """

    def __init__(self, run: RunData, replay: dict[str, np.ndarray] | None = None):
        self.n = run.n
        if replay is not None:
            self.t = replay["t"].astype(float)
            self.p = replay["p"].astype(float)
            v = replay["v"].astype(float)
            self.h = np.where(np.hypot(v[..., :1], v[..., 1:]) > 1e-9, v, headings(self.p))
            names = [str(m) for m in replay["modes"]]
            self.modes = np.array(names, dtype=object)[replay["mode"]]
            self.map_t = self.t
            self.offsets, self.index = replay["offsets"], replay["index"]
            self.value, self.shape = replay["value"], tuple(int(s) for s in replay["shape"])
            self.source = "replay.npz"
            self.caption = f"state every {float(replay['period']):g} s from replay.npz"
        else:
            self.t, self.p = run.track_t, run.track_p
            self.h = headings(self.p)
            self.modes = _modes_from_events(run.events, self.t, self.n)
            self._maps_from_snapshots(run)
            self.source = "tracks.csv + maps.npz"
            shown = ", ".join(f"{t:g}" for t in snapshot_times(run.maps))
            self.caption = (
                "no replay.npz: positions from tracks.csv; team map only at "
                + (f"the snapshots ({shown} s) and " if shown else "")
                + "the end"
            )
        self.t_end = float(max(self.t[-1] if len(self.t) else 0.0, run.summary.get("sim_time", 0)))

    def _maps_from_snapshots(self, run: RunData) -> None:
        times = snapshot_times(run.maps)
        frames = [run.maps[f"team_t{t:g}"] for t in times] + [run.maps["team"]]
        times.append(float(run.summary.get("sim_time") or (run.track_t[-1])))
        self.map_t = np.array(times)
        self.offsets, self.index, self.value = replay_mod.changes(frames)
        self.shape = frames[-1].shape

    def _at(self, t: float) -> tuple[int, float]:
        """Sample index k and fraction f such that t lies between t[k] and t[k + 1]."""
        k = int(np.searchsorted(self.t, t, side="right")) - 1
        k = min(max(k, 0), len(self.t) - 1)
        if k + 1 < len(self.t) and self.t[k + 1] > self.t[k]:
            return k, float(np.clip((t - self.t[k]) / (self.t[k + 1] - self.t[k]), 0.0, 1.0))
        return k, 0.0

    def position(self, t: float) -> np.ndarray:
        """Positions (n, 2) at t, linear between samples."""
        k, f = self._at(t)
        return self.p[k] if f == 0.0 else (1 - f) * self.p[k] + f * self.p[k + 1]

    def heading(self, t: float) -> np.ndarray:
        """Directions of motion (n, 2) at t."""
        k, f = self._at(t)
        return self.h[k] if f == 0.0 else (1 - f) * self.h[k] + f * self.h[k + 1]

    def trail(self, t: float) -> tuple[int, np.ndarray]:
        """Number of samples at or before t, and the position at t."""
        k, _ = self._at(t)
        return k + 1, self.position(t)

    def mode(self, t: float) -> np.ndarray:
        """Navigation mode of each agent at t (the latest sample's)."""
        return self.modes[self._at(t)[0]]


def _modes_from_events(events: pd.DataFrame, t: np.ndarray, n: int) -> np.ndarray:
    """Modes (T, n) from the circumnavigation events: start/follow, round, leave."""
    modes = np.full((len(t), n), "track", dtype=object)
    if events is None or not len(events):
        return modes
    ev = events[events["kind"].isin(EVENT_MODE)].sort_values("t", kind="stable")
    for i in range(n):
        mine = ev[ev["agent"] == i]
        if not len(mine):
            continue
        k = np.searchsorted(mine["t"].to_numpy(float), t, side="right") - 1
        names = np.array([EVENT_MODE[x] for x in mine["kind"]], dtype=object)
        modes[:, i] = np.where(k >= 0, names[np.maximum(k, 0)], "track")
    return modes


class _PaletteGifWriter(animation.PillowWriter):
    """PillowWriter that takes the frame :meth:`_Scene.render` drew, as a palette image.

    matplotlib's PillowWriter redraws the whole figure (``savefig``) for each
    frame and keeps it as RGB; this one copies the canvas the scene has just
    blitted and keeps it quantised to 256 colours (1 byte a pixel), so a
    300-frame GIF holds about 140 MB, not 400 MB, until it is written.
    """

    def grab_frame(self, **savefig_kwargs):
        """Keep the canvas as it is now."""
        rgba = np.asarray(self.fig.canvas.buffer_rgba())
        im = Image.fromarray(rgba[..., :3].copy(), "RGB")
        self._frames.append(im.quantize(256, method=Image.Quantize.FASTOCTREE))

    def finish(self):
        """Write the GIF, handing Pillow each frame once (it keeps its own copy)."""
        frames, self._frames = self._frames, []

        def rest():
            for k in range(1, len(frames)):
                im, frames[k] = frames[k], None
                yield im

        frames[0].save(
            self.outfile,
            save_all=True,
            append_images=rest(),
            duration=gif_durations(len(frames), self.fps),
            loop=0,
        )


def gif_durations(frames: int, fps: float) -> list[int]:
    """Frame delays (ms) in GIF's 10 ms steps whose running total tracks ``k * 1000 / fps``.

    GIF stores delays in hundredths of a second, so 15 fps (66.7 ms) as one
    rounded delay would play 10 % fast; alternating 70, 70, 60 ms keeps time.
    """
    ends = np.round(np.arange(frames + 1) * 100.0 / fps) * 10
    return np.diff(ends).astype(int).tolist()


class _CanvasFFMpegWriter(animation.FFMpegWriter):
    """FFMpegWriter that pipes the canvas the scene has just blitted (no ``savefig``)."""

    def grab_frame(self, **savefig_kwargs):
        """Send the canvas as it is now (raw RGBA, the writer's frame format)."""
        self._proc.stdin.write(bytes(self.fig.canvas.buffer_rgba()))


def frame_times(t_end: float, fps: int, speed: float) -> np.ndarray:
    """Simulated time of each frame: every ``speed / fps`` s from 0, and ``t_end`` last."""
    step = speed / fps
    k = int(np.floor(t_end / step + 1e-9))
    times = np.arange(k + 1) * step
    if t_end - times[-1] > 1e-9:
        times = np.append(times, t_end)
    return times


def _writer(out: Path, fps: int) -> animation.AbstractMovieWriter:
    suffix = out.suffix.lower()
    if suffix == ".gif":
        return _PaletteGifWriter(fps=fps)
    if suffix == ".mp4":
        if not animation.writers.is_available("ffmpeg"):
            raise ValueError(
                f"--out {out} needs ffmpeg to write MP4, and ffmpeg is not on the PATH; "
                "allowed: a .gif file name, or install ffmpeg"
            )
        return _CanvasFFMpegWriter(fps=fps, codec="h264")
    raise ValueError(f"--out {out}: unknown video format {suffix!r}; allowed: .gif, .mp4")


class _Scene:
    """The figure and the artists each frame updates."""

    def __init__(self, run: RunData, tl: Timeline, speed: float, dpi: int):
        self.run, self.tl, self.cfg = run, tl, run.config
        n = tl.n
        self.fig = new_figure(6.4, 7.2, dpi=dpi)
        ax = self.fig.add_axes((0.11, 0.2, 0.86, 0.72))
        self.ax = ax
        self.cursor = replay_mod.MapCursor(tl.map_t, tl.shape, tl.offsets, tl.index, tl.value)
        self.image = draw_map(ax, self.cursor.map, self.cfg)
        self.obstacles = list(ax.patches)  # outlines drawn by draw_map, on top of the map
        self.fig.text(
            0.97,
            0.935,
            f"{n} agents, r_c = {self.cfg.radio.range:g} m\nreplay at {speed:g} x",
            ha="right",
            va="bottom",
            fontsize=9,
        )
        self.links = LineCollection(
            [], colors=LINK, linewidths=1.0, linestyles=(0, (4, 3)), zorder=3
        )
        self.links.set_path_effects(LINK_HALO)
        self.delivered = LineCollection([], colors=GREEN, zorder=4)
        self.delivered.set_path_effects(HALO)
        self.dropped = LineCollection([], colors=RED, linewidths=1.6, linestyles="--", zorder=4)
        for c in (self.links, self.delivered, self.dropped):
            ax.add_collection(c)
        self.trails = []
        self.triangles = []
        self.labels = []
        for i in range(n):
            st = agent_style(i)
            (line,) = ax.plot([], [], color=st["color"], ls=st["linestyle"], lw=1.3, zorder=5)
            line.set_path_effects(HALO)
            self.trails.append(line)
            tri = PolygonPatch(np.zeros((3, 2)), closed=True, fc="white", ec="black", lw=0.8)
            tri.set_zorder(7)
            ax.add_patch(tri)
            self.triangles.append(tri)
            label = ax.text(0, 0, "", fontsize=8, zorder=8, clip_on=True, va="bottom")
            label.set_bbox({"fc": "white", "ec": st["color"], "lw": 1.0, "pad": 1.2, "alpha": 0.85})
            self.labels.append(label)
        empty = np.zeros((0, 2))
        self.rings = ax.scatter(
            empty[:, 0], empty[:, 1], s=260, facecolors="none", edgecolors=GREEN, linewidths=2.4
        )
        self.rings.set_zorder(6)
        self.crosses = ax.scatter(
            empty[:, 0], empty[:, 1], s=90, marker="x", color=RED, linewidths=2.2
        )
        self.crosses.set_zorder(8)
        self.stars = ax.scatter(
            empty[:, 0], empty[:, 1], s=170, marker="*", c="#CC79A7", edgecolors="black"
        )
        self.stars.set_zorder(6)
        self.clock = self.fig.text(
            0.11, 0.935, "", va="bottom", ha="left", fontsize=12, family="monospace", zorder=9
        )
        self.traffic = self.fig.text(0.5, 0.115, "", ha="center", fontsize=9)
        self.fig.text(0.5, 0.015, tl.caption, ha="center", fontsize=8, style="italic")
        handles = [
            *CELL_HANDLES,
            Line2D([], [], marker=(3, 0, -90), ls="none", mfc="white", mec="black", ms=9),
            Line2D([], [], color="#222222", lw=1.0, ls=(0, (4, 3)), label="radio link"),
            Line2D([], [], color=GREEN, lw=2.4, marker="o", mfc="none", label="delivered"),
            Line2D([], [], color=RED, lw=1.6, ls="--", marker="x", label="dropped"),
            Line2D([], [], ls="none", marker="*", ms=11, mfc="#CC79A7", mec="black"),
        ]
        handles[3].set_label("agent")
        handles[-1].set_label("recognised")
        self.fig.legend(
            handles=handles, loc="lower center", ncol=4, fontsize=8, bbox_to_anchor=(0.5, 0.03)
        )
        self._prepare_radio()
        self._prepare_events()
        ts = run.timeseries
        self._cov_t = ts["t"].to_numpy(float) if len(ts) else np.zeros(1)
        self._cov = ts["coverage"].to_numpy(float) if len(ts) else np.zeros(1)
        self._last_heading = np.tile([1.0, 0.0], (n, 1))
        x0, x1 = self.cfg.world.x_range
        self._label_flip = x1 - 0.25 * (x1 - x0)
        self._animate()

    def _prepare_radio(self) -> None:
        from ..comm.faults import Faults
        from ..model.world import World

        cfg = self.cfg
        self.r_c = cfg.radio.range if cfg.radio.enabled else 0.0
        self.world = World(cfg.world) if cfg.radio.line_of_sight else None
        self.faults = Faults(cfg.faults, self.tl.n)
        m = self.run.messages
        if len(m):
            m = m.sort_values("t_end", kind="stable")
        self.msg_t = m["t_end"].to_numpy(float) if len(m) else np.zeros(0)
        self.msg = m

    def _prepare_events(self) -> None:
        ev = self.run.events
        if ev is None or not len(ev):
            ev = pd.DataFrame(columns=list(EVENT_COLUMNS))
        self.events = ev.sort_values("t", kind="stable")
        rec = self.events[self.events["kind"] == "recognised"]
        self.rec_t = rec["t"].to_numpy(float)
        self.rec_p = np.array(
            [self.tl.position(t)[int(a)] for t, a in zip(rec["t"], rec["agent"], strict=True)]
        ).reshape(-1, 2)

    def _animate(self) -> None:
        """Mark what changes from frame to frame; the rest is drawn once, as the background."""
        ax = self.ax
        dynamic = [self.image, *self.obstacles, *ax.spines.values(), self.links]
        dynamic += [self.delivered, self.dropped, *self.trails, self.rings, self.crosses]
        dynamic += [self.stars, *self.triangles, *self.labels, self.clock]
        self._dynamic = sorted(dynamic, key=lambda a: a.get_zorder())  # stable: draw order
        for a in [*self._dynamic, self.traffic]:
            a.set_animated(True)
        self._background = None

    def render(self) -> None:
        """Draw the frame: restore the static background, then draw the changing artists."""
        canvas = self.fig.canvas
        if self._background is None:
            canvas.draw()  # animated artists are left out of it
            self._background = canvas.copy_from_bbox(self.fig.bbox)
        else:
            canvas.restore_region(self._background)
        for a in self._dynamic:
            self.ax.draw_artist(a)
        self.fig.draw_artist(self.traffic)

    def links_at(self, t: float, p: np.ndarray) -> np.ndarray:
        """Pairs (i, j), i < j, that can hear each other at t (:func:`link_pairs`)."""
        up = self.faults.radios_up(ticks(t))
        i, j = link_pairs(p, self.r_c, up, self.world)
        return np.stack([i, j], axis=1)

    def update(self, t: float, t_prev: float, hold: float) -> None:
        """Move every artist to time t; the message window is (t_prev, t]."""
        tl = self.tl
        if self.cursor.advance(t):
            self.image.set_data(self.cursor.map)
        count, p = tl.trail(t)
        h = tl.heading(t)
        moving = np.hypot(h[:, 0], h[:, 1]) > 1e-9
        self._last_heading[moving] = h[moving]
        modes = tl.mode(t)
        recent = self.events[(self.events["t"] > t - hold) & (self.events["t"] <= t)]
        latest = recent.groupby("agent").tail(1).set_index("agent") if len(recent) else None
        for i in range(tl.n):
            self.trails[i].set_data(
                np.append(tl.p[:count, i, 0], p[i, 0]), np.append(tl.p[:count, i, 1], p[i, 1])
            )
            self.triangles[i].set_xy(triangle(p[i], self._last_heading[i], 2.6))
            circum = modes[i] in ("follow", "round")
            self.triangles[i].set_facecolor(agent_style(i)["color"] if circum else "white")
            text = f"{i}" + (f": {modes[i]}" if circum else "")
            if latest is not None and i in latest.index:
                note = _event_text(latest.loc[i])
                text += f"\n{note}" if note else ""
            self.labels[i].set_text(text)
            right = p[i, 0] > self._label_flip  # near the right edge: label on the left
            self.labels[i].set_horizontalalignment("right" if right else "left")
            self.labels[i].set_position((p[i, 0] + (-2.2 if right else 2.2), p[i, 1] + 1.6))
        pairs = self.links_at(t, p)
        self.links.set_segments([p[[a, b]] for a, b in pairs])
        self._messages(t, t_prev, p)
        self.stars.set_offsets(self.rec_p[: int(np.searchsorted(self.rec_t, t, side="right"))])
        cov = 100 * float(np.interp(t, self._cov_t, self._cov))
        self.clock.set_text(f"t = {t:5.1f} s  coverage {cov:5.1f} %")

    def _messages(self, t: float, t_prev: float, p: np.ndarray) -> None:
        lo = int(np.searchsorted(self.msg_t, t_prev, side="right"))
        hi = int(np.searchsorted(self.msg_t, t, side="right"))
        win = self.msg.iloc[lo:hi]
        n = len(p)
        if not len(win):
            self.delivered.set_segments([])
            self.dropped.set_segments([])
            self.rings.set_offsets(np.zeros((0, 2)))
            self.crosses.set_offsets(np.zeros((0, 2)))
            self.traffic.set_text(f"{_window(t_prev, t)}: no receptions")
            return
        sender = win["sender"].to_numpy(int) % n
        receiver = win["receiver"].to_numpy(int) % n
        ok = (win["outcome"] == "delivered").to_numpy()
        heavy = (win["kind"] != "beacon").to_numpy()
        # One line per unordered pair: the widest delivery (map and shape messages wider).
        width: dict[tuple[int, int], float] = {}
        for s, r, big in zip(sender[ok], receiver[ok], heavy[ok], strict=True):
            key = (min(s, r), max(s, r))
            width[key] = max(width.get(key, 0.0), 3.4 if big else 1.6)
        self.delivered.set_segments([p[list(k)] for k in width])
        self.delivered.set_linewidths(list(width.values()) or [1.6])
        self.rings.set_offsets(p[np.unique(receiver[ok])].reshape(-1, 2))
        reasons = win["reason"].astype(str).to_numpy()[~ok]
        at_sender = np.isin(reasons, list(AT_SENDER))
        ds, dr = sender[~ok], receiver[~ok]
        # Out of range is expected for broadcasts: a faint dotted line; other drops bold dashed.
        far: dict[tuple[int, int], bool] = {}
        for s, r, reason in zip(ds[~at_sender], dr[~at_sender], reasons[~at_sender], strict=True):
            key = (min(s, r), max(s, r))
            far[key] = far.get(key, True) and reason == OUT_OF_RANGE
        self.dropped.set_segments([p[list(k)] for k in far])
        self.dropped.set_linewidths([0.9 if f else 2.0 for f in far.values()] or [2.0])
        self.dropped.set_linestyles([(0, (1, 2)) if f else (0, (4, 2)) for f in far.values()])
        where = np.unique(np.concatenate([ds[at_sender], dr[~at_sender]])).astype(int)
        self.crosses.set_offsets(p[where].reshape(-1, 2) + CROSS_OFFSET)
        text = f"{_window(t_prev, t)}: {int(ok.sum())} delivered"
        if (~ok).any():
            counts = pd.Series(reasons).value_counts()
            text += f", {int((~ok).sum())} dropped (" + ", ".join(
                f"{k} {v}" for k, v in counts.items()
            )
            text += ")"
        self.traffic.set_text(text)


def _window(t_prev: float, t: float) -> str:
    return f"radio at {t:.1f} s" if t_prev < 0 else f"radio, {t_prev:.1f}-{t:.1f} s"


def _event_text(e: pd.Series) -> str:
    kind = str(e["kind"])
    if kind == "recognised":
        return f"recognised {str(e['detail']).split(' ')[0] or 'obstacle'}!"
    if kind == "shape_received" and str(e["detail"]):
        return f"shape received {e['detail']}"
    return EVENT_TEXT.get(kind, "")


MAX_FRAMES = 10_000
"""Most frames one video may have (11 min at 15 fps); --speed must be high enough."""
MAX_FPS = 120
DPI_RANGE = (10, 400)
"""Frame resolution bounds (10: 64 x 72 px; 400: 2560 x 2880 px, ~30 MB per frame)."""


def check_options(fps: Any, speed: Any, dpi: Any) -> None:
    """Refuse --fps, --speed and --dpi outside what can be rendered, before loading anything."""
    if isinstance(fps, bool) or not (isinstance(fps, int) and 0 < fps <= MAX_FPS):
        raise ValueError(f"--fps {fps} is not allowed; allowed: a whole number in [1, {MAX_FPS}]")
    if isinstance(speed, bool) or not (
        isinstance(speed, int | float) and math.isfinite(speed) and speed > 0
    ):
        raise ValueError(f"--speed {speed} is not allowed; allowed: a finite number > 0")
    lo, hi = DPI_RANGE
    if isinstance(dpi, bool) or not (isinstance(dpi, int) and lo <= dpi <= hi):
        raise ValueError(f"--dpi {dpi} is not allowed; allowed: a whole number in [{lo}, {hi}]")


def _progress(times: np.ndarray, show: bool, stream: IO[str] | None = None) -> Iterator[float]:
    """The frame times, with progress on stderr: a tqdm bar on a terminal, else plain lines.

    A log (stderr not a TTY) gets one line per tenth of the frames, e.g.
    ``frames 31/301 (10 %)``, instead of carriage-return bar updates.
    """
    stream = sys.stderr if stream is None else stream
    if not show:
        yield from times
        return
    if stream.isatty():
        from tqdm import tqdm

        yield from tqdm(times, desc="frames", unit="frame", leave=False, file=stream)
        return
    total = len(times)
    marks = {max(1, round(total * k / 10)) for k in range(1, 11)}
    for k, t in enumerate(times, start=1):
        yield t
        if k in marks:
            stream.write(f"frames {k}/{total} ({100 * k // total} %)\n")
            stream.flush()


def animate(
    run_dir: str | Path,
    out: str | Path,
    fps: int = 15,
    speed: float = 6.0,
    dpi: int = 100,
    progress: bool = True,
) -> AnimationInfo:
    """Render a run's replay to ``out`` (``.gif``, or ``.mp4`` with ffmpeg).

    Args:
        run_dir: The run's output directory (``des-swarm run --out DIR``).
        out: The video file.
        fps: Frames per second of the video.
        speed: Simulated seconds per second of video.
        dpi: Pixels per inch of the 6.4 x 7.2 in frame (100: 640 x 720 px).
        progress: Show progress on stderr: a tqdm bar on a terminal, plain lines in a log.

    Raises:
        ValueError: Bad arguments, a missing run directory, or MP4 without ffmpeg.
    """
    check_options(fps, speed, dpi)
    out = Path(out)
    writer = _writer(out, fps)
    run = load_run(run_dir)
    path = Path(run_dir) / "replay.npz"
    tl = Timeline(run, replay_mod.load(path) if path.is_file() else None)
    frames = tl.t_end * fps / speed + 2
    if frames > MAX_FRAMES:
        raise ValueError(
            f"--speed {speed:g} would render {frames:.3g} frames for {tl.t_end:g} s simulated at "
            f"{fps} fps; allowed: at most {MAX_FRAMES:,} frames "
            f"(--speed >= {tl.t_end * fps / (MAX_FRAMES - 2):.3g})"
        )
    times = frame_times(tl.t_end, fps, speed)
    scene = _Scene(run, tl, speed, dpi)
    hold = max(1.5, 3 * speed / fps)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.stem}.tmp{out.suffix}")
    start = time.perf_counter()
    try:
        with writer.saving(scene.fig, str(tmp), scene.fig.dpi):
            prev = -1.0
            for t in _progress(times, progress):
                scene.update(float(t), prev, hold)
                scene.render()
                writer.grab_frame()
                prev = float(t)
        os.replace(tmp, out)
    finally:
        if tmp.exists():
            tmp.unlink()
    return AnimationInfo(
        path=out,
        frames=len(times),
        fps=fps,
        speed=speed,
        t_end=tl.t_end,
        source=tl.source,
        render_seconds=time.perf_counter() - start,
    )
