"""Statistics, tables and figures for a parameter sweep's output directory.

A sweep directory ``DIR`` holds ``experiment.toml`` (the resolved experiment),
``runs.csv`` (one row per run) and ``timeseries.csv`` (coverage over time per
run). Every function here takes the directory (or a :class:`Sweep` from
:func:`load`) so a notebook can use them one at a time::

    from des_swarm.study import report

    sweep = report.load("runs/sweep")
    report.summarise(sweep)          # long table: level x metric
    report.paired_differences(sweep) # level minus base, matched on replication
    report.coverage_curves(sweep)    # mean coverage over time with a 95 % band
    report.write_report("runs/sweep")

Conventions (they are repeated in ``summary.md``):

* Statistics use the runs whose ``status`` is ``"ok"``; errored runs are
  excluded and counted per level in ``errors``.
* Intervals are 95 % Student-t intervals across replications:
  ``mean +- t_{0.975, n-1} * sd / sqrt(n)`` with the sample sd (ddof 1);
  metrics bounded to [0, 1] (coverage, shares) get the logit interval of
  :func:`des_swarm.study.stats.bounded_interval`, which stays inside [0, 1].
  The statistics themselves live in :mod:`des_swarm.study.stats`.
* Time metrics (``time_to_*`` columns) are right-censored: a run that never
  reached the coverage level has an empty value, and is counted at its
  ``t_max``. Their ``mean`` is the mean restricted to t_max,
  E[min(T, t_max)]; ``censored`` counts such runs; nothing is dropped. Per
  level they also get the share of runs that reached the level (Wilson
  interval), the Kaplan-Meier median with its interval, and a log-rank
  p-value against the base level. A metric censored in every run of a level
  has no interval ("all censored, no CI").
* Other metrics: an ok run with an empty or non-finite value is left out of
  that metric only, and counted in ``missing``.
* The base level is the combination of each factor's base level (the
  ``[base]`` table, else each factor's first level), for ``grid`` and
  ``ofat`` designs alike.
"""

from __future__ import annotations

import ast
import math
import os
import re
import sys
import tomllib
import warnings
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..results.output import atomic_write
from . import experiment as expmod
from . import stats as st
from .stats import CONFIDENCE, t_interval  # noqa: F401 - CONFIDENCE: re-exported

DEFAULT_METRICS = (
    "time_to_coverage_50",
    "time_to_coverage_90",
    "time_to_coverage_95",
    "time_to_coverage_99",
    "time_to_coverage_100",
    "coverage",
    "distance_travelled",
    "messages_sent",
    "bytes_sent",
)
"""Metrics reported when ``experiment.toml`` has no ``metrics`` list."""

OPTIONAL_METRICS = (
    "connected_fraction",
    "mean_components",
    "mean_info_age",
    "mean_map_lag",
    "redundant_sensing",
)
"""Communication metrics added to the defaults when ``runs.csv`` has them."""

REQUIRED_COLUMNS = ("run_id", "level", "replication", "status")

BOUNDED = {
    "coverage",
    "accessible_coverage",
    "connected_fraction",
    "redundant_share",
    "fill_precision",
}
"""Metrics whose values lie in [0, 1] (besides ``obstacle_k_recall`` and ``obstacle_k_known``)."""

MIN_RUNS_FOR_BEST = 3
"""A level is called best only when every compared level has at least this many values."""


def is_bounded(metric: str) -> bool:
    """Whether ``metric`` lies in [0, 1] (a fraction): its intervals stay there."""
    return metric in BOUNDED or re.fullmatch(r"obstacle_\d+_(recall|known)", metric) is not None


# +1: higher is better, -1: lower is better; other metrics have no preferred direction.
DIRECTION = {
    "coverage": +1,
    "accessible_coverage": +1,
    "connected_fraction": +1,
    "messages_delivered": +1,
    "min_agent_distance": +1,
    "min_obstacle_distance": +1,
    "distance_travelled": -1,
    "messages_sent": -1,
    "messages_dropped": -1,
    "bytes_sent": -1,
    "mean_components": -1,
    "mean_info_age": -1,
    "mean_map_lag": -1,
    "redundant_sensing": -1,
}

UNITS = {
    "sim_time": "s",
    "t_max": "s",
    "coverage": "fraction of the area, 0-1",
    "accessible_coverage": "fraction of free cells, 0-1",
    "distance_travelled": "m, all agents",
    "messages_sent": "messages",
    "messages_delivered": "messages",
    "messages_dropped": "messages",
    "bytes_sent": "bytes",
    "min_agent_distance": "m",
    "min_obstacle_distance": "m",
    "connected_fraction": "fraction of samples, 0-1",
    "redundant_share": "fraction, 0-1",
    "fill_precision": "fraction, 0-1",
    "mean_components": "components",
    "mean_info_age": "s",
}


# ----------------------------------------------------------------------------- loading


@dataclass
class Sweep:
    """A loaded sweep directory.

    Attributes:
        dir: The sweep's output directory.
        experiment: ``experiment.toml`` as a dict; ``factors`` and ``base`` are
            flattened to dotted keys.
        runs: ``runs.csv`` as read (``run_id`` and ``level`` as strings,
            ``error`` with empty strings for ok runs).
    """

    dir: Path
    experiment: dict[str, Any]
    runs: pd.DataFrame
    _timeseries: pd.DataFrame | None = field(default=None, repr=False, compare=False)

    @property
    def factors(self) -> dict[str, list[Any]]:
        """Factor key -> its levels, in the experiment's order."""
        return self.experiment["factors"]

    @property
    def design(self) -> str:
        """``"grid"`` or ``"ofat"``."""
        return self.experiment["design"]

    @property
    def base(self) -> dict[str, Any]:
        """Factor key -> base level (``[base]``, else the factor's first level)."""
        given = self.experiment.get("base", {})
        return {k: given.get(k, levels[0]) for k, levels in self.factors.items()}

    @property
    def replications(self) -> int:
        """Replications per level (from the experiment, else inferred from ``runs.csv``)."""
        if "replications" in self.experiment:
            return int(self.experiment["replications"])
        return int(self.runs["replication"].max()) + 1 if len(self.runs) else 0

    @property
    def metrics(self) -> list[str]:
        """The reported metrics: the experiment's ``metrics`` list, else the defaults."""
        if "metrics" in self.experiment:
            return list(self.experiment["metrics"])
        extra = [m for m in OPTIONAL_METRICS if m in self.runs.columns]
        return [m for m in DEFAULT_METRICS if m in self.runs.columns] + extra

    @property
    def timeseries(self) -> pd.DataFrame:
        """``timeseries.csv``, read on first use."""
        if self._timeseries is None:
            self._timeseries = _read_timeseries(self.dir / "timeseries.csv")
        return self._timeseries


