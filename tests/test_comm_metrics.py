"""Communication metrics (des_swarm.sim.comm_metrics) and the relay policy."""

import math

import networkx as nx
import numpy as np
import pandas as pd
import pytest

import des_swarm as ds
from des_swarm.model.infomap import OCCUPIED, join_all
from des_swarm.sim import comm_metrics

NO_OBSTACLES = {"world.obstacles": []}


def run(t_max, starts, seed=0, **over):
    return ds.run(ds.load(overrides={"sim.t_max": t_max, "agents.start": starts, **over}), seed)


def frame(r):
    return ds.timeseries_frame(r).set_index("t")


# ----------------------------------------------------------------------------- pure functions


def test_components_of_hand_made_graphs():
    adj = np.zeros((5, 5), bool)
    for i, j in ((0, 1), (1, 2), (3, 4)):
        adj[i, j] = adj[j, i] = True
    g = comm_metrics.graph(adj)
    assert g.number_of_nodes() == 5 and g.number_of_edges() == 3
    row = comm_metrics.sample(adj, np.full((5, 5), -np.inf), 0.0, np.zeros(3), [np.zeros(3)] * 5)
    assert row["components"] == 2 and not row["connected"]
    assert comm_metrics.sample(np.ones((3, 3), bool), np.zeros((3, 3)), 1.0, *[np.zeros(1)] * 2)[
        "connected"
    ]


def test_info_age_over_pairs_with_information():
    heard = np.full((3, 3), -np.inf)
    assert all(math.isnan(x) for x in [comm_metrics.info_age(heard, 5.0)[0]])
    assert comm_metrics.info_age(heard, 5.0)[1] == 0.0
    heard[0, 1], heard[2, 1] = 4.0, 1.0
    heard[1, 1] = 4.5  # the diagonal is ignored
    age, share = comm_metrics.info_age(heard, 5.0)
    assert age == pytest.approx((1.0 + 4.0) / 2) and share == pytest.approx(2 / 6)


def test_map_lag_counts_what_the_team_knows_and_the_agent_does_not():
    a = np.array([[1, 0], [0, 0]], np.int8)
    b = np.array([[1, OCCUPIED], [1, 0]], np.int8)
    team = join_all([a, b])
    np.testing.assert_array_equal(comm_metrics.map_lag(team, [a, b]), [2, 0])


def test_summary_of_rows():
    rows = [
        {"connected": True, "components": 1, "mean_info_age": math.nan, "mean_map_lag": 4.0},
        {"connected": False, "components": 3, "mean_info_age": 2.0, "mean_map_lag": 0.0},
    ]
    s = comm_metrics.summarise(rows, sensed=10, redundant=3)
    assert s == {
        "connected_fraction": 0.5,
        "mean_components": 2.0,
        "mean_info_age": 2.0,
        "mean_map_lag": 2.0,
        "redundant_sensing": 3,
        "redundant_share": 0.3,
    }
    assert comm_metrics.summarise([], 0, 0)["redundant_share"] is None


# ----------------------------------------------------------------------------- in runs


def test_components_of_placed_agents():
    # Two agents 20 m apart, a third 100 m away: two components; r_c = 40.
    r = run(0.3, [[-40.0, -40.0], [-20.0, -40.0], [40.0, 40.0]])
    ts = frame(r)
    assert (ts.components == 2).all() and not ts.connected.any()
    assert r.summary["connected_fraction"] == 0.0 and r.summary["mean_components"] == 2.0
    r = run(0.3, [[-40.0, -40.0], [-20.0, -40.0], [0.0, -40.0]])
    assert frame(r).connected.all() and r.summary["connected_fraction"] == 1.0
    r = run(0.3, [[-40.0, -40.0], [-20.0, -40.0], [0.0, -40.0]], **{"radio.range": 0.0})
    assert (frame(r).components == 3).all()


def test_line_of_sight_cuts_the_communication_graph():
    starts = [[18.0, -35.0], [18.0, 3.0]]  # 38 m apart, the circle (18, -16), r 11 in between
    over = {"agents.count": 2}
    assert frame(run(0.3, starts, **over)).connected.all()
    r = run(0.3, starts, **over, **{"radio.line_of_sight": True})
    assert (frame(r).components == 2).all()
    assert r.summary["messages_delivered"] == 0
    assert set(ds.messages_frame(r).reason) == {"blocked"}


def test_info_age_grows_linearly_while_nothing_is_received():
    starts = [[-10.0, 0.0], [10.0, 0.0]]
    over = {"agents.count": 2, "faults.blackouts": [[1.0, 3.0]], **NO_OBSTACLES}
    ts = frame(run(4.0, starts, **over))
    assert ts.info_pairs.iloc[0] == 0.0 and pd.isna(
        ts.mean_info_age.iloc[0]
    )  # <NA>: nullable dtypes
    assert ts.loc[0.5, "info_pairs"] == 1.0
    window = ts.loc[1.0:2.9]
    # the last beacons arrived just before 1.0 s: the age grows one second per second
    np.testing.assert_allclose(np.diff(window.mean_info_age), np.diff(window.index), atol=1e-9)
    assert window.mean_info_age.iloc[-1] > 1.9
    assert ts.loc[3.5, "mean_info_age"] < 0.5  # fresh again after the blackout


