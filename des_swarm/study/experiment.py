"""Experiment definitions: a base scenario, factors with levels, replications.

An experiment file is TOML::

    scenario = "paper.toml"      # relative to this file; omitted: the built-in paper scenario
    replications = 10            # replication k runs with seed (seed + k) at every level
    seed = 0                     # first seed
    design = "grid"              # "grid": every combination; "ofat": one factor at a time
    metrics = ["time_to_coverage_99", "coverage"]   # optional: what the report shows
    [set]                        # fixed overrides for every run
    "sim.t_max" = 200
    [factors]                    # dotted config keys and their levels
    "radio.range" = [0, 10, 20, 40]
    "radio.loss" = [0.0, 0.5]
    [base]                       # optional: the reference level of each factor (default: first)
    "radio.range" = 40

A factor may also be a **profile**: its key names a section and each level
is a table of keys in it, with a ``label`` (the value shown in runs.csv)::

    [factors]
    radio = [{label = "ideal"}, {label = "lossy", loss = 0.5, bandwidth = 10000.0}]

Common random numbers: replication k uses the same seed at every level, so
the start positions are the same and differences between levels are
paired. Everything is validated before any run starts: every run's config is
built, so a level of the wrong type is refused with the key and the value.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import tomli_w

from .. import catalog
from .. import config as cfgmod
from ..config import Config, ConfigError
from ..provenance import MODEL_VERSION

KEYS = (
    "scenario",
    "replications",
    "seed",
    "design",
    "metrics",
    "set",
    "factors",
    "base",
    "name",
    "profiles",
    "provenance",
)
"""Keys of an experiment file (``provenance``: a sweep writes it in its copy; ignored)."""
DESIGNS = ("grid", "ofat")
MAX_RUNS = 100_000
"""Most runs one experiment may plan (levels x replications); more is refused at once."""


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: a level (factor values), a replication and its resolved config."""

    run_id: str
    level: str
    factors: dict[str, Any]
    replication: int
    seed: int
    config: Config


@dataclass(frozen=True)
class Experiment:
    """A validated experiment definition."""

    name: str
    scenario: Path | None
    replications: int
    seed: int
    design: str
    factors: dict[str, list[Any]]
    base: dict[str, Any]
    fixed: dict[str, Any] = field(default_factory=dict)
    metrics: list[str] | None = None

    def levels(self) -> list[dict[str, Any]]:
        """Factor combinations: the full grid, or the base plus one factor changed at a time."""
        keys = list(self.factors)
        if self.design == "grid":
            combos = itertools.product(*(self.factors[k] for k in keys))
            return [dict(zip(keys, c, strict=True)) for c in combos]
        changed = [{**self.base, k: v} for k in keys for v in self.factors[k] if v != self.base[k]]
        return [dict(self.base), *changed]

    def runs(self) -> list[RunSpec]:
        """Every run, level by level, replication by replication; configs resolved."""
        base = cfgmod.load(self.scenario, self.fixed)
        specs = []
        for level in self.levels():
            shown = {k: _label(v) for k, v in level.items()}
            label = ", ".join(f"{k}={v}" for k, v in shown.items())
            cfg_level = _apply(base, level)
            for k in range(self.replications):
                seed = self.seed + k
                cfg = cfg_level.replace({"sim.seed": seed})
                factors = {k2: (_label(v) if isinstance(v, dict) else v) for k2, v in level.items()}
                specs.append(RunSpec(run_id(cfg), label, factors, k, seed, cfg))
        return specs

    def to_dict(self) -> dict[str, Any]:
        """The resolved experiment, as written to ``experiment.toml`` in the output directory."""
        profiles = {k: v for k, v in self.factors.items() if isinstance(v[0], dict)}
        d: dict[str, Any] = {
            "name": self.name,
            "replications": self.replications,
            "seed": self.seed,
            "design": self.design,
            "set": self.fixed,
            # Profile factors by their labels (as in runs.csv); their tables under [profiles].
            "factors": {
                k: [_label(x) for x in v] if k in profiles else v for k, v in self.factors.items()
            },
            "base": {k: _label(v) if k in profiles else v for k, v in self.base.items()},
        }
        if profiles:
            d["profiles"] = profiles
        if self.scenario is not None:
            d["scenario"] = str(self.scenario)
        if self.metrics is not None:
            d["metrics"] = self.metrics
        return d

    def to_toml(self) -> str:
        """TOML text of :meth:`to_dict`."""
        return tomli_w.dumps(self.to_dict())


def _label(v: Any) -> str:
    if isinstance(v, dict):
        return str(v["label"])
    return f"{v:g}" if isinstance(v, float) else str(v)


