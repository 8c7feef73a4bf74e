"""Sweep and tuning folders belong to one experiment; corrupt records; checks before computing."""

from __future__ import annotations

import json
import warnings

import pytest

from des_swarm import cli
from des_swarm.study import experiment
from des_swarm.study.sweep import CorruptRunWarning, check_scheduler, sweep

ONE = """
replications = 1
[set]
"sim.t_max" = 0.2
"metrics.log_messages" = false
[factors]
"radio.loss" = [0.0, 0.5]
"""


def _exp(tmp_path, text=ONE, name="e.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _main(argv, capsys):
    capsys.readouterr()
    rc = cli.main(argv)
    c = capsys.readouterr()
    lines = c.err.strip().splitlines()
    assert "Traceback" not in c.err
    return rc, lines


def test_a_different_experiment_in_a_sweep_folder_is_refused_naming_the_difference(
    tmp_path, capsys
):
    out = tmp_path / "o"
    assert _main(["sweep", str(_exp(tmp_path)), "--out", str(out), "--quiet"], capsys)[0] == 0
    before = (out / "experiment.toml").read_text()
    other = _exp(tmp_path, ONE.replace("[0.0, 0.5]", "[0.0, 0.7]"))
    rc, lines = _main(["sweep", str(other), "--out", str(out), "--quiet"], capsys)
    assert rc == 2 and len(lines) == 1
    assert "different sweep: factors.radio.loss = [0.0, 0.5] there, [0.0, 0.7] here" in lines[0]
    assert (out / "experiment.toml").read_text() == before


def test_the_same_experiment_with_more_replications_resumes(tmp_path):
    out = tmp_path / "o"
    sweep(experiment.load(_exp(tmp_path)), out, 1, progress=False, report=False)
    more = _exp(tmp_path, ONE.replace("replications = 1", "replications = 2"))
    runs = sweep(experiment.load(more), out, 1, progress=False, report=False)
    assert len(runs) == 4 and set(runs.status) == {"ok"}


def test_a_folder_that_is_not_a_sweep_is_refused(tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("x")
    rc, lines = _main(["sweep", str(_exp(tmp_path)), "--out", str(out), "--quiet"], capsys)
    assert rc == 2 and "not a sweep directory (it holds thesis.tex)" in lines[0]


def test_a_corrupt_run_record_is_moved_aside_reported_and_redone(tmp_path):
    out = tmp_path / "o"
    first = sweep(experiment.load(_exp(tmp_path)), out, 1, progress=False, report=False)
    victim = out / "runs" / f"{first.run_id[0]}.json"
    victim.write_text(victim.read_text()[:40])  # truncated
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        again = sweep(experiment.load(_exp(tmp_path)), out, 1, progress=False, report=False)
    said = [str(w.message) for w in caught if issubclass(w.category, CorruptRunWarning)]
    assert len(said) == 1 and victim.name in said[0] and "redone" in said[0]
    assert list(again.status) == ["ok", "ok"]
    assert json.loads(victim.read_text())["status"] == "ok"
    assert (out / "runs" / f"{first.run_id[0]}.corrupt-0.json").is_file()
    cols = ["run_id", "coverage", "distance_travelled"]
    assert again[cols].equals(first[cols])  # the redone run is the same run


def test_a_corrupt_record_is_one_warning_line_on_the_command_line(tmp_path, capsys):
    out = tmp_path / "o"
    exp = _exp(tmp_path)
    assert _main(["sweep", str(exp), "--out", str(out), "--quiet"], capsys)[0] == 0
    victim = sorted((out / "runs").glob("*.json"))[0]
    victim.write_bytes(b"\xff\xfe not json")
    rc, lines = _main(["sweep", str(exp), "--out", str(out), "--quiet"], capsys)
    assert rc == 0
    assert (
        len(lines) == 1 and lines[0].startswith("des-swarm: warning:") and "moved aside" in lines[0]
    )


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--workers", "0"], "--workers 0"),
        (["--workers", "-3"], "--workers -3"),
        (["--scheduler", "tcp://host:port"], "--scheduler"),
        (["--scheduler", "http//x"], "--scheduler"),
        (["--scheduler", "tcp://h:70000"], "65535"),
        (["--scheduler", "tcp://127.0.0.1:8786", "--workers", "4"], "--workers 4 has no effect"),
    ],
)
def test_sweep_options_are_checked_before_anything_runs(tmp_path, capsys, args, needle):
    out = tmp_path / "o"
    rc, lines = _main(["sweep", str(_exp(tmp_path)), "--out", str(out), *args], capsys)
    assert rc == 2 and len(lines) == 1 and needle in lines[0]
    assert not out.exists()


