"""A study: experiments across team sizes, replications chosen by a power analysis.

A study file (TOML) names **parts**. Each part is an ordinary experiment file
(factors, ``[set]``, ``[base]``; ``des-swarm sweep`` runs it alone) and a list
of team sizes; the study runs it once per team size on that team's scene
(``teams_scenario``, with ``{n}`` replaced by the team size), so areas grow
with the team at constant density::

    name = "communication"
    teams_scenario = "study/team_{n}.toml"
    metrics = ["time_to_coverage_90", "time_to_coverage_99", "time_to_coverage_100"]
    coverage_times = [30.0, 60.0]       # coverage at fixed times, from the time series

    [power]
    effect = 0.05          # smallest effect worth detecting, a share of the base mean
    alpha = 0.05
    power = 0.8
    pilot = 5              # replications of the pilot
    min_replications = 5
    max_replications = 60
    budget_minutes = 55    # wall time the runs may take on the given workers

    [set]                  # overrides for every run of every part
    "sim.t_max" = 300.0

    [quick]                # what --quick changes: a small version of the same study
    teams = [3, 12]        # only these team sizes ...
    parts = ["profiles"]   # ... of these parts
    set = { "sim.t_max" = 150.0 }
    power = { pilot = 3, max_replications = 4, budget_minutes = 6 }

    [[parts]]
    name = "profiles"
    experiment = "study/profiles.toml"
    teams = [3, 12, 27]

**How the replications are chosen.** The pilot runs ``pilot`` replications
of every part and team. For each comparison of a level with its part's base
level and each metric, it estimates the sd of the paired differences and
the pooled sd of the two arms; the smaller of the two designs (paired or
unpaired) gives the replications ``n`` that detect a difference of
``effect`` times the base mean with a two-sided level-``alpha`` test of
power ``power``: ``n = ((z_{1-alpha/2} + z_power) sd / delta)^2`` (paired;
twice that per arm unpaired). Each part and team gets the largest such n,
clamped to ``[min_replications, max_replications]``, and then all are scaled
down together if the pilot's measured run times say they would not fit in
``budget_minutes``. The pilot's runs are the first replications of the final
runs (same seeds, same run ids), so nothing is run twice. ``power.csv``
records every estimate, the choice, and the minimum detectable effect at the
chosen replications; every null result in the report states it.

**The tuning (Q3).** ``tuning = "study/tuning.toml"`` names a tuning file
(:mod:`des_swarm.study.tuning`): after the parts, the study runs that search
with its held-out seeds and Holm-adjusted comparisons into ``DIR/tuning/``.
Its run count is fixed by the file (profiles x (1 + budget) x replications,
plus 2 x holdout_replications per profile), outside ``budget_minutes``;
``[quick] tuning = {budget = 2, ...}`` shrinks it, ``tuning = false`` skips it.

Output, ``DIR/``: one sweep folder per part and team (``DIR/<part>/n<team>/``,
resumable like any sweep), ``power.csv``, ``study.toml`` (the resolved
study) and the tables and figures of :mod:`des_swarm.study.study_report`.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import tomli_w
from scipy import stats

from .. import config as cfgmod
from ..config import ConfigError
from ..results.output import atomic_write
from . import experiment as expmod
from .sweep import sweep

KEYS = (
    "name",
    "teams_scenario",
    "metrics",
    "coverage_times",
    "power",
    "quick",
    "parts",
    "seed",
    "set",
    "tuning",
)
TUNING_QUICK_KEYS = ("budget", "replications", "holdout_replications")
POWER_KEYS = (
    "effect",
    "alpha",
    "power",
    "pilot",
    "min_replications",
    "max_replications",
    "budget_minutes",
)
PART_KEYS = ("name", "experiment", "teams", "question", "compare_to")


@dataclass(frozen=True)
class Power:
    """How replications are chosen (see the module docstring)."""

    effect: float = 0.05
    alpha: float = 0.05
    power: float = 0.8
    pilot: int = 5
    min_replications: int = 5
    max_replications: int = 60
    budget_minutes: float = 55.0

    def n_needed(self, sd: float, delta: float, paired: bool) -> float:
        """Replications per arm that detect ``delta`` given the sd (of differences if paired)."""
        if not (sd > 0 and delta > 0):
            return 0.0 if sd == 0 else math.nan
        z = stats.norm.ppf(1 - self.alpha / 2) + stats.norm.ppf(self.power)
        n = (z * sd / delta) ** 2
        return n if paired else 2 * n

    def mde(self, sd: float, n: int, paired: bool) -> float:
        """Minimum detectable difference with ``n`` replications per arm."""
        if n < 2 or not sd >= 0:
            return math.nan
        z = stats.norm.ppf(1 - self.alpha / 2) + stats.norm.ppf(self.power)
        return z * sd * math.sqrt((1 if paired else 2) / n)


@dataclass(frozen=True)
class Part:
    """One experiment of the study, run once per team size."""

    name: str
    experiment: dict[str, Any]  # the experiment file's data
    root: Path  # where the experiment file lives
    teams: tuple[int, ...]
    question: str = ""
    compare_to: tuple[dict[str, Any], ...] = ()  # references besides the base level


@dataclass(frozen=True)
class Study:
    """A validated study definition."""

    name: str
    teams_scenario: Path
    metrics: tuple[str, ...]
    coverage_times: tuple[float, ...]
    power: Power
    parts: tuple[Part, ...]
    seed: int = 0
    fixed: dict[str, Any] = field(default_factory=dict)
    data: dict[str, Any] = field(default_factory=dict, compare=False)
    tuning: Any = None  # a validated tuning.Tuning (Q3's search), or None

    def scenario(self, n: int) -> Path:
        """The scene of a team of ``n`` agents."""
        return Path(str(self.teams_scenario).replace("{n}", str(n)))

    def experiment(self, part: Part, n: int, replications: int) -> expmod.Experiment:
        """Part ``part`` for a team of ``n`` agents with ``replications`` replications."""
        data = dict(part.experiment)
        data["set"] = {**data.get("set", {}), **self.fixed}
        data["scenario"] = str(self.scenario(n))
        data["replications"] = replications
        data["seed"] = self.seed
        data["name"] = f"{part.name}_n{n}"
        data.setdefault("metrics", list(self.metrics))
        try:
            return expmod.from_dict(data, part.root, name=data["name"])
        except ConfigError as exc:
            raise ConfigError(f"parts.{part.name} (team {n}): {exc}") from None

    def to_toml(self) -> str:
        """The resolved study, as run."""
        return tomli_w.dumps(self.data)


def _check(cond: bool, msg: str) -> None:
    if not cond:
        raise ConfigError(msg)


def _power(data: dict[str, Any], where: str) -> dict[str, Any]:
    _check(isinstance(data, dict), f"{where} = {data!r}: allowed: a table of {POWER_KEYS}")
    for key, value in data.items():
        _check(key in POWER_KEYS, f"unknown key '{where}.{key}'; allowed: {', '.join(POWER_KEYS)}")
        if key in ("pilot", "min_replications", "max_replications"):
            _check(
                isinstance(value, int) and not isinstance(value, bool) and value >= 2,
                f"{where}.{key} = {value!r}: allowed: an integer >= 2",
            )
        else:
            ok = isinstance(value, int | float) and not isinstance(value, bool)
            ok = ok and math.isfinite(value)
            bounds = {"effect": (0, 10), "alpha": (0, 0.5), "power": (0, 1)}
            lo, hi = bounds.get(key, (0, 10_000))
            _check(ok and lo < value < hi, f"{where}.{key} = {value!r}: allowed: {lo} < x < {hi}")
    return data


def from_dict(
    data: dict[str, Any], root: Path = Path("."), quick: bool = False, name: str = "study"
) -> Study:
    """Validate plain study data; ``quick`` applies its ``[quick]`` table."""
    unknown = [k for k in data if k not in KEYS]
    _check(not unknown, f"unknown study key '{unknown[0] if unknown else ''}'; allowed: {KEYS}")
    q = data.get("quick", {})
    _check(isinstance(q, dict), f"quick = {q!r}: allowed: a table with teams and power")
    for key in q:
        _check(
            key in ("teams", "power", "parts", "set", "tuning"),
            f"unknown key 'quick.{key}'; allowed: teams, power, parts, set, tuning",
        )
    qparts = q.get("parts", [])
    _check(
        isinstance(qparts, list) and all(isinstance(x, str) for x in qparts),
        f"quick.parts = {qparts!r}: allowed: a list of part names",
    )
    fixed = data.get("set", {})
    _check(isinstance(fixed, dict), f"set = {fixed!r}: allowed: a table of dotted config keys")
    if quick:
        _check(isinstance(q.get("set", {}), dict), "quick.set: allowed: a table of config keys")
        fixed = {**fixed, **q.get("set", {})}
    power = dict(_power(data.get("power", {}), "power"))
    if quick:
        power |= _power(q.get("power", {}), "quick.power")
    pw = Power(**power)
    _check(
        pw.min_replications <= pw.max_replications and pw.pilot <= pw.max_replications,
        f"power: pilot ({pw.pilot}) and min_replications ({pw.min_replications}) must not "
        f"exceed max_replications ({pw.max_replications})",
    )
    quick_teams = q.get("teams")
    template = data.get("teams_scenario")
    _check(
        isinstance(template, str) and "{n}" in template,
        f"teams_scenario = {template!r}: allowed: a path with {{n}} for the team size",
    )
    metrics = data.get("metrics", ["time_to_coverage_90", "time_to_coverage_100"])
    _check(
        isinstance(metrics, list) and metrics and all(isinstance(m, str) for m in metrics),
        f"metrics = {metrics!r}: allowed: a non-empty list of metric names",
    )
    times = data.get("coverage_times", [])
    _check(
        isinstance(times, list) and all(isinstance(t, int | float) and t > 0 for t in times),
        f"coverage_times = {times!r}: allowed: a list of times > 0 (s)",
    )
    raw_parts = data.get("parts")
    _check(
        isinstance(raw_parts, list) and raw_parts and all(isinstance(p, dict) for p in raw_parts),
        "parts: allowed: one or more [[parts]] tables",
    )
    parts = []
    for k, p in enumerate(raw_parts):
        where = f"parts[{k}]"
        for key in p:
            _check(key in PART_KEYS, f"unknown key '{where}.{key}'; allowed: {PART_KEYS}")
        pname = p.get("name")
        _check(isinstance(pname, str) and pname.isidentifier(), f"{where}.name = {pname!r}")
        teams = p.get("teams")
        _check(
            isinstance(teams, list)
            and teams
            and all(isinstance(n, int) and not isinstance(n, bool) and n >= 1 for n in teams),
            f"{where}.teams = {teams!r}: allowed: a list of team sizes >= 1",
        )
        if quick and quick_teams is not None:
            teams = [n for n in teams if n in quick_teams]
        if quick and "parts" in q and pname not in q["parts"]:
            teams = []
        path = root / str(p.get("experiment", ""))
        exp_data = cfgmod.read_toml(path, f"{where}.experiment")
        refs = p.get("compare_to", [])
        _check(
            isinstance(refs, list) and all(isinstance(r, dict) and r for r in refs),
            f"{where}.compare_to = {refs!r}: allowed: a list of tables {{factor = level}}",
        )
        factors = exp_data.get("factors", {})
        for ref in refs:
            for f, v in ref.items():
                labels = [
                    lv.get("label") if isinstance(lv, dict) else lv for lv in factors.get(f, [])
                ]
                _check(
                    v in labels,
                    f"{where}.compare_to: {f} = {v!r} is not a level; allowed: {labels}",
                )
        part = Part(
            pname, exp_data, path.parent, tuple(teams), str(p.get("question", "")), tuple(refs)
        )
        parts.append(part)
    search = _tuning(data, q if quick else {}, root, fixed)
    resolved = dict(data)
    if search is not None:
        resolved["tuning"] = search.to_dict()
    else:
        resolved.pop("tuning", None)
    resolved["power"] = power
    resolved["parts"] = [
        {**p, "teams": list(part.teams)} for p, part in zip(raw_parts, parts, strict=True)
    ]
    resolved.pop("quick", None)
    resolved["quick"] = quick
    resolved["set"] = fixed
    study = Study(
        str(data.get("name", name)),
        (root / template).resolve(),
        tuple(metrics),
        tuple(float(t) for t in times),
        pw,
        tuple(p for p in parts if p.teams),
        int(data.get("seed", 0)),
        dict(fixed),
        resolved,
        search,
    )
    for part in study.parts:  # every run of every part and team is built once: bad input fails now
        for n in part.teams:
            _check(study.scenario(n).is_file(), f"no scene for team {n}: {study.scenario(n)}")
            study.experiment(part, n, pw.pilot).runs()
    return study


def _tuning(data: dict[str, Any], q: dict[str, Any], root: Path, fixed: dict[str, Any]) -> Any:
    """The study's tuning (``tuning = "file.toml"``), with ``[quick] tuning`` applied; or None."""
    from . import tuning as tunmod

    path = data.get("tuning")
    if path is None:
        return None
    _check(isinstance(path, str), f"tuning = {path!r}: allowed: the path of a tuning file")
    shrink = q.get("tuning", {})
    if shrink is False:
        return None
    _check(
        isinstance(shrink, dict) and all(k in TUNING_QUICK_KEYS for k in shrink),
        f"quick.tuning = {shrink!r}: allowed: false, or a table of {TUNING_QUICK_KEYS}",
    )
    try:
        t = tunmod.load(root / path, overrides=dict(fixed) or None)
    except ConfigError as exc:
        raise ConfigError(f"tuning ({path}): {exc}") from None
    for key, value in shrink.items():
        _check(
            isinstance(value, int) and not isinstance(value, bool) and value >= 2,
            f"quick.tuning.{key} = {value!r}: allowed: an integer >= 2",
        )
    return replace(t, **shrink) if shrink else t


