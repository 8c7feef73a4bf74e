"""des_swarm.model.enclosure and reachability: the oracle-free fill and the unreachable free cells.

Maps are generated from rasterised shapes (random simple polygons, rings with
gaps, notches); the oracles are independent: a 4-connected labelling of the
non-occupied cells (what touches the border is outside), and the world's own
ground truth.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from matplotlib.path import Path as MplPath
from scipy import ndimage

import des_swarm as ds
from des_swarm.config import ObstacleSpec, WorldConfig, from_dict
from des_swarm.model.enclosure import (
    ChordStore,
    corner_chord,
    corner_view,
    enclosure_fill,
    enclosure_labels,
    mouth_view,
    pocket_cells,
    pocket_known,
    proximity_cells,
    segment_cells,
    sensed_from,
    straight_sides,
    trace_cells,
    window_fill,
)
from des_swarm.model.infomap import IDENTIFIED, OCCUPIED, UNIDENTIFIED
from des_swarm.model.reachability import (
    reachable_cells,
    regions_on_map,
    undeterminable_inside,
    unreachable_free,
    unreachable_free_in,
    unsensable_from,
    unsensable_in,
)
from des_swarm.model.world import World

FOUR = ndimage.generate_binary_structure(2, 1)


def random_polygon(rng: np.random.Generator, n: int, centre, r_min: float, r_max: float):
    """Random simple polygon, star-shaped about ``centre`` (sorted angles, random radii)."""
    a = np.sort(rng.uniform(0, 2 * math.pi, n))
    a = a[np.diff(np.concatenate([a, [a[0] + 2 * math.pi]])) > 1e-3]
    r = rng.uniform(r_min, r_max, len(a))
    return tuple(zip(centre[0] + r * np.cos(a), centre[1] + r * np.sin(a), strict=True))


def world_of(*polys, extent=50.0) -> World:
    obs = tuple(ObstacleSpec(kind="polygon", vertices=tuple(map(tuple, v))) for v in polys)
    return World(WorldConfig(x_range=(-extent, extent), y_range=(-extent, extent), obstacles=obs))


def inner_boundary(region: np.ndarray) -> np.ndarray:
    """Cells of ``region`` with a 4-neighbour outside it (a closed 8-connected loop)."""
    return region & ~ndimage.binary_erosion(region, structure=FOUR, border_value=0)


def outside_oracle(m: np.ndarray) -> np.ndarray:
    """Non-occupied cells 4-connected to the map's border through non-occupied cells."""
    labels, _ = ndimage.label(m != OCCUPIED, structure=FOUR)
    border = np.unique(np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]]))
    return np.isin(labels, border[border > 0])


# ----------------------------------------------------------------------------- the fill


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(3, 30), band=st.floats(0.0, 6.0))
def test_random_polygons_fill_exactly_their_inside(seed, n, band):
    """Boundary occupied, a sensed band round it: the fill is the inside less the boundary."""
    rng = np.random.default_rng(seed)
    verts = random_polygon(rng, n, rng.uniform(-15, 15, 2), 4.0, 30.0)
    w = world_of(verts)
    inside = w.truth == -1
    wall = inner_boundary(inside)
    m = np.where(wall, OCCUPIED, UNIDENTIFIED).astype(np.int8)
    # What agents sensed: every outside cell within `band` of the obstacle, and the cells
    # of the pockets the rasterised shape encloses (free cells 8-walled in: a notch
    # narrower than a cell); the far field stays unidentified.
    outside_far = ndimage.distance_transform_edt(~inside) > band + 1
    pockets = ~inside & ~outside_oracle(np.where(inside, OCCUPIED, 0))
    m[~inside & (~outside_far | pockets)] = IDENTIFIED
    fill = enclosure_fill(m)
    np.testing.assert_array_equal(fill, inside & ~wall)
    assert not fill[w.truth == 1].any()


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), p_occ=st.floats(0.05, 0.6), p_id=st.floats(0.0, 0.6))
def test_fill_is_exactly_the_unidentified_cells_cut_off_from_the_border(seed, p_occ, p_id):
    rng = np.random.default_rng(seed)
    u = rng.random((30, 40))
    m = np.where(u < p_occ, OCCUPIED, np.where(u < p_occ + p_id, IDENTIFIED, UNIDENTIFIED))
    m = m.astype(np.int8)
    fill = enclosure_fill(m)
    expect = (m == UNIDENTIFIED) & ~outside_oracle(m)
    np.testing.assert_array_equal(fill, expect)
    assert not fill[m != UNIDENTIFIED].any()  # never an identified or occupied cell


