"""Typed, frozen configuration: the paper's Table 1 as defaults.

A scenario is a TOML file whose tables mirror the dataclasses below
(``[world]``, ``[agents]``, ``[sim]``, ...). Unknown keys, wrong types and
out-of-range values raise :class:`ConfigError` naming the key, the value and
what is allowed. ``--set KEY=VALUE`` overrides take any key in dotted form.

Every field carries a one-line doc (``metadata["doc"]``); ``des-swarm keys``
prints them as the reference table that the README shows.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
import tomllib
import types
import typing
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w


class ConfigError(ValueError):
    """A configuration value was refused; the message names key, value and what is allowed."""


class ExternalError(RuntimeError):
    """Something outside des_swarm failed as can be expected (an unreachable scheduler).

    The command line prints its one-line message and exits with status 1.
    """


TICK = 1e-6
"""The clock's resolution (s): simulated time is kept in integer microseconds (clock.py)."""

MAX_DURATION = 1e9
"""Longest duration a key may hold (s): 1e15 ticks, still exact in a float (< 2**53)."""

MAX_MAGNITUDE = 1e15
"""Largest magnitude of any finite number in a scenario (m, bit/s, gains, ...)."""

MAX_AGENTS = 10_000
"""Largest team; each agent keeps its own map, so the memory bound below applies too."""

MAX_CELLS = 2**24
"""Largest map (cells): 16.8 M cells, e.g. 4096 x 4096."""

MAX_AGENT_CELLS = 2**28
"""Largest ``cells x agents.count``: every agent holds an int8 map and a bool fill mask,
so this bounds the team's maps near 0.5 GiB."""


def _f(
    default: Any,
    doc: str,
    check: Callable[[Any], bool] | None = None,
    allowed: str = "",
    *,
    inf: bool = False,
):
    """A config field with a doc line, an optional range check and whether inf is meaningful.

    Every number must be finite and of magnitude <= :data:`MAX_MAGNITUDE` unless
    ``inf`` is set (then ``inf`` itself is also accepted, e.g. an unlimited bandwidth).
    """
    return field(
        default=default, metadata={"doc": doc, "check": check, "allowed": allowed, "inf": inf}
    )


def _is_tick_multiple(x: float) -> bool:
    """Whether ``x`` seconds is a whole number of ticks (to float precision)."""
    n = x / TICK
    return abs(n - round(n)) <= max(1e-3, 4 * math.ulp(n))


def duration_ok(x: float, zero: bool = False, exact: bool = False) -> bool:
    """A duration the clock can schedule: in [1 µs, 1e9 s]; it is rounded to whole µs.

    ``zero``: 0 is also accepted (the key's "off" value). ``exact``: the value must
    be a whole number of microseconds already (``sim.dt``, whose float value the
    integrator uses, must equal the step the clock schedules).
    """
    if zero and x == 0:
        return True
    if not TICK <= x <= MAX_DURATION:
        return False
    return _is_tick_multiple(x) if exact else True


_DURATION = f"a duration in [1e-06, {MAX_DURATION:g}] s (the clock's tick is 1 µs)"


def _dur(default: float, doc: str, zero: bool = False, exact: bool = False):
    """A duration field: at least one tick of the clock, optionally 0 = off."""
    return _f(
        default,
        doc,
        lambda x: duration_ok(x, zero=zero, exact=exact),
        ("0 or " if zero else "")
        + (
            _DURATION.replace("a duration", "a whole number of microseconds")
            if exact
            else _DURATION
        ),
    )


_pos = (lambda x: x > 0, "a number > 0")
_nonneg = (lambda x: x >= 0, "a number >= 0")
_unit = (lambda x: 0 <= x <= 1, "a number in [0, 1]")
_open_unit = (lambda x: 0 < x < 1, "a number in (0, 1)")
_length = (lambda x: 1e-6 <= x, "a length >= 1e-06 m")
_eps = (lambda x: 1e-6 <= x < 1, "a number in [1e-06, 1)")
_bump = (lambda x: 0 < x <= 0.999, "a number in (0, 0.999]")


_READY = False


class _Section:
    """Base of the config sections: ``__post_init__`` coerces and checks every field.

    The same metadata drives the TOML loader, so ``RadioConfig(loss=5.0)`` from Python
    raises the :class:`ConfigError` that ``--set radio.loss=5`` gives on the command line.
    """

    def __post_init__(self) -> None:
        if not _READY:  # the module's own constants, built while it is imported
            return
        prefix = _SECTION_NAMES.get(type(self), type(self).__name__)
        hints = _hints(type(self))
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            value = getattr(self, f.name)
            key = f"{prefix}.{f.name}"
            new = _check_field(hints[f.name], f.metadata, value, key)
            if new is not value:
                object.__setattr__(self, f.name, new)


@dataclass(frozen=True)
class ObstacleSpec(_Section):
    """One obstacle: ``kind = "circle"`` with center and radius, or ``"polygon"`` with vertices.

    A polygon is any simple polygon, convex or not, its vertices in order in
    either direction; edge k joins vertex k to vertex k + 1 (and the last to the first).
    """

    kind: str
    center: tuple[float, float] | None = None
    radius: float | None = None
    vertices: tuple[tuple[float, float], ...] | None = None


PAPER_OBSTACLES = (
    ObstacleSpec(
        kind="polygon", vertices=((-34.0, 6.0), (-10.0, 10.0), (-14.0, 32.0), (-36.0, 28.0))
    ),
    ObstacleSpec(kind="circle", center=(18.0, -16.0), radius=11.0),
)
"""The paper's Sec. 5 scene: one convex polygon and one circle. The paper gives no
coordinates; these are sized so that an agent held at d_o = 6 with r_s = 10 cannot
sense their insides (inradius > r_s - d_o), as in Fig. 6."""


@dataclass(frozen=True)
class WorldConfig(_Section):
    """The exploration area (EA) and its obstacles (paper Sec. 5)."""

    x_range: tuple[float, float] = _f((-50.0, 50.0), "EA extent in x (m)")
    y_range: tuple[float, float] = _f((-50.0, 50.0), "EA extent in y (m)")
    cell_size: float = _f(1.0, "side of a map cell (m)", *_pos)
    walls: bool = _f(
        True, "treat the EA boundary as known walls (false: the paper's unbounded agents)"
    )
    obstacles: tuple[ObstacleSpec, ...] = _f(
        PAPER_OBSTACLES,
        "[[world.obstacles]] tables: circles and simple polygons (convex or not)",
    )


@dataclass(frozen=True)
class AgentsConfig(_Section):
    """The team (paper Sec. 5: n = 3, random start, zero velocity)."""

    count: int = _f(
        3,
        "number of agents n",
        lambda x: 1 <= x <= MAX_AGENTS,
        f"an integer in [1, {MAX_AGENTS}]",
    )
    start: tuple[tuple[float, float], ...] | None = _f(
        None, "explicit start positions [[x, y], ...] (default: random in free space)"
    )
    start_clearance: float = _f(6.0, "min distance of a random start from obstacles (m)", *_nonneg)
    start_separation: float = _f(12.0, "min distance between random starts (m)", *_nonneg)


