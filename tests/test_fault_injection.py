"""Fault injection: a run folder killed at random points while it is written.

A child process writes two different runs into the same ``--out`` folder,
again and again (run A has a ``replay.npz`` and run B has not). The parent
stops it at random instants: three times with SIGSTOP (the folder is then
exactly what a SIGKILL at that instant would leave, and the writer goes on),
then with SIGKILL, for ten writers. After every stop the folder must be
exactly one complete run, A or B: the file set of that run, ``summary.json``
agreeing with ``config.toml``, and nothing of the other run beside it.

Also: SIGKILL of a sweep's driver leaves no pool worker running (a killed and
resumed sweep losing nothing is tested in test_sweep.py).
"""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import textwrap
import time
import tomllib
from pathlib import Path

import pytest

from des_swarm.results.output import RUN_FILES

WRITERS = 10
STOPS = 4
"""Writers started, and random stops of each (the last a SIGKILL); the report quotes them."""

WRITER = textwrap.dedent(
    """
    import sys
    from pathlib import Path
    import des_swarm as ds

    out = Path(sys.argv[1])
    a = ds.run(ds.load(None, {"sim.t_max": 0.3, "metrics.replay_period": 0.1}), seed=1)
    b = ds.run(ds.load(None, {"sim.t_max": 0.3}), seed=2)
    ds.write_run(a, out, figures=False)
    print("ready", flush=True)
    k = 0
    while True:
        ds.write_run((a, b)[k % 2], out, figures=False)
        k += 1
    """
)

FILES_A = set(RUN_FILES)  # run A records a replay
FILES_B = FILES_A - {"replay.npz"}


def _complete_run(out: Path) -> int:
    """The seed of the one complete run in ``out``; fails if it is anything else."""
    names = {p.name for p in out.iterdir()}
    seed = json.loads((out / "summary.json").read_text())["seed"]
    assert seed in (1, 2), seed
    assert names == (FILES_A if seed == 1 else FILES_B), (seed, names)
    cfg = tomllib.loads((out / "config.toml").read_text())
    assert cfg["sim"]["seed"] == seed
    assert (cfg["metrics"]["replay_period"] > 0) == (seed == 1)
    return seed


def test_a_run_folder_killed_while_written_is_the_old_or_the_new_run(tmp_path):
    out = tmp_path / "run"
    script = tmp_path / "writer.py"
    script.write_text(WRITER)
    rng = random.Random(13)
    seen = {1: 0, 2: 0}
    killed = 0
    for _ in range(WRITERS):
        proc = subprocess.Popen(
            [sys.executable, str(script), str(out)], stdout=subprocess.PIPE, text=True
        )
        try:
            assert proc.stdout.readline().strip() == "ready"
            for k in range(STOPS):
                time.sleep(rng.uniform(0.0, 0.25))
                if k < STOPS - 1:
                    proc.send_signal(signal.SIGSTOP)  # a frozen snapshot of a "killed" writer
                    seen[_complete_run(out)] += 1
                    proc.send_signal(signal.SIGCONT)
                else:
                    proc.kill()
                    proc.wait()
                    killed += 1
                    seen[_complete_run(out)] += 1
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    assert sum(seen.values()) == WRITERS * STOPS and killed == WRITERS
    assert seen[1] > 0 and seen[2] > 0, seen  # the stops did land while it was writing
    print(f"stops: {WRITERS * STOPS} ({killed} SIGKILL), old/new run found: {seen}")
    # What killed writers leave are hidden temporary siblings; the next write clears them.
    import des_swarm as ds

    ds.write_run(ds.run(ds.load(None, {"sim.t_max": 0.1}), seed=2), out, figures=False)
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".run.")] == []


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_sigkill_of_the_sweep_driver_leaves_no_pool_workers(tmp_path):
    exp = tmp_path / "e.toml"
    exp.write_text(
        'replications = 8\n[set]\n"sim.t_max" = 600.0\n"metrics.log_messages" = false\n'
        '[factors]\n"radio.loss" = [0.0]\n'
    )
    proc = subprocess.Popen(
        [sys.executable, "-m", "des_swarm", "sweep", str(exp), "--out", str(tmp_path / "o")]
        + ["--workers", "2", "--quiet"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,  # nothing but the kill below reaches its workers
        cwd=tmp_path,
    )
    workers: list[int] = []
    deadline = time.time() + 60
    while time.time() < deadline and len(workers) < 2:
        time.sleep(0.2)
        workers = _children(proc.pid)
    assert len(workers) >= 2, "the pool never started"
    proc.kill()  # each worker is in the middle of a run of minutes
    proc.wait()
    deadline = time.time() + 5
    while time.time() < deadline and any(_alive(w) for w in workers):
        time.sleep(0.1)
    alive = [w for w in workers if _alive(w)]
    for w in alive:  # do not leave them running if the test fails
        os.kill(w, signal.SIGKILL)
    assert alive == []


def _children(pid: int) -> list[int]:
    out = []
    for task in Path(f"/proc/{pid}/task").glob("*/children"):
        out += [int(x) for x in task.read_text().split()]
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state != "Z"
