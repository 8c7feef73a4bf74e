"""The radio: transmitters with queues, a channel with range, bandwidth, delay and loss.

A message's life, in SimPy terms:

1. :meth:`Radio.send` puts it in the sender's transmit queue, a
   ``simpy.Store``; if ``radio.queue_capacity`` messages already wait for the
   air, it is dropped instead (reason ``queue``): a radio drops, it never
   blocks its agent. A radio that is off (a blackout, a failed radio, see
   :mod:`des_swarm.comm.faults`) drops it at once (``blackout``, ``radio_failed``).
2. The radio's transmitter process takes messages one at a time (FIFO) and
   holds the air for ``size * 8 / bandwidth`` seconds: queueing behind
   earlier messages is the wait in the store. With ``radio.medium =
   "shared"`` it first waits for the air (:meth:`Channel.acquire`, carrier
   sense). A transmission during which the sender's radio is off at any
   moment is dropped.
3. After ``latency`` more seconds the channel delivers it, in the RADIO phase
   of that instant (:mod:`des_swarm.clock`): each addressed receiver whose
   radio is on, that is within ``radio.range`` of the sender *at delivery
   time*, in line of sight (``radio.line_of_sight``) and not hit by the link
   model gets it in its inbox (another ``simpy.Store``); the others are
   dropped, with the first reason that applies in the order ``blackout`` /
   ``radio_failed``, ``out_of_range``, ``blocked``, ``lost``.

**Delivery at scale.** A broadcast is delivered with array operations over
all addressed receivers at once (distances, radio states, the link model's
draws through ``lost_many``); Python touches only the receivers within
range. Those out of range are counted (``dropped``, ``out_of_range``) but,
unless ``metrics.log_out_of_range``, get no row in the message log: the log
keeps its meaning (one row per message and receiver, with its outcome) for
every reception that could have happened, and a broadcast no longer costs
a record per agent of the team. A message addressed to one receiver is
always logged. The link model still draws for every addressed receiver, so
the loss streams are those of the per-receiver loop. In a team of more than
``NEAR_INDEX_MIN`` agents a broadcast reads only the agents that may be in
its sender's range: the channel keeps the pairs a k-d tree finds within
``radio.range``, built once for each set of positions (the simulation calls
:meth:`Channel.moved` after every physics step), so a round of beacons costs
the pairs in range rather than n^2; with the Bernoulli link the verdicts are
drawn as for every receiver (``lost_among``), and none are drawn when the
loss is 0 or 1. Faults and the other link models take the array path.

**No radio.** With ``radio.enabled = false`` or ``radio.range = 0`` the agents
carry no radio: :meth:`Radio.send` does nothing and nothing is counted
(``messages_sent`` is 0).

With ``bandwidth = inf`` and ``latency = 0`` a message sent at t arrives at t:
the paper's instantaneous exchange within r_c.

**Shared medium.** With ``"per_agent"`` every transmitter has its own
channel. With ``"shared"`` the channel arbitrates the air by perfect carrier
sense: a transmitter may start only while no other radio within
``radio.range`` of it is transmitting, and then holds the air for every
radio in its range. The channel keeps the set of radios on the air and a
FIFO of radios waiting; :meth:`Channel.acquire` grants at once if the
neighbourhood is quiet, and each :meth:`Channel.release` re-examines the
waiters in request order and grants every one whose neighbourhood is now
quiet (marking it on the air at once, so two grants in one instant cannot
overlap). A radio that has just finished re-queues behind the waiters, so
neighbours with backlogs take turns and share the bit rate. Hidden-terminal
collisions are not modelled (sensing is perfect), obstacles do not hide a
carrier, and arbitration uses the positions at the instant of the request
or release. With infinite bandwidth a transmission takes no time and never
waits.

Extension point: a :class:`LinkModel` decides loss per (sender, receiver,
message); the models live in :mod:`des_swarm.comm.links`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np
import simpy

from ..clock import RADIO, PhasedTimeout, seconds, ticks
from ..config import RadioConfig
from .links import Bernoulli, make_link
from .messages import Message

if TYPE_CHECKING:
    from ..model.world import World
    from .faults import Faults

DELIVERED = "delivered"
DROPPED = "dropped"
OUT_OF_RANGE = "out_of_range"
LOST = "lost"
QUEUE = "queue"
BLOCKED = "blocked"
BLACKOUT = "blackout"
RADIO_FAILED = "radio_failed"

__all__ = [
    "BLACKOUT",
    "BLOCKED",
    "DELIVERED",
    "DROPPED",
    "LOST",
    "OUT_OF_RANGE",
    "QUEUE",
    "RADIO_FAILED",
    "Bernoulli",
    "Channel",
    "LinkModel",
    "MessageRecord",
    "Radio",
    "link_pairs",
]


@dataclass(frozen=True, slots=True)
class MessageRecord:
    """One row of messages.csv: what became of a message (or packet) at one receiver.

    ``part`` / ``parts``: a map message split at ``radio.mtu`` travels as
    ``parts`` packets, each a message of its own (own ``seq``); 0 / 1 otherwise.
    """

    t_sent: float
    t_end: float
    sender: int
    receiver: int
    kind: str
    seq: int
    size: int
    outcome: str
    reason: str
    latency: float
    part: int = 0
    parts: int = 1


class LinkModel(Protocol):
    """Decides whether a receiver loses a message.

    Required method: ``lost(distance, message, receiver) -> bool``, once per
    addressed receiver of every delivered message. It may keep state (bursty
    models keep one per receiver) and must draw randomness only from the
    generator it was built with. Optional: ``lost_many(distances, message,
    receivers) -> bool array``, the same for many receivers at once, in order
    (the channel falls back to calling ``lost`` for each).
    """

    def lost(self, distance: float, message: Message, receiver: int) -> bool:
        """Whether this reception is lost."""
        ...


_TRIU: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # all pairs of small teams, by n


def link_pairs(
    p: np.ndarray,
    r_c: float,
    up: np.ndarray | None = None,
    world: World | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Pairs (i, j), i < j, that can hear each other: the communication graph's edges.

    Both radios on (``up``, default all), closer than ``r_c`` (strictly) and,
    given ``world``, no obstacle on the segment between them: the tests
    :meth:`Channel.deliver` applies, without the link model's random loss.
    Large teams go through a k-d tree (``scipy.spatial.cKDTree``), so the cost
    grows with the pairs in range, not with n^2. Pairs are sorted by (i, j).
    """
    n = len(p)
    empty = np.zeros(0, dtype=np.intp)
    if n < 2 or r_c <= 0:
        return empty, empty
    if n <= 64:
        i, j = _TRIU.get(n) or _TRIU.setdefault(n, np.triu_indices(n, 1))
    else:
        from scipy.spatial import cKDTree  # only teams this large pay for the import

        pairs = cKDTree(p).query_pairs(r_c, output_type="ndarray")
        if len(pairs) == 0:
            return empty, empty
        pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
        i, j = pairs[:, 0].astype(np.intp), pairs[:, 1].astype(np.intp)
    d = p[j] - p[i]
    ok = (d * d).sum(axis=1) < r_c * r_c
    if up is not None:
        ok &= up[i] & up[j]
    if world is not None and ok.any():
        ok[ok] &= ~world.segments_blocked(p[i[ok]], p[j[ok]])
    return i[ok], j[ok]


