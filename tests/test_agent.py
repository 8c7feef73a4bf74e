"""One Agent on its own: its processes against a fake radio, no Simulation around it."""

from __future__ import annotations

import numpy as np
import simpy

import des_swarm as ds
from des_swarm.clock import ticks
from des_swarm.comm.messages import (
    BEACON,
    MAP,
    Message,
    decode_beacon,
    decode_map,
    encode_beacon,
    encode_map,
)
from des_swarm.model.infomap import IDENTIFIED, UNIDENTIFIED
from des_swarm.model.sensing import Sensors
from des_swarm.model.world import World
from des_swarm.sim.agent import Agent
from des_swarm.sim.comm_metrics import TeamKnowledge
from des_swarm.sim.state import TeamState


class FakeRadio:
    """Records what the agent hands to its radio; delivers nothing."""

    max_payload = float("inf")

    def __init__(self, env: simpy.Environment):
        self.env = env
        self.sent: list[tuple[int, str, bytes, int | None]] = []

    def send(self, kind, payload, dest=None, part=0, parts=1):
        self.sent.append((self.env.now, kind, payload, dest))


class FakeChannel:
    """Hands out one FakeRadio per agent and keeps the inboxes, as Channel.attach does."""

    def __init__(self, env: simpy.Environment):
        self.env = env
        self.radios: dict[int, FakeRadio] = {}
        self.inboxes: dict[int, simpy.Store] = {}

    def attach(self, owner: int, inbox: simpy.Store) -> FakeRadio:
        self.inboxes[owner] = inbox
        self.radios[owner] = FakeRadio(self.env)
        return self.radios[owner]


def lone_agent(start=(0.0, -40.0), **overrides):
    """Agent 0 of a one-agent team at ``start`` in the paper's area, no obstacles."""
    cfg = ds.load(overrides={"world.obstacles": [], **overrides})
    env = simpy.Environment()
    world = World(cfg.world)
    state = TeamState(np.array([start]))
    sensors = Sensors(world, state.p, state.v, cfg.sensing.r_s)
    channel = FakeChannel(env)
    agent = Agent(env, 0, cfg, world, sensors, state, channel, TeamKnowledge(world.grid.shape))
    return agent, env, state, channel


def test_first_sensing_identifies_the_disc_and_chooses_a_target():
    agent, env, state, _ = lone_agent()
    env.run(until=ticks(0.05))
    r_s = agent.cfg.sensing.r_s
    grid = agent.world.grid
    d = np.hypot(grid.xc[None, :] - state.p[0, 0], grid.yc[:, None] - state.p[0, 1])
    assert (agent.map.m[d < r_s - grid.cell] == IDENTIFIED).all()
    assert (agent.map.m[d > r_s + grid.cell] == UNIDENTIFIED).all()
    assert agent.target is not None and agent.targets[0].reason == "start"


def test_controller_writes_only_its_own_row_of_the_reference():
    agent, env, state, _ = lone_agent()
    env.run(until=ticks(0.1))
    np.testing.assert_array_equal(state.ref[0], agent.target)
    assert not state.tangential[0]


def test_beacons_go_out_every_beacon_period_with_position_and_target():
    agent, env, state, channel = lone_agent()
    period = agent.cfg.comm.beacon_period
    env.run(until=ticks(3 * period) + 1)
    beacons = [(t, p) for t, kind, p, _ in channel.radios[0].sent if kind == BEACON]
    assert [t for t, _ in beacons] == [ticks(k * period) for k in range(4)]
    t, p, target = decode_beacon(beacons[0][1])
    assert t == 0.0
    np.testing.assert_allclose(p, (0.0, -40.0))
    assert target.shape == (2,)


def test_a_delivered_map_is_joined_into_the_agents_map():
    agent, env, _, channel = lone_agent()
    env.run(until=ticks(0.05))
    region = np.zeros((3, agent.map.m.shape[1]), dtype=np.int8)
    region[:, :5] = IDENTIFIED
    rows0 = 90  # far from the agent's own disc
    payload = encode_map(region, rows0)
    assert (agent.map.m[rows0 : rows0 + 3, :5] == UNIDENTIFIED).all()
    channel.inboxes[0].put(Message(MAP, 1, 0, payload, len(payload), env.now, dest=0))
    env.run(until=env.now + 1)
    assert (agent.map.m[rows0 : rows0 + 3, :5] == IDENTIFIED).all()
    assert 1 in agent._heard


def test_map_exchange_sends_a_heard_peer_what_it_lacks_and_not_what_it_sent():
    agent, env, _, channel = lone_agent()
    env.run(until=ticks(0.05))
    payload = encode_beacon(0.0, np.array([0.0, -30.0]), np.array([0.0, 0.0]))
    channel.inboxes[0].put(Message(BEACON, 1, 0, payload, len(payload), env.now))
    env.run(until=env.now + ticks(2 * agent.cfg.comm.map_period) + 1)
    maps = [(p, dest) for _, kind, p, dest in channel.radios[0].sent if kind == MAP]
    assert maps and all(dest == 1 for _, dest in maps)
    rows, cols, region = decode_map(maps[0][0])
    assert region[:, 0].any() and region[:, -1].any()  # the window: the disc's columns only
    sent = np.zeros_like(agent.map.m)
    sent[rows, cols] = region
    grid = agent.world.grid
    d = np.hypot(grid.xc[None, :] - 0.0, grid.yc[:, None] + 40.0)
    assert (sent[d < agent.cfg.sensing.r_s - grid.cell] != 0).all()  # the whole first disc
    assert (sent[sent != 0] == agent.map.m[sent != 0]).all()