@dataclass(frozen=True)
class SimConfig(_Section):
    """Time keeping and stopping."""

    seed: int = _f(
        0,
        "seed of the run (placement and radio streams are spawned from it)",
        lambda x: x >= 0,
        "an integer >= 0",
    )
    dt: float = _dur(
        0.01,
        "physics step (s), whole microseconds; below the stability bound of the gains "
        "(docs/design.md)",
        exact=True,
    )
    t_max: float = _dur(120.0, "end of the run (s) if the map is not complete before")
    control_period: float = _dur(0.01, "controller period (s); must be a multiple of dt")
    stop_at_full: bool = _f(True, "stop once every cell is identified or occupied")
    allow_unstable: bool = _f(
        False, "accept a dt beyond the integrator's stability bound (with a warning)"
    )


@dataclass(frozen=True)
class SensingConfig(_Section):
    """Range sensing and the information map (Sec. 4.2)."""

    r_s: float = _f(10.0, "sensing range r_s (m), Table 1", *_pos)
    period: float = _dur(0.05, "sensing-loop period (s): map update, recognition, criteria")
    neighbour_range: float = _f(
        12.0,
        "range at which an agent measures neighbours for collision avoidance (m); "
        "default d_a so that the whole repulsive field of eq. 11 is seen",
        *_nonneg,
    )


@dataclass(frozen=True)
class ControlConfig(_Section):
    """Potential-field control, eqs. 9-13 and Table 1."""

    d_a: float = _f(12.0, "safe inter-agent distance d_a (m)", *_length)
    d_o: float = _f(6.0, "safe obstacle distance d_o (m)", *_length)
    h_alpha: float = _f(0.2, "bump parameter h_alpha of eq. 11", *_bump)
    h_beta: float = _f(0.9, "bump parameter h_beta of eqs. 10, 12", *_bump)
    epsilon: float = _f(0.08, "sigma-norm parameter epsilon (eq. 3)", *_eps)
    adjacency_range: float = _f(
        12.0, "r of eq. 5 (m): range of the velocity-consensus weight a_ij; default d_a", *_length
    )
    c1_alpha: float = _f(60.0, "c_1^alpha", *_pos)
    c1_beta: float = _f(60.0, "c_1^beta", *_pos)
    c1_gamma: float = _f(30.0, "c_1^gamma", *_pos)
    c2_alpha: float | None = _f(None, "c_2^alpha (default 2 sqrt(c_1^alpha))", *_pos)
    c2_beta: float | None = _f(None, "c_2^beta (default 2 sqrt(c_1^beta))", *_pos)
    c2_gamma: float | None = _f(None, "c_2^gamma (default 2 sqrt(c_1^gamma))", *_pos)
    u_max: float = _f(8.0, "bound on |u_gamma| (m/s^2), Sec. 5", *_pos)


@dataclass(frozen=True)
class TargetingConfig(_Section):
    """Anti-flocking target selection, eqs. 14-16."""

    kappa1: float = _f(0.04, "kappa_1 of eq. 15", *_nonneg)
    kappa2: float = _f(0.01, "kappa_2 of eq. 15", *_nonneg)
    rho_gamma: float = _f(0.2, "rho_gamma of eq. 14", *_unit)
    open_first: bool = _f(
        False,
        "cells farther than r_s from the region the agent's own map shows it can reach "
        "(its unknown cells taken for free, at clearance d_o - reach_margin from its "
        "occupied cells) come after that region's unidentified cells: the open area "
        "first, then insides closed off by a traced boundary or a mouth too narrow to "
        "enter (not in the paper; docs/design.md)",
    )
    reach_margin: float = _f(
        1.0, "open_first: how much closer than d_o (m) a reachable cell may lie", *_nonneg
    )


@dataclass(frozen=True)
class RecalcConfig(_Section):
    """When an agent abandons its target (Ganganath et al. 2016, docs/design.md)."""

    in_range: bool = _f(True, "recalculate when the target is within in_range_factor * r_s")
    in_range_factor: float = _f(1.0, "multiple of r_s for in_range", *_nonneg)
    known: bool = _f(True, "recalculate when the target cell became known (sensed or merged)")
    too_close: bool = _f(True, "recalculate when a neighbour's target is too close to ours")
    too_close_factor: float = _f(
        1.0, "multiple of r_s for too_close (also the excluded disc)", *_nonneg
    )
    too_close_memory: float = _f(
        0.0,
        "too_close: a neighbour's target disc it excluded stays excluded this long (s), so "
        "two conflicts cannot send the agent back and forth at every tick; 0 = the paper "
        "(1 ends that flip, but completed fewer non-convex runs: docs/design.md)",
        *_nonneg,
    )
    crossed: bool = _f(True, "swap targets with a neighbour when each is closer to the other's")
    period: float = _dur(
        0.0, "periodic fallback (s): recalculate at least this often; 0 = off", zero=True
    )
    neighbour_timeout: float = _dur(
        1.0, "a neighbour report older than this (s) is ignored by targeting"
    )
    progress_timeout: float = _f(
        30.0,
        "a target the agent has come no closer to (by progress_min) for this long (s) is "
        "unreachable: set aside for aside_time; 0 = off (the paper)",
        *_nonneg,
    )
    progress_min: float = _f(1.0, "approach (m) that counts as progress to the target", *_pos)
    aside_time: float = _f(
        60.0,
        "how long (s) a set-aside target's disc (too_close_factor * r_s) is avoided",
        *_pos,
    )
    stuck_window: float = _f(
        10.0,
        "an agent that stays within stuck_radius for this long (s), stalled or oscillating, "
        "sets its target aside; 0 = off (the paper)",
        *_nonneg,
    )
    stuck_radius: float = _f(3.0, "radius (m) of the stuck detector", *_pos)


@dataclass(frozen=True)
class CircumnavigationConfig(_Section):
    """Tangential circumnavigation, Sec. 4.4 and Table 1."""

    enabled: bool = _f(True, "follow obstacle surfaces within d_tan (eqs. 19-23)")
    d_tan: float = _f(7.0, "activation distance d_tan (m), r_s > d_tan > d_o", *_pos)
    delta_deg: float = _f(20.0, "rotation delta at an extremity (deg), eq. 22", *_pos)
    omega_deg: float = _f(10.0, "tolerance omega for leaving (deg), eq. 23", *_pos)
    c_n: float = _f(4.0, "strength c_n of the tangential pull, eq. 21", *_pos)
    reach: float = _f(0.7, "distance at which a temporary target counts as reached (m)", *_pos)
    keep_sense: bool = _f(
        True, "turn the same way round an obstacle met before (false: sign of beta each time)"
    )
    stall_time: float = _f(
        5.0,
        "reverse the turning sense after this long (s) below stall_speed while "
        "circumnavigating; 0 = never (the paper)",
        *_nonneg,
    )
    stall_speed: float = _f(0.5, "speed (m/s) below which a circumnavigating agent stalls", *_pos)
    lap_release: bool = _f(
        True,
        "after a full lap round one obstacle (bearing turned 360 deg) without reaching the "
        "target, set the target aside and leave the obstacle (false: the paper)",
    )
    lap_across: bool = _f(
        False,
        "lap_release: each obstacle's lap count runs for the whole circumnavigation, across "
        "switches to another obstacle and back (a figure of eight ends in a lap); false: "
        "the count restarts at each switch",
    )
    leave_clear: bool = _f(
        True,
        "leave an extremity (eq. 23) only when the agent's map shows no occupied cell on "
        "the straight line to the target (false: the paper)",
    )
    enter_bays: bool = _f(
        False,
        "follow into a bay whose mouth (a jump of the closest point from a vertex) is between "
        "2 d_o and 2 d_tan wide, at the lower distance max(d_o + bay_margin, w / 2 - "
        "bay_margin) until back out over the mouth (false: such a bay is skipped)",
    )
    bay_margin: float = _f(0.3, "margin (m) of the following distance in a bay (enter_bays)", *_pos)
    leave_other: bool = _f(
        True,
        "leave_clear: only the followed obstacle keeps an agent rounding it (the line to the "
        "target passes within a cell of that obstacle's pooled boundary points); a line "
        "blocked by another obstacle alone lets it leave by eq. 23 (false: any occupied cell)",
    )
    free_side: bool = _f(
        True,
        "no surface following (eqs. 19-22) while the target lies on the agent's side of the "
        "tangent at the closest point and the agent's map shows no occupied cell on the "
        "straight line to it: the target is tracked (eq. 13); false: the paper, which "
        "follows every obstacle within d_tan",
    )
    stick: bool = _f(
        False,
        "go on following the obstacle being circumnavigated while its closest point is within "
        "r_s, though another is nearer (a gap under 2 d_tan between two obstacles); false: "
        "the nearest obstacle, as in the paper",
    )


