"""Scheduled degradation: blackouts, radio failures, agent failures (des_swarm.comm.faults)."""

import tomllib

import numpy as np
import pytest
import simpy

import des_swarm as ds
from des_swarm.clock import ticks
from des_swarm.comm.faults import Faults
from des_swarm.comm.radio import BLACKOUT, DELIVERED, RADIO_FAILED, Channel
from des_swarm.config import ConfigError, FaultsConfig, RadioConfig, from_dict

STARTS = [[-30.0, -35.0], [-10.0, -35.0], [10.0, -40.0]]  # within r_c of each other


def run(t_max=6.0, seed=0, **over):
    return ds.run(ds.load(overrides={"sim.t_max": t_max, "agents.start": STARTS, **over}), seed)


# ----------------------------------------------------------------------------- config


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("faults.blackouts", [[5, 2]], r"faults.blackouts\[0\] = \[5, 2\].*t_start < t_end"),
        ("faults.blackouts", [[-1, 2]], r"faults.blackouts\[0\].*0 <= t_start"),
        ("faults.radio_failures", [[3, 1.0]], r"radio_failures\[0\] = \[3, 1\].*0 \.\. 2"),
        ("faults.agent_failures", [[-1, 1.0]], r"agent_failures\[0\].*agent index"),
        ("faults.agent_failures", [[0, -2.0]], r"agent_failures\[0\] = \[0, -2\].*t >= 0"),
        ("faults.radio_failures", [[1, 1.0], [1, 2.0]], r"radio_failures\[1\].*at most once"),
        ("faults.agent_failures", [[1.5, 2.0]], r"agent_failures\[0\]\[0\].*integer"),
        ("faults.outages", [], r"unknown key 'faults.outages'"),
    ],
)
def test_bad_faults_are_refused(key, value, message):
    with pytest.raises(ConfigError, match=message):
        ds.load(overrides={key: value})


def test_faults_round_trip_and_default_to_none():
    assert ds.load().faults == FaultsConfig()
    cfg = ds.load(overrides={"faults.blackouts": [[1, 2.5]], "faults.agent_failures": [[2, 4]]})
    assert cfg.faults.blackouts == ((1.0, 2.5),) and cfg.faults.agent_failures == ((2, 4.0),)
    assert from_dict(tomllib.loads(cfg.to_toml())) == cfg


# ----------------------------------------------------------------------------- blackouts


def test_blackout_in_a_channel():
    env = simpy.Environment()
    faults = Faults(FaultsConfig(blackouts=((1.0, 2.0),)), 2)
    cfg = RadioConfig(latency=0.5)
    ch = Channel(
        env, cfg, np.array([[0.0, 0.0], [5.0, 0.0]]), np.random.SeedSequence(0), faults=faults
    )
    radios = [ch.attach(i, simpy.Store(env)) for i in range(2)]
    for t in (0.2, 0.8, 1.5, 2.1):  # sent before, arrives in; sent in; sent after
        env.run(until=ticks(t))
        radios[0].send("beacon", b"b", dest=1)
    env.run(until=ticks(5.0))
    got = {r.t_sent: (r.reason, r.t_end) for r in ch.records}
    assert got[0.2] == ("", 0.7)
    assert got[0.8] == (BLACKOUT, 1.3)  # arrived during the blackout
    assert got[1.5] == (BLACKOUT, 1.5)  # never sent
    assert got[2.1] == ("", 2.6)
    assert np.isneginf(ch.heard[0]).all() and ch.heard[1, 0] == 2.6


def test_blackout_in_a_run():
    r = run(**{"faults.blackouts": [[2.0, 3.5]]})
    m = ds.messages_frame(r)
    during = m[(m.t_end >= 2.0) & (m.t_end < 3.5)]
    assert len(during) > 0 and set(during.reason) == {BLACKOUT}
    assert (m[m.t_end >= 3.5].outcome == DELIVERED).any()  # the radios come back
    ts = ds.timeseries_frame(r).set_index("t")
    assert (ts.loc[2.0:3.4, "components"] == 3).all() and ts.loc[1.0, "connected"]