def load(dir: str | os.PathLike[str]) -> Sweep:
    """Read and check a sweep directory.

    Args:
        dir: The sweep's output directory.

    Returns:
        The sweep; ``timeseries.csv`` is read later, on first use.

    Raises:
        ValueError: naming the file and the problem, if ``experiment.toml`` or
            ``runs.csv`` is missing or malformed, or ``runs.csv`` lacks a
            required, factor or listed metric column.
    """
    d = Path(dir)
    if not d.is_dir():
        raise ValueError(f"{d}: not a directory (expected a sweep output directory)")
    experiment = _read_experiment(d / "experiment.toml")
    runs = _read_runs(d / "runs.csv", experiment)
    return Sweep(dir=d, experiment=experiment, runs=runs)


def _read_experiment(path: Path) -> dict[str, Any]:
    """``experiment.toml`` validated by the one experiment schema (:mod:`.experiment`).

    Returns its :meth:`~des_swarm.study.experiment.Experiment.to_dict`: factors
    and base by level (profile factors by label, as in runs.csv), dotted keys.
    """
    if not path.is_file():
        raise ValueError(f"{path}: not found; a sweep directory needs experiment.toml")
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"{path}: not valid TOML: {e}") from e
    try:
        exp = expmod.from_dict(raw, path.parent, check_files=False).to_dict()
    except ValueError as e:
        raise ValueError(f"{path}: {e}") from None
    if "replications" not in raw:  # inferred from runs.csv instead
        exp.pop("replications")
    if "metrics" not in raw:
        exp.pop("metrics", None)
    return exp


def _read_runs(path: Path, experiment: dict[str, Any]) -> pd.DataFrame:
    if not path.is_file():
        raise ValueError(f"{path}: not found; a sweep directory needs runs.csv")
    try:
        runs = pd.read_csv(path, dtype={"run_id": str, "level": str, "status": str, "error": str})
    except pd.errors.EmptyDataError as e:
        raise ValueError(f"{path}: empty file (no header)") from e
    missing = [c for c in REQUIRED_COLUMNS if c not in runs.columns]
    if missing:
        raise ValueError(f"{path}: missing required column(s): {', '.join(missing)}")
    factor_missing = [f for f in experiment["factors"] if f not in runs.columns]
    if factor_missing:
        raise ValueError(
            f"{path}: missing factor column(s): {', '.join(factor_missing)} "
            f"(experiment.toml factors: {', '.join(experiment['factors'])})"
        )
    listed = experiment.get("metrics") or []
    metric_missing = [m for m in listed if m not in runs.columns]
    if metric_missing:
        raise ValueError(
            f"{path}: missing metric column(s) listed in experiment.toml: "
            f"{', '.join(metric_missing)}"
        )
    rep = pd.to_numeric(runs["replication"], errors="coerce")
    if rep.isna().any() or (rep % 1 != 0).any() or (rep < 0).any():
        bad = runs.loc[rep.isna() | (rep % 1 != 0) | (rep < 0), "run_id"].tolist()
        raise ValueError(f"{path}: replication is not an integer >= 0 for run(s) {bad[:5]}")
    runs["replication"] = rep.astype(int)
    r = experiment.get("replications")
    if r is not None and len(runs) and runs["replication"].max() >= r:
        warnings.warn(
            f"{path}: replication numbers reach {runs['replication'].max()}, but "
            f"experiment.toml says replications = {r} (0..{r - 1})",
            stacklevel=3,
        )
    runs["status"] = runs["status"].fillna("").astype(str).str.strip()
    if "error" not in runs.columns:
        runs["error"] = ""
    runs["error"] = runs["error"].fillna("").astype(str)
    return runs


def _read_timeseries(path: Path) -> pd.DataFrame:
    if not path.is_file():
        raise ValueError(f"{path}: not found; coverage curves need timeseries.csv")
    try:
        ts = pd.read_csv(path, dtype={"run_id": str})
    except pd.errors.EmptyDataError as e:
        raise ValueError(f"{path}: empty file (no header)") from e
    missing = [c for c in ("run_id", "t", "coverage") if c not in ts.columns]
    if missing:
        raise ValueError(f"{path}: missing column(s): {', '.join(missing)}")
    return ts


def _as_sweep(source: str | os.PathLike[str] | Sweep) -> Sweep:
    return source if isinstance(source, Sweep) else load(source)


# ----------------------------------------------------------------------------- levels


def _key(value: Any) -> tuple[Any, ...]:
    """A hashable form of a factor level that a TOML and a CSV spelling share.

    ``10``, ``10.0`` and ``"10"`` match, as do ``inf`` and ``"inf"``, ``true``
    and ``"True"``, and a list and its printed form.
    """
    if isinstance(value, bool | np.bool_):
        return ("b", bool(value))
    if isinstance(value, list | tuple | np.ndarray):
        return ("l", tuple(_key(v) for v in value))
    if value is None or value is pd.NA or (isinstance(value, float) and math.isnan(value)):
        return ("na",)
    if isinstance(value, str):
        s = value.strip()
        if s.lower() in ("true", "false"):
            return ("b", s.lower() == "true")
        if s.startswith(("[", "(")):
            for text in (s, re.sub(r"\binf\b", "1e999", s)):
                try:
                    return _key(ast.literal_eval(text))
                except (ValueError, SyntaxError):
                    continue
        try:
            return ("n", float(s))
        except ValueError:
            return ("s", s)
    try:
        return ("n", float(value))
    except (TypeError, ValueError):
        return ("s", str(value))


def _show(value: Any) -> str:
    """A factor level as text: ``10``, ``0.5``, ``inf``, ``true``."""
    if isinstance(value, bool | np.bool_):
        return str(bool(value)).lower()
    if isinstance(value, float | np.floating):
        return f"{float(value):g}"
    return str(value)