CORNER_MIN_TURN_DEG = 20.0
"""A turn between difference vectors from this (deg) on is a corner, not a curve step."""


@dataclass(frozen=True)
class RecognitionConfig(_Section):
    """Obstacle recognition, Sec. 4.3 and Appendix A."""

    enabled: bool = _f(True, "recognise circles and polygons and fill their insides (Sec. 4.3)")
    polygon_fill: str = _f(
        "paper",
        "'paper': cells enclosed by occupied cells in x and y (step 6); "
        "'vertices': cells inside the vertex polygon",
        lambda x: x in ("paper", "vertices"),
        "'paper' or 'vertices'",
    )
    circle_min_rotation_deg: float = _f(
        360.0,
        "tangent rotation (deg) before a circle is accepted; 0 = the paper's three quadrant "
        "transitions alone",
        *_nonneg,
    )
    min_step: float = _f(
        0.05,
        "the closest point must move this far (m) to give a difference vector (eq. 17); "
        "slower drift, e.g. while the agent moves along the normal, carries no direction",
        *_pos,
    )
    straight_tol_deg: float = _f(
        0.5, "difference vectors closer than this are one side (deg)", *_pos
    )
    curve_min_turn_deg: float = _f(
        0.02,
        "a turn above this between difference vectors counts as curving (deg)",
        lambda x: 0 < x < CORNER_MIN_TURN_DEG,
        f"a number in (0, {CORNER_MIN_TURN_DEG:g}) (turns from {CORNER_MIN_TURN_DEG:g} deg on "
        "are corners)",
    )
    max_step: float = _f(
        math.inf,
        "a jump of the closest point longer than this (m) marks a non-convex obstacle",
        *_pos,
        inf=True,
    )
    share_shapes: bool = _f(False, "also broadcast a recognised shape as a compact 'shape' message")
    hull_fill: bool = _f(
        True,
        "occupy the cells inside the convex hull of an obstacle's sensed boundary points "
        "(own and received); false: the paper",
    )
    hull_concave_tol: float = _f(
        0.05,
        "hull_fill: a boundary point this far (m) inside the hull of the points shows the "
        "obstacle is not convex: no hull fill for it, ever",
        *_pos,
    )
    hull_max_gap: float = _f(
        2.0,
        "hull_fill: fill only when no hull side has a stretch longer than this (m) without a "
        "sensed point (an open trace, or the mouth of a bay or a notch: keep it below the "
        "narrowest notch, as enclosure_max_gap), unless another obstacle's boundary or the "
        "area's edge lies within 2 d_o of it; inf = the convex hull always",
        *_pos,
        inf=True,
    )
    arc_fit: bool = _f(
        True,
        "recognise a circle from a sensed arc by a least-squares fit, accepted only when "
        "tight (arc_*); false: the paper",
    )
    arc_min_deg: float = _f(90.0, "arc (deg) the points must cover for arc_fit", *_pos)
    arc_fit_tol: float = _f(
        0.01, "arc_fit: largest distance (m) of a point from the fitted circle", *_pos
    )
    arc_max_gap: float = _f(
        1.5, "arc_fit: longest stretch (m) of the covered arc without a point", *_pos
    )
    edge_max_gap: float = _f(
        3.0,
        "the paper's polygon fill waits until every side of the recognised polygon has "
        "pooled boundary points along it with no stretch longer than this (m): a side "
        "closed across a notch's mouth has none; inf = the paper",
        *_pos,
        inf=True,
    )
    jump_test: bool = _f(
        True,
        "an obstacle whose closest point moves farther than the agent between two samples "
        "is not convex (the closest point of a convex set is non-expansive): no convex "
        "fill for it; false: the paper",
    )
    enclosure_fill: bool = _f(
        True,
        "an obstacle shown not convex or irregular: fill what its pooled boundary points "
        "(joined up to enclosure_max_gap) and its concave-corner chords enclose; false: left "
        "unidentified",
    )
    enclosure_settle: bool = _f(
        True,
        "enclosure_fill: unidentified cells that a loop closes only with narrow mouths (jumps "
        "of the closest point shorter than 2 d_o, which no agent can pass) stop being targets: "
        "an obstacle's inside or a notch too narrow to enter; never filled. false: targets",
    )
    settle_views: bool = _f(
        True,
        "enclosure_settle: of the cells narrow mouths close off, those within r_s of a point "
        "an agent can reach (a mouth's view, d_o from both corners, or d_o out from the "
        "nearest sensed boundary point, within r_s - d_o) stay targets, tracked straight to "
        "that point; false: all settled",
    )
    chord_pocket_known: bool = _f(
        True,
        "enclosure_fill: a concave-corner jump whose corner lies farther than r_s from the "
        "agent still gives a chord when every cell of the chord's pocket is identified on its "
        "map (sensed by anyone); false: only a corner within r_s of the agent at the jump",
    )
    corner_views: bool = _f(
        True,
        "chord_pocket_known: a corner chord refused because its pocket is not yet identified "
        "waits, the pocket's unidentified cells are tracked straight to the corner's view (d_o "
        "from both sides, closer than d_tan), and the chord counts once the pocket is "
        "identified; false: only at the jump",
    )
    pocket_margin: float = _f(
        1.0,
        "enclosure_fill: cells within this distance (m) of a corner chord's pocket (the "
        "triangle of the chord and the two sides' lines' corner) are not filled either, "
        "unless both sides are measured straight (straight_side): a side may bend away "
        "from the free space beyond its last foot; 0 = the triangle",
        lambda x: x >= 0,
        "a distance >= 0 m",
    )
    straight_side: float = _f(
        3.0,
        "pocket_margin: a side counts as straight when the pooled points this far (m) "
        "behind its foot lie within 0.05 m of its line",
        lambda x: x > 0,
        "a length > 0 m",
    )
    chord_one_foot: bool = _f(
        True,
        "enclosure_fill: a concave-corner jump gives a chord when each side shows one foot of "
        "the closest point and a second sample on that foot's line, with no jump between "
        "them (an agent rounding an arm as short as d_tan); false: two feet of one normal "
        "on each side",
    )
    enclosure_max_gap: float = _f(
        2.0,
        "enclosure_fill: pooled boundary points of one obstacle at most this far apart (m) are "
        "joined (below the narrowest notch)",
        *_pos,
    )
    share_boundary: bool = _f(
        True,
        "broadcast sensed boundary points ('boundary' messages) so agents pool one "
        "obstacle's contour; false: each agent uses its own points",
    )
    boundary_spacing: float = _f(
        0.25,
        "lattice (m) on which boundary points are stored and sent once",
        lambda x: x >= 1e-3,
        "a spacing >= 0.001 m (points are keyed by lattice index)",
    )
    boundary_period: float = _dur(
        1.0, "period (s) of boundary messages and of the hull and arc fills"
    )
    boundary_policy: str = _f(
        "broadcast",
        "share_boundary: 'broadcast': each point, chord and mouth goes out once, to whoever "
        "is in range then; 'delta': each neighbour heard within recalc.neighbour_timeout gets "
        "those it is not known to have, as map merges (one who was out of range catches up; "
        "more identified, more bytes in a large team: docs/design.md); 'catch_up': the "
        "broadcast, and a neighbour heard again after a silence (or first heard) gets what "
        "it missed",
        lambda x: x in ("broadcast", "delta", "catch_up"),
        "'broadcast', 'delta' or 'catch_up'",
    )