def test_a_transmission_is_cut_by_a_blackout_during_it():
    env = simpy.Environment()
    faults = Faults(FaultsConfig(blackouts=((0.05, 0.06),)), 2)
    ch = Channel(
        env,
        RadioConfig(bandwidth=8000.0, header_bytes=0),
        np.array([[0.0, 0.0], [5.0, 0.0]]),
        np.random.SeedSequence(0),
        faults=faults,
    )
    radios = [ch.attach(i, simpy.Store(env)) for i in range(2)]
    radios[0].send("map", b"m" * 100, dest=1)  # on the air 0 .. 0.1 s: off for 0.05 .. 0.06
    radios[0].send("map", b"m" * 100, dest=1)  # 0.1 .. 0.2 s
    env.run(until=ticks(1.0))
    first, second = ch.records
    assert (first.reason, first.t_end) == (BLACKOUT, 0.1)
    assert second.outcome == DELIVERED and second.t_end == 0.2
    assert ch.bytes_sent == 200  # both held the air


# ----------------------------------------------------------------------------- radio failure


def test_radio_failure_silences_one_agent_for_good():
    r = run(**{"faults.radio_failures": [[1, 2.0]]})
    m = ds.messages_frame(r)
    involving = m[((m.sender == 1) | (m.receiver == 1)) & (m.t_end >= 2.0)]
    assert len(involving) > 0 and set(involving.reason) == {RADIO_FAILED}
    assert (m[(m.sender != 1) & (m.receiver != 1) & (m.t_end >= 2.0)].outcome == DELIVERED).any()
    assert r.summary["radios_failed"] == 1 and r.summary["agents_failed"] == 0
    tr = r.track_p
    t = r.track_t
    assert np.linalg.norm(tr[-1, 1] - tr[t == 2.0][0, 1]) > 1.0  # agent 1 keeps exploring
    ts = ds.timeseries_frame(r).set_index("t")
    assert (ts.loc[2.0:, "components"] >= 2).all()  # a dead radio is an isolated node


# ----------------------------------------------------------------------------- agent failure


def test_agent_failure_ends_its_processes_and_freezes_it():
    cfg = ds.load(
        overrides={"sim.t_max": 6.0, "agents.start": STARTS, "faults.agent_failures": [[0, 2.0]]}
    )
    sim = ds.Simulation(cfg)
    r = sim.run()
    dead = sim.agents[0]
    assert not any(p.is_alive for p in dead.processes)
    assert all(p.is_alive for a in sim.agents[1:] for p in a.processes)
    assert not dead.inbox.get_queue  # no request left waiting in its inbox
    t, tr = r.track_t, r.track_p
    after = t >= 2.0
    np.testing.assert_array_equal(tr[after, 0], np.broadcast_to(tr[after][0, 0], (after.sum(), 2)))
    assert np.linalg.norm(tr[-1, 1] - tr[after][0, 1]) > 1.0  # the others go on
    ts = ds.timeseries_frame(r).set_index("t")
    assert ts.loc[2.0:, "coverage_0"].nunique() == 1  # its map no longer grows
    assert ts.loc[2.1:, "coverage_1"].iloc[-1] > ts.loc[2.1, "coverage_1"]
    assert max(tg.t for tg in r.targets if tg.agent == 0) < 2.0
    m = ds.messages_frame(r)
    assert (m[m.sender == 0].t_sent < 2.0).all()  # it sends nothing after failing
    assert set(m[(m.receiver == 0) & (m.t_end >= 2.0)].reason) == {RADIO_FAILED}
    assert r.summary["agents_failed"] == 1 and r.summary["radios_failed"] == 1
    assert r.summary["min_agent_distance"] > 6.0  # the others avoid its body


@pytest.mark.slow
def test_team_completes_the_paper_scenario_without_one_agent():
    # Seed 2, agent 0 stops at t = 10 s; the other two finish the map (at ~120 s).
    # (In other seeds the failed agent may park where it blocks the corridor round
    # an obstacle, and the survivors never complete the lap recognition needs.)
    cfg = ds.load(overrides={"sim.t_max": 250.0, "faults.agent_failures": [[0, 10.0]]})
    r = ds.run(cfg, seed=2)
    assert r.summary["completed"] and r.summary["coverage"] == 1.0
    assert r.summary["agents_failed"] == 1
    after = r.track_t >= 10.0
    assert (r.track_p[after, 0] == r.track_p[after][0, 0]).all()
    assert r.summary["min_agent_distance"] > 6.0
