"""Tuning the recalculation criteria for a given radio, with held-out evaluation.

A tuning file is TOML::

    scenario = "paper.toml"         # relative to this file; omitted: the built-in paper scenario
    objective = "time_to_coverage_99"   # or "coverage_auc", "distance_travelled"
    sampler = "tpe"                 # "grid" (every combination) or "tpe" (Optuna)
    budget = 12                     # trials per radio profile (tpe), besides the defaults
    replications = 4                # search seeds: seed .. seed + replications - 1
    seed = 0
    holdout_replications = 10       # held-out seeds: holdout_seed .. (never seen by the search)
    holdout_seed = 1000
    [set]
    "sim.t_max" = 200.0
    [[profiles]]                    # one search per radio profile
    label = "ideal"
    [[profiles]]
    label = "lossy"
    "radio.loss" = 0.5
    [space]                         # a list: categorical; a table: a range
    "recalc.crossed" = [true, false]
    "recalc.in_range_factor" = { low = 0.5, high = 1.5 }
    "recalc.period" = { low = 0, high = 20, step = 5 }

The objective is the mean over the search seeds; a run that never reaches
99 % coverage counts at ``t_max`` and is flagged (``censored``).
``coverage_auc`` is the mean coverage over [0, t_max] (a run that finished
early holds its final coverage), maximised; the others are minimised.

Every evaluation is a set of runs through the sweep machinery
(:mod:`des_swarm.study.sweep`): parallel, on a process pool or Dask, and cached by
run id in ``DIR/runs``. The TPE sampler is seeded and told its results in
a fixed order, so a resumed tuning replays the finished trials from the
cache and continues where it stopped.

Held-out evaluation: the best configuration of each profile and the
defaults are run on ``holdout_replications`` seeds the search never saw;
the report gives their paired difference, with Holm-adjusted intervals and
p-values over the profiles compared (it says how many), and marks with
**≥** a held-out mean that includes runs censored at t_max.
"""

from __future__ import annotations

import itertools
import math
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib as mpl
import numpy as np
import pandas as pd
import tomli_w

from .. import catalog
from .. import config as cfgmod
from ..config import Config, ConfigError
from ..provenance import MODEL_VERSION, provenance
from ..results.output import atomic_write
from . import experiment
from . import stats as st
from .experiment import RunSpec, run_id
from .sweep import SWEEP_DEFAULTS, Store, check_scheduler, claim, execute_all

OBJECTIVES = {  # name -> direction
    "time_to_coverage_99": "minimize",
    "time_to_coverage_100": "minimize",
    "time_to_coverage_95": "minimize",
    "coverage_auc": "maximize",
    "distance_travelled": "minimize",
}
MAX_COUNT = 10_000
"""Most trials, seeds or grid points a tuning file may ask for."""
KEYS = (
    "scenario",
    "objective",
    "sampler",
    "budget",
    "replications",
    "seed",
    "holdout_replications",
    "holdout_seed",
    "set",
    "profiles",
    "space",
    "name",
    "provenance",
)


@dataclass(frozen=True)
class Param:
    """One dimension of the search space."""

    key: str
    choices: tuple[Any, ...] | None = None  # categorical
    low: float | None = None
    high: float | None = None
    step: float | None = None

    def grid(self) -> list[Any]:
        """The values a grid search tries."""
        if self.choices is not None:
            return list(self.choices)
        if self.step is None:
            raise ConfigError(
                f"space.{self.key}: a grid search needs a list or a range with a step"
            )
        n = int(round((self.high - self.low) / self.step))
        return [self.low + k * self.step for k in range(n + 1)]

    def suggest(self, trial) -> Any:
        """Ask an Optuna trial for a value."""
        if self.choices is not None:
            return trial.suggest_categorical(self.key, list(self.choices))
        return trial.suggest_float(self.key, self.low, self.high, step=self.step)


