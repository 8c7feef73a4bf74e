"""Tangential circumnavigation of obstacles, paper Sec. 4.4 (eqs. 19-23).

One :class:`Circumnavigator` per agent holds its navigation mode:

* ``TRACK``: no obstacle within d_tan; u_gamma tracks the target (eq. 13).
* ``FOLLOW``: an obstacle point is within d_tan; the target vector is rotated
  by gamma (eq. 19) into the temporary target p_tt (eq. 20), so the obstacle
  stays abeam, and u_gamma pulls towards it with constant strength (eq. 21).
* ``ROUND``: the obstacle fell out of d_tan (an extremity, e.g. a corner):
  p_tt is the last sensed point p_e plus d_tan times the agent's direction
  from it, rotated by delta (eq. 22), renewed whenever the agent comes within
  ``reach`` (0.7 m) of it. The agent leaves the obstacle once its motion
  points at the target within omega (eq. 23), and follows again (eq. 20) as
  soon as a point is within d_tan.

Angles follow Fig. 5: alpha is the angle from the agent's heading (its
velocity) to the target, beta the angle from the heading to the closest
obstacle point. The paper evaluates the sign of beta at every step; we fix
the turning sense at activation (the sign of beta then), so an agent that
meets an obstacle head-on does not chatter between the two senses. With
``keep_sense`` (``circumnavigation.keep_sense``, default true) an agent also
turns the same way round an obstacle it met before: when it leaves an
obstacle briefly (eq. 23 fires while its target lies inside the obstacle) and
comes back, it continues its lap instead of reversing, so the lap that
recognition needs is completed. Off, the sense is the sign of beta at each
activation, as in the paper. A stalled agent (``stall_time``) reverses; while
rounding, its p_tt is then placed by eq. (22) with the new sense at once, since
an agent held at rest (e.g. by teammates pulled towards the same corner) would
otherwise never come within ``reach`` of the old one.

Lap release (``circumnavigation.lap_release``, not in the paper): the agent
counts how far its bearing from the obstacle has turned while it
circumnavigates one obstacle;
after a full lap (360 deg) without leaving it, :meth:`Circumnavigator.step`
reports ``"lap"``. The agent then sets its target aside (it lies behind or
inside the obstacle, out of reach) and the navigator goes back to TRACK, so
no agent circles an obstacle for longer than one lap on one target. The count
restarts whenever the followed obstacle changes, so an agent going round two
obstacles in a figure of eight never completes one. With ``lap_across``
(``circumnavigation.lap_across``) each obstacle keeps its own count for the
whole circumnavigation, from leaving TRACK to coming back to it: the turns
round one obstacle add up across the passes round the other.

Clear leave (``circumnavigation.leave_clear``, not in the paper): eq. (23)
fires as soon as the heading points at the target, even when the target lies
behind or inside the obstacle; the agent then leaves, meets the obstacle
again and never gets round it. The agent sets :attr:`Circumnavigator.path_blocked`
when its map has an occupied cell on the straight line to the target, and
the navigator does not leave while it is set.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

TRACK = "track"
FOLLOW = "follow"
ROUND = "round"


@dataclass(frozen=True)
class Params:
    """Table 1's circumnavigation parameters."""

    d_tan: float = 7.0
    delta: float = math.radians(20.0)
    omega: float = math.radians(10.0)
    reach: float = 0.7
    keep_sense: bool = True  # turn the same way round an obstacle met before
    stall_time: float = 5.0  # s slower than stall_speed while circumnavigating: reverse (0 = never)
    stall_speed: float = 0.5  # m/s
    lap_release: bool = False  # report "lap" after a full turn round one obstacle
    lap_across: bool = False  # count each obstacle's turns across switches (lap_release)
    bay_d_o: float = 0.0  # d_o: enter bays between 2 d_o and 2 d_tan wide (0 = never)
    bay_margin: float = 0.3  # m, above d_o and below half a bay's mouth
    free_side: bool = False  # no surface following while the target lies on the free side


def _angle(ax: float, ay: float, bx: float, by: float) -> float:
    """Signed angle from vector a to vector b (radians, in (-pi, pi])."""
    return math.atan2(ax * by - ay * bx, ax * bx + ay * by)