@dataclass(frozen=True)
class RadioConfig(_Section):
    """The radio every agent carries; the paper's ideal exchange within r_c is the default.

    Loss models (``loss_model``, :mod:`des_swarm.comm.links`): ``bernoulli`` uses
    ``loss``; ``distance`` the log-distance path loss and logistic PER curve
    (``path_loss_exponent`` ... ``per_slope``); ``gilbert_elliott`` the
    two-state bursty channel (``ge_*``). ``line_of_sight``, ``medium`` and
    ``mtu`` apply with every loss model.
    """

    enabled: bool = _f(
        True, "false: the agents carry no radio (as range = 0): nothing is sent or counted"
    )
    range: float = _f(
        40.0,
        "communication range r_c (m); 0 = no radio (nothing is sent), inf = everyone",
        *_nonneg,
        inf=True,
    )
    bandwidth: float = _f(
        math.inf,
        "bit rate (bit/s); inf = instantaneous",
        lambda x: x >= 1e-3,
        "a bit rate >= 0.001 bit/s, or inf",
        inf=True,
    )
    latency: float = _dur(0.0, "propagation and processing delay per message (s)", zero=True)
    loss: float = _f(
        0.0, "probability that a receiver loses a message (loss_model 'bernoulli')", *_unit
    )
    queue_capacity: int = _f(
        64,
        "messages waiting for the air at a transmitter; more are dropped ('queue')",
        lambda x: x >= 1,
        "an integer >= 1",
    )
    header_bytes: int = _f(16, "link-layer header added to every message (bytes)", *_nonneg)
    loss_model: str = _f(
        "bernoulli",
        "'bernoulli': independent loss 'loss'; 'distance': log-distance path loss and a "
        "logistic PER(SNR); 'gilbert_elliott': two-state bursty loss per directed link",
        lambda x: x in ("bernoulli", "distance", "gilbert_elliott"),
        "'bernoulli', 'distance' or 'gilbert_elliott'",
    )
    tx_power_dbm: float = _f(0.0, "'distance': transmit power P_tx (dBm)")
    reference_distance: float = _f(1.0, "'distance': reference distance d_0 (m)", *_pos)
    reference_loss_db: float = _f(
        40.0, "'distance': path loss PL(d_0) at the reference distance (dB; ~free space, 2.4 GHz)"
    )
    path_loss_exponent: float = _f(
        3.0, "'distance': path-loss exponent n (2 free space, 2.7-4 cluttered)", *_pos
    )
    noise_dbm: float = _f(-100.0, "'distance': noise floor at the receiver (dBm)")
    snr_50_db: float = _f(
        12.0, "'distance': SNR (dB) at which half the packets are lost (defaults: ~40 m)"
    )
    per_slope: float = _f(1.0, "'distance': steepness of the logistic PER(SNR) curve (1/dB)", *_pos)
    ge_p_good_to_bad: float = _f(
        0.01, "'gilbert_elliott': P(good -> bad) per reception attempt", *_unit
    )
    ge_p_bad_to_good: float = _f(
        0.1,
        "'gilbert_elliott': P(bad -> good) per reception attempt (mean burst 1/p)",
        lambda x: 0 < x <= 1,
        "a number in (0, 1]",
    )
    ge_loss_good: float = _f(0.0, "'gilbert_elliott': loss probability in the good state", *_unit)
    ge_loss_bad: float = _f(1.0, "'gilbert_elliott': loss probability in the bad state", *_unit)
    line_of_sight: bool = _f(
        False, "an obstacle on the segment sender -> receiver blocks the reception ('blocked')"
    )
    medium: str = _f(
        "per_agent",
        "'per_agent': every transmitter has its own channel; 'shared': carrier sense, "
        "radios within range share the air",
        lambda x: x in ("per_agent", "shared"),
        "'per_agent' or 'shared'",
    )
    mtu: float = _f(
        math.inf,
        "largest message on the air (bytes, header included); larger map messages are "
        "split into row bands; inf = no splitting",
        *_pos,
        inf=True,
    )

    def __post_init__(self) -> None:
        super().__post_init__()
        if not self.mtu > self.header_bytes:
            raise ConfigError(
                f"radio.mtu = {self.mtu:g} leaves no room for a payload after "
                f"radio.header_bytes = {self.header_bytes}; allowed: a number > header_bytes"
            )


@dataclass(frozen=True)
class CommConfig(_Section):
    """What travels over the radio and how often."""

    beacon_period: float = _dur(0.1, "period of position/target beacons (s)")
    map_period: float = _dur(0.2, "period of map-merge messages to each neighbour (s)")
    map_policy: str = _f(
        "delta",
        "'delta': cells new to that peer; 'full': the whole map",
        lambda x: x in ("delta", "full"),
        "'delta' or 'full'",
    )
    full_refresh_period: float = _dur(
        5.0, "with 'delta', resend the whole map to each peer this often (s); 0 = never", zero=True
    )
    relay: bool = _f(
        True,
        "send everything the map holds, learnt from others too (multi-hop relay); "
        "false: only cells the agent sensed or filled itself",
    )


@dataclass(frozen=True)
class MetricsConfig(_Section):
    """What is recorded."""

    period: float = _dur(0.1, "time-series sampling period (s); resolution of time_to_coverage")
    log_messages: bool = _f(True, "record every message in messages.csv")
    log_out_of_range: bool = _f(
        False,
        "also record a broadcast's receivers that are out of range, one row each (costs O(n) "
        "per broadcast); false: they are only counted (messages_dropped, messages_out_of_range)",
    )
    snapshots: tuple[float, ...] = _f(
        (), "times (s) at which the team map is kept for snapshots.png (Fig. 7 style)"
    )
    replay_period: float = _dur(
        0.0, "sampling period (s) of replay.npz for des-swarm animate; 0 = off", zero=True
    )


