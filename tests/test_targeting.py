"""Anti-flocking target selection: the windowed search equals eq. (16) over the whole grid."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from des_swarm.config import RecalcConfig, TargetingConfig, WorldConfig
from des_swarm.model.kernels import best_cell
from des_swarm.model.targeting import (
    CROSSED,
    IN_RANGE,
    KNOWN,
    TOO_CLOSE,
    Report,
    _best,
    benefit,
    check,
    select,
    voronoi_reach,
)
from des_swarm.model.world import World

WORLD = World(WorldConfig(x_range=(-30.0, 30.0), y_range=(-20.0, 20.0), obstacles=()))
GRID = WORLD.grid
CENTRES = GRID.centres()


def brute_force(m, p, p_t, neighbours, r_s, cfg):
    """Eq. (16) literally: the argmax of eq. (14) over X~, with select's relaxations."""
    xi = benefit(m.ravel(), CENTRES, p, p_t, cfg)
    d = np.linalg.norm(CENTRES - p, axis=1)
    vor = np.ones(len(CENTRES), bool)
    for q in neighbours:
        vor &= np.linalg.norm(CENTRES - q, axis=1) >= d
    open_ = m.ravel() == 0
    for mask in (open_ & (d > r_s) & vor, open_ & (d > r_s), open_):
        if mask.any():
            return CENTRES[np.argmax(np.where(mask, xi, -1.0))]
    return None


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    known=st.floats(0.0, 0.995),
    n_neighbours=st.integers(0, 3),
)
def test_select_is_the_argmax_of_the_benefit(seed, known, n_neighbours):
    rng = np.random.default_rng(seed)
    m = np.where(rng.random(GRID.shape) < known, 1, 0).astype(np.int8)
    m[rng.random(GRID.shape) < 0.05] = -1
    lo, hi = WORLD.bounds
    p, p_t = rng.uniform(lo, hi), rng.uniform(lo, hi)
    neighbours = rng.uniform(lo, hi, size=(n_neighbours, 2))
    cfg = TargetingConfig()
    got = select(m, GRID, p, p_t, neighbours, 10.0, cfg)
    want = brute_force(m, p, p_t, neighbours, 10.0, cfg)
    if want is None:
        assert got is None
    else:
        np.testing.assert_array_equal(got, want)


def test_criteria():
    cfg = RecalcConfig()
    p, target = np.array([0.0, 0.0]), np.array([30.0, 0.0])
    assert check(p, np.array([5.0, 0.0]), 0, 0.0, {}, 10.0, cfg).reason == IN_RANGE
    assert check(p, target, 1, 0.0, {}, 10.0, cfg).reason == KNOWN
    assert check(p, target, 0, 0.0, {}, 10.0, cfg).reason is None
    # j sits next to our target and is heading for a target next to us: swap.
    crossed = {1: Report(0.0, np.array([29.0, 1.0]), np.array([1.0, 1.0]))}
    d = check(p, target, 0, 0.0, crossed, 10.0, cfg)
    assert d.reason == CROSSED and d.swap_with == 1
    # j's target is within r_s of ours and j is nearer its own: we recalculate, avoiding it.
    close = {2: Report(0.0, np.array([31.0, 9.0]), np.array([30.0, 5.0]))}
    d = check(p, target, 0, 0.0, close, 10.0, cfg)
    assert d.reason == TOO_CLOSE and np.allclose(d.exclude[0], [30.0, 5.0])
    off = RecalcConfig(too_close=False, crossed=False)
    assert check(p, target, 0, 0.0, {**crossed, **close}, 10.0, off).reason is None


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    known=st.floats(0.0, 0.999),
    n_neighbours=st.integers(0, 3),
    n_exclude=st.integers(0, 2),
)
def test_compiled_search_is_the_array_search(seed, known, n_neighbours, n_exclude):
    """kernels.best_cell gives _best's (level, cost, cell) on any window, ties included."""
    rng = np.random.default_rng(seed)
    m = np.where(rng.random(GRID.shape) < known, 1, 0).astype(np.int8)
    lo, hi = WORLD.bounds
    # cells on a lattice of the grid: many exact ties in cost
    p = np.round(rng.uniform(lo, hi)) + 0.5 * rng.integers(0, 2)
    p_t = p if rng.random() < 0.3 else rng.uniform(lo, hi)
    nbrs = rng.uniform(lo, hi, size=(n_neighbours, 2))
    excl = rng.uniform(lo, hi, size=(n_exclude, 2))
    r0, c0 = rng.integers(0, GRID.ny), rng.integers(0, GRID.nx)
    r1, c1 = rng.integers(r0, GRID.ny + 1), rng.integers(c0, GRID.nx + 1)
    cfg = TargetingConfig()
    sub = m[r0:r1, c0:c1]
    r, c = np.nonzero(sub == 0)
    x = np.column_stack([GRID.xc[c0:c1][c], GRID.yc[r0:r1][r]])
    want = _best(x, p, p_t, nbrs, 10.0, cfg, excl, 15.0)
    level, cost, bx, by = best_cell(
        m, r0, r1, c0, c1, GRID.xc, GRID.yc, p, p_t, nbrs, excl, 15.0, 10.0,
        cfg.kappa1, cfg.kappa2,
    )  # fmt: skip
    if want is None:
        assert level == -1
    else:
        assert (level, cost) == (want[0], want[1])
        np.testing.assert_array_equal([bx, by], want[2])


