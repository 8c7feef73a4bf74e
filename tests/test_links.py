"""Link models, line of sight, the shared medium and the MTU (comm.links, comm.radio, messages)."""

import math
import tomllib

import numpy as np
import pytest
import simpy

import des_swarm as ds
from des_swarm.clock import ticks
from des_swarm.comm.links import Bernoulli, GilbertElliott, LogDistance, make_link
from des_swarm.comm.messages import decode_map, encode_map, encode_map_packets
from des_swarm.comm.radio import BLOCKED, DELIVERED, LOST, Channel
from des_swarm.config import (
    EXTENSIONS_OFF,
    ConfigError,
    ObstacleSpec,
    RadioConfig,
    WorldConfig,
    from_dict,
)
from des_swarm.model.infomap import IDENTIFIED, OCCUPIED, InformationMap, join
from des_swarm.model.world import World


def channel(positions, world=None, **radio):
    env = simpy.Environment()
    ch = Channel(
        env,
        RadioConfig(**radio),
        np.array(positions, float),
        np.random.SeedSequence(0),
        world=world,
    )
    inboxes = [simpy.Store(env) for _ in positions]
    radios = [ch.attach(i, box) for i, box in enumerate(inboxes)]
    return env, ch, radios, inboxes


def loss_share(records, receiver=None):
    rows = [r for r in records if receiver is None or r.receiver == receiver]
    return sum(r.reason == LOST for r in rows) / len(rows), len(rows)


# ----------------------------------------------------------------------------- models


def test_model_is_chosen_by_loss_model():
    rng = np.random.default_rng(0)
    assert isinstance(make_link(RadioConfig(), rng), Bernoulli)
    assert isinstance(make_link(RadioConfig(loss_model="distance"), rng), LogDistance)
    assert isinstance(make_link(RadioConfig(loss_model="gilbert_elliott"), rng), GilbertElliott)


def test_bernoulli_loss_rate_in_a_channel():
    env, ch, radios, _ = channel([[0, 0]] + [[5, 0]] * 4, loss=0.2)
    for _ in range(1000):
        radios[0].send("beacon", b"b")
    env.run(until=1)
    share, n = loss_share(ch.records)
    assert n == 4000
    assert abs(share - 0.2) < 4 * math.sqrt(0.2 * 0.8 / n)


def test_distance_per_grows_with_distance_from_zero_to_one():
    model = LogDistance(RadioConfig(), np.random.default_rng(0))
    d = np.linspace(0.1, 100.0, 500)
    per = model.per(d)
    assert (np.diff(per) >= 0).all()
    assert per[d < 10].max() < 1e-6 and per[d > 70].min() > 0.999
    # Defaults put SNR_50 near r_c = 40 m: P_rx(d) = 0 - 40 - 30 log10(d), noise -100 dBm.
    assert model.snr_db(10.0) == pytest.approx(30.0)
    assert model.per(10 ** (48 / 30)) == pytest.approx(0.5)
    assert model.per(0.01) == model.per(1.0)  # closer than d_0: the power at d_0


def test_distance_loss_observed_rates_match_the_per():
    env, ch, radios, _ = channel(
        [[0, 0], [25, 0], [38, 0], [45, 0]], range=math.inf, loss_model="distance"
    )
    for _ in range(3000):
        radios[0].send("beacon", b"b")
    env.run(until=1)
    model = LogDistance(RadioConfig(), None)
    for rx, d in ((1, 25.0), (2, 38.0), (3, 45.0)):
        share, n = loss_share(ch.records, rx)
        p = float(model.per(d))
        assert abs(share - p) < 4 * math.sqrt(p * (1 - p) / n) + 1e-3, (d, share, p)


def runs(flags):
    """Lengths of the runs of True in a boolean sequence."""
    x = np.concatenate([[0], np.asarray(flags, int), [0]])
    edges = np.flatnonzero(np.diff(x))
    return edges[1::2] - edges[::2]