@dataclass(frozen=True)
class FaultsConfig(_Section):
    """Scheduled degradation (:mod:`des_swarm.comm.faults`); all empty by default."""

    blackouts: tuple[tuple[float, float], ...] = _f(
        (),
        "[[t_start, t_end], ...] (s): every radio is off for t_start <= t < t_end (inf: for good)",
        inf=True,
    )
    radio_failures: tuple[tuple[int, float], ...] = _f(
        (), "[[agent, t], ...]: that agent's radio dies at t (s) and never comes back", inf=True
    )
    agent_failures: tuple[tuple[int, float], ...] = _f(
        (),
        "[[agent, t], ...]: the agent stops at t (s): processes end, radio dies, it holds "
        "position as an obstacle",
        inf=True,
    )


def _check_faults(cfg: Config) -> None:
    """Agent indices exist, times are >= 0, windows are non-empty, each agent listed once."""
    n = cfg.agents.count
    for i, (t0, t1) in enumerate(cfg.faults.blackouts):
        if not (0 <= t0 < t1 and _time_ok(t0) and (t1 == math.inf or _time_ok(t1))):
            raise ConfigError(
                f"faults.blackouts[{i}] = [{t0:g}, {t1:g}] is not a window; allowed: "
                f"[t_start, t_end] with 0 <= t_start < t_end <= {MAX_DURATION:g} s (or t_end = inf)"
            )
    for name in ("radio_failures", "agent_failures"):
        seen: set[int] = set()
        for i, (agent, t) in enumerate(getattr(cfg.faults, name)):
            key = f"faults.{name}[{i}]"
            if not 0 <= agent < n:
                raise ConfigError(
                    f"{key} = [{agent}, {t:g}] names agent {agent}; allowed: an agent "
                    f"index 0 .. {n - 1} (agents.count = {n})"
                )
            if not (t >= 0 and (t == math.inf or _time_ok(t))):
                raise ConfigError(
                    f"{key} = [{agent}, {t:g}] has an invalid t; allowed: t >= 0 (s), at most "
                    f"{MAX_DURATION:g}, or inf (never)"
                )
            if agent in seen:
                raise ConfigError(
                    f"{key} = [{agent}, {t:g}] lists agent {agent} again; allowed: each agent "
                    "at most once"
                )
            seen.add(agent)


def _time_ok(t: float) -> bool:
    """An instant the clock can hold: in [0, MAX_DURATION]."""
    return 0 <= t <= MAX_DURATION


@dataclass(frozen=True)
class Config:
    """A whole scenario."""

    world: WorldConfig = field(default_factory=WorldConfig)
    agents: AgentsConfig = field(default_factory=AgentsConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    sensing: SensingConfig = field(default_factory=SensingConfig)
    control: ControlConfig = field(default_factory=ControlConfig)
    targeting: TargetingConfig = field(default_factory=TargetingConfig)
    recalc: RecalcConfig = field(default_factory=RecalcConfig)
    circumnavigation: CircumnavigationConfig = field(default_factory=CircumnavigationConfig)
    recognition: RecognitionConfig = field(default_factory=RecognitionConfig)
    radio: RadioConfig = field(default_factory=RadioConfig)
    comm: CommConfig = field(default_factory=CommConfig)
    metrics: MetricsConfig = field(default_factory=MetricsConfig)
    faults: FaultsConfig = field(default_factory=FaultsConfig)

    def __post_init__(self) -> None:
        hints = _hints(Config)
        for f in dataclasses.fields(self):
            if not isinstance(getattr(self, f.name), hints[f.name]):
                raise ConfigError(
                    f"{f.name} = {getattr(self, f.name)!r} has the wrong type; "
                    f"allowed: a {hints[f.name].__name__}"
                )
        _check_cross_fields(self)

    # -- conversions -----------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """Plain nested dict (tuples as lists, ``None`` omitted): what config.toml holds."""
        return _plain(dataclasses.asdict(self))

    def to_toml(self) -> str:
        """The fully resolved scenario as TOML, re-runnable as it is."""
        return tomli_w.dumps(self.to_dict())

    def replace(self, overrides: Mapping[str, Any]) -> Config:
        """A copy with dotted-key overrides applied, e.g. ``{"radio.loss": 0.5}``."""
        data = self.to_dict()
        for key, value in overrides.items():
            _set_dotted(data, key, value)
        return from_dict(data)


def _plain(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items() if v is not None}
    if isinstance(x, list | tuple):
        return [_plain(v) for v in x]
    return x


def _set_dotted(data: dict[str, Any], key: str, value: Any) -> None:
    parts = key.split(".")
    node = data
    for part in parts[:-1]:
        if part not in node or not isinstance(node[part], dict):
            if part not in _SECTIONS:
                raise ConfigError(
                    f"unknown key '{key}': '{part}' is not a section; "
                    f"allowed: {', '.join(_SECTIONS)}"
                )
            node[part] = {}
        node = node[part]
    node[parts[-1]] = value


_SECTIONS = {f.name: f.type for f in dataclasses.fields(Config)}
_SECTION_NAMES: dict[type, str] = {
    typing.get_type_hints(Config)[name]: name for name in _SECTIONS
} | {ObstacleSpec: "world.obstacles[]"}


# -- loading and validation ---------------------------------------------------------


def from_dict(data: Mapping[str, Any]) -> Config:
    """Build a validated :class:`Config` from nested plain data."""
    return _build(Config, data, "")


@functools.cache
def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _build(cls: type, data: Any, path: str) -> Any:
    if not isinstance(data, Mapping):
        raise ConfigError(f"'{path or 'scenario'}' must be a table, got {data!r}")
    hints = _hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = [k for k in data if k not in fields]
    if unknown:
        key = f"{path}.{unknown[0]}" if path else unknown[0]
        raise ConfigError(f"unknown key '{key}'; allowed here: {', '.join(fields)}")
    kwargs = {}
    for name, value in data.items():
        key = f"{path}.{name}" if path else name
        kwargs[name] = _check_field(hints[name], fields[name].metadata, value, key)
    try:
        return cls(**kwargs)
    except ConfigError:
        raise
    except (TypeError, ValueError) as exc:  # pragma: no cover - defensive
        raise ConfigError(f"'{path}': {exc}") from exc


def _check_field(tp: Any, meta: Mapping[str, Any], value: Any, key: str) -> Any:
    """Coerce ``value`` to the field's type and apply its range check; the one validator.

    Used by the loader (with the dotted key of the file) and by every section's
    ``__post_init__`` (built from Python), so both refuse the same values.
    """
    raw = value
    value = _coerce(tp, value, key, bool(meta.get("inf")), meta.get("allowed", ""))
    check = meta.get("check")
    if check is not None and value is not None and not check(value):
        shown = _val(raw if isinstance(raw, int | float) and not isinstance(raw, bool) else value)
        raise ConfigError(f"{key} = {shown} is out of range; allowed: {meta['allowed']}")
    return value


def _coerce(tp: Any, value: Any, key: str, inf: bool = False, allowed: str = "") -> Any:
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin in (types.UnionType, typing.Union):
        if value is None:
            return None
        inner = [a for a in args if a is not type(None)]
        return _coerce(inner[0], value, key, inf, allowed)
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{key} = {value!r} has the wrong type; allowed: true or false")
        return value
    if tp is int:
        # numpy integers (np.int64(5), a DataFrame cell) are integers too
        if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Integral):
            raise ConfigError(f"{key} = {value!r} has the wrong type; allowed: an integer")
        if abs(value) > 2**63 - 1:
            raise ConfigError(f"{key} = {value} is out of range; allowed: a 64-bit integer")
        return int(value)
    if tp is float:
        if isinstance(value, str) and value.lower() in ("inf", "infinity"):
            value = math.inf
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{key} = {value!r} has the wrong type; allowed: a number")
        if isinstance(value, int) and abs(value) > MAX_MAGNITUDE:
            value = math.copysign(math.inf, value)  # reported as out of range just below
        value = float(value)
        if math.isnan(value):
            raise ConfigError(f"{key} = nan is not allowed; allowed: a number")
        if inf and value == math.inf:
            return value
        if not abs(value) <= MAX_MAGNITUDE:
            more = " or inf" if inf else ""
            finite = f"a finite number of magnitude <= {MAX_MAGNITUDE:g}{more}"
            raise ConfigError(
                f"{key} = {_val(value)} is out of range; allowed: "
                + (f"{allowed} (finite)" if allowed else finite)
            )
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{key} = {value!r} has the wrong type; allowed: a string")
        return value
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise ConfigError(f"{key} = {value!r} has the wrong type; allowed: a list")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(args[0], v, f"{key}[{i}]", inf) for i, v in enumerate(value))
        if len(value) != len(args):
            raise ConfigError(f"{key} = {value!r} must have {len(args)} elements")
        return tuple(
            _coerce(a, v, f"{key}[{i}]", inf)
            for i, (a, v) in enumerate(zip(args, value, strict=True))
        )
    if dataclasses.is_dataclass(tp):
        if isinstance(value, tp):
            return value
        return _build(tp, value, key)
    raise ConfigError(f"{key}: unsupported type {tp}")  # pragma: no cover


