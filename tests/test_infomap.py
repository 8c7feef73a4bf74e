"""des_swarm.model.infomap: the lattice join, order-free merging, disc sensing, occupation."""

from __future__ import annotations

import functools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from des_swarm.comm.messages import decode_map, encode_map
from des_swarm.model.infomap import (
    IDENTIFIED,
    OCCUPIED,
    UNIDENTIFIED,
    InformationMap,
    PeerView,
    join,
    join_all,
    join_into,
    newer,
    rank,
)
from des_swarm.model.world import Grid

SHAPE = (6, 7)
VALUES = st.sampled_from([UNIDENTIFIED, IDENTIFIED, OCCUPIED])
maps = hnp.arrays(np.int8, SHAPE, elements=VALUES)

# rank by hand: unidentified < identified < occupied
ORDER = {UNIDENTIFIED: 0, IDENTIFIED: 1, OCCUPIED: 2}


def _rank(m: np.ndarray) -> np.ndarray:
    m = np.asarray(m)
    return np.select([m == UNIDENTIFIED, m == IDENTIFIED, m == OCCUPIED], [0, 1, 2], -99)


def _join_ref(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.where(_rank(a) >= _rank(b), a, b)


def test_rank_order():
    r = rank(np.array([UNIDENTIFIED, IDENTIFIED, OCCUPIED], dtype=np.int8)).tolist()
    assert r[0] < r[1] < r[2]


def test_join_table():
    vals = [UNIDENTIFIED, IDENTIFIED, OCCUPIED]
    for a in vals:
        for b in vals:
            got = join(np.array([a], np.int8), np.array([b], np.int8))[0]
            assert got == max(a, b, key=ORDER.__getitem__)


@settings(max_examples=30, deadline=None)
@given(a=maps, b=maps)
def test_join_commutative(a, b):
    np.testing.assert_array_equal(join(a, b), join(b, a))


@settings(max_examples=30, deadline=None)
@given(a=maps, b=maps, c=maps)
def test_join_associative(a, b, c):
    np.testing.assert_array_equal(join(join(a, b), c), join(a, join(b, c)))


@settings(max_examples=40, deadline=None)
@given(a=maps)
def test_join_idempotent_and_zero_is_identity(a):
    np.testing.assert_array_equal(join(a, a), a)
    zero = np.zeros_like(a)
    np.testing.assert_array_equal(join(a, zero), a)
    np.testing.assert_array_equal(join(zero, a), a)


@settings(max_examples=40, deadline=None)
@given(a=maps, b=maps)
def test_join_is_monotone_least_upper_bound(a, b):
    j = join(a, b)
    assert j.dtype == np.int8
    assert set(np.unique(j)) <= {-1, 0, 1}
    assert (_rank(j) >= _rank(a)).all() and (_rank(j) >= _rank(b)).all()
    # least: each cell is one of the two inputs (the larger)
    np.testing.assert_array_equal(_rank(j), np.maximum(_rank(a), _rank(b)))
    np.testing.assert_array_equal(j, _join_ref(a, b))


@settings(max_examples=40, deadline=None)
@given(ms=st.lists(maps, min_size=1, max_size=6))
def test_join_all_equals_folding_join(ms):
    got = join_all(ms)
    assert got.dtype == np.int8
    np.testing.assert_array_equal(got, functools.reduce(join, ms))


@settings(max_examples=40, deadline=None)
@given(a=maps, b=maps)
def test_newer_is_strictly_more_knowledge(a, b):
    np.testing.assert_array_equal(newer(a, b), _rank(a) > _rank(b))


# ----------------------------------------------------------------------------- merging


def _grid(rows: int, cols: int) -> Grid:
    return Grid(x0=0.0, y0=0.0, cell=1.0, nx=cols, ny=rows)


@st.composite
def merge_scenarios(draw):
    """A base map, map deltas (windows of rows and columns, as map messages carry them),
    and a delivery with reorder, duplicates, delay."""
    rows, cols = draw(st.integers(1, 8)), draw(st.integers(1, 8))
    base = draw(hnp.arrays(np.int8, (rows, cols), elements=VALUES))
    deltas = []
    for _ in range(draw(st.integers(1, 6))):
        r0 = draw(st.integers(0, rows - 1))
        r1 = draw(st.integers(r0 + 1, rows))
        c0 = draw(st.integers(0, cols - 1))
        c1 = draw(st.integers(c0 + 1, cols))
        region = draw(hnp.arrays(np.int8, (r1 - r0, c1 - c0), elements=VALUES))
        deltas.append(((slice(r0, r1), slice(c0, c1)), region))
    k = len(deltas)
    # every message arrives at least once; some twice or more; a dropped one is
    # redelivered later (the permutation puts its copies anywhere)
    extra = draw(st.lists(st.integers(0, k - 1), max_size=2 * k))
    delivery = draw(st.permutations(list(range(k)) + extra))
    return base, deltas, delivery


def _deliver(base, deltas, order) -> InformationMap:
    """Deliver the deltas in ``order``, each through the map message encoding."""
    m = InformationMap(_grid(*base.shape))
    m.m[:] = base
    for idx in order:
        (rows, cols), region = deltas[idx]
        got_rows, got_cols, got = decode_map(encode_map(region, rows.start, cols.start))
        assert (got_rows, got_cols) == (rows, cols)
        m.merge(got, got_rows, got_cols)
    return m


@settings(max_examples=40, deadline=None)
@given(merge_scenarios())
def test_merge_independent_of_order_duplication_and_delay(scenario):
    base, deltas, delivery = scenario
    in_order = _deliver(base, deltas, range(len(deltas)))
    shuffled = _deliver(base, deltas, delivery)
    np.testing.assert_array_equal(shuffled.m, in_order.m)
    # and it is the join of the base with every delta placed in a full-size map
    expected = base.copy()
    for window, region in deltas:
        full = np.zeros_like(base)
        full[window] = region
        expected = _join_ref(expected, full)
    np.testing.assert_array_equal(in_order.m, expected)


@settings(max_examples=30, deadline=None)
@given(merge_scenarios())
def test_merge_returns_changed_count_and_redelivery_changes_nothing(scenario):
    base, deltas, _ = scenario
    m = InformationMap(_grid(*base.shape))
    m.m[:] = base
    for (rows, cols), region in deltas:
        before = m.m.copy()
        n = m.merge(region, rows, cols)
        assert n == int(np.count_nonzero(m.m != before))
        assert (_rank(m.m) >= _rank(before)).all()
        # the same message again: nothing to learn
        assert m.merge(region, rows, cols) == 0
    assert m.m.dtype == np.int8


def test_merge_touches_only_its_rows():
    m = InformationMap(_grid(5, 4))
    region = np.full((2, 4), IDENTIFIED, np.int8)
    assert m.merge(region, slice(1, 3)) == 8
    assert (m.m[1:3] == IDENTIFIED).all()
    assert (m.m[[0, 3, 4]] == UNIDENTIFIED).all()


def test_merge_touches_only_its_window_and_records_its_rows_and_columns():
    m = InformationMap(_grid(6, 9))
    assert m.window_changed_since(-1) == (slice(0, 6), slice(0, 9))  # every row and column
    since = m.changes
    assert since == 0 and m.window_changed_since(since) is None  # an empty map: nothing
    region = np.array([[0, 1, 0], [0, 0, -1]], np.int8)
    assert m.merge(region, slice(2, 4), slice(5, 8)) == 2
    expected = np.zeros((6, 9), np.int8)
    expected[2, 6], expected[3, 7] = IDENTIFIED, OCCUPIED
    np.testing.assert_array_equal(m.m, expected)
    assert m.window_changed_since(since) == (slice(2, 4), slice(6, 8))


@settings(max_examples=40, deadline=None)
@given(merge_scenarios())
def test_changed_window_holds_every_changed_cell(scenario):
    """What a map exchange relies on: cells changed since a count lie in the window."""
    base, deltas, _ = scenario
    m = InformationMap(_grid(*base.shape))
    since = m.changes
    for (rows, cols), region in deltas:
        m.merge(region, rows, cols)
    changed = m.m != 0
    win = m.window_changed_since(since)
    if not changed.any():
        assert win is None
        return
    outside = changed.copy()
    outside[win] = False
    assert not outside.any()
    r, c = np.nonzero(changed)  # and it is the bounding box, no larger
    assert win == (slice(r.min(), r.max() + 1), slice(c.min(), c.max() + 1))


def test_merge_never_downgrades_occupied():
    m = InformationMap(_grid(2, 2))
    m.m[:] = OCCUPIED
    assert m.merge(np.full((2, 2), IDENTIFIED, np.int8)) == 0
    assert (m.m == OCCUPIED).all()


# ----------------------------------------------------------------------------- sensing


@st.composite
def grids(draw):
    cell = draw(st.sampled_from([0.25, 0.5, 1.0, 2.0, 0.3, 0.7]))
    nx, ny = draw(st.integers(1, 40)), draw(st.integers(1, 40))
    x0 = draw(st.floats(-60, 60, allow_nan=False))
    y0 = draw(st.floats(-60, 60, allow_nan=False))
    return Grid(x0=x0, y0=y0, cell=cell, nx=nx, ny=ny)


@st.composite
def grid_and_point(draw):
    """A grid and a point in or near its area, often near an edge or a corner."""
    g = draw(grids())
    w, h = g.nx * g.cell, g.ny * g.cell
    kind = draw(st.sampled_from(["inside", "corner", "edge"]))
    jitter = st.floats(-3.0, 3.0, allow_nan=False)
    if kind == "inside":
        px = g.x0 + draw(st.floats(0, w, allow_nan=False))
        py = g.y0 + draw(st.floats(0, h, allow_nan=False))
    elif kind == "corner":
        px = g.x0 + draw(st.sampled_from([0.0, w])) + draw(jitter)
        py = g.y0 + draw(st.sampled_from([0.0, h])) + draw(jitter)
    else:
        px = g.x0 + draw(st.sampled_from([0.0, w])) + draw(jitter)
        py = g.y0 + draw(st.floats(0, h, allow_nan=False))
        if draw(st.booleans()):
            px, py = g.x0 + (py - g.y0) * w / h, g.y0 + (px - g.x0) * h / w
    return g, np.array([px, py])


def _disc_brute(g: Grid, p: np.ndarray, r: float) -> np.ndarray:
    c = g.centres()
    inside = (c[:, 0] - p[0]) ** 2 + (c[:, 1] - p[1]) ** 2 <= r * r
    return inside.reshape(g.shape)


@settings(max_examples=100, deadline=None)
@given(gp=grid_and_point(), r=st.floats(0.05, 12.0), seed=st.integers(0, 2**16))
def test_sense_disc_marks_exactly_the_cells_within_r_s(gp, r, seed):
    g, p = gp
    m = InformationMap(g)
    m.m[:] = np.random.default_rng(seed).choice(np.array([-1, 0, 1], np.int8), size=g.shape)
    before = m.m.copy()
    disc = _disc_brute(g, p, r)
    n = m.sense_disc(p, r)
    assert n == int(np.count_nonzero(disc & (before == UNIDENTIFIED)))
    expected = before.copy()
    expected[disc & (before == UNIDENTIFIED)] = IDENTIFIED
    np.testing.assert_array_equal(m.m, expected)
    assert m.sense_disc(p, r) == 0


def test_sense_disc_counts_from_empty_map():
    g = Grid(x0=-50.0, y0=-50.0, cell=1.0, nx=100, ny=100)
    m = InformationMap(g)
    n = m.sense_disc(np.array([0.5, 0.5]), 10.0)
    # centres (0.5 + i, 0.5 + j) with i^2 + j^2 <= 100: lattice points in a disc of radius 10
    assert n == 317
    assert np.count_nonzero(m.m == IDENTIFIED) == 317
    assert m.known_fraction() == pytest.approx(317 / 10_000)


def test_sense_disc_far_outside_the_area_marks_nothing():
    m = InformationMap(Grid(x0=0.0, y0=0.0, cell=1.0, nx=10, ny=10))
    assert m.sense_disc(np.array([100.0, -100.0]), 5.0) == 0
    assert not m.m.any()


# ----------------------------------------------------------------------------- occupation


@st.composite
def points_in_cells(draw):
    """A grid, distinct cells and one point strictly inside each of them."""
    g = draw(grids())
    cells = draw(
        st.lists(
            st.tuples(st.integers(0, g.ny - 1), st.integers(0, g.nx - 1)),
            min_size=1,
            max_size=20,
            unique=True,
        )
    )
    frac = st.floats(0.01, 0.99)
    pts = np.array(
        [[g.x0 + (c + draw(frac)) * g.cell, g.y0 + (r + draw(frac)) * g.cell] for r, c in cells]
    )
    return g, cells, pts


@settings(max_examples=30, deadline=None)
@given(gcp=points_in_cells(), seed=st.integers(0, 2**16))
def test_occupy_marks_the_cells_holding_the_points(gcp, seed):
    g, cells, pts = gcp
    m = InformationMap(g)
    m.m[:] = np.random.default_rng(seed).choice(np.array([-1, 0, 1], np.int8), size=g.shape)
    before = m.m.copy()
    rows, cols = np.array(cells).T
    n = m.occupy(pts)
    expected = before.copy()
    expected[rows, cols] = OCCUPIED
    np.testing.assert_array_equal(m.m, expected)
    assert n == int(np.count_nonzero(before[rows, cols] != OCCUPIED))
    for (r, c), pt in zip(cells, pts, strict=True):
        assert m.value_at(pt) == OCCUPIED == m.m[r, c]


def test_occupy_of_no_points():
    m = InformationMap(Grid(x0=0.0, y0=0.0, cell=1.0, nx=3, ny=3))
    assert m.occupy(np.empty((0, 2))) == 0
    assert not m.m.any()


def test_occupy_counts_cells_not_points():
    m = InformationMap(Grid(x0=0.0, y0=0.0, cell=1.0, nx=3, ny=3))
    n = m.occupy(np.array([[0.2, 0.2], [0.7, 0.7], [0.5, 0.1]]))
    assert np.count_nonzero(m.m == OCCUPIED) == 1
    assert n == 1


def test_occupy_mask_counts_new_cells():
    m = InformationMap(Grid(x0=0.0, y0=0.0, cell=1.0, nx=3, ny=3))
    m.m[0, 0] = OCCUPIED
    mask = np.zeros((3, 3), bool)
    mask[0, :] = True
    assert m.occupy_mask(mask) == 2
    assert (m.m[0] == OCCUPIED).all() and not m.m[1:].any()


# ----------------------------------------------------------------------------- values


OPS = st.one_of(
    st.tuples(st.just("sense"), st.floats(-5, 25), st.floats(-5, 25), st.floats(0.1, 8)),
    st.tuples(st.just("occupy"), st.floats(0, 19.99), st.floats(0, 19.99), st.just(0.0)),
    st.tuples(st.just("merge"), st.integers(0, 9), st.integers(0, 2**16), st.just(0.0)),
)


@settings(max_examples=40, deadline=None)
@given(ops=st.lists(OPS, max_size=12))
def test_values_stay_in_lattice_and_knowledge_only_grows(ops):
    g = Grid(x0=0.0, y0=0.0, cell=1.0, nx=20, ny=10)
    m = InformationMap(g)
    for kind, a, b, c in ops:
        before = m.m.copy()
        if kind == "sense":
            m.sense_disc(np.array([a, b]), c)
        elif kind == "occupy":
            m.occupy(np.array([[a, b / 2]]))
        else:
            r0 = int(a)
            region = np.random.default_rng(int(b)).choice(
                np.array([-1, 0, 1], np.int8), size=(10 - r0, 20)
            )
            m.merge(region, slice(r0, 10))
        assert m.m.dtype == np.int8
        assert set(np.unique(m.m)) <= {-1, 0, 1}
        assert (_rank(m.m) >= _rank(before)).all()


# ----------------------------------------------------------------------------- map deltas


@settings(max_examples=60, deadline=None)
@given(
    mine=hnp.arrays(np.int8, (7, 9), elements=VALUES),
    view=hnp.arrays(np.int8, (7, 9), elements=VALUES),
    window=st.tuples(st.integers(0, 7), st.integers(0, 7), st.integers(0, 9), st.integers(0, 9)),
    tell_all=st.booleans(),
)
def test_delta_is_what_the_view_lacks_in_the_window_and_joins_it(mine, view, window, tell_all):
    """InformationMap.delta (compiled) against the array definition of a map delta."""
    a, b, c, d = window
    rows, cols = slice(min(a, b), max(a, b)), slice(min(c, d), max(c, d))
    m = InformationMap(_grid(7, 9))
    m.m[:] = mine
    peer = PeerView.of(view)
    got = m.delta(peer, (rows, cols), tell_all=tell_all)
    got_view = peer.grid()
    tell = np.zeros((7, 9), bool)
    tell[rows, cols] = ((mine != 0) if tell_all else newer(mine, view))[rows, cols]
    told = np.where(tell, mine, 0).astype(np.int8)
    np.testing.assert_array_equal(got_view, join(view, told))
    if not tell.any():
        assert got is None
        return
    region, r0, c0 = got
    r, c = np.nonzero(tell)
    assert (r0, c0) == (r.min(), c.min()) and region.shape == (np.ptp(r) + 1, np.ptp(c) + 1)
    np.testing.assert_array_equal(region, told[r0 : r.max() + 1, c0 : c.max() + 1])
    assert region.dtype == np.int8


def test_a_region_that_does_not_fit_its_window_is_refused():
    m = InformationMap(_grid(4, 4))
    with pytest.raises(ValueError, match=r"shape \(2, 3\) does not fit the window rows 3:5"):
        m.merge(np.ones((2, 3), np.int8), slice(3, 5), slice(0, 3))
    with pytest.raises(ValueError, match="does not fit"):
        join_into(m.m, np.ones((1, 1), np.int8), slice(0, 1), slice(4, 5))


@settings(max_examples=40, deadline=None)
@given(
    before=merge_scenarios(),
    after=merge_scenarios(),
    noise=hnp.arrays(np.int8, (8, 8), elements=VALUES),
    tell_all=st.booleans(),
)
def test_delta_since_is_what_a_peer_that_had_the_map_lacks(before, after, noise, tell_all):
    """A peer's view holds the map as it was at count ``since`` (and more of its own):
    the delta over the tiles changed since is exactly what the view lacks."""
    m = InformationMap(Grid(x0=0.0, y0=0.0, cell=1.0, nx=40, ny=40))
    for (rows, cols), region in before[1]:  # somewhere in the first tile
        m.merge(region, rows, cols)
    view = np.zeros((40, 40), np.int8)
    view[:8, :8] = noise
    view = join(view, m.m)
    since = m.changes
    for (rows, cols), region in after[1]:  # and in a tile far away
        m.merge(
            region, slice(rows.start + 20, rows.stop + 20), slice(cols.start + 25, cols.stop + 25)
        )
    old_view = view.copy()
    peer = PeerView.of(view)
    got = m.delta_since(peer, since if not tell_all else 0, tell_all=tell_all)
    told = np.where((m.m != 0) if tell_all else newer(m.m, old_view), m.m, 0).astype(np.int8)
    np.testing.assert_array_equal(peer.grid(), join(old_view, m.m))
    if not told.any():
        assert got is None
        return
    region, r0, c0 = got
    placed = np.zeros_like(told)
    placed[r0 : r0 + region.shape[0], c0 : c0 + region.shape[1]] = region
    np.testing.assert_array_equal(placed, told)
    assert region[0].any() and region[-1].any() and region[:, 0].any() and region[:, -1].any()


@settings(max_examples=40, deadline=None)
@given(
    grid=hnp.arrays(np.int8, st.tuples(st.integers(1, 40), st.integers(1, 40)), elements=VALUES),
    region=hnp.arrays(np.int8, (5, 6), elements=VALUES),
    corner=st.tuples(st.integers(0, 35), st.integers(0, 34)),
)
def test_a_peer_view_is_the_grid_it_holds_tile_by_tile(grid, region, corner):
    """PeerView.of and grid() are inverse, and a merge joins the region into the view."""
    view = PeerView.of(grid)
    np.testing.assert_array_equal(view.grid(), grid)
    assert view.tiles.shape[2:] == (16, 16)
    ny, nx = grid.shape
    r0, c0 = min(corner[0], ny - 1), min(corner[1], nx - 1)
    region = region[: ny - r0, : nx - c0]
    m = InformationMap(_grid(ny, nx))
    m.merge(region, slice(r0, r0 + region.shape[0]), slice(c0, c0 + region.shape[1]), also=view)
    expect = grid.copy()
    window = (slice(r0, r0 + region.shape[0]), slice(c0, c0 + region.shape[1]))
    expect[window] = join(grid[window], region)
    np.testing.assert_array_equal(view.grid(), expect)
    np.testing.assert_array_equal(m.m[window], join(np.zeros_like(region), region))
