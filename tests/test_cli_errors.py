"""des_swarm.cli: bad input exits with status 2 and one 'des-swarm: error:' line, no traceback.

The required cases run as real ``python -m des_swarm`` subprocesses. One autouse module
fixture starts them all at once, the in-process cases (``cli.main``) run meanwhile, and the
subprocess tests at the end of the module wait for them: interpreter start-up (about 1 s,
mostly importing pandas) is paid in parallel, not once per case.
"""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
import typing
from pathlib import Path

import pytest

from des_swarm import cli
from des_swarm.config import Config

QUICK = ["--quiet", "--no-figures", "--set", "sim.t_max=0.2"]


def _cases(tmp: Path) -> dict[str, tuple[list[str], str]]:
    """name -> (arguments after 'run', text the error line must name); files live in tmp."""
    return {
        "unknown_key": (["--set", "radio.nope=1"], "radio.nope"),
        "out_of_range": (["--set", "radio.loss=1.5"], "radio.loss"),
        "malformed_toml": ([str(tmp / "malformed.toml")], "malformed.toml"),
        "missing_file": ([str(tmp / "no_such_scenario.toml")], "no_such_scenario.toml"),
        "obstacle_outside": (
            ["--set", 'world.obstacles=[{kind = "circle", center = [45.0, 0.0], radius = 10.0}]'],
            "world.obstacles[0]",
        ),
        # refused by the World / Simulation, after the config itself validated.
        # no room: 5 agents 12 m apart in the 8 x 8 m square left by a 6 m start clearance.
        # (The default 100 x 100 m world with agents.count=500 fails the same way, but only
        # after 101,000 rejection-sampling attempts, ~18 s, too slow for the suite.)
        "too_many_agents": (
            [
                "--set",
                "world.x_range=[-10, 10]",
                "--set",
                "world.y_range=[-10, 10]",
                "--set",
                "world.obstacles=[]",
                "--set",
                "agents.count=5",
            ],
            "agents.count",
        ),
    }