def _prepared(sweep: Sweep) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(runs with ``_lid`` level id and ``_ok``, levels table in design order).

    The levels table has ``_lid``, ``_key`` (tuple of :func:`_key` per factor),
    ``level`` and the factor columns, sorted by each factor's position in the
    experiment's list of levels (grid: lexicographically, first factor
    slowest; ofat: the base first, then the levels of each factor in turn).
    """
    factors = list(sweep.factors)
    df = sweep.runs.copy()
    if sweep.design == "ofat":
        # An ofat sweep may leave the factors it does not vary empty: they are at base.
        for f in factors:
            empty = [_key(v) == ("na",) for v in df[f]]
            if any(empty):
                df[f] = [sweep.base[f] if e else v for v, e in zip(df[f], empty, strict=True)]
    keys = list(zip(*(df[f].map(_key) for f in factors), strict=True))
    df["_key"] = pd.Series(keys, index=df.index, dtype=object)
    df["_ok"] = df["status"].str.lower().eq("ok")
    first = df.drop_duplicates("_key")
    positions = {f: {_key(v): i for i, v in enumerate(sweep.factors[f])} for f in factors}

    base = [_key(sweep.base[f]) for f in factors]

    def order(k: tuple[Any, ...]) -> tuple[Any, ...]:
        lexicographic = tuple(
            (positions[f].get(kf, len(positions[f])), repr(kf))
            for f, kf in zip(factors, k, strict=True)
        )
        if sweep.design == "grid":
            return lexicographic
        # ofat: the base first, then the levels of each factor in turn
        varied = [i for i, (kf, kb) in enumerate(zip(k, base, strict=True)) if kf != kb]
        return (len(varied) > 0, varied, lexicographic)

    levels = first[["_key", "level", *factors]].copy()
    levels["_order"] = levels["_key"].map(order)
    levels = levels.sort_values("_order", kind="stable").reset_index(drop=True)
    levels["_lid"] = np.arange(len(levels))
    blank = levels["level"].isna()
    if blank.any():
        levels.loc[blank, "level"] = [
            ", ".join(f"{f}={_show(r[f])}" for f in factors)
            for r in levels[blank].to_dict("records")
        ]
    lid = dict(zip(levels["_key"], levels["_lid"], strict=True))
    df["_lid"] = df["_key"].map(lid).astype(int)
    return df, levels.drop(columns="_order")


def _ok_runs(df: pd.DataFrame, sweep: Sweep) -> pd.DataFrame:
    """The ok runs, one per (level, replication): a duplicate keeps the first, with a warning."""
    ok = df[df["_ok"]]
    dup = ok.duplicated(["_lid", "replication"])
    if dup.any():
        warnings.warn(
            f"{sweep.dir / 'runs.csv'}: {int(dup.sum())} ok run(s) repeat a level and "
            f"replication (e.g. {ok.loc[dup, 'run_id'].iloc[0]}); keeping the first of each",
            stacklevel=3,
        )
        ok = ok[~dup]
    return ok


def _base_lid(sweep: Sweep, levels: pd.DataFrame) -> int:
    base = sweep.base
    key = tuple(_key(base[f]) for f in sweep.factors)
    hit = levels.loc[_equal(levels["_key"], key), "_lid"]
    if hit.empty:
        shown = ", ".join(f"{f}={_show(v)}" for f, v in base.items())
        raise ValueError(f"{sweep.dir / 'runs.csv'}: no runs at the base level ({shown})")
    return int(hit.iloc[0])


def _equal(keys: pd.Series, key: tuple[Any, ...]) -> np.ndarray:
    """Elementwise ``keys == key`` for a Series of key tuples (never broadcast the tuple)."""
    return np.array([k == key for k in keys], dtype=bool)


def _varied(sweep: Sweep, key: tuple[Any, ...]) -> list[str]:
    """The factors in which a level differs from the base."""
    return [f for f, k in zip(sweep.factors, key, strict=True) if k != _key(sweep.base[f])]


# ----------------------------------------------------------------------------- statistics


def is_time_metric(metric: str) -> bool:
    """Whether ``metric`` is a right-censored time (``time_to_*``; empty = never reached)."""
    return metric.startswith("time_to_")


def _values(ok: pd.DataFrame, metric: str, runs_csv: Path) -> tuple[pd.Series, pd.Series]:
    """(values, censored) of ``metric`` for the ok runs ``ok``, indexed like ``ok``.

    Time metrics: an empty value is censored and counted at the run's ``t_max``.
    Other metrics: empty and non-finite values are dropped.
    """
    raw = ok[metric]
    v = pd.to_numeric(raw, errors="coerce").astype(float)
    junk = v.isna() & raw.notna()
    if junk.any():
        raise ValueError(
            f"{runs_csv}: {metric} is not a number for run(s) "
            f"{ok.loc[junk, 'run_id'].tolist()[:5]} (e.g. {raw[junk].iloc[0]!r})"
        )
    if is_time_metric(metric):
        censored = v.isna()
        if censored.any():
            if "t_max" not in ok.columns:
                raise ValueError(
                    f"{runs_csv}: {metric} is empty for some runs, and there is no t_max "
                    "column to count them at"
                )
            t_max = pd.to_numeric(ok["t_max"], errors="coerce")
            bad = censored & t_max.isna()
            if bad.any():
                raise ValueError(
                    f"{runs_csv}: {metric} and t_max are both empty for run(s) "
                    f"{ok.loc[bad, 'run_id'].tolist()[:5]}"
                )
            times, cens = st.censor(
                [None if c else x for x, c in zip(v, censored, strict=True)], t_max
            )
            v = pd.Series(times, index=v.index)
            censored = pd.Series(cens, index=v.index)
        return v, censored
    keep = np.isfinite(v)
    return v[keep], pd.Series(False, index=v.index[keep])


def _resolve_metrics(sweep: Sweep, metrics: Sequence[str] | None) -> list[str]:
    chosen = sweep.metrics if metrics is None else list(metrics)
    missing = [m for m in chosen if m not in sweep.runs.columns]
    if missing:
        raise ValueError(f"{sweep.dir / 'runs.csv'}: no metric column(s) {', '.join(missing)}")
    return chosen


def summarise(
    dir_or_sweep: str | os.PathLike[str] | Sweep, metrics: Sequence[str] | None = None
) -> pd.DataFrame:
    """Per level and metric: n, mean, sd and 95 % interval over the ok runs; survival columns.

    Args:
        dir_or_sweep: A sweep directory or a :class:`Sweep`.
        metrics: The metrics to summarise (default: :attr:`Sweep.metrics`).

    Returns:
        A long table, one row per level x metric, levels in the experiment's
        order: ``level``, the factor columns, ``metric``, ``n`` (values used),
        ``mean``, ``sd``, ``ci_low``, ``ci_high``, ``reached`` and ``censored``
        (time metrics only, else NA), ``missing`` (ok runs without a finite
        value; non-time metrics) and ``errors`` (errored runs at the level).
        Censored time values are counted at ``t_max``: the mean of a time
        metric is the mean restricted to t_max. Time metrics also get
        :data:`SURVIVAL_COLUMNS`: ``reached_share`` with its Wilson interval,
        the Kaplan-Meier median ``km_median`` (``inf``: not reached by t_max)
        with its interval, and ``logrank_p`` against the base level (NaN at
        the base). Intervals of bounded metrics (:func:`is_bounded`) stay in
        [0, 1]; a time metric censored in every run has no interval (NaN).
    """
    sweep = _as_sweep(dir_or_sweep)
    chosen = _resolve_metrics(sweep, metrics)
    df, levels = _prepared(sweep)
    ok = _ok_runs(df, sweep)
    by_level = dict(list(ok.groupby("_lid")))
    errors = df[~df["_ok"]].groupby("_lid").size()
    factors = list(sweep.factors)
    empty = ok.iloc[:0]
    runs_csv = sweep.dir / "runs.csv"
    try:
        base_lid = _base_lid(sweep, levels)
    except ValueError:
        base_lid = None
    rows = []
    for lev in levels.to_dict("records"):
        runs = by_level.get(lev["_lid"], empty)
        for metric in chosen:
            values, censored = _values(runs, metric, runs_csv)
            interval = st.bounded_interval if is_bounded(metric) else st.t_interval
            n, mean, sd, lo, hi = interval(values)
            time = is_time_metric(metric)
            row = {
                "level": lev["level"],
                **{f: lev[f] for f in factors},
                "metric": metric,
                "n": n,
                "mean": mean,
                "sd": sd,
                "ci_low": lo,
                "ci_high": hi,
                "reached": int((~censored).sum()) if time else pd.NA,
                "censored": int(censored.sum()) if time else pd.NA,
                "missing": len(runs) - n,
                "errors": int(errors.get(lev["_lid"], 0)),
            }
            row |= dict.fromkeys(SURVIVAL_COLUMNS, math.nan)
            if time and n:
                if censored.all():  # all at t_max: the mean is t_max, and there is no interval
                    row["sd"] = row["ci_low"] = row["ci_high"] = math.nan
                elif not math.isnan(lo):  # a time lies in [0, t_max]: so does its interval
                    top = float(pd.to_numeric(runs["t_max"], errors="coerce").max())
                    row["ci_low"] = max(lo, 0.0)
                    row["ci_high"] = hi if math.isnan(top) else min(hi, top)
                share, s_lo, s_hi = st.wilson(int((~censored).sum()), n)
                median, m_lo, m_hi = st.kaplan_meier(values, censored)
                row |= {
                    "reached_share": share,
                    "reached_ci_low": s_lo,
                    "reached_ci_high": s_hi,
                    "km_median": median,
                    "km_median_ci_low": m_lo,
                    "km_median_ci_high": m_hi,
                }
                if base_lid is not None and lev["_lid"] != base_lid:
                    bv, bc = _values(by_level.get(base_lid, empty), metric, runs_csv)
                    row["logrank_p"] = st.logrank(values, censored, bv, bc)
            rows.append(row)
    columns = ["level", *factors, "metric", "n", "mean", "sd", "ci_low", "ci_high"]
    columns += ["reached", "censored", "missing", "errors", *SURVIVAL_COLUMNS]
    out = pd.DataFrame(rows, columns=columns)
    for c in ("reached", "censored"):
        out[c] = out[c].astype("Int64")
    return out


SURVIVAL_COLUMNS = (
    "reached_share",
    "reached_ci_low",
    "reached_ci_high",
    "km_median",
    "km_median_ci_low",
    "km_median_ci_high",
    "logrank_p",
)
"""summarise()'s columns for time metrics (NaN for the others; inf: median not reached)."""


