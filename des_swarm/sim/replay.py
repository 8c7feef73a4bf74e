"""What a replay of a run needs, sampled while it runs: ``replay.npz`` for ``des-swarm animate``.

This is the recorder; reading a ``replay.npz`` back (decoding the team map's
changes) is :mod:`des_swarm.results.replay`.

A :class:`ReplayRecorder` samples the run every ``period`` seconds in the
RECORD phase, first in each instant (:mod:`des_swarm.clock`), so a sample at
t sees the state at t, as :class:`des_swarm.sim.metrics.Recorder` does. Per
sample it keeps the agents' positions and velocities (float32), each
agent's navigation mode (:mod:`des_swarm.model.circumnavigation`) and the team map
(the join of the agents' maps) as the **cells that changed** since the
previous sample: a flat index (int32) and the new value (int8) per changed
cell. The team map only gains knowledge, so a 100 x 100 map that fills in
over a run costs about one index and one value per cell, not one map per
sample. A last sample is taken at the end of the run, so the replay ends on
the team's final map.

The arrays of ``replay.npz`` (F samples, n agents, C changed cells in all):

========== ============ ====================================================
``t``      (F,) f8      sample times (s)
``p``      (F, n, 2) f4 positions (m)
``v``      (F, n, 2) f4 velocities (m/s)
``mode``   (F, n) i1    index into ``modes``
``modes``  (4,) str     ``none`` (no navigator), ``track``, ``follow``, ``round``
``shape``  (2,) i8      the map's shape (rows, columns)
``offsets``(F + 1,) i8  sample k changed ``index[offsets[k]:offsets[k + 1]]``
``index``  (C,) i4      flat cell index (row-major) of a change
``value``  (C,) i1      the cell's new value (1 identified, 0 unidentified, -1 occupied)
``period`` () f8        the sampling period (s)
========== ============ ====================================================
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..clock import RECORD, at_phase, seconds, ticks, until_next
from ..model.circumnavigation import FOLLOW, ROUND, TRACK
from ..model.infomap import join_all

if TYPE_CHECKING:
    import simpy

    from ..model.world import World
    from .agent import Agent
    from .state import TeamState

MODES = ("none", TRACK, FOLLOW, ROUND)
"""Navigation modes by code; ``none``: the agent has no navigator (circumnavigation off)."""

KEYS = ("t", "p", "v", "mode", "modes", "shape", "offsets", "index", "value", "period")


class ReplayRecorder:
    """Samples the team map's changes, positions, velocities and modes every ``period``.

    Args:
        sim: The simulation to record; the recorder adds one SimPy process to it.
        period: Sampling period (s), > 0. A replay at ``speed`` x real time and
            ``fps`` frames per second wants ``period <= speed / fps``
            (0.4 s for the defaults 6 x and 15 fps).
    """

    def __init__(
        self,
        env: simpy.Environment,
        world: World,
        state: TeamState,
        agents: list[Agent],
        period: float,
    ):
        if not period > 0:
            raise ValueError(f"replay period ({period}) must be > 0 s")
        self.env = env
        self.state = state
        self.agents = agents
        self.period = float(period)
        self._tick: list[int] = []
        self._p: list[np.ndarray] = []
        self._v: list[np.ndarray] = []
        self._mode: list[np.ndarray] = []
        self._index: list[np.ndarray] = []
        self._value: list[np.ndarray] = []
        self._team = np.zeros(world.grid.shape, dtype=np.int8)
        self._codes = {m: k for k, m in enumerate(MODES)}
        env.process(self._run())

    def _run(self):
        """SimPy process: one sample per period, in the RECORD phase."""
        env = self.env
        period = ticks(self.period)
        yield at_phase(env, RECORD)
        while True:
            self.sample()
            yield until_next(env, period, RECORD)

    def sample(self) -> None:
        """Record the state now (called by the process; :meth:`arrays` adds the final one)."""
        agents, state = self.agents, self.state
        team = join_all([a.map.m for a in agents])
        changed = np.flatnonzero(team.ravel() != self._team.ravel())
        self._index.append(changed.astype(np.int32))
        self._value.append(team.ravel()[changed].astype(np.int8))
        self._team = team
        self._tick.append(self.env.now)
        self._p.append(state.p.astype(np.float32))
        self._v.append(state.v.astype(np.float32))
        self._mode.append(
            np.array(
                [self._codes[a.nav.mode] if a.nav is not None else 0 for a in agents],
                dtype=np.int8,
            )
        )

    def arrays(self) -> dict[str, np.ndarray]:
        """The recording, ready for ``np.savez_compressed`` (see the module docstring).

        Takes a last sample first if the run went on after the latest one
        (e.g. it stopped at full coverage, or ``t_max`` is not a multiple of
        the period), so the replay ends on the final team map.
        """
        if not self._tick or self.env.now > self._tick[-1]:
            self.sample()
        n = self.state.n
        sizes = np.array([len(ix) for ix in self._index], dtype=np.int64)
        return {
            "t": np.array([seconds(k) for k in self._tick], dtype=np.float64),
            "p": np.stack(self._p).reshape(-1, n, 2),
            "v": np.stack(self._v).reshape(-1, n, 2),
            "mode": np.stack(self._mode).reshape(-1, n),
            "modes": np.array(MODES),
            "shape": np.array(self._team.shape, dtype=np.int64),
            "offsets": np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64),
            "index": np.concatenate(self._index).astype(np.int32),
            "value": np.concatenate(self._value).astype(np.int8),
            "period": np.float64(self.period),
        }

    def save(self, path: str | Path) -> Path:
        """Write :meth:`arrays` to ``path`` (``replay.npz``) with ``np.savez_compressed``."""
        path = Path(path)
        np.savez_compressed(path, **self.arrays())
        return path
