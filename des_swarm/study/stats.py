"""The statistics of sweeps and tunings, on ``scipy.stats``: one home for each method.

* :func:`t_interval`: mean and 95 % Student-t interval across replications
  (unbounded metrics, and paired differences).
* :func:`bounded_interval`: a mean of values in [0, 1] (coverage, shares)
  with a logit (delta-method) interval, which stays inside [0, 1].
* :func:`wilson`: a share of runs (e.g. the share that reached a coverage
  level) with its Wilson score interval.
* :func:`censor`: times to coverage as (time, censored): a run that never
  reached the level is right-censored at its ``t_max``.
* :func:`kaplan_meier`: the Kaplan-Meier median of censored times with its
  95 % interval (``scipy.stats.ecdf``); :func:`logrank` compares two levels.
* :func:`mcnemar_p`: paired shares (a run completes with one setting and
  not the other): the exact McNemar test on the discordant pairs.
* :func:`holm`: Holm's step-down adjustment for several comparisons, and
  the confidence level each comparison's interval is drawn at.

The restricted mean: a censored time counted at t_max makes the mean of a
time metric the *mean restricted to t_max*, E[min(T, t_max)], which is
exact as such (and a lower bound of the unrestricted mean).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterable, Sequence

import numpy as np
from scipy import special, stats

CONFIDENCE = 0.95
"""Coverage probability of every interval (before a multiplicity adjustment)."""

NAN = math.nan


def _t(n: int | np.ndarray, confidence: float = CONFIDENCE) -> float | np.ndarray:
    return stats.t.ppf(0.5 + confidence / 2, np.asarray(n) - 1)


def t_interval(
    values: Iterable[float], confidence: float = CONFIDENCE
) -> tuple[int, float, float, float, float]:
    """``(n, mean, sd, ci_low, ci_high)``: a Student-t interval of the mean.

    The sd is the sample sd (ddof 1). With one value the sd and the interval
    are NaN; with none, everything but ``n`` is NaN.
    """
    x = np.asarray(list(values), dtype=float)
    n = len(x)
    if n == 0:
        return 0, NAN, NAN, NAN, NAN
    mean = float(x.mean())
    if n == 1:
        return 1, mean, NAN, NAN, NAN
    sd = float(x.std(ddof=1))
    half = float(_t(n, confidence)) * sd / math.sqrt(n)
    return n, mean, sd, mean - half, mean + half


def bounded_interval(
    values: Iterable[float], confidence: float = CONFIDENCE
) -> tuple[int, float, float, float, float]:
    """``(n, mean, sd, ci_low, ci_high)`` of values in [0, 1], the interval inside [0, 1].

    The t-interval on the logit scale by the delta method:
    ``expit(logit(m) +- t * (sd / sqrt(n)) / (m (1 - m)))``. Near 0.5 it is
    the t-interval; near a bound it shrinks on that side. A mean at 0 or 1
    means every value is there: the interval is that point.
    """
    x = np.asarray(list(values), dtype=float)
    n = len(x)
    if n == 0:
        return 0, NAN, NAN, NAN, NAN
    if np.any((x < 0) | (x > 1)):
        raise ValueError(f"bounded_interval: values outside [0, 1], e.g. {x[(x < 0) | (x > 1)][0]}")
    mean = float(x.mean())
    if n == 1:
        return 1, mean, NAN, NAN, NAN
    sd = float(x.std(ddof=1))
    lo, hi = _logit_band(np.array([mean]), np.array([sd]), np.array([n]), confidence)
    return n, mean, sd, float(lo[0]), float(hi[0])


def _logit_band(
    mean: np.ndarray, sd: np.ndarray, n: np.ndarray, confidence: float = CONFIDENCE
) -> tuple[np.ndarray, np.ndarray]:
    """Elementwise logit interval of means of [0, 1] values (NaN where n < 2)."""
    lo = np.full(mean.shape, NAN)
    hi = np.full(mean.shape, NAN)
    ok = (n > 1) & np.isfinite(mean) & np.isfinite(sd)
    at_bound = ok & ((mean <= 0) | (mean >= 1) | (sd == 0))
    lo[at_bound] = hi[at_bound] = mean[at_bound]
    inner = ok & ~at_bound
    m = mean[inner]
    half = _t(n[inner], confidence) * sd[inner] / np.sqrt(n[inner]) / (m * (1 - m))
    lo[inner] = special.expit(special.logit(m) - half)
    hi[inner] = special.expit(special.logit(m) + half)
    return lo, hi


def column_stats(
    m: np.ndarray, bounded: bool = False, confidence: float = CONFIDENCE
) -> tuple[np.ndarray, ...]:
    """Per column of ``m`` (runs x times, NaN = no value): n, mean, sd, ci_low, ci_high.

    ``bounded``: the values lie in [0, 1] and the interval is :func:`bounded_interval`'s.
    """
    have = ~np.isnan(m)
    n = have.sum(axis=0)
    total = np.where(have, m, 0.0).sum(axis=0)
    mean = np.full(m.shape[1], NAN)
    np.divide(total, n, out=mean, where=n > 0)
    dev = np.where(have, m - mean, 0.0)
    var = np.full(m.shape[1], NAN)
    np.divide((dev**2).sum(axis=0), n - 1, out=var, where=n > 1)
    sd = np.sqrt(var)
    if bounded:
        lo, hi = _logit_band(mean, sd, n, confidence)
        return n, mean, sd, lo, hi
    tq = np.full(m.shape[1], NAN)
    tq[n > 1] = _t(n[n > 1], confidence)
    half = tq * sd / np.sqrt(np.maximum(n, 1))
    return n, mean, sd, mean - half, mean + half


def wilson(k: int, n: int, confidence: float = CONFIDENCE) -> tuple[float, float, float]:
    """``(share, ci_low, ci_high)`` of ``k`` successes in ``n``: the Wilson score interval."""
    if n == 0:
        return NAN, NAN, NAN
    ci = stats.binomtest(int(k), int(n)).proportion_ci(confidence, method="wilson")
    return k / n, float(ci.low), float(ci.high)


def censor(times: Sequence[float | None], t_max: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """``(time, censored)``: a missing time (never reached) is censored at its run's ``t_max``."""
    t = np.array([NAN if v is None else float(v) for v in times], dtype=float)
    limit = np.asarray(t_max, dtype=float)
    censored = np.isnan(t)
    if np.any(censored & np.isnan(limit)):
        raise ValueError("a censored time needs its run's t_max")
    return np.where(censored, limit, t), censored


