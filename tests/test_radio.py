"""The radio: delivery time = send + queueing + size / bandwidth + latency; range; loss; queue."""

import math

import numpy as np
import pytest
import simpy

import des_swarm as ds
from des_swarm.clock import ticks
from des_swarm.comm.radio import DELIVERED, LOST, OUT_OF_RANGE, QUEUE, Channel
from des_swarm.config import RadioConfig


def channel(positions, **radio):
    env = simpy.Environment()
    cfg = RadioConfig(**radio)
    ch = Channel(env, cfg, np.array(positions, float), np.random.SeedSequence(0))
    inboxes = [simpy.Store(env) for _ in positions]
    radios = [ch.attach(i, box) for i, box in enumerate(inboxes)]
    return env, ch, radios, inboxes


def test_delivery_time_is_queue_plus_airtime_plus_latency():
    env, ch, radios, _ = channel([[0, 0], [10, 0]], bandwidth=8000.0, latency=0.05, header_bytes=0)
    radios[0].send("beacon", b"x" * 100, dest=1)  # 100 bytes = 0.1 s at 8000 bit/s
    radios[0].send("beacon", b"y" * 50, dest=1)  # waits for the first: 0.1 + 0.05
    env.run(until=ticks(2.0))
    first, second = ch.records
    assert first.outcome == DELIVERED and second.outcome == DELIVERED
    assert first.t_end == pytest.approx(0.1 + 0.05)
    assert second.t_end == pytest.approx(0.1 + 0.05 + 0.05)
    assert second.latency == pytest.approx(0.2)
    assert ch.bytes_sent == 150


def test_ideal_radio_delivers_in_the_same_instant():
    env, ch, radios, inboxes = channel([[0, 0], [10, 0], [20, 0]])
    env.run(until=ticks(0.5))
    radios[1].send("beacon", b"hello")
    env.run(until=ticks(0.5) + 1)
    assert [r.t_end for r in ch.records] == [0.5, 0.5]
    assert all(len(box.items) == 1 for k, box in enumerate(inboxes) if k != 1)


def test_out_of_range_at_delivery_gets_nothing():
    env, ch, radios, inboxes = channel([[0, 0], [10, 0]], range=15.0, latency=1.0)
    radios[0].send("beacon", b"p", dest=1)
    env.run(until=ticks(0.5))
    ch.positions[1] = [30.0, 0.0]  # the receiver leaves the range while the message flies
    env.run(until=ticks(2.0))
    (rec,) = ch.records
    assert rec.reason == OUT_OF_RANGE and not inboxes[1].items


def test_full_queue_drops_with_reason_queue():
    env, ch, radios, _ = channel([[0, 0], [1, 0]], bandwidth=80.0, queue_capacity=2)
    env.run(until=1)  # the transmitter is waiting for work
    for _ in range(5):  # one on the air, two waiting, two dropped
        radios[0].send("map", b"z" * 10, dest=1)
    env.run(until=ticks(60.0))
    reasons = [r.reason for r in ch.records]
    assert reasons.count(QUEUE) == 2 and reasons.count("") == 3


def test_loss_rate_matches_the_setting():
    env, ch, radios, _ = channel([[0, 0]] + [[1, 0]] * 9, loss=0.3)
    for _ in range(300):
        radios[0].send("beacon", b"b")
    env.run(until=1)
    lost = sum(r.reason == LOST for r in ch.records)
    n = len(ch.records)
    assert n == 2700
    assert abs(lost / n - 0.3) < 4 * math.sqrt(0.3 * 0.7 / n)


def run(**over):
    return ds.run(ds.load(overrides={"sim.t_max": 8.0, **over}), seed=2)


@pytest.mark.parametrize("off", [{"radio.range": 0.0}, {"radio.enabled": False}])
def test_a_switched_off_radio_sends_nothing_and_counts_nothing(off):
    r = run(**off)
    s = r.summary
    assert s["messages_sent"] == s["messages_delivered"] == s["messages_dropped"] == 0
    assert s["bytes_sent"] == 0 and s["messages_out_of_range"] == 0
    assert len(ds.messages_frame(r)) == 0
    assert s["connected_fraction"] == 0.0  # three agents, no links
    assert s["coverage"] > 0.2  # the agents still explore, each on its own


def test_broadcast_receivers_out_of_range_are_counted_not_logged():
    env, ch, radios, inboxes = channel([[0, 0], [10, 0], [100, 0], [200, 0]], range=40.0)
    radios[0].send("beacon", b"b")
    env.run(until=1)
    assert [(r.receiver, r.outcome) for r in ch.records] == [(1, DELIVERED)]
    assert ch.delivered == 1 and ch.dropped == 2 and ch.out_of_range == 2
    assert [len(b.items) for b in inboxes] == [0, 1, 0, 0]


