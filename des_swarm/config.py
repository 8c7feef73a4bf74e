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
import math
import numbers
import tomllib
import types
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w


class ConfigError(ValueError):
    """A configuration value was refused; the message names key, value and what is allowed."""


def _f(default: Any, doc: str, check: Callable[[Any], bool] | None = None, allowed: str = ""):
    """A config field with a doc line and an optional range check."""
    return field(default=default, metadata={"doc": doc, "check": check, "allowed": allowed})


_pos = (lambda x: x > 0, "a number > 0")
_nonneg = (lambda x: x >= 0, "a number >= 0")
_unit = (lambda x: 0 <= x <= 1, "a number in [0, 1]")
_open_unit = (lambda x: 0 < x < 1, "a number in (0, 1)")


@dataclass(frozen=True)
class ObstacleSpec:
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
class WorldConfig:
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
class AgentsConfig:
    """The team (paper Sec. 5: n = 3, random start, zero velocity)."""

    count: int = _f(3, "number of agents n", lambda x: x >= 1, "an integer >= 1")
    start: tuple[tuple[float, float], ...] | None = _f(
        None, "explicit start positions [[x, y], ...] (default: random in free space)"
    )
    start_clearance: float = _f(6.0, "min distance of a random start from obstacles (m)", *_nonneg)
    start_separation: float = _f(12.0, "min distance between random starts (m)", *_nonneg)


@dataclass(frozen=True)
class SimConfig:
    """Time keeping and stopping."""

    seed: int = _f(
        0,
        "seed of the run (placement and radio streams are spawned from it)",
        lambda x: x >= 0,
        "an integer >= 0",
    )
    dt: float = _f(0.01, "physics step (s)", *_pos)
    t_max: float = _f(120.0, "end of the run (s) if the map is not complete before", *_pos)
    control_period: float = _f(0.01, "controller period (s); must be a multiple of dt", *_pos)
    stop_at_full: bool = _f(True, "stop once every cell is identified or occupied")


@dataclass(frozen=True)
class SensingConfig:
    """Range sensing and the information map (Sec. 4.2)."""

    r_s: float = _f(10.0, "sensing range r_s (m), Table 1", *_pos)
    period: float = _f(0.05, "sensing-loop period (s): map update, recognition, criteria", *_pos)
    neighbour_range: float = _f(
        12.0,
        "range at which an agent measures neighbours for collision avoidance (m); "
        "default d_a so that the whole repulsive field of eq. 11 is seen",
        *_nonneg,
    )


@dataclass(frozen=True)
class ControlConfig:
    """Potential-field control, eqs. 9-13 and Table 1."""

    d_a: float = _f(12.0, "safe inter-agent distance d_a (m)", *_pos)
    d_o: float = _f(6.0, "safe obstacle distance d_o (m)", *_pos)
    h_alpha: float = _f(0.2, "bump parameter h_alpha of eq. 11", *_open_unit)
    h_beta: float = _f(0.9, "bump parameter h_beta of eqs. 10, 12", *_open_unit)
    epsilon: float = _f(0.08, "sigma-norm parameter epsilon (eq. 3)", *_open_unit)
    adjacency_range: float = _f(
        12.0, "r of eq. 5 (m): range of the velocity-consensus weight a_ij; default d_a", *_pos
    )
    c1_alpha: float = _f(60.0, "c_1^alpha", *_pos)
    c1_beta: float = _f(60.0, "c_1^beta", *_pos)
    c1_gamma: float = _f(30.0, "c_1^gamma", *_pos)
    c2_alpha: float | None = _f(None, "c_2^alpha (default 2 sqrt(c_1^alpha))", *_pos)
    c2_beta: float | None = _f(None, "c_2^beta (default 2 sqrt(c_1^beta))", *_pos)
    c2_gamma: float | None = _f(None, "c_2^gamma (default 2 sqrt(c_1^gamma))", *_pos)
    u_max: float = _f(8.0, "bound on |u_gamma| (m/s^2), Sec. 5", *_pos)


@dataclass(frozen=True)
class TargetingConfig:
    """Anti-flocking target selection, eqs. 14-16."""

    kappa1: float = _f(0.04, "kappa_1 of eq. 15", *_nonneg)
    kappa2: float = _f(0.01, "kappa_2 of eq. 15", *_nonneg)
    rho_gamma: float = _f(0.2, "rho_gamma of eq. 14", *_unit)


