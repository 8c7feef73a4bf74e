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