def paired_differences(
    dir_or_sweep: str | os.PathLike[str] | Sweep, metrics: Sequence[str] | None = None
) -> pd.DataFrame:
    """Per non-base level and metric: the paired difference level minus base.

    Runs are matched on ``replication`` (the same replication has the same
    seed at every level); a replication that is ok at only one of the two
    levels is left out and counted in ``unmatched``. Censored time values are
    counted at ``t_max`` as in :func:`summarise`; ``censored_pairs`` counts
    the pairs where either side is censored (the difference is then bounded,
    not exact).

    Args:
        dir_or_sweep: A sweep directory or a :class:`Sweep`.
        metrics: The metrics (default: :attr:`Sweep.metrics`).

    Returns:
        One row per non-base level x metric: ``level``, the factor columns,
        ``varied`` (the factors that differ from the base), ``metric``,
        ``base_level``, ``n_pairs``, ``base_mean`` and ``level_mean`` (over the
        matched pairs, so ``level_mean - base_mean == mean_diff``),
        ``mean_diff``, ``sd``, ``ci_low``, ``ci_high``, ``ci_excludes_zero``,
        ``censored_pairs`` (either side censored), ``censored_base`` and
        ``censored_level`` (pairs whose base / level run is censored: a
        censored base makes the difference an upper bound, a censored level a
        lower bound) and ``unmatched``.

    Raises:
        ValueError: if no run is at the base level.
    """
    sweep = _as_sweep(dir_or_sweep)
    chosen = _resolve_metrics(sweep, metrics)
    df, levels = _prepared(sweep)
    ok = _ok_runs(df, sweep)
    base = _base_lid(sweep, levels)
    by_level = {lid: g.set_index("replication") for lid, g in ok.groupby("_lid")}
    empty = ok.iloc[:0].set_index("replication")
    base_runs = by_level.get(base, empty)
    base_label = levels.loc[base, "level"]
    factors = list(sweep.factors)
    runs_csv = sweep.dir / "runs.csv"
    if sweep.design == "ofat":
        several = [
            lev["level"]
            for lev in levels.to_dict("records")
            if len(_varied(sweep, lev["_key"])) > 1
        ]
        if several:
            warnings.warn(
                f"{runs_csv}: design is ofat but level(s) {several[:3]} differ from the base "
                "in more than one factor",
                stacklevel=2,
            )
    rows = []
    for lev in levels.to_dict("records"):
        if lev["_lid"] == base:
            continue
        runs = by_level.get(lev["_lid"], empty)
        common = base_runs.index.intersection(runs.index)
        if "seed" in runs.columns:
            seeds_b = base_runs.loc[common, "seed"].astype(str)
            if (seeds_b != runs.loc[common, "seed"].astype(str)).any():
                warnings.warn(
                    f"{runs_csv}: level {lev['level']!r} and the base have different seeds "
                    "for the same replication; the pairing may not be meaningful",
                    stacklevel=2,
                )
        for metric in chosen:
            bv, bc = _values(base_runs, metric, runs_csv)
            lv, lc = _values(runs, metric, runs_csv)
            pairs = bv.index.intersection(lv.index)
            n, mean, sd, lo, hi = t_interval(lv[pairs] - bv[pairs])
            if n and bool((bc[pairs] & lc[pairs]).all()):  # both sides at t_max in every pair
                sd = lo = hi = math.nan
            excludes = pd.NA if math.isnan(lo) else bool(lo > 0 or hi < 0)
            rows.append(
                {
                    "level": lev["level"],
                    **{f: lev[f] for f in factors},
                    "varied": ", ".join(_varied(sweep, lev["_key"])),
                    "metric": metric,
                    "base_level": base_label,
                    "n_pairs": n,
                    "base_mean": float(bv[pairs].mean()) if n else math.nan,
                    "level_mean": float(lv[pairs].mean()) if n else math.nan,
                    "mean_diff": mean,
                    "sd": sd,
                    "ci_low": lo,
                    "ci_high": hi,
                    "ci_excludes_zero": excludes,
                    "censored_pairs": int((bc[pairs] | lc[pairs]).sum()),
                    "censored_base": int(bc[pairs].sum()),
                    "censored_level": int(lc[pairs].sum()),
                    "unmatched": len(bv.index.symmetric_difference(lv.index)),
                }
            )
    columns = ["level", *factors, "varied", "metric", "base_level", "n_pairs", "base_mean"]
    columns += ["level_mean", "mean_diff", "sd", "ci_low", "ci_high", "ci_excludes_zero"]
    columns += ["censored_pairs", "censored_base", "censored_level", "unmatched"]
    out = pd.DataFrame(rows, columns=columns)
    out["ci_excludes_zero"] = out["ci_excludes_zero"].astype("boolean")
    return out