def load(path: str | Path, quick: bool = False) -> Study:
    """Read and validate a study file."""
    path = Path(path)
    return from_dict(cfgmod.read_toml(path, "study"), path.parent, quick, path.stem)


def run(
    study: Study,
    out: str | Path,
    workers: int = 2,
    scheduler: str | None = None,
    dask_local: bool = False,
    progress: bool = True,
) -> Path:
    """Pilot, power analysis, final runs and report; resumable. Returns ``out``."""
    from . import study_report

    start = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write(out / "study.toml", lambda f: f.write(study.to_toml()))
    kw = {"workers": workers, "scheduler": scheduler, "dask_local": dask_local}
    pilot = {}
    for part in study.parts:
        for n in part.teams:
            exp = study.experiment(part, n, study.power.pilot)
            pilot[part.name, n] = sweep(
                exp, out / part.name / f"n{n}", progress=progress, report=False, **kw
            )
    plan = choose_replications(study, pilot, workers)
    atomic_write(out / "power.csv", lambda f: plan.to_csv(f, index=False))
    chosen = plan.groupby(["part", "team"])["replications"].first()
    for part in study.parts:
        for n in part.teams:
            exp = study.experiment(part, n, int(chosen[part.name, n]))
            sweep(exp, out / part.name / f"n{n}", progress=progress, report=True, **kw)
    parts_s = time.perf_counter() - start
    if study.tuning is not None:
        from .tuning import tune

        tune(study.tuning, out / "tuning", progress=progress, **kw)
    timing = {
        "wall_s": time.perf_counter() - start,
        "parts_s": parts_s,
        "workers": workers if scheduler is None else None,
        "quick": bool(study.data.get("quick")),
    }
    atomic_write(out / "timing.json", lambda f: json.dump(timing, f, indent=2))
    study_report.write(study, out)
    return out


