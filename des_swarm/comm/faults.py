"""Scheduled degradation: radio blackouts, radio failures and agent failures (``[faults]``).

* ``blackouts = [[t_start, t_end], ...]``: every radio is off for
  ``t_start <= t < t_end``: nothing is sent (a message handed to a radio
  then is dropped at once), a transmission under way is cut, and a message
  that arrives then is dropped; reason ``blackout``.
* ``radio_failures = [[agent, t], ...]``: that radio is off from t on, for
  good; reason ``radio_failed``. The agent keeps exploring on its own.
* ``agent_failures = [[agent, t], ...]``: the agent stops at t. Its SimPy
  processes (sensing, controller, beacons, map exchange, receive) are ended
  with ``Process.interrupt`` (:meth:`des_swarm.sim.agent.Agent.stop`), its radio
  dies with it (``radio_failed``), and the physics holds it still from that
  instant on: an emergency stop to zero velocity rather than a braking law
  (with u = -c_2^gamma v it would come to rest within |v| / c_2^gamma, about
  0.2 m, anyway). It stays in the world as a body that the others measure and
  avoid (u_alpha), and its map, frozen, still counts in the team's map: what it
  knew before failing is not lost to the completion criterion.

Radio state is a function of time, checked by the channel whenever a radio
would send or receive (:meth:`Faults.radio_state`). Agent failures are
applied by a process in the END phase of their instant (:mod:`des_swarm.clock`):
after that instant's metrics sample, before anything else happens in it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..clock import END, PhasedTimeout, ticks
from ..config import FaultsConfig
from .radio import BLACKOUT, RADIO_FAILED

if TYPE_CHECKING:
    from collections.abc import Callable

    import simpy


class Faults:
    """The fault schedule of one run, in ticks.

    Args:
        cfg: The ``[faults]`` section (validated against ``agents.count``).
        n: Number of agents.
    """

    def __init__(self, cfg: FaultsConfig, n: int):
        self.blackouts = [(ticks(t0), _ticks_or_inf(t1)) for t0, t1 in cfg.blackouts]
        dead = np.full(n, np.inf)
        for i, t in (*cfg.radio_failures, *cfg.agent_failures):
            dead[i] = min(dead[i], _ticks_or_inf(t))
        self.radio_dead_at = dead
        """Tick at which each radio dies (inf: never); agent failures included."""
        self.agent_failures = sorted((_ticks_or_inf(t), i) for i, t in cfg.agent_failures)
        self.affects_radios = bool(self.blackouts) or bool(np.isfinite(dead).any())
        """Whether any radio is ever off (the channel skips the checks otherwise)."""

    def blackout(self, now: int) -> bool:
        """Whether tick ``now`` lies in a blackout window."""
        return any(t0 <= now < t1 for t0, t1 in self.blackouts)

    def radio_state(self, i: int, now: int) -> str:
        """``""`` if radio i works at tick ``now``, else ``radio_failed`` or ``blackout``."""
        if now >= self.radio_dead_at[i]:
            return RADIO_FAILED
        return BLACKOUT if self.blackout(now) else ""

    def cut(self, i: int, t0: int, t1: int) -> str:
        """Why radio i was off at some tick of ``[t0, t1)`` (a transmission), or ``""``."""
        if self.radio_dead_at[i] < t1:
            return RADIO_FAILED
        return BLACKOUT if any(b0 < t1 and b1 > t0 for b0, b1 in self.blackouts) else ""

    def radios_up(self, now: int) -> np.ndarray:
        """Which radios work at tick ``now``: bool (n,)."""
        if self.blackout(now):
            return np.zeros(len(self.radio_dead_at), dtype=bool)
        return now < self.radio_dead_at

    def radios_failed(self, now: int) -> int:
        """Radios dead for good at tick ``now`` (radio and agent failures)."""
        return int(np.count_nonzero(now >= self.radio_dead_at))

    def start(self, env: simpy.Environment, fail: Callable[[int], None]) -> None:
        """Schedule the agent failures: ``fail(i)`` stops agent i (a process, if any fail)."""
        if self.agent_failures:
            env.process(self._agent_failures(env, fail))

    def _agent_failures(self, env: simpy.Environment, fail: Callable[[int], None]):
        """SimPy process: stop each failing agent in the END phase of its instant."""
        for t, i in self.agent_failures:
            if not np.isfinite(t):
                return
            yield PhasedTimeout(env, max(int(t) - env.now, 0), END)
            fail(i)


def _ticks_or_inf(t: float) -> float:
    """Ticks of ``t`` seconds; inf stays inf (a failure that never happens)."""
    return float(ticks(t)) if np.isfinite(t) else np.inf