def _check_cross_fields(cfg: Config) -> None:
    w = cfg.world
    for name, (lo, hi) in (("world.x_range", w.x_range), ("world.y_range", w.y_range)):
        if not lo < hi:
            raise ConfigError(
                f"{name} = [{lo}, {hi}] is empty; allowed: [low, high] with low < high"
            )
    _check_grid(cfg)
    for i, ob in enumerate(w.obstacles):
        _check_obstacle(ob, f"world.obstacles[{i}]", w)
    _check_times(cfg)
    cn = cfg.circumnavigation
    if cn.enabled and not cfg.control.d_o < cn.d_tan < cfg.sensing.r_s:
        raise ConfigError(
            f"circumnavigation.d_tan = {cn.d_tan} must lie between control.d_o = "
            f"{cfg.control.d_o} and sensing.r_s = {cfg.sensing.r_s} (Sec. 4.4: r_s > d_tan > d_o)"
        )
    _check_starts(cfg)
    _check_faults(cfg)


def _ticks(seconds: float) -> int:
    return round(seconds / TICK)


def _check_grid(cfg: Config) -> None:
    """The map tiles the area and fits the cell and memory bounds (before anything is allocated)."""
    w = cfg.world
    spans = (w.x_range[1] - w.x_range[0], w.y_range[1] - w.y_range[0])
    cells = [s / w.cell_size for s in spans]
    if not all(c <= MAX_CELLS for c in cells) or cells[0] * cells[1] > MAX_CELLS:
        raise ConfigError(
            f"world.cell_size = {_val(w.cell_size)} gives {cells[0]:.3g} x {cells[1]:.3g} cells; "
            f"allowed: at most {MAX_CELLS:,} cells (world.x_range x world.y_range / cell_size^2)"
        )
    n = [round(c) for c in cells]
    if min(n) < 1 or any(abs(k * w.cell_size - s) > 1e-9 for k, s in zip(n, spans, strict=True)):
        raise ConfigError(
            f"world.cell_size = {_val(w.cell_size)} does not divide the area "
            f"{spans[0]:g} x {spans[1]:g}; allowed: a size that tiles the area"
        )
    count = cfg.agents.count
    if n[0] * n[1] * count > MAX_AGENT_CELLS:
        raise ConfigError(
            f"agents.count = {count} with {n[0] * n[1]:,} map cells would hold "
            f"{n[0] * n[1] * count:,} cells of agent maps; allowed: agents.count x cells <= "
            f"{MAX_AGENT_CELLS:,} (fewer agents or a larger world.cell_size)"
        )


def stability_bound(c: ControlConfig) -> float:
    """Largest stable ``sim.dt`` (s) of the semi-implicit Euler step for the gains of eqs. 9-13.

    One agent's motion along one axis, linearised, is ``x'' = -K x - C x'`` with the
    stiffest and most damped combination the laws can produce at once: the tracking law
    (eq. 13), one neighbour (eq. 9, counted twice, as both agents move) and one obstacle
    point (eq. 10). Semi-implicit Euler (``v += a dt; x += v dt``) is stable for that system
    iff ``K dt^2 / 2 + C dt < 2``, i.e. ``dt < 4 / (C + sqrt(C^2 + 4 K))``. The derivation is
    in docs/design.md ("Input bounds and failure handling").
    """
    c2 = {
        name: getattr(c, f"c2_{name}")
        if getattr(c, f"c2_{name}") is not None
        else 2 * math.sqrt(getattr(c, f"c1_{name}"))
        for name in ("alpha", "beta", "gamma")
    }
    k_alpha = c.c1_alpha * _repulsion_stiffness(c.d_a, c.h_alpha, c.epsilon)
    k_beta = c.c1_beta * _repulsion_stiffness(c.d_o, c.h_beta, c.epsilon)
    stiff = c.c1_gamma + 2 * k_alpha + k_beta
    damp = c2["gamma"] + 2 * c2["alpha"] + c2["beta"]
    return 4.0 / (damp + math.sqrt(damp * damp + 4.0 * stiff))


def _repulsion_stiffness(d: float, h: float, eps: float) -> float:
    """Stiffness of a repulsion: max over r in (0, d] of |d/dr [phi sigma_eps]| (eqs. 3, 4, 11).

    The force of eq. 9 (or 10) along the line to the neighbour (or obstacle point) at
    distance r is ``c_1 phi(||r||_sigma) r / sqrt(1 + eps r^2)``; its slope, sampled
    finely (the functions are smooth but for the bump's knee), is the stiffness.
    """
    r = np.linspace(0.0, d, 4097)
    zs = (np.sqrt(1.0 + eps * r * r) - 1.0) / eps
    ds = (math.sqrt(1.0 + eps * d * d) - 1.0) / eps
    x = zs / ds
    bump = np.where(
        x < h, 1.0, 0.5 * (1.0 + np.cos(np.pi * np.clip((x - h) / (1.0 - h), 0.0, 1.0)))
    )
    s = zs - ds
    force = bump * (s / np.sqrt(1.0 + s * s) - 1.0) * r / np.sqrt(1.0 + eps * r * r)
    return float(np.max(np.abs(np.diff(force) / np.diff(r))))


class UnstableStepWarning(UserWarning):
    """``sim.dt`` exceeds the stability bound and ``sim.allow_unstable`` lets it through."""