def test_gilbert_elliott_stationary_loss_and_mean_burst():
    cfg = RadioConfig(loss_model="gilbert_elliott", ge_p_good_to_bad=0.02, ge_p_bad_to_good=0.2)
    model = GilbertElliott(cfg, np.random.default_rng(1))
    n = 200_000
    lost = np.array([model.lost(1.0, None, 0) for _ in range(n)])
    pi_bad = 0.02 / 0.22
    assert model.stationary_loss() == pytest.approx(pi_bad)
    # Successive attempts are correlated (rho = 1 - p_gb - p_bg): inflate the variance.
    rho = 1 - 0.22
    sd = math.sqrt(pi_bad * (1 - pi_bad) * (1 + rho) / (1 - rho) / n)
    assert abs(lost.mean() - pi_bad) < 4 * sd
    bursts = runs(lost)  # loss_bad = 1, loss_good = 0: a burst is a stay in the bad state
    mean_sd = math.sqrt((1 - 0.2) / 0.2**2 / len(bursts))
    assert abs(bursts.mean() - 1 / 0.2) < 4 * mean_sd
    assert np.median(runs(~lost)) > 10  # the good stretches are long


def test_gilbert_elliott_mixed_state_losses():
    cfg = RadioConfig(
        loss_model="gilbert_elliott",
        ge_p_good_to_bad=0.1,
        ge_p_bad_to_good=0.3,
        ge_loss_good=0.05,
        ge_loss_bad=0.6,
    )
    model = GilbertElliott(cfg, np.random.default_rng(2))
    n = 100_000
    lost = np.array([model.lost(1.0, None, 0) for _ in range(n)])
    expected = 0.75 * 0.05 + 0.25 * 0.6
    assert model.stationary_loss() == pytest.approx(expected)
    assert abs(lost.mean() - expected) < 0.01


def test_gilbert_elliott_keeps_one_state_per_directed_link():
    env, ch, radios, _ = channel(
        [[0, 0], [5, 0], [5, 5]],
        loss_model="gilbert_elliott",
        ge_p_good_to_bad=0.05,
        ge_p_bad_to_good=0.1,
    )
    for _ in range(6000):
        radios[0].send("beacon", b"b")
    env.run(until=1)
    a = np.array([r.reason == LOST for r in ch.records if r.receiver == 1])
    b = np.array([r.reason == LOST for r in ch.records if r.receiver == 2])
    assert set(radios[0].link.bad) == {1, 2}
    assert a.mean() > 0.1 and b.mean() > 0.1
    # Bursty on each link, independent across links.
    assert runs(a).mean() > 4 and runs(b).mean() > 4
    assert abs(np.corrcoef(a, b)[0, 1]) < 0.2


# ----------------------------------------------------------------------------- line of sight


def scene():
    return World(
        WorldConfig(
            obstacles=(
                ObstacleSpec(kind="circle", center=(0.0, 0.0), radius=5.0),
                ObstacleSpec(
                    kind="polygon", vertices=((20.0, -5.0), (30.0, -5.0), (30.0, 5.0), (20.0, 5.0))
                ),
            )
        )
    )


def test_segments_blocked_by_circles_and_polygons():
    w = scene()
    a = np.array([[-10, 0], [-10, 6], [-10, 5], [10, 0], [25, -10], [15, 0], [15, 5], [-10, 0]])
    b = np.array([[10, 0], [10, 6], [10, 5], [40, 0], [25, 10], [19, 0], [35, 5], [-6, 0]])
    expected = [True, False, False, True, True, False, False, False]
    # through the circle; passing it; tangent to it; through the square; across it;
    # stopping short of it; along its top edge (touching); ending before the circle
    np.testing.assert_array_equal(w.segments_blocked(a, b), expected)
    # Direction does not matter.
    np.testing.assert_array_equal(w.segments_blocked(b, a), expected)


