"""Cells no agent can sense: the "unreachable free" and "undeterminable inside" counts of a run.

An agent's centre keeps at least d_o from every obstacle (the beta term of
eq. 10), so it never enters a notch narrower than 2 d_o, and a cell farther
than r_s from every point it can reach is never sensed (Sec. 4.2). Such cells
that are free in truth stay unidentified whatever the team does; a metric
reports them apart instead of as a failure to identify (docs/design.md,
"Non-convex and irregular obstacles").

The same holds for the inside cells that such an unsensed free region
touches: where a deep notch narrower than 2 d_o runs into an obstacle, no
agent senses where the notch's walls are, so no method without an oracle
can tell the notch's cells from the obstacle's round it. The obstacle cells
of every 4-connected region of unsensable cells that holds an unreachable
free cell are "undeterminable inside"; an unsensable region of obstacle
cells only (the deep inside of a convex obstacle) is not, since the sensed
boundary round it closes it.

These need the ground truth, so they are for metrics only, never for an
agent; :func:`regions_on_map` and :func:`unsensable_from` ask the same question of
an agent's own map (``targeting.open_first``). Computed on the cell grid with
``scipy.ndimage`` distance transforms; a reachable point is approximated by
the reachable cell centres, so the answer is exact to within about half a
cell.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from .enclosure import FOUR
from .world import World

CHUNK = 4096
"""Cell centres per call of ``World.clearance`` (its arrays grow with centres x edges)."""


def reachable_cells(
    truth: np.ndarray,
    cell: float,
    d_o: float,
    clearance: np.ndarray | None = None,
    starts: np.ndarray | None = None,
    wall_clearance: float = 0.0,
) -> np.ndarray:
    """Cells whose centre an agent's centre can occupy: at least ``d_o`` from every obstacle.

    Args:
        truth: The ground truth (1 free, -1 inside an obstacle), grid shape.
        cell: Side of a cell (m).
        d_o: Safe obstacle distance d_o (m).
        clearance: Exact distance of each cell centre to the nearest obstacle
            (grid shape; e.g. ``World.clearance`` of the centres). ``None``: from
            the grid, the distance to the nearest obstacle cell's centre less half a cell.
        starts: Cells (rows, cols) where agents start, as an int array (k, 2);
            only the 4-connected reachable regions holding one count. ``None``:
            every region counts.
        wall_clearance: Distance (m) a centre also keeps from the area's edge.

    Returns:
        Bool mask, grid shape.
    """
    free = truth == 1
    if clearance is None and free.all():  # the transform of an array with no zero is not inf
        clearance = np.full(free.shape, np.inf)
    elif clearance is None:
        clearance = np.where(
            free, ndimage.distance_transform_edt(free, sampling=cell) - 0.5 * cell, -1.0
        )
    reach = free & (clearance >= d_o)
    if wall_clearance > 0:
        ny, nx = truth.shape
        x = (np.arange(nx) + 0.5) * cell
        y = (np.arange(ny) + 0.5) * cell
        keep_x = (x >= wall_clearance) & (x <= nx * cell - wall_clearance)
        keep_y = (y >= wall_clearance) & (y <= ny * cell - wall_clearance)
        reach &= keep_y[:, None] & keep_x[None, :]
    if starts is not None and reach.any():
        labels, _ = ndimage.label(reach, structure=FOUR)
        s = np.asarray(starts, dtype=np.intp).reshape(-1, 2)
        keep = np.unique(labels[s[:, 0], s[:, 1]])
        reach = np.isin(labels, keep[keep > 0])
    return reach


def unsensable_cells(
    truth: np.ndarray,
    cell: float,
    d_o: float,
    r_s: float,
    clearance: np.ndarray | None = None,
    starts: np.ndarray | None = None,
    wall_clearance: float = 0.0,
) -> np.ndarray:
    """Cells, free or not, farther than ``r_s`` from every reachable point.

    Arguments as :func:`reachable_cells`, plus the sensing range ``r_s`` (m).
    A cell is sensed when its centre is within ``r_s`` of an agent's centre,
    as in :meth:`des_swarm.model.infomap.InformationMap.sense_disc`.

    Returns:
        Bool mask, grid shape: cells that no agent can sense.
    """
    reach = reachable_cells(truth, cell, d_o, clearance, starts, wall_clearance)
    return unsensable_from(reach, cell, r_s)


def unreachable_free(
    truth: np.ndarray,
    cell: float,
    d_o: float,
    r_s: float,
    clearance: np.ndarray | None = None,
    starts: np.ndarray | None = None,
    wall_clearance: float = 0.0,
) -> np.ndarray:
    """Free cells farther than ``r_s`` from every reachable point (no agent can sense them).

    Arguments as :func:`unsensable_cells`.

    Returns:
        Bool mask, grid shape: truth-free cells that no agent can sense.
    """
    unsensed = unsensable_cells(truth, cell, d_o, r_s, clearance, starts, wall_clearance)
    return (truth == 1) & unsensed


def undeterminable_inside(truth: np.ndarray, unsensed: np.ndarray) -> np.ndarray:
    """Obstacle cells that an unsensable region shares with unreachable free cells.

    Args:
        truth: The ground truth (1 free, -1 inside an obstacle), grid shape.
        unsensed: :func:`unsensable_cells` of that truth.

    Returns:
        Bool mask, grid shape: the inside cells of every 4-connected region of
        ``unsensed`` that also holds a free cell. Nothing sensed separates them
        from that free cell, so no oracle-free method can identify them.
    """
    labels, _ = ndimage.label(unsensed, structure=FOUR)
    shared = np.unique(labels[unsensed & (truth == 1)])
    return (truth == -1) & np.isin(labels, shared[shared > 0])


def unreachable_free_in(
    world: World, d_o: float, r_s: float, starts: np.ndarray | None = None
) -> np.ndarray:
    """:func:`unreachable_free` of a world, with its exact cell-centre clearances.

    Args:
        world: The world (its ground truth and obstacles).
        d_o: Safe obstacle distance d_o (m).
        r_s: Sensing range r_s (m).
        starts: Agents' start positions (k, 2) in m, or ``None`` (every region counts).
    """
    return (world.truth == 1) & unsensable_in(world, d_o, r_s, starts)


def unsensable_in(
    world: World, d_o: float, r_s: float, starts: np.ndarray | None = None
) -> np.ndarray:
    """:func:`unsensable_cells` of a world, with its exact cell-centre clearances.

    Arguments as :func:`unreachable_free_in`.
    """
    clearance, cells = _exact(world, starts, d_o)
    return unsensable_cells(world.truth, world.grid.cell, d_o, r_s, clearance, cells)


def reachable_in(world: World, d_o: float, starts: np.ndarray | None = None) -> np.ndarray:
    """:func:`reachable_cells` of a world, with its exact cell-centre clearances.

    Arguments as :func:`unreachable_free_in`, without r_s.
    """
    clearance, cells = _exact(world, starts, d_o)
    return reachable_cells(world.truth, world.grid.cell, d_o, clearance, cells)


def _exact(
    world: World, starts: np.ndarray | None, d_o: float
) -> tuple[np.ndarray, np.ndarray | None]:
    """The clearance of every cell centre (grid shape), exact below d_o; the start cells (k, 2).

    Every use compares it with d_o, so a lower bound of d_o or more stands for
    the far cells (``World.clearance``'s ``cutoff``).
    """
    g = world.grid
    centres = g.centres()
    chunks = np.array_split(centres, max(1, len(centres) // CHUNK))  # bounded memory
    clearance = np.concatenate([world.clearance(c, cutoff=d_o) for c in chunks]).reshape(g.shape)
    cells = None
    if starts is not None:
        rows, cols = g.cell_of(np.asarray(starts, dtype=float))
        cells = np.column_stack([rows, cols])
    return clearance, cells


def regions_on_map(occupied: np.ndarray, cell: float, d_o: float) -> np.ndarray:
    """The reachable regions of an agent's own map, labelled (0: not reachable).

    :func:`reachable_cells` of the map read optimistically: every cell not
    occupied is taken for free, so only what the agent has sensed or been
    told blocks it.

    Args:
        occupied: The map's occupied cells (bool, grid shape).
        cell: Side of a cell (m).
        d_o: The clearance a reachable cell keeps from the occupied cells (m).

    Returns:
        Int labels, grid shape: one per 4-connected reachable region.
    """
    truth = np.where(occupied, -1, 1).astype(np.int8)
    labels, _ = ndimage.label(reachable_cells(truth, cell, d_o), structure=FOUR)
    return labels


def unsensable_from(reach: np.ndarray, cell: float, r_s: float) -> np.ndarray:
    """Cells farther than ``r_s`` from every cell of ``reach`` (all of them if it is empty).

    Args:
        reach: Where an agent can be: :func:`reachable_cells`, or the regions of
            :func:`regions_on_map` it is in (bool, grid shape).
        cell: Side of a cell (m).
        r_s: Sensing range (m).

    Returns:
        Bool mask, grid shape: the cells no agent senses from ``reach``.
    """
    if not reach.any():  # the transform of an array with no zero is not inf
        return np.ones(reach.shape, dtype=bool)
    return ndimage.distance_transform_edt(~reach, sampling=cell) > r_s + 1e-9
