"""Identification with no oracle: fill what a closed boundary of occupied cells encloses.

The paper recognises circles and convex polygons (Sec. 4.3) and leaves any
other shape unidentified (Remark 2). This is the shape-free alternative for
non-convex and irregular obstacles (docs/design.md, "Non-convex and irregular
obstacles"): once the occupied cells round an obstacle form a closed
8-connected loop, the unidentified cells that are not 4-connected to the
outside of the map through non-occupied cells lie inside it, and are filled.

Safety rules, from the map alone:

- only unidentified cells are filled; a cell any agent sensed (identified)
  is never filled, whatever encloses it;
- a loop left open (sparse sensing, a notch no agent entered) lets the
  inside leak to the outside: no fill at all, never a wrong one;
- the map's border is the outside: an obstacle touching it is not filled.

A loop can be closed between sensed boundary points with :func:`trace_cells`,
which joins consecutive points of an agent's trace only when they are at most
``max_gap`` apart; the joins are a barrier for the fill, never marked
occupied themselves. numpy and ``scipy.ndimage`` only; no loop over cells.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from .infomap import OCCUPIED, UNIDENTIFIED
from .world import Grid

FOUR = ndimage.generate_binary_structure(2, 1)
"""4-connectivity: the neighbourhood through which the inside may leak out."""


def enclosed(wall: np.ndarray) -> np.ndarray:
    """Cells not in ``wall`` that are not 4-connected to the border through non-wall cells.

    A wall of 8-connected cells closes a region, since a 4-connected path
    cannot slip between two diagonal neighbours.
    """
    return ndimage.binary_fill_holes(wall, structure=FOUR) & ~wall


def enclosure_fill(m: np.ndarray, barrier: np.ndarray | None = None) -> np.ndarray:
    """The unidentified cells of map ``m`` that closed loops of occupied cells enclose.

    Args:
        m: An information map (0 unidentified, 1 identified, -1 occupied), an agent's
            or the team's.
        barrier: Extra cells that close loops (e.g. :func:`trace_cells`) without
            being occupied; ``None`` for none.

    Returns:
        Bool mask (grid shape) of the cells to mark occupied: unidentified, and
        enclosed by occupied (or barrier) cells.
    """
    wall = m == OCCUPIED
    if barrier is not None:
        wall = wall | barrier
    return enclosed(wall) & (m == UNIDENTIFIED)


def enclosure_labels(m: np.ndarray, barrier: np.ndarray | None = None) -> tuple[np.ndarray, int]:
    """The fill of :func:`enclosure_fill` split into its 4-connected pieces.

    Returns:
        (labels, count): ``labels`` is 0 outside the fill and 1..count on each
        piece (``scipy.ndimage.label``), so a caller can attribute each piece to
        the obstacle whose sensed points surround it.
    """
    labels, count = ndimage.label(enclosure_fill(m, barrier), structure=FOUR)
    return labels, int(count)


def trace_cells(points: np.ndarray, grid: Grid, max_gap: float) -> np.ndarray:
    """Cells crossed by an ordered trace of boundary points, joined where steps are short.

    Consecutive points at most ``max_gap`` apart are joined by a segment,
    sampled every quarter cell (consecutive samples fall in 8-adjacent cells,
    so a joined run is 8-connected); a longer step (a jump of the closest
    point, across a bay or a notch's mouth) stays open. The trace is not
    closed from its last point back to its first; include the first point
    again at the end to ask for that.

    Args:
        points: Boundary points in the order sensed, shape (k, 2).
        grid: The map's grid.
        max_gap: Longest step joined (m).

    Returns:
        Bool mask (grid shape) of the cells holding the points or a joined segment.
    """
    out = np.zeros(grid.shape, dtype=bool)
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(pts) == 0:
        return out
    a, b = pts[:-1], pts[1:]
    length = np.hypot(*(b - a).T)
    keep = length <= max_gap
    a, b, length = a[keep], b[keep], length[keep]
    k = np.ceil(length / (0.25 * grid.cell)).astype(np.intp) + 1  # samples per segment
    seg = np.repeat(np.arange(len(a)), k)
    first = np.cumsum(k) - k
    t = (np.arange(k.sum()) - np.repeat(first, k)) / np.maximum(np.repeat(k - 1, k), 1)
    samples = np.concatenate([pts, a[seg] + t[:, None] * (b - a)[seg]])
    inside = (
        (samples[:, 0] >= grid.x0)
        & (samples[:, 0] < grid.x0 + grid.nx * grid.cell)
        & (samples[:, 1] >= grid.y0)
        & (samples[:, 1] < grid.y0 + grid.ny * grid.cell)
    )
    rows, cols = grid.cell_of(samples[inside])
    out[rows, cols] = True
    return out
