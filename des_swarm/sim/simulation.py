"""One run: the SimPy environment, the world, the team and the physics.

``run(config, seed) -> Result`` is the pure function experiments map over
seeds and parameters; it pickles cleanly and touches no global state.
Randomness: one ``numpy.random.SeedSequence(seed)`` is spawned into a
placement stream and a radio stream (which spawns one stream per
transmitter), so changing the radio never moves the start positions.

Faults (:mod:`des_swarm.comm.faults`): a failed agent's row of the physics is
held at rest; everything else about it (its body, its frozen map) stays.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import simpy

from ..clock import END, PHYSICS, PhasedTimeout, at_phase, seconds, ticks, until_next
from ..comm.faults import Faults
from ..comm.radio import Channel, MessageRecord
from ..config import Config, as_seed
from ..model import kernels
from ..model.control import Gains, control_input
from ..model.measurable import unclosable_inside
from ..model.reachability import reachable_in, undeterminable_inside, unsensable_from
from ..model.sensing import Sensors
from ..model.world import World
from .agent import Agent, EventRecord, TargetRecord
from .comm_metrics import TeamKnowledge
from .metrics import COVERAGE_LEVELS, Recorder
from .replay import ReplayRecorder
from .state import TeamState


@dataclass
class Result:
    """Everything a run produced, as plain records and arrays."""

    config: Config
    summary: dict[str, Any]
    timeseries: list[dict[str, Any]]
    messages: list[MessageRecord]
    targets: list[TargetRecord]
    events: list[EventRecord]
    track_t: np.ndarray  # (T,)
    track_p: np.ndarray  # (T, n, 2)
    maps: dict[str, np.ndarray] = field(default_factory=dict)
    replay: dict[str, np.ndarray] = field(default_factory=dict)


class Simulation:
    """The paper's exploration system as a discrete-event simulation.

    Stepping, for notebooks (times in seconds)::

        sim = Simulation(cfg, seed=3, reporters={"spread": lambda s: s.p.std(axis=0).sum()})
        sim.run_until(10.0)          # every event up to and including t = 10 s
        sim.time, sim.agents[0].map.m, sim.p
        sim.run_until(20.0)
        result = sim.run()           # on to the end: the same result as an uninterrupted run

    Args:
        cfg: The scenario.
        seed: Overrides ``cfg.sim.seed``: any integral number, or a
            ``numpy.random.SeedSequence`` (:func:`des_swarm.config.as_seed`);
            the resolved config records the seed used.
        progress: Print simulated time and coverage to stderr while running.
        reporters: Custom per-step quantities: name -> ``fn(sim)``, called at
            every time-series sample (``metrics.period``, RECORD phase); the
            value goes into that row's column ``name`` (a scalar, so the time
            series stays a table). A reporter reads; it must not change the run.
    """

    def __init__(
        self,
        cfg: Config,
        seed: Any = None,
        progress: bool = False,
        reporters: dict[str, Callable[[Simulation], Any]] | None = None,
    ):
        if seed is not None:
            seed = as_seed(seed)
            if seed != cfg.sim.seed:
                cfg = cfg.replace({"sim.seed": seed})
        self.cfg = cfg
        self.progress = progress
        self.env = simpy.Environment()
        self.world = World(cfg.world)
        placement, radio = np.random.SeedSequence(cfg.sim.seed).spawn(2)
        if cfg.agents.start is not None:
            starts = np.array(cfg.agents.start, dtype=float)
            self.world.check_starts(starts)
        else:
            starts = self.world.place_agents(
                cfg.agents.count,
                np.random.default_rng(placement),
                cfg.agents.start_clearance,
                cfg.agents.start_separation,
            )
        self.state = TeamState(starts)
        self.n = self.state.n
        self.sensors = Sensors(
            self.world, self.state.p, self.state.v, cfg.sensing.r_s, cfg.sensing.neighbour_range
        )
        self.gains = Gains.from_config(cfg.control)
        self.faults = Faults(cfg.faults, self.n)
        self.channel = Channel(
            self.env,
            cfg.radio,
            self.state.p,
            radio,
            log=cfg.metrics.log_messages,
            world=self.world,
            faults=self.faults,
            log_out_of_range=cfg.metrics.log_out_of_range,
            near_index=True,
        )
        self.steps = 0
        self.knowledge = TeamKnowledge(self.world.grid.shape)  # for redundant sensing
        self.agents = [
            Agent(
                self.env,
                i,
                cfg,
                self.world,
                self.sensors,
                self.state,
                self.channel,
                self.knowledge,
            )
            for i in range(self.n)
        ]
        self.recorder = Recorder(
            self.env, cfg, self.world, self.state, self.agents, self.sensors, self.channel
        )
        period = cfg.metrics.replay_period
        self.replay = (
            ReplayRecorder(self.env, self.world, self.state, self.agents, period)
            if period > 0
            else None
        )
        self.env.process(self.physics())
        self.faults.start(self.env, self.fail_agent)
        for name, fn in (reporters or {}).items():
            if not callable(fn):
                raise ValueError(f"reporter {name!r} = {fn!r} is not callable; allowed: fn(sim)")
            self.recorder.add_reporter(name, lambda fn=fn: fn(self))
        self._t_max = PhasedTimeout(self.env, ticks(cfg.sim.t_max), END)
        self._wall = 0.0
        self._progress_started = False

    @property
    def time(self) -> float:
        """Simulated time now (s)."""
        return seconds(self.env.now)

    @property
    def done(self) -> bool:
        """Whether the run has ended (full identification with ``sim.stop_at_full``, or t_max)."""
        return self._t_max.processed or self.recorder.full.processed

    def run_until(self, t: float) -> Simulation:
        """Advance to ``t`` seconds: every event up to and including the RECORD phase at t.

        Stops there as a run ending at t_max does (:mod:`des_swarm.clock`), and
        earlier if the run ends first. Between calls the agents (``agents``,
        each with its map ``agents[i].map.m``), ``state`` (``p``, ``v``,
        targets) and ``recorder.rows`` can be read; the run then goes on as if
        it had never stopped.

        Raises:
            ValueError: ``t`` is before the current time.
        """
        target = ticks(t)
        if target < self.env.now:
            raise ValueError(f"t ({t} s) must not be before the current time ({self.time} s)")
        if self.done:
            return self
        if self.progress and not self._progress_started:
            self._progress_started = True
            self.env.process(self._progress())
        wall = time.perf_counter()
        stop = PhasedTimeout(self.env, target - self.env.now, END)
        # A fresh condition each time: a condition that fired removes its operands' checks.
        self.env.run(until=simpy.AnyOf(self.env, [self.recorder.full, self._t_max, stop]))
        self._wall += time.perf_counter() - wall
        return self

    @property
    def p(self) -> np.ndarray:
        """(n, 2) positions (m): ``state.p``."""
        return self.state.p

    @property
    def v(self) -> np.ndarray:
        """(n, 2) velocities (m/s): ``state.v``."""
        return self.state.v

    def fail_agent(self, i: int) -> None:
        """Agent i fails now: its processes end and the physics holds it at rest."""
        state = self.state
        if state.failed[i]:
            return
        state.failed[i] = True
        state.v[i] = 0.0
        self.agents[i].stop()

    def control_input(self) -> np.ndarray:
        """``u_i = u_alpha + u_beta + u_gamma`` of eq. (6) for every agent, in one array pass.

        Agent i's row uses only what agent i measures: neighbours within
        ``sensing.neighbour_range``, obstacle and wall points within r_s.
        """
        cfg, state = self.cfg, self.state
        return control_input(
            state.p,
            state.v,
            state.ref,
            self.sensors.dist2,
            self.sensors.contact,
            cfg.sensing.neighbour_range,
            cfg.sensing.r_s,
            self.gains,
            state.tangential,
            cfg.circumnavigation.c_n,
        )

    def physics(self):
        """SimPy process: integrate eq. (6) for all agents every dt (semi-implicit Euler).

        One compiled step (:func:`des_swarm.model.kernels.control_step`, the
        arithmetic of :meth:`control_input`) updates v and p in place; a failed
        agent is held at rest (comm/faults.py). Then the sensors measure the new
        positions, and every agent whose nearest obstacle is now within d_tan has
        its controller woken for the next control instant (:meth:`Agent.wake`).
        """
        cfg = self.cfg
        dt = cfg.sim.dt
        period = ticks(dt)
        state, sensors, channel = self.state, self.sensors, self.channel
        c = sensors.contact
        gains = np.array(dataclasses.astuple(self.gains), dtype=float)
        step = np.zeros_like(state.p)
        nb_range, r_s, c_n = cfg.sensing.neighbour_range, cfg.sensing.r_s, cfg.circumnavigation.c_n
        d_tan = cfg.circumnavigation.d_tan if cfg.circumnavigation.enabled else -np.inf
        agents = self.agents
        yield at_phase(self.env, PHYSICS)
        while True:
            kernels.control_step(
                state.p,
                state.v,
                state.ref,
                state.tangential,
                state.failed,
                c.point,
                c.normal,
                c.distance,
                c.mu,
                gains,
                nb_range,
                r_s,
                c_n,
                dt,
                step,
            )
            self.steps += 1
            channel.moved()
            sensors.refresh()
            self.recorder.after_step(step)
            if sensors.min_obstacle < d_tan:
                for i in np.flatnonzero(sensors.nearest_distance < d_tan).tolist():
                    agents[i].wake(now=False)
            yield until_next(self.env, period, PHYSICS)

    def _progress(self):
        start = time.perf_counter()
        last = start
        while True:
            yield self.env.timeout(ticks(1.0))
            now = time.perf_counter()
            if now - last > 0.5:
                last = now
                cov = self.recorder.rows[-1]["coverage"] if self.recorder.rows else 0.0
                sys.stderr.write(
                    f"\r  t = {seconds(self.env.now):7.1f} s   coverage = {100 * cov:6.2f} %"
                )
                sys.stderr.flush()

    def run(self) -> Result:
        """Run (on) until full identification (``sim.stop_at_full``) or ``sim.t_max``."""
        self.run_until(self.cfg.sim.t_max)
        if self.progress:
            sys.stderr.write("\n")
        return self.result()

    def result(self) -> Result:
        """The run's result, once it has ended (:meth:`run`, or :meth:`run_until` to t_max).

        Raises:
            ValueError: The run has not ended yet.
        """
        if not self.done:
            raise ValueError(
                f"the run is at t = {self.time:g} s and has not ended; allowed: after "
                f"run() or run_until({self.cfg.sim.t_max:g})"
            )
        return self._result(self._wall)

    def _result(self, wall: float) -> Result:
        rec = self.recorder
        cov, acc = rec.coverage()
        ch = self.channel
        summary: dict[str, Any] = {
            "seed": self.cfg.sim.seed,
            "n_agents": self.n,
            "sim_time": seconds(self.env.now),
            "wall_time": wall,
            "completed": rec.full_at is not None,
            "coverage": cov,
            "accessible_coverage": acc,
        }
        for level in COVERAGE_LEVELS:
            summary[f"time_to_coverage_{level}"] = rec.time_to(level)
        summary |= {
            "min_agent_distance": _finite(rec.min_agent_distance),
            "min_obstacle_distance": _finite(rec.min_obstacle_distance),
            "max_outside_area": rec.max_outside,
            "distance_travelled": float(rec.distance.sum()),
            "messages_sent": ch.sent,
            "messages_delivered": ch.delivered,
            "messages_dropped": ch.dropped,
            "messages_out_of_range": ch.out_of_range,
            "bytes_sent": ch.bytes_sent,
            "agent_steps": self.steps * self.n,
            "target_changes": sum(len(a.targets) for a in self.agents),
        }
        summary |= self._identification(rec.team)
        summary |= rec.comm_summary()
        summary |= {
            "agents_failed": int(self.state.failed.sum()),
            "radios_failed": self.faults.radios_failed(self.env.now),
        }
        maps = {"team": rec.team, "truth": self.world.truth}
        maps |= {f"agent_{a.i}": a.map.m.copy() for a in self.agents}
        maps |= {f"team_t{t:g}": m for t, m in rec.snapshots.items()}
        return Result(
            config=self.cfg,
            summary=summary,
            timeseries=rec.rows,
            messages=ch.records,
            targets=sorted(
                (r for a in self.agents for r in a.targets), key=lambda r: (r.t, r.agent)
            ),
            events=sorted((e for a in self.agents for e in a.events), key=lambda e: (e.t, e.agent)),
            track_t=np.array(rec.track_t),
            track_p=np.array(rec.track_p).reshape(-1, self.n, 2),
            maps=maps,
            replay=self.replay.arrays() if self.replay is not None else {},
        )

    def _identification(self, team: np.ndarray) -> dict[str, Any]:
        """How well the team identified the obstacles' insides (Sec. 4.3).

        ``unreachable_free_cells``: free cells no agent can sense from anywhere
        its centre can reach, d_o from every obstacle (a notch narrower than
        2 d_o; :mod:`des_swarm.model.reachability`, ground truth, for metrics
        only); ``reachable_coverage``: share of all the other cells the team
        knows. ``undeterminable_inside_cells``: obstacle cells that no agent can
        sense either and that share an unsensed region with unreachable free
        cells (the walls of a deep narrow notch, which nothing sensed locates);
        ``determinable_coverage``: share of the cells neither unreachable free
        nor undeterminable that the team knows, which reaches 1 when it
        identified everything an oracle-free method can.
        ``unclosable_inside_cells``: the other inside cells (not undeterminable;
        the three counts are disjoint) of non-convex polygons that no
        agent can sense and that the measurable boundary (every closest point a
        reachable position gives, with the method's joins) does not enclose
        (:mod:`des_swarm.model.measurable`: a bound, not a proof);
        ``closable_coverage``: share of the determinable cells outside them
        that the team knows.

        ``fill_precision``: share of the cells filled by recognition whose centre
        lies inside an obstacle (1.0 means no fill ever marked a free cell);
        per obstacle k, ``obstacle_k_recall``: share of its inside cells the team
        marks occupied, ``obstacle_k_known``: share it knows at all, and
        ``obstacle_k_recognised_at``: first recognition by any agent (s).
        """
        which = self.world.obstacle_cells()
        filled = np.zeros(team.shape, dtype=bool)
        for a in self.agents:  # in place: no (n, rows, cols) stack for a large team
            filled |= a.filled
        cfg = self.cfg
        track = self.recorder.track_p
        starts = np.asarray(track[0]).reshape(-1, 2) if track else self.state.p
        reach = reachable_in(self.world, cfg.control.d_o, starts)  # once, for both counts
        unsensed = unsensable_from(reach, self.world.grid.cell, cfg.sensing.r_s)
        unreachable = unsensed & (self.world.truth == 1)
        undeterminable = undeterminable_inside(self.world.truth, unsensed)
        others = ~unreachable
        determinable = others & ~undeterminable
        unclosable = unclosable_inside(
            self.world, cfg.control.d_o, cfg.sensing.r_s, starts,
            cfg.recognition.enclosure_max_gap, reach=reach,
        ) & ~undeterminable  # fmt: skip
        closable = determinable & ~unclosable
        out: dict[str, Any] = {
            "unreachable_free_cells": int(unreachable.sum()),
            "reachable_coverage": float((team[others] != 0).mean()) if others.any() else 1.0,
            "undeterminable_inside_cells": int(undeterminable.sum()),
            "determinable_coverage": (
                float((team[determinable] != 0).mean()) if determinable.any() else 1.0
            ),
            "unclosable_inside_cells": int(unclosable.sum()),
            "closable_coverage": float((team[closable] != 0).mean()) if closable.any() else 1.0,
            "fill_cells": int(filled.sum()),
            "fill_precision": float((which[filled] >= 0).mean()) if filled.any() else None,
            "fill_false_cells": int((which[filled] < 0).sum()),
        }
        recognised = [e for a in self.agents for e in a.events if e.kind == "recognised"]
        for k in range(self.world.n_obstacles):
            inside = which == k
            times = [e.t for e in recognised if e.obstacle == k]
            out[f"obstacle_{k}_recall"] = (
                float((team[inside] == -1).mean()) if inside.any() else None
            )
            out[f"obstacle_{k}_known"] = float((team[inside] != 0).mean()) if inside.any() else None
            out[f"obstacle_{k}_recognised_at"] = min(times) if times else None
        return out


def _finite(x: float) -> float | None:
    return None if not np.isfinite(x) else float(x)


def run(cfg: Config, seed: Any = None, progress: bool = False) -> Result:
    """Simulate one scenario with one seed: the pure function sweeps map over."""
    return Simulation(cfg, seed, progress).run()
