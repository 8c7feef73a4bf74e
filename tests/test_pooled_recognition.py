"""Pooled boundary points, hull fill and arc fit (not in the paper; docs/design.md).

The shapes are drawn at random (Hypothesis); the points are exact boundary
points as the closest-point sensor gives them. Invariants: a hull fill never
marks a cell whose centre is outside the obstacle; an arc fit accepts a
sensed circular arc and refuses any polygon's points, even its vertices alone.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from des_swarm.clock import ticks
from des_swarm.comm.messages import BOUNDARY, Message, decode_boundary, encode_boundary
from des_swarm.config import ObstacleSpec, WorldConfig, polygon_defects
from des_swarm.model.circumnavigation import TRACK, Circumnavigator, Params
from des_swarm.model.recognition import (
    BoundaryStore,
    _convex_hull,
    arc_circle,
    convex_evidence,
    edges_observed,
    faced_along,
    hull_cells,
    jump_shows_concave,
    shows_concave,
)
from des_swarm.model.world import World

sys.path.insert(0, str(Path(__file__).parent))
from test_agent import lone_agent  # noqa: E402

XC = np.arange(-50, 50) + 0.5
YC = np.arange(-50, 50) + 0.5


def _polygon(n: int, radius: float, rot: float, c: tuple[float, float]) -> np.ndarray:
    a = rot + np.arange(n) * 2 * math.pi / n
    return np.array(c) + radius * np.column_stack([np.cos(a), np.sin(a)])


def _on_polygon(verts: np.ndarray, step: float, rng: np.random.Generator) -> np.ndarray:
    """Points along the polygon's sides, ``step`` apart, vertices included, shuffled."""
    out = []
    for a, b in zip(verts, np.roll(verts, -1, axis=0), strict=True):
        t = np.linspace(0, 1, max(2, int(np.linalg.norm(b - a) / step)), endpoint=False)
        out.append(a + t[:, None] * (b - a))
    pts = np.vstack(out)
    return pts[rng.permutation(len(pts))]


def _inside_polygon(verts: np.ndarray) -> np.ndarray:
    x, y = XC[None, :], YC[:, None]
    mask = np.ones((len(YC), len(XC)), dtype=bool)
    for a, b in zip(verts, np.roll(verts, -1, axis=0), strict=True):
        mask &= (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0]) > 0
    return mask


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(3, 8),
    radius=st.floats(3.0, 25.0),
    rot=st.floats(0, 2 * math.pi),
    keep=st.floats(0.05, 1.0),
    seed=st.integers(0, 2**16),
)
def test_hull_fill_never_leaves_a_convex_polygon(n, radius, rot, keep, seed):
    rng = np.random.default_rng(seed)
    verts = _polygon(n, radius, rot, (3.3, -2.1))
    pts = _on_polygon(verts, 0.3, rng)
    pts = pts[: max(1, int(keep * len(pts)))]  # any part of the contour
    fill = hull_cells(XC, YC, pts)
    assert not (fill & ~_inside_polygon(verts)).any()


def test_hull_of_a_whole_contour_fills_the_inside_but_a_rim():
    verts = _polygon(4, 20.0, 0.3, (0.0, 0.0))
    fill = hull_cells(XC, YC, _on_polygon(verts, 0.25, np.random.default_rng(0)))
    inside = _inside_polygon(verts)
    assert fill.sum() >= inside.sum() - 4 * 40  # at most a one-cell rim along the sides
    assert not (fill & ~inside).any()


@pytest.mark.parametrize("arc_deg", [100, 200, 360])
def test_arc_fit_recovers_a_circle_from_an_arc(arc_deg):
    c, r = np.array([12.0, -7.0]), 9.0
    a = 0.4 + np.linspace(0, math.radians(arc_deg), 300)
    pts = c + r * np.column_stack([np.cos(a), np.sin(a)])
    circle = arc_circle(pts, 90.0, 0.01, 1.5, 140.0)
    assert circle is not None
    assert np.hypot(*(np.array(circle.center) - c)) < 1e-6
    assert abs(circle.radius - r) < 1e-6