def test_log_out_of_range_restores_one_row_per_receiver_in_order():
    env = simpy.Environment()
    p = np.array([[0, 0], [100, 0], [10, 0], [200, 0]], float)
    ch = Channel(env, RadioConfig(range=40.0), p, np.random.SeedSequence(0), log_out_of_range=True)
    radios = [ch.attach(i, simpy.Store(env)) for i in range(4)]
    radios[0].send("beacon", b"b")
    env.run(until=1)
    rows = [(r.receiver, r.reason) for r in ch.records]
    assert rows == [(1, OUT_OF_RANGE), (2, ""), (3, OUT_OF_RANGE)]
    assert ch.dropped == ch.out_of_range == 2


def test_the_log_switch_changes_only_the_log():
    a = run(**{"metrics.log_out_of_range": True})
    b = run()
    keep = {k: v for k, v in a.summary.items() if k != "wall_time"}
    assert keep == {k: v for k, v in b.summary.items() if k != "wall_time"}
    ma, mb = ds.messages_frame(a), ds.messages_frame(b)
    assert (ma.reason == OUT_OF_RANGE).sum() == a.summary["messages_out_of_range"] > 0
    # every kind but map deltas is a broadcast (beacons, boundary points, shapes)
    far_broadcasts = ((ma.reason == OUT_OF_RANGE) & (ma.kind != "map")).sum()
    assert far_broadcasts > 0 and len(mb) == len(ma) - far_broadcasts
    assert (mb[mb.reason == OUT_OF_RANGE].kind != "beacon").all()  # addressed: still logged


def test_degraded_radio_in_a_run():
    bw, lat = 10_000.0, 0.05
    r = run(**{"radio.loss": 0.5, "radio.bandwidth": bw, "radio.latency": lat})
    m = ds.messages_frame(r)
    d = m[m.outcome == DELIVERED]
    assert (d.latency >= d["size"] * 8 / bw + lat - 1e-6).all()
    inrange = m[m.reason.isin(["", LOST])]
    share = (inrange.reason == LOST).mean()
    assert abs(share - 0.5) < 4 * math.sqrt(0.25 / len(inrange))


def test_map_messages_are_sized_by_their_content():
    r = run()
    m = ds.messages_frame(r)
    maps = m[m.kind == "map"].drop_duplicates(["sender", "seq"])
    beacons = m[m.kind == "beacon"].drop_duplicates(["sender", "seq"])
    assert beacons["size"].nunique() == 1  # 16-byte header + 24-byte payload
    assert beacons["size"].iloc[0] == 40
    assert maps["size"].nunique() > 5  # deltas vary with what is new
    full = run(**{"comm.map_policy": "full"})
    fm = ds.messages_frame(full)
    full_maps = fm[fm.kind == "map"].drop_duplicates(["sender", "seq"])
    assert full_maps["size"].mean() > maps["size"].mean()


def test_every_receiver_is_accounted_for():
    r = run(**{"radio.loss": 0.2, "radio.range": 30.0, "metrics.log_out_of_range": True})
    m = ds.messages_frame(r)
    assert len(m) == r.summary["messages_delivered"] + r.summary["messages_dropped"]
    per_msg = m.groupby(["kind", "sender", "seq"]).size()
    assert set(per_msg[per_msg.index.get_level_values("kind") == "beacon"]) == {2}


@pytest.mark.parametrize("loss", [0.0, 0.3, 1.0])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_in_range_index_delivers_what_the_arrays_deliver(loss, seed):
    """A large team's broadcasts through the index: the same log, counts and inboxes."""
    rng = np.random.default_rng(seed)
    n = 150
    start = rng.uniform(-150, 150, (n, 2))
    runs = []
    for indexed in (False, True):
        p = start.copy()
        env = simpy.Environment()
        ch = Channel(env, RadioConfig(range=40.0, loss=loss), p, np.random.SeedSequence(seed),
                     near_index=indexed)  # fmt: skip
        inboxes = [simpy.Store(env) for _ in range(n)]
        radios = [ch.attach(i, box) for i, box in enumerate(inboxes)]
        for step in range(3):  # send, move, send again: the index follows the positions
            for i in range(0, n, 7):
                radios[i].send("beacon", b"b")
                radios[i].send("map", b"m", dest=(i + 1) % n)
            env.run(until=env.now + 1)
            p += 15.0 * (step + 1) * np.cos(np.arange(n))[:, None]
            ch.moved()
        counts = (ch.delivered, ch.dropped, ch.out_of_range)
        runs.append((ch.records, counts, [len(b.items) for b in inboxes]))
    assert runs[0] == runs[1]
    delivered, _, out_of_range = runs[0][1]
    assert out_of_range > 0 and (delivered > 0) == (loss < 1.0)