_FIRST = np.array([0])
_NONE = np.array([], dtype=np.intp)

NEAR_INDEX_MIN = 64
"""Teams larger than this deliver broadcasts through the in-range index (``near_index``)."""


class Channel:
    """The medium: knows where the radios are, delivers what they send, arbitrates the air.

    Args:
        env: The environment.
        cfg: Radio settings.
        positions: The team's position array (n, 2), updated in place by the physics.
        seed: Seed sequence from which each transmitter's loss stream is spawned.
        log: Whether to keep a :class:`MessageRecord` per reception.
        world: Obstacle geometry, needed for ``radio.line_of_sight``.
        faults: The schedule of blackouts and failures (default: none).
        log_out_of_range: Also log a broadcast's out-of-range receivers, one row each.
        near_index: Deliver broadcasts through an index of who may be in range of
            whom (teams of more than ``NEAR_INDEX_MIN``); the owner of ``positions``
            then calls :meth:`moved` after every change of them.
    """

    def __init__(
        self,
        env: simpy.Environment,
        cfg: RadioConfig,
        positions: np.ndarray,
        seed: np.random.SeedSequence,
        log: bool = True,
        world: World | None = None,
        faults: Faults | None = None,
        log_out_of_range: bool = False,
        near_index: bool = False,
    ):
        if cfg.line_of_sight and world is None:
            raise ValueError("radio.line_of_sight needs the world's obstacles: pass world=")
        self.env = env
        self.cfg = cfg
        self.positions = positions
        self.log_enabled = log
        self.log_out_of_range = log and log_out_of_range
        self.enabled = cfg.enabled and cfg.range > 0
        """Whether the agents carry radios at all (``radio.enabled`` and ``range > 0``)."""
        self.records: list[MessageRecord] = []
        self.radios: list[Radio] = []
        self._seed = seed
        self.sent = 0
        self.bytes_sent = 0
        self.delivered = 0
        self.dropped = 0
        self.out_of_range = 0
        """Receptions dropped because the receiver was out of range (part of ``dropped``)."""
        self._range2 = cfg.range * cfg.range
        self.world = world if cfg.line_of_sight else None
        self.faults = faults if faults is not None and faults.affects_radios else None
        n = len(positions)
        self.heard = np.full((n, n), -np.inf)
        """``heard[i, j]``: time (s) agent i last received a message from j (-inf: never)."""
        self._heard_pairs = 0  # finite entries of heard
        self._heard_sum = 0.0  # and their sum
        self.shared = cfg.medium == "shared"
        self._on_air: set[int] = set()
        self._waiting: list[tuple[int, simpy.Event]] = []
        everyone = np.arange(n)
        self._others = [np.delete(everyone, i) for i in range(n)] if n <= 2048 else None
        # Who may be in range of whom, built once per set of positions (moved() drops it):
        # a broadcast then reads only its sender's candidates (see the module notes).
        self._indexed = near_index and n > NEAR_INDEX_MIN and math.isfinite(cfg.range)
        self._near: tuple[np.ndarray, np.ndarray] | None = None

    def attach(self, owner: int, inbox: simpy.Store) -> Radio:
        """Give agent ``owner`` a radio whose receptions go to ``inbox``."""
        rng = np.random.default_rng(self._seed.spawn(1)[0])
        radio = Radio(self, owner, inbox, make_link(self.cfg, rng))
        self.radios.append(radio)
        return radio

    def receivers(self, msg: Message) -> np.ndarray:
        """Addressed receivers of ``msg``, ascending."""
        if msg.dest is not None:
            return np.array([msg.dest])
        if self._others is not None:
            return self._others[msg.sender]
        return np.delete(np.arange(len(self.positions)), msg.sender)

    def radio_state(self, i: int, now: int) -> str:
        """``""`` if agent i's radio works at tick ``now``, else why not (a drop reason)."""
        return self.faults.radio_state(i, now) if self.faults is not None else ""

    def cut(self, i: int, t0: int, t1: int) -> str:
        """``""`` if radio i stayed on through ticks ``[t0, t1)``, else why it did not."""
        return self.faults.cut(i, t0, t1) if self.faults is not None else ""

    def blocked(self, src: int, rxs: Sequence[int] | np.ndarray) -> np.ndarray:
        """Line of sight: whether an obstacle lies between ``src`` and each of ``rxs``."""
        p = self.positions
        if self.world is None or len(rxs) == 0:
            return np.zeros(len(rxs), dtype=bool)
        return self.world.segments_blocked(np.broadcast_to(p[src], (len(rxs), 2)), p[rxs])

    def link_pairs(self) -> tuple[np.ndarray, np.ndarray]:
        """Who can hear whom now, as pairs (i, j), i < j (:func:`link_pairs`)."""
        up = self.faults.radios_up(self.env.now) if self.faults is not None else None
        r_c = self.cfg.range if self.enabled else 0.0
        return link_pairs(self.positions, r_c, up, self.world)

    def links(self) -> np.ndarray:
        """Who can hear whom now: (n, n) bool, symmetric, False on the diagonal.

        Both radios on, closer than ``radio.range`` and, with
        ``radio.line_of_sight``, no obstacle in between: the same tests
        :meth:`deliver` applies, without the link model's random loss.
        """
        n = len(self.positions)
        adj = np.zeros((n, n), dtype=bool)
        i, j = self.link_pairs()
        adj[i, j] = adj[j, i] = True
        return adj

    def info_age(self, now: float) -> tuple[float, float]:
        """Age of information now (s): (mean over pairs heard from, share of pairs heard from).

        As :func:`des_swarm.sim.comm_metrics.info_age` of :attr:`heard`, from the
        running count and sum of its finite entries (equal up to rounding).
        """
        n = len(self.positions)
        if n < 2:
            return math.nan, math.nan
        k = self._heard_pairs
        return (now - self._heard_sum / k if k else math.nan), k / (n * (n - 1))

    def deliver(self, msg: Message, link: LinkModel) -> None:
        """Hand ``msg`` to every addressed receiver that can hear it and does not lose it.

        Array operations over all addressed receivers; a Python step per receiver
        only for those in range or with their radio off (see the module notes).
        """
        if self.faults is None and hasattr(link, "lost_among"):
            if msg.dest is not None:
                self._deliver_one(msg, link)
                return
            if self._indexed and not self.log_out_of_range:
                self._deliver_near(msg, link, self._in_reach(msg.sender))
                return
        now = self.env.now
        p = self.positions
        rxs = self.receivers(msg)
        src = p[msg.sender]
        dx = p[rxs, 0] - src[0]
        dy = p[rxs, 1] - src[1]
        d2 = dx * dx + dy * dy
        lost = _lost_many(link, np.sqrt(d2), msg, rxs)  # every receiver draws: fixed streams
        near = d2 < self._range2
        off = ~self.faults.radios_up(now)[rxs] if self.faults is not None else None
        far = ~near if off is None else ~near & ~off
        n_far = int(np.count_nonzero(far))
        self.out_of_range += n_far
        if n_far and not (self.log_out_of_range or msg.dest is not None):
            self.dropped += n_far  # counted, not logged
            visit = np.flatnonzero(~far)
        else:
            visit = np.arange(len(rxs))
        if len(visit) == 0:
            return
        blocked = None
        if self.world is not None:
            blocked = np.zeros(len(rxs), dtype=bool)
            inside = near if off is None else near & ~off
            blocked[inside] = self.blocked(msg.sender, rxs[inside])
        t = seconds(now)
        for k in visit.tolist():  # in receiver order, as the log always was
            rx = int(rxs[k])
            if off is not None and off[k]:
                self.drop(msg, rx, self.faults.radio_state(rx, now), now)
            elif far[k]:
                self.drop(msg, rx, OUT_OF_RANGE, now)
            else:
                self._reach(msg, rx, blocked is not None and blocked[k], lost[k], t, now)

    def _deliver_near(self, msg: Message, link: LinkModel, cand: np.ndarray) -> None:
        """:meth:`deliver` of a broadcast with no faults, given who may be in range.

        ``cand``: the agents that may be within range of the sender, ascending
        (:meth:`_in_reach`); every other addressed receiver is out of range. The
        same tests and verdicts as :meth:`deliver`'s arrays, on the candidates
        only: the link model's ``lost_among`` draws as its ``lost_many`` would for
        all n - 1 receivers, so the loss streams are the same.
        """
        now = self.env.now
        p = self.positions
        src = p[msg.sender]
        dx = p[cand, 0] - src[0]
        dy = p[cand, 1] - src[1]
        near = dx * dx + dy * dy < self._range2
        count = len(p) - 1
        # The ranks of the receivers in range among all addressed (the sender left out).
        rxs = cand[near]
        lost = link.lost_among(count, rxs - (rxs > msg.sender))
        n_far = count - len(rxs)
        self.out_of_range += n_far
        self.dropped += n_far  # counted, not logged
        if len(rxs) == 0:
            return
        blocked = self.blocked(msg.sender, rxs) if self.world is not None else None
        t = seconds(now)
        for k, rx in enumerate(rxs.tolist()):
            self._reach(msg, rx, blocked is not None and blocked[k], lost[k], t, now)

    def _deliver_one(self, msg: Message, link: LinkModel) -> None:
        """:meth:`deliver` of a message to one receiver, with no faults, in scalars."""
        now = self.env.now
        p = self.positions
        rx = msg.dest
        dx = p[rx, 0] - p[msg.sender, 0]
        dy = p[rx, 1] - p[msg.sender, 1]
        near = dx * dx + dy * dy < self._range2
        lost = link.lost_among(1, _FIRST if near else _NONE)
        if not near:
            self.out_of_range += 1
            self.drop(msg, rx, OUT_OF_RANGE, now)
            return
        blocked = self.world is not None and bool(self.blocked(msg.sender, [rx])[0])
        self._reach(msg, rx, blocked, lost[0], seconds(now), now)

    def _reach(self, msg: Message, rx: int, blocked: bool, lost: bool, t: float, now: int) -> None:
        """A receiver in range with its radio on: blocked, lost, or it gets ``msg``."""
        if blocked:
            self.drop(msg, rx, BLOCKED, now)
        elif lost:
            self.drop(msg, rx, LOST, now)
        else:
            self._hand(msg, rx, t, now)

    def _hand(self, msg: Message, rx: int, t: float, now: int) -> None:
        """``rx`` gets ``msg`` (at ``t`` s, tick ``now``): its inbox, the log and the counts."""
        self.delivered += 1
        old = self.heard[rx, msg.sender]
        if old == -math.inf:
            self._heard_pairs += 1
            self._heard_sum += t
        else:
            self._heard_sum += t - old
        self.heard[rx, msg.sender] = t
        self._log(msg, rx, DELIVERED, "", now)
        self.radios[rx].inbox.put(msg)

    def moved(self) -> None:
        """The positions changed: the index of who may be in range of whom is stale."""
        self._near = None

    def _in_reach(self, i: int) -> np.ndarray:
        """Agents that may be within ``radio.range`` of ``i`` now, ascending (not ``i``).

        A superset of those in range: the pairs a k-d tree finds within the range
        widened by a relative 1e-9 (``scipy.spatial.cKDTree.query_pairs``), so
        rounding in the tree never hides a receiver; :meth:`_deliver_near` applies
        the exact test. Built once for each set of positions.
        """
        if self._near is None:
            from scipy.spatial import cKDTree

            n = len(self.positions)
            reach = self.cfg.range * (1 + 1e-9)
            pairs = cKDTree(self.positions).query_pairs(reach, output_type="ndarray")
            a = np.concatenate((pairs[:, 0], pairs[:, 1]))
            b = np.concatenate((pairs[:, 1], pairs[:, 0]))
            order = np.lexsort((b, a))
            self._near = (np.searchsorted(a[order], np.arange(n + 1)), b[order].astype(np.intp))
        starts, near = self._near
        return near[starts[i] : starts[i + 1]]

    def drop(self, msg: Message, rx: int, reason: str, now: int) -> None:
        """Record that ``rx`` did not get ``msg``."""
        self.dropped += 1
        self._log(msg, rx, DROPPED, reason, now)

    def drop_all(self, msg: Message, reason: str) -> None:
        """Record that no addressed receiver got ``msg`` (dropped at the transmitter)."""
        rxs = self.receivers(msg)
        if not self.log_enabled:
            self.dropped += len(rxs)
            return
        for rx in rxs.tolist():
            self.drop(msg, rx, reason, self.env.now)

    def _log(self, msg: Message, rx: int, outcome: str, reason: str, now: int) -> None:
        if self.log_enabled:
            self.records.append(
                MessageRecord(
                    seconds(msg.t_sent),
                    seconds(now),
                    msg.sender,
                    rx,
                    msg.kind,
                    msg.seq,
                    msg.size,
                    outcome,
                    reason,
                    seconds(now - msg.t_sent),
                    msg.part,
                    msg.parts,
                )
            )

    # -- the shared medium (carrier sense) ------------------------------------------------
    def acquire(self, owner: int) -> simpy.Event:
        """Event that succeeds when ``owner`` holds the air (``radio.medium = "shared"``)."""
        grant = self.env.event()
        self._waiting.append((owner, grant))
        self._grant()
        return grant

    def release(self, owner: int) -> None:
        """``owner`` leaves the air; waiting radios whose neighbourhood is quiet start."""
        self._on_air.discard(owner)
        self._grant()

    def _quiet(self, i: int) -> bool:
        if not self._on_air:
            return True
        busy = np.fromiter(self._on_air, dtype=np.intp, count=len(self._on_air))
        d = self.positions[busy] - self.positions[i]
        return not bool(((d * d).sum(axis=1) < self._range2).any())

    def _grant(self) -> None:
        still = []
        for owner, grant in self._waiting:
            if self._quiet(owner):
                self._on_air.add(owner)
                grant.succeed()
            else:
                still.append((owner, grant))
        self._waiting = still