@dataclass(frozen=True)
class Tuning:
    """A validated tuning definition."""

    name: str
    scenario: Path | None
    objective: str
    sampler: str
    budget: int
    replications: int
    seed: int
    holdout_replications: int
    holdout_seed: int
    fixed: dict[str, Any]
    profiles: list[tuple[str, dict[str, Any]]]
    space: list[Param]

    def to_dict(self) -> dict[str, Any]:
        """The resolved tuning, as written to ``tuning.toml``, with the provenance of its code."""
        d: dict[str, Any] = {
            "name": self.name,
            "objective": self.objective,
            "sampler": self.sampler,
            "budget": self.budget,
            "replications": self.replications,
            "seed": self.seed,
            "holdout_replications": self.holdout_replications,
            "holdout_seed": self.holdout_seed,
            "set": dict(self.fixed),
            "profiles": [{"label": label, **prof} for label, prof in self.profiles],
            "space": {
                p.key: list(p.choices)
                if p.choices is not None
                else {"low": p.low, "high": p.high, **({} if p.step is None else {"step": p.step})}
                for p in self.space
            },
            "provenance": {k: v for k, v in provenance().items() if v is not None},
        }
        if self.scenario is not None:
            d["scenario"] = str(self.scenario)
        return d

    def base(self, profile: dict[str, Any]) -> Config:
        """The scenario with the fixed settings and a radio profile applied."""
        return cfgmod.load(self.scenario, {**SWEEP_DEFAULTS, **self.fixed, **profile})

    def specs(self, profile: dict[str, Any], params: dict[str, Any], seeds: range) -> list[RunSpec]:
        """The runs that evaluate ``params`` under ``profile`` on ``seeds``."""
        cfg = self.base(profile).replace(params) if params else self.base(profile)
        label = ", ".join(f"{k}={v}" for k, v in params.items()) or "defaults"
        out = []
        for k, seed in enumerate(seeds):
            c = cfg.replace({"sim.seed": seed})
            out.append(RunSpec(run_id(c), label, dict(params), k, seed, c))
        return out


