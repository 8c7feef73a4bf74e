"""analysis/identification_tables.py: completion rates with Wilson intervals, paired comparisons."""

from __future__ import annotations

import importlib.util
import subprocess
import sys

import pandas as pd
import pytest
from scipy import stats as sps


def _rows(family: str, done: list[bool], determinable: list[bool] | None = None) -> pd.DataFrame:
    return pd.DataFrame(
        {
            "family": family,
            "seed": range(len(done)),
            "completed": done,
            "completed_determinable": determinable if determinable is not None else done,
            "unknown_free": [0 if d else 10 for d in done],
            "false_cells": 0,
            "min_obstacle_distance": 5.3,
            "min_agent_distance": 9.1,
        }
    )


def _run(repo_root, *args):
    script = repo_root / "analysis" / "identification_tables.py"
    return subprocess.run([sys.executable, script, *map(str, args)], capture_output=True, text=True)


def test_rates_pool_the_files_and_place_the_goal_against_the_wilson_interval(tmp_path, repo_root):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    _rows("U", [True] * 6 + [False] * 14).to_csv(a, index=False)
    pd.concat([_rows("L", [True] * 20), _rows("U", [False] * 10)]).to_csv(b, index=False)
    out = _run(repo_root, "rates", a, b)
    assert out.returncode == 0, out.stderr
    lines = {line.split()[0]: line for line in out.stdout.splitlines()[1:]}
    ci = sps.binomtest(6, 30).proportion_ci(method="wilson")
    assert "6/30" in lines["U"] and f"{100 * ci.low:.0f}-{100 * ci.high:.0f} %" in lines["U"]
    assert "below" in lines["U"]  # 20 % with an interval wholly under 95 %
    assert "20/20" in lines["L"] and "open" in lines["L"]  # 84-100 %: 95 % not excluded
    assert "26/50" in lines["all"]


def _module(repo_root):
    spec = importlib.util.spec_from_file_location(
        "identification_tables", repo_root / "analysis" / "identification_tables.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_paired_names_the_runs_gained_and_lost_with_the_exact_mcnemar_p(tmp_path, repo_root):
    base = _rows("T", [True, True, False, False, True, False, True, True])
    new = _rows("T", [True, False, True, True, True, True, True, True])
    table = _module(repo_root).paired(base, new).set_index("family")
    t = table.loc["T"]
    assert (t.strict_base, t.strict_new, t.strict_up, t.strict_down) == (5, 7, "2, 3, 5", "1")
    assert t.strict_p == pytest.approx(sps.binomtest(3, 4).pvalue)  # 3 up, 1 down: 0.625
    assert (t.unknown_free_base, t.unknown_free_new) == (30, 10)
    assert table.loc["all"].strict_up == "T 2, T 3, T 5"
    base.to_csv(tmp_path / "base.csv", index=False)  # and from the command line
    new.to_csv(tmp_path / "new.csv", index=False)
    out = _run(repo_root, "paired", tmp_path / "base.csv", tmp_path / "new.csv")
    assert out.returncode == 0 and "2, 3, 5" in out.stdout, out.stderr


def test_paired_times_compare_the_pairs_complete_under_both(repo_root):
    base = _rows("L", [True, True, True, False, True, True])
    new = _rows("L", [True, True, True, True, False, True])
    base["time_to_determinable"] = [100.0, 120.0, 90.0, None, 200.0, 150.0]
    new["time_to_determinable"] = [80.0, 125.0, 70.0, 60.0, None, 110.0]
    t = _module(repo_root).paired(base, new).set_index("family").loc["L"]
    assert t.time_pairs == 4  # seeds 3 and 4 completed under one setting only
    assert (t.time_base_median_s, t.time_new_median_s) == (110.0, 95.0)
    assert t.time_diff_median_s == -20.0  # of -20, +5, -20, -40
    assert t.time_p == pytest.approx(sps.wilcoxon([-20.0, 5.0, -20.0, -40.0]).pvalue)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["rates", "x.csv", "--goal", "1.5"], "--goal = 1.5"),
        (["paired", "a.csv", "other.csv"], "no (family, seed)"),
        (["rates", "bad.csv"], "not an identification CSV"),
        (["rates", "missing.csv"], "missing.csv: cannot be read as a CSV"),
        (["paired", "a.csv", "empty.csv"], "empty.csv: cannot be read as a CSV"),
    ],
)
def test_bad_input_is_one_clear_line_and_exit_status_not_zero(tmp_path, repo_root, args, message):
    _rows("L", [True, False]).to_csv(tmp_path / "x.csv", index=False)
    _rows("L", [True, True]).to_csv(tmp_path / "a.csv", index=False)
    _rows("U", [True]).to_csv(tmp_path / "other.csv", index=False)
    pd.DataFrame({"family": ["L"], "seed": [0]}).to_csv(tmp_path / "bad.csv", index=False)
    (tmp_path / "empty.csv").write_text("")
    out = _run(repo_root, *[tmp_path / a if a.endswith(".csv") else a for a in args])
    assert out.returncode != 0
    assert message in out.stderr and "Traceback" not in out.stderr


def test_closable_completion_is_pooled_only_when_every_file_has_it(tmp_path, repo_root):
    new, old = tmp_path / "new.csv", tmp_path / "old.csv"
    _rows("L", [False] * 4).assign(completed_closable=[True, True, True, False]).to_csv(
        new, index=False
    )
    _rows("L", [False] * 4).to_csv(old, index=False)
    out = _run(repo_root, "rates", new)
    assert out.returncode == 0, out.stderr
    assert "closable" in out.stdout.splitlines()[0] and "3/4" in out.stdout
    out = _run(repo_root, "rates", new, old)  # an older file without the column
    assert out.returncode == 0, out.stderr
    assert "closable" not in out.stdout