def ring_map(radius: float, gap_deg: float = 0.0, size: int = 60) -> np.ndarray:
    """An occupied ring (8-connected, cells of a dense circle), unknown elsewhere."""
    m = np.zeros((size, size), dtype=np.int8)
    a = np.linspace(0, 2 * math.pi, 4000, endpoint=False)
    a = a[(a >= math.radians(gap_deg)) | (gap_deg == 0)]
    c = size / 2
    m[(c + radius * np.sin(a)).astype(int), (c + radius * np.cos(a)).astype(int)] = OCCUPIED
    return m


def test_a_closed_ring_fills_its_inside():
    m = ring_map(15.0)
    fill = enclosure_fill(m)
    inside = ~outside_oracle(m) & (m != OCCUPIED)
    assert fill.sum() > 0.9 * math.pi * 14**2
    np.testing.assert_array_equal(fill, inside)
    labels, count = enclosure_labels(m)
    assert count == 1 and (labels > 0).sum() == fill.sum()


@pytest.mark.parametrize("gap_deg", [5.0, 20.0, 90.0])
def test_a_ring_with_a_gap_fills_nothing(gap_deg):
    assert not enclosure_fill(ring_map(15.0, gap_deg)).any()


def test_diagonal_contact_closes_a_loop_but_a_one_cell_gap_does_not():
    m = np.zeros((7, 7), dtype=np.int8)
    m[1, 1:6] = m[5, 1:6] = m[1:6, 1] = m[1:6, 5] = OCCUPIED  # a square loop round 3 x 3 cells
    cut = m.copy()
    cut[5, 5] = UNIDENTIFIED  # the corner is gone: (4, 5) and (5, 4) still touch diagonally
    np.testing.assert_array_equal(np.argwhere(enclosure_fill(cut)).min(axis=0), [2, 2])
    assert enclosure_fill(cut).sum() == 9
    gap = m.copy()
    gap[3, 5] = UNIDENTIFIED  # a gap in a side: the inside leaks out
    assert not enclosure_fill(gap).any()


def test_identified_cells_inside_are_never_filled_but_do_not_open_the_loop():
    m = ring_map(15.0)
    m[28:32, 28:32] = IDENTIFIED
    fill = enclosure_fill(m)
    assert fill.any() and not fill[28:32, 28:32].any()


def test_an_obstacle_on_the_map_border_is_not_filled():
    m = np.zeros((20, 20), dtype=np.int8)
    m[5, :10] = m[:6, 9] = OCCUPIED  # closed only by the border
    assert not enclosure_fill(m).any()


# ----------------------------------------------------------------------------- traces


U = ((-20.0, -20.0), (20.0, -20.0), (20.0, 20.0), (4.0, 20.0), (4.0, -5.0), (-4.0, -5.0),
     (-4.0, 20.0), (-20.0, 20.0))  # fmt: skip
"""A U with a notch 8 m wide and 25 m deep (narrower than 2 d_o = 12)."""


def dense_boundary(verts, step: float = 0.3) -> np.ndarray:
    v = np.asarray(verts, float)
    out = []
    for a, b in zip(v, np.roll(v, -1, axis=0), strict=True):
        k = max(int(np.linalg.norm(b - a) / step), 1)
        out.append(a + np.linspace(0, 1, k, endpoint=False)[:, None] * (b - a))
    return np.concatenate(out + [v[:1]])


def test_a_dense_trace_closes_and_fills_the_polygon():
    w = world_of(U)
    trace = dense_boundary(U)
    barrier = trace_cells(trace, w.grid, max_gap=1.0)
    m = np.where(barrier, OCCUPIED, UNIDENTIFIED).astype(np.int8)
    fill = enclosure_fill(m)
    inside = w.truth == -1
    assert not fill[~inside].any()  # the notch is outside the traced loop: never filled
    assert fill.sum() >= 0.9 * (inside & ~barrier).sum()


def test_a_trace_that_skips_the_notch_leaves_a_gap():
    """An agent outside the notch senses its two mouth corners only: the jump stays open."""
    w = world_of(U)
    outline = ((-20.0, -20.0), (20.0, -20.0), (20.0, 20.0), (4.0, 20.0), (-4.0, 20.0),
               (-20.0, 20.0))  # fmt: skip
    trace = dense_boundary(outline)
    # Remove the samples across the mouth: the closest point jumps from (4, 20) to (-4, 20).
    across = (np.abs(trace[:, 0]) < 4.0) & (trace[:, 1] == 20.0)
    trace = trace[~across]
    barrier = trace_cells(trace, w.grid, max_gap=2.0)
    m = np.where(barrier, OCCUPIED, UNIDENTIFIED).astype(np.int8)
    assert not enclosure_fill(m).any()  # open loop: no fill, never a wrong one
    closed = trace_cells(trace, w.grid, max_gap=10.0)  # a gap allowed across the mouth
    fill = enclosure_fill(np.where(closed, OCCUPIED, UNIDENTIFIED).astype(np.int8))
    assert fill[w.truth == 1].any()  # ... fills the notch: why max_gap must stay small