def _apply(base: Config, level: dict[str, Any]) -> Config:
    """``base`` with a level's overrides; profile levels expand to ``section.key`` overrides."""
    flat: dict[str, Any] = {}
    for key, value in level.items():
        if isinstance(value, dict):
            flat |= {f"{key}.{k}": v for k, v in value.items() if k != "label"}
        else:
            flat[key] = value
    try:
        return base.replace(flat)
    except ConfigError as exc:
        raise ConfigError(
            f"factor level {{{', '.join(f'{k}: {_label(v)}' for k, v in level.items())}}}: {exc}"
        ) from None


def config_hash(cfg: Config) -> str:
    """A hash of a fully resolved config (seed included), whatever code runs it."""
    text = json.dumps(cfg.to_dict(), sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def run_id(cfg: Config) -> str:
    """Stable id of a run: a hash of its resolved config (seed included) and the model version.

    :data:`des_swarm.provenance.MODEL_VERSION` changes whenever results would
    change, so a sweep resumed after such a change reruns every run instead of
    reusing results of the older model (``allow_mixed_versions`` reuses them).
    """
    text = json.dumps({"config": cfg.to_dict(), "model_version": MODEL_VERSION}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def load(
    path: str | Path,
    overrides: dict[str, Any] | None = None,
    replications: int | None = None,
) -> Experiment:
    """Read and validate an experiment file; every run's config is built once to check it.

    Args:
        path: The file, or the name of a shipped experiment (``comm_degradation``).
        overrides: Dotted keys added to the file's ``[set]`` table before validation
            (``--set``), e.g. ``{"sim.t_max": 30}``; a factor's own key is refused.
        replications: Replaces the file's ``replications`` (``--replications``).
    """
    path = catalog.resolve(path, "experiment")
    data = apply_overrides(cfgmod.read_toml(path, "experiment"), overrides, replications)
    exp = from_dict(data, path.parent, name=path.stem)
    specs = exp.runs()  # validates every level
    if exp.metrics is not None:
        check_metrics(exp.metrics, specs[0].config)
    return exp


def metric_names(cfg: Config) -> set[str]:
    """Every metric a run of ``cfg`` reports (its summary's keys, plus ``wall`` and ``t_max``).

    Found from a run of one tick, so that a misspelt metric is refused before the sweep.
    """
    from ..sim.simulation import run

    probe = cfg.replace({"sim.t_max": 1e-6, "metrics.log_messages": False})
    return set(run(probe).summary) - {"seed"} | {"wall", "t_max"}


def check_metrics(metrics: list[str], cfg: Config) -> None:
    """Refuse a metric name that no run reports, naming the closest known ones."""
    import difflib

    known = metric_names(cfg)
    for m in metrics:
        if m not in known:
            close = difflib.get_close_matches(m, sorted(known), n=3)
            hint = f"did you mean {', '.join(close)}? " if close else ""
            raise ConfigError(
                f"metrics: {m!r} is not a metric; {hint}allowed: any of {', '.join(sorted(known))}"
            )


def apply_overrides(
    data: dict[str, Any], overrides: dict[str, Any] | None, replications: int | None
) -> dict[str, Any]:
    """An experiment's (or tuning's) data with ``--set`` keys and ``--replications`` applied.

    Raises:
        ConfigError: An override names a factor (the factor's levels set it in every run).
    """
    data = dict(data)
    if overrides:
        factors = flatten_keys(data.get("factors", {}))
        profiles = data.get("profiles", {}) if isinstance(data.get("profiles"), dict) else {}
        for key in overrides:
            section, _, rest = key.partition(".")
            tables = [v for v in factors.get(section, []) if isinstance(v, dict)]
            tables += [v for v in profiles.get(section, []) if isinstance(v, dict)]
            if key in factors or any(rest in t for t in tables):
                raise ConfigError(
                    f"--set {key}: a factor of this experiment sets '{key}' at every level; "
                    "allowed: keys that are not factors (change the levels in the file instead)"
                )
        data["set"] = {**flatten_keys(data.get("set", {})), **overrides}
    if replications is not None:
        data["replications"] = replications
    return data


def from_dict(
    data: dict[str, Any],
    root: Path = Path("."),
    name: str = "experiment",
    check_files: bool = True,
) -> Experiment:
    """Validate plain experiment data: the one schema, for experiment files and sweep copies.

    Args:
        data: The parsed TOML.
        root: Where relative scenario paths start.
        name: The name if ``data`` has none.
        check_files: Require the scenario file to exist (off for reading a
            finished sweep's ``experiment.toml``, which may come from another machine).
    """
    unknown = [k for k in data if k not in KEYS]
    if unknown:
        raise ConfigError(f"unknown experiment key '{unknown[0]}'; allowed: {', '.join(KEYS)}")
    scenario = data.get("scenario")
    if scenario is not None:
        if not isinstance(scenario, str):
            raise ConfigError(f"scenario = {scenario!r} must be a path string")
        scenario = (root / scenario).resolve()
        if check_files and not scenario.is_file():
            raise ConfigError(f"scenario = '{data['scenario']}': no such file {scenario}")
    reps = data.get("replications", 10)
    if isinstance(reps, bool) or not isinstance(reps, int) or not 1 <= reps <= MAX_RUNS:
        raise ConfigError(
            f"replications = {reps!r} is not allowed; allowed: an integer in [1, {MAX_RUNS}]"
        )
    seed = data.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**63 - MAX_RUNS:
        raise ConfigError(
            f"seed = {seed!r} is not allowed; allowed: an integer in [0, 2^63 - {MAX_RUNS})"
        )
    design = data.get("design", "grid")
    if design not in DESIGNS:
        raise ConfigError(f"design = {design!r} is not known; allowed: 'grid' or 'ofat'")
    fixed = _table(data, "set")
    factors = _table(data, "factors")
    for key, tables in _table(data, "profiles").items():  # labels -> profile tables
        if not (
            isinstance(tables, list)
            and all(isinstance(t, dict) and isinstance(t.get("label"), str) for t in tables)
        ):
            raise ConfigError(
                f"profiles.{key} = {tables!r}: allowed: a list of tables, each with a string "
                "'label'"
            )
        by_label = {t["label"]: t for t in tables}
        if key in factors and all(isinstance(v, str) and v in by_label for v in factors[key]):
            factors[key] = [by_label[v] for v in factors[key]]
    if not factors:
        raise ConfigError(
            "[factors] is empty; allowed: at least one dotted key with a list of levels"
        )
    for key, levels in factors.items():
        if not isinstance(levels, list) or not levels:
            raise ConfigError(
                f"factors.{key} = {levels!r}: allowed: a non-empty list of levels, e.g. [0, 10, 40]"
            )
        if len({json.dumps(v, sort_keys=True, default=str) for v in levels}) != len(levels):
            raise ConfigError(f"factors.{key} = {levels!r} repeats a level")
        tables = [isinstance(v, dict) for v in levels]
        if any(tables) and not all(tables):
            raise ConfigError(f"factors.{key}: mixes tables and values; allowed: one or the other")
        if all(tables) and not all(isinstance(v.get("label"), str) for v in levels):
            raise ConfigError(f"factors.{key}: every profile table needs a string 'label'")
    sizes = [len(v) for v in factors.values()]
    planned = math.prod(sizes) if design == "grid" else 1 + sum(sizes)
    if planned * reps > MAX_RUNS:
        raise ConfigError(
            f"factors x replications plan {planned:,} levels x {reps} = {planned * reps:,} runs; "
            f"allowed: at most {MAX_RUNS:,} runs in one experiment"
        )
    base = _table(data, "base")
    for key in base:
        if key not in factors:
            raise ConfigError(f"base.{key}: not a factor; allowed: {', '.join(factors)}")
        base[key] = _base_value(factors[key], base[key])
        if base[key] not in factors[key]:
            raise ConfigError(f"base.{key} = {base[key]!r} is not one of its levels {factors[key]}")
    base = {k: base.get(k, levels[0]) for k, levels in factors.items()}
    metrics = data.get("metrics")
    if metrics is not None and (
        not isinstance(metrics, list) or not all(isinstance(m, str) for m in metrics)
    ):
        raise ConfigError(f"metrics = {metrics!r}: allowed: a list of metric names")
    return Experiment(
        str(data.get("name", name)), scenario, reps, seed, design, factors, base, fixed, metrics
    )


def _table(data: dict[str, Any], key: str) -> dict[str, Any]:
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise ConfigError(f"[{key}] must be a table, got {value!r}")
    return flatten_keys(value)


def _base_value(levels: list[Any], chosen: Any) -> Any:
    """A base given as a profile's label picks that profile."""
    if levels and isinstance(levels[0], dict):
        for v in levels:
            if v["label"] == chosen or v == chosen:
                return v
        raise ConfigError(f"base = {chosen!r} is not the label of any profile")
    return chosen


def flatten_keys(d: Any, prefix: str = "") -> dict[str, Any]:
    """Accept both ``"radio.range" = [...]`` and ``[factors.radio] range = [...]``."""
    if not isinstance(d, dict):
        return {}
    out: dict[str, Any] = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out |= flatten_keys(v, key + ".")
        else:
            out[key] = v
    return out
