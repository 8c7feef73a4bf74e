"""Properties of the command line over the whole input schema (Hypothesis).

For any key and any value of any TOML type (nan, inf, huge, tiny, empty, the
wrong type), ``des-swarm run`` either exits 2 with one ``des-swarm: error:``
line that names the key, or completes and never runs past ``sim.t_max``. The
same holds for every top-level key of experiment and tuning files, and for
``animate``'s options. Never a traceback, never exit status 1.

Everything runs in-process (``cli.main``) with tiny runs (``sim.t_max`` of
0.05 s), so the suite stays fast. An accepted value whose run would be long
(a large ``sim.t_max``, many runs, a big video) is checked up to the point
where the command would start computing, and not run to the end: the loader
accepted it, which is what the property is about, and the run it asks for is
bounded by the key's stated limits.
"""

from __future__ import annotations

import dataclasses
import datetime
import json
import math
import shutil
import typing
from pathlib import Path

import pytest
import tomli_w
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from hypothesis.errors import InvalidArgument

from des_swarm import cli
from des_swarm import config as cfgmod
from des_swarm.config import Config, ConfigError

T_MAX = 0.05
KEYS = [key for key, _, _ in cfgmod.reference()]
EXAMPLES = {"run": 300, "experiment": 30, "tuning": 40, "animate": 60}
"""max_examples per property (the report quotes these numbers)."""

NASTY = [
    math.nan,
    math.inf,
    -math.inf,
    1e308,
    -1e308,
    5e-324,
    1e-9,
    0.0,
    -1.0,
    2**63 - 1,
    -(2**63),
    0,
    "",
    "x",
    True,
    [],
    {},
    [math.nan],
    datetime.date(2020, 1, 1),
]
"""Hand-picked values tried for every key (besides the random ones)."""

scalars = st.one_of(
    st.booleans(),
    st.integers(min_value=-(2**63), max_value=2**63 - 1),
    st.integers(min_value=-5, max_value=200),
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-100.0, max_value=200.0),
    st.sampled_from([0.0, 1e-9, 5e-324, 1e-6, 1e9, 1e15, 1e16, 1e308, math.inf, math.nan]),
    st.text(max_size=6),
    st.dates(),
)
toml_values = st.recursive(
    scalars,
    lambda inner: (
        st.lists(inner, max_size=4)
        | st.dictionaries(
            st.sampled_from(["kind", "center", "radius", "x", "label"]), inner, max_size=3
        )
    ),
    max_leaves=8,
)


@dataclasses.dataclass
class Outcome:
    rc: int
    out: str
    err: str


def _main(argv: list[str], capsys) -> Outcome:
    capsys.readouterr()
    rc = cli.main(argv)
    captured = capsys.readouterr()
    return Outcome(rc, captured.out, captured.err)


def _one_error_line(o: Outcome, *needles: str) -> str:
    """Exit 2, one ``des-swarm: error:`` line, nothing on stdout; returns the line."""
    lines = o.err.strip().splitlines()
    assert o.rc == 2, (o.rc, o.err)
    assert len(lines) == 1, o.err
    assert lines[0].startswith("des-swarm: error:"), o.err
    if needles:
        assert any(n in lines[0] for n in needles), (needles, lines[0])
    return lines[0]


def _event(text: str) -> None:
    """Count an outcome in Hypothesis' statistics (``--hypothesis-show-statistics``)."""
    try:
        event(text)
    except InvalidArgument:  # outside @given (the hand-picked values)
        pass


def _no_traceback(o: Outcome) -> None:
    assert "Traceback" not in o.err and "internal error" not in o.err, o.err
    assert o.rc in (0, 2), (o.rc, o.err)


def _names_the_key(line: str, key: str) -> bool:
    """The error names ``key``, or its section and field (cross-field checks name several)."""
    section, _, name = key.partition(".")
    return key in line or (f"{section}." in line and name in line)


def _scenario(key: str, value) -> dict:
    section, _, name = key.partition(".")
    data: dict = {"sim": {"t_max": T_MAX}, "metrics": {"log_messages": False}}
    data.setdefault(section, {})[name] = value
    return data


def _write_toml(path: Path, data: dict) -> bool:
    """Write ``data`` as TOML; False if TOML cannot express it (e.g. a list with None)."""
    try:
        path.write_text(tomli_w.dumps(data))
    except (TypeError, ValueError):
        return False
    return True


