"""The tutorial cannot rot: docs/tutorial.md's commands run, in order, and make what they promise.

Convention: every ```sh block runs verbatim through the shell (``bash -e``,
so a failing line fails the block) and every ```python block through a fresh
``python``; both in one temporary directory, in the order of the page. No
placeholders are replaced. ``text``, ``toml`` and other blocks are not run.

The block that records a replay with ``metrics.replay_period`` runs in its
own test; a renamed key fails it (it is never skipped).
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

from des_swarm.config import reference

TUTORIAL = Path(__file__).parents[1] / "docs" / "tutorial.md"
BLOCKS = re.findall(r"```(sh|python)\n(.*?)```", TUTORIAL.read_text(), re.S)
REPLAY_KEY = "metrics.replay_period"

# What the page says the commands write (relative to the working directory).
PROMISED = [
    "runs/paper/config.toml",
    "runs/paper/summary.json",
    "runs/paper/timeseries.csv",
    "runs/paper/map.png",
    "runs/paper/snapshots.png",
    "runs/paper/coverage.png",
    "runs/paper/comm_timeline.png",
    "runs/paper/replay.gif",
    "runs/lossy/summary.json",
    "runs/lossy/comm_timeline.png",
    "range.toml",
    "sweeps/range/summary.md",
    "sweeps/range/runs.csv",
]
PROMISED_REPLAY = ["runs/replay/replay.npz", "runs/replay/replay.gif"]


def _env() -> dict[str, str]:
    env = dict(os.environ)
    # The des-swarm script sits next to this interpreter (installed editable).
    env["PATH"] = os.path.dirname(sys.executable) + os.pathsep + env.get("PATH", "")
    env["MPLBACKEND"] = "Agg"
    return env


def _run(kind: str, code: str, cwd: Path) -> None:
    if kind == "sh":
        cmd = "set -e\n" + code
        proc = subprocess.run(
            cmd,
            shell=True,
            cwd=cwd,
            env=_env(),
            capture_output=True,
            text=True,
            executable="/bin/bash",
            timeout=300,
        )
    else:
        proc = subprocess.run(
            [sys.executable, "-c", code],
            cwd=cwd,
            env=_env(),
            capture_output=True,
            text=True,
            timeout=300,
        )
    assert proc.returncode == 0, f"{kind} block failed:\n{code}\n--- stderr:\n{proc.stderr[-3000:]}"


def _outs(code: str) -> list[str]:
    """Every ``--out PATH`` of a shell block: each must exist afterwards."""
    outs = []
    for line in code.splitlines():
        words = shlex.split(line, comments=True) if line.strip() else []
        outs += [words[k + 1] for k, w in enumerate(words[:-1]) if w == "--out"]
    return outs


def _has_key(key: str) -> bool:
    return any(k == key for k, _, _ in reference())


def test_tutorial_has_the_promised_sections():
    text = TUTORIAL.read_text()
    for cmd in ("des-swarm run", "des-swarm plot", "des-swarm sweep", "des-swarm animate"):
        assert cmd in text, cmd
    assert any(kind == "python" for kind, _ in BLOCKS)
    assert "--set radio.loss=0.5 --set radio.bandwidth=10000" in text


def test_tutorial_commands_run(tmp_path):
    for kind, code in BLOCKS:
        if REPLAY_KEY in code:
            continue
        _run(kind, code, tmp_path)
        if kind == "sh":
            for out in _outs(code):
                assert (tmp_path / out).exists(), f"{out} (from --out) missing after:\n{code}"
    missing = [p for p in PROMISED if not (tmp_path / p).is_file()]
    assert not missing, missing


def test_tutorial_replay_block_runs(tmp_path):
    assert _has_key(REPLAY_KEY), f"the tutorial records a replay with {REPLAY_KEY}: not a key"
    blocks = [(k, c) for k, c in BLOCKS if REPLAY_KEY in c]
    assert blocks
    for kind, code in blocks:
        _run(kind, code, tmp_path)
    missing = [p for p in PROMISED_REPLAY if not (tmp_path / p).is_file()]
    assert not missing, missing
