"""Exploration that always finishes (docs/design.md): the mechanisms, then generated scenes.

The scenes come from ``experiments/scenes.py``: a few small seeds of each
family drawn fresh, not hand-picked fixtures. The 20-agent families are
measured by ``experiments/identification.py``, not here (a minute per run).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import des_swarm as ds
from des_swarm.clock import ticks
from des_swarm.comm.messages import (
    BEACON,
    BOUNDARY,
    Message,
    decode_boundary,
    encode_beacon,
    encode_boundary,
)
from des_swarm.config import from_dict
from des_swarm.model.infomap import IDENTIFIED, OCCUPIED, UNIDENTIFIED

sys.path.insert(0, str(Path(__file__).parents[1] / "experiments"))
sys.path.insert(0, str(Path(__file__).parent))
import scenes  # noqa: E402
from test_agent import lone_agent  # noqa: E402

SQUARE = np.array(
    [[20 + t, 20] for t in np.arange(0, 20, 0.2)]
    + [[40, 20 + t] for t in np.arange(0, 20, 0.2)]
    + [[40 - t, 40] for t in np.arange(0, 20, 0.2)]
    + [[20, 40 - t] for t in np.arange(0, 20, 0.2)]
)


def _deliver(agent, env, channel, points, sender=1):
    for payload in encode_boundary(0, points, float("inf")):
        channel.inboxes[0].put(Message(BOUNDARY, sender, 0, payload, len(payload), env.now))


def test_received_boundary_points_fill_the_hull_and_are_sent_on_once():
    # 'broadcast' relays to whoever is in range; 'delta' only to neighbours heard (none here).
    agent, env, _, channel = lone_agent(**{"recognition.boundary_policy": "broadcast"})
    env.run(until=ticks(0.05))
    _deliver(agent, env, channel, SQUARE)
    env.run(until=env.now + ticks(2.0))
    grid = agent.world.grid
    inside = ((grid.xc[None, :] > 20) & (grid.xc[None, :] < 40) & (grid.yc[:, None] > 20)) & (
        grid.yc[:, None] < 40
    )
    assert (agent.map.m[inside] == OCCUPIED).all()
    assert not agent.filled[~inside].any()
    sent = [p for _, kind, p, _ in channel.radios[0].sent if kind == BOUNDARY]
    stored = len(agent.boundary.points(0))  # one point per 0.25 m lattice cell
    assert 0.7 * len(SQUARE) < stored <= len(SQUARE)
    assert sum(len(decode_boundary(p)[1]) for p in sent) == stored  # relayed once
    _deliver(agent, env, channel, SQUARE, sender=2)  # heard again: nothing new to send
    env.run(until=env.now + ticks(2.0))
    assert len([1 for _, kind, _, _ in channel.radios[0].sent if kind == BOUNDARY]) == len(sent)


def test_catch_up_sends_a_neighbour_back_from_a_silence_only_what_it_missed():
    """'catch_up': one broadcast for those in contact; a unicast on first contact and on return.

    Half A of a square arrives (from peer 2) at once and is broadcast at 1 s;
    peer 1 beacons from 1.5 to 3 s and from 6 s on; half B (from peer 3)
    arrives at 4 s, while 1 is silent, and is broadcast at 5 s. 1 gets one
    unicast at its first contact, of exactly A, and one on its return, of
    exactly B; A and B are each broadcast once. 'delta' would send 1 nothing
    of A as a broadcast, 'broadcast' never A or B to 1.
    """
    agent, env, _, channel = lone_agent(**{"recognition.boundary_policy": "catch_up"})
    half_a, half_b = SQUARE[: len(SQUARE) // 2], SQUARE[len(SQUARE) // 2 :]

    def peer_1():
        for t in [*np.arange(1.55, 3.0, 0.1), *np.arange(6.05, 8.0, 0.1)]:
            yield env.timeout(max(ticks(t) - env.now, 0))
            beacon = encode_beacon(t, np.zeros(2), np.zeros(2))
            channel.inboxes[0].put(Message(BEACON, 1, 0, beacon, len(beacon), env.now))

    env.process(peer_1())
    env.run(until=ticks(0.05))
    _deliver(agent, env, channel, half_a, sender=2)
    env.run(until=ticks(4.05))
    _deliver(agent, env, channel, half_b, sender=3)
    env.run(until=ticks(8.0))
    spacing = agent.cfg.recognition.boundary_spacing

    def lattice(points):
        return {(int(np.floor(x / spacing)), int(np.floor(y / spacing))) for x, y in points}

    def carried(payloads):
        return [key for p in payloads for key in lattice(decode_boundary(p)[1])]

    sent = [(t, p, dest) for t, kind, p, dest in channel.radios[0].sent if kind == BOUNDARY]
    to_1 = sorted({t for t, _, dest in sent if dest == 1})
    assert [round(t / ticks(1.0)) for t in to_1] == [2, 7]
    first, back = ([p for t, p, d in sent if d == 1 and t == when] for when in to_1)
    assert set(carried(first)) == lattice(half_a)
    assert set(carried(back)) == lattice(half_b) - lattice(half_a)  # the corner came with A
    broadcast = carried(p for _, p, d in sent if d is None)
    assert sorted(broadcast) == sorted(lattice(SQUARE))  # each point broadcast once


def test_without_the_switches_received_points_fill_nothing():
    agent, env, _, channel = lone_agent(
        **{"recognition.hull_fill": False, "recognition.arc_fit": False}
    )
    env.run(until=ticks(0.05))
    _deliver(agent, env, channel, SQUARE)
    env.run(until=env.now + ticks(2.0))
    assert not agent.filled.any()


def test_an_agent_that_cannot_move_sets_its_target_aside_and_moves_on():
    # No physics runs here, so the agent never moves: the stuck detector fires.
    agent, env, _, _ = lone_agent(**{"recalc.stuck_window": 5.0, "recalc.progress_timeout": 0})
    env.run(until=ticks(5.2))
    reasons = [r.reason for r in agent.targets]
    assert reasons[0] == "start" and "stuck" in reasons
    first = np.array([agent.targets[0].x, agent.targets[0].y])
    stuck = next(r for r in agent.targets if r.reason == "stuck")
    radius = agent.cfg.recalc.too_close_factor * agent.cfg.sensing.r_s
    assert np.hypot(stuck.x - first[0], stuck.y - first[1]) >= radius
    assert len(agent.aside) == 1


def test_a_target_not_approached_is_set_aside_as_unreachable():
    agent, env, _, _ = lone_agent(**{"recalc.stuck_window": 0, "recalc.progress_timeout": 3.0})
    env.run(until=ticks(3.2))
    assert [r.reason for r in agent.targets][-1] == "unreachable"
    off, env2, _, _ = lone_agent(**{"recalc.stuck_window": 0, "recalc.progress_timeout": 0})
    env2.run(until=ticks(20.0))
    assert all(r.reason not in ("unreachable", "stuck") for r in off.targets)


def test_with_open_first_an_agent_explores_the_open_area_before_closed_off_insides():
    """A traced ring round unknown deep insides, one unknown patch far off: which is the target."""
    chosen = {}
    for on in (False, True):
        agent, env, _, _ = lone_agent(**{"targeting.open_first": on})
        env.run(until=ticks(0.05))
        g = agent.world.grid
        xx, yy = np.meshgrid(g.xc, g.yc)
        box = np.maximum(np.abs(xx), np.abs(yy))
        agent.map.m[:] = IDENTIFIED
        agent.map.m[(box > 15) & (box < 17)] = OCCUPIED
        agent.map.m[box < 9] = UNIDENTIFIED  # deeper than r_s from every reachable cell
        agent.map.m[(xx > 40) & (yy > 40)] = UNIDENTIFIED
        agent._choose("start", {})
        chosen[on] = agent.target.copy()
    assert max(abs(chosen[False])) < 9  # the paper's eq. 16: the nearest unknown, inside
    assert (chosen[True] > 40).all()  # the far patch the agent can sense
    agent.map.m[(xx > 40) & (yy > 40)] = IDENTIFIED
    agent._choose("start", {})
    assert max(abs(agent.target)) < 9  # only closed-off cells left: they come last, not never


@pytest.mark.parametrize("family", ["convex", "crowded", "near_walls", "large_random"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_generated_scenes_obey_their_family(family, seed):
    data = scenes.scene(family, seed)
    cfg = from_dict(data)
    obs = data["world"]["obstacles"]
    half = cfg.world.x_range[1]
    gaps = [scenes._gap(a, b) for i, a in enumerate(obs) for b in obs[i + 1 :]]
    if family in ("convex", "large_random"):
        assert min(gaps) >= 12.0 and min(scenes._wall_gap(o, half) for o in obs) >= 12.0
    if family == "crowded":
        assert len(obs) >= 2 and min(gaps) < 2 * cfg.control.d_o
    if family == "near_walls":
        near = [o for o in obs if scenes._wall_gap(o, half) < 2 * cfg.control.d_o]
        assert len(near) >= 2 and all(o["kind"] == "circle" for o in near)
    assert scenes.sensable(data)
    assert scenes.scene(family, seed) == data  # one scene per seed


@pytest.mark.parametrize(
    ("family", "seed"),
    [
        ("convex", 0),
        ("convex", 1),
        ("crowded", 0),
        ("crowded", 1),  # froze at rest while rounding until the stall fix
        ("near_walls", 0),
    ],
)
def test_generated_scenes_finish_with_no_false_cell(family, seed):
    cfg = from_dict(scenes.scene(family, seed)).replace({"sim.t_max": 400.0})
    s = ds.run(cfg, seed=seed).summary
    assert s["fill_false_cells"] == 0
    assert s["completed"] and s["coverage"] == 1.0
