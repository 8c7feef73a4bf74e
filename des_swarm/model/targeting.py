"""Anti-flocking target selection, eqs. (14)-(16), and the recalculation criteria.

The criteria are those of Ganganath, Cheng and Tse (2016) as summarised in
docs/design.md. Each is a switch in ``[recalc]`` with its distance as a multiple of
r_s, so users can tune them. Extension point: a criterion is a branch of
:func:`check`; add one there and a switch in :class:`~des_swarm.config.RecalcConfig`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import RecalcConfig, TargetingConfig
from .infomap import UNIDENTIFIED
from .kernels import best_cell, neighbour_criteria
from .world import Grid

_NONE = np.empty((0, 2))  # no excluded points

# Reasons a target is (re)chosen, as logged in targets.csv.
START = "start"
IN_RANGE = "in_range"
KNOWN = "known"
TOO_CLOSE = "too_close"
CROSSED = "crossed"
PERIODIC = "periodic"


@dataclass(frozen=True, slots=True)
class Report:
    """What an agent last heard from a neighbour's beacon."""

    t: float  # when the neighbour measured it (s)
    p: np.ndarray  # its position
    target: np.ndarray  # its target


def benefit(
    m: np.ndarray, centres: np.ndarray, p: np.ndarray, p_t: np.ndarray, cfg: TargetingConfig
) -> np.ndarray:
    """Benefit ``xi_i`` of every cell, eqs. (14)-(15).

    Args:
        m: The agent's map, flattened (N,).
        centres: Cell centres (N, 2).
        p: The agent's position.
        p_t: Its current target (``p`` itself before the first target).
        cfg: kappa_1, kappa_2, rho_gamma.
    """
    d_self = np.hypot(centres[:, 0] - p[0], centres[:, 1] - p[1])
    d_tgt = np.hypot(centres[:, 0] - p_t[0], centres[:, 1] - p_t[1])
    lam = np.exp(-cfg.kappa1 * d_self - cfg.kappa2 * d_tgt)
    return (1 - np.abs(m)) * (cfg.rho_gamma + (1 - cfg.rho_gamma) * lam)


def select(
    m: np.ndarray,
    grid: Grid,
    p: np.ndarray,
    p_t: np.ndarray,
    neighbour_positions: np.ndarray,
    r_s: float,
    cfg: TargetingConfig,
    exclude: np.ndarray | None = None,
    exclude_radius: float = 0.0,
) -> np.ndarray | None:
    """Next target, eq. (16): the argmax of eq. (14) over the candidate set X~_i.

    X~_i holds the cells farther than r_s from the agent and no closer to any
    neighbour than to the agent (the agent's Voronoi cell). Known and occupied
    cells have zero benefit. Where X~_i holds no unidentified cell we relax it,
    first dropping the Voronoi condition, then the r_s condition (the paper is
    silent; an agent should not stop while its map has gaps). Discs of
    ``exclude_radius`` around ``exclude`` points (neighbours' targets, the
    too-close criterion) are left out while other cells are open.

    On unidentified cells eq. (14) is ``rho + (1 - rho) exp(-cost)`` with
    ``cost = kappa_1 ||p_i - x|| + kappa_2 ||p_i^t - x||``, so its argmax is the
    argmin of the cost. The search starts in a square window around the agent
    and widens it until the best cell found provably beats every cell outside
    (their cost exceeds kappa_1 times the half-width): the same cell as a
    whole-grid search, at a fraction of the work.

    Args:
        m: The agent's map (grid shape).
        grid: The cell grid.
        p: The agent's position.
        p_t: Its current target (``p`` before the first one).
        neighbour_positions: Reported neighbour positions, shape (k, 2).
        r_s: Sensing range.
        cfg: kappa_1, kappa_2, rho_gamma.
        exclude: Points whose ``exclude_radius`` discs are avoided, shape (e, 2).
        exclude_radius: Radius of those discs.

    Returns:
        The centre of the chosen cell, or ``None`` if the map has no unidentified cell.
    """
    half = 2.0 * r_s
    m = np.ascontiguousarray(m)
    p = np.asarray(p, dtype=np.float64)
    p_t = np.asarray(p_t, dtype=np.float64)
    nbrs = np.ascontiguousarray(np.asarray(neighbour_positions, dtype=np.float64).reshape(-1, 2))
    excl = (
        _NONE
        if exclude is None
        else np.ascontiguousarray(np.asarray(exclude, dtype=np.float64).reshape(-1, 2))
    )
    xc, yc = grid.xc, grid.yc
    reach = None  # how far from p the agent's Voronoi cell extends (computed if needed)
    while True:
        rows, cols = grid.square(p, half)
        covers = rows == slice(0, grid.ny) and cols == slice(0, grid.nx)
        # The compiled search is _best over the window's unidentified cells (one pass).
        level, cost, x, y = best_cell(
            m, rows.start, rows.stop, cols.start, cols.stop, xc, yc, p, p_t, nbrs, excl,
            float(exclude_radius), float(r_s), float(cfg.kappa1), float(cfg.kappa2),
        )  # fmt: skip
        if covers:
            return None if level < 0 else np.array([x, y])
        # Conclusive only for the strict set X~_i: cells outside might satisfy it,
        # unless the agent's Voronoi cell lies inside the window; then the first
        # relaxation (level 1) is conclusive on the same bound.
        if cost <= cfg.kappa1 * half:
            if level == 0:
                return np.array([x, y])
            if level == 1:
                if reach is None:
                    reach = voronoi_reach(p, nbrs, grid)
                if reach + grid.cell <= half:
                    return np.array([x, y])
        half *= 2.0