def test_arc_fit_refuses_short_arcs_and_sparse_arcs():
    c, r = np.array([0.0, 0.0]), 9.0

    def on_circle(a):
        return c + r * np.column_stack([np.cos(a), np.sin(a)])

    assert arc_circle(on_circle(np.linspace(0, math.radians(60), 100)), 90, 0.01, 1.5, 140) is None
    sparse = np.linspace(0, 2 * math.pi, 12, endpoint=False)  # 4.7 m apart on the arc
    assert arc_circle(on_circle(sparse), 90, 0.01, 1.5, 140) is None
    assert arc_circle(on_circle(np.linspace(0, 2 * math.pi, 100)), 90, 0.01, 1.5, 140) is not None


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(3, 12),
    radius=st.floats(4.0, 25.0),
    rot=st.floats(0, 2 * math.pi),
    seed=st.integers(0, 2**16),
)
def test_arc_fit_refuses_every_polygon(n, radius, rot, seed):
    verts = _polygon(n, radius, rot, (-4.0, 5.0))
    rng = np.random.default_rng(seed)
    assert arc_circle(_on_polygon(verts, 0.25, rng), 90.0, 0.01, 1.5, 140.0) is None
    # Its vertices alone lie on a circle: refused, too far apart (or too few).
    assert arc_circle(np.repeat(verts, 3, axis=0), 90.0, 0.01, 1.5, 140.0) is None


def test_boundary_store_keeps_a_point_once_per_lattice_cell_and_marks_fresh():
    store = BoundaryStore(0.25)
    assert store.add(3, np.array([[0.01, 0.01], [0.02, 0.02], [1.0, 1.0]])) == 2
    assert store.add(3, np.array([[0.03, 0.03]])) == 0
    fresh = store.take_fresh()
    assert list(fresh) == [3] and len(fresh[3]) == 2
    assert store.take_fresh() == {}
    assert store.add(3, np.array([[2.0, 2.0]]), relay=False) == 1
    assert store.take_fresh() == {}
    assert len(store.points(3)) == 3 and store.obstacles == [3]


def test_boundary_messages_round_trip_and_split_to_fit():
    pts = np.random.default_rng(1).uniform(-100, 100, size=(50, 2))
    whole = encode_boundary(7, pts, math.inf)
    assert len(whole) == 1 and len(whole[0]) == 4 + 8 * 50
    k, back, flag = decode_boundary(whole[0])
    assert k == 7 and np.abs(back - pts).max() < 1e-4 and not flag
    parts = encode_boundary(7, pts, 4 + 8 * 16)
    assert [len(decode_boundary(p)[1]) for p in parts] == [16, 16, 16, 2]
    flagged = encode_boundary(7, pts, 4 + 8 * 16, not_convex=True)
    assert [decode_boundary(p)[2] for p in flagged] == [True] * 4
    assert [len(p) for p in flagged] == [len(p) for p in parts]  # the flag costs no byte
    assert encode_boundary(7, np.zeros((0, 2)), math.inf) == []
    (news,) = encode_boundary(7, np.zeros((0, 2)), math.inf, not_convex=True)
    k, back, flag = decode_boundary(news)
    assert (k, len(back), flag) == (7, 0, True) and len(news) == 4


def test_each_full_lap_round_one_obstacle_is_reported_once():
    nav = Circumnavigator(Params(lap_release=True, stall_time=0.0))
    events = []
    for k in range(420):  # an agent going round a point obstacle at 6.5 m, counter-clockwise
        a = 2 * math.pi * k / 200
        p = 6.5 * np.array([math.cos(a), math.sin(a)])
        v = np.array([-math.sin(a), math.cos(a)])
        events.append(nav.step(p, v, -3 * p, np.zeros(2), 6.5, 0, k * 0.05))
    assert events.count("lap") == 2
    assert nav.mode != TRACK or events[-1] == "lap"
    off = Circumnavigator(Params(lap_release=False, stall_time=0.0))
    for k in range(400):
        a = 2 * math.pi * k / 200
        p = 6.5 * np.array([math.cos(a), math.sin(a)])
        v = np.array([-math.sin(a), math.cos(a)])
        assert off.step(p, v, -3 * p, np.zeros(2), 6.5, 0, k * 0.05) != "lap"


def test_a_figure_of_eight_ends_in_a_lap_only_when_the_count_runs_across_switches():
    """Three quarters round obstacle 0, three round obstacle 1, and so on, never in TRACK:
    the count restarting at each switch never reaches a lap; per obstacle over the whole
    circumnavigation (``lap_across``), obstacle 0's turns reach 360 deg on its second pass."""
    centres = {0: np.array([-6.5, 0.0]), 1: np.array([6.5, 0.0])}

    def events(across: bool) -> list[tuple[int, str | None]]:
        nav = Circumnavigator(Params(lap_release=True, lap_across=across, stall_time=0.0))
        out, done = [], {0: 0.0, 1: 0.0}
        for phase in range(6):
            k, sense = phase % 2, 1 if phase % 2 == 0 else -1
            for _ in range(150):  # 1.5 pi in steps of pi / 100
                a = done[k]
                p = centres[k] + 6.5 * np.array([math.cos(a), math.sin(a)])
                v = sense * np.array([-math.sin(a), math.cos(a)])
                out.append((phase, nav.step(p, v, np.array([0.0, 40.0]), centres[k], 6.5, k)))
                done[k] += sense * math.pi / 100
        return out

    assert all(e != "lap" for _, e in events(False))
    laps = [phase for phase, e in events(True) if e == "lap"]
    assert laps and laps[0] == 2  # obstacle 0's second pass