BIG = World(WorldConfig(x_range=(-150.0, 150.0), y_range=(-100.0, 100.0), obstacles=())).grid


@settings(max_examples=150, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    ring=st.integers(2, 8),
    arc=st.floats(0.5, 1.0),
    spread=st.floats(8.0, 40.0),
    sensed=st.floats(0.0, 80.0),
)
def test_select_stops_early_only_when_the_whole_grid_agrees(seed, ring, arc, spread, sensed):
    """An agent among neighbours (all round it, or on one side: its Voronoi cell bounded or
    not), the part of its Voronoi cell within ``sensed`` known: the search may stop
    widening at level 1 once that cell lies inside its window; the answer must be the
    whole-grid search's."""
    rng = np.random.default_rng(seed)
    p = rng.uniform(-100.0, 100.0, 2) * np.array([1.0, 0.6])
    angles = np.sort(rng.uniform(0, 2 * np.pi * arc, ring))
    unit = np.c_[np.cos(angles), np.sin(angles)]
    neighbours = p + spread * rng.uniform(0.6, 1.4, (ring, 1)) * unit
    xx, yy = np.meshgrid(BIG.xc, BIG.yc)
    d = np.hypot(xx - p[0], yy - p[1])
    mine = np.ones(BIG.shape, bool)
    for q in neighbours:
        mine &= np.hypot(xx - q[0], yy - q[1]) >= d
    m = np.zeros(BIG.shape, dtype=np.int8)
    m[(mine & (d <= sensed)) | (rng.random(BIG.shape) < 0.2)] = 1
    p_t = p + rng.uniform(-15.0, 15.0, 2)
    cfg = TargetingConfig()
    exclude = p + rng.uniform(-20.0, 20.0, (int(rng.integers(0, 3)), 2))
    got = select(m, BIG, p, p_t, neighbours, 10.0, cfg, exclude, 5.0)
    level, _, x, y = best_cell(
        m, 0, BIG.ny, 0, BIG.nx, BIG.xc, BIG.yc, p, p_t, neighbours, exclude.reshape(-1, 2),
        5.0, 10.0, cfg.kappa1, cfg.kappa2,
    )  # fmt: skip
    assert (got is None) == (level < 0)
    if got is not None:
        np.testing.assert_array_equal(got, [x, y])


def test_the_voronoi_reach_bounds_the_cells_nearer_the_agent():
    rng = np.random.default_rng(11)
    centres = BIG.centres()
    for _ in range(200):
        p = rng.uniform(-100.0, 100.0, 2)
        neighbours = p + rng.uniform(-40.0, 40.0, (int(rng.integers(0, 7)), 2))
        reach = voronoi_reach(p, neighbours, BIG)
        d = np.hypot(*(centres - p).T)
        inside = np.ones(len(centres), bool)
        for q in neighbours:
            inside &= np.hypot(*(centres - q).T) >= d
        cheb = np.abs(centres - p).max(axis=1)
        assert cheb[inside].max() <= reach + 1e-9


def _criteria_reference(p, target, neighbours, r_s, cfg):
    """crossed and too_close as a plain loop over the neighbours, nearest first (stable)."""
    d_own = float(np.hypot(*(p - target)))
    order = sorted(neighbours.items(), key=lambda kv: float(np.hypot(*(kv[1].p - p))))
    close = []
    for j, rep in order:
        d_j_own = float(np.hypot(*(rep.p - rep.target)))
        if cfg.crossed and float(np.hypot(*(rep.p - target))) < d_own:
            if float(np.hypot(*(p - rep.target))) < d_j_own:
                return "crossed", j, ()
        if cfg.too_close and float(np.hypot(*(rep.target - target))) < cfg.too_close_factor * r_s:
            if d_j_own < d_own:
                close.append(tuple(rep.target))
    return ("too_close", None, tuple(close)) if close else (None, None, ())


@settings(max_examples=300, deadline=None)
@given(
    seed=st.integers(0, 100_000),
    k=st.integers(0, 9),
    switches=st.sampled_from([(True, True), (True, False), (False, True)]),
    grid_points=st.booleans(),
)
def test_compiled_neighbour_criteria_are_the_loop(seed, k, switches, grid_points):
    """Same decision, same neighbour swapped with, same targets avoided in the same order;
    positions on a 1 m grid make equal distances (ties keep the table's order)."""
    rng = np.random.default_rng(seed)
    crossed, too_close = switches
    cfg = RecalcConfig(in_range=False, known=False, crossed=crossed, too_close=too_close)

    def point():
        x = rng.uniform(-20.0, 20.0, 2)
        return np.round(x) if grid_points else x

    p, target = point(), point()
    ids = rng.permutation(50)[:k].tolist()
    neighbours = {j: Report(0.0, point(), point()) for j in ids}
    d = check(p, target, 0, 0.0, neighbours, 10.0, cfg)
    got = (d.reason, d.swap_with, tuple(tuple(t) for t in d.exclude))
    assert got == _criteria_reference(p, target, neighbours, 10.0, cfg)
