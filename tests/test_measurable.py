"""model/measurable.py: the measurable boundary closes a corner, not a notch it never sees."""

from __future__ import annotations

import numpy as np
import pytest

from des_swarm.config import ObstacleSpec, WorldConfig
from des_swarm.model import measurable as ms
from des_swarm.model.enclosure import proximity_cells, window_fill
from des_swarm.model.reachability import unsensable_in
from des_swarm.model.world import World

D_O, R_S, GAP = 6.0, 10.0, 2.0


def world(vertices) -> World:
    ob = ObstacleSpec(kind="polygon", vertices=tuple(map(tuple, vertices)))
    return World(WorldConfig(x_range=(-50, 50), y_range=(-50, 50), cell_size=1.0, obstacles=(ob,)))


def closure(w: World) -> tuple[np.ndarray, np.ndarray, int, np.ndarray]:
    """(inside cells closed, inside cells no agent can sense, corner chords, measurable points)."""
    starts = np.array([[-40.0, -40.0]])
    positions = ms.reachable_positions(w, D_O, starts, lattice=2)
    points = ms.measurable_points(w, positions, R_S)[0]
    closed, chords = ms.measurable_closure(w, 0, positions, points, GAP, R_S)
    inside = w.obstacle_cells() == 0
    return closed & inside, inside & unsensable_in(w, D_O, R_S, starts), chords, points


# An L: 30 m arms, 16 m thick; one concave corner, which an agent at d_o sees within r_s.
L_SHAPE = [(-15, -15), (15, -15), (15, 1), (1, 1), (1, 15), (-15, 15)]
# A U whose 6 m notch (narrower than 2 d_o) runs 20 m deep into a 36 m block.
U_SHAPE = [(-18, -18), (18, -18), (18, 18), (3, 18), (3, -2), (-3, -2), (-3, 18), (-18, 18)]


def test_an_L_is_closed_by_its_corner_chord():
    w = world(L_SHAPE)
    closed, deep, chords, points = closure(w)
    assert chords == 1
    assert deep.any()  # there are inside cells no agent can sense
    assert (deep & ~closed).sum() == 0  # and the measurable boundary encloses every one
    # Without the chord the points alone leave the corner open: nothing is enclosed.
    g = w.grid
    bare = window_fill(np.zeros(g.shape, dtype=np.int8), proximity_cells(points, g, GAP),
                       slice(0, g.ny), slice(0, g.nx))  # fmt: skip
    assert not (bare & deep).any()


@pytest.mark.parametrize("turn", [False, True])
def test_a_narrow_notch_leaves_its_walls_open(turn):
    v = np.array(U_SHAPE, dtype=float)
    if turn:  # either orientation, any rotation
        c, s = np.cos(0.4), np.sin(0.4)
        v = v[::-1] @ np.array([[c, -s], [s, c]]).T
    closed, deep, _, _ = closure(world(v))
    assert (deep & ~closed).sum() > 50  # the block round the notch: the notch leaks it


# The L's corner notch 4 m a side: shorter than d_o, so no reachable point has a foot on its
# inner sides, only the arm tips (11, 15) and (15, 11) as closest points.
SHALLOW_L = [(-15, -15), (15, -15), (15, 11), (11, 11), (11, 15), (-15, 15)]


def test_a_corner_notch_with_sides_shorter_than_d_o_is_never_closed():
    w = world(SHALLOW_L)
    closed, deep, chords, points = closure(w)
    assert chords == 0  # the tips lie on the inner sides, but they are no feet
    tips = np.array([[11.0, 15.0], [15.0, 11.0]])
    inner = points[(points[:, 0] > 11 - 1e-6) & (points[:, 1] > 11 - 1e-6)]
    assert len(inner) and np.min(np.hypot(*(inner[:, None] - tips[None]).T), axis=0).max() < 1e-6
    unclosable = ms.unclosable_inside(w, D_O, R_S, np.array([[-40.0, -40.0]]), GAP)
    assert unclosable.sum() > 300  # the whole deep inside of the 30 m block leaks out
    assert (unclosable == (deep & ~closed)).all()


def test_a_deep_corner_and_a_convex_block_leave_nothing_unclosable():
    starts = np.array([[-40.0, -40.0]])
    assert not ms.unclosable_inside(world(L_SHAPE), D_O, R_S, starts, GAP).any()
    square = [(-15, -15), (15, -15), (15, 15), (-15, 15)]
    assert world(square).nonconvex_obstacles == []
    assert not ms.unclosable_inside(world(square), D_O, R_S, starts, GAP).any()


def test_a_vertex_sample_is_no_foot_of_a_corner_chord():
    # Samples only at the far vertices of a concave corner's two sides: no chord.
    v = np.array(SHALLOW_L, dtype=float)
    positions = np.array([[13.0, 17.0]])
    assert len(ms.corner_chords(v, np.array([[11.0, 15.0], [15.0, 11.0]]), positions, R_S)) == 0
    feet = np.array([[11.0, 14.0], [14.0, 11.0]])  # strictly inside each side
    assert len(ms.corner_chords(v, feet, positions, R_S)) == 1


def test_a_run_reports_the_unclosable_inside_and_the_closable_coverage():
    import des_swarm as ds
    from des_swarm.config import from_dict

    data = {
        "world": {
            "x_range": [-50.0, 50.0],
            "y_range": [-50.0, 50.0],
            "obstacles": [{"kind": "polygon", "vertices": [list(v) for v in SHALLOW_L]}],
        },
        "sim": {"t_max": 1.0},
    }
    r = ds.run(from_dict(data), seed=0)
    s = r.summary
    expected = ms.unclosable_inside(world(SHALLOW_L), D_O, R_S, r.track_p[0], GAP)
    assert s["unclosable_inside_cells"] == int(expected.sum()) > 300
    assert s["undeterminable_inside_cells"] == 0  # no unsensed free cell shows this gap
    team = r.maps["team"]
    assert s["closable_coverage"] == pytest.approx(float((team[~expected] != 0).mean()))
    assert s["closable_coverage"] > s["determinable_coverage"]


@pytest.mark.parametrize("family", ["L", "blob", "mixed", "star"])
def test_measurable_points_obstacle_by_obstacle_are_the_contacts_points(family, nonconvex_scenes):
    """The per-obstacle broad phase (World.closest_on) gives contacts()'s points, bit for bit."""
    from des_swarm.model.world import WALL

    w = World(nonconvex_scenes.config(family, 5, 200.0, nonconvex=3, convex=3).world)
    positions = np.random.default_rng(1).uniform(-100, 100, size=(4000, 2))
    got = ms.measurable_points(w, positions, R_S)
    c = w.contacts(positions, cutoff=R_S)
    for j, k in enumerate(w.ident):
        if k != WALL:
            np.testing.assert_array_equal(got[int(k)], c.point[c.distance[:, j] < R_S, j])
    assert sum(len(v) for v in got.values()) > 100