def test_a_blocked_line_to_the_target_keeps_the_agent_rounding():
    def rounding(blocked: bool) -> str | None:
        nav = Circumnavigator(Params(stall_time=0.0))
        target = np.array([40.0, 0.0])
        nav.step(np.array([0.0, -6.5]), np.array([1.0, 0.0]), target, np.zeros(2), 6.5, 0)
        nav.step(np.array([2.0, -7.5]), np.array([1.0, 0.0]), target, np.zeros(2), 7.8, 0)
        nav.path_blocked = blocked
        p3 = np.array([8.0, -8.0])
        return nav.step(p3, target - p3, target, np.zeros(2), 11.0, 0)

    assert rounding(False) == "leave"  # eq. (23)
    assert rounding(True) is None  # the map shows the obstacle in the way: keep rounding


def _area(v: np.ndarray) -> float:
    x, y = v[:, 0], v[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def _one_obstacle_world(obstacle) -> World:
    return World(
        WorldConfig(
            x_range=(-30.0, 30.0), y_range=(-30.0, 30.0), obstacles=(obstacle,), walls=False
        )
    )


def _outside_samples(world: World, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    c = world.contacts(p)
    out = c.distance[:, 0] > 0.5  # positions outside the obstacle (as agents are)
    return p[out], c.point[out, 0]


@settings(max_examples=60, deadline=None)
@given(
    st.lists(
        st.tuples(st.floats(-10, 10), st.floats(-10, 10)), min_size=3, max_size=12, unique=True
    ),
    st.integers(0, 2**31 - 1),
)
def test_the_jump_test_never_flags_a_convex_obstacle(raw, seed):
    """The closest point of a convex set is non-expansive: no pair of samples ever jumps."""
    hull = _convex_hull(np.array(raw))
    vertices = tuple(map(tuple, hull))
    if len(hull) < 3 or _area(hull) < 1.0 or polygon_defects(vertices):
        return  # degenerate (e.g. two vertices 1e-300 m apart): the config refuses it
    world = _one_obstacle_world(ObstacleSpec("polygon", vertices=vertices))
    rng = np.random.default_rng(seed)
    p, q = _outside_samples(world, rng.uniform(-25, 25, size=(200, 2)))
    path = np.cumsum(rng.normal(0, 0.3, size=(200, 2)), axis=0) + [0.0, 20.0]
    p2, q2 = _outside_samples(world, path)  # a walk, sampled as an agent senses
    for a, b in ((p, q), (p2, q2)):
        for i in range(1, len(a)):
            assert not jump_shows_concave(a[i - 1], b[i - 1], a[i], b[i])


def test_the_jump_test_flags_a_notch_seen_only_from_outside():
    """An agent walking past a U's 3 m notch, never inside it: its closest point jumps."""
    u = ((-10.0, -10.0), (10.0, -10.0), (10.0, 10.0), (1.5, 10.0), (1.5, 0.0), (-1.5, 0.0))
    u += ((-1.5, 10.0), (-10.0, 10.0))
    world = _one_obstacle_world(ObstacleSpec("polygon", vertices=u))
    walk = np.column_stack([np.linspace(-12, 12, 481), np.full(481, 15.0)])  # 0.05 m steps
    p, q = _outside_samples(world, walk)
    jumps = [i for i in range(1, len(p)) if jump_shows_concave(p[i - 1], q[i - 1], p[i], q[i])]
    assert len(jumps) == 1 and abs(p[jumps[0]][0]) < 0.1  # at the notch's axis


SQUARE_OUTLINE = np.array(
    [[20 + t, 20] for t in np.arange(0, 20, 0.2)]
    + [[40, 20 + t] for t in np.arange(0, 20, 0.2)]
    + [[40 - t, 40] for t in np.arange(0, 20, 0.2)]
    + [[20, 40 - t] for t in np.arange(0, 20, 0.2)]
)
"""A 20 m square's outline, a point every 0.2 m, as received boundary points."""


def test_a_not_convex_flag_on_received_points_blocks_the_hull_fill_and_is_passed_on():
    # The hull fill alone: the enclosure fill (below) fills a closed outline of any shape.
    # 'broadcast': the flag is passed on to whoever is in range (no neighbour heard here).
    agent, env, _, channel = lone_agent(
        **{"recognition.enclosure_fill": False, "recognition.boundary_policy": "broadcast"}
    )
    env.run(until=ticks(0.05))
    for payload in encode_boundary(0, SQUARE_OUTLINE, float("inf"), not_convex=True):
        channel.inboxes[0].put(Message(BOUNDARY, 1, 0, payload, len(payload), env.now))
    env.run(until=env.now + ticks(2.0))
    assert not agent.filled.any()  # the same points unflagged fill the square's hull
    sent = [decode_boundary(p) for _, kind, p, _ in channel.radios[0].sent if kind == BOUNDARY]
    assert sent and all(flag for _, _, flag in sent)
    assert any(e.kind == "not_convex" for e in agent.events)


def test_a_closed_outline_flagged_not_convex_gets_the_enclosure_fill_not_the_hull_fill():
    agent, env, _, channel = lone_agent()
    env.run(until=ticks(0.05))
    for payload in encode_boundary(0, SQUARE_OUTLINE, float("inf"), not_convex=True):
        channel.inboxes[0].put(Message(BOUNDARY, 1, 0, payload, len(payload), env.now))
    env.run(until=env.now + ticks(2.0))
    kinds = {e.kind for e in agent.events}
    assert "enclosure_fill" in kinds and "hull_fill" not in kinds
    g = agent.world.grid
    x, y = np.meshgrid(g.xc, g.yc)
    inside = (x > 20) & (x < 40) & (y > 20) & (y < 40)
    assert agent.filled.any() and not agent.filled[~inside].any()


def test_points_of_one_straight_side_show_no_concavity():
    """One side traced is no evidence: it once marked a 20 x 30 m rectangle not convex for good."""
    side = np.column_stack([np.full(10, 10.0), np.linspace(-70.5, -68.1, 10)])
    assert not shows_concave(side, 0.05)
    notch = np.array([[0, 0], [10, 0], [10, 10], [6, 10], [5, 5], [4, 10], [0, 10]], float)
    assert shows_concave(notch, 0.05) and not shows_concave(notch[[0, 1, 2, 6]], 0.05)
    agent, env, _, channel = lone_agent()
    env.run(until=ticks(0.05))
    for payload in encode_boundary(0, side, float("inf")):
        channel.inboxes[0].put(Message(BOUNDARY, 1, 0, payload, len(payload), env.now))
    env.run(until=env.now + ticks(2.0))
    assert not any(e.kind == "not_convex" for e in agent.events)


def test_a_polygon_closed_across_an_unsensed_notch_mouth_is_not_filled_yet():
    """The recogniser's polygon is filled only once every side has sensed points along it."""
    square = np.array([[0, 0], [20, 0], [20, 20], [0, 20]], float)
    sides = [np.linspace(square[i], square[(i + 1) % 4], 81) for i in range(4)]
    traced = np.concatenate(sides)
    assert edges_observed(square, traced, 3.0)
    mouth = traced[~((traced[:, 1] == 20) & (traced[:, 0] > 8) & (traced[:, 0] < 12))]
    assert not edges_observed(square, mouth, 3.0)  # 4 m of the top side never sensed
    assert edges_observed(square, mouth, 5.0) and edges_observed(square, mouth, math.inf)
    assert not edges_observed(square, np.zeros((0, 2)), 3.0)


def test_a_narrow_notch_mouth_is_a_gap_of_the_hull_and_stops_its_fill():
    """The outside of a U whose notch is 4.8 m wide, traced densely; the notch never sensed.

    Its points show no concavity (none lies inside their hull), so only the
    closure test can refuse the hull: the mouth is a 4.8 m stretch of a hull
    side without a point. ``recognition.hull_max_gap`` = 2 m (the default,
    the enclosure fill's narrowest notch) refuses it; the old 6 m did not
    (a 200 m scene filled such a notch's free cells: tests/test_nonconvex_scenes.py).
    """
    u = np.array([(0, 0), (28.8, 0), (28.8, 25), (16.8, 25), (16.8, 12), (12, 12), (12, 25),
                  (0, 25)], float)  # fmt: skip
    outside = [u[5:], u[:5]]  # (12, 25) round the outside to (16.8, 25): the mouth left out
    chain = np.concatenate(outside)[1:-1]  # drop the notch's inner corners (never closest)
    pts = np.concatenate(
        [
            np.linspace(a, b, max(int(np.hypot(*(b - a)) / 0.25), 2))
            for a, b in zip(chain[:-1], chain[1:], strict=True)
        ]
    )
    assert convex_evidence(pts, 0.05, 6.0)  # the mouth is shorter than 6 m: "closed"
    assert not convex_evidence(pts, 0.05, 2.0)
    # The cluster exception still accepts a gap that another obstacle faces within 2 d_o.
    assert convex_evidence(pts, 0.05, 2.0, blockers=np.array([[14.4, 30.0]]), block_dist=12.0)


def test_the_cluster_exception_needs_the_whole_unsampled_stretch_faced():
    """A V-shaped obstacle (fresh L seed 66) with its outside traced and its open side never
    sensed: the hull side across the arm tips is a 26 m stretch without a point.

    A neighbour facing only its middle (9.3 m from the midpoint, 15.5 m from the
    tips, 2 d_o = 12 m) must not close it; a neighbour along the whole side does.
    """
    v = np.array([(0.06, 32.438), (-20.603, 11.969), (-14.063, 5.368), (-0.002, 19.298),
                  (11.978, 7.205), (18.579, 13.745)])  # fmt: skip
    traced = [(4, 5), (5, 0), (0, 1), (1, 2)]  # the outside, tip to tip
    pts = np.concatenate([np.linspace(v[i], v[j], 200) for i, j in traced])
    assert not convex_evidence(pts, 0.05, 2.0)
    middle = np.array([[-1.0, -3.0]])
    assert np.hypot(*(middle[0] - (v[2] + v[4]) / 2)) < 12.0 < np.hypot(*(middle[0] - v[2]))
    assert not convex_evidence(pts, 0.05, 2.0, blockers=middle, block_dist=12.0)
    row = np.column_stack([np.linspace(-16.0, 14.0, 61), np.full(61, -3.0)])
    assert convex_evidence(pts, 0.05, 2.0, blockers=row, block_dist=12.0)
    # The area's edge counts along the whole stretch too.
    bounds = np.array([[-50.0, -4.0], [50.0, 50.0]])
    assert faced_along(v[2], v[4], None, 12.0, bounds)
    assert not faced_along(v[2], v[4], None, 8.0, bounds)  # the tip at y = 7.2 is 11.2 m away


def test_a_store_hands_each_cursor_what_it_has_not_yet_had():
    store = BoundaryStore(0.25)
    store.add(3, np.array([[0.0, 0.0], [1.0, 1.0]]))
    a, b = {}, {}
    assert len(store.take_since(a)[3]) == 2
    store.add(3, np.array([[2.0, 2.0]]))
    store.add(4, np.array([[5.0, 5.0]]), relay=False)  # kept, never sent on
    assert {k: len(v) for k, v in store.take_since(a).items()} == {3: 1}
    assert {k: len(v) for k, v in store.take_since(b).items()} == {3: 3}
    assert store.take_since(a) == {} and store.take_since(b) == {}
    assert len(store.take_fresh()[3]) == 3  # the broadcast has a cursor of its own


def _lattice_keys(points: np.ndarray, spacing: float) -> set[tuple[int, int]]:
    return {(math.floor(x / spacing), math.floor(y / spacing)) for x, y in points}


@pytest.mark.parametrize("policy", ["delta", "catch_up", "broadcast"])
def test_with_delta_boundary_exchange_a_teammate_gets_what_was_sensed_while_cut_off(policy):
    """A blackout over the first 20 s: every boundary message of that time is lost.

    With ``recognition.boundary_policy = 'delta'`` each agent sends a neighbour
    it hears again what that neighbour lacks, and with 'catch_up' one it hears
    again after a silence, so by 24 s every agent holds every point any
    teammate held at 21 s; with 'broadcast' (each point once) the points
    sensed in the blackout never reach the others.
    """
    import des_swarm as ds

    cfg = ds.load(
        None,
        {
            "sim.t_max": 24.0,
            "sim.stop_at_full": False,
            "radio.range": float("inf"),
            "faults.blackouts": [[0.0, 20.0]],
            "recognition.boundary_policy": policy,
        },
    )
    sim = ds.Simulation(cfg, seed=2)
    sim.run_until(21.0)
    spacing = cfg.recognition.boundary_spacing
    held = [
        {k: _lattice_keys(a.boundary.points(k), spacing) for k in a.boundary.obstacles}
        for a in sim.agents
    ]
    assert sum(len(v) for h in held for v in h.values()) > 100  # the agents met obstacles
    sim.run_until(24.0)
    missing = 0
    for a in sim.agents:
        for h in held:
            for k, keys in h.items():
                missing += len(keys - _lattice_keys(a.boundary.points(k), spacing))
    assert (missing == 0) == (policy != "broadcast")
