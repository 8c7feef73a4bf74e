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

import math

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree

from .infomap import OCCUPIED, UNIDENTIFIED
from .recognition import Outbox, jump_shows_concave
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
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(pts) == 0:
        return np.zeros(grid.shape, dtype=bool)
    a, b = pts[:-1], pts[1:]
    keep = np.hypot(*(b - a).T) <= max_gap
    return segment_cells(pts, a[keep], b[keep], grid)


def segment_cells(points: np.ndarray, a: np.ndarray, b: np.ndarray, grid: Grid) -> np.ndarray:
    """Cells holding ``points`` or crossed by the segments ``a[j]``-``b[j]``.

    Each segment is sampled every quarter cell, so consecutive samples fall
    in 8-adjacent cells and a segment's cells are 8-connected.

    Args:
        points: Points whose cells are included, shape (k, 2).
        a: Segment starts, shape (s, 2).
        b: Segment ends, shape (s, 2).
        grid: The map's grid.

    Returns:
        Bool mask (grid shape).
    """
    out = np.zeros(grid.shape, dtype=bool)
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    a = np.asarray(a, dtype=float).reshape(-1, 2)
    b = np.asarray(b, dtype=float).reshape(-1, 2)
    length = np.hypot(*(b - a).T)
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
    if inside.any():
        rows, cols = grid.cell_of(samples[inside])
        out[rows, cols] = True
    return out


