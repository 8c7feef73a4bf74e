"""Simulated time and the order of simultaneous events.

Time is kept by the SimPy environment in integer **ticks** of one microsecond,
so periodic processes with different periods (physics every 0.01 s, sensing
every 0.05 s, beacons every 0.1 s) meet at exactly the same instants; float
seconds would drift apart and make the order of "simultaneous" events depend
on rounding.

SimPy orders its event queue by ``(time, priority, event id)``
(``simpy.core.Environment.schedule``). We use the priority as a **phase**:
everything that happens at one instant happens in this order::

    RECORD  < END    < SENSE   < SEND   < RADIO      < DECIDE  < CONTROL    < PHYSICS
    metrics   t_max    sensors   beacons  deliveries   targets   references   u, v, p
                                 & maps

PHYSICS at tick t integrates from t to t + dt, so RECORD at t, which comes
first, sees the state at t (at t = 0, the start positions); a run that ends
at ``t_max`` records that instant and stops before anything else happens.

Within a phase agents only read state written in earlier phases (positions
from the last physics step, messages delivered in RADIO), so the order among
agents in one phase does not change the result: relabelling the agents
relabels the result and nothing else (tested). SimPy's own follow-up events
(store gets, resource grants) run at ``simpy.events.NORMAL`` = 1, below every
phase, so a cascade started in one phase settles before the next phase starts.
"""

from __future__ import annotations

import math

import simpy
from simpy.events import Event

TICKS_PER_SECOND = 1_000_000
"""One tick is one microsecond."""

RECORD = 2
END = 3
SENSE = 4
SEND = 5
RADIO = 6
DECIDE = 7
CONTROL = 8
PHYSICS = 9


def ticks(seconds: float) -> int:
    """Convert seconds to ticks, rounding to the nearest microsecond."""
    if math.isinf(seconds):
        raise ValueError("an infinite duration cannot be scheduled")
    return round(seconds * TICKS_PER_SECOND)


def seconds(t: int | float) -> float:
    """Convert ticks to seconds."""
    return t / TICKS_PER_SECOND


class PhasedTimeout(Event):
    """A :class:`simpy.Timeout` that fires in a given phase of its instant.

    Args:
        env: The environment.
        delay: Delay in ticks (>= 0).
        phase: One of the phase constants of this module.
        value: Value the event carries when it fires.
    """

    def __init__(self, env: simpy.Environment, delay: int, phase: int, value: object = None):
        if delay < 0:
            raise ValueError(f"delay ({delay}) must be non-negative")
        # Event.__init__, then triggered with ``value`` (as simpy.Timeout does).
        self.env = env
        self.callbacks = []
        self._ok = True
        self._value = value
        env.schedule(self, phase, delay)


def until_next(env: simpy.Environment, period: int, phase: int, offset: int = 0) -> PhasedTimeout:
    """Event for the next instant ``offset + k * period`` strictly after now, in ``phase``.

    Periodic loops use this instead of ``timeout(period)`` so that a handler
    that yields in between (e.g. SENSE, then DECIDE) keeps its period exact.
    """
    k = (env.now - offset) // period + 1
    return PhasedTimeout(env, offset + k * period - env.now, phase)


def at_phase(env: simpy.Environment, phase: int) -> PhasedTimeout:
    """Event for a later phase of the current instant."""
    return PhasedTimeout(env, 0, phase)