class Radio:
    """One agent's transceiver: a FIFO transmit queue served by a transmitter process.

    With a finite bit rate each message holds the air for its size; the
    transmitter process takes them from the queue (a ``simpy.Store``) one after
    another. With an infinite bit rate a message takes no air time, so
    :meth:`send` puts it on the air at once, in the order sent: what the
    transmitter would do at the same instant, without its queue.
    """

    def __init__(self, channel: Channel, owner: int, inbox: simpy.Store, link: LinkModel):
        self.channel = channel
        self.env = channel.env
        self.owner = owner
        self.inbox = inbox
        self.link = link
        cfg = channel.cfg
        self.capacity = cfg.queue_capacity  # enforced in send(): a full queue drops, never blocks
        self.max_payload = cfg.mtu - cfg.header_bytes
        """Largest payload of one message (bytes; inf without an MTU)."""
        self.queue = simpy.Store(self.env)
        self._bits_per_tick = cfg.bandwidth / ticks(1.0)
        self._finite = math.isfinite(cfg.bandwidth)
        self._busy = False
        self._latency = ticks(cfg.latency)
        self._seq = 0
        if self._finite:  # with infinite bandwidth, send() puts each message on the air
            self.env.process(self.transmitter())

    @property
    def enabled(self) -> bool:
        """Whether there is a radio at all (``radio.enabled`` and ``radio.range > 0``)."""
        return self.channel.enabled

    def send(
        self, kind: str, payload: bytes, dest: int | None = None, part: int = 0, parts: int = 1
    ) -> Message | None:
        """Queue a message for transmission; returns it, or ``None`` if it was dropped.

        Without a radio (``radio.enabled = false`` or ``range = 0``) nothing is sent
        and nothing is counted.
        """
        ch = self.channel
        if not ch.enabled:
            return None
        msg = Message(
            kind,
            self.owner,
            self._seq,
            payload,
            ch.cfg.header_bytes + len(payload),
            self.env.now,
            dest,
            part,
            parts,
        )
        self._seq += 1
        ch.sent += 1
        off = ch.radio_state(self.owner, self.env.now)
        if off:
            ch.drop_all(msg, off)
            return None
        if not self._finite:  # no air time: on the air at once, nothing ever waits
            ch.bytes_sent += msg.size
            self._on_air(msg)
            return msg
        # Waiting: queued messages not yet on the air (an idle transmitter takes the
        # first at once).
        waiting = len(self.queue.items) - (0 if self._busy else min(1, len(self.queue.items)))
        if waiting >= self.capacity:
            ch.drop_all(msg, QUEUE)
            return None
        self.queue.put(msg)
        return msg

    def airtime(self, msg: Message) -> int:
        """Ticks the message holds the air: size * 8 / bandwidth (0 for infinite bandwidth)."""
        if not self._finite:
            return 0
        return math.ceil(msg.size * 8 / self._bits_per_tick)

    def transmitter(self):
        """SimPy process: transmit queued messages one after another."""
        ch = self.channel
        shared = ch.shared
        while True:
            self._busy = False
            msg = yield self.queue.get()
            self._busy = True
            air = self.airtime(msg)
            hold = shared and air > 0
            if hold:
                yield ch.acquire(self.owner)
            off = ch.radio_state(self.owner, self.env.now)
            if off:  # the radio went off while the message waited: it never reaches the air
                if hold:
                    ch.release(self.owner)
                ch.drop_all(msg, off)
                continue
            start = self.env.now
            if air:
                yield self.env.timeout(air)
                if hold:
                    ch.release(self.owner)
            ch.bytes_sent += msg.size
            off = ch.cut(self.owner, start, self.env.now) if air else ""
            if off:  # the radio was off at some point of the transmission: it is lost
                ch.drop_all(msg, off)
                continue
            self._on_air(msg)

    def _on_air(self, msg: Message) -> None:
        """The message was sent (whole, radio on): it arrives after the latency."""
        arrival = PhasedTimeout(self.env, self._latency, RADIO, msg)
        arrival.callbacks.append(self._arrive)

    def _arrive(self, event: simpy.events.Event) -> None:
        self.channel.deliver(event.value, self.link)


def _lost_many(link: LinkModel, distances: np.ndarray, msg: Message, rxs: np.ndarray) -> np.ndarray:
    """The link model's verdicts for many receivers, in order (its ``lost_many`` if it has one)."""
    many = getattr(link, "lost_many", None)
    if many is not None:
        return many(distances, msg, rxs)
    return np.array(
        [link.lost(float(d), msg, int(r)) for d, r in zip(distances, rxs, strict=True)], dtype=bool
    )