def test_trace_cells_holds_every_point_and_is_8_connected():
    g = World(WorldConfig()).grid
    rng = np.random.default_rng(0)
    pts = np.cumsum(rng.normal(0, 0.7, (200, 2)), axis=0)
    cells = trace_cells(pts, g, max_gap=np.inf)
    r, c = g.cell_of(pts)
    assert cells[r, c].all()
    _, count = ndimage.label(cells, structure=np.ones((3, 3)))
    assert count == 1


# ----------------------------------------------------------------------------- reachability


def test_open_area_has_no_unreachable_free_cells():
    w = World(WorldConfig(obstacles=()))
    assert not unreachable_free_in(w, 6.0, 10.0).any()


def test_a_deep_narrow_notch_is_unreachable_but_a_wide_bay_is_not():
    w = world_of(U)
    un = unreachable_free_in(w, 6.0, 10.0)
    xx, yy = np.meshgrid(w.grid.xc, w.grid.yc)
    notch = (np.abs(xx) < 4) & (yy > -5) & (yy < 20)
    assert un.any() and not un[~notch].any()
    # A centre can come to (0, 20 + sqrt(6^2 - 4^2)) = (0, 24.5) above the mouth, so the
    # notch is sensed down to y ~ 14.5 and unreachable below.
    assert not un[notch & (yy > 16)].any()
    assert un[notch & (yy < 14)].all()
    wide = ((-20.0, -20.0), (20.0, -20.0), (20.0, 20.0), (14.0, 20.0), (14.0, -5.0),
            (-14.0, -5.0), (-14.0, 20.0), (-20.0, 20.0))  # fmt: skip
    assert not unreachable_free_in(world_of(wide), 6.0, 10.0).any()


