"""The compiled kernels give the numbers of the array code they replace."""

from __future__ import annotations

import numpy as np
import pytest

import des_swarm as ds
from des_swarm.clock import ticks
from des_swarm.model import kernels
from des_swarm.model.circumnavigation import TRACK
from des_swarm.model.control import Gains, control_input
from des_swarm.model.infomap import join_all
from des_swarm.model.sensing import Sensors
from des_swarm.model.world import World
from des_swarm.sim.simulation import Simulation

LARGE = "experiments/large.toml"


def world(path=None):
    return World(ds.load(path).world)


def random_positions(w: World, n: int, seed: int) -> np.ndarray:
    (x0, y0), (x1, y1) = w.bounds
    return np.random.default_rng(seed).uniform([x0, y0], [x1, y1], size=(n, 2))


@pytest.mark.parametrize("path", [None, LARGE])
def test_contacts_kernel_matches_world_contacts(path):
    w = world(path)
    p = random_positions(w, 200, 1)  # some inside obstacles, some far from every polygon
    s = Sensors(w, p, np.zeros_like(p), r_s=10.0)
    ref = w.contacts(p, cutoff=10.0)
    c = s.contact
    for got, want in ((c.point, ref.point), (c.normal, ref.normal), (c.distance, ref.distance)):
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12, equal_nan=True)
    np.testing.assert_allclose(c.mu, ref.mu, rtol=1e-12)
    np.testing.assert_array_equal(c.ident, ref.ident)
    obst = ref.ident >= 0
    np.testing.assert_array_equal(s.nearest, np.flatnonzero(obst)[ref.distance[:, obst].argmin(1)])
    assert s.min_obstacle_distance() == pytest.approx(ref.distance[:, obst].min(), abs=1e-12)


@pytest.mark.parametrize("n", [2, 30, kernels.BRUTE_FORCE + 1, 400])
def test_closest_pair_kernel_matches_the_distance_matrix(n):
    w = world(LARGE)
    p = random_positions(w, n, n)
    s = Sensors(w, p, np.zeros_like(p), r_s=10.0, neighbour_range=12.0)
    assert s.min_agent_distance() == pytest.approx(np.sqrt(s.dist2.min()), rel=1e-12)
    spread = p * 50.0  # no pair within the neighbour range: the kernel falls back to all pairs
    assert kernels.min_pair_distance2(spread, 12.0) == pytest.approx(
        Sensors(w, spread, np.zeros_like(p), 10.0).dist2.min(), rel=1e-12
    )


