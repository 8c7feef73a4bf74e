"""Compiled kernels: the physics step and the agents' sensing, targets and map deltas.

Physics: contacts, neighbours, control law, integration. Agents: target
selection, disc sensing, map deltas and merges (last sections).

The same arithmetic as the array functions of :mod:`des_swarm.model.world`
(``World.contacts``) and :mod:`des_swarm.model.control` (``control_input``),
written as loops over agents and compiled once by numba (``cache=True``, so
later processes load the machine code from ``__pycache__``). The array
functions stay the reference: ``tests/test_kernels.py`` checks that both give
the same numbers. The loops visit the terms of each agent's sums in the order
the array code adds them (neighbours and obstacle columns by ascending index),
so the two agree to rounding of the elementary functions.

Neighbour queries go through a cell list (cells of side ``neighbour_range``,
agents sorted by cell, each agent looks at the 3 x 3 cells round its own), so
one step costs O(n) at constant density instead of the (n, n) distance matrix.
Small teams (:data:`BRUTE_FORCE`) use the plain double loop.

The agent kernels are the inner loops of :func:`des_swarm.model.targeting.select`
(:func:`best_cell`, against the array ``targeting._best``) and of
:class:`des_swarm.model.infomap.InformationMap` (:func:`sense_disc`,
:func:`delta_window`, :func:`delta_tiles`, :func:`merge_window`); they give
the same cells, in the same order, as the array code they replace.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

BRUTE_FORCE = 48
"""Teams up to this size test every pair: cheaper than sorting them into cells."""


@njit(cache=True)
def _cells(p, size):
    """Cell list: agents sorted by cell; returns (order, start, ncx, ncy, x0, y0, size).

    ``order[start[c]:start[c + 1]]`` are the agents in cell c (row-major). The
    cell side is at least ``size`` and grows if the grid would exceed 4 n cells.
    """
    n = p.shape[0]
    x0 = p[0, 0]
    y0 = p[0, 1]
    x1 = x0
    y1 = y0
    for i in range(1, n):
        x0 = min(x0, p[i, 0])
        x1 = max(x1, p[i, 0])
        y0 = min(y0, p[i, 1])
        y1 = max(y1, p[i, 1])
    size = max(size, 1e-9)
    while (int((x1 - x0) / size) + 1) * (int((y1 - y0) / size) + 1) > 4 * n + 16:
        size *= 2.0
    ncx = int((x1 - x0) / size) + 1
    ncy = int((y1 - y0) / size) + 1
    cell = np.empty(n, dtype=np.int64)
    count = np.zeros(ncx * ncy + 1, dtype=np.int64)
    for i in range(n):
        cx = min(int((p[i, 0] - x0) / size), ncx - 1)
        cy = min(int((p[i, 1] - y0) / size), ncy - 1)
        cell[i] = cy * ncx + cx
        count[cell[i] + 1] += 1
    for c in range(ncx * ncy):
        count[c + 1] += count[c]
    start = count.copy()
    order = np.empty(n, dtype=np.int64)
    fill = count[:-1].copy()
    for i in range(n):  # ascending i within each cell
        order[fill[cell[i]]] = i
        fill[cell[i]] += 1
    return order, start, ncx, ncy, x0, y0, size


@njit(cache=True)
def _neighbours(p, i, r2, order, start, ncx, ncy, x0, y0, size, buf):
    """Agents j != i with ``||p_j - p_i||^2 < r2``, ascending, into ``buf``; returns the count."""
    cx = min(int((p[i, 0] - x0) / size), ncx - 1)
    cy = min(int((p[i, 1] - y0) / size), ncy - 1)
    m = 0
    for yy in range(max(cy - 1, 0), min(cy + 2, ncy)):
        for xx in range(max(cx - 1, 0), min(cx + 2, ncx)):
            c = yy * ncx + xx
            for s in range(start[c], start[c + 1]):
                j = order[s]
                if j == i:
                    continue
                dx = p[j, 0] - p[i, 0]
                dy = p[j, 1] - p[i, 1]
                if dx * dx + dy * dy < r2:
                    buf[m] = j
                    m += 1
    # insertion sort: the array code sums the pairs by ascending j
    for a in range(1, m):
        x = buf[a]
        b = a - 1
        while b >= 0 and buf[b] > x:
            buf[b + 1] = buf[b]
            b -= 1
        buf[b + 1] = x
    return m


@njit(cache=True)
def min_pair_distance2(p, r):
    """Smallest squared distance between two agents (inf for fewer than two)."""
    n = p.shape[0]
    best = np.inf
    if n < 2:
        return best
    if n > BRUTE_FORCE:
        order, start, ncx, ncy, x0, y0, size = _cells(p, r)
        buf = np.empty(n, dtype=np.int64)
        for i in range(n):
            m = _neighbours(p, i, r * r, order, start, ncx, ncy, x0, y0, size, buf)
            for a in range(m):
                j = buf[a]
                dx = p[j, 0] - p[i, 0]
                dy = p[j, 1] - p[i, 1]
                best = min(best, dx * dx + dy * dy)
        if best < np.inf:
            return best
    for i in range(n):  # small team, or no pair within r: every pair
        for j in range(i + 1, n):
            dx = p[j, 0] - p[i, 0]
            dy = p[j, 1] - p[i, 1]
            best = min(best, dx * dx + dy * dy)
    return best


@njit(cache=True)
def contacts(p, cc, cr, ea, ed, bc, br, bounds, walls, cutoff, point, normal, dist, mu):
    """``World.contacts`` into preallocated (n, k, ...) arrays (columns: circles, polygons, walls).

    ``ea``, ``ed``: padded polygon edge starts and vectors (P, E, 2); ``bc``, ``br``:
    the polygons' bounding circles (broad phase: an agent farther than ``cutoff``
    from every one gets their lower bounds and NaN points).
    """
    n = p.shape[0]
    nc = cr.shape[0]
    npoly = ea.shape[0]
    ne = ea.shape[1]
    for i in range(n):
        px = p[i, 0]
        py = p[i, 1]
        for k in range(nc):
            dx = px - cc[k, 0]
            dy = py - cc[k, 1]
            nd = math.sqrt(dx * dx + dy * dy)
            ax = dx / nd
            ay = dy / nd
            normal[i, k, 0] = ax
            normal[i, k, 1] = ay
            point[i, k, 0] = cc[k, 0] + ax * cr[k]
            point[i, k, 1] = cc[k, 1] + ay * cr[k]
            dist[i, k] = nd - cr[k]
            mu[i, k] = cr[k] / nd
        if npoly:
            near = False
            for q in range(npoly):
                dx = px - bc[q, 0]
                dy = py - bc[q, 1]
                if math.sqrt(dx * dx + dy * dy) - br[q] < cutoff:
                    near = True
            for q in range(npoly):
                col = nc + q
                mu[i, col] = 1.0
                if not near:
                    dx = px - bc[q, 0]
                    dy = py - bc[q, 1]
                    point[i, col, 0] = np.nan
                    point[i, col, 1] = np.nan
                    normal[i, col, 0] = np.nan
                    normal[i, col, 1] = np.nan
                    dist[i, col] = math.sqrt(dx * dx + dy * dy) - br[q]
                    continue
                best = np.inf
                bx = 0.0
                by = 0.0
                inside = True
                for e in range(ne):
                    rx = px - ea[q, e, 0]
                    ry = py - ea[q, e, 1]
                    vx = ed[q, e, 0]
                    vy = ed[q, e, 1]
                    t = (rx * vx + ry * vy) / (vx * vx + vy * vy)
                    t = min(max(t, 0.0), 1.0)
                    fx = rx - t * vx
                    fy = ry - t * vy
                    d2 = fx * fx + fy * fy
                    if d2 < best:  # first minimum, as argmin
                        best = d2
                        bx = fx
                        by = fy
                    if not vx * ry - vy * rx > 0:
                        inside = False
                d = math.sqrt(best)
                sign = -1.0 if inside else 1.0
                scale = sign / max(d, 1e-12)
                point[i, col, 0] = px - bx
                point[i, col, 1] = py - by
                normal[i, col, 0] = bx * scale
                normal[i, col, 1] = by * scale
                dist[i, col] = sign * d
        if walls:
            w = nc + npoly
            for k in range(4):
                point[i, w + k, 0] = px
                point[i, w + k, 1] = py
                normal[i, w + k, 0] = 0.0
                normal[i, w + k, 1] = 0.0
                mu[i, w + k] = 1.0
            point[i, w, 0] = bounds[0, 0]
            point[i, w + 1, 0] = bounds[1, 0]
            point[i, w + 2, 1] = bounds[0, 1]
            point[i, w + 3, 1] = bounds[1, 1]
            normal[i, w, 0] = 1.0
            normal[i, w + 1, 0] = -1.0
            normal[i, w + 2, 1] = 1.0
            normal[i, w + 3, 1] = -1.0
            dist[i, w] = px - bounds[0, 0]
            dist[i, w + 1] = bounds[1, 0] - px
            dist[i, w + 2] = py - bounds[0, 1]
            dist[i, w + 3] = bounds[1, 1] - py


@njit(cache=True)
def nearest_obstacle(dist, columns, out_k, out_d):
    """Per agent, the obstacle column (among ``columns``) with the smallest distance (first).

    Returns the smallest of those distances over all agents.
    """
    low = np.inf
    for i in range(dist.shape[0]):
        best = np.inf
        kk = -1
        for c in columns:
            if kk < 0 or dist[i, c] < best:
                best = dist[i, c]
                kk = c
        out_k[i] = kk
        out_d[i] = best
        low = min(low, best)
    return low


@njit(cache=True)
def travel(p, step, bounds, distance):
    """Add each step length to ``distance``; return how far any agent is outside the area."""
    out = -np.inf
    for i in range(p.shape[0]):
        distance[i] += math.hypot(step[i, 0], step[i, 1])
        for a in range(2):
            out = max(out, bounds[0, a] - p[i, a], p[i, a] - bounds[1, a])
    return out


@njit(cache=True)
def _bump(z, h):
    s = min(max((z - h) / (1.0 - h), 0.0), 1.0)
    return 0.5 * (1.0 + math.cos(math.pi * s))


@njit(cache=True)
def _phi(z, d, h):
    x = z - d
    return _bump(z / d, h) * (x / math.sqrt(1.0 + x * x) - 1.0)


@njit(cache=True)
def _bounded(ux, uy, u_max):
    norm = math.hypot(ux, uy)
    s = min(1.0, u_max / max(norm, 1e-300))
    return ux * s, uy * s


@njit(cache=True)
def control_step(
    p, v, ref, tangential, failed, point, normal, dist, mu, gains, nb_range, r_s, c_n, dt, step
):
    """One semi-implicit Euler step of eq. (6) for every agent, in place.

    ``u_i = u_alpha + u_beta + u_gamma`` exactly as ``control.control_input``;
    then ``v += u dt`` (failed agents held at rest), ``step = v dt``, ``p += step``.
    ``gains``: eps, h_alpha, h_beta, d_alpha, d_beta, r_alpha, c1_alpha, c2_alpha,
    c1_beta, c2_beta, c1_gamma, c2_gamma, u_max (the fields of ``Gains``, in order).
    """
    eps, h_a, h_b, d_a, d_b, r_a = gains[0], gains[1], gains[2], gains[3], gains[4], gains[5]
    c1a, c2a, c1b, c2b, c1g, c2g, u_max = (
        gains[6],
        gains[7],
        gains[8],
        gains[9],
        gains[10],
        gains[11],
        gains[12],
    )
    n = p.shape[0]
    k = dist.shape[1]
    r2 = nb_range * nb_range
    u = np.empty((n, 2))
    buf = np.empty(n, dtype=np.int64)
    brute = n <= BRUTE_FORCE
    if not brute:
        order, start, ncx, ncy, x0, y0, size = _cells(p, nb_range)
    for i in range(n):
        if brute:
            m = 0
            for j in range(n):
                if j != i:
                    dx = p[j, 0] - p[i, 0]
                    dy = p[j, 1] - p[i, 1]
                    if dx * dx + dy * dy < r2:
                        buf[m] = j
                        m += 1
        else:
            m = _neighbours(p, i, r2, order, start, ncx, ncy, x0, y0, size, buf)
        ax = 0.0
        ay = 0.0
        for a in range(m):  # eq. (9)
            j = buf[a]
            zx = p[j, 0] - p[i, 0]
            zy = p[j, 1] - p[i, 1]
            zs = (math.sqrt(1.0 + eps * (zx * zx + zy * zy)) - 1.0) / eps
            den = 1.0 + eps * zs
            f1 = c1a * _phi(zs, d_a, h_a)
            f2 = c2a * _bump(zs / r_a, h_a)
            ax += f1 * (zx / den) + f2 * (v[j, 0] - v[i, 0])
            ay += f1 * (zy / den) + f2 * (v[j, 1] - v[i, 1])
        bx = 0.0
        by = 0.0
        for c in range(k):  # eq. (10), the points within r_s
            if not dist[i, c] < r_s:
                continue
            along = normal[i, c, 0] * v[i, 0] + normal[i, c, 1] * v[i, 1]
            hx = mu[i, c] * (v[i, 0] - along * normal[i, c, 0])
            hy = mu[i, c] * (v[i, 1] - along * normal[i, c, 1])
            zx = point[i, c, 0] - p[i, 0]
            zy = point[i, c, 1] - p[i, 1]
            zs = (math.sqrt(1.0 + eps * (zx * zx + zy * zy)) - 1.0) / eps
            den = 1.0 + eps * zs
            f1 = c1b * _phi(zs, d_b, h_b)
            f2 = c2b * _bump(zs / d_b, h_b)
            bx += f1 * (zx / den) + f2 * (hx - v[i, 0])
            by += f1 * (zy / den) + f2 * (hy - v[i, 1])
        if tangential[i]:  # eq. (21)
            dx = p[i, 0] - ref[i, 0]
            dy = p[i, 1] - ref[i, 1]
            norm = max(math.hypot(dx, dy), 1e-12)
            gx, gy = _bounded(
                -c1g * c_n * dx / norm - c2g * v[i, 0],
                -c1g * c_n * dy / norm - c2g * v[i, 1],
                u_max,
            )
        else:  # eq. (13)
            gx, gy = _bounded(
                -c1g * (p[i, 0] - ref[i, 0]) - c2g * v[i, 0],
                -c1g * (p[i, 1] - ref[i, 1]) - c2g * v[i, 1],
                u_max,
            )
        u[i, 0] = ax + bx + gx
        u[i, 1] = ay + by + gy
    for i in range(n):
        if failed[i]:
            v[i, 0] = 0.0
            v[i, 1] = 0.0
        else:
            v[i, 0] += u[i, 0] * dt
            v[i, 1] += u[i, 1] * dt
        step[i, 0] = v[i, 0] * dt
        step[i, 1] = v[i, 1] * dt
        p[i, 0] += step[i, 0]
        p[i, 1] += step[i, 1]


@njit(cache=True)
def absorb(m, tile_change, since, tile, team, tile_known):
    """Join the tiles of one map changed after change count ``since`` into the team map.

    ``m`` and ``team`` are maps viewed as uint8 (the lattice order of
    ``infomap.rank``, so the join is a maximum); ``tile_known`` (tiles of
    ``tile`` x ``tile`` cells) holds the map's known cells per tile and is
    brought up to date. Returns the map's known cells in all.
    """
    ny, nx = m.shape
    nty, ntx = tile_change.shape
    total = 0
    for ta in range(nty):
        for tb in range(ntx):
            if tile_change[ta, tb] > since:
                known = 0
                for r in range(ta * tile, min((ta + 1) * tile, ny)):
                    for c in range(tb * tile, min((tb + 1) * tile, nx)):
                        x = m[r, c]
                        if x != 0:
                            known += 1
                        if x > team[r, c]:
                            team[r, c] = x
                tile_known[ta, tb] = known
            total += tile_known[ta, tb]
    return total


# -- target selection (eqs. 14-16) ------------------------------------------------------------
@njit(cache=True)
def best_cell(m, r0, r1, c0, c1, xc, yc, p, p_t, neighbours, exclude, exclude_radius, r_s, k1, k2):
    """Best unidentified cell of the window ``m[r0:r1, c0:c1]``, as ``targeting._best``.

    At each relaxation level (0: X~_i, far from the agent, in its Voronoi cell
    and outside the excluded discs; 1: far and not excluded; 2: not excluded;
    3: far; 4: any) the cell of least cost ``k1 ||p - x|| + k2 ||p_t - x||``,
    the first in row-major order among equals (the order of ``np.nonzero``).
    Returns (level, cost, x, y) of the strictest level that has a cell, level -1
    if the window holds no unidentified cell.

    The rows are visited from the agent's row outwards. Every level's best is at
    most level 0's (level 0's cells are in every level's set), and a cell's cost
    is at least ``k1 |x - px|`` and ``k1 |y - py|``; so once level 0 has a cell,
    cells and rows beyond that bound cannot change any level and are not looked
    at. Exclusion and the Voronoi cell are tested only for a cell that beats the
    best of a level they decide. The result is that of the full row-major pass.
    """
    best = np.full(5, np.inf)
    bidx = np.zeros(5, dtype=np.int64)
    bx = np.zeros(5)
    by = np.zeros(5)
    found = np.zeros(5, dtype=np.bool_)
    beats = np.zeros(5, dtype=np.bool_)
    px, py, tx, ty = p[0], p[1], p_t[0], p_t[1]
    width = m.shape[1]
    # The agent's row (clipped to the window), then alternately the nearest row below
    # and above: |y - py| grows on each side, so a side ends at its first row too far.
    if r1 <= r0:
        return -1, np.inf, 0.0, 0.0
    mid = r0
    while mid + 1 < r1 and yc[mid + 1] <= py:
        mid += 1
    down, up = mid, mid + 1
    while down >= r0 or up < r1:
        if down >= r0 and (up >= r1 or abs(yc[down] - py) <= abs(yc[up] - py)):
            r = down
            down -= 1
        else:
            r = up
            up += 1
        y = yc[r]
        if found[0] and k1 * abs(y - py) > best[0]:
            if r <= mid:
                down = r0 - 1  # the rows beyond it on this side are farther still
            else:
                up = r1
            continue
        for c in range(c0, c1):
            if m[r, c] != 0:
                continue
            x = xc[c]
            if found[0] and k1 * abs(x - px) > best[0]:
                continue
            idx = r * width + c
            d_self = math.hypot(x - px, y - py)
            cost = k1 * d_self + k2 * math.hypot(x - tx, y - ty)
            far = d_self > r_s
            # beats[l]: the cell beats level l's best (least cost, then row-major first)
            for level in range(5):
                beats[level] = (
                    not found[level]
                    or cost < best[level]
                    or (cost == best[level] and idx < bidx[level])
                )
            beats[0] = beats[0] and far
            beats[1] = beats[1] and far
            beats[3] = beats[3] and far
            if not (beats[0] or beats[1] or beats[2] or beats[3] or beats[4]):
                continue
            if beats[0] or beats[1] or beats[2]:  # levels that exclusion decides
                allowed = True
                for e in range(exclude.shape[0]):
                    if not math.hypot(x - exclude[e, 0], y - exclude[e, 1]) >= exclude_radius:
                        allowed = False
                        break
                if not allowed:
                    beats[0] = beats[1] = beats[2] = False
            if beats[0]:  # the level that the Voronoi cell decides
                for q in range(neighbours.shape[0]):
                    if not math.hypot(x - neighbours[q, 0], y - neighbours[q, 1]) >= d_self:
                        beats[0] = False
                        break
            for level in range(5):
                if beats[level]:
                    found[level] = True
                    best[level] = cost
                    bidx[level] = idx
                    bx[level] = x
                    by[level] = y
    for level in range(5):
        if found[level]:
            return level, best[level], bx[level], by[level]
    return -1, np.inf, 0.0, 0.0


# -- information maps (Sec. 4.2) ---------------------------------------------------------------
# Maps enter as their lattice rank (``infomap.rank``: uint8 views, 0 < 1 < 255), so the join
# is a maximum and "knows more" is a plain comparison. A peer's view is stored tile by tile
# (``infomap.PeerView``): cell (r, c) is ``view[r // TILE, c // TILE, r % TILE, c % TILE]``.
TILE = 16
"""Side (cells) of a map's tiles: the unit of its change record and of a peer view's storage."""


@njit(cache=True)
def delta_window(mine, view, r0, r1, c0, c1, tell_all):
    """The cells of ``mine[r0:r1, c0:c1]`` to send to a peer known to have ``view``.

    A cell is told if ``mine`` knows it and (``tell_all``) or it ranks above the
    view (tile by tile, see above). Returns (region, row, col): the told cells cut
    to their bounding box (0 elsewhere) and its corner, or an empty region if
    nothing is told. The view is joined with what is told, in place.
    """
    a0, a1, b0, b1 = r1, r0, c1, c0
    for r in range(r0, r1):
        for c in range(c0, c1):
            x = mine[r, c]
            if x != 0 and (tell_all or x > view[r // TILE, c // TILE, r % TILE, c % TILE]):
                a0 = min(a0, r)
                a1 = max(a1, r + 1)
                b0 = min(b0, c)
                b1 = max(b1, c + 1)
    if a1 <= a0:
        return np.zeros((0, 0), dtype=np.uint8), r0, c0
    region = np.zeros((a1 - a0, b1 - b0), dtype=np.uint8)
    for r in range(a0, a1):
        for c in range(b0, b1):
            x = mine[r, c]
            if x != 0:
                _tell(x, view, r, c, tell_all, region, r - a0, c - b0)
    return region, a0, b0


@njit(cache=True)
def _tell(x, view, r, c, tell_all, region, i, j):
    """Put known cell (r, c) of value ``x`` in ``region[i, j]`` if it is told; join the view."""
    v = view[r // TILE, c // TILE, r % TILE, c % TILE]
    if tell_all or x > v:
        region[i, j] = x
        if x > v:
            view[r // TILE, c // TILE, r % TILE, c % TILE] = x


@njit(cache=True)
def merge_window(m, view, region, r0, c0, rows_hit, cols_hit, tile_change, count, tile):
    """Join ``region`` into ``m`` at (r0, c0), in place; returns the number of cells changed.

    ``rows_hit`` and ``cols_hit`` (zeroed by the caller, one flag per row and
    column of the region) mark the rows and columns that changed, and each
    changed cell's tile gets change count ``count`` in ``tile_change`` (only
    those: a region spanning two distant patches marks no tile between them;
    a ``(0, 0)`` array: no tiles kept). With a ``view`` of ``m`` stored tile by
    tile (not of length 0), the region is also joined into it, in the same pass.
    """
    both = view.shape[0] > 0
    tiles = tile_change.shape[0] > 0
    n = 0
    for r in range(region.shape[0]):
        for c in range(region.shape[1]):
            x = region[r, c]
            if x == 0:
                continue
            if x > m[r0 + r, c0 + c]:
                m[r0 + r, c0 + c] = x
                rows_hit[r] = True
                cols_hit[c] = True
                if tiles:
                    tile_change[(r0 + r) // tile, (c0 + c) // tile] = count
                n += 1
            if both:
                a, b = r0 + r, c0 + c
                if x > view[a // TILE, b // TILE, a % TILE, b % TILE]:
                    view[a // TILE, b // TILE, a % TILE, b % TILE] = x
    return n


@njit(cache=True)
def sense_disc(m, r0, r1, c0, c1, xc, yc, px, py, radius, rows_hit, cols_hit):
    """Identify the unidentified cells of ``m[r0:r1, c0:c1]`` within ``radius`` of (px, py).

    The test is ``Grid.window``'s, ``dy**2 + dx**2 <= radius**2`` on cell centres.
    Marks the changed rows and columns (flags indexed from r0 and c0, zeroed by the
    caller); returns the number of cells identified.
    """
    r2 = radius * radius
    n = 0
    for r in range(r0, r1):
        dy = yc[r] - py
        dy2 = dy**2
        for c in range(c0, c1):
            if m[r, c] != 0:
                continue
            dx = xc[c] - px
            if dy2 + dx**2 <= r2:
                m[r, c] = 1
                rows_hit[r - r0] = True
                cols_hit[c - c0] = True
                n += 1
    return n


@njit(cache=True)
def delta_tiles(mine, view, tile_change, since, tell_all):
    """:func:`delta_window` over the tiles (``TILE`` x ``TILE`` cells) changed after ``since``.

    ``tile_change[a, b]`` is the change count at the last change of tile (a, b).
    Returns (region, row, col) as :func:`delta_window`, and joins the view in place.
    """
    ny, nx = mine.shape
    nty, ntx = tile_change.shape
    a0, a1, b0, b1 = ny, 0, nx, 0
    for ta in range(nty):
        for tb in range(ntx):
            if tile_change[ta, tb] <= since:
                continue
            for r in range(ta * TILE, min((ta + 1) * TILE, ny)):
                for c in range(tb * TILE, min((tb + 1) * TILE, nx)):
                    x = mine[r, c]
                    if x != 0 and (tell_all or x > view[ta, tb, r % TILE, c % TILE]):
                        a0 = min(a0, r)
                        a1 = max(a1, r + 1)
                        b0 = min(b0, c)
                        b1 = max(b1, c + 1)
    if a1 <= a0:
        return np.zeros((0, 0), dtype=np.uint8), 0, 0
    region = np.zeros((a1 - a0, b1 - b0), dtype=np.uint8)
    for ta in range(a0 // TILE, (a1 - 1) // TILE + 1):
        for tb in range(b0 // TILE, (b1 - 1) // TILE + 1):
            if tile_change[ta, tb] <= since:
                continue
            for r in range(max(ta * TILE, a0), min((ta + 1) * TILE, a1)):
                for c in range(max(tb * TILE, b0), min((tb + 1) * TILE, b1)):
                    x = mine[r, c]
                    if x != 0:
                        _tell(x, view, r, c, tell_all, region, r - a0, c - b0)
    return region, a0, b0


@njit(cache=True)
def segment_occupied(m, x0, y0, cell, ax, ay, bx, by, n, occupied):
    """Whether a cell equal to ``occupied`` holds one of ``n`` samples of the segment a-b.

    The samples are ``a + t (b - a)`` for ``t = np.linspace(0, 1, n)`` and the
    cell of a point is :meth:`Grid.cell_of`'s (floor division, clipped), so
    this gives the answer of the array test on the same samples.
    """
    ny, nx = m.shape
    step = 1.0 / (n - 1)
    dx = bx - ax
    dy = by - ay
    for k in range(n):
        t = 1.0 if k == n - 1 else k * step
        c = int((ax + t * dx - x0) // cell)
        r = int((ay + t * dy - y0) // cell)
        c = min(max(c, 0), nx - 1)
        r = min(max(r, 0), ny - 1)
        if m[r, c] == occupied:
            return True
    return False


@njit(cache=True)
def _cross(pts, o, a, b):
    return (pts[a, 0] - pts[o, 0]) * (pts[b, 1] - pts[o, 1]) - (pts[a, 1] - pts[o, 1]) * (
        pts[b, 0] - pts[o, 0]
    )


@njit(cache=True)
def hull_chain(pts):
    """Indices of the counter-clockwise convex hull of ``pts`` (sorted, distinct; monotone chain).

    The chain of ``recognition._convex_hull``: lower hull, then upper, collinear
    points dropped (a turn must be strictly to the left).
    """
    n = pts.shape[0]
    out = np.empty(2 * n, dtype=np.int64)
    k = 0
    for i in range(n):
        while k >= 2 and _cross(pts, out[k - 2], out[k - 1], i) <= 0.0:
            k -= 1
        out[k] = i
        k += 1
    lower = k
    out2 = np.empty(n, dtype=np.int64)
    u = 0
    for i in range(n - 1, -1, -1):
        while u >= 2 and _cross(pts, out2[u - 2], out2[u - 1], i) <= 0.0:
            u -= 1
        out2[u] = i
        u += 1
    res = np.empty(lower - 1 + u - 1, dtype=np.int64)
    for j in range(lower - 1):
        res[j] = out[j]
    for j in range(u - 1):
        res[lower - 1 + j] = out2[j]
    return res


@njit(cache=True)
def _mark_hits(change, count, first, hit):
    """Set ``change[first + i] = count`` where ``hit[i]``; returns the first and last index."""
    lo, hi = -1, -1
    for i in range(hit.shape[0]):
        if hit[i]:
            change[first + i] = count
            if lo < 0:
                lo = first + i
            hi = first + i
    return lo, hi


@njit(cache=True)
def touch_hits(row_change, col_change, tile_change, count, r0, rows_hit, c0, cols_hit, tile, box):
    """Record change ``count`` of the rows and columns flagged in ``rows_hit``/``cols_hit``.

    ``InformationMap._touch`` of the rows ``r0 + flatnonzero(rows_hit)`` and the
    columns ``c0 + flatnonzero(cols_hit)`` (at least one of each flagged): their
    change counts, and with ``box`` those of the tiles of their bounding box
    (without, the caller recorded the tiles itself).
    """
    lo_r, hi_r = _mark_hits(row_change, count, r0, rows_hit)
    lo_c, hi_c = _mark_hits(col_change, count, c0, cols_hit)
    if box:
        for a in range(lo_r // tile, hi_r // tile + 1):
            for b in range(lo_c // tile, hi_c // tile + 1):
                tile_change[a, b] = count


@njit(cache=True)
def _span(x, half, origin, c, n):
    """Indices k with ``|origin + (k + 0.5) c - x| <= half``, exactly (as (k0, k1))."""
    k0 = max(math.floor((x - half - origin) / c - 0.5), 0)
    k1 = max(min(math.ceil((x + half - origin) / c - 0.5) + 1, n), k0)
    while k0 < k1 and abs(origin + (k0 + 0.5) * c - x) > half:
        k0 += 1
    while k1 > k0 and abs(origin + (k1 - 0.5) * c - x) > half:
        k1 -= 1
    if k1 <= k0:
        return k1, k1
    return k0, k1


@njit(cache=True)
def square(px, py, half, x0, y0, cell, nx, ny):
    """``Grid.square`` as (r0, r1, c0, c1): centres within ``half`` of (px, py) in x and y."""
    r0, r1 = _span(py, half, y0, cell, ny)
    c0, c1 = _span(px, half, x0, cell, nx)
    return r0, r1, c0, c1


# -- recalculation criteria ----------------------------------------------------------------------
@njit(cache=True)
def neighbour_criteria(p, target, d_own, q, qt, crossed, too_close, radius):
    """The crossed and too-close criteria over the neighbours, nearest first.

    ``q`` and ``qt``: the neighbours' reported positions and targets, (k, 2), in
    the order of the agent's table (a stable sort by distance keeps that order
    among equals). Returns (index of the first neighbour whose paths cross, or
    -1; indices, nearest first, of those whose target is within ``radius`` of
    the agent's and who are closer to theirs), as ``targeting.check``'s loop.
    """
    n = q.shape[0]
    d = np.empty(n)
    for k in range(n):
        d[k] = math.hypot(q[k, 0] - p[0], q[k, 1] - p[1])
    order = np.argsort(d, kind="mergesort")
    close = np.empty(n, dtype=np.int64)
    nc = 0
    for k in order:
        d_j_own = math.hypot(q[k, 0] - qt[k, 0], q[k, 1] - qt[k, 1])
        if crossed:
            mine_from_j = math.hypot(q[k, 0] - target[0], q[k, 1] - target[1])
            theirs_from_me = math.hypot(p[0] - qt[k, 0], p[1] - qt[k, 1])
            if mine_from_j < d_own and theirs_from_me < d_j_own:
                return k, close[:0]
        if too_close and math.hypot(qt[k, 0] - target[0], qt[k, 1] - target[1]) < radius:
            if d_j_own < d_own:
                close[nc] = k
                nc += 1
    return -1, close[:nc]


# -- recognition geometry ------------------------------------------------------------------------
@njit(cache=True)
def _inside(points, i, hull, e, length, j):
    """Signed distance of point i inside side j's line (CCW hull: inside is left)."""
    r0 = points[i, 0] - hull[j, 0]
    r1 = points[i, 1] - hull[j, 1]
    return (e[j, 0] * r1 - e[j, 1] * r0) / length[j]


@njit(cache=True)
def hull_depth(points, hull, e, length):
    """How far the deepest point lies inside the hull: max over points of min over sides."""
    depth = -np.inf
    for i in range(points.shape[0]):
        least = np.inf
        for j in range(hull.shape[0]):
            least = min(least, _inside(points, i, hull, e, length, j))
        depth = max(depth, least)
    return depth


@njit(cache=True)
def hull_gaps(points, hull, e, length, tol, max_gap):
    """The stretches longer than ``max_gap`` of each hull side without a point: (k, 4) ends.

    A side's points are those within ``tol`` of its line, placed along it
    (clipped to the side) with its two ends; in side order, then along each
    side, as ``recognition.convex_evidence`` visits them. Row k holds the
    stretch's two ends, ``(x0, y0, x1, y1)``.
    """
    n, h = points.shape[0], hull.shape[0]
    out = []
    for j in range(h):
        t = np.empty(n + 2)
        t[0] = 0.0
        t[1] = length[j]
        m = 2
        for i in range(n):
            if abs(_inside(points, i, hull, e, length, j)) <= tol:
                r0 = points[i, 0] - hull[j, 0]
                r1 = points[i, 1] - hull[j, 1]
                a = (r0 * e[j, 0] + r1 * e[j, 1]) / length[j]
                t[m] = min(max(a, 0.0), length[j])
                m += 1
        t = np.sort(t[:m])
        for g in range(m - 1):
            if t[g + 1] - t[g] > max_gap:
                out.append((j, t[g], t[g + 1]))  # noqa: PERF401 (numba: no extend from a generator)
    ends = np.empty((len(out), 4))
    for k in range(len(out)):
        j, s0, s1 = out[k]
        ends[k, 0] = hull[j, 0] + e[j, 0] * s0 / length[j]
        ends[k, 1] = hull[j, 1] + e[j, 1] * s0 / length[j]
        ends[k, 2] = hull[j, 0] + e[j, 0] * s1 / length[j]
        ends[k, 3] = hull[j, 1] + e[j, 1] * s1 / length[j]
    return ends