@dataclass(frozen=True)
class RecalcConfig:
    """When an agent abandons its target (Ganganath et al. 2016, docs/design.md)."""

    in_range: bool = _f(True, "recalculate when the target is within in_range_factor * r_s")
    in_range_factor: float = _f(1.0, "multiple of r_s for in_range", *_nonneg)
    known: bool = _f(True, "recalculate when the target cell became known (sensed or merged)")
    too_close: bool = _f(True, "recalculate when a neighbour's target is too close to ours")
    too_close_factor: float = _f(
        1.0, "multiple of r_s for too_close (also the excluded disc)", *_nonneg
    )
    crossed: bool = _f(True, "swap targets with a neighbour when each is closer to the other's")
    period: float = _f(
        0.0, "periodic fallback (s): recalculate at least this often; 0 = off", *_nonneg
    )
    neighbour_timeout: float = _f(
        1.0, "a neighbour report older than this (s) is ignored by targeting", *_pos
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
class CircumnavigationConfig:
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
    leave_clear: bool = _f(
        True,
        "leave an extremity (eq. 23) only when the agent's map shows no occupied cell on "
        "the straight line to the target (false: the paper)",
    )


@dataclass(frozen=True)
class RecognitionConfig:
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
        0.02, "a turn above this between difference vectors counts as curving (deg)", *_pos
    )
    max_step: float = _f(
        math.inf,
        "a jump of the closest point longer than this (m) marks a non-convex obstacle",
        *_pos,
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
        6.0,
        "hull_fill: fill only when no hull side has a stretch longer than this (m) without a "
        "sensed point (an open trace, or the mouth of a bay); inf = the convex hull always",
        *_pos,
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
    share_boundary: bool = _f(
        True,
        "broadcast sensed boundary points ('boundary' messages) so agents pool one "
        "obstacle's contour; false: each agent uses its own points",
    )
    boundary_spacing: float = _f(
        0.25, "lattice (m) on which boundary points are stored and sent once", *_pos
    )
    boundary_period: float = _f(
        1.0, "period (s) of boundary messages and of the hull and arc fills", *_pos
    )


@dataclass(frozen=True)
class RadioConfig:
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
    range: float = _f(40.0, "communication range r_c (m); 0 = no radio (nothing is sent)", *_nonneg)
    bandwidth: float = _f(math.inf, "bit rate (bit/s); inf = instantaneous", *_pos)
    latency: float = _f(0.0, "propagation and processing delay per message (s)", *_nonneg)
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
    )

    def __post_init__(self) -> None:
        if not self.mtu > self.header_bytes:
            raise ConfigError(
                f"radio.mtu = {self.mtu:g} leaves no room for a payload after "
                f"radio.header_bytes = {self.header_bytes}; allowed: a number > header_bytes"
            )


@dataclass(frozen=True)
class CommConfig:
    """What travels over the radio and how often."""

    beacon_period: float = _f(0.1, "period of position/target beacons (s)", *_pos)
    map_period: float = _f(0.2, "period of map-merge messages to each neighbour (s)", *_pos)
    map_policy: str = _f(
        "delta",
        "'delta': cells new to that peer; 'full': the whole map",
        lambda x: x in ("delta", "full"),
        "'delta' or 'full'",
    )
    full_refresh_period: float = _f(
        5.0,
        "with 'delta', resend the whole map to each peer this often (s); 0 = never",
        *_nonneg,
    )
    relay: bool = _f(
        True,
        "send everything the map holds, learnt from others too (multi-hop relay); "
        "false: only cells the agent sensed or filled itself",
    )


@dataclass(frozen=True)
class MetricsConfig:
    """What is recorded."""

    period: float = _f(
        0.1, "time-series sampling period (s); resolution of time_to_coverage", *_pos
    )
    log_messages: bool = _f(True, "record every message in messages.csv")
    log_out_of_range: bool = _f(
        False,
        "also record a broadcast's receivers that are out of range, one row each (costs O(n) "
        "per broadcast); false: they are only counted (messages_dropped, messages_out_of_range)",
    )
    snapshots: tuple[float, ...] = _f(
        (), "times (s) at which the team map is kept for snapshots.png (Fig. 7 style)"
    )
    replay_period: float = _f(
        0.0, "sampling period (s) of replay.npz for des-swarm animate; 0 = off", *_nonneg
    )


@dataclass(frozen=True)
class FaultsConfig:
    """Scheduled degradation (:mod:`des_swarm.comm.faults`); all empty by default."""

    blackouts: tuple[tuple[float, float], ...] = _f(
        (), "[[t_start, t_end], ...] (s): every radio is off for t_start <= t < t_end"
    )
    radio_failures: tuple[tuple[int, float], ...] = _f(
        (), "[[agent, t], ...]: that agent's radio dies at t (s) and never comes back"
    )
    agent_failures: tuple[tuple[int, float], ...] = _f(
        (),
        "[[agent, t], ...]: the agent stops at t (s): processes end, radio dies, it holds "
        "position as an obstacle",
    )


