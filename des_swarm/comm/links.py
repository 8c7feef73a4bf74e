"""Link models: whether one reception of one message is lost.

Each model implements the :class:`des_swarm.comm.radio.LinkModel` hook,
``lost(distance, message, receiver) -> bool``. The channel builds one model
per transmitter, with that transmitter's own loss stream, and asks it once
for **every** addressed receiver of every message it delivers, whatever
else happens to that reception (out of range, blocked, receiver off): the
draws of one link never depend on the geometry or on the other links, and
with ``loss_model = "bernoulli"`` the stream is consumed exactly as before
the other models existed.

* :class:`Bernoulli`: independent loss with probability ``radio.loss``.
* :class:`LogDistance`: the log-distance path-loss model and a logistic
  packet-error curve of the SNR.
* :class:`GilbertElliott`: the two-state Markov (bursty) channel, one
  state per directed link.

Line of sight (``radio.line_of_sight``) is not a loss model: it is geometry,
checked by the channel (:meth:`des_swarm.model.world.World.segments_blocked`).
"""

from __future__ import annotations

import numpy as np

from ..config import RadioConfig
from .messages import Message


class Bernoulli:
    """Independent loss with a fixed probability per reception."""

    def __init__(self, p: float, rng: np.random.Generator):
        self.p = p
        self.rng = rng

    def lost(self, distance: float, message: Message, receiver: int) -> bool:
        """Lose with probability ``p`` (a draw is made even when p is 0 or 1: fixed streams)."""
        return bool(self.rng.random() < self.p)

    def lost_many(
        self, distance: np.ndarray, message: Message, receivers: np.ndarray
    ) -> np.ndarray:
        """:meth:`lost` for many receivers at once: the same draws, in order."""
        return self.rng.random(len(receivers)) < self.p

    def lost_among(self, count: int, picked: np.ndarray) -> np.ndarray:
        """The verdicts of :meth:`lost_many` over ``count`` receivers, at positions ``picked``.

        The stream advances as it does for ``count`` receivers. With ``p`` 0 or 1
        no draw is made: the verdicts do not depend on the draws, and nothing else
        reads this stream.
        """
        if self.p <= 0.0:
            return np.zeros(len(picked), dtype=bool)
        if self.p >= 1.0:
            return np.ones(len(picked), dtype=bool)
        return (self.rng.random(count) < self.p)[picked]


class LogDistance:
    """Distance-dependent loss: log-distance path loss, then PER from the SNR.

    Received power (log-distance model, Rappaport, *Wireless Communications*,
    2nd ed., Sec. 4.9.1)::

        P_rx(d) = P_tx - PL(d_0) - 10 n log10(d / d_0),   d >= d_0

    (closer than d_0 the power is that at d_0). SNR = P_rx - noise floor. The
    packet error rate is a logistic curve of the SNR, the usual two-parameter
    fit of a coded link's "waterfall"::

        PER(SNR) = 1 / (1 + exp(slope * (SNR - SNR_50)))

    so PER is 1/2 at ``snr_50_db``, ~0 well above it and ~1 well below. With the
    defaults (0 dBm, PL(1 m) = 40 dB, n = 3, -100 dBm, SNR_50 = 12 dB) the PER is
    1e-4 at 20 m, 2.5 % at 30 m and 50 % at 40 m = r_c. The PER does not depend on
    the packet size (a choice: the logistic fit is per packet).
    """

    def __init__(self, cfg: RadioConfig, rng: np.random.Generator):
        self.cfg = cfg
        self.rng = rng

    def snr_db(self, distance: float | np.ndarray) -> float | np.ndarray:
        """SNR (dB) at ``distance`` (m)."""
        c = self.cfg
        d = np.maximum(distance, c.reference_distance)
        p_rx = (
            c.tx_power_dbm
            - c.reference_loss_db
            - 10.0 * c.path_loss_exponent * np.log10(d / c.reference_distance)
        )
        return p_rx - c.noise_dbm

    def per(self, distance: float | np.ndarray) -> float | np.ndarray:
        """Packet error rate at ``distance`` (m)."""
        x = self.cfg.per_slope * (self.snr_db(distance) - self.cfg.snr_50_db)
        # 1 / (1 + e^x) written so that it never overflows.
        return 0.5 * (1.0 - np.tanh(0.5 * np.asarray(x)))

    def lost(self, distance: float, message: Message, receiver: int) -> bool:
        """Lose with probability PER(distance): one draw per reception."""
        return bool(self.rng.random() < self.per(distance))

    def lost_many(
        self, distance: np.ndarray, message: Message, receivers: np.ndarray
    ) -> np.ndarray:
        """:meth:`lost` for many receivers at once: the same draws, in order."""
        return self.rng.random(len(receivers)) < self.per(distance)