def _rotate(x: float, y: float, angle: float) -> tuple[float, float]:
    c, s = math.cos(angle), math.sin(angle)
    return c * x - s * y, s * x + c * y


def rotation_angle(alpha: float, beta: float, sense: int) -> float:
    """Rotation angle gamma, eq. (19): ``beta - alpha -+ 90 deg`` (sense +1 for beta >= 0)."""
    return beta - alpha - math.pi / 2 if sense > 0 else beta - alpha + math.pi / 2


def follow_target(p: np.ndarray, target: np.ndarray, gamma: float) -> np.ndarray:
    """Temporary target of surface following, eq. (20): the target vector rotated by gamma."""
    px, py = float(p[0]), float(p[1])
    rx, ry = _rotate(float(target[0]) - px, float(target[1]) - py, gamma)
    return np.array([px + rx, py + ry])


def round_target(
    p: np.ndarray, p_e: np.ndarray, d_tan: float, delta: float, sense: int
) -> np.ndarray:
    """Temporary target at an obstacle's extremity, eq. (22).

    ``p_e + d_tan R(+-delta) n_ie`` with ``n_ie`` the unit vector from p_e to the agent;
    the rotation turns with the sense of the circumnavigation.
    """
    ex, ey = float(p_e[0]), float(p_e[1])
    nx, ny = float(p[0]) - ex, float(p[1]) - ey
    norm = math.hypot(nx, ny)
    if norm > 1e-12:
        nx, ny = nx / norm, ny / norm
    rx, ry = _rotate(nx, ny, delta if sense > 0 else -delta)
    return np.array([ex + d_tan * rx, ey + d_tan * ry])