def _metric_values(runs: pd.DataFrame, metric: str) -> pd.Series:
    """A metric per run; a time never reached counts at t_max (the restricted mean)."""
    values = pd.to_numeric(runs[metric], errors="coerce").astype(float)
    if metric.startswith("time_to_"):
        values = values.fillna(pd.to_numeric(runs["t_max"], errors="coerce").astype(float))
    return values


def comparisons(runs: pd.DataFrame, base_level: str, metric: str) -> list[dict[str, Any]]:
    """Each level against ``base_level``: means, paired and unpaired sd of the difference."""
    ok = runs[runs["status"] == "ok"].copy()
    ok["_value"] = _metric_values(ok, metric)
    base = ok[ok["level"] == base_level].set_index("replication")["_value"]
    out = []
    for level, group in ok.groupby("level", sort=False):
        if level == base_level:
            continue
        x = group.set_index("replication")["_value"]
        common = x.index.intersection(base.index)
        d = (x[common] - base[common]).to_numpy()
        sd_pair = float(np.std(d, ddof=1)) if len(d) > 1 else math.nan
        sd_x = float(np.std(x, ddof=1)) if len(x) > 1 else math.nan
        sd_b = float(np.std(base, ddof=1)) if len(base) > 1 else math.nan
        out.append(
            {
                "level": level,
                "metric": metric,
                "n": len(common),
                "base_mean": float(base.mean()),
                "level_mean": float(x.mean()),
                "sd_paired": sd_pair,
                "sd_unpaired": math.sqrt((sd_x**2 + sd_b**2) / 2),
            }
        )
    return out


