"""The exploration area: cell grid, obstacles, walls and the ground truth.

Obstacles are circles and simple polygons, convex or not (the non-convex
kernels are in :mod:`des_swarm.model.polygons`). The world answers the one
geometric question the agents' range sensors ask: the closest point of each
obstacle (the "beta-agent" of Olfati-Saber 2006, docs/design.md), vectorised
over obstacles and edges. The area's edges, known a priori (paper Sec. 3),
are walls that repel agents like obstacles but are not mapped.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..config import ConfigError, WorldConfig
from . import polygons as poly
from .kernels import square as _square

WALL = -1
"""Obstacle id reported for the area's walls."""


@dataclass(frozen=True)
class Grid:
    """The cell grid of the information maps.

    Row ``mu`` runs along y (row 0 at the bottom), column ``nu`` along x, as
    the paper's ``M_i = [m_i(x_{mu,nu})]``.
    """

    x0: float
    y0: float
    cell: float
    nx: int
    ny: int

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, columns)."""
        return (self.ny, self.nx)

    @cached_property
    def xc(self) -> np.ndarray:
        """Cell-centre x coordinates, one per column (read-only)."""
        return _frozen(self.x0 + (np.arange(self.nx) + 0.5) * self.cell)

    @cached_property
    def yc(self) -> np.ndarray:
        """Cell-centre y coordinates, one per row (read-only)."""
        return _frozen(self.y0 + (np.arange(self.ny) + 0.5) * self.cell)

    def centres(self) -> np.ndarray:
        """All cell centres ``x_{mu,nu}`` as an array of shape (rows * columns, 2), row-major."""
        xx, yy = np.meshgrid(self.xc, self.yc)
        return np.column_stack([xx.ravel(), yy.ravel()])

    def centres_of(self, flat: np.ndarray) -> np.ndarray:
        """Centres (k, 2) of the cells with row-major flat indices ``flat``."""
        rows, cols = np.divmod(np.asarray(flat, dtype=np.intp), self.nx)
        return np.column_stack([self.xc[cols], self.yc[rows]])

    def cell_of(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(rows, cols) of the cells that hold ``points`` (shape (k, 2)), clipped to the grid."""
        pts = np.asarray(points)
        if pts.shape == (2,):
            pts = pts[None, :]
        if pts.ndim == 2 and len(pts) <= 8:  # a few points: plain floats (same floor division)
            try:
                rc = [self.cell_index(x, y) for x, y in pts.tolist()]
                return (
                    np.array([r for r, _ in rc], dtype=np.intp),
                    np.array([c for _, c in rc], dtype=np.intp),
                )
            except (ValueError, OverflowError):  # a non-finite point: the array path below
                pass
        pts = np.atleast_2d(pts)
        col = ((pts[:, 0] - self.x0) // self.cell).astype(np.intp)
        row = ((pts[:, 1] - self.y0) // self.cell).astype(np.intp)
        return np.minimum(np.maximum(row, 0), self.ny - 1), np.minimum(
            np.maximum(col, 0), self.nx - 1
        )

    def cell_index(self, x: float, y: float) -> tuple[int, int]:
        """(row, col) of the cell holding the finite point (x, y): :meth:`cell_of` for one."""
        col = min(max(int((x - self.x0) // self.cell), 0), self.nx - 1)
        row = min(max(int((y - self.y0) // self.cell), 0), self.ny - 1)
        return row, col

    def square(self, p: np.ndarray, half: float) -> tuple[slice, slice]:
        """Rows and columns of the cells whose centre is within ``half`` of ``p`` in x and in y.

        Exactly (compiled ``kernels.square``): rounding the division can drop a
        centre that lies exactly on the edge, or take one just past it, so the
        ends are widened by one cell, then tested with the arithmetic of the
        brute-force comparison ``|origin + (k + 0.5) cell - x| <= half``.
        """
        r0, r1, c0, c1 = _square(
            float(p[0]), float(p[1]), float(half), self.x0, self.y0, self.cell, self.nx, self.ny
        )
        return slice(r0, r1), slice(c0, c1)

    def window(self, p: np.ndarray, radius: float) -> tuple[slice, slice, np.ndarray]:
        """Cells whose centre lies within ``radius`` of ``p``: (row slice, col slice, mask)."""
        rows, cols = self.square(p, radius)
        dx = self.xc[cols] - p[0]
        dy = self.yc[rows] - p[1]
        return rows, cols, dy[:, None] ** 2 + dx[None, :] ** 2 <= radius * radius


def _frozen(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


@dataclass(frozen=True)
class Contact:
    """Closest points of every obstacle (and wall) to each agent.

    Arrays have shape (n agents, k, ...): circles, then polygons, then walls;
    ``ident`` (k,) names the obstacle of each column. ``normal`` is the
    outward unit normal ``a`` at the point (from the point to the agent while
    the agent is outside); ``mu``
    scales the tangential velocity (``R / ||p - y||`` for circles, 1
    otherwise; docs/design.md).
    """

    point: np.ndarray  # (n, k, 2)
    normal: np.ndarray  # (n, k, 2)
    distance: np.ndarray  # (n, k), negative inside an obstacle
    mu: np.ndarray  # (n, k)
    ident: np.ndarray  # (k,) obstacle index or WALL


class World:
    """Geometry of the exploration area (paper Sec. 5), built once from the config."""

    def __init__(self, cfg: WorldConfig):
        self.cfg = cfg
        (x0, x1), (y0, y1) = cfg.x_range, cfg.y_range
        nx = round((x1 - x0) / cfg.cell_size)
        ny = round((y1 - y0) / cfg.cell_size)
        if abs(nx * cfg.cell_size - (x1 - x0)) > 1e-9 or abs(ny * cfg.cell_size - (y1 - y0)) > 1e-9:
            raise ConfigError(
                f"world.cell_size = {cfg.cell_size} does not divide the area "
                f"{x1 - x0:g} x {y1 - y0:g}; allowed: a size that tiles the area"
            )
        self.grid = Grid(x0, y0, cfg.cell_size, nx, ny)
        self.bounds = np.array([[x0, y0], [x1, y1]], dtype=float)
        circles = [o for o in cfg.obstacles if o.kind == "circle"]
        polys = [o for o in cfg.obstacles if o.kind == "polygon"]
        self._circle_ids = np.array(
            [i for i, o in enumerate(cfg.obstacles) if o.kind == "circle"], dtype=np.intp
        )
        self._poly_ids = np.array(
            [i for i, o in enumerate(cfg.obstacles) if o.kind == "polygon"], dtype=np.intp
        )
        self.circle_centres = np.array([o.center for o in circles], dtype=float).reshape(-1, 2)
        self.circle_radii = np.array([o.radius for o in circles], dtype=float)
        self.polygons = [_ccw(np.array(o.vertices, dtype=float)) for o in polys]
        self._edges = _padded_edges(self.polygons)
        # Convex polygons keep the half-plane fast paths; the others use polygons.py.
        self.convex = np.array([poly.is_convex(v) for v in self.polygons], dtype=bool)
        self._valid = poly.valid_edges([len(v) for v in self.polygons], self._edges[0].shape[1])
        self._nonconvex = np.flatnonzero(~self.convex)
        self._turns = poly.vertex_turns(*self._edges, self._valid)
        # Bounding circles of the polygons, for the broad phase of contacts().
        self._bound_c = np.array([v.mean(axis=0) for v in self.polygons]).reshape(-1, 2)
        self._bound_r = np.array(
            [
                np.linalg.norm(v - c, axis=1).max()
                for v, c in zip(self.polygons, self._bound_c, strict=True)
            ]
        )
        self.n_obstacles = len(cfg.obstacles)
        self.n_walls = 4 if cfg.walls else 0
        self.ident = np.concatenate(
            [self._circle_ids, self._poly_ids, np.full(self.n_walls, WALL, dtype=np.intp)]
        )
        """Obstacle index of each column of :meth:`contacts` (WALL for the walls)."""
        self.truth = self._ground_truth()
        self._kernel_geometry = (
            np.ascontiguousarray(self.circle_centres),
            np.ascontiguousarray(self.circle_radii),
            np.ascontiguousarray(self._edges[0]),
            np.ascontiguousarray(self._edges[1]),
            np.ascontiguousarray(self._bound_c, dtype=float),
            np.ascontiguousarray(self._bound_r, dtype=float),
            self.bounds,
            bool(self.n_walls),
        )

    def kernel_geometry(self) -> tuple:
        """The obstacles and walls as the arguments of :func:`des_swarm.model.kernels.contacts`."""
        return self._kernel_geometry

    # -- ground truth -------------------------------------------------------------------
    def inside(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Index of the obstacle containing each point (x, y arrays broadcast), or -1."""
        x, y = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
        which = np.full(x.shape, -1, dtype=np.intp)
        for k, (c, r) in enumerate(zip(self.circle_centres, self.circle_radii, strict=True)):
            which[(x - c[0]) ** 2 + (y - c[1]) ** 2 < r * r] = self._circle_ids[k]
        for k, verts in enumerate(self.polygons):
            if not self.convex[k]:
                which[self._inside_nonconvex(x, y, k)] = self._poly_ids[k]
                continue
            a, b = verts, np.roll(verts, -1, axis=0)
            cross = (b[:, 0] - a[:, 0]) * (y[..., None] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (
                x[..., None] - a[:, 0]
            )
            which[np.all(cross > 0, axis=-1)] = self._poly_ids[k]
        return which

    def _inside_nonconvex(self, x: np.ndarray, y: np.ndarray, k: int) -> np.ndarray:
        """Points strictly inside non-convex polygon ``k`` (crossing number within its box)."""
        lo, hi = self.polygons[k].min(axis=0), self.polygons[k].max(axis=0)
        box = (x > lo[0]) & (x < hi[0]) & (y > lo[1]) & (y < hi[1])
        out = np.zeros(x.shape, dtype=bool)
        if box.any():
            a, d = self._edges[0][k : k + 1], self._edges[1][k : k + 1]
            out[box] = poly.contains(x[box], y[box], a, d, self._valid[k : k + 1])[:, 0]
        return out

    def _ground_truth(self) -> np.ndarray:
        """-1 for cells whose centre lies inside an obstacle, 1 elsewhere (int8, grid shape)."""
        xx, yy = np.meshgrid(self.grid.xc, self.grid.yc)
        return np.where(self.inside(xx, yy) >= 0, -1, 1).astype(np.int8)

    @property
    def nonconvex_obstacles(self) -> list[int]:
        """Indices (into ``cfg.obstacles``) of the polygons that are not convex."""
        return [int(k) for k in self._poly_ids[~self.convex]]

    def obstacle_cells(self) -> np.ndarray:
        """Obstacle index of every cell (grid shape), -1 for free cells."""
        xx, yy = np.meshgrid(self.grid.xc, self.grid.yc)
        return self.inside(xx, yy)

    # -- range sensing ------------------------------------------------------------------
    def contacts(self, p: np.ndarray, cutoff: float = np.inf) -> Contact:
        """Closest point of every obstacle and wall to each position ``p`` (shape (n, 2)).

        The arrays of the returned :class:`Contact` have shape (n, k, ...), k
        columns in the order of :attr:`ident`. An agent farther than ``cutoff``
        from every polygon (by their bounding circles) gets no exact polygon
        contacts: their distance is the lower bound ``||p - c|| - R_bound``
        (>= cutoff) and their point NaN, which no range sensor within ``cutoff``
        can see; an agent near any polygon gets all polygons exactly.
        """
        n, nc, npoly = len(p), len(self.circle_radii), len(self.polygons)
        k = nc + npoly + self.n_walls
        point, normal = np.empty((n, k, 2)), np.empty((n, k, 2))
        dist, mu = np.empty((n, k)), np.ones((n, k))
        if nc:
            d = p[:, None, :] - self.circle_centres
            nd = np.sqrt((d * d).sum(axis=2))
            a = d / nd[..., None]
            normal[:, :nc] = a
            point[:, :nc] = self.circle_centres + a * self.circle_radii[:, None]
            dist[:, :nc] = nd - self.circle_radii
            mu[:, :nc] = self.circle_radii / nd
        if npoly:
            s = slice(nc, nc + npoly)
            d = p[:, None, :] - self._bound_c
            bound = np.sqrt((d * d).sum(axis=2)) - self._bound_r
            rows = np.flatnonzero((bound < cutoff).any(axis=1))
            if len(rows) < n:
                point[:, s], normal[:, s], dist[:, s] = np.nan, np.nan, bound
            if len(rows):
                q, a, dd = _closest_on_polygons(p[rows], *self._edges, self._turns)
                point[rows, s], normal[rows, s], dist[rows, s] = q, a, dd
        if self.n_walls:
            (x0, y0), (x1, y1) = self.bounds
            w = nc + npoly
            point[:, w:] = p[:, None, :]
            point[:, w, 0], point[:, w + 1, 0] = x0, x1
            point[:, w + 2, 1], point[:, w + 3, 1] = y0, y1
            normal[:, w:] = _WALL_NORMALS
            dist[:, w] = p[:, 0] - x0
            dist[:, w + 1] = x1 - p[:, 0]
            dist[:, w + 2] = p[:, 1] - y0
            dist[:, w + 3] = y1 - p[:, 1]
        return Contact(point, normal, dist, mu, self.ident)

    def clearance(self, p: np.ndarray, cutoff: float = np.inf) -> np.ndarray:
        """Signed distance of each position (shape (n, 2)) to the nearest obstacle (not walls).

        Exact where it is below ``cutoff``; where it is ``cutoff`` or more, a lower
        bound that is itself at least ``cutoff`` may stand instead: each polygon
        is measured exactly only from the positions its bounding circle comes
        within ``cutoff`` of (a test against a clearance of ``cutoff`` needs no
        more; a 1 km scene of 100 obstacles has most cells far from each).
        """
        best = np.full(len(p), np.inf)
        if len(self.circle_radii):
            d = np.linalg.norm(p[:, None, :] - self.circle_centres[None], axis=2)
            best = np.minimum(best, (d - self.circle_radii).min(axis=1))
        if not self.polygons:
            return best
        if not np.isfinite(cutoff):
            return np.minimum(
                best, _closest_on_polygons(p, *self._edges, self._turns)[2].min(axis=1)
            )
        bound = np.linalg.norm(p[:, None, :] - self._bound_c[None], axis=2) - self._bound_r
        for j in range(len(self.polygons)):
            rows, _, dist = self._near_polygon(j, p, cutoff, bound[:, j])
            bound[rows, j] = dist
        return np.minimum(best, bound.min(axis=1))

    def _near_polygon(
        self, j: int, p: np.ndarray, cutoff: float, bound: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Polygon j (into :attr:`polygons`) measured exactly from the positions near it.

        Near: its bounding circle within ``cutoff`` (``bound``, those distances,
        if already computed). Returns those rows, their closest points (m, 2)
        and signed distances (m,).
        """
        if bound is None:
            bound = np.hypot(*(p - self._bound_c[j]).T) - self._bound_r[j]
        rows = np.flatnonzero(bound < cutoff)
        s = slice(j, j + 1)
        q, _, d = _closest_on_polygons(
            p[rows], self._edges[0][s], self._edges[1][s], (self._turns[0][s], self._turns[1][s])
        )
        return rows, q[:, 0], d[:, 0]

    def closest_on(
        self, k: int, p: np.ndarray, cutoff: float = np.inf
    ) -> tuple[np.ndarray, np.ndarray]:
        """Closest point of obstacle ``k`` (into ``cfg.obstacles``) to the positions within cutoff.

        One obstacle's column of :meth:`contacts`, for the positions (n, 2)
        whose signed distance to it is below ``cutoff``, measured exactly only
        where its bounding circle comes that close.

        Returns:
            The indices of those positions (m,) and their closest points (m, 2).
        """
        rows = np.arange(len(p))
        hit = np.flatnonzero(self._circle_ids == k)
        if len(hit):
            c, r = self.circle_centres[hit[0]], self.circle_radii[hit[0]]
            rel = p - c
            nd = np.sqrt((rel * rel).sum(axis=1))  # as contacts() computes them
            keep = nd - r < cutoff
            return rows[keep], c + rel[keep] / nd[keep, None] * r
        rows, q, d = self._near_polygon(int(np.flatnonzero(self._poly_ids == k)[0]), p, cutoff)
        keep = d < cutoff
        return rows[keep], q[keep]

    # -- line of sight ------------------------------------------------------------------
    def segments_blocked(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Whether each segment ``a[k] -> b[k]`` (shapes (m, 2)) passes through an obstacle.

        Circles: the segment's closest point to the centre lies strictly inside.
        Convex polygons: Cyrus-Beck clipping of the segment against the edges'
        half-planes leaves a piece of positive length. Non-convex polygons:
        :func:`des_swarm.model.polygons.segments_through`. Touching a boundary
        does not block; walls never do (both ends lie inside the area).
        """
        a, b = np.atleast_2d(a).astype(float), np.atleast_2d(b).astype(float)
        blocked = np.zeros(len(a), dtype=bool)
        d = b - a  # (m, 2)
        dd = np.maximum((d * d).sum(axis=1), 1e-300)
        if len(self.circle_radii):
            rel = self.circle_centres[None] - a[:, None]  # (m, C, 2)
            t = np.clip((rel * d[:, None]).sum(axis=2) / dd[:, None], 0.0, 1.0)
            gap = rel - t[..., None] * d[:, None]
            blocked |= ((gap * gap).sum(axis=2) < self.circle_radii**2).any(axis=1)
        if self.convex.any():
            starts, edges = self._edges  # (P, E, 2), counter-clockwise
            if not self.convex.all():
                starts, edges = starts[self.convex], edges[self.convex]
            outward = np.stack([edges[..., 1], -edges[..., 0]], axis=-1)
            f0 = ((a[:, None, None] - starts) * outward).sum(axis=3)  # (m, P, E): <= 0 inside
            g = (d[:, None, None] * outward).sum(axis=3)
            with np.errstate(divide="ignore", invalid="ignore"):
                t = -f0 / g
            t_in = np.where(g < 0, t, -np.inf).max(axis=2).clip(min=0.0)
            t_out = np.where(g > 0, t, np.inf).min(axis=2).clip(max=1.0)
            parallel_out = ((g == 0) & (f0 >= 0)).any(axis=2)
            blocked |= ((t_out - t_in > 1e-12) & ~parallel_out).any(axis=1)
        if len(nc := self._nonconvex):
            (starts, edges), valid = self._edges, self._valid
            blocked |= poly.segments_through(
                a, b, starts[nc], edges[nc], valid[nc], self._bound_c[nc], self._bound_r[nc]
            ).any(axis=1)
        return blocked

    # -- placement ----------------------------------------------------------------------
    def place_agents(
        self, count: int, rng: np.random.Generator, clearance: float, separation: float
    ) -> np.ndarray:
        """Random start positions in free space (rejection sampling, seeded)."""
        (x0, y0), (x1, y1) = self.bounds
        out: list[np.ndarray] = []
        for _ in range(20 + count // 10):  # batches of candidates, each checked at once
            if len(out) == count:
                break
            cand = rng.uniform(
                [x0 + clearance, y0 + clearance], [x1 - clearance, y1 - clearance], size=(256, 2)
            )
            for p in cand[self.clearance(cand) >= clearance]:
                if out and np.min(np.linalg.norm(np.array(out) - p, axis=1)) < separation:
                    continue
                out.append(p)
                if len(out) == count:
                    break
        if len(out) < count:
            raise ConfigError(
                f"agents.count = {count}: no room to place the agents with "
                f"agents.start_clearance = {clearance} and agents.start_separation = {separation}; "
                "allowed: fewer agents, smaller clearances, or a larger area"
            )
        return np.array(out)

    def check_starts(self, starts: np.ndarray) -> None:
        """Refuse explicit start positions outside the area or inside an obstacle."""
        (x0, y0), (x1, y1) = self.bounds
        for i, (x, y) in enumerate(starts):
            if not (x0 < x < x1 and y0 < y < y1):
                raise ConfigError(
                    f"agents.start[{i}] = [{x:g}, {y:g}] is outside the area; allowed: a point in "
                    f"({x0:g}, {x1:g}) x ({y0:g}, {y1:g})"
                )
        inside = self.clearance(starts) <= 0
        if inside.any():
            i = int(np.argmax(inside))
            raise ConfigError(
                f"agents.start[{i}] = {starts[i].tolist()} is inside an obstacle; allowed: a point "
                "in free space"
            )


_WALL_NORMALS = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])


def _ccw(verts: np.ndarray) -> np.ndarray:
    """Vertices in counter-clockwise order (shoelace sign)."""
    x, y = verts[:, 0], verts[:, 1]
    area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    return verts if area > 0 else verts[::-1].copy()


def _padded_edges(polygons: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Edges of all polygons padded to one array: starts (P, E, 2) and edge vectors (P, E, 2).

    Padding repeats a polygon's first edge, so it never changes the closest point.
    """
    if not polygons:
        return np.empty((0, 0, 2)), np.empty((0, 0, 2))
    emax = max(len(v) for v in polygons)
    a = np.zeros((len(polygons), emax, 2))
    d = np.zeros((len(polygons), emax, 2))
    for k, v in enumerate(polygons):
        n = len(v)
        a[k, :n] = v
        d[k, :n] = np.roll(v, -1, axis=0) - v
        a[k, n:] = v[0]
        d[k, n:] = d[k, 0]
    return a, d


def _closest_on_polygons(
    p: np.ndarray, a: np.ndarray, d: np.ndarray, turns: tuple[np.ndarray, np.ndarray]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Closest boundary point, outward unit normal and signed distance per polygon.

    The closest point over all edges is exact for any simple polygon, convex or
    not; whether the position is inside follows from the closest feature
    (:func:`des_swarm.model.polygons.inside_by_feature`), at the cost of a few
    gathers once the closest edge is known.

    Args:
        p: Positions, shape (n, 2).
        a: Edge starts, shape (P, E, 2).
        d: Edge vectors, shape (P, E, 2).
        turns: Kinds (P, E) of the vertex at each edge's start and end
            (:func:`des_swarm.model.polygons.vertex_turns`).

    Returns:
        Points (n, P, 2), normals (n, P, 2), signed distances (n, P), negative inside.
    """
    rel = p[:, None, None, :] - a  # (n, P, E, 2)
    t = np.clip((rel * d).sum(axis=3) / (d * d).sum(axis=2), 0.0, 1.0)
    diff = rel - t[..., None] * d
    dist2 = (diff * diff).sum(axis=3)
    n, npoly, e = dist2.shape
    flat = np.argmin(dist2, axis=2).ravel() + e * np.arange(n * npoly)
    best = diff.reshape(-1, 2)[flat].reshape(n, npoly, 2)
    dist = np.sqrt(dist2.ravel()[flat]).reshape(n, npoly)
    edge = flat % (npoly * e)  # the closest edge, as an index into (P, E)
    r, de = rel.reshape(-1, 2)[flat], d.reshape(-1, 2)[edge]
    cross = de[:, 0] * r[:, 1] - de[:, 1] * r[:, 0]
    start, end = turns
    inside = poly.inside_by_feature(t.ravel()[flat], cross, start.ravel()[edge], end.ravel()[edge])
    sign = np.where(inside.reshape(n, npoly) & (dist > 0), -1.0, 1.0)
    normal = best * (sign / np.maximum(dist, 1e-12))[..., None]
    return p[:, None, :] - best, normal, sign * dist