def _check_times(cfg: Config) -> None:
    """Durations fit together: control_period = k dt, loops no faster than dt, dt stable."""
    sim = cfg.sim
    dt = _ticks(sim.dt)
    if _ticks(sim.control_period) % dt:
        raise ConfigError(
            f"sim.control_period = {_val(sim.control_period)} is not a multiple of sim.dt = "
            f"{_val(sim.dt)}; allowed: k * dt with k >= 1"
        )
    bound = stability_bound(cfg.control)
    if sim.dt >= bound:
        c = cfg.control
        gains = ", ".join(
            f"{name} = {getattr(c, name):g}" for name in ("c1_alpha", "c1_beta", "c1_gamma")
        )
        text = (
            f"sim.dt = {_val(sim.dt)} is beyond the stability bound {bound:.6g} s of the "
            f"semi-implicit Euler step for the gains control.{gains} (c2_alpha, c2_beta, "
            "c2_gamma, d_a, d_o, h_alpha, h_beta, epsilon count too)"
        )
        if not sim.allow_unstable:
            raise ConfigError(
                f"{text}; allowed: sim.dt < {bound:.6g} (or sim.allow_unstable = true)"
            )
        warnings.warn(
            f"{text}; running anyway (sim.allow_unstable = true)", UnstableStepWarning, stacklevel=2
        )
    for key, value in (
        ("sensing.period", cfg.sensing.period),
        ("comm.beacon_period", cfg.comm.beacon_period),
        ("comm.map_period", cfg.comm.map_period),
        ("metrics.period", cfg.metrics.period),
        ("metrics.replay_period", cfg.metrics.replay_period),
    ):
        if 0 < _ticks(value) < dt:
            raise ConfigError(
                f"{key} = {_val(value)} is shorter than sim.dt = {_val(sim.dt)}; allowed: a "
                "period >= sim.dt (nothing moves between two physics steps)"
            )
    for i, t in enumerate(cfg.metrics.snapshots):
        if not 0 <= t <= sim.t_max:
            raise ConfigError(
                f"metrics.snapshots[{i}] = {_val(t)} is out of range; allowed: a time in "
                f"[0, sim.t_max = {_val(sim.t_max)}] s"
            )


def _check_starts(cfg: Config) -> None:
    """One distinct explicit start per agent; random starts that can fit at all."""
    a = cfg.agents
    if a.start is not None:
        if len(a.start) != a.count:
            raise ConfigError(
                f"agents.start has {len(a.start)} positions but agents.count = "
                f"{a.count}; allowed: one [x, y] per agent"
            )
        seen: dict[tuple[float, float], int] = {}
        for i, p in enumerate(a.start):
            if p in seen:
                raise ConfigError(
                    f"agents.start[{i}] = [{p[0]:g}, {p[1]:g}] coincides with "
                    f"agents.start[{seen[p]}]; allowed: distinct positions"
                )
            seen[p] = i
        return
    w = cfg.world
    half = min(w.x_range[1] - w.x_range[0], w.y_range[1] - w.y_range[0]) / 2
    if not a.start_clearance < half:
        raise ConfigError(
            f"agents.start_clearance = {_val(a.start_clearance)} leaves no room for random starts "
            f"in the area (world.x_range, world.y_range); allowed: less than {half:g} (half its "
            "smaller side)"
        )
    area = (w.x_range[1] - w.x_range[0]) * (w.y_range[1] - w.y_range[0])
    disc = math.pi * (a.start_separation / 2) ** 2
    # Discs of diameter start_separation around the starts do not overlap: no more of
    # them fit than the densest packing allows (pi / sqrt(12)), plus the area's rim.
    if disc <= 0:
        return
    limit = (area + 4 * math.sqrt(area) * a.start_separation) / (disc * math.sqrt(12) / math.pi)
    if a.count > max(1.0, limit):
        raise ConfigError(
            f"agents.count = {a.count}: that many random starts {a.start_separation:g} m apart "
            f"cannot fit in the {area:g} m^2 area (at most ~{int(max(1, limit))}); allowed: fewer "
            "agents, a smaller agents.start_separation, or a larger area"
        )


def _check_obstacle(ob: ObstacleSpec, key: str, w: WorldConfig) -> None:
    (x0, x1), (y0, y1) = w.x_range, w.y_range
    if ob.kind == "circle":
        if ob.center is None or ob.radius is None or ob.vertices is not None:
            raise ConfigError(f"{key}: a circle needs 'center' and 'radius' (and no 'vertices')")
        if not ob.radius > 0:
            raise ConfigError(f"{key}.radius = {ob.radius} is out of range; allowed: a number > 0")
        pts = [
            (ob.center[0] - ob.radius, ob.center[1] - ob.radius),
            (ob.center[0] + ob.radius, ob.center[1] + ob.radius),
        ]
    elif ob.kind == "polygon":
        if ob.vertices is None or ob.center is not None or ob.radius is not None:
            raise ConfigError(f"{key}: a polygon needs 'vertices' (and no 'center' or 'radius')")
        if len(ob.vertices) < 3:
            raise ConfigError(f"{key}.vertices has {len(ob.vertices)} points; allowed: >= 3")
        defects = polygon_defects(ob.vertices)
        if defects:
            raise ConfigError(
                f"{key}.vertices = {[list(v) for v in ob.vertices]} is not a simple polygon: "
                f"{'; '.join(defects)} (edge k joins vertex k to k + 1, from 0); allowed: the "
                "vertices of a simple polygon, convex or not, in order (either direction), with "
                "no repeated vertex, no zero-length, crossing or overlapping edges and a "
                "nonzero area"
            )
        pts = list(ob.vertices)
    else:
        raise ConfigError(f"{key}.kind = {ob.kind!r} is not known; allowed: 'circle' or 'polygon'")
    for x, y in pts:
        if not (x0 <= x <= x1 and y0 <= y <= y1):
            raise ConfigError(
                f"{key} reaches ({x:g}, {y:g}), outside the area "
                f"[{x0:g}, {x1:g}] x [{y0:g}, {y1:g}]; allowed: obstacles inside world.x_range, "
                "world.y_range"
            )


def polygon_defects(vertices: tuple[tuple[float, float], ...], limit: int = 4) -> list[str]:
    """Why a closed polygon is not simple, as short phrases naming vertices and edges.

    Empty for a simple polygon (convex or not). Checked: at least 3 vertices,
    no two vertices equal (a zero-length edge if they are neighbours), no edge
    folding back onto its neighbour, no two non-neighbouring edges meeting
    (crossing or touching), and a nonzero area. Coordinates within 1e-9 of the
    polygon's size count as equal. At most ``limit`` phrases per kind.
    """
    v = np.asarray(vertices, dtype=float)
    n = len(v)
    if n < 3:
        return [f"{n} vertices, a polygon needs >= 3"]
    scale = max(float(np.ptp(v, axis=0).max()), 1e-300)
    tol, tol2 = 1e-9 * scale, 1e-9 * scale * scale
    out: list[str] = []
    i, j = np.triu_indices(n, k=1)
    same = np.hypot(*(v[i] - v[j]).T) <= tol
    neighbours = (j == i + 1) | ((i == 0) & (j == n - 1))
    zero = [
        f"edge {n - 1 if a == 0 and b == n - 1 else a} has zero length"
        for a, b in zip(i[same & neighbours], j[same & neighbours], strict=True)
    ]
    again = [
        f"vertices {a} and {b} coincide"
        for a, b in zip(i[same & ~neighbours], j[same & ~neighbours], strict=True)
    ]
    out += zero[:limit] + again[:limit]
    if out:
        return out
    d = np.roll(v, -1, axis=0) - v
    x, y = v[:, 0], v[:, 1]
    dn = np.roll(d, -1, axis=0)
    fold = (np.abs(d[:, 0] * dn[:, 1] - d[:, 1] * dn[:, 0]) <= tol2) & ((d * dn).sum(axis=1) < 0)
    out += [f"edges {k} and {(k + 1) % n} overlap" for k in np.flatnonzero(fold)[:limit]]
    # Every pair of non-neighbouring edges: do they meet (cross or touch)?
    i, j = np.triu_indices(n, k=2)
    keep = ~((i == 0) & (j == n - 1))
    i, j = i[keep], j[keep]
    hit = _segments_meet(v[i], d[i], v[j], d[j], tol2)
    out += [f"edges {a} and {b} meet" for a, b in zip(i[hit][:limit], j[hit][:limit], strict=True)]
    if not out and abs(0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)) <= tol2:
        out.append("the polygon encloses zero area")
    return out


