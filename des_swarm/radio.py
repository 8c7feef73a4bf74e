"""The radio: transmitters with queues, a channel with range, bandwidth, delay and loss.

A message's life, in SimPy terms:

1. :meth:`Radio.send` puts it in the sender's transmit queue, a
   ``simpy.Store``; if ``radio.queue_capacity`` messages already wait for the
   air, it is dropped instead (reason ``queue``): a radio drops, it never
   blocks its agent.
2. The radio's transmitter process takes messages one at a time (FIFO) and
   holds the air for ``size * 8 / bandwidth`` seconds: queueing behind
   earlier messages is the wait in the store.
3. After ``latency`` more seconds the channel delivers it, in the RADIO phase
   of that instant (:mod:`des_swarm.clock`): each addressed receiver that is
   within ``radio.range`` of the sender *at delivery time* and is not hit by
   the loss model gets it in its inbox (another ``simpy.Store``); the others
   are logged as dropped (``out_of_range`` or ``lost``).

With ``bandwidth = inf`` and ``latency = 0`` a message sent at t arrives at t:
the paper's instantaneous exchange within r_c.

Extension point: a :class:`LinkModel` decides loss per (sender, receiver,
message); :class:`Bernoulli` is the paper-free default.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
import simpy

from .clock import RADIO, PhasedTimeout, seconds, ticks
from .config import RadioConfig
from .messages import Message

DELIVERED = "delivered"
DROPPED = "dropped"
OUT_OF_RANGE = "out_of_range"
LOST = "lost"
QUEUE = "queue"


@dataclass(frozen=True, slots=True)
class MessageRecord:
    """One row of messages.csv: what became of a message at one receiver."""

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


class LinkModel(Protocol):
    """Decides whether a receiver loses a message.

    Required method: ``lost(distance, message) -> bool``. It may keep state
    (bursty models) and must draw randomness only from the generator it was
    built with.
    """

    def lost(self, distance: float, message: Message) -> bool:
        """Whether this reception is lost."""
        ...


class Bernoulli:
    """Independent loss with a fixed probability per reception."""

    def __init__(self, p: float, rng: np.random.Generator):
        self.p = p
        self.rng = rng

    def lost(self, distance: float, message: Message) -> bool:
        """Lose with probability ``p`` (a draw is made even when p is 0 or 1: fixed streams)."""
        return bool(self.rng.random() < self.p)


class Channel:
    """The shared medium: knows where the radios are and delivers what they send.

    Args:
        env: The environment.
        cfg: Radio settings.
        positions: The team's position array (n, 2), updated in place by the physics.
        seed: Seed sequence from which each transmitter's loss stream is spawned.
        log: Whether to keep a :class:`MessageRecord` per reception.
    """

    def __init__(
        self,
        env: simpy.Environment,
        cfg: RadioConfig,
        positions: np.ndarray,
        seed: np.random.SeedSequence,
        log: bool = True,
    ):
        self.env = env
        self.cfg = cfg
        self.positions = positions
        self.log_enabled = log
        self.records: list[MessageRecord] = []
        self.radios: list[Radio] = []
        self._seed = seed
        self.sent = 0
        self.bytes_sent = 0
        self.delivered = 0
        self.dropped = 0
        self._range2 = cfg.range * cfg.range

    def attach(self, owner: int, inbox: simpy.Store) -> Radio:
        """Give agent ``owner`` a radio whose receptions go to ``inbox``."""
        rng = np.random.default_rng(self._seed.spawn(1)[0])
        radio = Radio(self, owner, inbox, Bernoulli(self.cfg.loss, rng))
        self.radios.append(radio)
        return radio

    def receivers(self, msg: Message) -> list[int]:
        """Addressed receivers of ``msg``."""
        if msg.dest is not None:
            return [msg.dest]
        return [r.owner for r in self.radios if r.owner != msg.sender]

    def deliver(self, msg: Message, link: LinkModel) -> None:
        """Hand ``msg`` to every addressed receiver in range that does not lose it."""
        now = self.env.now
        p = self.positions
        src = p[msg.sender]
        for rx in self.receivers(msg):
            d2 = float((p[rx, 0] - src[0]) ** 2 + (p[rx, 1] - src[1]) ** 2)
            lost = link.lost(math.sqrt(d2), msg)
            if d2 >= self._range2:
                self.drop(msg, rx, OUT_OF_RANGE, now)
            elif lost:
                self.drop(msg, rx, LOST, now)
            else:
                self.delivered += 1
                self._log(msg, rx, DELIVERED, "", now)
                self.radios[rx].inbox.put(msg)

    def drop(self, msg: Message, rx: int, reason: str, now: int) -> None:
        """Record that ``rx`` did not get ``msg``."""
        self.dropped += 1
        self._log(msg, rx, DROPPED, reason, now)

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
                )
            )


class Radio:
    """One agent's transceiver: a FIFO transmit queue served by a transmitter process."""

    def __init__(self, channel: Channel, owner: int, inbox: simpy.Store, link: LinkModel):
        self.channel = channel
        self.env = channel.env
        self.owner = owner
        self.inbox = inbox
        self.link = link
        cfg = channel.cfg
        self.capacity = cfg.queue_capacity  # enforced in send(): a full queue drops, never blocks
        self.queue = simpy.Store(self.env)
        self._bits_per_tick = cfg.bandwidth / ticks(1.0)
        self._finite = math.isfinite(cfg.bandwidth)
        self._busy = False
        self._latency = ticks(cfg.latency)
        self._seq = 0
        self.env.process(self.transmitter())

    def send(self, kind: str, payload: bytes, dest: int | None = None) -> Message | None:
        """Queue a message for transmission; returns it, or ``None`` if the queue was full."""
        msg = Message(
            kind,
            self.owner,
            self._seq,
            payload,
            self.channel.cfg.header_bytes + len(payload),
            self.env.now,
            dest,
        )
        self._seq += 1
        self.channel.sent += 1
        # Waiting: queued messages not yet on the air (an idle transmitter takes the
        # first at once). With infinite bandwidth nothing waits, so nothing overflows.
        waiting = len(self.queue.items) - (0 if self._busy else min(1, len(self.queue.items)))
        if self._finite and waiting >= self.capacity:
            for rx in self.channel.receivers(msg):
                self.channel.drop(msg, rx, QUEUE, self.env.now)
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
        while True:
            self._busy = False
            msg = yield self.queue.get()
            self._busy = True
            air = self.airtime(msg)
            if air:
                yield self.env.timeout(air)
            self.channel.bytes_sent += msg.size
            arrival = PhasedTimeout(self.env, self._latency, RADIO, msg)
            arrival.callbacks.append(self._arrive)

    def _arrive(self, event: simpy.events.Event) -> None:
        self.channel.deliver(event.value, self.link)
