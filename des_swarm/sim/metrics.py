"""What a run measures: the team's coverage over time, safety margins, traffic.

The communication metrics (connectivity, age of information, map lag,
redundant sensing) are computed by :mod:`des_swarm.sim.comm_metrics` in the same
samples.

The recorder samples in the RECORD phase, first in each instant, so a sample
at t sees the state at t. Safety extremes are updated after every physics
step. It emits plain records (dicts); pandas lives at the edge
(:mod:`des_swarm.results.output`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from ..clock import RECORD, at_phase, seconds, ticks, until_next
from ..model import kernels
from ..model.infomap import TILE, rank
from . import comm_metrics

if TYPE_CHECKING:
    import simpy

    from ..comm.radio import Channel
    from ..config import Config
    from ..model.sensing import Sensors
    from ..model.world import World
    from .agent import Agent
    from .state import TeamState

COVERAGE_LEVELS = (50, 90, 95, 99, 100)


class Recorder:
    """Samples the run every ``metrics.period`` and keeps the safety extremes every step.

    Its event :attr:`full` succeeds at the first sample with full identification
    when ``sim.stop_at_full`` is set: the run waits on it.
    """

    def __init__(
        self,
        env: simpy.Environment,
        cfg: Config,
        world: World,
        state: TeamState,
        agents: list[Agent],
        sensors: Sensors,
        channel: Channel,
    ):
        self.env = env
        self.cfg = cfg
        self.world = world
        self.state = state
        self.agents = agents
        self.sensors = sensors
        self.channel = channel
        self.full = env.event()
        self.rows: list[dict[str, Any]] = []
        self.track_t: list[float] = []
        self.track_p: list[np.ndarray] = []
        self.team = np.zeros(world.grid.shape, dtype=np.int8)
        """The team's map: the join of the agents' maps, brought up to date at each sample."""
        n = len(agents)
        self._known = np.zeros(n, dtype=np.int64)  # known cells of each agent's map
        tiles = agents[0].map.tile_change.shape if n else (0, 0)
        self._tile_known = np.zeros((n, *tiles), dtype=np.int64)  # ... per map tile
        self._absorbed = np.full(n, -1, dtype=np.int64)  # map change count last absorbed
        free = world.truth == 1
        self._free = free
        self._n_free = int(free.sum())
        self.min_agent_distance = np.inf
        self.min_obstacle_distance = np.inf
        self.max_outside = 0.0  # farthest any agent got outside the area (m)
        self.distance = np.zeros(state.n)
        self.full_at: float | None = None
        self.snapshots: dict[float, np.ndarray] = {}  # time -> team map, for snapshots.png
        self._snap_ticks = sorted(ticks(t) for t in cfg.metrics.snapshots)
        self._reporters: dict[str, Callable[[], Any]] = {}
        env.process(self.sample())

    def add_reporter(self, name: str, fn: Callable[[], Any]) -> None:
        """Sample ``fn()`` into column ``name`` of every time-series row (a custom quantity)."""
        if not isinstance(name, str) or not name:
            raise ValueError(f"reporter name {name!r} is not allowed; allowed: a non-empty string")
        if not callable(fn):
            raise ValueError(f"reporter {name!r} = {fn!r} is not callable; allowed: fn(sim)")
        self._reporters[name] = fn

    def coverage(self) -> tuple[float, float]:
        """(coverage, accessible coverage) of the team's joined map."""
        known = self.team != 0
        return float(known.mean()), float((known & self._free).sum()) / max(self._n_free, 1)

    def sample(self):
        """SimPy process: one time-series row per period."""
        env, agents = self.env, self.agents
        period = ticks(self.cfg.metrics.period)
        yield at_phase(env, RECORD)
        size = self.team.size
        while True:
            self._absorb()
            cov, acc = self.coverage()
            t = seconds(env.now)
            ch = self.channel
            row = {
                "t": t,
                "coverage": cov,
                "accessible_coverage": acc,
                "occupied_cells": int(np.count_nonzero(self.team == -1)),
                "messages_sent": ch.sent,
                "messages_delivered": ch.delivered,
                "messages_dropped": ch.dropped,
                "bytes_sent": ch.bytes_sent,
                "min_agent_distance": self.min_agent_distance,
                "min_obstacle_distance": self.min_obstacle_distance,
            }
            for k, a in enumerate(agents):
                row[f"coverage_{a.i}"] = int(self._known[k]) / size
            lag = float(np.count_nonzero(self.team)) - float(self._known.mean())
            age, pairs = ch.info_age(t)
            row |= comm_metrics.row(
                comm_metrics.components(len(agents), *ch.link_pairs()), age, pairs, lag
            )
            for name, fn in self._reporters.items():
                if name in row:
                    raise ValueError(f"reporter {name!r} clashes with a time-series column")
                row[name] = fn()
            self.rows.append(row)
            while self._snap_ticks and self._snap_ticks[0] <= env.now:
                self.snapshots[seconds(self._snap_ticks.pop(0))] = self.team.copy()
            self.track_t.append(t)
            self.track_p.append(self.state.p.copy())
            if cov >= 1.0 and self.full_at is None:
                self.full_at = t
                if self.cfg.sim.stop_at_full:
                    self.full.succeed()
            yield until_next(env, period, RECORD)

    def _absorb(self) -> None:
        """Join into :attr:`team` the tiles each agent's map changed since the last sample.

        Maps only grow, so the team map stays the join of all maps
        (``infomap.join_all``) while only changed tiles are read; the agents'
        known-cell counts are kept per tile the same way.
        """
        team = rank(self.team)
        absorbed, known, tile_known = self._absorbed, self._known, self._tile_known
        for k, a in enumerate(self.agents):
            mp = a.map
            if mp.changes != absorbed[k]:
                known[k] = kernels.absorb(
                    rank(mp.m), mp.tile_change, absorbed[k], TILE, team, tile_known[k]
                )
                absorbed[k] = mp.changes

    def after_step(self, step: np.ndarray) -> None:
        """Update the safety extremes after a physics step (called every dt)."""
        s = self.sensors
        self.min_agent_distance = min(self.min_agent_distance, s.min_agent_distance())
        self.min_obstacle_distance = min(self.min_obstacle_distance, s.min_obstacle_distance())
        out = kernels.travel(self.state.p, step, self.world.bounds, self.distance)
        self.max_outside = max(self.max_outside, out)

    def comm_summary(self) -> dict[str, Any]:
        """The run's communication metrics (:func:`des_swarm.sim.comm_metrics.summarise`)."""
        agents = self.agents
        return comm_metrics.summarise(
            self.rows,
            sum(a.sensed_cells for a in agents),
            sum(a.redundant_cells for a in agents),
        )

    def time_to(self, level: int) -> float | None:
        """First sampled time at which coverage reached ``level`` percent, or ``None``."""
        for row in self.rows:
            if row["coverage"] >= level / 100 - (1e-12 if level < 100 else 0.0):
                return row["t"]
        return None