def _time_grid(t_end: float, step: float) -> np.ndarray:
    """0, step, 2 step, ... up to ``t_end``, with ``t_end`` itself as the last point."""
    n = int(math.floor(t_end / step + 1e-9))
    grid = np.arange(n + 1) * step
    if t_end - grid[-1] > 1e-9:
        grid = np.append(grid, t_end)
    return np.round(grid, 9)


def _hold(t: np.ndarray, y: np.ndarray, grid: np.ndarray, end: float) -> np.ndarray:
    """``y`` on ``grid``, holding the last sample at or before each time.

    NaN before the first sample and after ``end``.
    """
    order = np.argsort(t, kind="stable")
    t, y = t[order], y[order]
    idx = np.searchsorted(t, grid + 1e-9, side="right") - 1
    out = np.where(idx >= 0, y[np.clip(idx, 0, None)], np.nan)
    out[grid > end + 1e-9] = np.nan
    return out


def coverage_curves(
    dir_or_sweep: str | os.PathLike[str] | Sweep, grid_step: float = 0.5
) -> pd.DataFrame:
    """Per level: mean coverage over time with a 95 % t-band across replications.

    Every ok run's series is put on a common grid ``0, grid_step, ...`` up to
    the largest ``t_max`` (which is always the last point) by holding the
    last sample at or before each grid time. A run that stopped early at full
    coverage (``completed``) is carried forward at its last value up to its
    own ``t_max``: coverage never decreases, so this is its true coverage, not
    an extrapolation (a run whose last sample is at full coverage counts as
    completed even without the ``completed`` column). Any other run has no
    value after its last sample (or ``sim_time``), and none after its
    ``t_max``; ``n`` says how many runs each point uses.

    Args:
        dir_or_sweep: A sweep directory or a :class:`Sweep`.
        grid_step: Spacing of the common time grid (s), > 0.

    Returns:
        ``level``, the factor columns, ``t`` (s), ``n``, ``mean``, ``sd``,
        ``ci_low``, ``ci_high``; coverage as a fraction (0-1), unclipped.

    Raises:
        ValueError: if ``grid_step`` is not > 0, or ``timeseries.csv`` is missing
            or lacks ``run_id``, ``t`` or ``coverage``.
    """
    if not grid_step > 0:
        raise ValueError(f"grid_step = {grid_step!r}; needs a number > 0")
    sweep = _as_sweep(dir_or_sweep)
    ts = sweep.timeseries
    df, levels = _prepared(sweep)
    ok = _ok_runs(df, sweep)
    series = {
        rid: (g["t"].to_numpy(float), g["coverage"].to_numpy(float))
        for rid, g in ts[["run_id", "t", "coverage"]].dropna().groupby("run_id")
    }
    absent = [rid for rid in ok["run_id"] if rid not in series]
    if absent:
        warnings.warn(
            f"{sweep.dir / 'timeseries.csv'}: no samples for {len(absent)} ok run(s) "
            f"(e.g. {absent[0]}); they are left out of the coverage curves",
            stacklevel=2,
        )
    ok = ok[ok["run_id"].isin(series)]
    t_max = pd.to_numeric(ok.get("t_max", pd.Series(np.nan, index=ok.index)), errors="coerce")
    sim_time = pd.to_numeric(ok.get("sim_time", pd.Series(np.nan, index=ok.index)), errors="coerce")
    completed = _as_bool(ok.get("completed", pd.Series(False, index=ok.index)))
    last_t = max((t.max() for t, _ in series.values()), default=0.0)
    t_end = float(np.nanmax(t_max)) if t_max.notna().any() else float(last_t)
    grid = _time_grid(t_end, grid_step)
    factors = list(sweep.factors)
    frames = []
    for lev in levels.to_dict("records"):
        runs = ok[ok["_lid"] == lev["_lid"]]
        rows = []
        for i in runs.index:
            t, y = series[runs.at[i, "run_id"]]
            limit = t_max[i] if not math.isnan(t_max[i]) else math.inf
            if completed[i] or y[np.argmax(t)] >= 1.0:
                end = limit
            else:
                end = min(max(t.max(), sim_time[i] if not math.isnan(sim_time[i]) else 0), limit)
            rows.append(_hold(t, y, grid, end))
        m = np.vstack(rows) if rows else np.full((0, len(grid)), np.nan)
        n, mean, sd, lo, hi = st.column_stats(m, bounded=True)
        frame = pd.DataFrame({"t": grid, "n": n, "mean": mean, "sd": sd})
        frame["ci_low"], frame["ci_high"] = lo, hi
        for f in reversed(factors):
            frame.insert(0, f, [lev[f]] * len(grid))
        frame.insert(0, "level", lev["level"])
        frames.append(frame)
    return pd.concat(frames, ignore_index=True)