def base_level(exp: expmod.Experiment) -> str:
    """The label of the experiment's base level, as in its runs table's ``level`` column."""
    return ", ".join(f"{k}={expmod._label(v)}" for k, v in exp.base.items())


def choose_replications(
    study: Study, pilot: dict[tuple[str, int], pd.DataFrame], workers: int
) -> pd.DataFrame:
    """The power table: per part, team, comparison and metric, and the replications chosen."""
    pw = study.power
    rows = []
    for part in study.parts:
        for n in part.teams:
            runs = pilot[part.name, n]
            exp = study.experiment(part, n, pw.pilot)
            base = base_level(exp)
            wall = float(pd.to_numeric(runs["wall"], errors="coerce").mean())
            for metric in study.metrics:
                for c in comparisons(runs, base, metric):
                    delta = pw.effect * abs(c["base_mean"])
                    n_pair = pw.n_needed(c["sd_paired"], delta, paired=True)
                    n_unpair = pw.n_needed(c["sd_unpaired"], delta, paired=False)
                    paired = not (n_unpair < n_pair)  # NaN-safe: paired unless unpaired is better
                    rows.append(
                        {
                            "part": part.name,
                            "team": n,
                            **c,
                            "delta": delta,
                            "n_paired": n_pair,
                            "n_unpaired": n_unpair,
                            "design": "paired" if paired else "unpaired",
                            "n_needed": n_pair if paired else n_unpair,
                            "wall_per_run": wall,
                            "levels": len(exp.levels()),
                        }
                    )
    plan = pd.DataFrame(rows)
    need = plan.groupby(["part", "team"]).agg(
        n_needed=("n_needed", "max"), wall=("wall_per_run", "first"), levels=("levels", "first")
    )
    reps = (
        need["n_needed"].fillna(pw.max_replications).clip(pw.min_replications, pw.max_replications)
    )
    reps = np.ceil(reps).astype(int)
    budget = pw.budget_minutes * 60 * max(workers, 1)
    cost = float((reps * need["levels"] * need["wall"]).sum())
    if cost > budget:  # scale every part down together, never below the pilot
        scale = budget / cost
        reps = np.maximum(np.floor(reps * scale), pw.pilot).astype(int)
    need["replications"] = reps
    plan = plan.merge(need[["replications"]], left_on=["part", "team"], right_index=True)
    plan["mde"] = [
        pw.mde(
            r.sd_paired if r.design == "paired" else r.sd_unpaired,
            r.replications,
            r.design == "paired",
        )
        for r in plan.itertuples()
    ]
    plan["mde_share"] = plan["mde"] / plan["base_mean"].abs()
    plan["budget_core_s"] = budget
    plan["planned_core_s"] = float((reps * need["levels"] * need["wall"]).sum())
    return plan


def _sd(design: str, sd_paired: float, sd_unpaired: float) -> float:
    return sd_paired if design == "paired" else sd_unpaired


def replace_power(study: Study, **changes: Any) -> Study:
    """The same study with other power settings (for tests and quick looks)."""
    return replace(study, power=replace(study.power, **changes))
