"""The study runner on a reduced budget: pilot, power analysis, runs, tables that agree."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from des_swarm.config import ConfigError
from des_swarm.study import study


def _write_study(
    tmp_path, repo_root, power="pilot = 2\nmin_replications = 2\nmax_replications = 3"
):
    scenes = (repo_root / "experiments" / "study").as_posix()
    (tmp_path / "radio.toml").write_text(
        "replications = 10\n[factors]\n"
        'radio = [{ label = "ideal" }, { label = "none", range = 0.0 }]\n'
    )
    (tmp_path / "range.toml").write_text(
        '[factors]\n"radio.range" = [40.0, 10.0]\n"radio.loss" = [0.0, 0.5]\n'
    )
    (tmp_path / "study.toml").write_text(
        f"""
name = "tiny"
teams_scenario = "{scenes}/team_{{n}}.toml"
metrics = ["time_to_coverage_50", "time_to_coverage_100"]
coverage_times = [2.0]
[set]
"sim.t_max" = 4.0
[power]
{power}
budget_minutes = 1
[quick]
parts = ["profiles"]
[[parts]]
name = "profiles"
experiment = "radio.toml"
teams = [3]
compare_to = [{{ radio = "none" }}]
[[parts]]
name = "range_loss"
experiment = "range.toml"
teams = [3]
"""
    )
    return tmp_path / "study.toml"


def test_quick_study_outputs_are_complete_and_consistent(tmp_path, repo_root):
    spec = study.load(_write_study(tmp_path, repo_root))
    out = study.run(spec, tmp_path / "out", workers=1, progress=False)
    plan = pd.read_csv(out / "power.csv")
    levels = pd.read_csv(out / "levels.csv")
    comp = pd.read_csv(out / "comparisons.csv")
    assert (out / "summary.md").read_text().startswith("# Study: tiny")
    for part in ("profiles", "range_loss"):
        runs = pd.read_csv(out / part / "n3" / "runs.csv")
        reps = int(plan.loc[plan["part"] == part, "replications"].iloc[0])
        assert 2 <= reps <= 3
        assert set(runs["replication"]) == set(range(reps))  # the pilot's runs were reused
        assert (runs["status"] == "ok").all()
        sub = levels[(levels["part"] == part) & (levels["metric"] == "time_to_coverage_50")]
        for _, row in sub.iterrows():
            mine = runs[runs["level"] == row["level"]]
            assert row["runs"] == len(mine)
            t = mine["time_to_coverage_50"].fillna(mine["t_max"])
            assert row["restricted_mean"] == pytest.approx(t.mean())
            assert row["reached"] == pytest.approx(mine["time_to_coverage_50"].notna().mean())
    # Every run is censored at 100 % within 4 s: no CI, a KM median beyond t_max.
    full = levels[levels["metric"] == "time_to_coverage_100"]
    assert full["all_censored"].all() and full["ci_low"].isna().all()
    assert np.isinf(full["km_median"]).all()
    assert set(comp["reference"]) == {"radio=ideal", "radio=none", "radio.range=40, radio.loss=0"}
    vs_none = comp[comp["against"] == "radio=none"]
    assert set(vs_none["level"]) == {"radio=ideal"} and vs_none["p_holm"].notna().any()
    cov = levels[levels["metric"] == "coverage_at_2"]
    assert ((cov["ci_low"].dropna() >= 0) & (cov["ci_high"].dropna() <= 1)).all()
    assert (out / "heatmap_time_to_coverage_99.png").is_file()
    assert (out / "coverage_profiles.png").is_file()
    page = tmp_path / "docs" / "results.md"
    script = repo_root / "analysis" / "study_results.py"
    cmd = [sys.executable, script, out, "--out", page, "--metric", "time_to_coverage_50"]
    subprocess.run(cmd, check=True)
    text = page.read_text()
    assert "Q2. Where cooperation stops paying" in text and "**3 agents**" in text
    assert (tmp_path / "docs" / "results" / "coverage_profiles.png").is_file()  # beside the page


def test_quick_selects_parts(tmp_path, repo_root):
    spec = study.load(_write_study(tmp_path, repo_root), quick=True)
    assert [p.name for p in spec.parts] == ["profiles"]


def test_bad_power_setting_is_refused_naming_it(tmp_path, repo_root):
    path = _write_study(tmp_path, repo_root, power="pilot = 1")
    with pytest.raises(ConfigError, match=r"power\.pilot = 1"):
        study.load(path)


def test_sample_size_formula():
    pw = study.Power(effect=0.05, alpha=0.05, power=0.8)
    z = stats.norm.ppf(0.975) + stats.norm.ppf(0.8)
    assert pw.n_needed(10.0, 2.0, paired=True) == pytest.approx((z * 5) ** 2)
    assert pw.n_needed(10.0, 2.0, paired=False) == pytest.approx(2 * (z * 5) ** 2)
    n = pw.n_needed(10.0, 2.0, paired=True)
    assert pw.mde(10.0, math.ceil(n), paired=True) <= 2.0 < pw.mde(10.0, math.floor(n), True)


def test_compare_to_must_name_a_level(tmp_path, repo_root):
    path = _write_study(tmp_path, repo_root)
    path.write_text(path.read_text().replace('radio = "none"', 'radio = "nothing"'))
    with pytest.raises(ConfigError, match="compare_to: radio = 'nothing' is not a level"):
        study.load(path)


def _add_tuning(path, repo_root, quick=""):
    scenes = (repo_root / "experiments" / "study").as_posix()
    (path.parent / "tune.toml").write_text(
        f'scenario = "{scenes}/team_3.toml"\nobjective = "coverage_auc"\n'
        "budget = 2\nreplications = 2\nholdout_replications = 3\nholdout_seed = 500\n"
        '[set]\n"sim.t_max" = 4.0\n[[profiles]]\nlabel = "ideal"\n'
        '[space]\n"recalc.too_close" = [true, false]\n'
    )
    text = path.read_text().replace('name = "tiny"\n', 'name = "tiny"\ntuning = "tune.toml"\n')
    path.write_text(text.replace("[quick]\n", f"[quick]\n{quick}"))
    return path


def test_the_study_runs_its_tuning_and_reports_the_held_out_comparison(tmp_path, repo_root):
    path = _add_tuning(_write_study(tmp_path, repo_root), repo_root)
    spec = study.load(path, quick=True)
    assert spec.tuning is not None and spec.tuning.holdout_replications == 3
    out = study.run(spec, tmp_path / "out", workers=1, progress=False)
    held = pd.read_csv(out / "tuning" / "holdout.csv")
    assert list(held["profile"]) == ["ideal"] and (held["n"] == 3).all()
    trials = pd.read_csv(out / "tuning" / "trials.csv")
    assert len(trials) == 1 + 2  # the defaults and the budget's trials
    assert "## tuning" in (out / "summary.md").read_text()
    assert "tuning" in (out / "study.toml").read_text()
    page = tmp_path / "results.md"
    script = repo_root / "analysis" / "study_results.py"
    cmd = [sys.executable, script, out, "--out", page, "--metric", "time_to_coverage_50"]
    subprocess.run(cmd, check=True)
    assert "radio `ideal`" in page.read_text()


def test_quick_can_shrink_or_skip_the_tuning(tmp_path, repo_root):
    base = _write_study(tmp_path, repo_root)
    shrunk = study.load(_add_tuning(base, repo_root, "tuning = { budget = 2, replications = 2 }\n"))
    assert shrunk.tuning.replications == 2 and study.load(base).tuning.replications == 2
    base.write_text(
        base.read_text().replace("tuning = { budget = 2, replications = 2 }", "tuning = false")
    )
    assert study.load(base, quick=True).tuning is None and study.load(base).tuning is not None
    base.write_text(base.read_text().replace("tuning = false", "tuning = { seeds = 3 }"))
    with pytest.raises(ConfigError, match=r"quick\.tuning = \{'seeds': 3\}"):
        study.load(base, quick=True)
