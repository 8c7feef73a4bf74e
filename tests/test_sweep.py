"""Experiments and the sweep runner: validation, common random numbers, resume, Dask parity."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from des_swarm.config import ConfigError
from des_swarm.study import experiment
from des_swarm.study.sweep import sweep

ROOT = Path(__file__).parents[1]

TINY = """
replications = 2
[set]
"sim.t_max" = 2.0
[factors]
"radio.range" = [40.0, 0.0]
"radio.loss" = [0.0, 0.5]
"""


def write(tmp_path, text, name="exp.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    "text, words",
    [
        ('replications = 2\nbogus = 1\n[factors]\n"radio.range" = [1.0]\n', ["bogus"]),
        ('[factors]\n"radio.range" = []\n', ["factors.radio.range", "non-empty"]),
        ('[factors]\n"radio.range" = ["far"]\n', ["radio.range", "'far'", "number"]),
        ('[factors]\n"radio.nope" = [1.0]\n', ["radio.nope"]),
        ('replications = 0\n[factors]\n"radio.range" = [1.0]\n', ["replications"]),
        ('design = "random"\n[factors]\n"radio.range" = [1.0]\n', ["design"]),
        ("[factors]\n", ["[factors] is empty"]),
        ('[factors]\n"radio.loss" = [0.0, 1.5]\n', ["radio.loss", "1.5"]),
        ('scenario = "missing.toml"\n[factors]\n"radio.loss" = [0.0]\n', ["missing.toml"]),
        ('[factors]\n"radio.range" = [1.0]\n[base]\n"radio.range" = 2.0\n', ["base.radio.range"]),
    ],
)
def test_bad_experiments_are_refused_before_any_run(tmp_path, text, words):
    path = write(tmp_path, text)
    with pytest.raises(ConfigError) as err:
        experiment.load(path)
    for word in words:
        assert word in str(err.value)
    out = tmp_path / "out"
    proc = subprocess.run(
        [sys.executable, "-m", "des_swarm", "sweep", str(path), "--out", str(out), "--quiet"],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.startswith("des-swarm: error:")
    assert not out.exists()


def test_designs_and_common_random_numbers(tmp_path):
    grid = experiment.load(write(tmp_path, TINY))
    runs = grid.runs()
    assert len(runs) == 2 * 2 * 2
    assert len({r.run_id for r in runs}) == len(runs)
    for k in (0, 1):
        assert {r.seed for r in runs if r.replication == k} == {k}  # the same seed at every level
    text = 'design = "ofat"\n' + TINY.replace(
        '"radio.loss" = [0.0, 0.5]', '"radio.loss" = [0.0, 0.5, 0.9]'
    )
    ofat = experiment.load(write(tmp_path, text, "ofat.toml"))
    levels = ofat.levels()
    assert levels[0] == {"radio.range": 40.0, "radio.loss": 0.0}  # the base
    assert len(levels) == 1 + 1 + 2  # base, the other range, the two other losses


def test_sweep_resumes_and_counts_every_run_once(tmp_path):
    exp = experiment.load(write(tmp_path, TINY))
    out = tmp_path / "out"
    runs = sweep(exp, out, workers=2, progress=False, report=False)
    assert (runs.status == "ok").all() and len(runs) == 8
    # Paired: at each replication, the radio does not change the start (same seed).
    assert runs.groupby("replication").seed.nunique().eq(1).all()
    stamps = {p.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*.json")}
    lost = sorted(stamps)[:3]
    for name in lost:  # as if the sweep had crashed before these runs finished
        (out / "runs" / name).unlink()
    again = sweep(exp, out, workers=2, progress=False, report=False)
    after = {p.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*.json")}
    assert {n for n in after if after[n] != stamps.get(n)} == set(lost)  # only those were redone
    assert again.run_id.is_unique and len(again) == 8
    cols = ["run_id", "coverage", "messages_sent", "distance_travelled"]
    pd.testing.assert_frame_equal(again[cols], runs[cols])
    ts = pd.read_csv(out / "timeseries.csv")
    assert set(ts.run_id) == set(runs.run_id)


def test_a_failing_run_is_recorded_and_the_sweep_goes_on(tmp_path):
    # The second level's first start lies inside the circle at (18, -16): the config is
    # valid (that needs the world's geometry), the run fails when the world is built.
    text = (
        'replications = 1\n[set]\n"sim.t_max" = 1.0\n[factors]\n"agents.start" = '
        "[[[-40, -40], [40, 40], [0, -40]], [[18, -16], [40, 40], [0, -40]]]\n"
    )
    runs = sweep(
        experiment.load(write(tmp_path, text)), tmp_path / "o", 1, progress=False, report=False
    )
    assert list(runs.status) == ["ok", "error"]
    assert "inside an obstacle" in runs.error.iloc[1]


def test_killed_sweep_resumes_without_duplicates(tmp_path):
    text = TINY.replace("replications = 2", "replications = 6").replace("2.0", "8.0")
    path = write(tmp_path, text)
    out = tmp_path / "out"
    cmd = [
        sys.executable,
        "-m",
        "des_swarm",
        "sweep",
        str(path),
        "--out",
        str(out),
        "--quiet",
        "--workers",
        "1",
    ]
    # Its own process group, so the kill takes the pool's workers too, as a crash would.
    proc = subprocess.Popen(
        cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
    )
    deadline = time.time() + 120
    while time.time() < deadline and len(list((out / "runs").glob("*.json"))) < 2:
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done = len(list((out / "runs").glob("*.json")))
    assert 2 <= done < 24
    assert not list((out / "runs").glob("*.tmp"))  # atomic writes leave no half files behind
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    runs = pd.read_csv(out / "runs.csv")
    assert len(runs) == 24 and runs.run_id.is_unique and (runs.status == "ok").all()
    records = [json.loads(p.read_text()) for p in (out / "runs").glob("*.json")]
    assert len(records) == 24


def test_dask_local_cluster_gives_the_same_numbers(tmp_path):
    pytest.importorskip("dask.distributed")
    exp = experiment.load(write(tmp_path, TINY))
    local = sweep(exp, tmp_path / "local", workers=2, progress=False, report=False)
    dask = sweep(exp, tmp_path / "dask", workers=2, dask_local=True, progress=False, report=False)
    metrics = [c for c in local.columns if c not in ("wall", "wall_time")]
    pd.testing.assert_frame_equal(
        local[metrics].sort_values("run_id").reset_index(drop=True),
        dask[metrics].sort_values("run_id").reset_index(drop=True),
    )


def test_shipped_experiments_are_valid():
    names = ["comm_range", "bandwidth", "latency", "loss", "team_size", "comm_degradation"]
    for name in names:
        exp = experiment.load(ROOT / "experiments" / f"{name}.toml")
        assert exp.replications >= 10 and len(exp.runs()) >= 2 * exp.replications
    deg = experiment.load(ROOT / "experiments" / "comm_degradation.toml")
    labels = [level["radio"]["label"] for level in deg.levels()]
    assert labels[0] == "ideal" and labels[-1] == "none"