def proximity_cells(points: np.ndarray, grid: Grid, max_gap: float) -> np.ndarray:
    """Cells of unordered boundary points, every two of them at most ``max_gap`` apart joined.

    Pooled boundary points (:class:`des_swarm.model.recognition.BoundaryStore`,
    own and received) carry no order along the boundary. Joining every pair
    closer than ``max_gap`` needs none: along a densely sampled stretch it
    joins neighbours, as :func:`trace_cells` would; across the boundary it
    joins only parts less than ``max_gap`` apart, which a ``max_gap`` below
    the narrowest notch never does. Pairs from a k-d tree
    (``scipy.spatial.cKDTree.query_pairs``).
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(pts) < 2:
        return segment_cells(pts, pts[:0], pts[:0], grid)
    pairs = cKDTree(pts).query_pairs(max_gap, output_type="ndarray")
    return segment_cells(pts, pts[pairs[:, 0]], pts[pairs[:, 1]], grid)


def corner_chord(
    p: np.ndarray, q: np.ndarray, r_s: float, tol: float = 1e-6, one_foot: bool = True
) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """The chord of a jump of the closest point at a concave corner, or None (a mouth).

    Four consecutive samples of one agent and one obstacle, agent positions
    ``p[0..3]`` and closest points ``q[0..3]``, the closest point jumping
    between samples 1 and 2 (docs/design.md, "Circumnavigation round concave
    corners and bays", step 1). It is a **concave corner** when:

    - before the jump, q[1] is a foot on a straight side and q[0] lies on that
      side's line: ``q[1] - q[0]`` is perpendicular to q[1]'s normal
      ``(p - q) / |p - q|`` and the closest point did not jump between them
      (it moved no farther than the agent), so the side's line is known; the
      same after the jump for q[2] (the foot) and q[3]. q[0] may be the
      side's far vertex: an agent rounding a short arm (a plus's, 7 m against
      d_tan = 7 m) sees the foot for one sample only. ``one_foot = False``
      (``recognition.chord_one_foot``) asks for two feet of one normal on
      each side instead, as before stop 21;
    - each of q[1], q[2] lies on the free side of the other's line (the sides
      turn towards the free space: a reflex corner of the obstacle);
    - the closest point moved towards the corner C, the two lines'
      intersection, before the jump and away from it after;
    - the kite p[2], q[1], C, q[2] lies within ``r_s`` of p[2], so every
      cell of the pocket between the chord and C was sensed (identified,
      never filled). ``r_s = inf`` skips this test (the caller then asks its
      map, :func:`pocket_known`).

    A jump off a vertex (the closest point fixed while the agent goes round
    it: the mouth of a bay or a notch) fails the first test, and its chord is
    never joined. The test cannot tell a corner from a notch whose far wall
    stands exactly in line with the near side's line beyond a mouth narrower
    than the following distance (docs/design.md).

    Returns:
        (q[1], q[2], C) or None.
    """
    p = np.asarray(p, dtype=float)
    q = np.asarray(q, dtype=float)
    n = p - q
    d = np.hypot(n[:, 0], n[:, 1])
    if d.min() <= tol:
        return None
    n = n / d[:, None]
    for i, j, f in ((0, 1, 1), (2, 3, 2)):  # one straight side before, one after
        step = q[j] - q[i]
        if float(np.hypot(*step)) <= tol or abs(float(step @ n[f])) > tol:
            return None
        if not one_foot and float(n[i] @ n[j]) < 1.0 - 1e-9:
            return None  # two feet of one normal
        if jump_shows_concave(p[i], q[i], p[j], q[j]):
            return None  # the closest point jumped between the two samples of one side
    a, b = q[1], q[2]
    if float((b - a) @ n[1]) <= tol or float((a - b) @ n[2]) <= tol:
        return None  # not turning towards the free side
    t1 = np.array([-n[1][1], n[1][0]])
    t2 = np.array([-n[2][1], n[2][0]])
    det = t1[0] * t2[1] - t1[1] * t2[0]
    if abs(det) <= tol:
        return None
    s = ((b[0] - a[0]) * t2[1] - (b[1] - a[1]) * t2[0]) / det
    c = a + s * t1
    if float((c - a) @ (q[1] - q[0])) <= 0.0 or float((b - c) @ (q[3] - q[2])) <= 0.0:
        return None  # moving towards C before the jump, away from it after
    if max(float(np.hypot(*(x - p[2]))) for x in (a, b, c)) >= r_s:
        return None  # part of the pocket beyond sensing range
    return a.copy(), b.copy(), c


def window_fill(
    m: np.ndarray,
    barrier: np.ndarray,
    rows: slice,
    cols: slice,
    exclude: np.ndarray | None = None,
) -> np.ndarray:
    """:func:`enclosure_fill` of one obstacle's barrier alone, inside a window of the map.

    The window's border counts as the outside, so the window must hold the
    whole barrier with a margin of a cell; only the barrier (not every
    occupied cell of the map) closes loops, so no loop is closed between two
    obstacles. Cells of ``exclude`` (e.g. :func:`pocket_cells`) are never
    filled. Returns a grid-shape mask.
    """
    out = np.zeros(m.shape, dtype=bool)
    out[rows, cols] = enclosed(barrier[rows, cols]) & (m[rows, cols] == UNIDENTIFIED)
    if exclude is not None:
        out &= ~exclude
    return out


def mouth_view(a: np.ndarray, b: np.ndarray, p: np.ndarray, d_o: float) -> np.ndarray:
    """The point nearest a narrow mouth a-b that an agent's centre can reach.

    An agent keeps at least ``d_o`` from both corners (eq. 10), so on the
    mouth's bisector, on the side of ``p`` (where the agent saw it), it gets no
    closer to the mouth's line than ``h = sqrt(d_o^2 - (|a b| / 2)^2)``. From
    there it senses farthest into the notch (its disc of radius r_s, Sec. 4.2).
    Needs ``|a b| < 2 d_o``.
    """
    a, b, p = (np.asarray(x, dtype=float) for x in (a, b, p))
    mid, half = 0.5 * (a + b), 0.5 * float(np.hypot(*(b - a)))
    n = np.array([a[1] - b[1], b[0] - a[0]]) / (2.0 * half)
    if (p - mid) @ n < 0:
        n = -n
    return mid + np.sqrt(max(d_o * d_o - half * half, 0.0)) * n


POCKET_REACH = 2.0
"""How far out (in r_s) the corner of a jump may lie when its pocket must be identified instead
(``recognition.chord_pocket_known``): two sides' lines that meet farther away are walls near
parallel (a notch, or the two arms of a U), not a corner. A right-angled corner passed at
9.5 m lies 13.4 m away; a 60 degree wedge passed at 9 m, 18 m."""


def corner_view(chord: np.ndarray, d_o: float) -> np.ndarray | None:
    """The point d_o from both sides of a concave corner, on its bisector, in the free wedge.

    ``chord`` is (a, b, c) of :func:`corner_chord`: a and b on the two sides,
    c the corner. For a free wedge of angle phi the point lies ``d_o /
    sin(phi / 2)`` from c (8.5 m for a right angle at d_o = 6 m), where an
    agent's disc of radius r_s reaches the cells next to the corner that one
    following at d_tan misses. None for a degenerate wedge.
    """
    a, b, c = (np.asarray(x, dtype=float) for x in chord)
    la, lb = float(np.hypot(*(a - c))), float(np.hypot(*(b - c)))
    if la < 1e-9 or lb < 1e-9:
        return None
    ua, ub = (a - c) / la, (b - c) / lb
    u = ua + ub
    half = 0.5 * math.acos(float(np.clip(ua @ ub, -1.0, 1.0)))
    if float(np.hypot(*u)) < 1e-9 or half < 1e-3:
        return None
    return c + (d_o / math.sin(half)) * u / float(np.hypot(*u))


def sensed_from(
    cells: np.ndarray, boundary: np.ndarray, mouth_views: np.ndarray, d_o: float, r_s: float
) -> tuple[np.ndarray, np.ndarray]:
    """Where an agent can stand to sense each of ``cells`` (k, 2), if anywhere known.

    Two kinds of point are known to have clearance d_o (eq. 10 holds an agent
    there, and its disc of radius r_s reaches a cell within r_s, Sec. 4.2):

    - a narrow mouth's :func:`mouth_view` (``mouth_views``, (m, 2));
    - a point d_o out from the sensed boundary point q nearest the cell, along
      the direction from the cell through q: for a cell inside the obstacle
      that is q's outward normal. Taken when the cell lies within r_s - d_o
      of q (then within r_s of the point). A concave stretch may hold the
      point closer than d_o to another part; the agent then stops short and
      sets the target aside (``recalc.progress_timeout``).

    Returns:
        (views (k, 2), found (k,) bool): a mouth's view first, else the
        boundary's; ``found`` false where neither is within reach.
    """
    cells = np.asarray(cells, dtype=float).reshape(-1, 2)
    views = np.zeros_like(cells)
    found = np.zeros(len(cells), dtype=bool)
    if len(cells) == 0:
        return views, found
    if len(boundary):
        d, j = cKDTree(boundary).query(cells)
        near = (d <= r_s - d_o) & (d > 0)
        q = boundary[j[near]]
        views[near] = q + d_o * (q - cells[near]) / d[near, None]
        found |= near
    if len(mouth_views):
        mv = np.asarray(mouth_views, dtype=float).reshape(-1, 2)
        d = np.hypot(cells[:, None, 0] - mv[None, :, 0], cells[:, None, 1] - mv[None, :, 1])
        near = d.min(axis=1) <= r_s
        views[near] = mv[d[near].argmin(axis=1)]
        found |= near
    return views, found


def pocket_known(m: np.ndarray, grid: Grid, chord: tuple[np.ndarray, ...]) -> bool:
    """Whether every cell of a chord's pocket (:func:`pocket_cells`) is identified on ``m``.

    The test that replaces :func:`corner_chord`'s kite when the corner lies
    farther than r_s from the jump: the pocket is free space for a true
    corner, and sensed by whoever identified it, so no fill can claim a
    free cell there (``recognition.chord_pocket_known``; docs/design.md).
    """
    pocket = pocket_cells(grid, np.asarray(chord, dtype=float).reshape(1, 3, 2))
    return not bool((m[pocket] == UNIDENTIFIED).any())


STRAIGHT_TOL = 0.05
"""How far (m) a pooled point may lie off a side's line and the side still count as straight."""