class GilbertElliott:
    """Bursty loss: the Gilbert-Elliott two-state Markov channel, per directed link.

    Each link (this transmitter -> ``receiver``) is in state *good* or *bad*;
    it starts good. Per reception attempt the link first loses the message with
    probability ``ge_loss_good`` or ``ge_loss_bad`` of its state, then moves
    good -> bad with ``ge_p_good_to_bad`` or bad -> good with
    ``ge_p_bad_to_good`` (Gilbert 1960; Elliott 1963). In the long run the
    link is bad a share ``pi_B = p_GB / (p_GB + p_BG)`` of the attempts, the
    loss rate is ``(1 - pi_B) loss_good + pi_B loss_bad``, and a stay in the bad
    state lasts ``1 / p_BG`` attempts on average: with the default loss_good =
    0, loss_bad = 1 (Gilbert's channel) that is the mean burst of losses.
    """

    def __init__(self, cfg: RadioConfig, rng: np.random.Generator):
        self.p_gb = cfg.ge_p_good_to_bad
        self.p_bg = cfg.ge_p_bad_to_good
        self.loss_good = cfg.ge_loss_good
        self.loss_bad = cfg.ge_loss_bad
        self.rng = rng
        self._bad = np.zeros(0, dtype=bool)  # state of the link to each receiver
        self._seen = np.zeros(0, dtype=bool)  # receivers asked about so far

    @property
    def bad(self) -> dict[int, bool]:
        """State of the link to each receiver asked about so far (True: bad)."""
        return {int(r): bool(self._bad[r]) for r in np.flatnonzero(self._seen)}

    def _grow(self, top: int) -> None:
        if top >= len(self._bad):
            size = max(top + 1, 2 * len(self._bad))
            self._bad = np.concatenate([self._bad, np.zeros(size - len(self._bad), dtype=bool)])
            self._seen = np.concatenate([self._seen, np.zeros(size - len(self._seen), dtype=bool)])

    def stationary_loss(self) -> float:
        """Long-run loss rate of one link."""
        pi_b = self.p_gb / (self.p_gb + self.p_bg) if self.p_gb + self.p_bg > 0 else 0.0
        return (1 - pi_b) * self.loss_good + pi_b * self.loss_bad

    def lost(self, distance: float, message: Message, receiver: int) -> bool:
        """Loss draw in the link's current state, then one state transition (two draws)."""
        return bool(self.lost_many(np.array([distance]), message, np.array([receiver]))[0])

    def lost_many(
        self, distance: np.ndarray, message: Message, receivers: np.ndarray
    ) -> np.ndarray:
        """:meth:`lost` for many (distinct) receivers at once: the same draws, in order."""
        receivers = np.asarray(receivers, dtype=np.intp)
        if len(receivers) == 0:
            return np.zeros(0, dtype=bool)
        self._grow(int(receivers.max()))
        bad = self._bad[receivers]
        u = self.rng.random((len(receivers), 2))  # per receiver: loss draw, then move draw
        lost = u[:, 0] < np.where(bad, self.loss_bad, self.loss_good)
        self._bad[receivers] = np.where(bad, u[:, 1] >= self.p_bg, u[:, 1] < self.p_gb)
        self._seen[receivers] = True
        return lost


LinkModels = Bernoulli | LogDistance | GilbertElliott


def make_link(cfg: RadioConfig, rng: np.random.Generator) -> LinkModels:
    """The loss model named by ``radio.loss_model``, drawing from ``rng``."""
    if cfg.loss_model == "distance":
        return LogDistance(cfg, rng)
    if cfg.loss_model == "gilbert_elliott":
        return GilbertElliott(cfg, rng)
    return Bernoulli(cfg.loss, rng)