def _check_faults(cfg: Config) -> None:
    """Agent indices exist, times are >= 0, windows are non-empty, each agent listed once."""
    n = cfg.agents.count
    for i, (t0, t1) in enumerate(cfg.faults.blackouts):
        if not 0 <= t0 < t1:
            raise ConfigError(
                f"faults.blackouts[{i}] = [{t0:g}, {t1:g}] is not a window; "
                "allowed: [t_start, t_end] with 0 <= t_start < t_end"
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
            if not t >= 0:
                raise ConfigError(f"{key} = [{agent}, {t:g}] has t < 0; allowed: t >= 0 (s)")
            if agent in seen:
                raise ConfigError(
                    f"{key} = [{agent}, {t:g}] lists agent {agent} again; allowed: each agent "
                    "at most once"
                )
            seen.add(agent)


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


# -- loading and validation ---------------------------------------------------------


def from_dict(data: Mapping[str, Any]) -> Config:
    """Build a validated :class:`Config` from nested plain data."""
    return _build(Config, data, "")


def _build(cls: type, data: Any, path: str) -> Any:
    if not isinstance(data, Mapping):
        raise ConfigError(f"'{path or 'scenario'}' must be a table, got {data!r}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = [k for k in data if k not in fields]
    if unknown:
        key = f"{path}.{unknown[0]}" if path else unknown[0]
        raise ConfigError(f"unknown key '{key}'; allowed here: {', '.join(fields)}")
    kwargs = {}
    for name, value in data.items():
        key = f"{path}.{name}" if path else name
        kwargs[name] = _coerce(hints[name], value, key)
        meta = fields[name].metadata
        check = meta.get("check")
        if check is not None and kwargs[name] is not None and not check(kwargs[name]):
            raise ConfigError(f"{key} = {value!r} is out of range; allowed: {meta['allowed']}")
    try:
        return cls(**kwargs)
    except ConfigError:
        raise
    except (TypeError, ValueError) as exc:  # pragma: no cover - defensive
        raise ConfigError(f"'{path}': {exc}") from exc


def _coerce(tp: Any, value: Any, key: str) -> Any:
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin in (types.UnionType, typing.Union):
        if value is None:
            return None
        inner = [a for a in args if a is not type(None)]
        return _coerce(inner[0], value, key)
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{key} = {value!r} has the wrong type; allowed: true or false")
        return value
    if tp is int:
        # numpy integers (np.int64(5), a DataFrame cell) are integers too
        if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Integral):
            raise ConfigError(f"{key} = {value!r} has the wrong type; allowed: an integer")
        return int(value)
    if tp is float:
        if isinstance(value, str) and value.lower() in ("inf", "infinity"):
            return math.inf
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{key} = {value!r} has the wrong type; allowed: a number")
        if math.isnan(value):
            raise ConfigError(f"{key} = nan is not allowed; allowed: a number")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{key} = {value!r} has the wrong type; allowed: a string")
        return value
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise ConfigError(f"{key} = {value!r} has the wrong type; allowed: a list")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(args[0], v, f"{key}[{i}]") for i, v in enumerate(value))
        if len(value) != len(args):
            raise ConfigError(f"{key} = {value!r} must have {len(args)} elements")
        return tuple(
            _coerce(a, v, f"{key}[{i}]") for i, (a, v) in enumerate(zip(args, value, strict=True))
        )
    if dataclasses.is_dataclass(tp):
        return _build(tp, value, key)
    raise ConfigError(f"{key}: unsupported type {tp}")  # pragma: no cover


def _check_cross_fields(cfg: Config) -> None:
    w = cfg.world
    for name, (lo, hi) in (("world.x_range", w.x_range), ("world.y_range", w.y_range)):
        if not lo < hi:
            raise ConfigError(
                f"{name} = [{lo}, {hi}] is empty; allowed: [low, high] with low < high"
            )
    for i, ob in enumerate(w.obstacles):
        _check_obstacle(ob, f"world.obstacles[{i}]", w)
    steps = cfg.sim.control_period / cfg.sim.dt
    if abs(steps - round(steps)) > 1e-9 or round(steps) < 1:
        raise ConfigError(
            f"sim.control_period = {cfg.sim.control_period} is not a multiple of sim.dt = "
            f"{cfg.sim.dt}; allowed: k * dt with k >= 1"
        )
    cn = cfg.circumnavigation
    if cn.enabled and not cfg.control.d_o < cn.d_tan < cfg.sensing.r_s:
        raise ConfigError(
            f"circumnavigation.d_tan = {cn.d_tan} must lie between control.d_o = "
            f"{cfg.control.d_o} and sensing.r_s = {cfg.sensing.r_s} (Sec. 4.4: r_s > d_tan > d_o)"
        )
    if cfg.agents.start is not None and len(cfg.agents.start) != cfg.agents.count:
        raise ConfigError(
            f"agents.start has {len(cfg.agents.start)} positions but agents.count = "
            f"{cfg.agents.count}; allowed: one [x, y] per agent"
        )
    _check_faults(cfg)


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
    "recalc.progress_timeout": 0,
    "recalc.stuck_window": 0,
    "circumnavigation.lap_release": False,
    "circumnavigation.leave_clear": False,
}
"""Overrides that switch off every mechanism added so that exploration always finishes
(pooled boundaries, hull fill, arc fit, set-aside targets, stuck detector, lap release,
clear leave; docs/design.md), leaving the paper's scheme with its documented deviations."""


def read_toml(path: str | Path, what: str) -> dict[str, Any]:
    """Parse a TOML file; a missing file or bad TOML is a ConfigError naming the ``what`` file."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"{what} file '{p}' does not exist")
    return _parse_toml(p.read_text(), str(p))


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