def test_map_lag_is_zero_with_ideal_radio_and_large_without():
    starts = [[-10.0, 0.0], [10.0, 0.0]]
    base = {"agents.count": 2, **NO_OBSTACLES}
    ideal = run(2.0, starts, **base)
    mute = run(2.0, starts, **base, **{"radio.range": 0.0})
    # With the ideal radio the maps meet every 0.2 s; in between the lag is what was
    # sensed since the last exchange.
    assert ideal.summary["mean_map_lag"] < 0.5 * mute.summary["mean_map_lag"]
    # The last sample agrees with the final maps.
    team = mute.maps["team"]
    lag = [np.count_nonzero(team) - np.count_nonzero(mute.maps[f"agent_{i}"]) for i in (0, 1)]
    assert frame(mute).mean_map_lag.iloc[-1] == pytest.approx(np.mean(lag))
    assert frame(mute).mean_map_lag.iloc[-1] > 100


def test_redundant_sensing_is_counted_and_order_free():
    base = {"agents.count": 2, "world.x_range": [-40, 40], "world.y_range": [-20, 20]}
    base |= NO_OBSTACLES
    # At t = 0 both sense their discs' overlap in the same instant: neither knew it before.
    first = run(0.01, [[-10.0, 0.0], [-4.0, 0.0]], **base)
    assert first.summary["redundant_sensing"] == 0
    # Without the radio an agent re-senses what its teammate already knew.
    starts = [[-10.0, 0.0], [10.0, 0.0]]
    a = run(3.0, starts, **base, **{"radio.range": 0.0})
    b = run(3.0, starts[::-1], **base, **{"radio.range": 0.0})
    assert a.summary["redundant_sensing"] > 100
    assert a.summary["redundant_sensing"] == b.summary["redundant_sensing"]  # relabelling
    assert 0 < a.summary["redundant_share"] < 1
    ideal = run(3.0, starts, **base)  # the merged maps steer them apart
    assert ideal.summary["redundant_sensing"] < 0.1 * a.summary["redundant_sensing"]
    alone = run(3.0, starts[:1], **{**base, "agents.count": 1})
    assert alone.summary["redundant_sensing"] == 0 and alone.summary["redundant_share"] == 0.0


def test_comm_columns_and_summary_keys_exist_by_default():
    r = ds.run(ds.load(overrides={"sim.t_max": 1.0}), seed=0)
    assert set(comm_metrics.COLUMNS) <= set(r.timeseries[0])
    for key in (
        "connected_fraction",
        "mean_components",
        "mean_info_age",
        "mean_map_lag",
        "redundant_sensing",
        "redundant_share",
    ):
        assert key in r.summary


# ----------------------------------------------------------------------------- relay


def test_without_relay_a_third_agent_learns_less_of_a_far_region():
    # A - B - C in a row, 35 m apart: A and C are out of range (70 m) and meet only through B.
    starts = [[-35.0, 0.0], [0.0, 0.0], [35.0, 0.0]]
    over = {"world.y_range": [-20, 20], **NO_OBSTACLES}
    relay = run(2.0, starts, **over)
    direct = run(2.0, starts, **over, **{"comm.relay": False})
    grid = ds.Simulation(relay.config).world.grid
    far = grid.xc[None, :] < -25.0  # A's region: nobody else senses there in 2 s
    knows = {
        k: int(np.count_nonzero(r.maps["agent_2"][:, far[0]]))
        for k, r in (("relay", relay), ("direct", direct))
    }
    assert knows["relay"] > 100  # B passed A's cells on
    assert knows["direct"] < 0.1 * knows["relay"]
    # B still merges what A sent it.
    assert np.count_nonzero(direct.maps["agent_1"][:, far[0]]) > 100
    assert direct.summary["bytes_sent"] < relay.summary["bytes_sent"]


@pytest.mark.parametrize("n", [5, 300])
def test_link_pairs_match_the_dense_test_and_components_match_networkx(n):
    from des_swarm.comm.radio import link_pairs

    rng = np.random.default_rng(n)
    p = rng.uniform(0, 40 * np.sqrt(n), size=(n, 2))
    up = rng.random(n) > 0.1
    d2 = ((p[:, None] - p[None]) ** 2).sum(axis=2)
    adj = (d2 < 30.0**2) & up[:, None] & up[None, :]
    np.fill_diagonal(adj, False)
    i, j = link_pairs(p, 30.0, up)
    want_i, want_j = np.nonzero(np.triu(adj, 1))
    np.testing.assert_array_equal(i, want_i)
    np.testing.assert_array_equal(j, want_j)
    expected = nx.number_connected_components(comm_metrics.graph(adj))
    assert comm_metrics.components(n, i, j) == expected
