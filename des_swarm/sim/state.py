"""The team's physical state: one row per agent, shared by the physics and the controllers.

:class:`TeamState` is the only mutable state the processes of a run share.
The physics step (:meth:`des_swarm.sim.simulation.Simulation.physics`)
integrates ``p`` and ``v`` in place; each agent's controller writes its own
row of ``ref`` and ``tangential``; an agent failure sets its row of
``failed``. Everything else an agent knows (its map, its neighbour table)
is its own.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class TeamState:
    """Positions, velocities and the controllers' outputs of the n agents.

    Attributes:
        p: (n, 2) positions (m), integrated in place.
        v: (n, 2) velocities (m/s); ``v_i(0) = 0`` (Sec. 5).
        ref: (n, 2) the point each agent's u_gamma tracks (its controller sets it).
        tangential: (n,) True where u_gamma is the tangential law of eq. (21).
        failed: (n,) agents stopped by an agent failure; the physics holds them at rest.
    """

    p: np.ndarray
    v: np.ndarray = field(default=None)  # type: ignore[assignment]
    ref: np.ndarray = field(default=None)  # type: ignore[assignment]
    tangential: np.ndarray = field(default=None)  # type: ignore[assignment]
    failed: np.ndarray = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        self.p = np.array(self.p, dtype=float).reshape(-1, 2)
        n = len(self.p)
        if self.v is None:
            self.v = np.zeros_like(self.p)
        if self.ref is None:
            self.ref = self.p.copy()
        if self.tangential is None:
            self.tangential = np.zeros(n, dtype=bool)
        if self.failed is None:
            self.failed = np.zeros(n, dtype=bool)

    @property
    def n(self) -> int:
        """Number of agents."""
        return len(self.p)
