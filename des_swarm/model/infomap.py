"""Information maps M_i and their lattice merge (paper Sec. 4.2).

A cell holds ``m_i(x_{mu,nu})``: 0 unidentified, 1 identified, -1 occupied.
Knowledge only grows, along the order unidentified < identified < occupied,
so merging two maps is the lattice **join** (the cell-wise maximum in that
order). The join is commutative, associative and idempotent: the merged map
does not depend on the order, repetition or delay of map messages.
"""

from __future__ import annotations

import mmap

import numpy as np

from .kernels import TILE, delta_tiles, delta_window, merge_window, touch_hits
from .kernels import sense_disc as _sense_disc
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


_NO_VIEW = np.zeros((0, 0, TILE, TILE), dtype=np.uint8)
_NO_TILES = np.zeros((0, 0), dtype=np.int64)


class PeerView:
    """What a peer is known to have: a map of the grid's shape, stored tile by tile.

    ``tiles[a, b]`` holds the ``TILE`` x ``TILE`` cells from row ``a * TILE`` and
    column ``b * TILE`` (the grid padded to whole tiles). A view is written only
    where maps were exchanged with that peer, and a large team holds thousands of
    views: stored tile by tile, the cells one exchange writes lie together, and
    the memory a view takes is the pages of the tiles written (see
    :func:`lazy_zeros`), not a page for every few rows the exchange crosses.
    """

    def __init__(self, shape: tuple[int, int]):
        self.shape = shape
        self.tiles = lazy_zeros((-(-shape[0] // TILE), -(-shape[1] // TILE), TILE, TILE))

    @classmethod
    def of(cls, grid: np.ndarray) -> PeerView:
        """A view holding the int8 map ``grid``."""
        view = cls(grid.shape)
        ny, nx = grid.shape
        padded = np.zeros((view.tiles.shape[0] * TILE, view.tiles.shape[1] * TILE), np.int8)
        padded[:ny, :nx] = grid
        view.tiles[:] = padded.reshape(view.tiles.shape[0], TILE, -1, TILE).swapaxes(1, 2)
        return view

    def grid(self) -> np.ndarray:
        """The view as an int8 map of the grid's shape (a copy)."""
        nty, ntx = self.tiles.shape[:2]
        full = self.tiles.swapaxes(1, 2).reshape(nty * TILE, ntx * TILE)
        return full[: self.shape[0], : self.shape[1]].copy()


def lazy_zeros(shape: tuple[int, ...]) -> np.ndarray:
    """An int8 array of zeros whose memory is taken only by the pages written.

    Large arrays live on an anonymous memory map (fresh zero pages until
    written): ``np.zeros`` gives that only while the allocator happens to map
    the block, not once freed blocks are reused.
    """
    size = int(np.prod(shape))
    if size >= 1 << 16:
        try:
            return np.frombuffer(mmap.mmap(-1, size), dtype=np.int8).reshape(shape)
        except OSError:  # out of memory maps: an ordinary array
            pass
    return np.zeros(shape, dtype=np.int8)


def join_into(m: np.ndarray, region: np.ndarray, rows: slice, cols: slice) -> None:
    """Join ``region`` into the window ``rows`` x ``cols`` of ``m``, in place (no bookkeeping)."""
    r0, c0 = _corner(m.shape, region.shape, rows, cols)
    hit_r = np.zeros(region.shape[0], dtype=np.bool_)
    hit_c = np.zeros(region.shape[1], dtype=np.bool_)
    merge_window(
        rank(m), _NO_VIEW, rank(np.ascontiguousarray(region)), r0, c0, hit_r, hit_c,
        _NO_TILES, 0, 1,
    )  # fmt: skip


def _corner(shape: tuple[int, ...], region: tuple[int, ...], rows: slice, cols: slice):
    """First row and column of the window ``rows`` x ``cols``, checked to fit ``region``."""
    r0, r1, dr = rows.indices(shape[0])
    c0, c1, dc = cols.indices(shape[1])
    if dr != 1 or dc != 1 or region != (r1 - r0, c1 - c0):
        raise ValueError(
            f"map region of shape {region} does not fit the window rows {rows.start}:"
            f"{rows.stop}, columns {cols.start}:{cols.stop} of a {shape[0]} x {shape[1]} map"
        )
    return r0, c0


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
        # The same per tile of TILE x TILE cells (for each change, the tiles of the box of
        # its rows and columns): a delta scans only the tiles changed since (:meth:`delta_since`).
        self.changes = 0
        self.row_change = np.zeros(grid.ny, dtype=np.int64)
        self.col_change = np.zeros(grid.nx, dtype=np.int64)
        self.tile_change = np.zeros((-(-grid.ny // TILE), -(-grid.nx // TILE)), dtype=np.int64)

    def _touch(self, rows: np.ndarray, cols: np.ndarray) -> None:
        """Record a change of the cells in ``rows`` x ``cols`` (index arrays, not empty)."""
        self.changes += 1
        self.row_change[rows] = self.changes
        self.col_change[cols] = self.changes
        t0, t1 = int(rows.min()) // TILE, int(rows.max()) // TILE + 1
        k0, k1 = int(cols.min()) // TILE, int(cols.max()) // TILE + 1
        self.tile_change[t0:t1, k0:k1] = self.changes

    def _touch_hits(
        self, r0: int, rows_hit: np.ndarray, c0: int, cols_hit: np.ndarray, box: bool = True
    ) -> None:
        """:meth:`_touch` of the flagged rows (from ``r0``) and columns (from ``c0``).

        ``box``: mark the tiles of their bounding box; False if the caller marked
        the changed tiles itself (with the count this call records).
        """
        self.changes += 1
        touch_hits(
            self.row_change, self.col_change, self.tile_change, self.changes,
            r0, rows_hit, c0, cols_hit, TILE, box,
        )  # fmt: skip

    def rows_changed_since(self, changes: int) -> np.ndarray:
        """Rows modified after the map's change count was ``changes``."""
        return np.flatnonzero(self.row_change > changes)

    def window_changed_since(self, changes: int) -> tuple[slice, slice] | None:
        """Bounding box (rows, columns) of the cells modified after the count was ``changes``.

        Every such cell lies in a row and a column touched since, so in this box;
        ``None`` if nothing changed. The count of an empty map is 0, so
        ``window_changed_since(0)`` is the box of every cell the map ever learnt
        (every write goes through the methods here, which record it).
        """
        rows = np.flatnonzero(self.row_change > changes)
        if len(rows) == 0:
            return None
        cols = np.flatnonzero(self.col_change > changes)
        return slice(int(rows[0]), int(rows[-1]) + 1), slice(int(cols[0]), int(cols[-1]) + 1)

    def sense_disc(self, p: np.ndarray, r_s: float) -> int:
        """Cells with ``||x_{mu,nu} - p_i|| <= r_s`` become identified (Sec. 4.2, Fig. 2).

        Only the window around ``p`` is touched (compiled: one pass, the test of
        ``Grid.window``). Returns the number of cells that were unidentified before.
        """
        rows, cols = self.grid.square(p, r_s)
        rows_hit = np.zeros(rows.stop - rows.start, dtype=np.bool_)
        cols_hit = np.zeros(cols.stop - cols.start, dtype=np.bool_)
        g = self.grid
        n = _sense_disc(
            self.m, rows.start, rows.stop, cols.start, cols.stop, g.xc, g.yc,
            float(p[0]), float(p[1]), float(r_s), rows_hit, cols_hit,
        )  # fmt: skip
        if n:
            self._touch_hits(rows.start, rows_hit, cols.start, cols_hit)
        return n

    def occupy(self, points: np.ndarray) -> int:
        """Cells holding sensed obstacle points become occupied (Sec. 4.2); returns how many."""
        if len(points) == 0:
            return 0
        r, c = self.grid.cell_of(points)
        cells = r * self.grid.nx + c
        if len(cells) > 1:  # one point (one obstacle in range) needs no sort
            cells = np.unique(cells)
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
        self,
        region: np.ndarray,
        rows: slice = slice(None),
        cols: slice = slice(None),
        also: PeerView | None = None,
    ) -> int:
        """Join a received map region (the window ``rows`` x ``cols``) into M_i.

        Only the window is read and written. ``also``: a view (what the sender is
        known to have) that the region is joined into as well, in the same pass.
        Returns the number of cells of M_i that changed.
        """
        r0, c0 = _corner(self.m.shape, region.shape, rows, cols)
        region = np.ascontiguousarray(region)
        rows_hit = np.zeros(region.shape[0], dtype=np.bool_)
        cols_hit = np.zeros(region.shape[1], dtype=np.bool_)
        view = _NO_VIEW if also is None else rank(also.tiles)
        n = merge_window(
            rank(self.m), view, rank(region), r0, c0, rows_hit, cols_hit,
            self.tile_change, self.changes + 1, TILE,
        )  # fmt: skip
        if n:  # the tiles of the changed cells carry count changes + 1 already
            self._touch_hits(r0, rows_hit, c0, cols_hit, box=False)
        return n

    def delta_since(
        self, view: PeerView, changes: int, tell_all: bool = False
    ) -> tuple[np.ndarray, int, int] | None:
        """:meth:`delta` over the tiles changed after the count was ``changes``.

        A map exchange's delta: after an exchange the peer's view holds every cell
        of M_i, so only cells changed since can be new to it, and they lie in the
        tiles changed since (``changes = 0``: every tile the map ever changed). The
        cost follows the changed tiles, not the grid.
        """
        region, a0, b0 = delta_tiles(
            rank(self.m), rank(view.tiles), self.tile_change, changes, tell_all
        )
        if region.size == 0:
            return None
        return region.view(np.int8), int(a0), int(b0)

    def delta(
        self, view: PeerView, window: tuple[slice, slice], tell_all: bool = False
    ) -> tuple[np.ndarray, int, int] | None:
        """What to send a peer known to have ``view``, and join it into ``view``.

        Args:
            view: What the peer is known to have; updated in place.
            window: The rows and columns to look at (e.g. :meth:`window_changed_since`).
            tell_all: Send every known cell of the window, not only those the view lacks.

        Returns:
            (region, first row, first column): the cells to tell, cut to their
            bounding box (0 elsewhere); ``None`` if there is nothing to tell.
        """
        rows, cols = window
        r0, r1, _ = rows.indices(self.grid.ny)
        c0, c1, _ = cols.indices(self.grid.nx)
        region, a0, b0 = delta_window(rank(self.m), rank(view.tiles), r0, r1, c0, c1, tell_all)
        if region.size == 0:
            return None
        return region.view(np.int8), int(a0), int(b0)

    def value_at(self, point: np.ndarray) -> int:
        """``m_i`` of the cell holding ``point``."""
        r, c = self.grid.cell_index(float(point[0]), float(point[1]))
        return int(self.m[r, c])

    def known_fraction(self) -> float:
        """Fraction of cells identified or occupied."""
        return float(np.count_nonzero(self.m)) / self.m.size