def test_an_unreachable_scheduler_is_one_line_and_exit_1(tmp_path, capsys):
    rc, lines = _main(
        ["sweep", str(_exp(tmp_path)), "--out", str(tmp_path / "o"), "--quiet"]
        + ["--scheduler", "tcp://127.0.0.1:9"],
        capsys,
    )
    assert rc == 1 and len(lines) == 1 and "cannot reach the Dask scheduler" in lines[0]


def test_an_unknown_metric_is_refused_before_any_run(tmp_path, capsys):
    text = 'metrics = ["coverage", "time_to_coverage_9"]\n' + ONE
    out = tmp_path / "o"
    rc, lines = _main(["sweep", str(_exp(tmp_path, text)), "--out", str(out)], capsys)
    assert rc == 2 and len(lines) == 1
    assert "'time_to_coverage_9' is not a metric; did you mean time_to_coverage_9" in lines[0]
    assert not out.exists()


def test_a_huge_experiment_is_refused_at_once(tmp_path):
    text = ONE.replace("replications = 1", "replications = 100000")
    with pytest.raises(experiment.ConfigError, match="at most 100,000 runs"):
        experiment.load(_exp(tmp_path, text))


def test_check_scheduler_accepts_the_usual_forms():
    for address in ("tcp://10.0.0.5:8786", "localhost:8786", "tls://h.example.org:1", "[::1]:8786"):
        check_scheduler(address)


@pytest.mark.parametrize(
    "space, needle",
    [
        ('"recalc.period" = { low = 0, high = 20, step = -5 }', "step = -5"),
        ('"recalc.period" = { low = 0, high = 20, step = 0 }', "step = 0"),
        ('"recalc.period" = { low = 0, high = inf }', "finite"),
        ('"recalc.period" = { low = 0, high = 1, step = 1e-9 }', "values"),
    ],
)
def test_tuning_ranges_are_checked(tmp_path, space, needle):
    from des_swarm.study import tuning

    path = tmp_path / "t.toml"
    path.write_text(f'sampler = "grid"\n[space]\n{space}\n')
    with pytest.raises(tuning.ConfigError, match="space.recalc.period") as err:
        tuning.load(path)
    assert needle in str(err.value)


def test_a_different_tuning_in_a_tuning_folder_is_refused(tmp_path, capsys):
    text = (
        'sampler = "grid"\nreplications = 1\nholdout_replications = 2\n[set]\n'
        '"sim.t_max" = 0.05\n"metrics.log_messages" = false\n[space]\n"recalc.crossed" = [true]\n'
    )
    path = tmp_path / "t.toml"
    path.write_text(text)
    out = tmp_path / "o"
    assert (
        _main(["tune", str(path), "--out", str(out), "--quiet", "--workers", "1"], capsys)[0] == 0
    )
    path.write_text(text.replace("[true]", "[false]"))
    rc, lines = _main(["tune", str(path), "--out", str(out), "--quiet"], capsys)
    assert (
        rc == 2
        and "different tuning: space.recalc.crossed = [true] there, [false] here" in lines[0]
    )
