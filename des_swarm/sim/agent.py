"""An agent: a set of SimPy processes around one information map and one radio.

Processes (all periodic ones wake at exact multiples of their period, in the
phases of :mod:`des_swarm.clock`):

* :meth:`Agent.sensing` (``sensing.period``): SENSE the disc of radius r_s
  and the obstacle points into M_i (eq. 8, Sec. 4.2); then, in DECIDE, check
  the recalculation criteria and choose a target (eqs. 14-16).
* :meth:`Agent.controller` (``sim.control_period``): navigation: the
  reference point that the tracking term u_gamma follows (the target, eq.
  13; the temporary target of circumnavigation, eqs. 19-23). The force laws
  act on the agent's own measurements of neighbours and obstacles, never on
  radio reports (Sec. 3), so a dead radio cannot cause a collision.
* :meth:`Agent.beacons` (``comm.beacon_period``): broadcast position and target.
* :meth:`Agent.map_exchange` (``comm.map_period``): send each fresh neighbour
  the part of M_i it is not known to have.
* :meth:`Agent.boundary_exchange` (``recognition.boundary_period``, with
  ``recognition.share_boundary``): broadcast the boundary points new to the
  agent, so that the agents round one obstacle pool its contour.
* :meth:`Agent.receive`: take messages from the inbox as the channel
  delivers them; beacons update the neighbour table, maps are joined into M_i.

:meth:`Agent.stop` (an agent failure, :mod:`des_swarm.comm.faults`) interrupts
every one of them with ``Process.interrupt``; each ends cleanly at its
current ``yield``.

With ``comm.relay = false`` the agent also keeps ``own``, the map of what it
sensed or filled itself, and sends only that: the receivers still join it
into their maps, but nothing travels further than one hop.

A map merge, end to end: ``sensing`` writes M_i; ``map_exchange`` encodes the
cells newer than ``peer_view[j]`` (:mod:`des_swarm.comm.messages`) and hands them to
the radio (:mod:`des_swarm.comm.radio`); the channel delivers them to j's inbox;
j's ``receive`` joins them into M_j (:meth:`InformationMap.merge`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import simpy

from ..clock import CONTROL, DECIDE, SEND, SENSE, at_phase, seconds, ticks, until_next
from ..comm.messages import (
    BEACON,
    BOUNDARY,
    MAP,
    SHAPE,
    decode_beacon,
    decode_boundary,
    decode_map,
    decode_shape,
    encode_beacon,
    encode_boundary,
    encode_map_packets,
    encode_shape,
)
from ..model import targeting
from ..model.circumnavigation import ROUND, TRACK, Circumnavigator
from ..model.circumnavigation import Params as NavParams
from ..model.enclosure import (
    POCKET_REACH,
    ChordStore,
    corner_chord,
    corner_view,
    mouth_view,
    pocket_cells,
    pocket_known,
    proximity_cells,
    segment_cells,
    sensed_from,
    straight_sides,
    window_fill,
)
from ..model.infomap import IDENTIFIED, OCCUPIED, UNIDENTIFIED, InformationMap, PeerView
from ..model.kernels import segment_occupied
from ..model.reachability import regions_on_map, unsensable_from
from ..model.recognition import (
    BoundaryStore,
    Circle,
    ObstacleRecognizer,
    Polygon,
    RecognitionParams,
    arc_circle,
    circle_cells,
    convex_evidence,
    edges_observed,
    hull_cells,
    jump_shows_concave,
    polygon_cells,
    polygon_vertex_cells,
    segment_distances,
    shows_concave,
)
from ..model.world import WALL

CHORD_ID = 0x4000
"""A boundary message for obstacle ``k + CHORD_ID`` carries one concave-corner chord of
obstacle k as three points (its ends and its corner, :meth:`Agent.corner_chords`), not
boundary points; the obstacle id of the message format is 16 bits, ids stay below this."""

MOUTH_ID = 0x8000
"""A boundary message for obstacle ``k + MOUTH_ID`` carries one narrow mouth of obstacle
k as three points (its corners and its view, :meth:`Agent._narrow_mouth`)."""

if TYPE_CHECKING:
    from ..comm.messages import Message
    from ..comm.radio import Channel
    from ..config import Config
    from ..model.sensing import Sensors
    from ..model.world import World
    from .comm_metrics import TeamKnowledge
    from .state import TeamState


@dataclass(frozen=True, slots=True)
class EventRecord:
    """One row of events.csv: circumnavigation modes, recognitions, received shapes."""

    t: float
    agent: int
    kind: str
    obstacle: int | None
    detail: str


@dataclass(frozen=True, slots=True)
class TargetRecord:
    """One row of targets.csv: an agent chose a new target."""

    t: float
    agent: int
    reason: str
    x: float
    y: float


class Agent:
    """Agent ``i`` of the team, with its map ``M_i``, target ``p_i^t`` and radio.

    Args:
        env: The run's environment; the agent adds its processes to it.
        i: The agent's index: its row of ``state``.
        cfg: The scenario.
        world: The area and its obstacles (sensed through ``sensors`` only).
        sensors: What every agent measures of its surroundings (Sec. 3).
        state: The team's physical state; the agent reads its own row of ``p``
            and ``v`` and writes its own row of ``ref`` and ``tangential``.
        channel: The radio medium; :meth:`Channel.attach` gives the agent its
            radio, delivering into the agent's inbox.
        knowledge: The team's record of who knew what first (redundant sensing).
    """

    def __init__(
        self,
        env: simpy.Environment,
        i: int,
        cfg: Config,
        world: World,
        sensors: Sensors,
        state: TeamState,
        channel: Channel,
        knowledge: TeamKnowledge,
    ):
        self.env = env
        self.i = i
        self.cfg = cfg
        self.world = world
        self.sensors = sensors
        self.state = state
        self.knowledge = knowledge
        self.map = InformationMap(world.grid)
        self.inbox = simpy.Store(env)
        self.radio = channel.attach(i, self.inbox)
        self._sleep: simpy.Event | None = None  # the controller's, while nothing needs it
        self._target: np.ndarray | None = None
        self.target_since = 0
        self.neighbours: dict[int, targeting.Report] = {}
        self._heard: dict[int, int] = {}  # tick of the last message from each agent
        self.peer_view: dict[int, PeerView] = {}  # what each peer is known to have
        self._last_full: dict[int, int] = {}
        self._compared: dict[int, int] = {}  # map change count at the last exchange with each peer
        self.targets: list[TargetRecord] = []
        self.events: list[EventRecord] = []
        self.sensed_cells = 0  # cells this agent itself identified first (metrics)
        self.redundant_cells = 0  # ... of which a teammate already knew (metrics)
        # With relay off: what this agent sensed or filled itself, the only thing it sends.
        self.own = None if cfg.comm.relay else InformationMap(world.grid)
        cn = cfg.circumnavigation
        self.nav = (
            Circumnavigator(
                NavParams(
                    cn.d_tan,
                    math.radians(cn.delta_deg),
                    math.radians(cn.omega_deg),
                    cn.reach,
                    cn.keep_sense,
                    cn.stall_time,
                    cn.stall_speed,
                    cn.lap_release,
                    cn.lap_across,
                    cfg.control.d_o if cn.enter_bays else 0.0,
                    cn.bay_margin,
                    cn.free_side,
                )
            )
            if cn.enabled
            else None
        )
        rc = cfg.recognition
        self._recognition = RecognitionParams(
            min_step=rc.min_step,
            straight_tol_deg=rc.straight_tol_deg,
            curve_min_turn_deg=rc.curve_min_turn_deg,
            circle_min_rotation_deg=rc.circle_min_rotation_deg,
            max_step=rc.max_step,
        )
        self.recognizers: dict[int, ObstacleRecognizer] = {}
        self._following: set[int] = set()  # obstacles whose point chains are being fed
        self._irregular: set[int] = set()
        self.shapes: dict[int, Circle | Polygon] = {}  # recognised, by obstacle id
        self._filled_circles: set[int] = set()
        self._polygon_ring: dict[int, int] = {}  # occupied cells round a polygon at its last fill
        self.filled = np.zeros(world.grid.shape, dtype=bool)  # cells this agent filled
        # Pooled boundary points (hull fill, arc fit, boundary messages), and what was
        # last evaluated of each obstacle.
        self.boundary = BoundaryStore(rc.boundary_spacing)
        self._pooled = rc.enabled and (
            rc.hull_fill or rc.arc_fit or rc.share_boundary or rc.enclosure_fill
        )
        # Enclosure fill (docs/design.md): concave-corner chords, own and received; each
        # obstacle's last samples (tick, p, q); what it was last filled from.
        self.chords = ChordStore(rc.boundary_spacing)
        self._share_chords = world.n_obstacles <= CHORD_ID  # ids k + MOUTH_ID fit 16 bits
        self._trail: dict[int, list[tuple[int, np.ndarray, np.ndarray]]] = {}
        self._enclosed: dict[int, tuple[int, int, int]] = {}
        # Narrow mouths (recognition.enclosure_settle), own and received: per obstacle,
        # the jumps of the closest point that were not concave corners and shorter than
        # 2 d_o, with their views; the flat indices of the cells they close off as
        # targets ("settled").
        self.mouths = ChordStore(rc.boundary_spacing)
        self._settled: dict[int, np.ndarray] = {}
        # Per obstacle, the cells a narrow mouth closes off that can still be sensed
        # (flat indices), and for each the point to sense it from (enclosure.sensed_from).
        self._behind: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        # Corner chords whose pocket was not yet identified, one a corner, and the pockets'
        # unidentified cells with the corner's view (recognition.corner_views).
        self._pending: dict[int, list[np.ndarray]] = {}
        self._corner_views: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        # The same for the unidentified cells of a widened pocket (recognition.pocket_margin).
        self._margin_views: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._pending_keys: dict[int, set[tuple[int, int, int, int]]] = {}
        self._view_cached: tuple[tuple[int, int], np.ndarray | None] = ((-1, -1), None)
        self._behind_version = 0
        self._target_count = 0
        self._enclosure_logged: set[int] = set()
        self._evaluated: dict[int, int] = {}
        self._hull_logged: set[int] = set()
        self._concave: set[int] = set()  # obstacles shown not convex: no hull fill
        self._contact: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # last (p, q) per obstacle
        self._concave_news: set[int] = set()  # shown not convex here, not yet broadcast
        # What has gone out of the boundary, chord and mouth outboxes: the broadcast's
        # cursors (the stores' own), and with recognition.boundary_policy = 'delta' each
        # peer's, with the obstacles each peer was told are not convex.
        self._broadcast = (
            self.boundary.fresh_cursor, self.chords.fresh_cursor, self.mouths.fresh_cursor
        )  # fmt: skip
        self._delta_boundary = rc.boundary_policy == "delta"
        self._cursors: dict[int, tuple[dict, dict, dict]] = {}
        self._told_concave: dict[int, set[int]] = {}
        # 'catch_up': the broadcast cursors after each recent broadcast, with its time;
        # the peers taken to hold every broadcast so far; and for each peer out of
        # contact, its cursors as of the last broadcast before it was last heard.
        self._catch_up = rc.boundary_policy == "catch_up"
        self._sent_at: list[tuple[int, tuple[dict, dict, dict]]] = [(-1, ({}, {}, {}))]
        self._in_step: set[int] = set()
        self._lagging: dict[int, tuple[dict, dict, dict]] = {}
        # Boundary version at which each test last looked at an obstacle's pooled points.
        self._convex_checked: dict[int, int] = {}
        self._sides_checked: dict[int, int] = {}
        self._seen_sides: set[int] = set()  # recognised polygons with every side sensed
        # Targets set aside (unreachable, stuck, lapped): (point, until when in s).
        self.aside: list[tuple[np.ndarray, float]] = []
        # Neighbours' target discs too_close excluded lately: (point, until when in s).
        self._conflicts: list[tuple[np.ndarray, float]] = []
        self._best_d = math.inf  # closest the agent has come to its target (m) ...
        self._best_t = 0.0  # ... and when it last came closer by progress_min (s)
        self._anchor = self.p.copy()  # stuck detector: where the agent was ...
        self._anchor_t = 0.0  # ... since when (s)
        self._lapped = False  # the navigator reported a full lap since the last decision
        self._done = False
        self._done_at: tuple[int, int] | None = None  # _target_state() when done
        self._regions: tuple = (None, None)  # (occupied count, labels) of _closed_off
        self._closed_cached: tuple = (None, None)  # (key, value) of _closed_off
        procs = [self.sensing, self.controller, self.beacons, self.map_exchange, self.receive]
        if self._pooled and rc.share_boundary:
            procs.append(self.boundary_exchange)
        self.processes = [self.env.process(self._until_stopped(proc())) for proc in procs]

    @staticmethod
    def _until_stopped(body):
        """Run a process body until :meth:`stop` interrupts it; then end cleanly."""
        try:
            yield from body
        except simpy.Interrupt:
            return

    def stop(self) -> None:
        """The agent fails: interrupt every one of its processes (they end at once)."""
        for proc in self.processes:
            if proc.is_alive:
                proc.interrupt("agent failed")

    # -- helpers ------------------------------------------------------------------------
    @property
    def target(self) -> np.ndarray | None:
        """The target p_i^t; setting it wakes the controller (:meth:`controller`).

        Set it before the CONTROL phase of an instant (``decide`` runs in DECIDE):
        the controller then tracks it from that instant on.
        """
        return self._target

    @target.setter
    def target(self, value: np.ndarray | None) -> None:
        self._target = value
        self._target_count += 1
        self.wake(now=True)

    def wake(self, now: bool) -> None:
        """Wake a sleeping controller for its next control instant.

        Args:
            now: The current instant counts if it is a control instant (the caller
                runs before the CONTROL phase, e.g. a target chosen in DECIDE).
        """
        if self._sleep is not None and not self._sleep.triggered:
            self._sleep.succeed(now)

    @property
    def p(self) -> np.ndarray:
        """Own position (the agent localises itself, Sec. 3)."""
        return self.state.p[self.i]

    @property
    def v(self) -> np.ndarray:
        """Own velocity."""
        return self.state.v[self.i]

    def fresh_neighbours(self) -> dict[int, targeting.Report]:
        """Neighbour reports no older than ``recalc.neighbour_timeout``."""
        horizon = seconds(self.env.now) - self.cfg.recalc.neighbour_timeout
        return {j: r for j, r in self.neighbours.items() if r.t >= horizon}

    # -- sensing and targets (Sec. 4.2) ----------------------------------------------------
    def sensing(self):
        """SimPy process: sense (SENSE phase), then recalculate the target (DECIDE phase)."""
        period = ticks(self.cfg.sensing.period)
        r_s = self.cfg.sensing.r_s
        sensors = self.sensors
        pool_every = max(1, round(self.cfg.recognition.boundary_period / self.cfg.sensing.period))
        tick = 0
        while True:
            points, _, _, ids = sensors.obstacles(self.i, r_s, walls=False)
            self.sense(self.p.copy(), r_s, points)
            if self.cfg.recognition.enabled:
                if self.cfg.recognition.jump_test:
                    self.jump_test(points, ids)
                if self.cfg.recognition.enclosure_fill:
                    self.corner_chords(points, ids, tick)
                self.recognise(points, ids)
            if self._pooled:
                for k in sorted(set(ids.tolist())):  # np.unique costs more on a few ids
                    self.boundary.add(k, points[ids == k])
                if tick % pool_every == 0:
                    self.pool_fill()
                    if self.cfg.recognition.enclosure_fill:
                        self.enclosure_fill()
            tick += 1
            yield at_phase(self.env, DECIDE)
            self.decide()
            yield until_next(self.env, period, SENSE)

    def sense(self, p: np.ndarray, r_s: float, points: np.ndarray) -> None:
        """Identify the disc of radius r_s round ``p`` and occupy the obstacle points (Sec. 4.2).

        Also counts what was new: ``sensed_cells``, the disc cells new to M_i, and
        ``redundant_cells``, those of them a teammate knew before this instant
        (:class:`des_swarm.sim.comm_metrics.TeamKnowledge`). The window watched is the
        disc's square grown by one cell, so it holds the cell of every obstacle
        point within r_s.
        """
        grid = self.world.grid
        rows, cols = grid.square(p, r_s + grid.cell)
        unknown = self.map.m[rows, cols] == UNIDENTIFIED
        fresh = self.map.sense_disc(p, r_s)
        self.sensed_cells += fresh
        identified = unknown & (self.map.m[rows, cols] != UNIDENTIFIED) if fresh else None
        occupied = self.map.occupy(points)
        if self.own is not None:
            self.own.sense_disc(p, r_s)
            self.own.occupy(points)
        if fresh or occupied:
            learnt = unknown & (self.map.m[rows, cols] != UNIDENTIFIED)
            self.redundant_cells += self.knowledge.sensed(
                rows, cols, identified, learnt, self.env.now
            )

    # -- obstacle recognition (Sec. 4.3) -------------------------------------------------------
    def recognise(self, points: np.ndarray, ids: np.ndarray) -> None:
        """Feed sensed obstacle points to the recognizers; fill an obstacle once recognised.

        "During circumnavigation, all sensed points are stored" (Sec. 4.3): while
        the navigation mode is FOLLOW or ROUND, the closest point of every
        obstacle within r_s goes to that obstacle's recognizer, not only the one
        being followed, so a lap round an obstacle that passes near another
        still completes. A recognizer whose obstacle is out of sensing range, or
        whose agent stopped circumnavigating, has its point chain broken but
        keeps its memory (Remark 1), so a later visit continues the recognition.
        """
        nav = self.nav
        fed = set(ids.tolist()) if nav is not None and nav.mode != TRACK else set()
        for j in self._following - fed:
            if j in self.recognizers:  # none for an obstacle known before it was followed
                self.recognizers[j].interrupt()
        self._following = fed
        for k in sorted(fed):
            if k in self.shapes:
                # The paper's polygon fill grows as the ring of occupied cells closes; a
                # circle's fill is done once made.
                if k not in self._filled_circles:
                    self._fill(k)
                continue
            rec = self.recognizers.setdefault(k, ObstacleRecognizer(self._recognition))
            for point in points[ids == k]:
                shape = rec.add(point)
                if shape is not None:
                    self.shapes[k] = shape
                    cells = self._fill(k)
                    self._event("recognised", k, f"{type(shape).__name__.lower()} {cells} cells")
                    if self.cfg.recognition.share_shapes:
                        self.radio.send(SHAPE, encode_shape(k, shape))
            if rec.kind == "irregular" and k not in self._irregular:
                self._irregular.add(k)
                self._event("irregular", k, "not recognised (Remark 2)")

    def jump_test(self, points: np.ndarray, ids: np.ndarray) -> None:
        """Mark not convex every obstacle whose closest point outran the agent (not in the paper).

        :func:`des_swarm.model.recognition.jump_shows_concave` on this sample and
        the agent's last sample of the same obstacle (``recognition.jump_test``).
        The obstacle then gets no convex fill here, and the news rides on the
        agent's boundary messages (:meth:`boundary_exchange`).
        """
        p = self.p.copy()
        for k, q in zip(ids.tolist(), points, strict=True):
            last = self._contact.get(k)
            self._contact[k] = (p, q.copy())
            if last is None or k in self._concave:
                continue
            if jump_shows_concave(last[0], last[1], p, q):
                self._concave.add(k)
                self._concave_news.add(k)
                self._event("not_convex", k, "closest point jumped")

    def corner_chords(self, points: np.ndarray, ids: np.ndarray, tick: int) -> None:
        """Keep the chord of every concave-corner jump of a closest point (not in the paper).

        Each obstacle's last four samples (agent position, closest point) at
        consecutive sensing ticks go to
        :func:`des_swarm.model.enclosure.corner_chord` when the closest point
        jumped between the middle two (it moved farther than the agent,
        :func:`jump_shows_concave`). The chord of a concave corner goes into
        :attr:`chords` with its corner, shared like boundary points; the chord
        of a mouth is never kept (``recognition.enclosure_fill``). A corner
        whose pocket reaches farther than r_s from the sample at the jump
        counts when every cell of the pocket is identified on this agent's map
        (``recognition.chord_pocket_known``), at the jump or, with
        ``recognition.corner_views``, later (:meth:`_settle_pending`).
        """
        p = self.p.copy()
        r_s = self.cfg.sensing.r_s
        one_foot = self.cfg.recognition.chord_one_foot
        for k, q in zip(ids.tolist(), points, strict=True):
            trail = self._trail.setdefault(k, [])
            if trail and trail[-1][0] != tick - 1:
                trail.clear()  # out of range in between: the samples are not consecutive
            trail.append((tick, p, q.copy()))
            if len(trail) > 4:
                del trail[0]
            if len(trail) < 4:
                continue
            (_, p1, q1), (_, p2, q2) = trail[1], trail[2]
            if not jump_shows_concave(p1, q1, p2, q2):
                continue
            ps, qs = np.array([s[1] for s in trail]), np.array([s[2] for s in trail])
            chord = corner_chord(ps, qs, r_s, one_foot=one_foot)
            if chord is None and self.cfg.recognition.chord_pocket_known:
                # the corner beyond r_s of this sample, within POCKET_REACH r_s
                chord = corner_chord(ps, qs, POCKET_REACH * r_s, one_foot=one_foot)
                if chord is not None and not pocket_known(self.map.m, self.world.grid, chord):
                    if self.cfg.recognition.corner_views:
                        self._pending_chord(k, chord)  # counted once its pocket is identified
                    chord = None
            if chord is None:
                (_, _, q0), (_, _, q3) = trail[0], trail[3]
                if np.array_equal(q0, q1) and np.array_equal(q2, q3):
                    self._narrow_mouth(k, q1, q2, p1)  # off one vertex onto another: a mouth
                continue
            self._keep_chord(k, np.array(chord))

    def _pending_chord(self, k: int, chord: tuple[np.ndarray, ...]) -> None:
        """Keep a corner chord of obstacle k whose pocket is not yet identified on this map."""
        tri = np.array(chord, dtype=float)
        key = tuple(int(v) for v in np.floor(tri[2] / self.chords.spacing))  # one per corner
        keys = self._pending_keys.setdefault(k, set())
        if key not in keys:
            keys.add(key)
            self._pending.setdefault(k, []).append(tri)

    def _settle_pending(self) -> None:
        """Count each pending corner chord whose pocket is now identified (``corner_views``).

        The test of :meth:`corner_chords`, made again as the map grows. The
        pocket's cells next to the corner are sensed only from within about
        d_tan sqrt(2) of it, closer than an agent following at d_tan or passing
        in TRACK comes, so each still unidentified pocket cell is tracked
        straight to the corner's view (:func:`corner_view`, d_o from both
        sides), as :meth:`_view_for` does for the cells behind a narrow mouth.
        """
        grid = self.world.grid
        d_o = self.cfg.control.d_o
        flat = self.map.m.reshape(-1)
        for k in sorted(self._pending):
            left, cells, views = [], [], []
            for tri in self._pending[k]:
                pocket = np.flatnonzero(pocket_cells(grid, tri.reshape(1, 3, 2)))
                unknown = pocket[flat[pocket] == UNIDENTIFIED]  # pocket_known, cell by cell
                if len(unknown) == 0:
                    self._keep_chord(k, tri)
                    continue
                left.append(tri)
                view = corner_view(tri, d_o)
                if view is None:
                    continue
                cells.append(unknown)
                views.append(np.repeat(view[None, :], len(unknown), axis=0))
            self._pending[k] = left
            if cells:
                self._corner_views[k] = (np.concatenate(cells), np.concatenate(views))
            else:
                self._corner_views.pop(k, None)
            self._behind_version += 1

    def _keep_chord(self, k: int, tri: np.ndarray) -> None:
        """Store a corner chord (a, b, corner) of obstacle k, logged the first time."""
        if self.chords.add(k, tri):
            (a, b, c) = tri
            length = math.hypot(*(b - a))
            self._event("corner_chord", k, f"{length:.2f} m, corner ({c[0]:.2f}, {c[1]:.2f})")

    def _narrow_mouth(self, k: int, a: np.ndarray, b: np.ndarray, p: np.ndarray) -> None:
        """Keep a jump a-b of obstacle k's closest point, seen from p, that no agent can pass.

        Narrower than 2 d_o. Kept with its :func:`mouth_view`, the nearest point
        an agent reaches: the cells within r_s of it can still be sensed.
        """
        if not self.cfg.recognition.enclosure_settle:
            return
        if math.hypot(*(b - a)) >= 2.0 * self.cfg.control.d_o:
            return  # a bay an agent can enter: its cells stay targets
        self.mouths.add(k, np.array([a, b, mouth_view(a, b, p, self.cfg.control.d_o)]))

    def enclosure_fill(self) -> None:
        """Fill what the pooled boundary of each non-convex or irregular obstacle encloses.

        Not in the paper (docs/design.md, "Identification with no oracle"). The
        barrier of obstacle k is its pooled boundary points, every two at most
        ``recognition.enclosure_max_gap`` apart joined
        (:func:`des_swarm.model.enclosure.proximity_cells`: the pooled points
        have no order), and its concave-corner chords (own and received); the
        fill is the unidentified cells it encloses inside its bounding box
        (:func:`window_fill`), less the chords' pockets (:func:`pocket_cells`:
        free cells the chord's finder sensed, which this map may lack).
        Re-evaluated when the obstacle's points or chords grew.
        """
        rc = self.cfg.recognition
        grid = self.world.grid
        if self._pending:
            self._settle_pending()
        for k in sorted((self._concave | self._irregular) & set(self.boundary.obstacles)):
            key = (
                self.boundary.version.get(k, 0),
                self.chords.version.get(k, 0),
                self.mouths.version.get(k, 0),
            )
            if self._enclosed.get(k) == key:
                continue
            pts = self.boundary.points(k)
            if len(pts) < 3:
                continue
            self._enclosed[k] = key
            chords = self.chords.chords(k)
            barrier = proximity_cells(pts, grid, rc.enclosure_max_gap)
            barrier |= segment_cells(pts[:0], chords[:, 0], chords[:, 1], grid)
            r, c = grid.cell_of(np.concatenate([pts, chords.reshape(-1, 2)]))
            rows = slice(max(int(r.min()) - 2, 0), min(int(r.max()) + 3, grid.ny))
            cols = slice(max(int(c.min()) - 2, 0), min(int(c.max()) + 3, grid.nx))
            pockets = self._pockets(k, chords, pts)
            cells = self._mark(window_fill(self.map.m, barrier, rows, cols, pockets))
            mouths = self.mouths.chords(k)
            if len(mouths):
                closed = barrier | segment_cells(pts[:0], mouths[:, 0], mouths[:, 1], grid)
                closed_off = np.flatnonzero(window_fill(self.map.m, closed, rows, cols, pockets))
                if rc.settle_views:
                    views, seen = sensed_from(
                        grid.centres_of(closed_off), pts, mouths[:, 2], self.cfg.control.d_o,
                        self.cfg.sensing.r_s,
                    )  # fmt: skip
                    self._behind[k] = (closed_off[seen], views[seen])
                    self._behind_version += 1
                    closed_off = closed_off[~seen]
                self._settled[k] = closed_off
            if cells and k not in self._enclosure_logged:
                self._enclosure_logged.add(k)
                self._event("enclosure_fill", k, f"{cells} cells")

    def _pockets(self, k: int, chords: np.ndarray, pts: np.ndarray) -> np.ndarray:
        """The cells no fill takes for obstacle k's chords: each pocket, widened where unproven.

        A chord whose two sides the pooled points ``pts`` show straight behind
        their feet (:func:`straight_sides`, over ``recognition.straight_side``)
        keeps its triangle; the others are widened by ``recognition.pocket_margin``.
        The unidentified cells of a widening are sensed from the corner's view
        (:func:`corner_view`), as a waiting chord's pocket cells are, where
        within r_s of it (``_margin_views``, read by :meth:`_view_for`).
        """
        rc = self.cfg.recognition
        grid = self.world.grid
        if rc.pocket_margin <= 0 or not len(chords):
            return pocket_cells(grid, chords)
        straight = np.array([straight_sides(tri, pts, rc.straight_side) for tri in chords])
        out = pocket_cells(grid, chords[straight])
        cells, views = [], []
        for tri in chords[~straight]:
            wide = pocket_cells(grid, tri[None], rc.pocket_margin)
            out |= wide
            view = corner_view(tri, self.cfg.control.d_o)
            if view is None:
                continue
            band = np.flatnonzero(wide)  # the widening's cells still unknown here
            band = band[~pocket_cells(grid, tri[None]).flat[band]]
            band = band[self.map.m.flat[band] == UNIDENTIFIED]
            band = band[np.hypot(*(grid.centres_of(band) - view).T) <= self.cfg.sensing.r_s]
            if len(band):
                cells.append(band)
                views.append(np.repeat(view[None, :], len(band), axis=0))
        if cells or self._margin_views.pop(k, None) is not None:
            if cells:
                self._margin_views[k] = (np.concatenate(cells), np.concatenate(views))
            self._behind_version += 1  # the views changed: _view_for looks again
        return out

    def _fill(self, k: int, shared: bool = False) -> int:
        """Mark the inside of recognised obstacle ``k`` occupied; returns the cells newly marked."""
        grid = self.world.grid
        shape = self.shapes[k]
        if not isinstance(shape, Circle) and self._shown_concave(k):
            return 0  # the pooled boundary shows a concave part: a convex fill would be wrong
        if isinstance(shape, Polygon) and not shared and not self._sides_seen(k, shape):
            return 0  # a side without sensed points: wait (retried while following k)
        if isinstance(shape, Circle):
            mask = circle_cells(grid.xc, grid.yc, shape, margin=shape.tol)
            self._filled_circles.add(k)  # the same mask every time: a repeat marks nothing
        elif self.cfg.recognition.polygon_fill == "vertices" or shared:
            mask = polygon_vertex_cells(grid.xc, grid.yc, shape)
        else:
            # Steps 5-6 read only the occupied cells round the polygon, and cells never stop
            # being occupied: with as many there as at the last fill, the fill is the last
            # one, already made.
            v = np.asarray(shape.vertices, dtype=float)
            (r0, r1), (c0, c1) = grid.cell_of(np.array([v.min(axis=0), v.max(axis=0)]))
            box = (slice(max(r0 - 1, 0), r1 + 2), slice(max(c0 - 1, 0), c1 + 2))
            ring = int(np.count_nonzero(self.map.m[box] == OCCUPIED))
            if self._polygon_ring.get(k) == ring:
                return 0
            self._polygon_ring[k] = ring
            mask = polygon_cells(self.map.m == OCCUPIED, grid.xc, grid.yc, shape)
        if self.own is not None and not shared:
            self.own.occupy_mask(mask)
        mask &= self.map.m != OCCUPIED
        self.knowledge.learnt(mask, self.env.now)
        self.filled |= mask
        return self.map.occupy_mask(mask)

    def pool_fill(self) -> None:
        """Fill from the pooled boundary points of every obstacle that gained some.

        Not in the paper (``docs/design.md``): ``recognition.arc_fit`` recognises
        a circle from a tight fit to a sensed arc; ``recognition.hull_fill``
        occupies the cells inside the convex hull of the points, which lies
        inside the obstacle when the points show it convex and closed
        (:func:`convex_evidence`); an obstacle with a point inside the hull never
        gets a hull fill.
        """
        rc = self.cfg.recognition
        grid = self.world.grid
        for k in self.boundary.obstacles:
            version = self.boundary.version.get(k, 0)
            if self._evaluated.get(k) == version:
                continue
            self._evaluated[k] = version
            pts = self.boundary.points(k)
            if rc.arc_fit and k not in self.shapes:
                extent = math.hypot(grid.nx * grid.cell, grid.ny * grid.cell)
                circle = arc_circle(pts, rc.arc_min_deg, rc.arc_fit_tol, rc.arc_max_gap, extent)
                if circle is not None:
                    self.shapes[k] = circle
                    cells = self._fill(k)
                    self._event("recognised", k, f"circle (arc fit) {cells} cells")
                    if rc.share_shapes:
                        self.radio.send(SHAPE, encode_shape(k, circle))
            if rc.hull_fill and not isinstance(self.shapes.get(k), Circle):
                if self._shown_concave(k):
                    continue  # a point inside the hull: never a hull fill
                others = [self.boundary.points(j) for j in self.boundary.obstacles if j != k]
                blockers = np.concatenate(others) if others else None
                closed = convex_evidence(
                    pts,
                    rc.hull_concave_tol,
                    rc.hull_max_gap,
                    blockers,
                    2 * self.cfg.control.d_o,
                    self.world.bounds if self.cfg.world.walls else None,
                )
                if not closed:
                    continue  # not closed yet, and no neighbour or wall faces the gap
                cells = self._mark(hull_cells(grid.xc, grid.yc, pts))
                if cells and k not in self._hull_logged:
                    self._hull_logged.add(k)
                    self._event("hull_fill", k, f"{cells} cells")

    def _sides_seen(self, k: int, shape: Polygon) -> bool:
        """Whether every side of ``shape`` has pooled points along it (``edge_max_gap``).

        Re-checked only when obstacle ``k`` gained points; once true it stays true.
        """
        if not self._pooled or k in self._seen_sides:
            return True
        version = self.boundary.version.get(k, 0)
        if self._sides_checked.get(k) == version:
            return False
        self._sides_checked[k] = version
        gap = self.cfg.recognition.edge_max_gap
        if edges_observed(shape.vertices, self.boundary.points(k), gap):
            self._seen_sides.add(k)
            return True
        return False

    def _shown_concave(self, k: int) -> bool:
        """Whether the pooled boundary points of obstacle ``k`` show it is not convex.

        Re-checked only when obstacle ``k`` gained points since the last check.
        """
        if k in self._concave:
            return True
        if not self._pooled or self.boundary is None:
            return False
        version = self.boundary.version.get(k, 0)
        if self._convex_checked.get(k) == version:
            return False
        self._convex_checked[k] = version
        if shows_concave(self.boundary.points(k), self.cfg.recognition.hull_concave_tol):
            self._concave.add(k)
            self._event("not_convex", k, "boundary point inside the hull")
            return True
        return False

    def _mark(self, mask: np.ndarray) -> int:
        """Occupy the cells of ``mask`` that this agent proved inside an obstacle."""
        if self.own is not None:
            self.own.occupy_mask(mask)
        mask = mask & (self.map.m != OCCUPIED)
        if not mask.any():
            return 0
        self.knowledge.learnt(mask, self.env.now)
        self.filled |= mask
        return self.map.occupy_mask(mask)

    def _event(self, kind: str, obstacle: int | None, detail: str = "") -> None:
        self.events.append(EventRecord(seconds(self.env.now), self.i, kind, obstacle, detail))

    def decide(self) -> None:
        """Check the recalculation criteria and, if one fires, choose a new target.

        The out-of-reach checks (:meth:`_blocked`) come first, so that a criterion
        that fires at every tick (e.g. too_close with nowhere else to go) cannot
        hide an agent that makes no progress.
        """
        if self._done and self._done_at == self._target_state():
            return  # nothing left to choose, and nothing changed since: hold position
        p = self.p
        neighbours = self.fresh_neighbours()
        if self.target is None:
            self._choose(targeting.START, neighbours)
            return
        blocked = self._blocked(seconds(self.env.now))
        if blocked is not None:
            self._set_aside()
            self._choose(blocked, neighbours)
            return
        decision = targeting.check(
            p,
            self.target,
            self._target_value(),
            seconds(self.env.now - self.target_since),
            neighbours,
            self.cfg.sensing.r_s,
            self.cfg.recalc,
        )
        if decision.reason is None:
            return
        if decision.swap_with is not None:
            theirs = neighbours[decision.swap_with].target
            if not self._settled_at(theirs):
                self._set_target(theirs.copy(), decision.reason)
                return
            # A swap would hand this agent a settled cell: choose anew instead.
        exclude = decision.exclude
        if decision.reason == targeting.TOO_CLOSE and self.cfg.recalc.too_close_memory > 0:
            # Discs excluded by too_close in the last too_close_memory seconds stay
            # excluded: with two conflicts the agent would otherwise flip between two
            # targets at every tick (U seed 23: 531 flips in 50 s).
            now = seconds(self.env.now)
            until = now + self.cfg.recalc.too_close_memory
            self._conflicts = [(q, u) for q, u in self._conflicts if u > now]
            self._conflicts += [(q.copy(), until) for q in exclude]
            exclude = tuple(q for q, _ in self._conflicts)
        self._choose(decision.reason, neighbours, exclude)

    def _blocked(self, now: float) -> str | None:
        """Why the current target is out of reach, or None (not in the paper).

        ``"lap"``: the navigator went once round an obstacle on this target;
        ``"unreachable"``: no progress_min of approach for progress_timeout;
        ``"stuck"``: the agent stayed within stuck_radius for stuck_window,
        stalled or oscillating in place.
        """
        rc = self.cfg.recalc
        p = self.p
        if np.hypot(*(p - self._anchor)) > rc.stuck_radius:
            self._anchor, self._anchor_t = p.copy(), now
        if self._done:
            self._lapped = False
            return None
        if self._lapped:
            self._lapped = False
            return "lap"
        d = float(np.hypot(*(p - self.target)))
        if d < self._best_d - rc.progress_min:
            self._best_d, self._best_t = d, now
        if rc.progress_timeout > 0 and now - self._best_t >= rc.progress_timeout:
            return "unreachable"
        if rc.stuck_window > 0 and now - self._anchor_t >= rc.stuck_window:
            self._anchor, self._anchor_t = p.copy(), now
            return "stuck"
        return None

    def _target_map(self) -> np.ndarray:
        """The map targeting reads: the agent's, its settled cells counted as identified.

        Settled cells (:meth:`enclosure_fill`, ``recognition.enclosure_settle``)
        are closed off by narrow mouths: no sensing from where an agent can go
        identifies them, so eq. (14) gives them no benefit. With
        ``targeting.open_first`` neither have the cells that :meth:`_closed_off`
        rules out, as long as unidentified cells are left in the region the agent
        can reach: they come after the open area, not never (the laps that trace
        a boundary for the fills go round them). The map itself keeps them
        unidentified.
        """
        closed = self._closed_off()
        if not self._settled and closed is None:
            return self.map.m
        m = self.map.m.copy()
        flat = m.reshape(-1)
        for idx in self._settled.values():
            flat[idx] = np.where(flat[idx] == UNIDENTIFIED, np.int8(IDENTIFIED), flat[idx])
        if closed is not None:
            reach, unsensable = closed
            open_ = m == UNIDENTIFIED
            if (open_ & reach).any():
                m[open_ & unsensable] = IDENTIFIED
        return m

    def _closed_off(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The region the agent's map shows it can reach, and the cells it cannot sense from it.

        ``targeting.open_first``: the reachable regions of :func:`regions_on_map`
        (its occupied cells at clearance d_o - ``reach_margin``: eq. 10 holds an
        agent about d_o off) that the agent is in, and the cells farther than r_s
        from them. Its own cell may lie a little inside that clearance, so the
        regions of the reachable cells within it count. None when no such cell is
        there (nothing is ruled out), or without the switch. Recomputed when the
        occupied cells or those regions change.
        """
        tc = self.cfg.targeting
        if not tc.open_first:
            return None
        grid = self.world.grid
        d = max(self.cfg.control.d_o - tc.reach_margin, 0.0)
        occupied = self.map.m == OCCUPIED
        count = int(np.count_nonzero(occupied))
        if self._regions[0] != count:
            self._regions = (count, regions_on_map(occupied, grid.cell, d))
        labels = self._regions[1]
        keep = np.unique(labels[grid.square(self.p, d + grid.cell)])
        keep = keep[keep > 0]
        key = (count, tuple(keep))
        if self._closed_cached[0] != key:
            closed = None
            if len(keep):
                reach = np.isin(labels, keep)
                closed = (reach, unsensable_from(reach, grid.cell, self.cfg.sensing.r_s))
            self._closed_cached = (key, closed)
        return self._closed_cached[1]

    def _target_state(self) -> tuple[int, int]:
        """What the choice of a target depends on beyond neighbours: map changes, settled cells."""
        return self.map.changes, sum(len(v) for v in self._settled.values())

    def _target_value(self) -> int:
        """The target cell's value for the known criterion, a settled cell counting as known.

        So does a cell that :meth:`_target_map` sets after others (``targeting.open_first``).
        """
        value = self.map.value_at(self.target)
        if value != UNIDENTIFIED:
            return value
        if self._settled_at(self.target):
            return IDENTIFIED
        closed = self._closed_off()
        if closed is not None:
            r, c = self.world.grid.cell_index(float(self.target[0]), float(self.target[1]))
            if closed[1][r, c] and self._target_map()[r, c] != UNIDENTIFIED:
                return IDENTIFIED
        return value

    def _view_for(self, q: np.ndarray) -> np.ndarray | None:
        """Where to sense the target cell holding ``q`` from: behind a mouth, or in a pocket.

        Of the cells a mouth narrower than 2 d_o closes off, those within r_s of
        a point of clearance d_o (the mouth's :func:`mouth_view`, or d_o out from
        the nearest sensed boundary point: :func:`sensed_from`) are not settled:
        an agent senses them from that point only, closer to the obstacle than
        circumnavigation's d_tan. The unidentified cells of a waiting corner
        chord's pocket (:meth:`_settle_pending`) and of a widened pocket
        (:meth:`_pockets`) are sensed from the corner's view.
        Cached per target and per update of the cells.
        """
        key = (self._target_count, self._behind_version)
        if self._view_cached[0] != key:
            r, c = self.world.grid.cell_index(float(q[0]), float(q[1]))
            i = r * self.world.grid.nx + c
            view = None
            for idx, views in [
                *self._behind.values(),
                *self._corner_views.values(),
                *self._margin_views.values(),
            ]:
                at = np.flatnonzero(idx == i)
                if len(at):
                    view = views[at[0]]
                    break
            self._view_cached = (key, view)
        return self._view_cached[1]

    def _settled_at(self, q: np.ndarray) -> bool:
        """Whether the cell holding point ``q`` is settled (``recognition.enclosure_settle``)."""
        if not self._settled:
            return False
        r, c = self.world.grid.cell_index(float(q[0]), float(q[1]))
        i = r * self.world.grid.nx + c
        return any(bool(np.isin(i, idx)) for idx in self._settled.values())

    def _set_aside(self) -> None:
        """Avoid the current target's disc for ``recalc.aside_time``."""
        now = seconds(self.env.now)
        self.aside.append((self.target.copy(), now + self.cfg.recalc.aside_time))

    def _choose(self, reason: str, neighbours: dict, exclude: tuple = ()) -> None:
        now = seconds(self.env.now)
        self.aside = [(q, until) for q, until in self.aside if until > now]
        exclude = tuple(exclude) + tuple(q for q, _ in self.aside)
        pos = np.array([r.p for r in neighbours.values()]).reshape(-1, 2)
        previous = self.target if self.target is not None else self.p
        new = targeting.select(
            self._target_map(),
            self.world.grid,
            self.p,
            previous,
            pos,
            self.cfg.sensing.r_s,
            self.cfg.targeting,
            np.array(exclude).reshape(-1, 2),
            self.cfg.recalc.too_close_factor * self.cfg.sensing.r_s,
        )
        if new is None:  # map complete: hold position
            new = self.p.copy()
            reason = "done"
        self._done = reason == "done"
        self._done_at = self._target_state() if self._done else None
        self._set_target(new, reason)

    def _set_target(self, target: np.ndarray, reason: str) -> None:
        # The progress clock restarts for a new goal: after a target was set aside, or
        # for one farther than the too-close radius from the last (a target re-chosen
        # next to the last one at every tick is the same goal, not progress).
        near = self.target is not None and float(np.hypot(*(target - self.target))) < (
            self.cfg.recalc.too_close_factor * self.cfg.sensing.r_s
        )
        if not near or reason in ("lap", "unreachable", "stuck"):
            self._best_d = float(np.hypot(*(self.p - target)))
            self._best_t = seconds(self.env.now)
        self.target = target
        self.target_since = self.env.now
        self.targets.append(
            TargetRecord(seconds(self.env.now), self.i, reason, float(target[0]), float(target[1]))
        )

    # -- navigation (Sec. 4.1, 4.4) ----------------------------------------------------------
    def controller(self):
        """SimPy process: choose what u_gamma tracks: the target (eq. 13) or p_tt (eqs. 19-22).

        The force laws themselves (eqs. 9-13, 21) are evaluated for all agents at
        once in the physics step (``Simulation.physics``), each row from that
        agent's own measurements and the reference set here.

        It steps every ``sim.control_period`` while its output can change: while
        circumnavigating, while an obstacle is within d_tan, or before the first
        target. Otherwise the reference is the fixed target and a step would
        change nothing (``Circumnavigator.step`` in TRACK mode with no obstacle
        within d_tan is the identity), so it sleeps until the target changes
        (:attr:`target`) or the physics sees an obstacle within d_tan
        (:meth:`wake`), and resumes at the next control instant: the reference
        it sets is the same, step for step, as if it had never slept.
        """
        env = self.env
        period = ticks(self.cfg.sim.control_period)
        state, i, nav = self.state, self.i, self.nav
        sensors = self.sensors
        obstacles = len(np.flatnonzero(self.world.ident != WALL)) > 0
        d_tan = self.cfg.circumnavigation.d_tan
        leave_clear = self.cfg.circumnavigation.leave_clear
        # circumnavigation.stick: the contact column of each obstacle, and how near the
        # followed one must stay to be followed on.
        column = {int(k): j for j, k in enumerate(self.world.ident) if k != WALL}
        stick = self.cfg.circumnavigation.stick
        leave_other = self.cfg.circumnavigation.leave_other
        free_side = self.cfg.circumnavigation.free_side
        r_s = self.cfg.sensing.r_s
        yield at_phase(env, CONTROL)
        while True:
            target = self._target if self._target is not None else self.p
            views = self._behind or self._corner_views or self._margin_views
            view = self._view_for(target) if views else None
            if view is not None:
                target = view  # behind a narrow mouth or in a pocket: sensed from its view
                if not self._line_occupied(self.p, view):
                    if nav is not None:
                        nav.release()  # closer than d_tan is the point: no circumnavigation
                    state.tangential[i] = False
                    state.ref[i] = view  # in the open: straight there, d_o from the boundary
                    yield until_next(env, period, CONTROL)
                    continue
            if nav is not None and obstacles:
                c = sensors.contact
                k = int(sensors.nearest[i])
                if stick and nav.mode != TRACK and nav.obstacle in column:
                    j = column[nav.obstacle]
                    if j != k and c.distance[i, j] < r_s:
                        k = j  # the followed obstacle, though another is nearer
                near = float(c.distance[i, k]) < nav.following
                rounding = nav.mode == ROUND
                # One map check of the line to the target serves both switches.
                occupied = ((leave_clear and rounding) or (free_side and near)) and (
                    self._line_occupied(self.p, target)
                )
                if leave_clear:
                    nav.path_blocked = (
                        rounding
                        and occupied
                        and (not leave_other or self._line_crosses(nav.obstacle, target))
                    )
                if free_side:
                    nav.line_clear = near and not occupied
                event = nav.step(
                    self.p,
                    self.v,
                    target,
                    c.point[i, k],
                    float(c.distance[i, k]),
                    int(c.ident[k]),
                    seconds(env.now),
                )
                if event is not None:
                    self._event(f"circumnavigation_{event}", nav.obstacle)
                    if event == "lap":
                        self._lapped = True
                state.tangential[i] = nav.active
                state.ref[i] = nav.p_tt if nav.active else target
                busy = nav.mode != TRACK or sensors.nearest_distance[i] < d_tan
            else:
                state.ref[i] = target
                busy = False
            if busy or self._target is None:
                yield until_next(env, period, CONTROL)
                continue
            self._sleep = env.event()
            now = yield self._sleep
            self._sleep = None
            if now and env.now % period == 0:
                yield at_phase(env, CONTROL)
            else:
                yield until_next(env, period, CONTROL)

    def _line_crosses(self, k: int | None, target: np.ndarray) -> bool:
        """Whether the segment from the agent to ``target`` passes within a cell of obstacle k.

        Of obstacle k's pooled boundary points (``circumnavigation.leave_other``):
        the line to a target behind the obstacle being rounded crosses its
        sensed side, the line to a target behind another obstacle need not.
        """
        pts = self.boundary.points(k) if k is not None else np.zeros((0, 2))
        if len(pts) == 0:
            return True  # nothing sensed of it: as without the switch
        target = np.asarray(target, dtype=float)
        return bool((segment_distances(pts, self.p, target) < self.world.grid.cell).any())

    def _line_occupied(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Whether M_i has an occupied cell on the segment a-b (sampled every half cell)."""
        grid = self.world.grid
        ax, ay, bx, by = float(a[0]), float(a[1]), float(b[0]), float(b[1])
        n = max(2, int(math.hypot(bx - ax, by - ay) / (0.5 * grid.cell)) + 1)
        m = self.map.m
        return segment_occupied(m, grid.x0, grid.y0, grid.cell, ax, ay, bx, by, n, OCCUPIED)

    # -- radio ----------------------------------------------------------------------------------
    def beacons(self):
        """SimPy process: broadcast position and target every beacon period (if it has a radio)."""
        if not getattr(self.radio, "enabled", True):
            return
        period = ticks(self.cfg.comm.beacon_period)
        yield at_phase(self.env, SEND)
        while True:
            target = self.target if self.target is not None else self.p
            self.radio.send(BEACON, encode_beacon(seconds(self.env.now), self.p, target))
            yield until_next(self.env, period, SEND)

    def map_exchange(self):
        """SimPy process: send each neighbour heard recently what it is not known to have."""
        comm = self.cfg.comm
        period = ticks(comm.map_period)
        refresh = ticks(comm.full_refresh_period) if comm.full_refresh_period > 0 else None
        timeout = ticks(self.cfg.recalc.neighbour_timeout)
        yield until_next(self.env, period, SEND)
        while True:
            now = self.env.now
            for j in sorted(self._heard):
                if now - self._heard[j] > timeout:
                    continue
                self.send_map(j, now, refresh)
            yield until_next(self.env, period, SEND)

    def boundary_exchange(self):
        """SimPy process: send the boundary points, chords and mouths on (not in the paper).

        ``recognition.boundary_policy = 'broadcast'``: each item goes out once
        from each agent that learns it (an item heard again is not new), so
        the pooled contour spreads over several hops with ``comm.relay`` and
        no message is repeated; a teammate out of range then never gets it.
        ``'delta'``: as :meth:`map_exchange`, each neighbour heard within
        ``recalc.neighbour_timeout`` gets the items past its cursor in the
        stores' outboxes, so one who comes back into range catches up.
        ``'catch_up'``: the broadcast, and a neighbour heard again after a
        silence (or for the first time) gets as one unicast what it missed
        (:meth:`_catch_up_peers`).
        """
        period = ticks(self.cfg.recognition.boundary_period)
        delta = self._delta_boundary
        timeout = ticks(self.cfg.recalc.neighbour_timeout)
        yield until_next(self.env, period, SEND)
        while True:
            if self._catch_up:
                self._catch_up_peers(timeout)
                self._send_boundary(self._broadcast, self._concave_news, None)
                self._sent_at.append((self.env.now, tuple(dict(c) for c in self._broadcast)))
            elif delta:
                now = self.env.now
                for j in sorted(self._heard):
                    if now - self._heard[j] <= timeout:
                        told = self._told_concave.setdefault(j, set())
                        news = self._concave - told
                        told |= news
                        self._send_boundary(self._peer_cursors(j), news, j)
            else:
                self._send_boundary(self._broadcast, self._concave_news, None)
            yield until_next(self.env, period, SEND)

    def _catch_up_peers(self, timeout: int) -> None:
        """Send each neighbour back in contact what went out while it was not ('catch_up').

        A peer heard within ``timeout`` is taken to receive each broadcast. One
        that falls silent is taken to hold the broadcasts sent up to when it
        was last heard (its cursors are kept from then); when it is heard
        again, or heard for the first time, it gets one unicast of every item
        past those cursors that was already broadcast (the broadcast that
        follows brings the rest), with the not-convex bit of every obstacle
        shown not convex. A lost copy is not resent, as with ``'broadcast'``.
        """
        now = self.env.now
        for j in sorted(self._heard):
            heard = self._heard[j]
            if now - heard <= timeout:
                if j not in self._in_step:
                    lag = self._lagging.pop(j, None) or ({}, {}, {})  # new: everything
                    lag = tuple(dict(c) for c in lag)  # the snapshots stay as they are
                    # Up to what was broadcast already: the broadcast next brings the rest.
                    self._send_boundary(lag, set(self._concave), j, self._broadcast)
                    self._in_step.add(j)
            elif j in self._in_step:
                self._in_step.discard(j)
                self._lagging[j] = next(
                    (c for t, c in reversed(self._sent_at) if t <= heard), ({}, {}, {})
                )
        # A peer falls out of step at most ``timeout`` + a period after it was last heard.
        horizon = now - timeout - 2 * ticks(self.cfg.recognition.boundary_period)
        while len(self._sent_at) > 1 and self._sent_at[1][0] <= horizon:
            del self._sent_at[0]

    def _peer_cursors(self, j: int) -> tuple[dict, dict, dict]:
        """Peer j's cursors into the boundary, chord and mouth outboxes ('delta')."""
        cursors = self._cursors.get(j)
        if cursors is None:
            cursors = self._cursors[j] = ({}, {}, {})
        return cursors

    def _send_boundary(
        self,
        cursors: tuple[dict, dict, dict],
        news: set[int],
        dest: int | None,
        until: tuple[dict, dict, dict] = (None, None, None),
    ) -> None:
        """Send the items past ``cursors`` (points, chords, mouths; moved on) to dest (None: all).

        Up to the cursors ``until`` (default: to the end of the outboxes).

        Points go in as few payloads as fit (:func:`encode_boundary`), with the
        not-convex bit of their obstacle; an obstacle of ``news`` (newly shown
        not convex; emptied) with no point to carry the bit gets an empty
        payload. A chord or a mouth is one message of three points, never split.
        """
        points, chords, mouths = cursors
        fresh = self.boundary.take_since(points, until[0])
        for k in news - set(fresh):  # news with no point to carry it
            fresh[k] = np.zeros((0, 2))
        news.clear()
        for k, pts in sorted(fresh.items()):
            flag = k in self._concave
            for payload in encode_boundary(k, pts, self.radio.max_payload, flag):
                self.radio.send(BOUNDARY, payload, dest=dest)
        if not self._share_chords:
            return
        for offset, store, cursor, end in (
            (CHORD_ID, self.chords, chords, until[1]),
            (MOUTH_ID, self.mouths, mouths, until[2]),
        ):
            for k, tris in sorted(store.take_since(cursor, end).items()):
                for tri in tris:
                    for payload in encode_boundary(k + offset, tri, self.radio.max_payload):
                        self.radio.send(BOUNDARY, payload, dest=dest)

    def _learn(self, store, k: int, items: np.ndarray, cursor: dict[int, int] | None) -> None:
        """Add received items of obstacle k to ``store``; the sender is known to have them.

        With ``cursor`` (the sender's, 'delta'): when the sender had every item
        before these, the items these add are not sent back to it.
        """
        before = store.outbox.size(k)
        store.add(k, items, relay=self.cfg.comm.relay)
        if cursor is not None and cursor.get(k, 0) == before:
            cursor[k] = store.outbox.size(k)

    def send_map(self, j: int, now: int, refresh: int | None) -> None:
        """Encode and queue the map message for peer ``j`` (delta or full, ``comm.map_policy``).

        What is sent is M_i, or with ``comm.relay = false`` only the cells this
        agent sensed or filled itself. The message is the bounding box (rows and
        columns) of the cells j lacks. A message larger than ``radio.mtu`` goes
        as several packets of row bands (:func:`encode_map_packets`).
        """
        src = self.map if self.own is None else self.own
        view = self._view(j)
        full = self.cfg.comm.map_policy == "full" or (
            refresh is not None and now - self._last_full.get(j, -refresh) >= refresh
        )
        # After every exchange the view holds all of M_i, so only cells changed since then
        # can be new to j: compare the tiles changed since, not the whole grid (same delta).
        # Before the first exchange (and for a full map): every tile the map ever changed.
        since = self._compared.get(j, 0)
        self._compared[j] = src.changes
        if full:
            since = 0
            self._last_full[j] = now
        delta = src.delta_since(view, since, tell_all=full)  # also joins it into the view
        if delta is None:
            return
        region, r0, k0 = delta
        packets = encode_map_packets(region, r0, self.radio.max_payload, first_col=k0)
        for k, payload in enumerate(packets):
            self.radio.send(MAP, payload, dest=j, part=k, parts=len(packets))

    def _view(self, j: int) -> PeerView:
        """What peer j is known to have (created empty on first use)."""
        view = self.peer_view.get(j)
        if view is None:
            view = self.peer_view[j] = PeerView(self.map.m.shape)
        return view

    def receive(self):
        """SimPy process: handle each delivered message.

        It waits on the inbox (a ``simpy.Store``) and, once woken, also handles
        the messages delivered in the meantime, in their order of arrival: a
        message handler changes only this agent's state, so one wake per batch
        gives what one wake per message gives.
        """
        items = self.inbox.items
        while True:
            get = self.inbox.get()
            try:
                msg = yield get
            except simpy.Interrupt:
                get.cancel()  # leave no pending request in the inbox
                raise
            self.handle(msg)
            while items:
                self.handle(items.pop(0))

    def handle(self, msg: Message) -> None:
        """Take one delivered message: beacons update the neighbour table, maps join M_i."""
        self._heard[msg.sender] = self.env.now
        if msg.kind == BEACON:
            t, p, target = decode_beacon(msg.payload)
            old = self.neighbours.get(msg.sender)
            if old is None or old.t <= t:
                self.neighbours[msg.sender] = targeting.Report(t, p, target)
        elif msg.kind == SHAPE:
            k, shape = decode_shape(msg.payload)
            if k not in self.shapes:
                self.shapes[k] = shape
                self._fill(k, shared=True)
                self._event("shape_received", k, f"from agent {msg.sender}")
        elif msg.kind == BOUNDARY:
            k, pts, not_convex = decode_boundary(msg.payload)
            cursors = self._peer_cursors(msg.sender) if self._delta_boundary else None
            if k >= CHORD_ID and self._share_chords:  # a chord or a mouth: three points
                store, offset, part = (
                    (self.mouths, MOUTH_ID, 2) if k >= MOUTH_ID else (self.chords, CHORD_ID, 1)
                )
                if len(pts) == 3:
                    self._learn(store, k - offset, pts, None if cursors is None else cursors[part])
                return
            self._learn(self.boundary, k, pts, None if cursors is None else cursors[0])
            if not_convex and cursors is not None:  # 'delta': the sender needs no news of k
                self._told_concave.setdefault(msg.sender, set()).add(k)
            if not_convex and k not in self._concave:
                self._concave.add(k)
                if self.cfg.comm.relay:  # passed on like the points
                    self._concave_news.add(k)
                self._event("not_convex", k, f"from agent {msg.sender}")
        elif msg.kind == MAP:
            rows, cols, region = decode_map(msg.payload)
            # The sender has everything it sent: no need to send it back (its view).
            self.map.merge(region, rows, cols, also=self._view(msg.sender))
