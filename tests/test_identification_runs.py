"""experiments/identification.py --runs: chosen scenes rerun as the family sweep runs them."""

from __future__ import annotations

import subprocess
import sys

import pandas as pd


def _run(repo_root, *args):
    script = repo_root / "experiments" / "identification.py"
    return subprocess.run([sys.executable, script, *map(str, args)], capture_output=True, text=True)


def test_runs_reruns_the_chosen_scenes_with_the_sweeps_seeds(tmp_path, repo_root):
    """``--runs convex:3,L:1`` gives the rows ``--families`` gives those scenes: run seed
    = scene seed, the same summary values."""
    chosen, swept = tmp_path / "chosen.csv", tmp_path / "swept.csv"
    common = ["--t-max", 6, "--workers", 1]
    out = _run(repo_root, "--runs", "convex:3,L:1", "--csv", chosen, *common)
    assert out.returncode == 0, out.stderr
    sweep = ["--families", "L", "--seeds", 1, "--first-seed", 1]
    out = _run(repo_root, *sweep, "--csv", swept, *common)
    assert out.returncode == 0, out.stderr
    a, b = pd.read_csv(chosen), pd.read_csv(swept)
    assert list(zip(a.family, a.seed, a.run_seed, strict=True)) == [("convex", 3, 3), ("L", 1, 1)]
    keep = ["coverage", "recall", "min_agent_distance", "min_obstacle_distance"]
    pd.testing.assert_frame_equal(a[a.family == "L"][keep].reset_index(drop=True), b[keep])


def test_a_bad_run_is_one_clear_line_and_exit_status_2(repo_root):
    out = _run(repo_root, "--runs", "U:seven")
    assert out.returncode == 2
    assert "--runs: 'U:seven' is not FAMILY:SEED" in out.stderr
    assert "Traceback" not in out.stderr