def _as_bool(s: pd.Series) -> pd.Series:
    if s.dtype == bool:
        return s
    text = s.astype(str).str.strip().str.lower()
    return text.isin(("true", "1", "1.0", "yes"))


# ----------------------------------------------------------------------------- writing


def metric_label(metric: str) -> str:
    """A readable axis label with units, e.g. ``time to 90 % coverage (s)``."""
    m = re.fullmatch(r"time_to_coverage_(\d+)", metric)
    if m:
        return f"time to {m.group(1)} % coverage (s)"
    unit = "s" if is_time_metric(metric) else UNITS.get(metric)
    name = metric.replace("_", " ")
    return f"{name} ({unit})" if unit else name


_FACTOR_UNITS: dict[str, str] | None = None


def factor_label(factor: str) -> str:
    """The factor's dotted key with its unit from the config reference, when one is known."""
    global _FACTOR_UNITS
    if _FACTOR_UNITS is None:
        _FACTOR_UNITS = {}
        try:
            from ..config import reference

            for key, _default, doc in reference():
                hit = re.search(r"\(([A-Za-z/%^0-9 ]{1,10})\)", doc)
                if hit:
                    _FACTOR_UNITS[key] = hit.group(1).strip()
        except Exception:  # units are a nicety: never fail a report for them
            _FACTOR_UNITS = {}
    unit = _FACTOR_UNITS.get(factor)
    return f"{factor} ({unit})" if unit else factor


def _fmt(x: Any) -> str:
    if x is None or x is pd.NA or (isinstance(x, float) and math.isnan(x)):
        return "n/a"
    x = float(x)
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    if abs(x) >= 1e4:
        return f"{x:,.0f}"
    return f"{x:.4g}"


def _cell(text: Any) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in rows]
    return lines


def _yes_no(flag: Any) -> str:
    return "n/a" if pd.isna(flag) else ("yes" if flag else "no")


def _mean_ci(row: Mapping[str, Any], bounded: bool = False) -> str:
    """``mean ± half-width``; a bounded metric's interval as ``mean [low, high]``."""
    if row["n"] == 0:
        return "n/a"
    if is_time_metric(row["metric"]) and row["censored"] == row["n"]:
        return f"≥ {_fmt(row['mean'])} (all censored, no CI)"
    prefix = "≥ " if is_time_metric(row["metric"]) and row["censored"] else ""
    if row["n"] == 1 or math.isnan(row["ci_high"]):
        return f"{prefix}{_fmt(row['mean'])} (one run, no CI)"
    if bounded or is_time_metric(row["metric"]):
        return f"{prefix}{_fmt(row['mean'])} [{_fmt(row['ci_low'])}, {_fmt(row['ci_high'])}]"
    return f"{prefix}{_fmt(row['mean'])} ± {_fmt((row['ci_high'] - row['ci_low']) / 2)}"


def _share(row: Mapping[str, Any]) -> str:
    if row["n"] == 0:
        return "n/a"
    return (
        f"{row['reached']}/{row['n']} = {_fmt(row['reached_share'])} "
        f"[{_fmt(row['reached_ci_low'])}, {_fmt(row['reached_ci_high'])}]"
    )


def _median(row: Mapping[str, Any]) -> str:
    if row["n"] == 0:
        return "n/a"
    med, lo, hi = row["km_median"], row["km_median_ci_low"], row["km_median_ci_high"]
    if math.isinf(med):
        return "not reached (> t_max)"

    def edge(x: float) -> str:
        return "> t_max" if math.isinf(x) else "n/a" if math.isnan(x) else _fmt(x)

    return f"{_fmt(med)} [{edge(lo)}, {edge(hi)}]"


def _p(x: Any) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    return f"{x:.3g}" if x >= 1e-3 else "< 0.001"


def _censor_note(d: Mapping[str, Any]) -> str:
    """How censoring bounds a paired difference (level minus base)."""
    if not d["censored_pairs"]:
        return ""
    if d["censored_level"] == 0:
        kind = "only base runs censored: the true difference is at most this"
    elif d["censored_base"] == 0:
        kind = "only level runs censored: the true difference is at least this"
    else:
        kind = "runs censored on both sides: the difference is not a bound"
    return f"; {d['censored_pairs']} pair(s) involve runs censored at t_max ({kind})"


def _no_best(metric: str, rows: pd.DataFrame) -> str | None:
    """Why no level may be called best for ``metric`` (None: one may)."""
    if rows["n"].min() < MIN_RUNS_FOR_BEST:
        return f"fewer than {MIN_RUNS_FOR_BEST} values at some level (n = {rows['n'].min()})"
    if rows["n"].nunique() > 1:
        return f"unequal numbers of values per level ({', '.join(map(str, rows['n'].unique()))})"
    if is_time_metric(metric):
        all_censored = rows[rows["censored"] == rows["n"]]
        if len(all_censored) > 1:
            return (
                f"{len(all_censored)} levels are censored in every run (a tie at t_max: "
                "their order is unknown)"
            )
    return None


