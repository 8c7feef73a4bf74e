"""Communication metrics: connectivity, age of information, map lag, redundant sensing.

Sampled by the recorder (:mod:`des_swarm.sim.metrics`) every ``metrics.period``,
as columns of the time series, and summarised over the run:

* **Communication graph**: one node per agent, an edge between two
  agents whose radios work, that are closer than ``radio.range`` and, with
  ``radio.line_of_sight``, see each other (:func:`des_swarm.comm.radio.link_pairs`,
  the tests the channel applies to a delivery, without the random loss); its
  components by union-find (small teams) or ``scipy.sparse.csgraph``. A
  dead radio is an isolated node. Per sample ``components`` (connected
  components) and ``connected`` (one component); summary
  ``connected_fraction`` (share of samples connected) and ``mean_components``.
* **Age of information**: for each ordered pair (i, j), i != j, the time since i
  last received any message from j (inf before the first one). Per sample
  ``mean_info_age`` over the pairs with a finite age (NaN while there is none)
  and ``info_pairs``, the share of pairs with any information; summary
  ``mean_info_age``, the average of the samples where it is defined. The
  channel keeps the count and the sum of the finite entries as it delivers
  (:meth:`des_swarm.comm.radio.Channel.info_age`), so a sample costs O(1).
* **Map lag**: per agent, the cells the team knows (the joined map) that the
  agent does not. Since the team map is the join of the agents' maps, that is
  ``known(team) - known(M_i)``: two counts, no per-cell work (the recorder
  keeps them per row and recounts only the rows a map changed). Per sample
  ``mean_map_lag`` (cells, mean over agents); summary ``mean_map_lag``, its
  time average (the samples are equally spaced).
* **Redundant sensing**: cells an agent newly identified with its own sensor
  that some teammate already knew at that moment; summary
  ``redundant_sensing`` (cells) and ``redundant_share`` (share of all newly
  sensed cells). :class:`TeamKnowledge` keeps, per cell, the tick at which the
  team first knew it. Maps only grow and a merge only carries what its sender
  knew, so the team learns a cell only by an agent's own sensing or fill: the
  agents report those (:meth:`des_swarm.sim.agent.Agent.sense`), and a cell new to
  agent i that the team knew at an earlier tick was known to a teammate. Cells
  two agents sense first in the same instant count for neither, whatever their
  order within the phase.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

COLUMNS = ("components", "connected", "mean_info_age", "info_pairs", "mean_map_lag")
"""Time-series columns added by :func:`sample`."""


class TeamKnowledge:
    """When the team first knew each cell (ticks; the maximum int64 for never)."""

    def __init__(self, shape: tuple[int, int]):
        self.first = np.full(shape, np.iinfo(np.int64).max, dtype=np.int64)

    def learnt(self, cells: np.ndarray | tuple[np.ndarray, np.ndarray], now: int) -> None:
        """An agent came to know ``cells`` (a grid mask or (rows, cols) indices) at ``now``."""
        self.first[cells] = np.minimum(self.first[cells], now)

    def sensed(
        self, rows: slice, cols: slice, identified: np.ndarray | None, learnt: np.ndarray, now: int
    ) -> int:
        """Record an agent's sensing in a window; return how many identified cells were redundant.

        Args:
            rows: Row slice of the window.
            cols: Column slice of the window.
            identified: Cells its disc identified that were new to its map (None: none).
            learnt: Every cell of the window new to its map (the disc's and the obstacle points').
            now: The tick.
        """
        first = self.first[rows, cols]
        before = first < now  # known to the team before this instant: to a teammate
        first[learnt & ~before] = now  # times only grow: the others are now or never
        return int(np.count_nonzero(identified & before)) if identified is not None else 0


def graph(adj: np.ndarray):
    """The communication graph of an (n, n) boolean adjacency matrix, as a ``networkx.Graph``."""
    import networkx as nx  # for analysis only: the recorder counts components itself

    g = nx.Graph()
    g.add_nodes_from(range(len(adj)))
    i, j = np.nonzero(np.triu(adj, 1))
    g.add_edges_from(zip(i.tolist(), j.tolist(), strict=True))
    return g


def info_age(heard: np.ndarray, now: float) -> tuple[float, float]:
    """(mean age over pairs with information, share of pairs with information).

    Args:
        heard: ``heard[i, j]``, the time (s) i last received from j; -inf if never.
        now: The current time (s).
    """
    n = len(heard)
    if n < 2:
        return math.nan, math.nan
    h = heard[~np.eye(n, dtype=bool)]
    known = np.isfinite(h)
    share = float(np.count_nonzero(known)) / len(h)
    return (float((now - h[known]).mean()) if known.any() else math.nan), share


def map_lag(team: np.ndarray, maps: Sequence[np.ndarray]) -> np.ndarray:
    """Cells known to the team but not to each agent, (n,); ``team`` is the join of ``maps``."""
    known = np.count_nonzero(team)
    return np.array([known - np.count_nonzero(m) for m in maps])


def components(n: int, i: np.ndarray, j: np.ndarray) -> int:
    """Connected components of the graph on n nodes with edges (i[k], j[k])."""
    if len(i) == 0:
        return n
    if n <= 64:  # union-find: cheaper than building a sparse matrix
        parent = list(range(n))

        def root(x: int) -> int:
            while parent[x] != x:
                parent[x] = parent[parent[x]]
                x = parent[x]
            return x

        count = n
        for a, b in zip(i.tolist(), j.tolist(), strict=True):
            ra, rb = root(a), root(b)
            if ra != rb:
                parent[ra] = rb
                count -= 1
        return count
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    g = coo_matrix((np.ones(len(i), dtype=np.int8), (i, j)), shape=(n, n))
    return int(connected_components(g, directed=False)[0])


def row(n_components: int, age: float, pairs: float, lag: float) -> dict[str, Any]:
    """The time-series columns of one sample (see :data:`COLUMNS`) from their ingredients."""
    return {
        "components": n_components,
        "connected": n_components == 1,
        "mean_info_age": age,
        "info_pairs": pairs,
        "mean_map_lag": lag,
    }


def sample(adj: np.ndarray, heard: np.ndarray, now: float, team, maps) -> dict[str, Any]:
    """The time-series columns of one sample (see :data:`COLUMNS`), from whole arrays."""
    i, j = np.nonzero(np.triu(adj, 1))
    age, pairs = info_age(heard, now)
    return row(components(len(adj), i, j), age, pairs, float(map_lag(team, maps).mean()))


def summarise(rows: Sequence[dict[str, Any]], sensed: int, redundant: int) -> dict[str, Any]:
    """Summary keys of a run from its time-series rows and the sensing counts."""

    def mean(values: list) -> float | None:
        return float(np.mean(values)) if values else None

    return {
        "connected_fraction": mean([r["connected"] for r in rows]),
        "mean_components": mean([r["components"] for r in rows]),
        "mean_info_age": mean(
            [r["mean_info_age"] for r in rows if not math.isnan(r["mean_info_age"])]
        ),
        "mean_map_lag": mean([r["mean_map_lag"] for r in rows]),
        "redundant_sensing": redundant,
        "redundant_share": redundant / sensed if sensed else None,
    }
