"""The agents' range sensors: what each agent measures at an instant.

Positions change only in the PHYSICS phase (:mod:`des_swarm.clock`), so
after each physics step one vectorised pass over all agents measures, for
every agent, the relative positions and velocities of the others and the
closest point of every obstacle and wall (eq. 8). Every agent's sensing loop
and controller in the following instants read their own row of this
snapshot: one array computation per step instead of one per agent.
"""

from __future__ import annotations

import numpy as np

from .world import WALL, Contact, World


class Sensors:
    """Snapshot of every agent's range measurements (noise-free, Sec. 3)."""

    def __init__(self, world: World, p: np.ndarray, v: np.ndarray, r_s: float):
        self.world = world
        self.r_s = r_s
        self.p = p
        self.v = v
        self.refresh()

    def refresh(self) -> None:
        """Measure again from the current positions (called after every physics step)."""
        p = self.p
        d = p[None, :, :] - p[:, None, :]  # d[i, j] = p_j - p_i
        self.dist2 = (d * d).sum(axis=2)
        np.fill_diagonal(self.dist2, np.inf)
        self.contact: Contact = self.world.contacts(p, cutoff=self.r_s)

    def obstacles(
        self, i: int, radius: float, walls: bool = True
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Closest points (set N_i^beta, eq. 8) within ``radius``: points, normals, mu, ids."""
        c = self.contact
        seen = c.distance[i] < radius
        if not walls:
            seen &= c.ident != WALL
        return c.point[i, seen], c.normal[i, seen], c.mu[i, seen], c.ident[seen]

    def min_agent_distance(self) -> float:
        """Smallest distance between two agents now."""
        return float(np.sqrt(self.dist2.min())) if len(self.p) > 1 else np.inf

    def min_obstacle_distance(self) -> float:
        """Smallest signed distance of an agent to an obstacle (not a wall) now.

        Exact below r_s; above it a lower bound (see :meth:`World.contacts`).
        """
        c = self.contact
        obst = c.ident != WALL
        return float(c.distance[:, obst].min()) if obst.any() else np.inf