def load(
    path: str | Path, overrides: dict[str, Any] | None = None, replications: int | None = None
) -> Tuning:
    """Read and validate a tuning file (every profile and the space's corners are built once).

    Args:
        path: The file, or the name of a shipped tuning (``tune_recalculation``).
        overrides: Dotted keys added to ``[set]`` before validation (``--set``);
            a key of the search space is refused.
        replications: Replaces the search ``replications`` (``--replications``).
    """
    path = catalog.resolve(path, "tuning")
    data = cfgmod.read_toml(path, "tuning")
    if overrides:
        space = data.get("space", {})
        clash = [k for k in overrides if k in space]
        if clash:
            raise ConfigError(
                f"--set {clash[0]}: the search space varies '{clash[0]}'; allowed: keys "
                "that are not in [space]"
            )
        data["set"] = {**experiment.flatten_keys(data.get("set", {})), **overrides}
    if replications is not None:
        data["replications"] = replications
    unknown = [k for k in data if k not in KEYS]
    if unknown:
        raise ConfigError(f"unknown tuning key '{unknown[0]}'; allowed: {', '.join(KEYS)}")
    scenario = data.get("scenario")
    if scenario is not None:
        if not isinstance(scenario, str):
            raise ConfigError(f"scenario = {scenario!r} must be a path string")
        scenario = (path.parent / scenario).resolve()
        if not scenario.is_file():
            raise ConfigError(f"scenario = '{data['scenario']}': no such file {scenario}")
    objective = data.get("objective", "time_to_coverage_99")
    if not isinstance(objective, str) or objective not in OBJECTIVES:
        raise ConfigError(f"objective = {objective!r}; allowed: {', '.join(OBJECTIVES)}")
    sampler = data.get("sampler", "tpe")
    if not isinstance(sampler, str) or sampler not in ("grid", "tpe"):
        raise ConfigError(f"sampler = {sampler!r}; allowed: 'grid' or 'tpe'")
    ints = {}
    for key, default, low in (
        ("budget", 12, 1),
        ("replications", 4, 1),
        ("seed", 0, 0),
        ("holdout_replications", 10, 2),
        ("holdout_seed", 1000, 0),
    ):
        v = data.get(key, default)
        high = 2**62 if key.endswith("seed") else MAX_COUNT
        if isinstance(v, bool) or not isinstance(v, int) or not low <= v <= high:
            raise ConfigError(
                f"{key} = {v!r} is not allowed; allowed: an integer in [{low}, {high}]"
            )
        ints[key] = v
    search = range(ints["seed"], ints["seed"] + ints["replications"])
    held = range(ints["holdout_seed"], ints["holdout_seed"] + ints["holdout_replications"])
    if search.start < held.stop and held.start < search.stop:
        raise ConfigError("holdout_seed: the held-out seeds overlap the search seeds")
    fixed = data.get("set", {})
    if not isinstance(fixed, dict):
        raise ConfigError(f"[set] must be a table, got {fixed!r}")
    profiles = []
    raw_profiles = data.get("profiles", [{"label": "default radio"}])
    if not isinstance(raw_profiles, list) or not raw_profiles:
        raise ConfigError(f"profiles = {raw_profiles!r}: allowed: [[profiles]] tables")
    for i, prof in enumerate(raw_profiles):
        if not isinstance(prof, dict) or not isinstance(prof.get("label"), str):
            raise ConfigError(f"profiles[{i}] needs a string 'label'")
        profiles.append((prof["label"], {k: v for k, v in prof.items() if k != "label"}))
    if len({label for label, _ in profiles}) != len(profiles):
        raise ConfigError("profiles: a label is repeated; allowed: one label per profile")
    raw_space = data.get("space", {})
    if not isinstance(raw_space, dict):
        raise ConfigError(f"[space] must be a table, got {raw_space!r}")
    space = [_param(k, v) for k, v in raw_space.items()]
    if not space:
        raise ConfigError("[space] is empty; allowed: dotted keys with a list or {low, high}")
    if sampler == "grid":
        points = math.prod(len(p.grid()) for p in space)
        if points > MAX_COUNT:
            raise ConfigError(
                f"[space]: a grid search of {points:,} points; allowed: at most {MAX_COUNT:,}"
            )
    t = Tuning(
        str(data.get("name", path.stem)),
        scenario,
        objective,
        sampler,
        ints["budget"],
        ints["replications"],
        ints["seed"],
        ints["holdout_replications"],
        ints["holdout_seed"],
        fixed,
        profiles,
        space,
    )
    for label, prof in profiles:  # every profile, and every corner of the space, must build
        try:
            base = t.base(prof)
        except ConfigError as exc:
            raise ConfigError(f"profile {label!r}: {exc}") from None
        for p in space:
            for value in p.choices or (p.low, p.high):
                base.replace({p.key: value})
    return t


def _param(key: str, value: Any) -> Param:
    if isinstance(value, list):
        if not value:
            raise ConfigError(f"space.{key} = []: allowed: a non-empty list or {{low, high}}")
        return Param(key, choices=tuple(value))
    if isinstance(value, dict):
        extra = set(value) - {"low", "high", "step"}
        if extra or "low" not in value or "high" not in value:
            raise ConfigError(
                f"space.{key} = {value!r}: allowed: {{low, high}} and an optional step"
            )
        low, high, step = value["low"], value["high"], value.get("step")
        if not (_number(low) and _number(high) and low < high):
            raise ConfigError(
                f"space.{key}: low = {low!r} must be a finite number below high = {high!r}"
            )
        if step is not None and not (_number(step) and 0 < step <= (high - low) * (1 + 1e-9)):
            raise ConfigError(
                f"space.{key}.step = {step!r} is out of range; allowed: a number in "
                f"(0, high - low = {high - low:g}]"
            )
        if step is not None and (high - low) / step > MAX_COUNT:
            raise ConfigError(
                f"space.{key}.step = {step!r} gives {(high - low) / step:.3g} values; allowed: "
                f"at most {MAX_COUNT:,}"
            )
        return Param(
            key, low=float(low), high=float(high), step=None if step is None else float(step)
        )
    raise ConfigError(f"space.{key} = {value!r}: allowed: a list of values or {{low, high}}")