def kaplan_meier(
    times: Sequence[float], censored: Sequence[bool], confidence: float = CONFIDENCE
) -> tuple[float, float, float]:
    """``(median, ci_low, ci_high)`` of right-censored times by Kaplan-Meier.

    The median is the first time the survival function S(t) (the share of
    runs that have not yet reached the level) is at or below 0.5; its
    interval runs from the first time the 95 % band's lower edge is at or
    below 0.5 to the first time its upper edge is (log-log band,
    ``scipy.stats.ecdf``). ``inf`` means *not reached within the runs*; an
    upper limit is NaN when every run reached the level but the band (too
    few runs) never drops to 0.5. No runs: NaN; no run reached it: inf.
    """
    t = np.asarray(times, dtype=float)
    c = np.asarray(censored, dtype=bool)
    if len(t) == 0:
        return NAN, NAN, NAN
    if c.all():
        return math.inf, math.inf, math.inf
    data = stats.CensoredData(uncensored=t[~c], right=t[c])
    sf = stats.ecdf(data).sf
    q, p = sf.quantiles, sf.probabilities

    def first_below(prob: np.ndarray) -> float:
        hit = np.flatnonzero(prob <= 0.5 + 1e-12)
        return float(q[hit[0]]) if len(hit) else math.inf

    median = first_below(p)
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        # undefined where S is 0 or 1: those edges are read as 0 and 1 below
        warnings.simplefilter("ignore", RuntimeWarning)
        band = sf.confidence_interval(confidence, method="log-log")
    # The band is undefined where S is 0 (after the last time, if every run reached it):
    # there the lower edge is 0, and the upper edge is unknown.
    lo = np.nan_to_num(band.low.probabilities, nan=0.0)
    upper = first_below(np.nan_to_num(band.high.probabilities, nan=1.0))
    if math.isinf(upper) and p[-1] <= 1e-12:
        upper = NAN  # every run reached the level, yet the band never drops to 0.5: unknown
    return median, first_below(lo), upper


