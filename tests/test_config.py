"""des_swarm.config: Table 1 defaults, loading, TOML round trip and refused input."""

from __future__ import annotations

import dataclasses
import math
import re
import tomllib
import typing

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from des_swarm.config import (
    AgentsConfig,
    Config,
    ConfigError,
    ControlConfig,
    RadioConfig,
    RecognitionConfig,
    SimConfig,
    UnstableStepWarning,
    WorldConfig,
    from_dict,
    load,
    parse_overrides,
    parse_value,
    polygon_defects,
    reference,
    stability_bound,
)

# ----------------------------------------------------------------------------- defaults


def test_defaults_equal_paper_table_1():
    c = Config()
    assert c.radio.range == 40.0  # r_c
    assert c.sensing.r_s == 10.0
    assert c.control.d_o == 6.0
    assert c.control.h_alpha == 0.2
    assert c.control.h_beta == 0.9
    assert c.control.epsilon == 0.08
    assert c.control.d_a == 12.0
    assert c.targeting.kappa1 == 0.04
    assert c.targeting.kappa2 == 0.01
    assert c.targeting.rho_gamma == 0.2
    assert (c.control.c1_alpha, c.control.c1_beta, c.control.c1_gamma) == (60.0, 60.0, 30.0)
    # c2 unset means 2 sqrt(c1) (checked in test_control)
    assert (c.control.c2_alpha, c.control.c2_beta, c.control.c2_gamma) == (None, None, None)
    assert c.control.u_max == 8.0


def test_defaults_equal_paper_section_5_scene():
    c = Config()
    assert c.agents.count == 3
    assert c.agents.start is None
    assert c.world.x_range == (-50.0, 50.0)
    assert c.world.y_range == (-50.0, 50.0)
    assert c.world.cell_size == 1.0
    assert sorted(o.kind for o in c.world.obstacles) == ["circle", "polygon"]


def test_default_radio_is_ideal():
    r = Config().radio
    assert r.bandwidth == math.inf
    assert r.latency == 0.0
    assert r.loss == 0.0


# ----------------------------------------------------------------------------- loading


def test_builtin_scenario_equals_experiments_file_and_defaults(repo_root, monkeypatch):
    builtin = load()
    monkeypatch.chdir(repo_root)
    from_file = load("experiments/paper.toml")
    assert builtin == from_file
    assert builtin == Config()
    assert load(repo_root / "experiments" / "paper.toml") == builtin


def test_load_applies_overrides():
    cfg = load(overrides={"radio.loss": 0.25, "agents.count": 5})
    assert cfg.radio.loss == 0.25
    assert cfg.agents.count == 5
    assert cfg.radio.range == 40.0


def test_load_missing_file_names_it(tmp_path):
    missing = tmp_path / "nope.toml"
    with pytest.raises(ConfigError, match="nope.toml") as ei:
        load(missing)
    assert "does not exist" in str(ei.value)