def _number(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)


# -- evaluation -----------------------------------------------------------------------------


def run_value(record: dict[str, Any], objective: str, t_max: float) -> tuple[float, bool]:
    """(value, censored) of one finished run for the objective."""
    s = record["summary"]
    if objective == "coverage_auc":
        return float(record["auc"]), False
    if objective.startswith("time_to_"):
        times, censored = st.censor([s[objective]], [t_max])
        return float(times[0]), bool(censored[0])
    return float(s[objective]), False


def coverage_auc(timeseries: list[dict[str, Any]], t_max: float) -> float:
    """Mean coverage over [0, t_max]; after an early stop the final coverage holds."""
    t = np.array([r["t"] for r in timeseries] + [t_max])
    c = np.array([r["coverage"] for r in timeseries] + [timeseries[-1]["coverage"]])
    return float(np.trapezoid(c, t) / t_max)


class Evaluator:
    """Runs (or reads from the cache) the runs of many (profile, params, seeds) at once."""

    def __init__(
        self,
        tuning: Tuning,
        out: Path,
        workers: int,
        scheduler: str | None,
        dask_local: bool,
        allow_mixed_versions: bool = False,
    ):
        self.tuning = tuning
        self.store = Store(out)
        self.workers, self.scheduler, self.dask_local = workers, scheduler, dask_local
        self.allow_mixed_versions = allow_mixed_versions
        self.comparisons = 0

    def values(self, jobs: list[tuple[dict, dict, range]]) -> list[list[tuple[float, bool, int]]]:
        """For each job (profile, params, seeds): [(value, censored, seed)] per seed."""
        specs = [self.tuning.specs(prof, params, seeds) for prof, params, seeds in jobs]
        others = self.store.other_versions(
            [s for group in specs for s in group], reuse=self.allow_mixed_versions
        )
        if others and not self.allow_mixed_versions:
            shown = ", ".join(f"{n} of model version {v}" for v, n in sorted(others.items()))
            warnings.warn(
                f"{self.store.out}: {shown} not reused (model version now {MODEL_VERSION}); "
                "--allow-mixed-versions reuses them",
                stacklevel=2,
            )
        todo = {s.run_id: s for group in specs for s in group if not self.store.done(s.run_id)}
        for spec, record in execute_all(
            list(todo.values()), self.workers, self.scheduler, self.dask_local
        ):
            if record["status"] == "ok":
                record["auc"] = coverage_auc(record["timeseries"], spec.config.sim.t_max)
            self.store.write(spec, record, spec.config.sim.t_max)
        out = []
        for group in specs:
            vals = []
            for spec in group:
                rec = self.store.record(spec.run_id)
                if rec is None or rec["status"] != "ok":
                    raise RuntimeError(f"run {spec.run_id} failed: {rec and rec.get('error')}")
                v, cens = run_value(rec, self.tuning.objective, spec.config.sim.t_max)
                vals.append((v, cens, spec.seed))
            out.append(vals)
        return out


def tune(
    tuning: Tuning,
    out: str | Path,
    workers: int = 2,
    scheduler: str | None = None,
    dask_local: bool = False,
    progress: bool = True,
    allow_mixed_versions: bool = False,
) -> pd.DataFrame:
    """Search every profile, evaluate the best on held-out seeds, write the report; trials table.

    Writes ``tuning.toml`` first: the resolved tuning (``[set]`` with any
    ``--set`` keys, the replications used) and the driver's ``[provenance]``.
    """
    out = Path(out)
    claim(out, tuning.to_dict(), "tuning.toml", "tuning", may_change=("name", "provenance"))
    if scheduler is not None:
        check_scheduler(scheduler)
    out.mkdir(parents=True, exist_ok=True)
    text = tomli_w.dumps(tuning.to_dict())
    atomic_write(out / "tuning.toml", lambda f: f.write(text))
    ev = Evaluator(tuning, out, workers, scheduler, dask_local, allow_mixed_versions)
    search = range(tuning.seed, tuning.seed + tuning.replications)
    trials: list[dict[str, Any]] = []
    for label, profile in tuning.profiles:
        trials += _search(tuning, ev, label, profile, search, progress)
    frame = pd.DataFrame(trials)
    atomic_write(out / "trials.csv", lambda f: frame.to_csv(f, index=False))
    held = _holdout(tuning, ev, frame)
    atomic_write(out / "holdout.csv", lambda f: held.to_csv(f, index=False))
    write_tuning_report(tuning, out, frame, held)
    return frame


