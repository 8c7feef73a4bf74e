"""des_swarm.cli: bad input exits with status 2 and one 'des-swarm: error:' line, no traceback.

The required cases run as real ``python -m des_swarm`` subprocesses. One autouse module
fixture starts them all at once, the in-process cases (``cli.main``) run meanwhile, and the
subprocess tests at the end of the module wait for them: interpreter start-up (about 1 s,
mostly importing pandas) is paid in parallel, not once per case.
"""

from __future__ import annotations

import dataclasses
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