def _check_run(key: str, value, tmp: Path, capsys) -> None:
    scenario = tmp / "s.toml"
    if not _write_toml(scenario, _scenario(key, value)):
        return
    try:  # what the loader says decides whether the run is cheap enough to finish here
        cfg = cfgmod.load(scenario)
    except ConfigError:
        cfg = None
    out = tmp / "out"
    if cfg is not None and (cfg.sim.t_max > 1.0 or cfg.world.cell_size < 0.2):
        _event("run: accepted, long run not finished here")
        return  # accepted; a long run (bounded by its keys' limits) is not run to the end here
    o = _main(["run", str(scenario), "--quiet", "--no-figures", "--out", str(out)], capsys)
    _no_traceback(o)
    if o.rc == 2:
        line = _one_error_line(o)
        if cfg is None:
            assert _names_the_key(line, key), (key, line)
        assert not out.exists()
        _event("run: exit 2, refused by the loader" if cfg is None else "run: exit 2, by the world")
    else:
        _event("run: completed")
        assert cfg is not None, (key, value, "refused by the loader but the run exited 0")
        summary = json.loads((out / "summary.json").read_text())
        assert summary["sim_time"] <= cfg.sim.t_max + 1e-9
        assert "results in" in o.out
    shutil.rmtree(out, ignore_errors=True)


@pytest.mark.parametrize("key", KEYS)
def test_run_refuses_or_completes_for_nasty_values_of_every_key(key, tmp_path, capsys):
    for value in NASTY:
        _check_run(key, value, tmp_path, capsys)


DEFAULTS = Config().to_dict()


def _near_default(key: str) -> st.SearchStrategy:
    """Values near the key's default (scaled, shifted, negated): often valid, often at an edge."""
    section, _, name = key.partition(".")
    default = DEFAULTS[section].get(name)
    if isinstance(default, bool) or default is None:
        return st.booleans() | st.floats(min_value=0.0, max_value=100.0)
    if isinstance(default, int):
        return st.integers(min_value=-3, max_value=12).map(lambda k: default + k)
    if isinstance(default, float):
        if not math.isfinite(default):
            return st.sampled_from([0.0, 1.0, 1e3, 1e6, math.inf, -math.inf])
        factors = st.sampled_from([0.0, 1e-6, 0.1, 0.5, 0.99, 1.0, 1.01, 2.0, 10.0, 1e3, -1.0])
        return factors.map(lambda f: default * f if default else f)
    if isinstance(default, str):
        return st.sampled_from([default, default.upper(), "", "none"])
    return st.just(default) | st.lists(st.just(default), max_size=2)