def _best_line(metric: str, rows: pd.DataFrame, paired: pd.DataFrame, base_label: str) -> str:
    """One plain-English sentence on the best level for ``metric`` and its difference.

    No level is called best on fewer than :data:`MIN_RUNS_FOR_BEST` values,
    on unequal numbers of values, or on a tie (of censored values, or of means).
    """
    rows = rows[rows["n"] > 0]
    if rows.empty:
        return f"`{metric}`: no values (no ok run has a finite value)."
    direction = DIRECTION.get(metric, -1 if is_time_metric(metric) else 0)
    if direction == 0:
        hi = rows.loc[rows["mean"].idxmax()]
        lo = rows.loc[rows["mean"].idxmin()]
        return (
            f"`{metric}` has no preferred direction: highest mean at {hi['level']} "
            f"({_fmt(hi['mean'])}), lowest at {lo['level']} ({_fmt(lo['mean'])})."
        )
    why = _no_best(metric, rows)
    best = rows.loc[rows["mean"].idxmax() if direction > 0 else rows["mean"].idxmin()]
    ties = rows[np.isclose(rows["mean"].to_numpy(float), float(best["mean"]), rtol=0, atol=1e-12)]
    if why is None and len(ties) > 1:
        tied_censored = is_time_metric(metric) and (ties["censored"] > 0).any()
        why = f"{len(ties)} levels tie at {_fmt(best['mean'])}" + (
            " with censored values" if tied_censored else ""
        )
    if why is not None:
        return f"`{metric}`: no level is called best: {why}."
    word = "highest" if direction > 0 else "lowest"
    kind = "restricted mean" if is_time_metric(metric) else "mean"
    head = f"`{metric}`: best ({word}) {kind} at **{best['level']}** ({_fmt(best['mean'])}"
    if is_time_metric(metric) and best["censored"]:
        head += f"; {best['censored']} of {best['n']} runs censored at t_max"
    head += ")"
    if best["level"] == base_label:
        return f"{head}, which is the base level."
    d = paired[(paired["metric"] == metric) & (paired["level"] == best["level"])]
    if d.empty or pd.isna(d["ci_excludes_zero"].iloc[0]):
        return f"{head}; too few matched pairs for a CI against the base."
    d = d.iloc[0]
    verdict = "excludes zero" if d["ci_excludes_zero"] else "does not exclude zero"
    return (
        f"{head}; its paired difference from the base is {_fmt(d['mean_diff'])} "
        f"[{_fmt(d['ci_low'])}, {_fmt(d['ci_high'])}] over {d['n_pairs']} pairs, and the "
        f"95 % CI {verdict}{_censor_note(d)}."
    )


def _markdown(
    sweep: Sweep,
    summary: pd.DataFrame,
    paired: pd.DataFrame,
    base_label: str,
    figures: Sequence[Path],
    notes: Sequence[str],
) -> str:
    runs = sweep.runs
    ok_mask = runs["status"].str.lower().eq("ok")
    n_err = int((~ok_mask).sum())
    out = [f"# Sweep report: `{sweep.dir.name}`", ""]
    out += [
        f"Design **{sweep.design}** with {len(sweep.factors)} factor(s) and "
        f"{sweep.replications} replication(s) per level (paired: the same replication uses "
        f"the same seed at every level). Runs: {len(runs)} ({len(runs) - n_err} ok, "
        f"{n_err} errored).",
        "",
        "## Factors",
        "",
    ]
    out += _table(
        ["factor", "levels", "base"],
        [
            (f"`{f}`", ", ".join(_show(v) for v in levels), _show(sweep.base[f]))
            for f, levels in sweep.factors.items()
        ],
    )
    out += ["", f"Base level: **{base_label}**.", "", "## Conventions", ""]
    out += [
        "- Intervals are 95 % Student-t intervals across replications "
        "(mean ± t · sd / √n); tables show mean ± half-width. Metrics bounded to [0, 1] "
        "(coverage, shares) get a logit interval that stays inside [0, 1], shown as "
        "mean [low, high]; intervals of times are cut to [0, t_max], shown the same way. "
        "Coverage is a fraction of the area (0-1) in every table and figure.",
        "- Errored runs are excluded from all statistics and counted in *errors*.",
        "- Time-to-coverage metrics are right-censored: a run that never reached the "
        "coverage level is counted at its t_max, so their mean is the **mean restricted to "
        "t_max**, E[min(T, t_max)]; **≥** marks a level with censored runs (the unrestricted "
        "mean is at least this). A level censored in every run has no interval.",
        "- For time metrics, *reached* is the share of runs that reached the level (Wilson "
        "95 % interval); *KM median* is the Kaplan-Meier median time with its 95 % interval "
        "(log-log band; *> t_max*: not reached within the runs; *n/a*: too few runs for "
        "that limit); *log-rank p* tests the "
        "level's times against the base level's (censoring included).",
        f"- No level is called best on fewer than {MIN_RUNS_FOR_BEST} values, on unequal "
        "numbers of values per level, or on a tie (such as levels censored in every run).",
        "- Other metrics: an ok run without a finite value is left out of that metric.",
        "- Coverage curves: a run that stopped early at full coverage is carried forward at "
        "its last value (coverage never decreases).",
        *(f"- {n}" for n in notes),
        "",
        "## Metrics",
    ]
    for metric, rows in summary.groupby("metric", sort=False):
        time = is_time_metric(metric)
        bounded = is_bounded(metric)
        if time:
            header = ["level", "n", "restricted mean [95 % CI]", "reached [95 % CI]"]
            header += ["KM median [95 % CI]", "log-rank p vs base", "errors"]
        else:
            header = ["level", "n", "mean [95 % CI]" if bounded else "mean ± 95 % CI", "errors"]
        body = []
        for r in rows.to_dict("records"):
            if time:
                body.append(
                    [
                        r["level"],
                        r["n"],
                        _mean_ci(r),
                        _share(r),
                        _median(r),
                        _p(r["logrank_p"]),
                        r["errors"],
                    ]
                )
            else:
                body.append([r["level"], r["n"], _mean_ci(r, bounded), r["errors"]])
        out += ["", f"### `{metric}`: {metric_label(metric)}", ""]
        out += _table(header, body)
    out += ["", f"## Paired differences vs the base ({base_label})", ""]
    out += [
        "Level minus base, per replication (matched on `replication`), then the mean "
        "and 95 % t-interval of the differences; base and level means are over the matched "
        "pairs. *censored* counts pairs where either run is censored at t_max.",
    ]
    for metric, rows in paired.groupby("metric", sort=False):
        out += ["", f"### `{metric}`", ""]
        body = [
            [
                r["level"],
                r["n_pairs"],
                _fmt(r["base_mean"]),
                _fmt(r["level_mean"]),
                _fmt(r["mean_diff"]),
                "all censored, no CI"
                if r["n_pairs"] and r["censored_base"] == r["censored_level"] == r["n_pairs"]
                else f"[{_fmt(r['ci_low'])}, {_fmt(r['ci_high'])}]",
                _yes_no(r["ci_excludes_zero"]),
                r["censored_pairs"],
            ]
            for r in rows.to_dict("records")
        ]
        header = ["level", "pairs", "base mean", "level mean", "difference", "95 % CI"]
        out += _table([*header, "excludes 0", "censored"], body)
    out += ["", "## Findings", ""]
    out += [
        "- " + _best_line(metric, rows, paired, base_label)
        for metric, rows in summary.groupby("metric", sort=False)
    ]
    errored = runs[~ok_mask]
    out += ["", "## Errored runs", ""]
    if errored.empty:
        out.append("None.")
    else:
        cols = [c for c in ("run_id", "level", "replication", "seed", "error") if c in runs]
        out += _table(cols, errored[cols].astype(str).itertuples(index=False))
    if figures:
        out += ["", "## Figures", ""]
        out += [f"- [{p.name}](plots/{p.name})" for p in figures]
    return "\n".join(out) + "\n"


