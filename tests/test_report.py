"""The sweep reporting layer (des_swarm.study.report) on small synthetic sweep directories."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import tomli_w
from scipy import stats

from des_swarm.study import report

T975_2 = stats.t.ppf(0.975, 2)  # 3 values -> 2 degrees of freedom

METRIC_DEFAULTS = {
    "sim_time": 100.0,
    "t_max": 100.0,
    "completed": False,
    "coverage": 0.9,
    "accessible_coverage": 0.95,
    "time_to_coverage_50": 5.0,
    "time_to_coverage_90": 50.0,
    "time_to_coverage_95": 60.0,
    "time_to_coverage_99": np.nan,
    "time_to_coverage_100": np.nan,
    "distance_travelled": 100.0,
    "messages_sent": 10,
    "messages_delivered": 9,
    "messages_dropped": 1,
    "bytes_sent": 1000,
    "min_agent_distance": 5.0,
    "min_obstacle_distance": 3.0,
}


def label(combo: dict) -> str:
    return ", ".join(f"{k}={v}" for k, v in combo.items())


def run_row(combo: dict, rep: int, status: str = "ok", **metrics) -> dict:
    """One runs.csv row; metrics default to METRIC_DEFAULTS."""
    rid = "-".join(f"{v}" for v in combo.values()) + f"-r{rep}"
    row = {
        "run_id": rid,
        "level": label(combo),
        "replication": rep,
        "seed": 100 + rep,
        "status": status,
        "error": "" if status == "ok" else "boom: simulated failure",
        **combo,
        **METRIC_DEFAULTS,
    }
    row.update(metrics)
    return row


def make_dir(
    path: Path,
    factors: dict,
    rows: list[dict],
    *,
    design: str = "grid",
    replications: int = 3,
    base: dict | None = None,
    metrics: list[str] | None = None,
    timeseries: pd.DataFrame | None = None,
) -> Path:
    exp = {"name": "test", "replications": replications, "design": design, "factors": factors}
    if base is not None:
        exp["base"] = base
    if metrics is not None:
        exp["metrics"] = metrics
    path.mkdir(parents=True, exist_ok=True)
    (path / "experiment.toml").write_text(tomli_w.dumps(exp))
    pd.DataFrame(rows).to_csv(path / "runs.csv", index=False)
    if timeseries is not None:
        timeseries.to_csv(path / "timeseries.csv", index=False)
    return path


def one_factor_dir(tmp_path: Path, values10, values20, **kw) -> Path:
    """Factor radio.range = [10, 20]; `coverage` takes the given values per replication."""
    rows = [run_row({"radio.range": 10}, r, distance_travelled=v) for r, v in enumerate(values10)]
    rows += [run_row({"radio.range": 20}, r, distance_travelled=v) for r, v in enumerate(values20)]
    return make_dir(tmp_path / "sweep", {"radio.range": [10, 20]}, rows, **kw)


def pick(frame: pd.DataFrame, metric: str, **factors) -> pd.Series:
    sel = frame["metric"] == metric
    for k, v in factors.items():
        sel &= frame[k.replace("__", ".")] == v
    assert sel.sum() == 1, frame[sel]
    return frame[sel].iloc[0]


# ----------------------------------------------------------------------------- summarise


def test_t_interval_matches_hand_computation():
    n, mean, sd, lo, hi = report.t_interval([1.0, 2.0, 3.0])
    assert (n, mean, sd) == (3, 2.0, 1.0)
    assert lo == pytest.approx(2 - T975_2 / math.sqrt(3))
    assert hi == pytest.approx(2 + T975_2 / math.sqrt(3))
    assert report.t_interval([4.0])[:2] == (1, 4.0)
    assert all(math.isnan(x) for x in report.t_interval([4.0])[2:])
    assert report.t_interval([])[0] == 0


def test_summarise_mean_sd_ci(tmp_path):
    d = one_factor_dir(
        tmp_path, [1, 2, 3], [5, 5, 5], metrics=["distance_travelled", "messages_sent"]
    )
    s = report.summarise(d)
    assert list(s.columns[:3]) == ["level", "radio.range", "metric"]
    for c in ("n", "mean", "sd", "ci_low", "ci_high", "reached", "censored", "errors"):
        assert c in s.columns
    assert len(s) == 4  # 2 levels x 2 metrics
    r = pick(s, "distance_travelled", radio__range=10)
    assert r["level"] == "radio.range=10"
    assert (r["n"], r["mean"], r["sd"]) == (3, 2.0, 1.0)
    assert r["ci_low"] == pytest.approx(2 - T975_2 / math.sqrt(3))
    assert r["ci_high"] == pytest.approx(2 + T975_2 / math.sqrt(3))
    assert pd.isna(r["reached"]) and pd.isna(r["censored"])  # not a time metric
    r = pick(s, "distance_travelled", radio__range=20)
    assert r["sd"] == 0 and r["ci_low"] == r["ci_high"] == 5.0


def test_censored_times_count_at_t_max_and_are_flagged(tmp_path):
    rows = [
        run_row({"radio.range": 10}, 0, time_to_coverage_90=10.0),
        run_row({"radio.range": 10}, 1, time_to_coverage_90=np.nan, t_max=100.0),
        run_row({"radio.range": 10}, 2, time_to_coverage_90=30.0),
        run_row({"radio.range": 20}, 0, time_to_coverage_90=20.0),
        run_row({"radio.range": 20}, 1, time_to_coverage_90=20.0),
        run_row({"radio.range": 20}, 2, time_to_coverage_90=20.0),
    ]
    d = make_dir(tmp_path / "s", {"radio.range": [10, 20]}, rows, metrics=["time_to_coverage_90"])
    s = report.summarise(d)
    r = pick(s, "time_to_coverage_90", radio__range=10)
    assert r["n"] == 3  # the censored run is not dropped
    assert r["mean"] == pytest.approx((10 + 100 + 30) / 3)
    assert r["sd"] == pytest.approx(np.std([10, 100, 30], ddof=1))
    assert (r["reached"], r["censored"]) == (2, 1)
    r = pick(s, "time_to_coverage_90", radio__range=20)
    assert (r["reached"], r["censored"], r["mean"]) == (3, 0, 20.0)
    # paired: the pair with a censored side is flagged
    p = report.paired_differences(d)
    r = pick(p, "time_to_coverage_90", radio__range=20)
    assert r["censored_pairs"] == 1
    assert r["mean_diff"] == pytest.approx(np.mean([20 - 10, 20 - 100, 20 - 30]))


def test_time_metric_uses_each_runs_own_t_max(tmp_path):
    rows = [
        run_row({"sim.t_max": 50}, 0, t_max=50.0, time_to_coverage_99=np.nan),
        run_row({"sim.t_max": 50}, 1, t_max=50.0, time_to_coverage_99=40.0),
        run_row({"sim.t_max": 80}, 0, t_max=80.0, time_to_coverage_99=np.nan),
        run_row({"sim.t_max": 80}, 1, t_max=80.0, time_to_coverage_99=np.nan),
    ]
    d = make_dir(tmp_path / "s", {"sim.t_max": [50, 80]}, rows, replications=2)
    s = report.summarise(d, metrics=["time_to_coverage_99"])
    assert pick(s, "time_to_coverage_99", sim__t_max=50)["mean"] == 45.0
    r = pick(s, "time_to_coverage_99", sim__t_max=80)
    assert (r["mean"], r["reached"], r["censored"]) == (80.0, 0, 2)


def test_errored_runs_are_excluded_and_counted(tmp_path):
    rows = [run_row({"radio.range": 10}, r, distance_travelled=v) for r, v in enumerate([1, 2, 3])]
    rows.append(run_row({"radio.range": 10}, 3, status="error", distance_travelled=1000.0))
    rows += [run_row({"radio.range": 20}, r, distance_travelled=1.0) for r in range(2)]
    bad = run_row({"radio.range": 20}, 2, status="error")
    for m in METRIC_DEFAULTS:
        bad[m] = np.nan  # an errored run usually has no metrics at all
    rows.append(bad)
    d = make_dir(tmp_path / "s", {"radio.range": [10, 20]}, rows, replications=4)
    s = report.summarise(d)
    r = pick(s, "distance_travelled", radio__range=10)
    assert (r["n"], r["mean"], r["errors"]) == (3, 2.0, 1)
    r = pick(s, "time_to_coverage_100", radio__range=20)
    assert (r["n"], r["errors"], r["censored"]) == (2, 1, 2)  # the error is not "censored"


def test_default_metrics_include_present_communication_metrics(tmp_path):
    rows = [
        run_row({"radio.range": v}, r, connected_fraction=0.5) for v in (10, 20) for r in (0, 1)
    ]
    d = make_dir(tmp_path / "s", {"radio.range": [10, 20]}, rows, replications=2)
    metrics = report.load(d).metrics
    assert metrics == [*report.DEFAULT_METRICS, "connected_fraction"]
    assert set(report.summarise(d)["metric"]) == set(metrics)


def test_levels_follow_the_experiment_order_and_match_toml_spellings(tmp_path):
    # levels listed 40, 0, inf; runs.csv spells them as floats / "inf"
    rows = [
        run_row({"radio.range": v}, 0, distance_travelled=c) for v, c in ((0.0, 0.1), (np.inf, 0.9))
    ]
    rows.append(run_row({"radio.range": 40.0}, 0, distance_travelled=0.5))
    factors = {"radio.range": [40, 0, math.inf]}
    d = make_dir(tmp_path / "s", factors, rows, replications=1, metrics=["distance_travelled"])
    s = report.summarise(d)
    assert list(s["mean"]) == [0.5, 0.1, 0.9]
    p = report.paired_differences(d)  # base = first level = 40
    assert list(p["mean_diff"]) == pytest.approx([0.1 - 0.5, 0.9 - 0.5])


# ----------------------------------------------------------------------------- paired


def test_paired_differences_match_on_replication(tmp_path):
    # Base reps 0,1,2 = 10, 20, 30. Level 20: rep 2 errored, reps 0,1 = 11, 21, and the rows
    # are written in a shuffled order. Paired difference: +1 exactly (sd 0); the unpaired
    # difference of the level means is 16 - 20 = -4.
    rows = [
        run_row({"radio.range": 20}, 1, distance_travelled=21.0),
        run_row({"radio.range": 10}, 2, distance_travelled=30.0),
        run_row({"radio.range": 20}, 2, status="error", distance_travelled=-50.0),
        run_row({"radio.range": 10}, 0, distance_travelled=10.0),
        run_row({"radio.range": 20}, 0, distance_travelled=11.0),
        run_row({"radio.range": 10}, 1, distance_travelled=20.0),
    ]
    d = make_dir(tmp_path / "s", {"radio.range": [10, 20]}, rows, metrics=["distance_travelled"])
    s = report.summarise(d)
    unpaired = (
        pick(s, "distance_travelled", radio__range=20)["mean"]
        - pick(s, "distance_travelled", radio__range=10)["mean"]
    )
    assert unpaired == pytest.approx(-4.0)
    p = report.paired_differences(d)
    assert len(p) == 1
    r = p.iloc[0]
    assert r["level"] == "radio.range=20" and r["base_level"] == "radio.range=10"
    assert (r["n_pairs"], r["mean_diff"], r["sd"]) == (2, 1.0, 0.0)
    assert r["ci_low"] == r["ci_high"] == 1.0 and bool(r["ci_excludes_zero"])
    assert (r["base_mean"], r["level_mean"]) == (15.0, 16.0)
    assert r["unmatched"] == 1 and r["censored_pairs"] == 0
    assert r["varied"] == "radio.range"


def test_paired_ci_excludes_zero_where_unpaired_intervals_overlap(tmp_path):
    # Large spread between replications, small and consistent within-pair differences.
    base, diff = [1.0, 5.0, 9.0], [2.0, 2.5, 3.0]
    d = one_factor_dir(tmp_path, base, [b + e for b, e in zip(base, diff, strict=True)])
    r = pick(report.paired_differences(d), "distance_travelled", radio__range=20)
    assert (r["mean_diff"], r["sd"]) == (2.5, 0.5)
    assert r["ci_low"] == pytest.approx(2.5 - T975_2 * 0.5 / math.sqrt(3))
    assert r["ci_low"] > 0 and bool(r["ci_excludes_zero"])
    s = report.summarise(d)
    lo10, hi10 = pick(s, "distance_travelled", radio__range=10)[["ci_low", "ci_high"]]
    lo20, hi20 = pick(s, "distance_travelled", radio__range=20)[["ci_low", "ci_high"]]
    assert lo20 < hi10 and lo10 < hi20  # the per-level intervals overlap


def test_grid_base_is_the_combination_of_base_levels(tmp_path):
    factors = {"radio.range": [10, 20], "radio.loss": [0.5, 0.0]}
    rows = [
        run_row({"radio.range": rng, "radio.loss": loss}, r, distance_travelled=rng + loss)
        for rng in (10, 20)
        for loss in (0.5, 0.0)
        for r in range(2)
    ]
    d = make_dir(
        tmp_path / "s",
        factors,
        rows,
        replications=2,
        base={"radio.range": 20},
        metrics=["distance_travelled"],
    )
    p = report.paired_differences(d)
    assert set(p["base_level"]) == {"radio.range=20, radio.loss=0.5"}
    assert len(p) == 3
    r = pick(p, "distance_travelled", radio__range=10, radio__loss=0.0)
    assert r["mean_diff"] == pytest.approx(10.0 - 20.5)
    assert r["varied"] == "radio.range, radio.loss"


def test_three_factor_grid_figure_lines_hold_the_rest_at_base(tmp_path):
    factors = {"a": [1, 2], "b": [10, 20, 30], "c": ["x", "y"]}
    rows = [
        run_row(
            {"a": a, "b": b, "c": c}, 0, distance_travelled=a * 1000 + b + (0.5 if c == "y" else 0)
        )
        for a in factors["a"]
        for b in factors["b"]
        for c in factors["c"]
    ]
    d = make_dir(tmp_path / "s", factors, rows, replications=1, metrics=["distance_travelled"])
    sweep = report.load(d)
    s = report.summarise(sweep)
    assert len(s) == 12
    lines, note, x_levels = report._factor_lines(sweep, s, "b")
    assert x_levels == [10, 20, 30] and note == "other factors at base: c=x"
    assert [ln["label"] for ln in lines] == ["a=1", "a=2"]
    assert list(lines[1]["mean"]) == [2010, 2020, 2030]
    lines, note, x_levels = report._factor_lines(sweep, s, "c")
    assert x_levels == ["x", "y"] and note == "other factors at base: b=10"
    assert list(lines[0]["mean"]) == [1010, 1010.5]


def ofat_rows(duplicate_base: bool = False) -> list[dict]:
    # base: radio.range = 20 (from [base]), radio.loss = 0.0 (its first level)
    combos = [
        ({"radio.range": 20, "radio.loss": 0.0}, [0.50, 0.60]),
        ({"radio.range": 10, "radio.loss": 0.0}, [0.40, 0.45]),
        ({"radio.range": 40, "radio.loss": 0.0}, [0.70, 0.90]),
        ({"radio.range": 20, "radio.loss": 0.5}, [0.30, 0.30]),
    ]
    rows = [run_row(c, r, distance_travelled=v) for c, vals in combos for r, v in enumerate(vals)]
    if duplicate_base:  # the base written once per factor, with another label and run_id
        for r, v in enumerate([0.50, 0.60]):
            row = run_row({"radio.range": 20, "radio.loss": 0.0}, r, distance_travelled=v)
            row["run_id"] += "-dup"
            row["level"] = "radio.loss=0.0"
            rows.append(row)
    return rows


def test_ofat_base_and_differences(tmp_path):
    factors = {"radio.range": [10, 20, 40], "radio.loss": [0.0, 0.5]}
    d = make_dir(
        tmp_path / "s",
        factors,
        ofat_rows(),
        design="ofat",
        replications=2,
        base={"radio.range": 20},
        metrics=["distance_travelled"],
    )
    sweep = report.load(d)
    assert sweep.base == {"radio.range": 20, "radio.loss": 0.0}
    p = report.paired_differences(sweep)
    assert set(p["base_level"]) == {"radio.range=20, radio.loss=0.0"}
    assert list(p["varied"]) == ["radio.range", "radio.range", "radio.loss"]
    assert list(p["mean_diff"]) == pytest.approx([-0.125, 0.25, -0.25])
    # ofat figure data: the line through the base, other factor held at base
    s = report.summarise(sweep)
    lines, note, x_levels = report._factor_lines(sweep, s, "radio.range")
    assert len(lines) == 1 and x_levels == [10, 20, 40]
    assert list(lines[0]["mean"]) == pytest.approx([0.425, 0.55, 0.8])
    assert note == "other factors at base: radio.loss=0"


def test_ofat_default_base_is_first_level_and_duplicate_base_runs_warn(tmp_path):
    factors = {"radio.range": [20, 10, 40], "radio.loss": [0.0, 0.5]}
    d = make_dir(
        tmp_path / "s",
        factors,
        ofat_rows(duplicate_base=True),
        design="ofat",
        replications=2,
        metrics=["distance_travelled"],
    )
    with pytest.warns(UserWarning, match="repeat a level and replication"):
        s = report.summarise(d)
    assert len(s) == 4  # the duplicated base is one level
    assert pick(s, "distance_travelled", radio__range=20, radio__loss=0.0)["n"] == 2
    with pytest.warns(UserWarning):
        p = report.paired_differences(d)
    assert len(p) == 3


def test_ofat_empty_factor_cells_mean_base(tmp_path):
    rows = ofat_rows()
    for row in rows:  # the sweep leaves the factor it does not vary empty
        if row["radio.range"] == 20 and row["radio.loss"] == 0.5:
            row["radio.range"] = np.nan
    factors = {"radio.range": [20, 10, 40], "radio.loss": [0.0, 0.5]}
    d = make_dir(
        tmp_path / "s", factors, rows, design="ofat", replications=2, metrics=["distance_travelled"]
    )
    p = report.paired_differences(d)
    assert pick(p, "distance_travelled", radio__range=20, radio__loss=0.5)[
        "mean_diff"
    ] == pytest.approx(-0.25)


# ----------------------------------------------------------------------------- curves


def series(run_id: str, t_end: float, coverage_at) -> pd.DataFrame:
    t = np.round(np.arange(0, t_end + 1e-9, 0.1), 1)
    return pd.DataFrame({"run_id": run_id, "t": t, "coverage": [coverage_at(x) for x in t]})


def curves_dir(tmp_path: Path, metrics: list[str] | None = None) -> Path:
    # level 10: both reps identical, full coverage at t = 2 s, then stop early;
    # level 20: rep 0 linear to 0.5 at t_max = 5, rep 1 linear to 0.3.
    rows = [
        run_row({"radio.range": 10}, r, t_max=5.0, sim_time=2.0, completed=True) for r in (0, 1)
    ]
    rows += [run_row({"radio.range": 20}, r, t_max=5.0, sim_time=5.0) for r in (0, 1)]
    ts = pd.concat(
        [
            series("10-r0", 2.0, lambda t: min(1.0, t / 2)),
            series("10-r1", 2.0, lambda t: min(1.0, t / 2)),
            series("20-r0", 5.0, lambda t: 0.1 * t),
            series("20-r1", 5.0, lambda t: 0.06 * t),
        ]
    )
    ts["messages_sent"] = 1
    return make_dir(tmp_path / "s", {"radio.range": [10, 20]}, rows, replications=2, timeseries=ts)


def test_coverage_curves_carry_forward_and_band(tmp_path):
    c = report.coverage_curves(curves_dir(tmp_path), grid_step=0.5)
    assert list(c.columns) == [
        "level", "radio.range", "t", "n", "mean", "sd", "ci_low", "ci_high",
    ]  # fmt: skip
    a = c[c["radio.range"] == 10]
    assert list(a["t"]) == pytest.approx(np.arange(0, 5.01, 0.5))
    late = a[a["t"] > 2]
    assert (late["n"] == 2).all() and (late["mean"] == 1.0).all()  # carried forward
    assert np.allclose(a["ci_high"] - a["ci_low"], 0)  # identical replications: zero band
    assert a.loc[a["t"] == 1.0, "mean"].item() == pytest.approx(0.5)
    b = c[c["radio.range"] == 20]
    at4 = b[b["t"] == 4.0].iloc[0]
    assert at4["mean"] == pytest.approx((0.4 + 0.24) / 2)
    n, mean, sd, lo, hi = report.st.bounded_interval([0.4, 0.24])  # coverage stays in [0, 1]
    assert (at4["ci_low"], at4["ci_high"]) == pytest.approx((lo, hi))
    assert at4["ci_high"] > at4["ci_low"]


def test_coverage_curves_grid_ends_at_t_max(tmp_path):
    c = report.coverage_curves(curves_dir(tmp_path), grid_step=2.0)
    assert sorted(set(c["t"])) == [0.0, 2.0, 4.0, 5.0]
    with pytest.raises(ValueError, match="grid_step"):
        report.coverage_curves(curves_dir(tmp_path), grid_step=0)


def test_incomplete_run_is_not_extrapolated_past_its_series(tmp_path):
    rows = [run_row({"radio.range": 10}, 0, t_max=5.0, sim_time=3.0, completed=False)]
    ts = series("10-r0", 3.0, lambda t: 0.1 * t)
    d = make_dir(tmp_path / "s", {"radio.range": [10]}, rows, replications=1, timeseries=ts)
    c = report.coverage_curves(d, grid_step=1.0)
    assert list(c["n"]) == [1, 1, 1, 1, 0, 0]
    assert c["mean"].iloc[-1] != c["mean"].iloc[-1]  # NaN


# ----------------------------------------------------------------------------- write_report


def test_write_report_writes_every_file(tmp_path):
    factors = {"radio.range": [10, 20], "radio.loss": [0.0, 0.5]}
    rows, ts = [], []
    for rng in (10, 20):
        for loss in (0.0, 0.5):
            for r in range(3):
                combo = {"radio.range": rng, "radio.loss": loss}
                t90 = np.nan if (rng == 10 and r == 0) else 30.0 + r - rng / 10 + 10 * loss
                rows.append(
                    run_row(
                        combo,
                        r,
                        time_to_coverage_90=t90,
                        distance_travelled=0.8 + rng / 100 - loss / 10,
                    )
                )
                ts.append(series(rows[-1]["run_id"], 100.0, lambda t, k=rng: min(1.0, t / k / 8)))
    rows.append(run_row({"radio.range": 20, "radio.loss": 0.5}, 3, status="error"))
    d = make_dir(
        tmp_path / "s",
        factors,
        rows,
        replications=4,
        metrics=["time_to_coverage_90"],
        timeseries=pd.concat(ts),
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy, pandas or matplotlib warnings either
        paths = report.write_report(d)
    names = {p.relative_to(d).as_posix() for p in paths}
    expected = {"summary.csv", "paired.csv", "summary.md", "plots/coverage_over_time.png"}
    expected |= {f"plots/time_to_coverage_90_vs_{f}.png" for f in factors}
    assert names == expected
    for p in paths:
        assert p.is_file() and p.stat().st_size > 0
        if p.suffix == ".png":
            assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not [p for p in d.rglob("*.tmp")]  # atomic: no temporary files left
    md = (d / "summary.md").read_text()
    for lev in {r["level"] for r in rows}:
        assert lev in md
    assert "`time_to_coverage_90`" in md
    assert "≥" in md  # the censored time mean is marked as a lower bound
    assert "20-0.5-r3" in md and "boom" in md  # the errored run is listed
    assert "Base level: **radio.range=10, radio.loss=0.0**" in md
    assert "best (lowest) restricted mean" in md
    summary = pd.read_csv(d / "summary.csv")
    assert len(summary) == 4
    assert pd.read_csv(d / "paired.csv")["level"].nunique() == 3


def test_write_report_without_timeseries_warns_and_skips_curve(tmp_path):
    d = one_factor_dir(tmp_path, [1, 2, 3], [2, 3, 4], metrics=["distance_travelled"])
    with pytest.warns(UserWarning, match="timeseries.csv"):
        paths = report.write_report(d)
    assert {p.name for p in paths} == {
        "summary.csv", "paired.csv", "summary.md", "distance_travelled_vs_radio.range.png",
    }  # fmt: skip
    assert "No timeseries.csv" in (d / "summary.md").read_text()


# ----------------------------------------------------------------------------- errors


def test_missing_factor_column_is_named(tmp_path):
    rows = [run_row({"radio.range": 10}, r) for r in range(3)]
    d = make_dir(tmp_path / "s", {"radio.range": [10], "radio.loss": [0.0, 0.5]}, rows)
    with pytest.raises(ValueError, match=r"runs\.csv.*missing factor column.*radio\.loss"):
        report.load(d)
    with pytest.raises(ValueError, match="radio.loss"):
        report.summarise(d)


def test_missing_files_are_named(tmp_path):
    d = one_factor_dir(tmp_path, [1], [2], replications=1)
    (d / "runs.csv").unlink()
    with pytest.raises(ValueError, match=r"runs\.csv: not found"):
        report.load(d)
    (d / "experiment.toml").unlink()
    with pytest.raises(ValueError, match=r"experiment\.toml: not found"):
        report.write_report(d)
    with pytest.raises(ValueError, match="not a directory"):
        report.load(tmp_path / "nowhere")


def test_non_numeric_metric_is_refused_not_censored(tmp_path):
    rows = [run_row({"radio.range": 10}, r) for r in range(2)]
    rows[1]["time_to_coverage_90"] = "soon"
    d = make_dir(tmp_path / "s", {"radio.range": [10]}, rows, replications=2)
    with pytest.raises(ValueError, match=r"runs\.csv: time_to_coverage_90 is not a number.*soon"):
        report.summarise(d)


def test_bad_experiment_is_refused(tmp_path):
    d = one_factor_dir(tmp_path, [1], [2], replications=1)
    (d / "experiment.toml").write_text('design = "latin"\n[factors]\n"radio.range" = [10, 20]\n')
    with pytest.raises(ValueError, match=r"experiment\.toml: design = 'latin'"):
        report.load(d)
    (d / "experiment.toml").write_text(
        'design = "grid"\nmetrics = ["no_such"]\n[factors]\n"radio.range" = [10, 20]\n'
    )
    with pytest.raises(ValueError, match="no_such"):
        report.load(d)


def test_unquoted_dotted_factor_keys_are_flattened(tmp_path):
    d = one_factor_dir(tmp_path, [1, 2], [3, 4], replications=2)
    (d / "experiment.toml").write_text(
        'design = "grid"\nreplications = 2\nmetrics = ["distance_travelled"]\n'
        "[factors]\nradio.range = [10, 20]\n"
    )
    assert list(report.summarise(d)["mean"]) == [1.5, 3.5]


def test_no_warnings_on_a_clean_sweep(tmp_path):
    d = curves_dir(tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        report.summarise(d)
        report.paired_differences(d)
        report.coverage_curves(d)
