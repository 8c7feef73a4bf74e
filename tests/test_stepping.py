"""The stepping API: run_until in seconds, reporters, seeds of any integral type."""

import dataclasses

import numpy as np
import pytest

import des_swarm as ds
from des_swarm.config import ConfigError, as_seed
from des_swarm.sim.simulation import Simulation


def _same(a, b, reporters=()):
    sa, sb = dict(a.summary), dict(b.summary)
    sa.pop("wall_time"), sb.pop("wall_time")
    assert sa == sb
    rows_b = [{k: v for k, v in r.items() if k not in reporters} for r in b.timeseries]
    assert rows_b == a.timeseries
    assert np.array_equal(a.track_p, b.track_p)
    assert [dataclasses.astuple(m) for m in a.messages] == [
        dataclasses.astuple(m) for m in b.messages
    ]
    assert a.events == b.events and a.targets == b.targets
    assert a.maps.keys() == b.maps.keys()
    assert all(np.array_equal(a.maps[k], b.maps[k]) for k in a.maps)
    assert all(np.array_equal(a.replay[k], b.replay[k]) for k in a.replay)


@pytest.mark.parametrize("stops", [[0.0, 0.0, 1.2345, 5.0, 5.0, 10.07, 19.99], [7.5], [20.0]])
def test_stepping_gives_the_uninterrupted_run(stops):
    cfg = ds.load(None, {"sim.t_max": 20.0, "metrics.replay_period": 0.5})
    whole = ds.run(cfg, seed=3)
    sim = Simulation(cfg, seed=3)
    seen = []
    for t in stops:
        sim.run_until(t)
        assert sim.time == pytest.approx(t)
        seen.append(sum(int((a.map.m != 0).sum()) for a in sim.agents))  # read between steps
        assert sim.p.shape == (sim.n, 2)
    assert seen == sorted(seen)  # maps only gain knowledge
    _same(whole, sim.run())


def test_run_until_stops_at_the_end_and_refuses_the_past():
    sim = Simulation(ds.load(None, {"sim.t_max": 3.0}), seed=0)
    with pytest.raises(ValueError, match="has not ended"):
        sim.result()
    sim.run_until(2.0)
    with pytest.raises(ValueError, match="before the current time"):
        sim.run_until(1.0)
    sim.run_until(100.0)
    assert sim.done and sim.time == 3.0
    assert sim.result().summary["sim_time"] == 3.0


def test_reporters_add_a_column_and_change_nothing_else():
    cfg = ds.load(None, {"sim.t_max": 10.0})
    calls = []

    def spread(sim):
        calls.append(sim.time)
        return float(np.linalg.norm(sim.p - sim.p.mean(axis=0), axis=1).mean())

    with_rep = Simulation(cfg, seed=1, reporters={"spread": spread}).run()
    _same(ds.run(cfg, seed=1), with_rep, reporters=("spread",))
    ts = ds.timeseries_frame(with_rep)
    assert list(ts["t"]) == calls
    assert ts["spread"].notna().all() and (ts["spread"] > 0).all()


def test_reporter_must_be_callable():
    with pytest.raises(ValueError, match="not callable"):
        Simulation(ds.load(), reporters={"x": 3})


@pytest.mark.parametrize(
    "seed", [np.int64(5), np.uint8(5), np.int32(5), 5, np.random.SeedSequence(5)]
)
def test_seeds_of_any_integral_type(seed):
    cfg = ds.load(None, {"sim.t_max": 1.0})
    r = ds.run(cfg, seed=seed)
    assert r.config.sim.seed == 5 and type(r.config.sim.seed) is int
    assert r.summary["coverage"] == ds.run(cfg, seed=5).summary["coverage"]


def test_spawned_seed_sequence_is_recorded_and_reruns():
    child = np.random.SeedSequence(5).spawn(3)[2]
    seed = as_seed(child)
    assert seed == as_seed(np.random.SeedSequence(5).spawn(3)[2]) and seed != 5
    cfg = ds.load(None, {"sim.t_max": 1.0})
    a = ds.run(cfg, seed=child)
    b = ds.run(ds.config.from_dict(a.config.to_dict()))  # from config.toml alone
    assert a.config.sim.seed == seed and np.array_equal(a.track_p, b.track_p)


@pytest.mark.parametrize("bad", [1.5, "3", True, -1, np.float64(2.0)])
def test_bad_seeds_are_refused_by_name(bad):
    with pytest.raises(ConfigError, match="seed"):
        ds.run(ds.load(), seed=bad)