def test_unreachable_cells_are_free_and_far_from_reachable_ones():
    rng = np.random.default_rng(7)
    w = world_of(random_polygon(rng, 24, (0.0, 0.0), 5.0, 35.0))
    g = w.grid
    clearance = w.clearance(g.centres()).reshape(g.shape)
    reach = reachable_cells(w.truth, g.cell, 6.0, clearance)
    un = unreachable_free(w.truth, g.cell, 6.0, 10.0, clearance)
    assert (w.truth[un] == 1).all()
    centres = g.centres().reshape(*g.shape, 2)
    rp = centres[reach]
    for q in centres[un][:: max(1, un.sum() // 50)]:
        assert np.hypot(*(rp - q).T).min() > 10.0


def test_a_room_behind_a_narrow_door_is_unreachable_from_outside():
    # A square room (30 m) whose door is 8 m wide: agents that start outside never enter.
    ring = ((-20.0, -20.0), (20.0, -20.0), (20.0, 20.0), (4.0, 20.0), (4.0, 16.0),
            (16.0, 16.0), (16.0, -16.0), (-16.0, -16.0), (-16.0, 16.0), (-4.0, 16.0),
            (-4.0, 20.0), (-20.0, 20.0))  # fmt: skip
    w = world_of(ring)
    xx, yy = np.meshgrid(w.grid.xc, w.grid.yc)
    room = (np.abs(xx) < 15) & (np.abs(yy) < 15)
    from_outside = unreachable_free_in(w, 6.0, 10.0, starts=np.array([[-40.0, -40.0]]))
    from_inside = unreachable_free_in(w, 6.0, 10.0, starts=np.array([[0.0, 0.0]]))
    assert from_outside[room].all()
    assert not from_inside[room].any() and from_inside[np.abs(xx) > 30].all()
    assert not unreachable_free_in(w, 6.0, 10.0)[room].any()  # no starts: every region counts


def _unsensable_brute(occupied: np.ndarray, cell: float, d: float, r_s: float, start):
    """The oracle of :func:`unsensable_from`: pairwise distances and a breadth-first search."""
    ny, nx = occupied.shape
    centres = np.stack(np.meshgrid((np.arange(nx) + 0.5) * cell, (np.arange(ny) + 0.5) * cell),
                       axis=-1).reshape(-1, 2)  # fmt: skip
    occ = centres[occupied.reshape(-1)]
    clear = np.full(len(centres), np.inf)
    if len(occ):
        clear = np.hypot(*(centres[:, None, :] - occ[None, :, :]).transpose(2, 0, 1)).min(1)
    ok = (~occupied.reshape(-1)) & (clear - 0.5 * cell >= d)
    seen = np.zeros(len(centres), dtype=bool)
    todo = [start[0] * nx + start[1]] if ok[start[0] * nx + start[1]] else []
    for k in todo:
        seen[k] = True
    while todo:
        k = todo.pop()
        r, c = divmod(k, nx)
        for rr, cc in ((r + 1, c), (r - 1, c), (r, c + 1), (r, c - 1)):
            j = rr * nx + cc
            if 0 <= rr < ny and 0 <= cc < nx and ok[j] and not seen[j]:
                seen[j] = True
                todo.append(j)
    reach = centres[seen]
    dist = np.hypot(*(centres[:, None, :] - reach[None, :, :]).transpose(2, 0, 1)).min(1)
    return (dist > r_s + 1e-9).reshape(ny, nx)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(3, 14), door=st.floats(0.0, 16.0))
def test_an_agents_map_rules_out_what_its_occupied_cells_close_off(seed, n, door):
    """A traced boundary with a door: the regions and the unsensable cells, against brute force."""
    rng = np.random.default_rng(seed)
    cell, d, r_s, size = 1.0, 5.0, 10.0, 48
    xx, yy = np.meshgrid((np.arange(size) + 0.5) * cell, (np.arange(size) + 0.5) * cell)
    a = np.sort(rng.uniform(0, 2 * math.pi, n))
    r = rng.uniform(8.0, 18.0, n)
    poly = MplPath(np.column_stack([24 + r * np.cos(a), 24 + r * np.sin(a)]))
    inside = poly.contains_points(np.column_stack([xx.ravel(), yy.ravel()])).reshape(size, size)
    occupied = inner_boundary(inside) & ~((np.abs(xx - 24) < door / 2) & (yy > 24))
    start = (1, 1)
    labels = regions_on_map(occupied, cell, d)
    assert labels[start] > 0
    got = unsensable_from(labels == labels[start], cell, r_s)
    np.testing.assert_array_equal(got, _unsensable_brute(occupied, cell, d, r_s, start))
    if not occupied.any():
        assert not got.any()


def test_a_door_wider_than_twice_the_clearance_opens_the_room_to_targets():
    """The room of the test above: its inside is ruled out behind a 8 m door, not a 14 m one."""
    cell = 1.0
    xx, yy = np.meshgrid(np.arange(-49.5, 50), np.arange(-49.5, 50))
    ring = (np.maximum(np.abs(xx), np.abs(yy)) > 15) & (np.maximum(np.abs(xx), np.abs(yy)) < 17)
    centre = np.hypot(xx, yy) < 3
    for door, ruled_out in ((8.0, True), (14.0, False)):
        occupied = ring & ~((np.abs(xx) < door / 2) & (yy > 0))
        labels = regions_on_map(occupied, cell, 5.0)
        got = unsensable_from(labels == labels[0, 0], cell, 10.0)
        assert (got[centre] == ruled_out).all()
        assert not got[np.maximum(np.abs(xx), np.abs(yy)) > 16].any()  # outside: all sensable


def test_the_walls_round_a_deep_narrow_notch_are_undeterminable_and_nothing_else():
    """Inside cells that share an unsensed region with the notch's free cells; none elsewhere."""
    w = world_of(U)
    unsensed = unsensable_in(w, 6.0, 10.0)
    und = undeterminable_inside(w.truth, unsensed)
    assert und.any() and (w.truth[und] == -1).all() and unsensed[und].all()
    # 4-connected, through unsensed cells, to an unreachable free cell: grow the
    # notch's unreachable cells through the unsensed ones and find the same set.
    free_seed = unsensed & (w.truth == 1)
    grown = ndimage.binary_propagation(free_seed, structure=FOUR, mask=unsensed)
    assert np.array_equal(und, grown & (w.truth == -1))
    # The deep inside of a convex obstacle is unsensable too, but closed: determinable.
    square = ((-20.0, -20.0), (20.0, -20.0), (20.0, 20.0), (-20.0, 20.0))
    ws = world_of(square)
    us = unsensable_in(ws, 6.0, 10.0)
    assert us.any() and not undeterminable_inside(ws.truth, us).any()
    wide = ((-20.0, -20.0), (20.0, -20.0), (20.0, 20.0), (14.0, 20.0), (14.0, -5.0),
            (-14.0, -5.0), (-14.0, 20.0), (-20.0, 20.0))  # fmt: skip
    ww = world_of(wide)
    assert not undeterminable_inside(ww.truth, unsensable_in(ww, 6.0, 10.0)).any()


def test_a_run_reports_the_unreachable_free_cells_apart():
    """The summary counts the notch's free cells no agent can sense, and coverage without them."""
    data = {
        "world": {
            "x_range": [-50.0, 50.0],
            "y_range": [-50.0, 50.0],
            "obstacles": [{"kind": "polygon", "vertices": [list(v) for v in U]}],
        },
        "sim": {"t_max": 1.0},
    }
    cfg = from_dict(data)
    s = ds.run(cfg, seed=0).summary
    expected = unreachable_free_in(World(cfg.world), 6.0, 10.0, None)
    assert s["unreachable_free_cells"] == int(expected.sum()) > 0
    assert 0 < s["reachable_coverage"] < 1 and s["reachable_coverage"] > s["coverage"] * 0.99
    w = World(cfg.world)
    und = undeterminable_inside(w.truth, unsensable_in(w, 6.0, 10.0, None))
    assert s["undeterminable_inside_cells"] == int(und.sum()) > 0
    assert s["determinable_coverage"] >= s["reachable_coverage"]
    open_area = from_dict({"world": {"obstacles": []}, "sim": {"t_max": 1.0}})
    assert ds.run(open_area, seed=0).summary["unreachable_free_cells"] == 0


# ----------------------------------------------------------------------------- corners and mouths


def corner_samples(d: float = 7.0) -> tuple[np.ndarray, np.ndarray]:
    """An agent at distance d rounds the concave corner (0, 0) of an L: along y = 0, then x = 0.

    The free wedge is x < 0, y > 0; the closest point jumps from the foot on
    y = 0 to the foot on x = 0 as the agent crosses the bisector.
    """
    p = np.array([(-d - 0.4, d), (-d - 0.1, d), (-d + 0.05, d + 0.1), (-d + 0.05, d + 0.3)])
    q = np.array([(p[0, 0], 0.0), (p[1, 0], 0.0), (0.0, p[2, 1]), (0.0, p[3, 1])])
    return p, q


def test_a_concave_corner_gives_its_chord_and_corner():
    p, q = corner_samples()
    chord = corner_chord(p, q, r_s=10.0)
    assert chord is not None
    a, b, c = chord
    np.testing.assert_allclose(a, q[1])
    np.testing.assert_allclose(b, q[2])
    np.testing.assert_allclose(c, (0.0, 0.0), atol=1e-9)


def test_a_corner_beyond_sensing_range_gives_no_chord():
    p, q = corner_samples()
    assert corner_chord(p, q, r_s=9.5) is None  # the corner is 9.9 m away: pocket not sensed


def test_a_corner_beyond_sensing_range_counts_once_its_pocket_is_identified():
    """recognition.chord_pocket_known: the map, not one sample's disc, vouches for the pocket."""
    p, q = corner_samples()
    assert corner_chord(p, q, r_s=9.5) is None
    chord = corner_chord(p, q, r_s=math.inf)  # the kite test skipped; every other test holds
    assert chord is not None
    g = world_of(((0.0, 0.0), (0.0, -15.0), (15.0, -15.0), (15.0, 0.0))).grid
    pocket = pocket_cells(g, np.array(chord)[None])
    assert pocket.sum() > 10
    m = np.full(g.shape, UNIDENTIFIED, dtype=np.int8)
    assert not pocket_known(m, g, chord)
    m[pocket] = IDENTIFIED
    assert pocket_known(m, g, chord)
    r, c = np.argwhere(pocket)[len(np.argwhere(pocket)) // 2]
    m[r, c] = UNIDENTIFIED  # one cell of the pocket nobody sensed
    assert not pocket_known(m, g, chord)
    p_away, q_away = p.copy(), q.copy()
    p_away[[0, 1]], q_away[[0, 1]] = p[[1, 0]], q[[1, 0]]
    assert corner_chord(p_away, q_away, r_s=math.inf) is None  # the other tests still apply


def test_a_corner_of_a_short_arm_gives_its_chord_from_one_foot_each_side():
    """The side y = 0 ends 7 m from the corner, at the arm's tip (-7, 0): the agent, 7 m out,
    is over the side for one sample only before the jump; the sample before sees the tip."""
    p = np.array([(-7.3, 7.0), (-6.95, 7.0), (-6.9, 7.1), (-6.9, 7.3)])
    q = np.array([(-7.0, 0.0), (-6.95, 0.0), (0.0, 7.1), (0.0, 7.3)])
    chord = corner_chord(p, q, r_s=10.0)
    assert chord is not None
    np.testing.assert_allclose(chord[2], (0.0, 0.0), atol=1e-9)
    assert corner_chord(p, q, r_s=10.0, one_foot=False) is None  # two feet a side, as before
    far = q.copy()
    far[0] = (-12.0, 0.0)  # on the side's line, but across a gap the agent did not travel
    assert corner_chord(p, far, r_s=10.0) is None
    tilted = q.copy()
    tilted[0] = (-7.0, -0.2)  # off the line of q[1]'s side
    assert corner_chord(p, tilted, r_s=10.0) is None


def test_a_mouth_gives_no_chord():
    """Rounding the U's mouth corner A = (4, 20), the closest point jumps to B = (-4, 20)."""
    a, b = np.array([4.0, 20.0]), np.array([-4.0, 20.0])
    p = np.array([(0.3, 26.5), (0.1, 26.5), (-0.1, 26.5), (-0.3, 26.5)])
    q = np.array([a, a, b, b])  # the closest point stays at a vertex: no side's line is known
    assert corner_chord(p, q, r_s=10.0) is None


def test_a_mouth_view_is_d_o_from_both_corners_on_the_side_it_was_seen_from():
    """The U's mouth A = (4, 20), B = (-4, 20), 8 m wide, seen from above (y > 20)."""
    a, b = np.array([4.0, 20.0]), np.array([-4.0, 20.0])
    for p in ([0.3, 26.5], [-9.0, 31.0]):
        v = mouth_view(a, b, np.array(p), d_o=6.0)
        np.testing.assert_allclose(v, (0.0, 20.0 + math.sqrt(36.0 - 16.0)))
        np.testing.assert_allclose([math.dist(v, a), math.dist(v, b)], [6.0, 6.0])
    below = mouth_view(a, b, np.array([0.0, 12.0]), d_o=6.0)
    np.testing.assert_allclose(below, (0.0, 20.0 - math.sqrt(20.0)))


@pytest.mark.parametrize("wedge_deg", [60.0, 90.0, 135.0])
def test_a_corner_view_is_d_o_from_both_sides_inside_the_free_wedge(wedge_deg):
    """Sides from the corner c = (1, 2) along angle 0 and angle wedge_deg; the wedge is free."""
    c = np.array([1.0, 2.0])
    w = math.radians(wedge_deg)
    a, b = c + 9.0 * np.array([1.0, 0.0]), c + 7.0 * np.array([math.cos(w), math.sin(w)])
    v = corner_view(np.array([a, b, c]), d_o=6.0)
    for e in (a - c, b - c):
        e = e / np.hypot(*e)
        assert abs(e[0] * (v - c)[1] - e[1] * (v - c)[0]) == pytest.approx(6.0)  # to the line
    angle = math.atan2(*(v - c)[::-1])
    assert angle == pytest.approx(w / 2)  # on the bisector, inside the wedge
    assert math.dist(v, c) == pytest.approx(6.0 / math.sin(w / 2))
    assert corner_view(np.array([c, b, c]), d_o=6.0) is None


def test_cells_are_sensed_from_a_mouth_view_or_d_o_out_from_the_nearest_boundary_point():
    """A wall along y = 0 (sensed points every 0.25 m), obstacle below; a mouth view at (0, 8)."""
    wall = np.column_stack([np.arange(-20.0, 20.01, 0.25), np.zeros(161)])
    views = np.array([[0.0, 8.0]])
    cells = np.array([[10.0, -3.5], [10.0, -4.5], [0.5, -1.5], [30.0, 0.0]])
    at, found = sensed_from(cells, wall, views, d_o=6.0, r_s=10.0)
    np.testing.assert_array_equal(found, [True, False, True, False])
    np.testing.assert_allclose(at[0], (10.0, 6.0))  # 3.5 m deep: d_o out along the normal
    assert math.dist(at[0], cells[0]) <= 10.0
    np.testing.assert_allclose(at[2], (0.0, 8.0))  # the mouth's view first: it is within r_s
    none, nothing = sensed_from(cells[:0], wall, views, d_o=6.0, r_s=10.0)
    assert none.shape == (0, 2) and not nothing.any()


def test_the_corner_is_found_either_way_round_and_only_ahead():
    p, q = corner_samples()
    back = corner_chord(p[::-1], q[::-1], r_s=10.0)  # the other turning sense
    assert back is not None
    np.testing.assert_allclose(back[2], (0.0, 0.0), atol=1e-9)
    p_away, q_away = p.copy(), q.copy()
    p_away[[0, 1]], q_away[[0, 1]] = p[[1, 0]], q[[1, 0]]  # away from the corner before the jump
    assert corner_chord(p_away, q_away, r_s=10.0) is None


def test_proximity_joins_neighbours_but_not_a_notch_mouth():
    w = world_of(U)
    outline = ((-20.0, -20.0), (20.0, -20.0), (20.0, 20.0), (4.0, 20.0), (-4.0, 20.0),
               (-20.0, 20.0))  # fmt: skip
    pts = dense_boundary(outline)
    pts = pts[~((np.abs(pts[:, 0]) < 4.0) & (pts[:, 1] == 20.0))]
    rng = np.random.default_rng(1)
    pts = pts[rng.permutation(len(pts))]  # pooled points have no order
    barrier = proximity_cells(pts, w.grid, max_gap=2.0)
    m = np.full(w.grid.shape, UNIDENTIFIED, dtype=np.int8)
    rows, cols = slice(0, w.grid.ny), slice(0, w.grid.nx)
    assert not window_fill(m, barrier, rows, cols).any()  # the mouth (8 m) stays open
    closed = proximity_cells(
        dense_boundary(U)[rng.permutation(len(dense_boundary(U)))], w.grid, 2.0
    )
    fill = window_fill(m, closed, rows, cols)
    assert not fill[w.truth == 1].any()
    assert fill.sum() >= 0.9 * ((w.truth == -1) & ~closed).sum()


def test_window_fill_leaves_identified_cells_and_other_obstacles_alone():
    w = world_of(U)
    closed = proximity_cells(dense_boundary(U), w.grid, 2.0)
    m = np.full(w.grid.shape, UNIDENTIFIED, dtype=np.int8)
    m[w.grid.ny // 2, :] = IDENTIFIED  # a row of sensed cells through the U
    rows, cols = slice(0, w.grid.ny), slice(0, w.grid.nx)
    fill = window_fill(m, closed, rows, cols)
    assert fill.any() and not fill[w.grid.ny // 2, :].any()
    # A ring of occupied cells of the map that is not in the barrier closes nothing.
    ring = np.zeros(w.grid.shape, dtype=bool)
    ring[2:8, 2:8] = True
    ring[3:7, 3:7] = False
    m2 = np.where(ring, OCCUPIED, UNIDENTIFIED).astype(np.int8)
    assert not window_fill(m2, np.zeros_like(ring), rows, cols).any()


def test_a_received_chord_never_fills_its_pocket():
    """A receiver that lacks the sender's sensed pocket must not fill it (lossy radio)."""
    w = world_of(((0.0, 0.0), (0.0, -15.0), (15.0, -15.0), (15.0, 15.0), (0.0, 15.0), (0.0, 7.1),
                  (0.0, 0.0)))  # fmt: skip
    g = w.grid
    # An L-like outline: sides y = 0 (x < 0 free above) and x = 0 (y > 0 free left), traced
    # densely except near the corner; the chord joins the feet at 7.1 m from it.
    a, b, c = np.array([-7.1, 0.0]), np.array([0.0, 7.1]), np.array([0.0, 0.0])
    outline = np.array([(-7.1, 0.0), (-15.0, 0.0), (-15.0, -15.0), (15.0, -15.0), (15.0, 15.0),
                        (0.0, 15.0), (0.0, 7.1)])  # fmt: skip
    pts = dense_boundary(outline)[:-1]
    barrier = proximity_cells(pts, g, 2.0) | segment_cells(pts[:0], a[None], b[None], g)
    m = np.full(g.shape, UNIDENTIFIED, dtype=np.int8)  # nothing sensed here
    rows, cols = slice(0, g.ny), slice(0, g.nx)
    pocket = pocket_cells(g, np.array([[a, b, c]]))
    xy = np.stack(np.meshgrid(g.xc, g.yc), axis=-1)
    assert pocket.sum() > 10 and (xy[pocket][:, 0] < 0).all() and (xy[pocket][:, 1] > 0).all()
    bare = window_fill(m, barrier, rows, cols)
    assert (bare & pocket).any()  # without the exclusion the pocket's free cells are filled
    fill = window_fill(m, barrier, rows, cols, pocket)
    assert fill.any() and not (fill & pocket).any()
    inside = (xy[..., 0] > -15) & (xy[..., 1] > -15) & (xy[..., 0] < 15) & (xy[..., 1] < 15)
    free = inside & (xy[..., 0] < 0) & (xy[..., 1] > 0)  # the free wedge
    assert not (fill & free).any()


def test_chord_store_keeps_each_chord_once_and_hands_on_the_new_ones():
    store = ChordStore(0.25)
    tri = np.array([[-7.1, 0.0], [0.0, 7.1], [0.0, 0.0]])
    assert store.add(3, tri) == 1
    assert store.add(3, tri + 0.01) == 0  # the same ends on the lattice: known
    assert store.add(3, tri, relay=False) == 0
    fresh = store.take_fresh()
    assert list(fresh) == [3] and fresh[3].shape == (1, 3, 2)
    assert store.take_fresh() == {}
    assert store.add(3, tri + 1.0, relay=False) == 1 and store.take_fresh() == {}
    assert store.chords(3).shape == (2, 3, 2) and store.version[3] == 2


@pytest.mark.parametrize("bend", [0.3, 0.6, 0.8])
@pytest.mark.parametrize("reach", [2.0, 4.0, 6.0])
def test_a_pocket_margin_keeps_the_fill_off_a_corner_whose_sides_bend_away(bend, reach):
    """The chord's corner is where the sides' lines meet; the true corner lies beyond it.

    An L-like obstacle whose two sides run straight to ``reach`` m from the
    lines' corner C = (0, 0) and then bend away from the free wedge to a
    vertex (bend, -bend) inside the lines, as a blob's or a polygon's next
    edges do. The chord joins the feet 7.1 m from C, as a straight corner
    gives it. With ``recognition.pocket_margin`` = 1 m no fill takes a free
    cell; with 0 (the triangle alone) the free cells past C are filled
    whenever a cell centre lies there.
    """
    verts = ((-15.0, 0.0), (-15.0, -15.0), (15.0, -15.0), (15.0, 15.0), (0.0, 15.0),
             (0.0, reach), (bend, -bend), (-reach, 0.0))  # fmt: skip
    w = world_of(verts)
    g = w.grid
    a, b, c = np.array([-7.1, 0.0]), np.array([0.0, 7.1]), np.array([0.0, 0.0])
    outline = np.array([(-7.1, 0.0), (-15.0, 0.0), (-15.0, -15.0), (15.0, -15.0), (15.0, 15.0),
                        (0.0, 15.0), (0.0, 7.1)])  # fmt: skip
    pts = dense_boundary(outline)[:-1]  # nothing sampled between the feet and the corner
    barrier = proximity_cells(pts, g, 2.0) | segment_cells(pts[:0], a[None], b[None], g)
    m = np.full(g.shape, UNIDENTIFIED, dtype=np.int8)
    rows, cols = slice(0, g.ny), slice(0, g.nx)
    free = w.obstacle_cells() < 0
    chord = np.array([[a, b, c]])
    wide = window_fill(m, barrier, rows, cols, pocket_cells(g, chord, margin=1.0))
    assert wide.sum() > 500 and not (wide & free).any()
    bare = window_fill(m, barrier, rows, cols, pocket_cells(g, chord))
    xy = np.stack(np.meshgrid(g.xc, g.yc), axis=-1)
    near_c = (np.abs(xy) < 2.0).all(axis=-1)
    past_c = free & near_c & (xy[..., 0] > 0) & (xy[..., 1] < 0)  # beyond both lines
    assert (bare & free).any() == past_c.any()
    assert past_c.any() == (bend > 0.5)  # the cell centre (0.5, -0.5) is free


def test_a_pocket_margin_widens_the_triangle_by_that_distance_and_no_more():
    g = world_of().grid
    tri = np.array([[[-7.6, 5.39], [-0.68, -2.46], [-6.44, -0.77]]])  # a blob's chord
    xy = np.stack(np.meshgrid(g.xc, g.yc), axis=-1)
    base = pocket_cells(g, tri)
    for margin in (0.5, 1.0, 2.0):
        wide = pocket_cells(g, tri, margin=margin)
        assert (wide >= base).all() and wide.sum() > base.sum()
        d = np.min(
            [
                np.hypot(
                    *(
                        xy
                        - p
                        - np.clip(((xy - p) @ (q - p)) / ((q - p) @ (q - p)), 0, 1)[..., None]
                        * (q - p)
                    ).transpose(2, 0, 1)
                )
                for p, q in zip(tri[0], np.roll(tri[0], -1, axis=0), strict=True)
            ],
            axis=0,
        )
        np.testing.assert_array_equal(wide, base | (d <= margin))


def test_straight_sides_holds_for_an_L_corner_and_fails_for_a_bend_or_too_few_points():
    """What keeps a chord's bare triangle: both sides measured straight behind their feet."""
    a, b, c = np.array([-7.1, 0.0]), np.array([0.0, 7.1]), np.array([0.0, 0.0])
    chord = np.array([a, b, c])
    side_a = np.column_stack([np.arange(-15.0, -7.0, 0.25), np.zeros(32)])  # y = 0 behind a
    side_b = np.column_stack([np.zeros(32), np.arange(7.1, 15.0, 0.25)])  # x = 0 behind b
    assert straight_sides(chord, np.concatenate([side_a, side_b]), 3.0)
    # behind a the side bends by 10 degrees 1 m before the foot: not straight
    bent = side_a.copy()
    far = bent[:, 0] < -8.1
    bent[far, 1] = (bent[far, 0] + 8.1) * np.tan(np.radians(10.0))
    assert not straight_sides(chord, np.concatenate([bent, side_b]), 3.0)
    # a side seen for one foot only (an arm's tip at the foot): no evidence, not straight
    assert not straight_sides(chord, np.concatenate([side_a, b[None]]), 3.0)
    assert not straight_sides(np.array([a, b, a]), np.concatenate([side_a, side_b]), 3.0)
