"""Information maps M_i and their lattice merge (paper Sec. 4.2).

A cell holds ``m_i(x_{mu,nu})``: 0 unidentified, 1 identified, -1 occupied.
Knowledge only grows, along the order unidentified < identified < occupied,
so merging two maps is the lattice **join** (the cell-wise maximum in that
order). The join is commutative, associative and idempotent: the merged map
does not depend on the order, repetition or delay of map messages.
"""

from __future__ import annotations

import numpy as np

from .world import Grid

UNIDENTIFIED = 0
IDENTIFIED = 1
OCCUPIED = -1


def rank(m: np.ndarray) -> np.ndarray:
    """The lattice order as unsigned bytes: 0 unidentified < 1 identified < 255 occupied.

    Reinterpreting the int8 values -1, 0, 1 as uint8 gives 255, 0, 1, which is
    exactly the order: a view, no copy, and the join is a plain maximum.
    """
    return np.asarray(m, dtype=np.int8).view(np.uint8)


def join(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cell-wise lattice join of two maps (or map regions)."""
    return np.maximum(rank(a), rank(b)).view(np.int8)


def join_all(maps: list[np.ndarray]) -> np.ndarray:
    """Join of several maps: the team's collective map."""
    r = rank(maps[0]).copy()
    for m in maps[1:]:
        np.maximum(r, rank(m), out=r)
    return r.view(np.int8)


def newer(mine: np.ndarray, theirs: np.ndarray) -> np.ndarray:
    """Cells where ``mine`` knows strictly more than ``theirs`` (bool mask)."""
    return rank(mine) > rank(theirs)


class InformationMap:
    """One agent's map M_i, with the two ways it learns: sensing and merging."""

    def __init__(self, grid: Grid):
        self.grid = grid
        self.m = np.zeros(grid.shape, dtype=np.int8)
        # Which rows and columns changed when: a running count of changes and, per row and
        # per column, the count at its last change. A map exchange compares only the window
        # changed since the last one.
        self.changes = 0
        self.row_change = np.zeros(grid.ny, dtype=np.int64)
        self.col_change = np.zeros(grid.nx, dtype=np.int64)

    def _touch(self, rows: np.ndarray | slice, cols: np.ndarray | slice) -> None:
        self.changes += 1
        self.row_change[rows] = self.changes
        self.col_change[cols] = self.changes

    def rows_changed_since(self, changes: int) -> np.ndarray:
        """Rows modified after the map's change count was ``changes``."""
        return np.flatnonzero(self.row_change > changes)

    def window_changed_since(self, changes: int) -> tuple[slice, slice] | None:
        """Bounding box (rows, columns) of the cells modified after the count was ``changes``.

        Every such cell lies in a row and a column touched since, so in this box;
        ``None`` if nothing changed.
        """
        rows = np.flatnonzero(self.row_change > changes)
        if len(rows) == 0:
            return None
        cols = np.flatnonzero(self.col_change > changes)
        return slice(int(rows[0]), int(rows[-1]) + 1), slice(int(cols[0]), int(cols[-1]) + 1)

    def sense_disc(self, p: np.ndarray, r_s: float) -> int:
        """Cells with ``||x_{mu,nu} - p_i|| <= r_s`` become identified (Sec. 4.2, Fig. 2).

        Only the window around ``p`` is touched. Returns the number of cells that
        were unidentified before.
        """
        rows, cols, disc = self.grid.window(p, r_s)
        win = self.m[rows, cols]
        fresh = disc & (win == UNIDENTIFIED)
        n = int(fresh.sum())
        if n:
            win[fresh] = IDENTIFIED
            self._touch(
                rows.start + np.flatnonzero(fresh.any(axis=1)),
                cols.start + np.flatnonzero(fresh.any(axis=0)),
            )
        return n

    def occupy(self, points: np.ndarray) -> int:
        """Cells holding sensed obstacle points become occupied (Sec. 4.2); returns how many."""
        if len(points) == 0:
            return 0
        r, c = self.grid.cell_of(points)
        cells = np.unique(r * self.grid.nx + c)
        flat = self.m.reshape(-1)
        new = cells[flat[cells] != OCCUPIED]
        if len(new):
            flat[new] = OCCUPIED
            self._touch(new // self.grid.nx, new % self.grid.nx)
        return len(new)

    def occupy_mask(self, mask: np.ndarray) -> int:
        """Mark a whole mask occupied (a recognised obstacle's inside). Returns the count new."""
        new = mask & (self.m != OCCUPIED)
        fresh = int(np.count_nonzero(new))
        if fresh:
            self.m[new] = OCCUPIED
            self._touch(np.flatnonzero(new.any(axis=1)), np.flatnonzero(new.any(axis=0)))
        return fresh

    def merge(
        self, region: np.ndarray, rows: slice = slice(None), cols: slice = slice(None)
    ) -> int:
        """Join a received map region (the window ``rows`` x ``cols``) into M_i.

        Only the window is read and written. Returns the number of cells that changed.
        """
        mine = self.m[rows, cols]
        changed = newer(region, mine)
        n = int(np.count_nonzero(changed))
        if n:
            mine[changed] = region[changed]
            r0 = rows.indices(self.grid.ny)[0]
            c0 = cols.indices(self.grid.nx)[0]
            self._touch(
                r0 + np.flatnonzero(changed.any(axis=1)), c0 + np.flatnonzero(changed.any(axis=0))
            )
        return n

    def value_at(self, point: np.ndarray) -> int:
        """``m_i`` of the cell holding ``point``."""
        r, c = self.grid.cell_of(point)
        return int(self.m[r[0], c[0]])

    def known_fraction(self) -> float:
        """Fraction of cells identified or occupied."""
        return float(np.count_nonzero(self.m)) / self.m.size