@settings(
    max_examples=EXAMPLES["run"],
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(data=st.data())
def test_run_refuses_or_completes_for_any_value(data, tmp_path, capsys):
    key = data.draw(st.sampled_from(KEYS), label="key")
    value = data.draw(toml_values | _near_default(key), label="value")
    _check_run(key, value, tmp_path, capsys)


def test_every_section_of_the_schema_is_covered():
    sections = {f.name for f in dataclasses.fields(Config)}
    assert {k.split(".")[0] for k in KEYS} == sections
    for section in dataclasses.fields(Config):
        sub = typing.get_type_hints(Config)[section.name]
        assert all(f"{section.name}.{f.name}" in KEYS for f in dataclasses.fields(sub))


# -- experiment files ------------------------------------------------------------------------

EXPERIMENT = {
    "replications": 1,
    "set": {"sim.t_max": T_MAX, "metrics.log_messages": False},
    "factors": {"radio.loss": [0.0]},
}
EXPERIMENT_KEYS = ["scenario", "replications", "seed", "design", "metrics", "set", "factors"]
EXPERIMENT_KEYS += ["base", "name", "profiles"]


def _refused_or_completed(
    command: str, path: Path, out: Path, loaded, product: str, capsys, clean: bool = True
) -> None:
    """Run ``des-swarm COMMAND path``: exit 2 with one error line exactly when the file was
    refused on loading (``loaded`` None; with ``clean``, leaving no ``product``), else
    complete with ``product`` written."""
    o = _main([command, str(path), "--out", str(out), "--workers", "1", "--quiet"], capsys)
    _no_traceback(o)
    if o.rc == 2:
        line = _one_error_line(o)
        assert loaded is None, line
        if clean:
            assert not (out / product).exists()
        _event(f"{command}: exit 2")
    else:
        _event(f"{command}: completed")
        assert loaded is not None
        assert (out / product).is_file()
    shutil.rmtree(out, ignore_errors=True)


@settings(
    max_examples=EXAMPLES["experiment"],
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(key=st.sampled_from(EXPERIMENT_KEYS), value=toml_values)
def test_sweep_refuses_or_completes_for_any_experiment_value(key, value, tmp_path, capsys):
    from des_swarm.study import experiment

    path = tmp_path / "e.toml"
    if not _write_toml(path, {**EXPERIMENT, key: value}):
        return
    try:
        exp = experiment.load(path)
    except ConfigError:
        exp = None
    if exp is not None:
        runs = exp.runs()
        if len(runs) > 2 or max(r.config.sim.t_max for r in runs) > 1.0:
            _event("sweep: accepted, not run here")
            return  # accepted; too many or too long runs to finish here
    _refused_or_completed("sweep", path, tmp_path / "sweep", exp, "runs.csv", capsys)


# -- tuning files ----------------------------------------------------------------------------

TUNING = {
    "sampler": "grid",
    "replications": 1,
    "holdout_replications": 2,
    "set": {"sim.t_max": T_MAX, "metrics.log_messages": False},
    "space": {"recalc.crossed": [True]},
}
TUNING_KEYS = ["scenario", "objective", "sampler", "budget", "replications", "seed"]
TUNING_KEYS += ["holdout_replications", "holdout_seed", "set", "profiles", "space", "name"]


@settings(
    max_examples=EXAMPLES["tuning"],
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(key=st.sampled_from(TUNING_KEYS), value=toml_values)
def test_tune_refuses_or_completes_for_any_tuning_value(key, value, tmp_path, capsys):
    from des_swarm.study import tuning

    path = tmp_path / "t.toml"
    if not _write_toml(path, {**TUNING, key: value}):
        return
    try:
        spec = tuning.load(path)
    except ConfigError:
        spec = None
    if spec is not None:
        cost = (spec.replications + spec.holdout_replications) * len(spec.profiles)
        points = math.prod(len(p.grid()) for p in spec.space) if spec.sampler == "grid" else 9
        if spec.sampler != "grid" or cost * (points + 1) > 8 or spec.base({}).sim.t_max > 1.0:
            _event("tune: accepted, not run here")
            return  # accepted; too many or too long runs to finish here
    _refused_or_completed("tune", path, tmp_path / "tune", spec, "summary.md", capsys, False)


# -- animate's options -----------------------------------------------------------------------


@pytest.fixture(scope="module")
def replay_run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("replay") / "run"
    rc = cli.main(
        [
            "run",
            "--quiet",
            "--no-figures",
            "--set",
            "sim.t_max=0.3",
            "--set",
            "metrics.replay_period=0.1",
            "--out",
            str(out),
        ]
    )
    assert rc == 0
    return out


option_values = st.one_of(
    st.integers(min_value=-3, max_value=130),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(["0", "inf", "-inf", "nan", "1e-9", "1e308", "", "abc", "3.5", "1e3"]),
)


@settings(
    max_examples=EXAMPLES["animate"],
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(
    option=st.sampled_from(["--fps", "--speed", "--dpi"]),
    value=option_values,
)
def test_animate_refuses_or_renders_for_any_option_value(
    option, value, replay_run, tmp_path, capsys
):
    from des_swarm.viz.animate import MAX_FRAMES, check_options

    text = str(value)
    opts = {"--fps": "15", "--speed": "6", "--dpi": "20"} | {option: text}
    try:  # what argparse and the option check make of it
        fps, speed, dpi = int(opts["--fps"]), float(opts["--speed"]), int(opts["--dpi"])
        check_options(fps, speed, dpi)
        ok = 0.3 * fps / speed + 2 <= MAX_FRAMES
    except ValueError:
        ok = False
    if ok and (0.3 * fps / speed > 40 or dpi > 60):
        _event("animate: accepted, not rendered here")
        return  # accepted; a video too large to render here
    out = tmp_path / "v.gif"
    argv = ["animate", str(replay_run), "--out", str(out), "--quiet"]
    for k, v in opts.items():
        argv.append(f"{k}={v}")
    o = _main(argv, capsys)
    _no_traceback(o)
    if ok:
        assert o.rc == 0, o.err
        assert out.is_file()
        out.unlink()
        _event("animate: rendered")
    else:
        _one_error_line(o, option)
        assert not out.exists()
        _event("animate: exit 2")


@pytest.mark.parametrize(
    "option, value",
    [("--dpi", "0"), ("--speed", "inf"), ("--speed", "1e-9"), ("--speed", "nan"), ("--fps", "0")],
)
def test_animate_issue_cases_get_one_line(option, value, replay_run, tmp_path, capsys):
    o = _main(["animate", str(replay_run), "--out", str(tmp_path / "v.gif"), option, value], capsys)
    _no_traceback(o)
    _one_error_line(o, option)
