"""des_swarm.study.stats against independent computations, and the report's survival columns."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps
from test_report import make_dir, pick, run_row

from des_swarm.study import report
from des_swarm.study import stats as st


def test_kaplan_meier_median_by_hand():
    # 5 runs: reached at 10, 20, 30; two censored at 60. S drops to 0.8, 0.6, 0.4 -> median 30.
    med, lo, hi = st.kaplan_meier([10, 20, 30, 60, 60], [False, False, False, True, True])
    assert med == 30.0 and lo <= med <= hi
    assert st.kaplan_meier([60, 60], [True, True]) == (math.inf, math.inf, math.inf)
    assert st.kaplan_meier([5.0, 7.0], [False, False])[0] == 5.0  # S(5) = 0.5


def test_logrank_matches_scipy_and_handles_no_events():
    a, ca = [10, 20, 30, 60, 60], [0, 0, 0, 1, 1]
    b, cb = [5, 6, 7, 8, 9], [0, 0, 0, 0, 0]
    x = sps.CensoredData(uncensored=[10, 20, 30], right=[60, 60])
    y = sps.CensoredData(uncensored=b)
    assert st.logrank(a, ca, b, cb) == pytest.approx(sps.logrank(x, y).pvalue)
    assert math.isnan(st.logrank([60, 60], [1, 1], [60, 60], [1, 1]))


def test_bounded_interval_stays_in_unit_interval():
    n, mean, sd, lo, hi = st.bounded_interval([0.999, 1.0, 1.0])
    assert 0 <= lo < mean < hi <= 1
    t = st.t_interval([0.999, 1.0, 1.0])
    assert t[4] > 1  # the t-interval leaves [0, 1]; the logit one does not
    assert st.bounded_interval([1.0, 1.0, 1.0])[3:] == (1.0, 1.0)
    with pytest.raises(ValueError, match="outside"):
        st.bounded_interval([0.5, 1.5])


def test_wilson_matches_scipy():
    share, lo, hi = st.wilson(3, 5)
    ci = sps.binomtest(3, 5).proportion_ci(method="wilson")
    assert (share, lo, hi) == pytest.approx((0.6, ci.low, ci.high))
    assert st.wilson(0, 4)[1] == 0.0 and st.wilson(4, 4)[2] == 1.0


def test_holm_adjusts_and_levels():
    h = st.holm([0.01, 0.04, 0.03])
    assert list(h["adjusted"]) == pytest.approx([0.03, 0.06, 0.06])
    assert list(h["reject"]) == [True, False, False]
    assert list(h["confidence"]) == pytest.approx([1 - 0.05 / 3, 1 - 0.05 / 1, 1 - 0.05 / 2])


def _censored_dir(tmp_path):
    rows = []
    t90 = {10: [20.0, 30.0, np.nan, 25.0], 20: [40.0, np.nan, np.nan, 45.0]}
    for rng, values in t90.items():
        for r, v in enumerate(values):
            rows.append(
                run_row(
                    {"radio.range": rng},
                    r,
                    t_max=60.0,
                    time_to_coverage_90=v,
                    time_to_coverage_99=np.nan,
                    coverage=0.999 if rng == 10 else 0.95 + 0.01 * r,
                )
            )
    metrics = ["time_to_coverage_90", "time_to_coverage_99", "coverage"]
    return make_dir(
        tmp_path / "s", {"radio.range": [10, 20]}, rows, replications=4, metrics=metrics
    )


def test_summary_has_kaplan_meier_share_and_logrank(tmp_path):
    s = report.summarise(_censored_dir(tmp_path))
    r = pick(s, "time_to_coverage_90", radio__range=10)
    assert r["mean"] == pytest.approx((20 + 30 + 60 + 25) / 4)  # restricted to t_max
    assert r["reached_share"] == 0.75 and r["km_median"] == 25.0
    assert 0 <= r["reached_ci_low"] < 0.75 < r["reached_ci_high"] <= 1
    assert math.isnan(r["logrank_p"])  # the base level
    r20 = pick(s, "time_to_coverage_90", radio__range=20)
    assert r20["reached_share"] == 0.5 and r20["km_median"] == 45.0
    x = sps.CensoredData(uncensored=[40.0, 45.0], right=[60.0, 60.0])
    y = sps.CensoredData(uncensored=[20.0, 30.0, 25.0], right=[60.0])
    assert r20["logrank_p"] == pytest.approx(sps.logrank(x, y).pvalue)


def test_all_censored_has_no_interval_and_no_best(tmp_path):
    d = _censored_dir(tmp_path)
    s = report.summarise(d)
    r = pick(s, "time_to_coverage_99", radio__range=10)
    assert r["mean"] == 60.0 and math.isnan(r["ci_low"]) and math.isnan(r["ci_high"])
    assert r["km_median"] == math.inf
    with pytest.warns(UserWarning, match="timeseries.csv"):
        report.write_report(d)
    md = (d / "summary.md").read_text()
    assert "≥ 60 (all censored, no CI)" in md and "± 0" not in md
    assert "not reached (> t_max)" in md
    paired = report.paired_differences(d)
    r = pick(paired, "time_to_coverage_99", radio__range=20)
    assert r["censored_pairs"] == 4 and math.isnan(r["ci_low"]) and pd.isna(r["ci_excludes_zero"])
    assert "| all censored, no CI |" in md and "[0, 0]" not in md
    line = next(x for x in md.splitlines() if x.startswith("- `time_to_coverage_99`"))
    assert "no level is called best" in line and "censored in every run" in line


def test_coverage_interval_stays_in_unit_interval(tmp_path):
    s = report.summarise(_censored_dir(tmp_path))
    cov = s[s["metric"] == "coverage"]
    assert (cov["ci_low"] >= 0).all() and (cov["ci_high"] <= 1).all()


@pytest.mark.parametrize(
    "counts, why",
    [((1, 1), "fewer than 3"), ((3, 4), "unequal numbers")],
)
def test_best_is_not_claimed_on_small_or_unequal_n(tmp_path, counts, why):
    rows = [
        run_row({"radio.range": rng}, r, distance_travelled=100.0 + rng + r)
        for rng, k in zip((10, 20), counts, strict=True)
        for r in range(k)
    ]
    d = make_dir(
        tmp_path / "s",
        {"radio.range": [10, 20]},
        rows,
        replications=max(counts),
        metrics=["distance_travelled"],
    )
    with pytest.warns(UserWarning, match="timeseries.csv"):
        report.write_report(d)
    md = (d / "summary.md").read_text()
    line = next(x for x in md.splitlines() if x.startswith("- `distance_travelled`"))
    assert "no level is called best" in line and why in line


def test_best_is_claimed_on_three_equal_runs(tmp_path):
    rows = [
        run_row({"radio.range": rng}, r, distance_travelled=100.0 + rng + r)
        for rng in (10, 20)
        for r in range(3)
    ]
    d = make_dir(tmp_path / "s", {"radio.range": [10, 20]}, rows, metrics=["distance_travelled"])
    with pytest.warns(UserWarning, match="timeseries.csv"):
        report.write_report(d)
    assert "best (lowest) mean at **radio.range=10**" in (d / "summary.md").read_text()
    assert isinstance(pd.read_csv(d / "summary.csv"), pd.DataFrame)


def test_mcnemar_p_is_the_sign_test_on_the_discordant_pairs():
    assert st.mcnemar_p(0, 0) == 1.0
    assert st.mcnemar_p(5, 5) == 1.0
    assert st.mcnemar_p(0, 6) == pytest.approx(2 * 0.5**6)  # all six discordant pairs one way
    assert st.mcnemar_p(19, 23) == pytest.approx(sps.binomtest(19, 42).pvalue)
    assert st.mcnemar_p(3, 9) == st.mcnemar_p(9, 3)


def test_wilcoxon_p_drops_ties_and_is_scipys_signed_rank_test():
    d = [-3.0, -2.5, 0.0, -1.0, 4.0, -6.0, 0.0, -0.5]
    assert st.wilcoxon_p(d) == pytest.approx(sps.wilcoxon([x for x in d if x]).pvalue)
    assert st.wilcoxon_p([0.0, 0.0]) != st.wilcoxon_p([0.0, 0.0])  # NaN: nothing to rank
    assert st.wilcoxon_p([-1.0, -2.0, -3.0, -4.0, -5.0, -6.0]) == pytest.approx(2 / 2**6)