def voronoi_reach(p: np.ndarray, neighbours: np.ndarray, grid: Grid) -> float:
    """How far (in x or y) from ``p`` its Voronoi cell reaches within the grid's area.

    The cell (points no closer to a neighbour than to ``p``) is the grid's
    rectangle cut by the half-plane of each neighbour's bisector
    (Sutherland-Hodgman); returns the largest ``max(|x - px|, |y - py|)`` over its
    vertices, so every cell centre in the Voronoi cell lies within that distance of
    ``p`` in x and in y (the polygon is convex). Used by :func:`select` to stop
    widening its window once no cell outside can be in the agent's Voronoi cell.
    """
    x0, y0 = grid.x0, grid.y0
    x1, y1 = x0 + grid.nx * grid.cell, y0 + grid.ny * grid.cell
    poly = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    px, py = float(p[0]), float(p[1])
    for qx, qy in np.asarray(neighbours, dtype=float).reshape(-1, 2).tolist():
        nx, ny = qx - px, qy - py
        if nx == 0.0 and ny == 0.0:
            continue  # a neighbour on the agent: equal distances, no constraint
        c = 0.5 * (nx * (qx + px) + ny * (qy + py))  # kept: n . x <= c (p's side)
        out = []
        for k in range(len(poly)):
            a, b = poly[k - 1], poly[k]
            fa, fb = nx * a[0] + ny * a[1] - c, nx * b[0] + ny * b[1] - c
            if fa <= 0.0:
                out.append(a)
            if (fa < 0.0 < fb) or (fb < 0.0 < fa):
                t = fa / (fa - fb)
                out.append((a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])))
        poly = out
        if not poly:
            return 0.0
    return max(max(abs(vx - px), abs(vy - py)) for vx, vy in poly)


def _best(
    x: np.ndarray,
    p: np.ndarray,
    p_t: np.ndarray,
    neighbour_positions: np.ndarray,
    r_s: float,
    cfg: TargetingConfig,
    exclude: np.ndarray | None,
    exclude_radius: float,
) -> tuple[int, float, np.ndarray] | None:
    """(relaxation level, cost, cell) of the best of the unidentified cells ``x``.

    Level 0 is X~_i itself; higher levels are the relaxations of :func:`select`.
    The array reference of the compiled :func:`~des_swarm.model.kernels.best_cell`
    that :func:`select` runs (tests check that they agree).
    """
    if len(x) == 0:
        return None
    d_self = np.hypot(x[:, 0] - p[0], x[:, 1] - p[1])
    cost = cfg.kappa1 * d_self + cfg.kappa2 * np.hypot(x[:, 0] - p_t[0], x[:, 1] - p_t[1])
    far = d_self > r_s
    voronoi = np.ones(len(x), dtype=bool)
    for q in neighbour_positions:
        voronoi &= np.hypot(x[:, 0] - q[0], x[:, 1] - q[1]) >= d_self
    allowed = np.ones(len(x), dtype=bool)
    for e in exclude if exclude is not None else ():
        allowed &= np.hypot(x[:, 0] - e[0], x[:, 1] - e[1]) >= exclude_radius
    levels = (allowed & far & voronoi, allowed & far, allowed, far, np.ones_like(far))
    for level, mask in enumerate(levels):
        if mask.any():
            k = int(np.argmin(np.where(mask, cost, np.inf)))
            return level, float(cost[k]), x[k].copy()
    return None  # pragma: no cover - the last mask is all-true


@dataclass(frozen=True, slots=True)
class Decision:
    """Outcome of :func:`check`: why to recalculate (or None), whom to swap with, what to avoid."""

    reason: str | None
    swap_with: int | None = None
    exclude: tuple[np.ndarray, ...] = ()


def check(
    p: np.ndarray,
    target: np.ndarray,
    target_value: int,
    since_choice: float,
    neighbours: dict[int, Report],
    r_s: float,
    cfg: RecalcConfig,
) -> Decision:
    """The recalculation criteria, checked after the sensing step (docs/design.md).

    Args:
        p: The agent's position.
        target: Its target.
        target_value: Its own map's value at the target cell now.
        since_choice: Seconds since the target was chosen.
        neighbours: Fresh neighbour reports, by agent id.
        r_s: Sensing range.
        cfg: The ``[recalc]`` switches.
    """
    d_own = float(np.hypot(*(p - target)))
    if cfg.in_range and d_own < cfg.in_range_factor * r_s:
        return Decision(IN_RANGE)
    if cfg.known and target_value != UNIDENTIFIED:
        return Decision(KNOWN)
    if cfg.period > 0 and since_choice >= cfg.period:
        return Decision(PERIODIC)
    if not neighbours or not (cfg.crossed or cfg.too_close):
        return Decision(None)
    # Nearest neighbours first: an order that does not depend on the agents' labels.
    ids = list(neighbours)
    reps = list(neighbours.values())
    swap, close = neighbour_criteria(
        np.asarray(p, dtype=np.float64), np.asarray(target, dtype=np.float64), d_own,
        np.array([r.p for r in reps], dtype=np.float64),
        np.array([r.target for r in reps], dtype=np.float64),
        cfg.crossed, cfg.too_close, cfg.too_close_factor * r_s,
    )  # fmt: skip
    if swap >= 0:
        return Decision(CROSSED, swap_with=ids[swap])
    if len(close):
        return Decision(TOO_CLOSE, exclude=tuple(reps[k].target for k in close.tolist()))
    return Decision(None)
