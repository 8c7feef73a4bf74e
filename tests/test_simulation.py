"""Behaviour of whole runs: determinism, relabelling, physics, the paper's plateau."""

import numpy as np
import pytest

import des_swarm as ds
from des_swarm.model.infomap import UNIDENTIFIED


def short(t_max=20.0, **over):
    return ds.load(overrides={"sim.t_max": t_max, **over})


def comparable(result):
    s = dict(result.summary)
    s.pop("wall_time")
    return s


def test_same_seed_same_results():
    a = ds.run(short(), seed=4)
    b = ds.run(short(), seed=4)
    assert comparable(a) == comparable(b)
    assert a.timeseries == b.timeseries
    assert a.messages == b.messages
    assert a.targets == b.targets
    np.testing.assert_array_equal(a.track_p, b.track_p)
    for k in a.maps:
        np.testing.assert_array_equal(a.maps[k], b.maps[k])


def test_seed_is_recorded_and_changes_the_start():
    a = ds.run(short(1.0), seed=1)
    b = ds.run(short(1.0), seed=2)
    assert a.summary["seed"] == 1 and a.config.sim.seed == 1
    assert not np.allclose(a.track_p[0], b.track_p[0])


def test_radio_settings_do_not_move_the_start_positions():
    a = ds.run(short(1.0), seed=3)
    b = ds.run(short(1.0, **{"radio.loss": 0.7, "radio.latency": 0.3}), seed=3)
    np.testing.assert_array_equal(a.track_p[0], b.track_p[0])


def test_relabelling_agents_relabels_the_result():
    starts = [[-30.0, -35.0], [35.0, 30.0], [0.0, -40.0]]
    perm = [2, 0, 1]
    a = ds.run(short(25.0, **{"agents.start": starts}))
    b = ds.run(short(25.0, **{"agents.start": [starts[k] for k in perm]}))
    np.testing.assert_allclose(b.track_p, a.track_p[:, perm], atol=1e-9)
    np.testing.assert_array_equal(a.maps["team"], b.maps["team"])
    for new, old in enumerate(perm):
        np.testing.assert_array_equal(b.maps[f"agent_{new}"], a.maps[f"agent_{old}"])
    assert [r["coverage"] for r in a.timeseries] == [r["coverage"] for r in b.timeseries]


@pytest.mark.parametrize("seed", range(4))
def test_physics_is_safe_and_coverage_monotone(seed):
    r = ds.run(short(40.0), seed=seed)
    s = r.summary
    assert s["min_obstacle_distance"] > 2.0  # never inside an obstacle; d_o = 6
    assert s["min_agent_distance"] > 6.0  # no collision; d_a = 12
    assert s["max_outside_area"] <= 0.0  # walls keep the agents in the area
    cov = [row["coverage"] for row in r.timeseries]
    assert (np.diff(cov) >= 0).all()
    assert cov[-1] > 0.6


def test_without_recognition_the_insides_stay_unidentified():
    r = ds.run(short(60.0, **{"recognition.enabled": False}), seed=0)
    world = ds.Simulation(r.config).world
    inside = world.truth == -1
    # Deep inside (farther than r_s - d_o from the boundary): unreachable for the disc sensor.
    xx, yy = np.meshgrid(world.grid.xc, world.grid.yc)
    clearance = world.clearance(np.column_stack([xx.ravel(), yy.ravel()])).reshape(xx.shape)
    deep = inside & (clearance < -5.0)
    assert deep.sum() > 100
    assert (r.maps["team"][deep] == UNIDENTIFIED).all()
    assert r.summary["coverage"] < 1.0 and not r.summary["completed"]


def test_run_stops_at_full_identification():
    cfg = ds.load(
        overrides={
            "world.obstacles": [],
            "world.x_range": [-15, 15],
            "world.y_range": [-15, 15],
            "agents.count": 2,
            "sim.t_max": 60.0,
        }
    )
    r = ds.run(cfg, seed=0)
    assert r.summary["completed"]
    assert r.summary["coverage"] == 1.0
    assert r.summary["sim_time"] == pytest.approx(r.summary["time_to_coverage_100"])
    assert r.summary["sim_time"] < 60.0


def test_dead_radio_does_not_cause_collisions():
    starts = [[-20.0, 0.0], [20.0, 0.0], [0.0, 25.0]]
    r = ds.run(short(30.0, **{"radio.range": 0.0, "agents.start": starts}))
    assert r.summary["messages_delivered"] == 0
    assert r.summary["min_agent_distance"] > 6.0


def test_delta_and_full_map_policies_give_identical_maps_under_an_ideal_radio():
    """A delta carries exactly what the peer lacks, so with instant, lossless delivery
    the maps (and so the whole run) are those of sending the full map every time.

    The range is made unlimited: at the default 40 m a map message to a peer that has
    just moved out of range is dropped, which the delta (sent once) does not repair
    and the full map (sent again) does."""
    base = {"sim.t_max": 20.0, "comm.full_refresh_period": 0.0, "radio.range": 1000.0}
    runs = {
        policy: ds.run(ds.load(overrides={**base, "comm.map_policy": policy}), seed=2)
        for policy in ("delta", "full")
    }
    delta, full = runs["delta"], runs["full"]
    assert delta.maps.keys() == full.maps.keys()
    for key in delta.maps:
        np.testing.assert_array_equal(delta.maps[key], full.maps[key], err_msg=key)
    np.testing.assert_array_equal(delta.track_p, full.track_p)
    assert delta.summary["bytes_sent"] < full.summary["bytes_sent"]