@pytest.mark.parametrize("n", [3, kernels.BRUTE_FORCE + 1, 300])
def test_control_step_matches_the_array_control_law(n):
    cfg = ds.load(LARGE)
    w = World(cfg.world)
    rng = np.random.default_rng(n)
    p = w.place_agents(n, rng, 0.5, 3.0) if n <= 100 else random_positions(w, n, 7)
    v = rng.normal(size=(n, 2))
    ref = p + rng.normal(scale=20.0, size=(n, 2))
    tangential = rng.random(n) < 0.3
    failed = rng.random(n) < 0.1
    s = Sensors(w, p, v, cfg.sensing.r_s, cfg.sensing.neighbour_range)
    g = Gains.from_config(cfg.control)
    c_n, dt = cfg.circumnavigation.c_n, cfg.sim.dt
    u = control_input(
        p, v, ref, s.dist2, s.contact, cfg.sensing.neighbour_range, cfg.sensing.r_s, g,
        tangential, c_n,
    )  # fmt: skip
    v_want = v + u * dt
    v_want[failed] = 0.0
    p_want = p + v_want * dt
    step = np.zeros_like(p)
    c = s.contact
    pk, vk = p.copy(), v.copy()
    kernels.control_step(
        pk, vk, ref, tangential, failed, c.point, c.normal, c.distance, c.mu,
        np.array([getattr(g, f) for f in g.__dataclass_fields__]),
        cfg.sensing.neighbour_range, cfg.sensing.r_s, c_n, dt, step,
    )  # fmt: skip
    np.testing.assert_allclose(vk, v_want, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(pk, p_want, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(step, v_want * dt, rtol=1e-12, atol=1e-15)


def test_a_sleeping_controller_never_leaves_a_stale_reference():
    """After every instant, an agent not circumnavigating tracks exactly its current target."""
    sim = Simulation(ds.load(overrides={"sim.t_max": 20.0}), seed=3)
    stale = 0
    asleep = 0
    for k in range(1, 1500):
        sim.env.run(until=ticks(k * 0.01) + 1)
        for a in sim.agents:
            asleep += a._sleep is not None
            if a.nav.mode == TRACK and not a.nav.active:
                stale += not np.array_equal(sim.state.ref[a.i], a.target)
    assert stale == 0
    assert asleep > 0  # it does sleep


def test_incremental_team_map_and_counts_match_whole_map_arithmetic():
    sim = Simulation(ds.load(overrides={"sim.t_max": 30.0}), seed=4)
    r = sim.run()
    maps = [a.map.m for a in sim.agents]
    np.testing.assert_array_equal(sim.recorder.team, join_all(maps))
    last = r.timeseries[-1]
    for a in sim.agents:
        assert last[f"coverage_{a.i}"] == a.map.known_fraction()
    known = np.count_nonzero(join_all(maps))
    lag = known - np.mean([np.count_nonzero(m) for m in maps])
    assert last["mean_map_lag"] == pytest.approx(lag)


def _segment_reference(m, grid, a, b):
    """The array test the segment kernel replaces: samples every half cell, cell_of, any."""
    n = max(2, int(np.hypot(*(b - a)) / (0.5 * grid.cell)) + 1)
    t = np.linspace(0.0, 1.0, n)[:, None]
    r, c = grid.cell_of(a + t * (b - a))
    return bool((m[r, c] == -1).any()), n


def test_segment_kernel_matches_the_sampled_array_test():
    rng = np.random.default_rng(3)
    grid = World(ds.load().world).grid
    hits = 0
    for _ in range(2000):
        m = np.zeros(grid.shape, dtype=np.int8)
        m[rng.integers(0, grid.ny, 30), rng.integers(0, grid.nx, 30)] = -1
        a, b = rng.uniform(-60, 60, (2, 2))  # beyond the area too: clipped like cell_of
        want, n = _segment_reference(m, grid, a, b)
        got = kernels.segment_occupied(m, grid.x0, grid.y0, grid.cell, *a, *b, n, -1)
        assert got == want
        hits += want
    assert 100 < hits < 1900  # both answers were exercised


def _chain_reference(points):
    """Monotone chain over sorted distinct points, in plain Python."""
    pts = [tuple(p) for p in np.unique(points, axis=0)]

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0.0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0.0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


@pytest.mark.parametrize("kind", ["grid", "line", "cloud"])
def test_hull_kernel_matches_the_monotone_chain(kind):
    rng = np.random.default_rng(5)
    for _ in range(300):
        n = int(rng.integers(3, 40))
        if kind == "grid":  # duplicates and collinear runs
            pts = rng.integers(0, 5, (n, 2)).astype(float)
        elif kind == "line":
            x = rng.random(n)
            pts = np.c_[x, 2 * x + 1]
        else:
            pts = rng.normal(size=(n, 2)) * 10
        distinct = np.unique(pts, axis=0)
        if len(distinct) < 3:
            continue
        np.testing.assert_array_equal(distinct[kernels.hull_chain(distinct)], _chain_reference(pts))


def test_merge_with_a_view_is_merge_then_join_into():
    from des_swarm.model.infomap import InformationMap, PeerView, join_into

    rng = np.random.default_rng(7)
    grid = World(ds.load().world).grid
    for _ in range(50):
        base = rng.choice(np.array([0, 1, -1], dtype=np.int8), size=grid.shape)
        view0 = rng.choice(np.array([0, 1, -1], dtype=np.int8), size=grid.shape)
        r0, c0 = int(rng.integers(0, 80)), int(rng.integers(0, 80))
        region = rng.choice(np.array([0, 1, -1], dtype=np.int8), size=(15, 12))
        rows, cols = slice(r0, r0 + 15), slice(c0, c0 + 12)
        one, two = InformationMap(grid), InformationMap(grid)
        one.m[:], two.m[:] = base, base
        v1, v2 = view0.copy(), PeerView.of(view0)
        n1 = one.merge(region, rows, cols)
        join_into(v1, region, rows, cols)
        n2 = two.merge(region, rows, cols, also=v2)
        assert n1 == n2
        np.testing.assert_array_equal(one.m, two.m)
        np.testing.assert_array_equal(v1, v2.grid())
        for name in ("row_change", "col_change", "tile_change"):
            np.testing.assert_array_equal(getattr(one, name), getattr(two, name))


def _sides_reference(points, hull, e, length):
    """The array formulas the hull kernels replace: each point's signed depth inside each side's
    line, and its position along the side."""
    rel = points[:, None, :] - hull[None, :, :]
    inside = (e[None, :, 0] * rel[..., 1] - e[None, :, 1] * rel[..., 0]) / length[None, :]
    along = (rel * e[None, :, :]).sum(axis=2) / length[None, :]
    return inside, along


@pytest.mark.parametrize("kind", ["arc", "polygon", "cloud"])
def test_hull_depth_and_gaps_match_the_array_formulas(kind):
    from des_swarm.model.recognition import _hull_sides

    rng = np.random.default_rng(13)
    for _ in range(200):
        n = int(rng.integers(3, 150))
        if kind == "arc":
            a = np.sort(rng.uniform(0, 2 * np.pi * rng.uniform(0.3, 1.0), n))
            pts = 8 * np.c_[np.cos(a), np.sin(a)] + rng.normal(0, 0.05, (n, 2))
        elif kind == "polygon":
            ang = np.sort(rng.uniform(0, 2 * np.pi, 5))
            v = 10 * np.c_[np.cos(ang), np.sin(ang)]
            k, u = rng.integers(0, 5, n), rng.random((n, 1))
            pts = v[k] + u * (v[(k + 1) % 5] - v[k])
        else:
            pts = rng.normal(size=(n, 2)) * 5
        sides = _hull_sides(pts)
        if sides is None:
            continue
        hull, e, length = sides
        inside, along = _sides_reference(pts, hull, e, length)
        assert kernels.hull_depth(pts, hull, e, length) == inside.min(axis=1).max()
        tol, gap = 0.3, 2.0
        want = []
        for j in range(len(hull)):
            on = np.abs(inside[:, j]) <= tol
            t = np.sort(np.r_[0.0, length[j], np.clip(along[on, j], 0.0, length[j])])
            want.extend(
                np.r_[hull[j] + e[j] * t[g] / length[j], hull[j] + e[j] * t[g + 1] / length[j]]
                for g in np.flatnonzero(np.diff(t) > gap)
            )
        got = kernels.hull_gaps(pts, hull, e, length, tol, gap)
        np.testing.assert_allclose(got, np.array(want).reshape(-1, 4), rtol=0, atol=1e-12)