def straight_sides(chord: np.ndarray, points: np.ndarray, length: float) -> bool:
    """Whether both sides of a corner chord are measured straight up to their feet.

    ``chord`` is (a, b, C) (:func:`corner_chord`); ``points`` the obstacle's
    pooled boundary points. A side is straight when the points within
    ``length`` of its foot, on the far side from C, reach at least half that
    far and all lie within :data:`STRAIGHT_TOL` of the line from the foot to
    C. Then the side is taken to run straight on to C, as the chord's corner
    assumes; a side already bending behind its foot may bend again before C
    (``recognition.pocket_margin``).
    """
    a, b, c = np.asarray(chord, dtype=float).reshape(3, 2)
    for foot in (a, b):
        u = foot - c
        n = float(np.hypot(*u))
        if n <= 1e-9:
            return False
        u = u / n
        rel = points - foot
        along = rel @ u
        near = (np.hypot(rel[:, 0], rel[:, 1]) <= length) & (along >= -STRAIGHT_TOL)
        if not near.any() or float(along[near].max()) < 0.5 * length:
            return False
        off = np.abs(rel[near, 0] * u[1] - rel[near, 1] * u[0])
        if float(off.max()) > STRAIGHT_TOL:
            return False
    return True


def pocket_cells(grid: Grid, chords: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """Cells whose centre lies in the pocket (triangle a, b, corner) of any of ``chords``.

    Joining a concave-corner chord a-b (:func:`corner_chord`) cuts off the
    pocket between the chord and the corner: free cells, which the agent that
    saw the jump sensed. An agent that received the chord may not have
    received those sensed cells (a lost map message), so its fill leaves them
    out.

    The corner is where the two sides' lines meet; a side that bends away
    from the free space beyond the last foot (a blob's, or a polygon's next
    edge) leaves free cells just outside the triangle. ``margin`` (m) widens
    the pocket to every centre within that distance of the triangle
    (``recognition.pocket_margin``, for the chords whose sides are not
    :func:`straight_sides`; docs/design.md).

    Args:
        grid: The map's grid.
        chords: (n, 3, 2): each chord's ends a, b and its corner.
        margin: How far beyond the triangle a centre still counts (m).

    Returns:
        Bool mask (grid shape).
    """
    out = np.zeros(grid.shape, dtype=bool)
    for tri in np.asarray(chords, dtype=float).reshape(-1, 3, 2):
        lo, hi = tri.min(axis=0) - margin, tri.max(axis=0) + margin
        c0 = max(int(np.floor((lo[0] - grid.x0) / grid.cell)), 0)
        c1 = min(int(np.ceil((hi[0] - grid.x0) / grid.cell)) + 1, grid.nx)
        r0 = max(int(np.floor((lo[1] - grid.y0) / grid.cell)), 0)
        r1 = min(int(np.ceil((hi[1] - grid.y0) / grid.cell)) + 1, grid.ny)
        if c1 <= c0 or r1 <= r0:
            continue
        x = grid.xc[None, c0:c1]
        y = grid.yc[r0:r1, None]
        e1, e2 = tri[1] - tri[0], tri[2] - tri[0]
        sign = 1.0 if e1[0] * e2[1] - e1[1] * e2[0] >= 0 else -1.0
        inside = np.ones((r1 - r0, c1 - c0), dtype=bool)
        for k in range(3):
            p, q = tri[k], tri[(k + 1) % 3]
            inside &= sign * ((q[0] - p[0]) * (y - p[1]) - (q[1] - p[1]) * (x - p[0])) >= -1e-9
            if margin > 0:
                d = q - p
                t = np.clip(((x - p[0]) * d[0] + (y - p[1]) * d[1]) / max(d @ d, 1e-12), 0, 1)
                near = np.hypot(x - p[0] - t * d[0], y - p[1] - t * d[1]) <= margin
                out[r0:r1, c0:c1] |= near
        out[r0:r1, c0:c1] |= inside
    return out


class ChordStore:
    """Segments a-b of every obstacle with a third point c, own and received: (a, b, c).

    The concave-corner chords (c the corner, :func:`corner_chord`) and the
    narrow mouths (c the :func:`mouth_view`). A chord is stored once (keyed by
    its ends on a ``spacing`` lattice); ``outbox`` holds those to be sent on,
    read by :meth:`take_fresh` or :meth:`take_since`, as
    :class:`des_swarm.model.recognition.BoundaryStore` does for points.
    """

    def __init__(self, spacing: float):
        if not spacing > 0:
            raise ValueError(f"spacing must be > 0, got {spacing}")
        self.spacing = spacing
        self._keys: dict[int, set[tuple[int, int, int, int]]] = {}
        self._chords: dict[int, list[np.ndarray]] = {}
        self.outbox = Outbox()
        self.fresh_cursor: dict[int, int] = {}  # the broadcast's cursor (take_fresh)
        self.version: dict[int, int] = {}

    def add(self, k: int, chords: np.ndarray, relay: bool = True) -> int:
        """Store the chords ((n, 3, 2): a, b, corner) of obstacle ``k`` not yet known."""
        keys = self._keys.setdefault(k, set())
        added = 0
        for tri in np.asarray(chords, dtype=float).reshape(-1, 3, 2):
            key = tuple(int(v) for v in np.floor(tri[:2].reshape(-1) / self.spacing))
            if key in keys:
                continue
            keys.add(key)
            self._chords.setdefault(k, []).append(tri.copy())
            if relay:
                self.outbox.put(k, tri.copy())
            added += 1
        if added:
            self.version[k] = self.version.get(k, 0) + 1
        return added

    def chords(self, k: int) -> np.ndarray:
        """All chords of obstacle ``k``, shape (n, 3, 2)."""
        return np.array(self._chords.get(k, []), dtype=float).reshape(-1, 3, 2)

    def take_since(
        self, cursor: dict[int, int], until: dict[int, int] | None = None
    ) -> dict[int, np.ndarray]:
        """The outbox's chords past ``cursor`` (up to ``until``), by obstacle; the cursor moves."""
        return {
            k: np.array(v, dtype=float).reshape(-1, 3, 2)
            for k, v in self.outbox.since(cursor, until).items()
        }

    def take_fresh(self) -> dict[int, np.ndarray]:
        """The chords put in the outbox since the last call, by obstacle (the broadcast)."""
        return self.take_since(self.fresh_cursor)