def test_line_of_sight_blocks_a_reception():
    positions = [[-10, 0], [10, 0], [-10, 10]]
    env, ch, radios, inboxes = channel(positions, world=scene(), line_of_sight=True)
    radios[0].send("beacon", b"x")
    env.run(until=1)
    by_rx = {r.receiver: r for r in ch.records}
    assert by_rx[1].reason == BLOCKED and not inboxes[1].items  # the circle is in between
    assert by_rx[2].outcome == DELIVERED  # clear line
    adj = ch.links()  # the communication graph applies the same test
    assert not adj[0, 1] and adj[0, 2] and not adj[1, 2]  # (10, 0)-(-10, 10) passes 4.5 m off
    env, ch, radios, _ = channel(positions, world=scene())
    radios[0].send("beacon", b"x")
    env.run(until=1)
    assert all(r.outcome == DELIVERED for r in ch.records)  # line_of_sight off


def test_line_of_sight_needs_the_world():
    with pytest.raises(ValueError, match="line_of_sight"):
        channel([[0, 0], [1, 0]], line_of_sight=True)


# ----------------------------------------------------------------------------- shared medium


def finish_times(positions, medium, senders, n=5):
    env, ch, radios, _ = channel(positions, bandwidth=8000.0, header_bytes=0, medium=medium)
    for _ in range(n):
        for s, dest in senders:
            radios[s].send("map", b"m" * 100, dest=dest)  # 0.1 s on the air each
    env.run(until=ticks(10.0))
    return ch.records


def test_shared_medium_divides_the_bit_rate_between_neighbours():
    near = [[0, 0], [10, 0], [5, 5]]
    senders = [(0, 2), (1, 2)]
    own = finish_times(near, "per_agent", senders)
    shared = finish_times(near, "shared", senders)
    assert max(r.t_end for r in own) == pytest.approx(0.5)
    assert max(r.t_end for r in shared) == pytest.approx(1.0)  # twice as long
    # One transmission at a time, and the two senders take turns (FIFO arbitration).
    ends = sorted((r.t_end, r.sender) for r in shared)
    np.testing.assert_allclose(np.diff([t for t, _ in ends]), 0.1)
    assert [s for _, s in ends] == [0, 1] * 5
    assert all(r.outcome == DELIVERED for r in shared)


def test_shared_medium_out_of_range_senders_do_not_interfere():
    far = [[0, 0], [100, 0], [5, 0], [95, 0]]
    senders = [(0, 2), (1, 3)]
    shared = finish_times(far, "shared", senders)
    assert max(r.t_end for r in shared) == pytest.approx(0.5)
    assert all(r.outcome == DELIVERED for r in shared)


def test_shared_medium_with_infinite_bandwidth_never_waits():
    env, ch, radios, _ = channel([[0, 0], [1, 0]], medium="shared")
    for _ in range(3):
        radios[0].send("beacon", b"a")
        radios[1].send("beacon", b"b")
    env.run(until=1)
    assert {r.t_end for r in ch.records} == {0.0}


# ----------------------------------------------------------------------------- MTU


def random_region(rng, rows=60, cols=100):
    region = rng.choice(
        np.array([0, IDENTIFIED, OCCUPIED], np.int8), size=(rows, cols), p=[0.5, 0.4, 0.1]
    )
    region[10:14] = 0  # empty rows are skipped
    return region


def test_map_packets_fit_the_mtu_and_cover_the_region():
    region = random_region(np.random.default_rng(0))
    whole = encode_map(region, 7)
    packets = encode_map_packets(region, 7, 300)
    assert len(whole) > 300 and len(packets) > 2
    assert all(len(p) <= 300 for p in packets)
    rebuilt = np.zeros((67, 100), np.int8)
    bands = []
    for p in packets:
        rows, cols, band = decode_map(p)  # each packet decodes on its own
        bands.append((rows.start, rows.stop))
        np.testing.assert_array_equal(band, region[rows.start - 7 : rows.stop - 7, cols])
        assert band[:, 0].any() and band[:, -1].any()  # cut to the columns it tells
        rebuilt[rows, cols] = band
    np.testing.assert_array_equal(rebuilt[7:], region)
    assert all(a[1] <= b[0] for a, b in zip(bands, bands[1:], strict=False))  # disjoint, ordered
    telling = np.flatnonzero(region.any(axis=1)) + 7
    assert all(s in telling and e - 1 in telling for s, e in bands)  # no empty rows at the ends
    assert encode_map_packets(region, 7, math.inf) == [whole]  # whole: already cut