def _run(args: list[str], cwd: Path) -> subprocess.Popen:
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    return subprocess.Popen(
        [sys.executable, "-m", "des_swarm", *args],
        cwd=cwd,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


@pytest.fixture(scope="module", autouse=True)
def _started(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("cli")
    (tmp / "malformed.toml").write_text("[radio]\nloss = = 0.5\n")
    procs = {}
    for name, (args, _) in _cases(tmp).items():
        out = tmp / "runs" / name
        procs[name] = _run(["run", *args, *QUICK, "--out", str(out)], tmp)
    procs["keys"] = _run(["keys"], tmp)
    yield tmp, procs
    for p in procs.values():  # only if a test failed before waiting for them
        if p.poll() is None:
            p.kill()
            p.communicate()


# In-process (cli.main) for further bad inputs: same handler, no interpreter start-up.
IN_PROCESS = [
    (["--set", "agents.count=many"], "agents.count"),
    (["--set", "agents.count=2.5"], "agents.count"),
    (["--set", "sim.stop_at_full=1"], "sim.stop_at_full"),
    (["--set", "novalue"], "novalue"),
    (["--set", "raido.loss=0.5"], "raido"),
    (["--set", "sim.control_period=0.015"], "sim.control_period"),
    (["--set", "agents.start=[[0, 0]]"], "agents.start"),
    (["--set", "world.cell_size=0.3"], "world.cell_size"),
    (["--set", "agents.start=[[0, 0], [0, 60], [10, 10]]"], "agents.start[1]"),
    (["--set", "agents.start=[[18, -16], [0, 40], [-40, -40]]"], "agents.start[0]"),
    (["--set", 'world.obstacles=[{kind = "blob", center = [0, 0], radius = 1.0}]'], "kind"),
]


@pytest.mark.parametrize("args, needle", IN_PROCESS, ids=[a[-1] for a, _ in IN_PROCESS])
def test_bad_input_in_process(args, needle, tmp_path, capsys):
    rc = cli.main(["run", *args, *QUICK, "--out", str(tmp_path / "out")])
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert rc == 2
    assert len(lines) == 1 and lines[0].startswith("des-swarm: error:")
    assert needle in lines[0]
    assert captured.out == ""
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("args", [["--seed", "-1"], ["--set", "sim.seed=-1"]])
def test_negative_seed_is_bad_input(args, tmp_path, capsys):
    rc = cli.main(["run", *args, *QUICK, "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.startswith("des-swarm: error:") and "seed" in err


def test_valid_short_run_exits_0_in_process(tmp_path, capsys):
    out = tmp_path / "out"
    assert cli.main(["run", *QUICK, "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert "des-swarm: error" not in captured.err
    assert "coverage" in captured.out
    assert out.is_dir()


def test_unknown_section_in_file_in_process(tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_text("[raido]\nloss = 0.5\n")
    assert cli.main(["run", str(f), *QUICK, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("des-swarm: error:") and "raido" in err


# Subprocesses (started by _started).


@pytest.fixture(scope="module")
def results(_started):
    tmp, procs = _started
    done = {}
    for name, p in procs.items():
        stdout, stderr = p.communicate(timeout=120)
        done[name] = (p.returncode, stdout, stderr)
    return tmp, done


def _check_bad_input(results, name: str) -> None:
    tmp, done = results
    rc, stdout, stderr = done[name]
    needle = _cases(tmp)[name][1]
    assert "Traceback" not in stderr and "Traceback" not in stdout
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr
    assert lines[0].startswith("des-swarm: error:"), stderr
    assert needle in lines[0]
    assert rc == 2
    assert not (tmp / "runs" / name).exists()


@pytest.mark.parametrize("name", list(_cases(Path("tmp"))))
def test_bad_input_exits_2_with_one_error_line(results, name):
    _check_bad_input(results, name)


def test_keys_lists_every_key(results):
    _, done = results
    rc, stdout, stderr = done["keys"]
    assert rc == 0, stderr
    rows = [line for line in stdout.splitlines() if line.startswith("| `")]
    listed = [line.split("`")[1] for line in rows]
    expected = []
    for section in dataclasses.fields(Config):
        sub = typing.get_type_hints(Config)[section.name]
        expected += [f"{section.name}.{f.name}" for f in dataclasses.fields(sub)]
    assert listed == expected
    for row in rows:  # | `key` | `default` | meaning |
        cells = [c.strip() for c in row.strip("|").split(" | ")]
        assert len(cells) == 3 and all(cells), row


# Run folders, failures of the surroundings, internal errors (issue: nothing lost, nothing
# confusing). In-process, tiny runs.


def _main(argv, capsys):
    capsys.readouterr()
    rc = cli.main(argv)
    c = capsys.readouterr()
    return rc, c.out, c.err


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


RUN = ["run", *QUICK]


def test_out_empty_string_is_refused_and_writes_nothing(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "config.toml").write_text("mine")
    rc, _, err = _main([*RUN, "--out", ""], capsys)
    assert rc == 2 and "--out ''" in _one_line(err)
    assert (tmp_path / "config.toml").read_text() == "mine"


def test_out_naming_a_file_is_refused_before_the_run(tmp_path, capsys, monkeypatch):
    target = tmp_path / "afile"
    target.write_text("x")
    ran = []
    monkeypatch.setattr("des_swarm.sim.simulation.Simulation.run", lambda self: ran.append(1))
    rc, _, err = _main([*RUN, "--out", str(target)], capsys)
    assert rc == 2 and "is a file" in _one_line(err)
    assert ran == []  # checked before any simulation


def test_a_folder_that_is_not_a_run_is_refused_even_with_force(tmp_path, capsys):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep me")
    for extra in ([], ["--force"]):
        rc, _, err = _main([*RUN, "--out", str(mine), *extra], capsys)
        assert rc == 2 and "not a des_swarm run (notes.txt)" in _one_line(err)
    assert [p.name for p in mine.iterdir()] == ["notes.txt"]


def test_replacing_a_named_run_needs_force_and_leaves_none_of_the_old_files(tmp_path, capsys):
    out = tmp_path / "r"
    assert _main([*RUN, "--set", "metrics.replay_period=0.1", "--out", str(out)], capsys)[0] == 0
    assert (out / "replay.npz").is_file()
    rc, _, err = _main([*RUN, "--seed", "1", "--out", str(out)], capsys)
    assert rc == 2 and "--force" in _one_line(err)
    assert json.loads((out / "summary.json").read_text())["seed"] == 0  # untouched
    assert _main([*RUN, "--seed", "1", "--out", str(out), "--force"], capsys)[0] == 0
    assert json.loads((out / "summary.json").read_text())["seed"] == 1
    assert not (out / "replay.npz").exists()  # the old run's file is gone
    assert [p.name for p in tmp_path.iterdir()] == ["r"]  # no temporary folder left


def test_the_default_scratch_folder_is_simply_replaced(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    quick = ["run", "--quiet", "--no-figures", "--set", "sim.t_max=0.2"]
    assert _main([*quick, "--set", "metrics.replay_period=0.1"], capsys)[0] == 0
    assert _main([*quick, "--seed", "2"], capsys)[0] == 0
    latest = tmp_path / "runs" / "latest"
    assert json.loads((latest / "summary.json").read_text())["seed"] == 2
    assert not (latest / "replay.npz").exists()


def test_snapshots_out_of_range_are_refused(tmp_path, capsys):
    rc, _, err = _main([*RUN, "--snapshots", "-1", "--out", str(tmp_path / "o")], capsys)
    assert rc == 2 and "metrics.snapshots[0]" in _one_line(err)


def test_a_scenario_that_is_not_utf8_is_one_line(tmp_path, capsys):
    f = tmp_path / "latin1.toml"
    f.write_bytes(b"[sim]\nt_max = 1.0\n# caf\xe9\n")
    rc, _, err = _main(["run", str(f), "--quiet", "--out", str(tmp_path / "o")], capsys)
    assert rc == 2 and "not UTF-8" in _one_line(err) and "latin1.toml" in err


def test_a_directory_as_scenario_is_one_line(tmp_path, capsys):
    rc, _, err = _main(["run", str(tmp_path), "--quiet", "--out", str(tmp_path / "o")], capsys)
    line = _one_line(err)
    assert (
        rc == 2 and str(tmp_path) in line and ("is a directory" in line or "no such file" in line)
    )


def test_argparse_errors_are_one_line(capsys):
    rc, _, err = _main(["run", "--seed", "abc"], capsys)
    assert rc == 2 and _one_line(err).startswith("des-swarm: error: argument --seed")


def test_an_io_failure_is_one_line_and_exit_1(tmp_path, capsys, monkeypatch):
    def full(*args, **kwargs):
        raise OSError(28, "No space left on device", "maps.npz")

    monkeypatch.setattr("des_swarm.results.output._write_files", full)
    rc, _, err = _main([*RUN, "--out", str(tmp_path / "o")], capsys)
    assert rc == 1 and "No space left on device: maps.npz" in _one_line(err)
    assert not (tmp_path / "o").exists()
    assert [p.name for p in tmp_path.iterdir()] == []  # the temporary folder is gone too


def test_an_interrupt_is_one_line_and_exit_130(tmp_path, capsys, monkeypatch):
    def interrupted(self):
        raise KeyboardInterrupt

    monkeypatch.setattr("des_swarm.sim.simulation.Simulation.run", interrupted)
    rc, _, err = _main([*RUN, "--out", str(tmp_path / "o")], capsys)
    assert rc == 130 and _one_line(err) == "des-swarm: interrupted"


def test_an_internal_error_is_one_line_with_the_traceback_in_a_file(tmp_path, capsys, monkeypatch):
    def bug(self):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr("des_swarm.sim.simulation.Simulation.run", bug)
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    monkeypatch.setattr("tempfile.tempdir", None)
    rc, _, err = _main([*RUN, "--out", str(tmp_path / "o")], capsys)
    line = _one_line(err)
    assert rc == 1 and "internal error: ZeroDivisionError: a bug" in line and "--debug" in line
    logs = list(tmp_path.glob("des-swarm-*.log"))
    assert len(logs) == 1 and logs[0].name in line
    assert "Traceback" in logs[0].read_text() and "ZeroDivisionError" in logs[0].read_text()
    with pytest.raises(ZeroDivisionError):  # --debug: the traceback itself
        cli.main([*RUN, "--out", str(tmp_path / "o"), "--debug"])


def test_unstable_dt_is_refused_and_allow_unstable_warns_in_one_line(tmp_path, capsys):
    dt = ["--set", "sim.dt=0.05", "--set", "sim.control_period=0.05"]
    rc, _, err = _main([*RUN, *dt, "--out", str(tmp_path / "a")], capsys)
    assert rc == 2 and "stability bound" in _one_line(err)
    rc, _, err = _main(
        [*RUN, *dt, "--set", "sim.allow_unstable=true", "--out", str(tmp_path / "b")], capsys
    )
    assert rc == 0
    assert _one_line(err).startswith("des-swarm: warning: sim.dt = 0.05 is beyond")