def _segments_meet(
    a: np.ndarray, da: np.ndarray, b: np.ndarray, db: np.ndarray, tol2: float
) -> np.ndarray:
    """Whether segments a -> a + da and b -> b + db (arrays (m, 2)) share a point."""

    def orient(o, u, w):  # sign of cross(u, w - o), 0 within tol2
        c = u[:, 0] * (w[:, 1] - o[:, 1]) - u[:, 1] * (w[:, 0] - o[:, 0])
        return np.where(c > tol2, 1, np.where(c < -tol2, -1, 0))

    def within(o, u, w):  # w, collinear with o -> o + u, lies on that segment
        t = ((w - o) * u).sum(axis=1)
        return (t >= -tol2) & (t <= (u * u).sum(axis=1) + tol2)

    a1, b1 = a + da, b + db
    o1, o2 = orient(a, da, b), orient(a, da, b1)
    o3, o4 = orient(b, db, a), orient(b, db, a1)
    meet = (o1 * o2 < 0) & (o3 * o4 < 0)
    meet |= (o1 == 0) & within(a, da, b)
    meet |= (o2 == 0) & within(a, da, b1)
    meet |= (o3 == 0) & within(b, db, a)
    meet |= (o4 == 0) & within(b, db, a1)
    return meet


def as_seed(seed: Any, key: str = "seed") -> int:
    """A seed as the integer the config records.

    Any integral number (``5``, ``np.int64(5)``) is itself; a
    ``numpy.random.SeedSequence`` without a spawn key is its entropy
    (``SeedSequence(5)`` is seed 5), and a spawned one
    (``SeedSequence(5).spawn(3)[1]``) is reduced to a 63-bit integer drawn
    from it, which ``sim.seed`` records, so ``config.toml`` reruns the run.
    """
    if isinstance(seed, np.random.SeedSequence):
        entropy = seed.entropy
        if not seed.spawn_key and isinstance(entropy, numbers.Integral) and entropy >= 0:
            return int(entropy)
        words = seed.generate_state(2, np.uint32).astype(np.uint64)
        return int((words[0] << np.uint64(31)) ^ words[1]) & (2**63 - 1)
    if isinstance(seed, bool | np.bool_) or not isinstance(seed, numbers.Integral):
        raise ConfigError(
            f"{key} = {seed!r} has the wrong type; allowed: an integer >= 0 (any integral "
            "numpy type) or a numpy.random.SeedSequence"
        )
    if seed < 0:
        raise ConfigError(f"{key} = {seed!r} is out of range; allowed: an integer >= 0")
    return int(seed)


def parse_value(text: str) -> Any:
    """Parse a ``--set`` value as TOML (``40``, ``inf``, ``true``, ``[1, 2]``); else a string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def parse_overrides(items: list[str]) -> dict[str, Any]:
    """Turn ``["radio.loss=0.5", ...]`` into ``{"radio.loss": 0.5, ...}``."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(
                f"--set {item!r} is malformed; allowed: KEY=VALUE, e.g. radio.loss=0.5"
            )
        out[key.strip()] = parse_value(text.strip())
    return out


EXTENSIONS_OFF: dict[str, Any] = {
    "recognition.hull_fill": False,
    "recognition.arc_fit": False,
    "recognition.share_boundary": False,
    "recognition.jump_test": False,
    "recognition.enclosure_fill": False,
    "recognition.enclosure_settle": False,
    "recognition.settle_views": False,
    "recognition.chord_pocket_known": False,
    "recognition.corner_views": False,
    "recognition.chord_one_foot": False,
    "recognition.pocket_margin": 0.0,
    "recognition.edge_max_gap": math.inf,
    "recalc.progress_timeout": 0,
    "recalc.stuck_window": 0,
    "circumnavigation.lap_release": False,
    "circumnavigation.leave_clear": False,
    "circumnavigation.leave_other": False,
    "circumnavigation.free_side": False,
}
"""Overrides that switch off every mechanism added so that exploration always finishes
(pooled boundaries, hull fill, arc fit, the jump test, set-aside targets, stuck detector,
lap release, clear leave; docs/design.md), leaving the paper's scheme with its documented
deviations."""


def read_toml(path: str | Path, what: str) -> dict[str, Any]:
    """Parse a TOML file; a missing file or bad TOML is a ConfigError naming the ``what`` file."""
    p = Path(path)
    if p.is_dir():
        raise ConfigError(f"{what} file '{p}' is a directory; allowed: a TOML file")
    if not p.is_file():
        raise ConfigError(f"{what} file '{p}' does not exist")
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise ConfigError(f"{what} file '{p}' cannot be read: {exc.strerror}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(
            f"{what} file '{p}' is not UTF-8 text (byte {raw[exc.start]:#04x} at offset "
            f"{exc.start}); allowed: a UTF-8 TOML file"
        ) from None
    return _parse_toml(text, str(p))


def _parse_toml(text: str, source: str) -> dict[str, Any]:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{source} is not valid TOML: {exc}") from None


def load(path: str | Path | None = None, overrides: Mapping[str, Any] | None = None) -> Config:
    """Load a scenario TOML file (default: the paper's) and apply dotted overrides."""
    if path is None:
        text = resources.files("des_swarm").joinpath("experiments/paper.toml").read_text()
        data = _parse_toml(text, "the built-in paper scenario")
    else:
        data = read_toml(path, "scenario")
    cfg = from_dict(data)
    return cfg.replace(overrides) if overrides else cfg


def _val(value: Any) -> str:
    """A value as TOML would show it, exactly (floats by repr, not rounded)."""
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, tuple):
        return "[" + ", ".join(_val(v) for v in value) + "]"
    return _show(value)


def _show(value: Any) -> str:
    """A default as it would be written in TOML."""
    if value is None:
        return "unset"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, tuple):
        return "[" + ", ".join(_show(v) for v in value) + "]"
    return (
        repr(value)
        if isinstance(value, str)
        else f"{value:g}"
        if isinstance(value, float)
        else str(value)
    )


def reference() -> list[tuple[str, str, str]]:
    """(dotted key, default, doc) for every key, in order: the README's config table."""
    rows = []
    hints = typing.get_type_hints(Config)
    for section in dataclasses.fields(Config):
        for f in dataclasses.fields(hints[section.name]):
            default = "the paper's scene" if f.name == "obstacles" else _show(f.default)
            rows.append((f"{section.name}.{f.name}", default, f.metadata.get("doc", "")))
    return rows


_READY = True
