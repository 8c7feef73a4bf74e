"""The agents' range sensors: what each agent measures at an instant.

Positions change only in the PHYSICS phase (:mod:`des_swarm.clock`), so
after each physics step one compiled pass over all agents
(:mod:`des_swarm.model.kernels`) measures, for every agent, the closest point
of every obstacle and wall (eq. 8), the nearest obstacle, and the smallest
distance between two agents. Every agent's sensing loop and controller in
the following instants read their own row of this snapshot: one computation
per step instead of one per agent. Neighbours are found by the control
kernel itself through a cell list; the (n, n) distance matrix
:attr:`Sensors.dist2` is computed only when asked for.
"""

from __future__ import annotations

import math

import numpy as np

from . import kernels
from .world import WALL, Contact, World


class Sensors:
    """Snapshot of every agent's range measurements (noise-free, Sec. 3).

    Args:
        world: The area and its obstacles.
        p: The team's (n, 2) positions, updated in place by the physics.
        v: Their velocities.
        r_s: Sensing range (m): polygon contacts are exact within it.
        neighbour_range: Range (m) within which agents measure each other; the
            cell size of the neighbour search for :attr:`min_pair`.
    """

    def __init__(
        self,
        world: World,
        p: np.ndarray,
        v: np.ndarray,
        r_s: float,
        neighbour_range: float = 12.0,
    ):
        self.world = world
        self.r_s = r_s
        self.neighbour_range = neighbour_range
        self.p = p
        self.v = v
        n, k = len(p), len(world.ident)
        self.contact: Contact = Contact(
            np.empty((n, k, 2)), np.empty((n, k, 2)), np.empty((n, k)), np.ones((n, k)), world.ident
        )
        self._obstacle = world.ident != WALL
        self._columns = np.flatnonzero(self._obstacle).astype(np.int64)
        self.nearest = np.full(n, -1, dtype=np.int64)
        """(n,) column of :attr:`contact` of each agent's nearest obstacle (walls excluded)."""
        self.nearest_distance = np.full(n, np.inf)
        """(n,) distance to it (inf without obstacles)."""
        self.min_pair = np.inf
        """Smallest squared distance between two agents now."""
        self.min_obstacle = np.inf
        """Smallest signed distance of an agent to an obstacle (not a wall) now."""
        self.refresh()

    def refresh(self) -> None:
        """Measure again from the current positions (called after every physics step)."""
        p, w, c = self.p, self.world, self.contact
        kernels.contacts(p, *w.kernel_geometry(), self.r_s, c.point, c.normal, c.distance, c.mu)
        if len(self._columns):
            self.min_obstacle = kernels.nearest_obstacle(
                c.distance, self._columns, self.nearest, self.nearest_distance
            )
        self.min_pair = kernels.min_pair_distance2(p, self.neighbour_range)

    @property
    def dist2(self) -> np.ndarray:
        """(n, n) squared distances between agents, inf on the diagonal (computed on demand)."""
        p = self.p
        d = p[None, :, :] - p[:, None, :]  # d[i, j] = p_j - p_i
        dist2 = (d * d).sum(axis=2)
        np.fill_diagonal(dist2, np.inf)
        return dist2

    def obstacles(
        self, i: int, radius: float, walls: bool = True
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Closest points (set N_i^beta, eq. 8) within ``radius``: points, normals, mu, ids."""
        c = self.contact
        seen = c.distance[i] < radius
        if not walls:
            seen &= self._obstacle
        k = np.flatnonzero(seen)
        return c.point[i][k], c.normal[i][k], c.mu[i][k], c.ident[k]

    def min_agent_distance(self) -> float:
        """Smallest distance between two agents now."""
        return math.sqrt(self.min_pair) if len(self.p) > 1 else np.inf

    def min_obstacle_distance(self) -> float:
        """Smallest signed distance of an agent to an obstacle (not a wall) now.

        Exact below r_s; above it a lower bound (see :meth:`World.contacts`).
        """
        return float(self.min_obstacle)