def test_a_row_larger_than_the_mtu_travels_alone():
    region = random_region(np.random.default_rng(1), rows=3)
    packets = encode_map_packets(region, 0, 10)
    assert len(packets) == 3 and all(
        decode_map(p)[0].stop - decode_map(p)[0].start == 1 for p in packets
    )


def test_any_subset_of_packets_can_be_applied():
    rng = np.random.default_rng(3)
    region = random_region(rng)
    packets = encode_map_packets(region, 0, 250)
    keep = rng.random(len(packets)) < 0.5
    m = InformationMap(scene().grid)
    expected = m.m.copy()
    for p, k in zip(packets, keep, strict=True):
        rows, cols, band = decode_map(p)
        if k:
            m.merge(band, rows, cols)
            expected[rows, cols] = join(expected[rows, cols], band)
    np.testing.assert_array_equal(m.m, expected)
    assert 0 < np.count_nonzero(m.m) < np.count_nonzero(region)


def test_mtu_splits_map_messages_in_a_run():
    starts = [[-30.0, -35.0], [-10.0, -35.0], [10.0, -40.0]]  # in range of each other
    over = {"sim.t_max": 6.0, "agents.start": starts, "radio.mtu": 120.0, "radio.loss": 0.3}
    r = ds.run(ds.load(overrides=over), seed=2)
    m = ds.messages_frame(r)
    maps, others = m[m.kind == "map"], m[m.kind != "map"]
    assert (maps.parts > 1).any()
    assert (others.parts == 1).all() and (others.part == 0).all()  # beacons are never split
    assert (m.groupby(["sender", "seq"]).part.nunique() == 1).all()  # every packet has its seq
    split = maps[maps.parts > 1]
    assert (split["size"] <= 120).mean() > 0.95  # only single rows may exceed it
    assert (split.part < split.parts).all()
    # Packets of one message meet different fates.
    fates = split.groupby(["sender", "t_sent", "receiver"]).outcome.nunique()
    assert (fates > 1).any()
    assert r.summary["coverage"] > 0.2


# ----------------------------------------------------------------------------- config and defaults


def test_new_radio_keys_are_checked():
    with pytest.raises(ConfigError, match="radio.loss_model = 'wifi'.*'bernoulli'"):
        ds.load(overrides={"radio.loss_model": "wifi"})
    with pytest.raises(ConfigError, match="radio.medium"):
        ds.load(overrides={"radio.medium": "air"})
    with pytest.raises(ConfigError, match="radio.mtu = 10.*header_bytes"):
        ds.load(overrides={"radio.mtu": 10})
    with pytest.raises(ConfigError, match="radio.ge_p_bad_to_good = 0 .*\\(0, 1\\]"):
        ds.load(overrides={"radio.ge_p_bad_to_good": 0})
    cfg = ds.load(overrides={"radio.mtu": 512, "radio.loss_model": "distance"})
    assert cfg.radio.mtu == 512.0
    assert from_dict(tomllib.loads(cfg.to_toml())) == cfg
    assert from_dict(tomllib.loads(ds.load().to_toml())).radio.mtu == math.inf


def test_defaults_are_unchanged():
    """Golden values recorded before the richer link models existed (ideal radio).

    With the paper's mechanisms: the exploration switches of docs/design.md, added
    later, are off (they add boundary messages and change the paths)."""
    r = ds.run(ds.load(overrides={"sim.t_max": 20, **EXTENSIONS_OFF}), seed=1)
    s = r.summary
    assert s["coverage"] == 0.7913
    assert s["messages_sent"] == 793
    assert s["messages_delivered"] == 493
    assert s["messages_dropped"] == 900
    # 40496 with map messages of whole rows; a window (rows and columns) is smaller
    assert s["bytes_sent"] == 38183
    assert s["target_changes"] == 471
    assert s["distance_travelled"] == pytest.approx(543.2206749941234, rel=1e-12)
    m = ds.messages_frame(r)
    assert set(m.reason) == {"", "out_of_range"} and (m.parts == 1).all()
    assert s["messages_out_of_range"] == 900
    assert s["agents_failed"] == 0 and s["radios_failed"] == 0