def _factor_lines(
    sweep: Sweep, rows: pd.DataFrame, factor: str
) -> tuple[list[dict[str, Any]], str, list[Any]]:
    """Series for ``<metric>_vs_<factor>``: (lines, note on held factors, x levels).

    Grid designs with more factors draw one line per level of the next factor,
    and hold any others at base; ofat designs draw the line through the base
    (other factors at base).
    """
    factors = list(sweep.factors)
    others = [f for f in factors if f != factor]
    by = others[0] if sweep.design == "grid" and others else None
    held = [f for f in others if f != by]
    keep = np.ones(len(rows), dtype=bool)
    for f in held:
        keep &= _equal(rows[f].map(_key), _key(sweep.base[f]))
    rows = rows[keep]
    x_levels = _levels_in_order(sweep, factor, rows[factor])
    pos = {_key(v): i for i, v in enumerate(x_levels)}
    series_levels = [None] if by is None else _levels_in_order(sweep, by, rows[by])
    lines = []
    for s in series_levels:
        part = rows if by is None else rows[_equal(rows[by].map(_key), _key(s))]
        part = part.assign(_x=[pos[_key(v)] for v in part[factor]]).sort_values("_x")
        censored = part["censored"].fillna(0).astype(int) > 0
        lines.append(
            {
                "label": None if by is None else f"{by}={_show(s)}",
                "x": part["_x"].to_list(),
                "mean": part["mean"].to_numpy(float),
                "ci_low": part["ci_low"].to_numpy(float),
                "ci_high": part["ci_high"].to_numpy(float),
                "censored": censored.to_numpy(),
            }
        )
    note = ", ".join(f"{f}={_show(sweep.base[f])}" for f in held)
    return lines, (f"other factors at base: {note}" if note else ""), x_levels


def _levels_in_order(sweep: Sweep, factor: str, values: Iterable[Any]) -> list[Any]:
    """The distinct ``values`` of ``factor``: the experiment's levels first, in its order."""
    present = {_key(v): v for v in values}
    out = [v for v in sweep.factors[factor] if _key(v) in present]
    known = {_key(v) for v in out}
    return out + [v for k, v in present.items() if k not in known]


def _bounds(sweep: Sweep, metric: str) -> tuple[float | None, float | None]:
    """The feasible range of a metric, for clipping intervals in figures."""
    if is_bounded(metric):
        return 0.0, 1.0
    if is_time_metric(metric):
        t_max = pd.to_numeric(sweep.runs.get("t_max"), errors="coerce")
        top = float(t_max.max()) if t_max is not None and t_max.notna().any() else None
        return 0.0, top
    if DIRECTION.get(metric) is not None or metric in UNITS:
        return 0.0, None  # counts, distances, ages: never negative
    return None, None


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", name)


def write_report(dir: str | os.PathLike[str]) -> list[Path]:
    """Write the sweep's report files, each atomically.

    Writes ``summary.csv`` (:func:`summarise`), ``paired.csv``
    (:func:`paired_differences`), ``summary.md`` (readable report) and, in
    ``plots/``, ``coverage_over_time.png`` (skipped with a warning and a note
    if there is no ``timeseries.csv``) and ``<metric>_vs_<factor>.png`` for
    every reported metric and factor.

    Args:
        dir: The sweep directory.

    Returns:
        The paths written, in that order.
    """
    from ..viz import sweep_plots as plots

    sweep = load(dir)
    summary = summarise(sweep)
    paired = paired_differences(sweep)
    _, levels = _prepared(sweep)
    base_label = levels.loc[_base_lid(sweep, levels), "level"]
    written: list[Path] = []
    figures: list[Path] = []
    notes: list[str] = []
    plot_dir = sweep.dir / "plots"

    if (sweep.dir / "timeseries.csv").is_file():
        curves = coverage_curves(sweep)
        fig = plots.coverage_figure(curves, list(levels["level"]))
        figures.append(plot_dir / "coverage_over_time.png")
        atomic_write(figures[-1], lambda f: plots.save_png(fig, f), binary=True)
    else:
        warnings.warn(
            f"{sweep.dir / 'timeseries.csv'}: not found; no coverage_over_time.png",
            stacklevel=2,
        )
        notes.append("No timeseries.csv: the coverage-over-time figure is missing.")
    for metric, rows in summary.groupby("metric", sort=False):
        for factor in sweep.factors:
            lines, note, x_levels = _factor_lines(sweep, rows, factor)
            fig = plots.metric_figure(
                lines,
                x_levels=x_levels,
                xlabel=factor_label(factor),
                ylabel=metric_label(metric),
                note=note,
                censorable=is_time_metric(metric),
                bounds=_bounds(sweep, metric),
            )
            figures.append(plot_dir / f"{_safe(metric)}_vs_{_safe(factor)}.png")
            atomic_write(figures[-1], lambda f, fig=fig: plots.save_png(fig, f), binary=True)

    text = _markdown(sweep, summary, paired, base_label, figures, notes)
    for name, frame in (("summary.csv", summary), ("paired.csv", paired)):
        path = sweep.dir / name
        atomic_write(path, lambda f, frame=frame: frame.to_csv(f, index=False))
        written.append(path)
    path = sweep.dir / "summary.md"
    atomic_write(path, lambda f: f.write(text))
    written.append(path)
    return written + figures


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m des_swarm.study.report DIR``: write the report and list the files."""
    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) != 1:
        sys.stderr.write("usage: python -m des_swarm.study.report SWEEP_DIR\n")
        return 2
    try:
        paths = write_report(args[0])
    except ValueError as e:
        sys.stderr.write(f"des_swarm.study.report: error: {e}\n")
        return 2
    sys.stdout.write("".join(f"{p}\n" for p in paths))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