def _row(label, number, params, vals, tuning) -> dict[str, Any]:
    v = [x[0] for x in vals]
    return {
        "profile": label,
        "trial": number,
        "objective": float(np.mean(v)),
        "sd": float(np.std(v, ddof=1)) if len(v) > 1 else math.nan,
        "censored": int(sum(x[1] for x in vals)),
        "n": len(v),
        **{p.key: params.get(p.key, "default") for p in tuning.space},
    }


def _search(tuning, ev, label, profile, seeds, progress) -> list[dict[str, Any]]:
    rows = [_row(label, "defaults", {}, ev.values([(profile, {}, seeds)])[0], tuning)]
    if tuning.sampler == "grid":
        points = [
            dict(zip([p.key for p in tuning.space], combo, strict=True))
            for combo in itertools.product(*(p.grid() for p in tuning.space))
        ]
        for k, (params, vals) in enumerate(
            zip(points, ev.values([(profile, pt, seeds) for pt in points]), strict=True)
        ):
            rows.append(_row(label, k, params, vals, tuning))
        return rows
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    sampler = optuna.samplers.TPESampler(seed=tuning.seed, n_startup_trials=min(6, tuning.budget))
    study = optuna.create_study(direction=OBJECTIVES[tuning.objective], sampler=sampler)
    done = 0
    batch = max(1, ev.workers)
    while done < tuning.budget:
        asked = [study.ask() for _ in range(min(batch, tuning.budget - done))]
        points = [{p.key: p.suggest(t) for p in tuning.space} for t in asked]
        results = ev.values([(profile, pt, seeds) for pt in points])
        for trial, params, vals in zip(asked, points, results, strict=True):
            row = _row(label, trial.number, params, vals, tuning)
            study.tell(trial, row["objective"])
            rows.append(row)
        done += len(asked)
        if progress:
            best = min if OBJECTIVES[tuning.objective] == "minimize" else max
            sys.stderr.write(
                f"  {label}: {done}/{tuning.budget} trials, best {tuning.objective} "
                f"{best(r['objective'] for r in rows):.2f} (defaults {rows[0]['objective']:.2f})\n"
            )
    return rows


def best_params(tuning: Tuning, frame: pd.DataFrame, label: str) -> dict[str, Any]:
    """The best trial's settings for a profile (the defaults if nothing beat them)."""
    rows = frame[frame.profile == label]
    ascending = OBJECTIVES[tuning.objective] == "minimize"
    best = rows.sort_values(["objective", "censored"], ascending=[ascending, True]).iloc[0]
    if best.trial == "defaults":
        return {}
    return {p.key: _plain(best[p.key]) for p in tuning.space}


def _short(v: Any) -> str:
    return f"{v:.3g}" if isinstance(v, float) else str(v)


def _plain(x: Any) -> Any:
    return x.item() if hasattr(x, "item") else x