def test_load_malformed_toml_names_the_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[radio\nloss = 0.5\n")
    with pytest.raises(ConfigError, match="not valid TOML") as ei:
        load(bad)
    assert "bad.toml" in str(ei.value)


def test_load_reads_a_partial_file_and_keeps_other_defaults(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text("[radio]\nloss = 0.5\nbandwidth = 1e6\n[agents]\ncount = 4\n")
    cfg = load(f)
    assert cfg == Config().replace({"radio.loss": 0.5, "radio.bandwidth": 1e6, "agents.count": 4})
    assert isinstance(cfg.radio.bandwidth, float)


# ----------------------------------------------------------------------------- TOML round trip

ROUND_TRIP_OVERRIDES = [
    {},
    {"radio.bandwidth": math.inf},
    {"radio.bandwidth": 250_000.0, "radio.latency": 0.004, "radio.loss": 0.3},
    {"agents.start": [[0.0, -40.0], [30.5, 30.25], [-40.0, -40.0]]},
    {"agents.count": 2, "agents.start": [[1.0, 2.0], [3.0, 4.0]], "sim.seed": 17},
    {"control.c2_alpha": 3.5, "control.c2_gamma": 1.0, "comm.map_policy": "full"},
    {"world.obstacles": [], "world.walls": False, "sim.stop_at_full": False},
    {"recognition.enabled": True, "recalc.crossed": False, "sim.control_period": 0.05},
]


@pytest.mark.parametrize("overrides", ROUND_TRIP_OVERRIDES, ids=range(len(ROUND_TRIP_OVERRIDES)))
def test_to_toml_round_trips(overrides, tmp_path):
    cfg = Config().replace(overrides)
    f = tmp_path / "config.toml"
    f.write_text(cfg.to_toml())
    back = load(f)
    assert back == cfg
    assert back.to_toml() == cfg.to_toml()


def test_to_toml_writes_inf_bandwidth_as_toml_inf():
    data = tomllib.loads(Config().to_toml())
    assert data["radio"]["bandwidth"] == math.inf
    assert "c2_alpha" not in data["control"]  # None is omitted, default restored on load


@settings(max_examples=25, deadline=None)
@given(
    loss=st.floats(0.0, 1.0),
    latency=st.one_of(st.just(0.0), st.floats(1e-6, 10.0)),  # 0 or at least one tick
    bandwidth=st.one_of(st.just(math.inf), st.floats(1e-3, 1e12)),
    count=st.integers(1, 20),
    seed=st.integers(0, 2**32),
)
def test_to_toml_round_trips_random_values(loss, latency, bandwidth, count, seed):
    cfg = Config().replace(
        {
            "radio.loss": loss,
            "radio.latency": latency,
            "radio.bandwidth": bandwidth,
            "agents.count": count,
            "sim.seed": seed,
        }
    )
    assert from_dict(tomllib.loads(cfg.to_toml())) == cfg


# ----------------------------------------------------------------------------- replace


def test_replace_sets_one_key_and_leaves_the_original():
    base = Config()
    new = base.replace({"radio.loss": 0.5})
    assert new.radio.loss == 0.5
    assert base.radio.loss == 0.0
    assert dataclasses.replace(new.radio, loss=0.0) == base.radio
    assert new.world == base.world and new.control == base.control


def test_replace_validates():
    with pytest.raises(ConfigError, match="radio.loss"):
        Config().replace({"radio.loss": 1.5})


def test_config_is_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        Config().radio.loss = 0.5  # type: ignore[misc]


# ----------------------------------------------------------------------------- refused input

CIRCLE_OK = {"kind": "circle", "center": [0.0, 0.0], "radius": 5.0}

BAD = [
    # (overrides, substrings the message must contain)
    ({"radoi.loss": 0.1}, ["radoi", "radio"]),
    ({"radio.los": 0.1}, ["radio.los", "loss"]),
    ({"radio.loss": "high"}, ["radio.loss", "a number"]),
    ({"radio.bandwidth": "fast"}, ["radio.bandwidth", "a number"]),
    ({"agents.count": 3.0}, ["agents.count", "an integer"]),
    ({"agents.count": True}, ["agents.count", "an integer"]),
    ({"sim.stop_at_full": 1}, ["sim.stop_at_full", "true or false"]),
    ({"comm.map_policy": 3}, ["comm.map_policy", "a string"]),
    ({"comm.map_policy": "sometimes"}, ["comm.map_policy", "'delta' or 'full'"]),
    ({"radio.loss": 1.5}, ["radio.loss", "1.5", "[0, 1]"]),
    ({"radio.loss": -0.1}, ["radio.loss", "[0, 1]"]),
    ({"radio.latency": -0.5}, ["radio.latency", "0 or a duration in [1e-06"]),
    ({"radio.latency": math.nan}, ["radio.latency", "nan"]),
    ({"radio.bandwidth": 0.0}, ["radio.bandwidth", ">= 0.001"]),
    ({"radio.queue_capacity": 0}, ["radio.queue_capacity", ">= 1"]),
    ({"control.h_alpha": 1.0}, ["control.h_alpha", "(0, 0.999]"]),
    ({"control.h_beta": 0.0}, ["control.h_beta", "(0, 0.999]"]),
    ({"control.epsilon": 1.0}, ["control.epsilon", "[1e-06, 1)"]),
    ({"agents.count": 0}, ["agents.count", "[1, 10000]"]),
    ({"world.x_range": [1.0, 2.0, 3.0]}, ["world.x_range", "2 elements"]),
    ({"world.x_range": [5.0, 5.0], "world.obstacles": []}, ["world.x_range", "low < high"]),
    ({"world.cell_size": -1.0}, ["world.cell_size", "> 0"]),
    ({"sim.control_period": 0.015}, ["sim.control_period", "multiple of sim.dt"]),
    ({"sim.control_period": 0.005}, ["sim.control_period", "k >= 1"]),
    ({"agents.start": [[0.0, 0.0], [1.0, 1.0]]}, ["agents.start", "agents.count = 3"]),
    ({"agents.start": [[0.0, 0.0, 0.0]] * 3}, ["agents.start[0]", "2 elements"]),
    ({"agents.start": [["a", 0.0]] * 3}, ["agents.start[0][0]", "a number"]),
    ({"radio": 3}, ["radio", "must be a table"]),
    ({"radio.loss.x": 1}, ["radio.loss.x"]),
    # representable bounds (issue: accepted, then a traceback)
    ({"sim.t_max": math.inf}, ["sim.t_max", "inf", "[1e-06, 1e+09]"]),
    ({"sim.t_max": "inf"}, ["sim.t_max", "[1e-06, 1e+09]"]),
    ({"radio.latency": 1e308}, ["radio.latency", "1e+308", "1e+09] s"]),
    ({"comm.beacon_period": 1e-9}, ["comm.beacon_period", "1e-09", "1 µs"]),
    ({"sim.dt": 1.5e-6, "sim.control_period": 0.03}, ["sim.dt", "whole number of microseconds"]),
    ({"world.cell_size": math.inf}, ["world.cell_size", "> 0 (finite)"]),
    ({"world.cell_size": 1e-6}, ["world.cell_size", "16,777,216 cells"]),
    ({"world.cell_size": 0.05, "agents.count": 1000}, ["agents.count", "268,435,456"]),
    ({"sensing.r_s": math.inf}, ["sensing.r_s", "(finite)"]),
    ({"world.x_range": [-math.inf, 50.0]}, ["world.x_range[0]", "finite"]),
    ({"agents.count": 100_000_000}, ["agents.count", "[1, 10000]"]),
    ({"agents.count": 400}, ["agents.count", "cannot fit"]),
    ({"agents.start": [[0.0, 0.0], [0.0, 0.0], [10.0, 10.0]]}, ["agents.start[1]", "coincides"]),
    ({"metrics.snapshots": [-1.0]}, ["metrics.snapshots[0]", "[0, sim.t_max"]),
    ({"metrics.snapshots": [500.0]}, ["metrics.snapshots[0]", "[0, sim.t_max"]),
    ({"sensing.period": 0.001}, ["sensing.period", "shorter than sim.dt"]),
    ({"sim.dt": 0.5, "sim.control_period": 0.5}, ["sim.dt", "stability bound", "allow_unstable"]),
    ({"control.c1_gamma": 1e6}, ["sim.dt", "stability bound"]),
    ({"faults.blackouts": [[1.0, 1e300]]}, ["faults.blackouts[0][1]", "or inf"]),
    ({"agents.seed": 2**64}, ["agents.seed"]),
]


@pytest.mark.parametrize("overrides, needles", BAD, ids=[next(iter(o)) for o, _ in BAD])
def test_refused_values_name_key_and_allowed(overrides, needles):
    with pytest.raises(ConfigError) as ei:
        Config().replace(overrides)
    msg = str(ei.value)
    for needle in needles:
        assert needle in msg


def test_unknown_top_level_section_in_file(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text("[raido]\nloss = 0.5\n")
    with pytest.raises(ConfigError, match="raido") as ei:
        load(f)
    assert "radio" in str(ei.value)  # lists the allowed sections


def test_unknown_key_in_section_in_file(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text("[sensing]\nrs = 5.0\n")
    with pytest.raises(ConfigError, match=r"sensing\.rs") as ei:
        load(f)
    assert "r_s" in str(ei.value)


def test_wrong_type_in_file(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('[sensing]\nr_s = "ten"\n')
    with pytest.raises(ConfigError, match=r"sensing\.r_s.*a number"):
        load(f)


BAD_OBSTACLES = [
    (
        [{"kind": "circle", "center": [45.0, 0.0], "radius": 10.0}],
        ["world.obstacles[0]", "outside"],
    ),
    (
        [CIRCLE_OK, {"kind": "polygon", "vertices": [[0, 0], [60, 0], [0, 10]]}],
        ["world.obstacles[1]", "outside the area"],
    ),
    (
        [CIRCLE_OK, {"kind": "polygon", "vertices": [[0, 0], [4, 4], [4, 0], [0, 4]]}],
        ["world.obstacles[1].vertices", "not a simple polygon", "edges 0 and 2 meet"],
    ),
    (
        [{"kind": "polygon", "vertices": [[0, 0], [4, 0], [4, 0], [0, 4]]}],
        ["world.obstacles[0].vertices", "edge 1 has zero length"],
    ),
    (
        [{"kind": "polygon", "vertices": [[0, 0], [4, 0], [2, 2], [4, 4], [0, 4], [2, 2]]}],
        ["world.obstacles[0].vertices", "vertices 2 and 5 coincide"],
    ),
    (
        [{"kind": "polygon", "vertices": [[0, 0], [4, 0], [2, 0], [0, 4]]}],
        ["world.obstacles[0].vertices", "edges 0 and 1 overlap"],
    ),
    (
        [{"kind": "polygon", "vertices": [[0, 0], [1, 1], [2, 2]]}],
        ["world.obstacles[0].vertices", "overlap"],
    ),
    (
        [{"kind": "polygon", "vertices": [[0, 0], [10, 0], [10, 10], [5, 0], [0, 10]]}],
        ["world.obstacles[0].vertices", "edges 0 and 2 meet"],
    ),
    (
        [{"kind": "polygon", "vertices": [[0, 0], [4, 0]]}],
        ["world.obstacles[0].vertices", "2 points", ">= 3"],
    ),
    ([{"kind": "circle", "center": [0.0, 0.0]}], ["world.obstacles[0]", "radius"]),
    ([{"kind": "circle", "radius": 2.0}], ["world.obstacles[0]", "center"]),
    (
        [{"kind": "circle", "center": [0.0, 0.0], "radius": -2.0}],
        ["world.obstacles[0].radius", "> 0"],
    ),
    (
        [{"kind": "circle", "center": [0, 0], "radius": 2.0, "vertices": [[0, 0], [1, 0], [0, 1]]}],
        ["world.obstacles[0]", "no 'vertices'"],
    ),
    (
        [{"kind": "polygon", "center": [0, 0], "vertices": [[0, 0], [1, 0], [0, 1]]}],
        ["world.obstacles[0]", "polygon"],
    ),
    (
        [{"kind": "square", "center": [0, 0], "radius": 2.0}],
        ["world.obstacles[0].kind", "'circle'"],
    ),
    ([{"center": [0, 0], "radius": 2.0}], ["world.obstacles[0]", "kind"]),
    ([{"kind": "circle", "center": [0, 0], "radius": 2.0, "colour": "red"}], ["colour"]),
    ([{"kind": "circle", "center": [0, 0, 0], "radius": 2.0}], ["world.obstacles[0].center"]),
]


@pytest.mark.parametrize("obstacles, needles", BAD_OBSTACLES, ids=range(len(BAD_OBSTACLES)))
def test_refused_obstacles(obstacles, needles):
    with pytest.raises(ConfigError) as ei:
        Config().replace({"world.obstacles": obstacles})
    msg = str(ei.value)
    for needle in needles:
        assert needle in msg


def test_accepted_obstacles_either_orientation():
    square = [[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]]
    for verts in (square, square[::-1]):
        cfg = Config().replace({"world.obstacles": [{"kind": "polygon", "vertices": verts}]})
        assert cfg.world.obstacles[0].vertices == tuple(map(tuple, verts))


def test_obstacle_touching_the_area_edge_is_accepted():
    cfg = Config().replace(
        {"world.obstacles": [{"kind": "circle", "center": [40.0, 0.0], "radius": 10.0}]}
    )
    assert cfg.world.obstacles[0].radius == 10.0


def test_self_intersecting_star_is_refused():
    star = [
        [5 * math.cos(2 * math.pi * k / 5), 5 * math.sin(2 * math.pi * k / 5)]
        for k in (0, 2, 4, 1, 3)
    ]
    with pytest.raises(ConfigError, match=r"obstacles\[0\].*not a simple polygon.*edges 0 and 2"):
        Config().replace({"world.obstacles": [{"kind": "polygon", "vertices": star}]})


NONCONVEX_OK = {
    "notch": [[0, 0], [4, 0], [2, 1], [4, 4], [0, 4]],
    "straight vertex": [[0, 0], [2, 0], [4, 0], [2, 3]],
    "L": [[0, 0], [10, 0], [10, 4], [4, 4], [4, 10], [0, 10]],
    "U": [[0, 0], [12, 0], [12, 10], [8, 10], [8, 3], [4, 3], [4, 10], [0, 10]],
    "simple star": [
        [
            (5 if k % 2 else 2) * math.cos(math.pi * k / 5),
            (5 if k % 2 else 2) * math.sin(math.pi * k / 5),
        ]
        for k in range(10)
    ],
}


@pytest.mark.parametrize("name", NONCONVEX_OK)
def test_simple_polygons_are_accepted_in_either_orientation(name):
    verts = NONCONVEX_OK[name]
    for v in (verts, verts[::-1]):
        cfg = Config().replace({"world.obstacles": [{"kind": "polygon", "vertices": v}]})
        assert cfg.world.obstacles[0].vertices == tuple(tuple(map(float, p)) for p in v)


def test_negative_seed_is_refused():
    with pytest.raises(ConfigError, match=r"sim\.seed"):
        Config().replace({"sim.seed": -1})


def test_negative_c2_is_refused():
    with pytest.raises(ConfigError, match=r"control\.c2_alpha"):
        Config().replace({"control.c2_alpha": -1.0})


def test_control_period_multiple_of_dt_is_accepted():
    # 0.03 / 0.01 is not exactly 3 in binary floating point
    assert Config().replace({"sim.control_period": 0.03}).sim.control_period == 0.03
    assert Config().replace({"sim.dt": 0.02, "sim.control_period": 0.06}).sim.dt == 0.02


def test_int_is_accepted_for_a_float_and_becomes_float():
    cfg = Config().replace({"sensing.r_s": 8})
    assert cfg.sensing.r_s == 8.0 and isinstance(cfg.sensing.r_s, float)


def test_string_inf_is_accepted_for_a_float():
    assert Config().replace({"radio.bandwidth": "inf"}).radio.bandwidth == math.inf


def test_optional_c2_accepts_a_number():
    c = Config().replace({"control.c2_beta": 4.0}).control
    assert c.c2_beta == 4.0 and c.c2_alpha is None


# ----------------------------------------------------------------------------- --set parsing


def test_parse_overrides_types():
    got = parse_overrides(
        [
            "radio.loss=0.5",
            "agents.count=4",
            "radio.bandwidth=inf",
            "sim.stop_at_full=false",
            "recognition.enabled=true",
            "agents.start=[[0, 0], [1.5, -2]]",
            "comm.map_policy=full",
            " sim.seed = 7 ",
            "comm.full_refresh_period = 1e1",
            'metrics.log_messages="quoted"',
        ]
    )
    assert got == {
        "radio.loss": 0.5,
        "agents.count": 4,
        "radio.bandwidth": math.inf,
        "sim.stop_at_full": False,
        "recognition.enabled": True,
        "agents.start": [[0, 0], [1.5, -2]],
        "comm.map_policy": "full",
        "sim.seed": 7,
        "comm.full_refresh_period": 10.0,
        "metrics.log_messages": "quoted",
    }
    assert type(got["agents.count"]) is int
    assert type(got["sim.stop_at_full"]) is bool


@pytest.mark.parametrize("item", ["novalue", "=0.5", " =1"])
def test_parse_overrides_rejects_malformed(item):
    with pytest.raises(ConfigError, match="KEY=VALUE") as ei:
        parse_overrides([item])
    assert repr(item) in str(ei.value)


def test_parse_overrides_value_may_contain_equals():
    assert parse_overrides(["comm.map_policy=a=b"]) == {"comm.map_policy": "a=b"}


def test_parsed_overrides_apply_end_to_end():
    cfg = load(overrides=parse_overrides(["radio.loss=0.5", "agents.start=[[0,0],[1,40],[-40,0]]"]))
    assert cfg.radio.loss == 0.5
    assert cfg.agents.start == ((0.0, 0.0), (1.0, 40.0), (-40.0, 0.0))


def test_parse_overrides_string_for_number_is_refused_on_load():
    with pytest.raises(ConfigError, match=r"radio\.loss.*a number"):
        load(overrides=parse_overrides(["radio.loss=high"]))


@settings(max_examples=40, deadline=None)
@given(x=st.one_of(st.integers(-(2**62), 2**62), st.floats(allow_nan=False)))
def test_parse_value_reads_python_reprs_of_numbers(x):
    got = parse_value(repr(x) if not math.isinf(x) else ("inf" if x > 0 else "-inf"))
    assert got == x
    assert type(got) is type(x)


# ----------------------------------------------------------------------------- reference


def _all_keys() -> list[str]:
    keys = []
    for section in dataclasses.fields(Config):
        sub = typing.get_type_hints(Config)[section.name]
        keys += [f"{section.name}.{f.name}" for f in dataclasses.fields(sub)]
    return keys


def test_reference_lists_every_key_once_with_a_doc():
    rows = reference()
    assert [k for k, _, _ in rows] == _all_keys()
    assert all(doc for _, _, doc in rows)


def test_every_key_can_be_overridden_with_its_own_default():
    d = Config().to_dict()
    for key in _all_keys():
        section, name = key.split(".")
        if name in d[section]:
            assert Config().replace({key: d[section][name]}) == Config()


def test_control_config_defaults_are_validated_like_loaded_values():
    """The dataclass itself refuses what the loader refuses, with the same message."""
    with pytest.raises(ConfigError) as from_python:
        ControlConfig(d_a=0.0)
    with pytest.raises(ConfigError) as from_file:
        from_dict({"control": {"d_a": 0.0}})
    assert "control.d_a" in str(from_python.value)
    assert str(from_python.value) == str(from_file.value)
    assert ControlConfig().d_a == 12.0


@pytest.mark.parametrize(
    "build, needle",
    [
        (lambda: RadioConfig(loss=5.0), "radio.loss = 5.0"),
        (lambda: RadioConfig(latency=1e308), "radio.latency"),
        (lambda: RadioConfig(loss="0.5"), "radio.loss"),
        (lambda: SimConfig(t_max=math.inf), "sim.t_max"),
        (lambda: SimConfig(dt=1e-9), "sim.dt"),
        (lambda: AgentsConfig(count=0), "agents.count"),
        (lambda: WorldConfig(cell_size=math.nan), "world.cell_size"),
        (lambda: Config(sim=SimConfig(dt=0.5, control_period=0.5)), "stability bound"),
        (lambda: Config(radio={"loss": 0.5}), "radio"),
    ],
)
def test_dataclasses_validate_on_construction(build, needle):
    with pytest.raises(ConfigError, match=re.escape(needle)):
        build()


def test_dataclass_coerces_like_the_loader():
    """An int for a float and a list for a tuple become what the loader would make of them."""
    w = WorldConfig(cell_size=2, x_range=[-50, 50])
    assert w.cell_size == 2.0 and isinstance(w.cell_size, float)
    assert w.x_range == (-50.0, 50.0) and isinstance(w.x_range, tuple)
    assert (
        Config(world=w).world == from_dict({"world": {"cell_size": 2, "x_range": [-50, 50]}}).world
    )


def test_allow_unstable_lets_a_large_dt_through_with_a_warning():
    with pytest.warns(UnstableStepWarning, match="sim.dt = 0.05"):
        cfg = Config().replace(
            {"sim.dt": 0.05, "sim.control_period": 0.05, "sim.allow_unstable": True}
        )
    assert cfg.sim.dt == 0.05


def test_default_dt_is_inside_the_stability_bound():
    assert Config().sim.dt < stability_bound(ControlConfig()) < 0.05


def test_stability_bound_falls_with_stiffer_gains():
    soft = stability_bound(ControlConfig())
    assert stability_bound(ControlConfig(c1_gamma=300.0)) < soft
    assert stability_bound(ControlConfig(c1_alpha=600.0)) < soft


def test_recognition_min_step_has_one_default():
    """RecognitionParams (the model) takes its defaults from RecognitionConfig (the config)."""
    from des_swarm.model.recognition import RecognitionParams

    assert RecognitionParams().min_step == RecognitionConfig().min_step == 0.05
    for name in ("straight_tol_deg", "curve_min_turn_deg", "circle_min_rotation_deg", "max_step"):
        assert getattr(RecognitionParams(), name) == getattr(RecognitionConfig(), name)


@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(5, 30))
def test_random_simple_polygons_pass_and_reordered_convex_ones_fail(seed, n):
    rng = np.random.default_rng(seed)
    a = np.sort(rng.uniform(0, 2 * math.pi, n))
    a = a[np.diff(np.concatenate([a, [a[0] + 2 * math.pi]])) > 1e-2]
    gaps = np.diff(np.concatenate([a, [a[0] + 2 * math.pi]]))
    if len(a) < 5 or gaps.max() >= math.pi - 1e-2:
        return  # sorted by angle round the origin is simple only when every gap is < pi
    r = rng.uniform(3.0, 20.0, len(a))
    star_shaped = np.column_stack([r * np.cos(a), r * np.sin(a)]).round(6)
    assert polygon_defects(tuple(map(tuple, star_shaped))) == []
    convex = np.column_stack([20 * np.cos(a), 20 * np.sin(a)])
    swapped = convex.copy()
    swapped[[0, 2]] = swapped[[2, 0]]  # points in convex position: only the hull order is simple
    found = polygon_defects(tuple(map(tuple, swapped)))
    assert found and all("meet" in f for f in found)
