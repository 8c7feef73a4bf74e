"""The measurable boundary: what an ideal team could measure of an obstacle, and close.

A metric from the ground truth (docs/design.md, "Unclosable inside"),
never part of the method. The range sensor gives the closest point
of each obstacle within r_s (eq. 8), and an agent's centre keeps about d_o
from every obstacle (eq. 10). So the **measurable boundary** of an obstacle
is the set of its closest points, within r_s, from every position of
clearance at least d_o that the agents can reach (a lattice of ``lattice``
points per cell side). It is joined as the agents join their pooled points
(:func:`des_swarm.model.enclosure.proximity_cells`, ``max_gap``), plus the
chord of each concave corner of a polygon whose two sides both hold a
measured **foot** (a point strictly inside the side), when one reachable
position has both feet and the corner within r_s: the kite of
:func:`des_swarm.model.enclosure.corner_chord`, the method's one join
across boundary nobody measures (it takes the two sides to run straight to
their corner).

The inside cells of an obstacle that no agent can sense and that this
closure does not enclose are **unclosable inside**. A side of a notch that
is never a closest point from where an agent can go is not located by any
measurement. An L whose inner sides are shorter than d_o, for one: from
every reachable point the closest point of its bay is one of the two arm
tips, and a world where a channel as wide as the bay's mouth runs on
between the tips into a free chamber gives the same measurements, so
filling the inside would be a guess. Unlike
:func:`des_swarm.model.reachability.undeterminable_inside` this does not
need an unsensed free cell to show the gap. It is a bound, not a proof:
the agents' chords also join sides that are not adjacent (the lines of a
curved bay), and close some blobs that this rule leaves open.

Only non-convex polygons are examined: a circle's or a convex polygon's
sensed boundary closes round it (every side and vertex is a closest point
from d_o out). numpy and ``scipy``; the lattice is chunked.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from .enclosure import proximity_cells, segment_cells, window_fill
from .polygons import signed_area
from .reachability import CHUNK, reachable_in, unsensable_from
from .world import World


def reachable_positions(
    world: World,
    d_o: float,
    starts: np.ndarray,
    lattice: int = 2,
    near: np.ndarray | None = None,
    reach: np.ndarray | None = None,
) -> np.ndarray:
    """Points (k, 2) of a ``lattice`` x ``lattice`` lattice per cell, clearance >= d_o.

    Taken in and next to the cells an agent can reach from ``starts``
    (:func:`des_swarm.model.reachability.reachable_in`), and only in the cells
    of ``near`` (bool, grid shape) when given: the region is the agents' and
    the lattice finer than the cells. ``reach``: those reachable cells, if
    already computed.
    """
    g = world.grid
    cells = ndimage.binary_dilation(reachable_in(world, d_o, starts) if reach is None else reach)
    if near is not None:
        cells &= near
    off = (np.arange(lattice) + 0.5) / lattice - 0.5
    ox, oy = np.meshgrid(off, off)
    q = g.centres()[cells.ravel()][:, None, :] + g.cell * np.column_stack([ox.ravel(), oy.ravel()])
    q = q.reshape(-1, 2)
    if len(q) == 0:
        return q
    chunks = np.array_split(q, max(1, len(q) // CHUNK))
    cl = np.concatenate([world.clearance(c, cutoff=d_o) for c in chunks])
    return q[cl >= d_o]


def measurable_points(
    world: World, positions: np.ndarray, r_s: float, ks: list[int] | None = None
) -> dict[int, np.ndarray]:
    """Closest point of each obstacle (of ``ks``; all) from each position, where within ``r_s``.

    Eq. (8)'s sensed point, obstacle by obstacle (:meth:`World.closest_on`).
    """
    ks = range(world.n_obstacles) if ks is None else ks
    out: dict[int, list[np.ndarray]] = {int(k): [] for k in ks}
    for chunk in np.array_split(positions, max(1, len(positions) // 2048)):
        for k in out:
            out[k].append(world.closest_on(k, chunk, r_s)[1])
    return {k: np.concatenate(v) if v else np.zeros((0, 2)) for k, v in out.items()}


def corner_chords(
    vertices: np.ndarray, points: np.ndarray, positions: np.ndarray, r_s: float
) -> np.ndarray:
    """Chords (m, 2, 2) of the concave corners whose two sides both hold a measured foot.

    Each joins the feet nearest the corner, when one of ``positions`` has
    both and the corner within ``r_s``. A foot lies strictly inside its side:
    a sample at a vertex lies on both of that vertex's sides, and a chord
    between the far vertices of a corner's sides is a mouth, which no agent
    joins.
    """
    v = np.asarray(vertices, dtype=float)
    if signed_area(v) < 0:
        v = v[::-1]  # counter-clockwise: a concave corner turns clockwise
    chords = []
    for i in range(len(v)):
        a0, c, b1 = v[i - 1], v[i], v[(i + 1) % len(v)]
        e1, e2 = c - a0, b1 - c
        if e1[0] * e2[1] - e1[1] * e2[0] >= 0:
            continue
        ends = []
        for p0, p1 in ((a0, c), (c, b1)):
            d = p1 - p0
            length = float(np.hypot(*d))
            t = ((points - p0) @ d) / (d @ d)
            perp = np.abs((points - p0) @ np.array([-d[1], d[0]])) / length
            tol = 1e-6 / length
            on = points[(t > tol) & (t < 1 - tol) & (perp < 1e-6)]
            if len(on):
                ends.append(on[np.argmin(np.hypot(*(on - c).T))])
        if len(ends) < 2:
            continue
        a, b = ends
        kite = (np.hypot(*(positions - a).T) < r_s) & (np.hypot(*(positions - b).T) < r_s)
        if (kite & (np.hypot(*(positions - c).T) < r_s)).any():
            chords.append((a, b))
    return np.array(chords, dtype=float).reshape(-1, 2, 2)


def measurable_closure(
    world: World,
    k: int,
    positions: np.ndarray,
    points: np.ndarray,
    max_gap: float,
    r_s: float,
) -> tuple[np.ndarray, int]:
    """Cells the measurable boundary of obstacle ``k`` encloses (grid mask), and its chords.

    The boundary is ``points`` (:func:`measurable_points`) joined up to
    ``max_gap`` as the agents join theirs, plus :func:`corner_chords` for a polygon.
    """
    g = world.grid
    if len(points) < 3:
        return np.zeros(g.shape, dtype=bool), 0
    barrier = proximity_cells(points, g, max_gap)
    ob = world.cfg.obstacles[k]
    n_chords = 0
    if ob.kind == "polygon":
        ch = corner_chords(ob.vertices, points, positions, r_s)
        n_chords = len(ch)
        barrier |= segment_cells(points[:0], ch[:, 0], ch[:, 1], g)
    rr, cc = g.cell_of(points)
    rows = slice(max(int(rr.min()) - 2, 0), min(int(rr.max()) + 3, g.ny))
    cols = slice(max(int(cc.min()) - 2, 0), min(int(cc.max()) + 3, g.nx))
    return window_fill(np.zeros(g.shape, dtype=np.int8), barrier, rows, cols), n_chords


def unclosable_inside(
    world: World,
    d_o: float,
    r_s: float,
    starts: np.ndarray,
    max_gap: float,
    lattice: int = 2,
    reach: np.ndarray | None = None,
) -> np.ndarray:
    """Inside cells of non-convex polygons that no agent senses and no measurement closes.

    Args:
        world: The world (its ground truth and obstacles).
        d_o: Safe obstacle distance d_o (m).
        r_s: Sensing range r_s (m).
        starts: Agents' start positions (k, 2) in m.
        max_gap: The longest join of pooled points (``recognition.enclosure_max_gap``).
        lattice: Reachable positions per cell side.
        reach: :func:`des_swarm.model.reachability.reachable_in` of the same
            world, d_o and starts, if already computed (its exact clearances
            are the costly part).

    Returns:
        Bool mask, grid shape: cells of a non-convex obstacle, farther than r_s
        from every reachable point, that :func:`measurable_closure` of their
        obstacle does not enclose.
    """
    g = world.grid
    out = np.zeros(g.shape, dtype=bool)
    ks = world.nonconvex_obstacles
    if not ks:
        return out
    if reach is None:
        reach = reachable_in(world, d_o, starts)
    owner = world.obstacle_cells()
    deep = unsensable_from(reach, g.cell, r_s)
    ks = [k for k in ks if (deep & (owner == k)).any()]
    if not ks:
        return out
    # Positions that can measure these obstacles: within r_s (and a cell) of their cells.
    near = ndimage.distance_transform_edt(~np.isin(owner, ks), sampling=g.cell) <= r_s + g.cell
    positions = reachable_positions(world, d_o, starts, lattice, near, reach)
    measured = measurable_points(world, positions, r_s, ks)
    for k in ks:
        closed, _ = measurable_closure(world, k, positions, measured[k], max_gap, r_s)
        out |= (owner == k) & deep & ~closed
    return out