class Circumnavigator:
    """One agent's navigation mode and temporary target (Sec. 4.4)."""

    def __init__(self, params: Params):
        self.params = params
        self.mode = TRACK
        self.obstacle: int | None = None
        self.sense = 1
        self.p_e: np.ndarray | None = None
        self.p_tt: np.ndarray | None = None
        self._senses: dict[int | None, int] = {}  # turning sense used round each obstacle
        self._slow_since: float | None = None
        # Lap count: per obstacle, the bearing's rotation (rad) and its last direction.
        self._turned: dict[int | None, float] = {}
        self._heading: dict[int | None, tuple[float, float]] = {}
        self._last_ob: int | None = None
        # Set by the agent before each step: its map shows an occupied cell on the straight
        # line to the target, so eq. (23) must not fire (``circumnavigation.leave_clear``).
        self.path_blocked = False
        # Set by the agent before each step: its map shows no occupied cell on the straight
        # line to the target (``circumnavigation.free_side``).
        self.line_clear = False
        # Entering a bay (``circumnavigation.enter_bays``): the lower following distance, the
        # mouth's corners and the side of its line the agent came from; the closest point,
        # where it settled and the agent's position then (a vertex holds still).
        self.d_in: float | None = None
        self._mouth: tuple[float, float, float, float, float] | None = None
        self._still: tuple[float, float, float, float] | None = None
        self._last = (0.0, 0.0)
        self._inside = False

    def step(
        self,
        p: np.ndarray,
        v: np.ndarray,
        target: np.ndarray,
        point: np.ndarray | None,
        distance: float,
        obstacle: int | None,
        now: float = 0.0,
    ) -> str | None:
        """Update the mode from one measurement; returns the transition made, if any.

        Args:
            p: The agent's position.
            v: Its velocity (the heading of Fig. 5).
            target: Its target p_i^t.
            point: Closest point of the nearest obstacle (walls excluded), or None.
            distance: Distance to that point.
            obstacle: Its obstacle id.
            now: Simulated time (s), for the stall detector.

        Returns:
            ``"start"``, ``"round"``, ``"follow"``, ``"leave"``, ``"reverse"``, ``"lap"``,
            ``"bay"`` (a bay's mouth found, ``enter_bays``), ``"free_side"`` (the target
            lies on the free side, ``free_side``) or ``None``.
        """
        prm = self.params
        px, py = float(p[0]), float(p[1])
        tx, ty = float(target[0]) - px, float(target[1]) - py  # to the target
        speed = math.hypot(v[0], v[1])
        hx, hy = (float(v[0]), float(v[1])) if speed > 1e-9 else (tx, ty)  # the heading
        if math.hypot(tx, ty) < 1e-9:
            heading_alpha = 0.0
        else:
            heading_alpha = _angle(hx, hy, tx, ty)
        bay = prm.bay_d_o > 0 and self._bay(px, py, point, obstacle)
        near = point is not None and distance < self.following
        event = None
        if near and prm.free_side and self.line_clear and self._on_free_side(p, target, point):
            near = False  # the obstacle is not in the way: track the target (eq. 13)
            if self.mode != TRACK:
                self.mode = TRACK
                event = "free_side"
                self.p_tt = None
                self.d_in = self._mouth = None
        if near:
            beta = _angle(hx, hy, float(point[0]) - px, float(point[1]) - py)
            if self.mode == TRACK or obstacle != self.obstacle:
                event = "start" if self.mode == TRACK else "follow"
                sense = 1 if beta >= 0 else -1
                if prm.keep_sense:
                    sense = self._senses.setdefault(obstacle, sense)
                self.sense = sense
                self.obstacle = obstacle
            elif self.mode == ROUND:
                event = "follow"
            self.mode = FOLLOW
            self.p_e = point.copy()
            gamma = rotation_angle(heading_alpha, beta, self.sense)
            self.p_tt = follow_target(p, target, gamma)
        elif self.mode == FOLLOW:
            self.mode = ROUND
            event = "round"
            self.p_tt = round_target(p, self.p_e, self.following, prm.delta, self.sense)
        elif self.mode == ROUND:
            if abs(heading_alpha) <= prm.omega and not self.path_blocked:  # eq. (23): leave
                self.mode = TRACK
                event = "leave"
                self.p_tt = None
                self.d_in = self._mouth = None
            elif math.hypot(self.p_tt[0] - px, self.p_tt[1] - py) < prm.reach:
                self.p_tt = round_target(p, self.p_e, self.following, prm.delta, self.sense)
        if bay:
            event = "bay"
        if self._stalled(speed, now):
            self.sense = -self.sense
            self._senses[self.obstacle] = self.sense
            event = "reverse"
            if self.mode == ROUND:  # eq. (22) with the new sense: p_tt is renewed only on reach
                self.p_tt = round_target(p, self.p_e, self.following, prm.delta, self.sense)
        if prm.lap_release and self._lapped(p, point if near else None):
            self.mode = TRACK
            self.p_tt = None
            event = "lap"
        return event

    @staticmethod
    def _on_free_side(p: np.ndarray, target: np.ndarray, point: np.ndarray) -> bool:
        """Whether the target lies beyond the tangent at the closest point, on the agent's side.

        ``(p_t - p_hat) . (p - p_hat) > 0``: the target is in the open half-plane
        that the line through the closest point p_hat, normal to ``p - p_hat``,
        bounds on the agent's side (``circumnavigation.free_side``, not in the
        paper). For a convex obstacle that half-plane holds no obstacle point,
        so the straight path to the target is free and eqs. 19-22 would only
        lead the agent along the surface, away from a target beside it.
        """
        nx, ny = float(p[0]) - float(point[0]), float(p[1]) - float(point[1])
        return (float(target[0]) - float(point[0])) * nx + (
            float(target[1]) - float(point[1])
        ) * ny > 0.0

    def _bay(self, px: float, py: float, point: np.ndarray | None, obstacle: int | None) -> bool:
        """Step 4 of the bay method (``circumnavigation.enter_bays``, not in the paper).

        While circumnavigating (FOLLOW or ROUND, at any distance: the following
        distance of eqs. 19-22 hovers round d_tan, and a gate at d_tan lost the
        vertex at every step beyond it), the closest point that held still at a
        vertex A while the agent moved on (at least half a metre) and then jumps
        to a point B of the same obstacle, 2 d_o < |AB| < 2 d_tan away, marks a
        bay's mouth too narrow to enter at d_tan. The following distance becomes
        ``d_in = max(d_o + margin, |AB| / 2 - margin)`` (eqs. 19-22 with d_in for
        d_tan) until the agent is back on the side of the line AB it came from.
        Returns whether a mouth was found at this step.
        """
        prm = self.params
        if self._mouth is not None:
            ax, ay, bx, by, side = self._mouth
            now_side = (bx - ax) * (py - ay) - (by - ay) * (px - ax)
            away = math.hypot(px - (ax + bx) / 2, py - (ay + by) / 2) > 2 * prm.d_tan
            if (now_side * side > 0 and self._inside) or (away and not self._inside):
                self.d_in = self._mouth = None  # back out over the mouth, or never went in
            elif now_side * side < 0:
                self._inside = True
        if obstacle != self.obstacle and self._mouth is not None and point is not None:
            self.d_in = self._mouth = None  # following another obstacle
        if point is None or self.mode == TRACK:
            self._still = None
            return False
        found = False
        qx, qy = float(point[0]), float(point[1])
        still = self._still
        moved = still is not None and math.hypot(qx - still[0], qy - still[1]) > 0.05
        if still is None or obstacle != self.obstacle or moved:
            if (
                still is not None
                and obstacle == self.obstacle
                and self._mouth is None
                and math.hypot(px - still[2], py - still[3]) >= 0.5  # it held still: a vertex
            ):
                w = math.hypot(qx - still[0], qy - still[1])
                if 2 * prm.bay_d_o < w < 2 * prm.d_tan:
                    ax, ay = still[0], still[1]
                    side = (qx - ax) * (self._last[1] - ay) - (qy - ay) * (self._last[0] - ax)
                    if side != 0:
                        self.d_in = max(prm.bay_d_o + prm.bay_margin, w / 2 - prm.bay_margin)
                        self._mouth = (ax, ay, qx, qy, side)
                        self._inside = False
                        found = True
            self._still = (qx, qy, px, py)
        self._last = (px, py)
        return found

    def _lapped(self, p: np.ndarray, point: np.ndarray | None) -> bool:
        """Whether the agent has gone a full lap round the current obstacle.

        Counted on the direction from the obstacle point (the sensed one, or
        p_e while rounding) to the agent: it turns once per lap whatever the
        shape, and, unlike the heading, it does not spin when the agent
        jitters in place. The count restarts when the obstacle changes, or with
        ``lap_across`` only when the circumnavigation ends (TRACK); back on an
        obstacle, the bearing's change while away counts too.
        """
        if self.mode == TRACK:
            self._turned.clear()
            self._heading.clear()
            self._last_ob = None
            return False
        ob = self.obstacle
        if ob != self._last_ob:
            if not self.params.lap_across:
                self._turned.clear()
                self._heading.clear()
            self._last_ob = ob
        ref = point if point is not None and self.mode == FOLLOW else self.p_e
        if ref is None:
            return False
        nx, ny = float(p[0]) - float(ref[0]), float(p[1]) - float(ref[1])
        norm = math.hypot(nx, ny)
        turned = self._turned.get(ob, 0.0)
        if norm > 1e-9:
            nx, ny = nx / norm, ny / norm
            last = self._heading.get(ob)
            if last is not None:
                turned += _angle(*last, nx, ny)
            self._heading[ob] = (nx, ny)
        self._turned[ob] = turned
        if abs(turned) >= 2 * math.pi:
            self._turned.clear()
            self._heading.clear()
            return True
        return False

    def _stalled(self, speed: float, now: float) -> bool:
        """Stuck while circumnavigating (e.g. two agents meeting head-on in a narrow passage)?

        Not in the paper (its Remark 3 points to a corner-avoidance supervisor for
        such local minima): after ``stall_time`` seconds below ``stall_speed`` the
        agent reverses its turning sense, which unblocks the other agent too.
        """
        prm = self.params
        if prm.stall_time <= 0 or self.mode == TRACK or speed >= prm.stall_speed:
            self._slow_since = None
            return False
        if self._slow_since is None:
            self._slow_since = now
        if now - self._slow_since >= prm.stall_time:
            self._slow_since = None
            return True
        return False

    def release(self) -> None:
        """Back to TRACK at once, keeping the turning senses (the agent steers elsewhere)."""
        self.mode = TRACK
        self.p_tt = None
        self._slow_since = None
        self.d_in = self._mouth = self._still = None

    @property
    def following(self) -> float:
        """The following distance of eqs. 19-22: d_tan, or d_in inside a bay (``enter_bays``)."""
        return self.d_in if self.d_in is not None else self.params.d_tan

    @property
    def active(self) -> bool:
        """Whether u_gamma follows a temporary target (eq. 21) rather than the target (eq. 13)."""
        return self.mode != TRACK and self.p_tt is not None
