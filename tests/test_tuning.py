"""Tuning the recalculation criteria: validation, search, held-out report, resume."""

import pandas as pd
import pytest

from des_swarm.config import ConfigError
from des_swarm.study import tuning

SMALL = """
objective = "time_to_coverage_99"
sampler = "{sampler}"
budget = 2
replications = 2
holdout_replications = 2
holdout_seed = 100
[set]
"sim.t_max" = 25.0
"world.x_range" = [-20.0, 20.0]
"world.y_range" = [-20.0, 20.0]
"world.obstacles" = []
"agents.count" = 2
[[profiles]]
label = "ideal"
[[profiles]]
label = "lossy"
"radio.loss" = 0.7
[space]
"recalc.crossed" = [true, false]
"recalc.in_range_factor" = {{ low = 0.8, high = 1.2, step = 0.4 }}
"""


def write(tmp_path, text):
    path = tmp_path / "tune.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    "change, word",
    [
        (('objective = "time_to_coverage_99"', 'objective = "speed"'), "objective"),
        (("budget = 2", "budget = 0"), "budget"),
        (("holdout_seed = 100", "holdout_seed = 1"), "overlap"),
        (('"recalc.crossed" = [true, false]', '"recalc.crosed" = [true, false]'), "recalc.crosed"),
        (("low = 0.8", "low = 'a'"), "low"),
        (('"radio.loss" = 0.7', '"radio.loss" = 7.0'), "lossy"),
    ],
)
def test_bad_tuning_files_are_refused(tmp_path, change, word):
    text = SMALL.format(sampler="grid").replace(*change)
    with pytest.raises(ConfigError) as err:
        tuning.load(write(tmp_path, text))
    assert word in str(err.value)


def test_grid_search_and_holdout_report(tmp_path):
    spec = tuning.load(write(tmp_path, SMALL.format(sampler="grid")))
    out = tmp_path / "out"
    trials = tuning.tune(spec, out, workers=2, progress=False)
    # defaults + 2 x 2 grid points, per profile
    assert list(trials.groupby("profile").size()) == [5, 5]
    for name in ("trials.csv", "best.toml", "summary.md", "holdout.csv"):
        assert (out / name).is_file()
    held = pd.read_csv(out / "holdout.csv")
    assert set(held.profile) == {"ideal", "lossy"} and (held.n == 2).all()
    text = (out / "summary.md").read_text()
    assert "Held-out" in text and "ideal" in text and "lossy" in text
    assert list((out / "plots").glob("sensitivity_*.png"))
    best = (out / "best.toml").read_text()
    assert "[ideal" in best and "[lossy" in best


def test_tpe_resumes_instead_of_restarting(tmp_path):
    spec = tuning.load(write(tmp_path, SMALL.format(sampler="tpe")))
    out = tmp_path / "out"
    first = tuning.tune(spec, out, workers=1, progress=False)
    runs = {p.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*.json")}
    again = tuning.tune(spec, out, workers=1, progress=False)  # replays from the cache
    assert {p.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*.json")} == runs
    pd.testing.assert_frame_equal(first, again)