def _holdout(tuning: Tuning, ev: Evaluator, frame: pd.DataFrame) -> pd.DataFrame:
    """Best vs defaults on the held-out seeds, paired by seed; Holm over the profiles.

    One comparison per profile whose search found settings other than the
    defaults. Each gets a paired t-test and its Holm-adjusted p-value, and its
    interval is drawn at the confidence level Holm tests it at (the smallest
    p-value at 1 - 0.05 / m, the next at 1 - 0.05 / (m - 1), ...), so an
    interval that excludes 0 agrees with Holm's decision up to where the
    step-down stops (``holm_significant``).
    """
    seeds = range(tuning.holdout_seed, tuning.holdout_seed + tuning.holdout_replications)
    rows, diffs = [], []
    for label, profile in tuning.profiles:
        best = best_params(tuning, frame, label)
        base_vals, best_vals = ev.values([(profile, {}, seeds), (profile, best, seeds)])
        diff = [b[0] - a[0] for a, b in zip(base_vals, best_vals, strict=True)]
        diffs.append(diff if best else None)
        rows.append(
            {
                "profile": label,
                "best": "defaults"
                if not best
                else ", ".join(f"{k.removeprefix('recalc.')}={_short(v)}" for k, v in best.items()),
                "n": len(diff),
                "defaults_mean": float(np.mean([a[0] for a in base_vals])),
                "best_mean": float(np.mean([b[0] for b in best_vals])),
                "censored_defaults": sum(a[1] for a in base_vals),
                "censored_best": sum(b[1] for b in best_vals),
            }
        )
    compared = [i for i, d in enumerate(diffs) if d is not None]
    p = [st.paired_t_p(diffs[i]) for i in compared]
    holm = st.holm(p)
    for row, d in zip(rows, diffs, strict=True):
        _, mean, _, lo95, hi95 = st.t_interval(d if d is not None else [0.0] * row["n"])
        row |= {"difference": mean, "ci_low": lo95, "ci_high": hi95}
        row |= dict.fromkeys(("p", "p_holm", "holm_level", "holm_ci_low", "holm_ci_high"), math.nan)
        row["holm_significant"] = False
        row["comparisons"] = len(compared)
    for k, i in enumerate(compared):
        level = float(holm["confidence"][k])
        _, _, _, lo, hi = st.t_interval(diffs[i], confidence=level)
        rows[i] |= {
            "p": p[k],
            "p_holm": float(holm["adjusted"][k]),
            "holm_level": level,
            "holm_ci_low": lo,
            "holm_ci_high": hi,
            "holm_significant": bool(holm["reject"][k]),
        }
    return pd.DataFrame(rows)


# -- report -------------------------------------------------------------------------------------


def _ge(censored: int) -> str:
    """``≥ `` before a mean that includes runs censored at t_max."""
    return "≥ " if censored else ""