def logrank(
    times_a: Sequence[float],
    censored_a: Sequence[bool],
    times_b: Sequence[float],
    censored_b: Sequence[bool],
) -> float:
    """Two-sided log-rank p-value of two samples of censored times (NaN: no reached level)."""
    ta, ca = np.asarray(times_a, float), np.asarray(censored_a, bool)
    tb, cb = np.asarray(times_b, float), np.asarray(censored_b, bool)
    if not len(ta) or not len(tb) or (ca.all() and cb.all()):
        return NAN
    x = stats.CensoredData(uncensored=ta[~ca], right=ta[ca])
    y = stats.CensoredData(uncensored=tb[~cb], right=tb[cb])
    with np.errstate(all="ignore"):
        p = float(stats.logrank(x, y).pvalue)
    return p


def paired_t_p(differences: Sequence[float]) -> float:
    """Two-sided p-value of a paired t-test (mean difference 0); NaN below 2 pairs or sd 0."""
    d = np.asarray(differences, dtype=float)
    if len(d) < 2 or float(d.std(ddof=1)) == 0.0:
        return NAN
    return float(stats.ttest_1samp(d, 0.0).pvalue)


def wilcoxon_p(differences: Sequence[float]) -> float:
    """Two-sided p-value of the Wilcoxon signed-rank test of paired differences (median 0).

    Zero differences carry no sign and are dropped (``zero_method="wilcox"``);
    NaN when none is left. Unlike :func:`paired_t_p` it assumes no normality:
    times to completion are skewed and bounded by the horizon.
    """
    d = np.asarray(differences, dtype=float)
    d = d[d != 0.0]
    if len(d) == 0:
        return NAN
    return float(stats.wilcoxon(d).pvalue)


def mcnemar_p(up: int, down: int) -> float:
    """Two-sided exact McNemar p-value of paired successes: ``up`` pairs gained, ``down`` lost.

    The pairs that agree carry no information; under no effect each
    discordant pair is up or down with probability 1/2 (the sign test,
    ``scipy.stats.binomtest``). 1.0 with no discordant pair.
    """
    n = int(up) + int(down)
    return 1.0 if n == 0 else float(stats.binomtest(int(up), n, 0.5).pvalue)


def holm(pvalues: Sequence[float], alpha: float = 1 - CONFIDENCE) -> dict[str, np.ndarray]:
    """Holm's step-down procedure for ``m`` comparisons.

    Returns:
        ``adjusted`` (Holm-adjusted p-values), ``reject`` (bool, at ``alpha``
        overall), ``confidence`` (the level of each comparison's interval:
        ``1 - alpha / (m - rank + 1)`` for the comparison with the rank-th
        smallest p-value, the level Holm tests it at). NaN p-values rank last
        and are never rejected.
    """
    p = np.asarray(pvalues, dtype=float)
    m = len(p)
    order = np.argsort(np.where(np.isnan(p), np.inf, p), kind="stable")
    adjusted = np.full(m, NAN)
    reject = np.zeros(m, dtype=bool)
    level = np.full(m, NAN)
    running, going = 0.0, True
    for rank, i in enumerate(order, start=1):
        level[i] = 1 - alpha / (m - rank + 1)
        if np.isnan(p[i]):
            going = False
            continue
        running = max(running, min(1.0, (m - rank + 1) * p[i]))
        adjusted[i] = running
        going = going and p[i] <= alpha / (m - rank + 1)
        reject[i] = going
    return {"adjusted": adjusted, "reject": reject, "confidence": level}


__all__ = [
    "CONFIDENCE",
    "bounded_interval",
    "censor",
    "column_stats",
    "holm",
    "kaplan_meier",
    "logrank",
    "mcnemar_p",
    "paired_t_p",
    "t_interval",
    "wilson",
]