def write_tuning_report(tuning: Tuning, out: Path, frame: pd.DataFrame, held: pd.DataFrame) -> None:
    """best.toml, summary.md and the sensitivity plots."""
    best = {label: best_params(tuning, frame, label) for label, _ in tuning.profiles}
    text = (
        "# Best recalculation settings per radio profile, as --set-ready keys.\n"
        + tomli_w.dumps({label: {"set": params} for label, params in best.items()})
    )
    atomic_write(out / "best.toml", lambda f: f.write(text))
    paths = _sensitivity_plots(tuning, out, frame)
    lines = [
        f"# Tuning: {tuning.name}",
        "",
        f"Objective: `{tuning.objective}` ({OBJECTIVES[tuning.objective]}), mean over "
        f"{tuning.replications} search seeds (from {tuning.seed}); "
        f"runs that never get there count at t_max and are flagged. Sampler: {tuning.sampler}, "
        f"budget {tuning.budget} trials per profile. Held out: {tuning.holdout_replications} seeds "
        f"from {tuning.holdout_seed}.",
        "",
        "## Held-out comparison: best vs the paper's defaults (paired by seed)",
        "",
        f"{int(held['comparisons'].iloc[0]) if len(held) else 0} comparison(s): one per "
        "profile whose search found settings other than the defaults. Intervals are "
        "Holm-adjusted: the comparison with the k-th smallest paired-t p-value of m gets a "
        "1 - 0.05 / (m - k + 1) interval (the level Holm tests it at); *p (Holm)* is the "
        "Holm-adjusted p-value. **≥** marks a mean with runs censored at t_max (the mean "
        "restricted to t_max; the true mean is at least this).",
        "",
        "| profile | best settings | defaults | best | difference [Holm CI] | p (Holm) "
        "| censored d/b |",
        "|---|---|---|---|---|---|---|",
    ]
    for _, r in held.iterrows():
        if r.best == "defaults":
            diff, p = "—", "—"
        else:
            diff = (
                f"{r.difference:+.2f} [{r.holm_ci_low:+.2f}, {r.holm_ci_high:+.2f}] "
                f"({100 * r.holm_level:.1f} %)"
            )
            p = "n/a" if math.isnan(r.p_holm) else f"{r.p_holm:.3g}"
        lines.append(
            f"| {r.profile} | {r.best} | {_ge(r.censored_defaults)}{r.defaults_mean:.2f} | "
            f"{_ge(r.censored_best)}{r.best_mean:.2f} | {diff} | {p} | "
            f"{r.censored_defaults}/{r.censored_best} |"
        )
    lines += ["", "## What the held-out runs say", ""]
    for _, r in held.iterrows():
        minimize = OBJECTIVES[tuning.objective] == "minimize"
        lower = r.holm_significant and r.difference < 0
        higher = r.holm_significant and r.difference > 0
        better, worse = (lower, higher) if minimize else (higher, lower)
        if r.best == "defaults":
            verdict = "no trial beat the defaults on the search seeds: the defaults stand."
        elif better:
            verdict = "the tuned settings are better on unseen seeds (Holm-adjusted)."
        elif worse:
            verdict = "the tuned settings are worse on unseen seeds: the search overfitted."
        else:
            verdict = (
                "no significant difference on unseen seeds after the Holm adjustment: "
                "a null result."
            )
        lines.append(f"- **{r.profile}**: {verdict}")
    lines += ["", "## Sensitivity (search trials)", ""]
    for p in tuning.space:
        for label, _ in tuning.profiles:
            rows = frame[(frame.profile == label) & (frame.trial != "defaults")]
            if len(rows) > 2 and rows[p.key].nunique() > 1:
                x = pd.to_numeric(rows[p.key].astype(float), errors="coerce")
                rho = x.corr(rows.objective, method="spearman")
                lines.append(f"- {label}, `{p.key}`: Spearman rho with the objective {rho:+.2f}")
    lines += ["", "Plots: " + ", ".join(f"`plots/{p.name}`" for p in paths), ""]
    lines += ["Every evaluated configuration: `trials.csv`; held-out runs: `holdout.csv`.", ""]
    atomic_write(out / "summary.md", lambda f: f.write("\n".join(lines)))


def _sensitivity_plots(tuning: Tuning, out: Path, frame: pd.DataFrame) -> list[Path]:
    from ..viz.style import GRID_STYLE, new_figure, save_png

    paths = []
    (out / "plots").mkdir(exist_ok=True)
    unit = " (s)" if tuning.objective.startswith("time_") else ""
    for label, _ in tuning.profiles:
        rows = frame[frame.profile == label]
        trials = rows[rows.trial != "defaults"]
        default = rows[rows.trial == "defaults"].objective.iloc[0]
        n = len(tuning.space)
        with mpl.rc_context(GRID_STYLE):
            fig = new_figure(3.0 * n, 3.2, dpi=100, layout="constrained")
            axes = fig.subplots(1, n, squeeze=False, sharey=True)
            for ax, p in zip(axes[0], tuning.space, strict=True):
                x = trials[p.key].astype(float) if p.choices is None else trials[p.key].astype(str)
                ax.scatter(x, trials.objective, s=18, color="black", marker="o", label="trials")
                ax.axhline(default, color="grey", ls="--", lw=1, label="defaults")
                ax.set_xlabel(p.key.replace("recalc.", ""), fontsize=9)
                ax.tick_params(labelsize=8)
            axes[0][0].set_ylabel(tuning.objective + unit)
            axes[0][0].legend(fontsize=8)
            fig.suptitle(f"sensitivity: {label}", fontsize=10)
        path = out / "plots" / f"sensitivity_{label.replace(' ', '_')}.png"
        atomic_write(path, lambda f, fig=fig: save_png(fig, f), binary=True)
        paths.append(path)
    return paths
