"""The study's tables, figures and ``summary.md``, from its output folder.

Conventions:

* A time to a coverage level that a run never reached is right-censored at
  the run's ``t_max``. Each such metric is reported three ways: the share of
  runs that reached the level, the Kaplan-Meier median (``scipy.stats.ecdf``
  on censored data; "> t_max" when the survival curve never falls to 0.5),
  and the **mean restricted to t_max** (a censored run counts at t_max, so
  the mean is a lower bound when any run is censored). Comparisons of times
  add a log-rank test (``scipy.stats.logrank``).
* A comparison of a level with its reference (the base level, or "no
  radio") uses the paired difference over replications when its interval is
  narrower, else Welch's unpaired interval: common random numbers reduce no
  variance once trajectories diverge, and the table says which was used.
* Each family of comparisons (one part, team and metric) is Holm-adjusted;
  the table gives raw and adjusted p-values and the minimum detectable
  effect (MDE) at the replications run, so a null result says how large an
  effect it could have missed.
* Coverage (a fraction of the cells, as in every table of the project) gets the
  logit interval of :func:`des_swarm.study.stats.bounded_interval`, inside [0, 1].
* Every method comes from :mod:`des_swarm.study.stats`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from scipy import stats

from ..results.output import atomic_write
from . import stats as st
from .experiment import _label as expmod_label

if TYPE_CHECKING:
    from .study import Study

CONFIDENCE = st.CONFIDENCE


def _runs(out: Path, part: str, n: int) -> pd.DataFrame:
    runs = pd.read_csv(out / part / f"n{n}" / "runs.csv")
    runs = runs[runs["status"] == "ok"].copy()
    runs.insert(0, "team", n)
    runs.insert(0, "part", part)
    return runs


def _timeseries(out: Path, part: str, n: int) -> dict[str, pd.DataFrame] | None:
    """Each run's coverage over time, by run id (split once, not filtered per lookup)."""
    path = out / part / f"n{n}" / "timeseries.csv"
    if not path.is_file():
        return None
    frame = pd.read_csv(path, usecols=["run_id", "t", "coverage"])
    return {rid: g for rid, g in frame.groupby("run_id", sort=False)}


def censored(runs: pd.DataFrame, metric: str) -> tuple[np.ndarray, np.ndarray]:
    """(time, reached) of a time metric: unreached runs at their t_max, reached False."""
    t = pd.to_numeric(runs[metric], errors="coerce").to_numpy(float)
    reached = np.isfinite(t)
    t_max = pd.to_numeric(runs["t_max"], errors="coerce").to_numpy(float)
    return np.where(reached, t, t_max), reached


def level_table(study: Study, out: Path) -> pd.DataFrame:
    """Per part, team, level and metric: n, reached share, KM median, restricted mean + CI."""
    rows = []
    for part in study.parts:
        for n in part.teams:
            runs = _runs(out, part.name, n)
            ts = _timeseries(out, part.name, n)
            for level, group in runs.groupby("level", sort=False):
                base = {"part": part.name, "team": n, "level": level, "runs": len(group)}
                for metric in study.metrics:
                    t, reached = censored(group, metric)
                    _, m, _, lo, hi = st.t_interval(t)
                    all_cens = not reached.any()
                    rows.append(
                        base
                        | {
                            "metric": metric,
                            "reached": float(reached.mean()),
                            "km_median": st.kaplan_meier(t, ~reached)[0],
                            "restricted_mean": m,
                            "ci_low": math.nan if all_cens else lo,
                            "ci_high": math.nan if all_cens else hi,
                            "all_censored": all_cens,
                        }
                    )
                for t_fix in study.coverage_times:
                    cov = _coverage_at(ts, group["run_id"], t_fix)
                    _, m, _, lo, hi = st.bounded_interval(cov)
                    rows.append(
                        base
                        | {
                            "metric": f"coverage_at_{t_fix:g}",
                            "reached": math.nan,
                            "km_median": math.nan,
                            "restricted_mean": m,
                            "ci_low": lo,
                            "ci_high": hi,
                            "all_censored": False,
                        }
                    )
    return pd.DataFrame(rows)


def _coverage_at(ts: dict[str, pd.DataFrame] | None, run_ids: pd.Series, t: float) -> np.ndarray:
    """Each run's coverage at time t (held at its last value after the run stopped)."""
    if ts is None:
        return np.array([])
    values = []
    for rid in run_ids:
        s = ts.get(rid)
        if s is None:
            continue
        before = s[s["t"] <= t + 1e-9]
        values.append(float(before["coverage"].iloc[-1]) if len(before) else math.nan)
    return np.array([v for v in values if math.isfinite(v)])


def _values(runs: pd.DataFrame, metric: str, ts: dict[str, pd.DataFrame] | None) -> pd.DataFrame:
    """Per run: replication, value (times censored at t_max), reached."""
    if metric.startswith("coverage_at_"):
        t_fix = float(metric.removeprefix("coverage_at_"))
        vals = [_coverage_at(ts, pd.Series([rid]), t_fix) for rid in runs["run_id"]]
        value = np.array([v[0] if len(v) else math.nan for v in vals])
        reached = np.ones(len(runs), bool)
    else:
        value, reached = censored(runs, metric)
    return pd.DataFrame(
        {"replication": runs["replication"].to_numpy(), "value": value, "reached": reached}
    )


def compare(a: pd.DataFrame, b: pd.DataFrame, metric: str) -> dict[str, Any]:
    """Level ``a`` minus reference ``b``: difference, interval, p-value, design used."""
    pa = a.set_index("replication")
    pb = b.set_index("replication")
    common = pa.index.intersection(pb.index)
    out: dict[str, Any] = {"n_level": len(a), "n_ref": len(b)}
    diff = float(a["value"].mean() - b["value"].mean())
    best = None
    if len(common) >= 2:
        d = (pa.loc[common, "value"] - pb.loc[common, "value"]).to_numpy(float)
        sd = d.std(ddof=1)
        half = stats.t.ppf(0.5 + CONFIDENCE / 2, len(d) - 1) * sd / math.sqrt(len(d))
        p = st.paired_t_p(d) if sd > 0 else (1.0 if d.mean() == 0 else 0.0)
        best = ("paired", float(d.mean()), half, float(p), float(sd), len(d))
    if len(a) >= 2 and len(b) >= 2:
        va, vb = a["value"].var(ddof=1), b["value"].var(ddof=1)
        se = math.sqrt(va / len(a) + vb / len(b))
        if se > 0:
            dof = se**4 / ((va / len(a)) ** 2 / (len(a) - 1) + (vb / len(b)) ** 2 / (len(b) - 1))
            half = stats.t.ppf(0.5 + CONFIDENCE / 2, dof) * se
            p = stats.ttest_ind(a["value"], b["value"], equal_var=False).pvalue
            sd = math.sqrt((va + vb) / 2)
            if best is None or half < best[2]:
                best = ("unpaired", diff, half, float(p), sd, min(len(a), len(b)))
    if best is None:
        return out | {
            "design": "none",
            "diff": diff,
            "ci_low": math.nan,
            "ci_high": math.nan,
            "p": math.nan,
            "sd": math.nan,
            "n": 0,
        }
    design, mean, half, p, sd, n = best
    out |= {
        "design": design,
        "diff": mean,
        "ci_low": mean - half,
        "ci_high": mean + half,
        "p": p,
        "sd": sd,
        "n": n,
    }
    if not metric.startswith("coverage_at_"):
        out["logrank_p"] = st.logrank(a["value"], ~a["reached"], b["value"], ~b["reached"])
    return out


def comparison_table(study: Study, out: Path) -> pd.DataFrame:
    """Every level against each reference of its part, per team and metric, Holm-adjusted.

    The references of a part are its base level and each table of its
    ``compare_to`` (``{factor: level}``); factors a reference does not name
    are held fixed, so ``{recalc = "all"}`` in a grid with a radio factor
    compares each criterion with the default under the same radio. A family
    (part, team, metric, reference) is Holm-adjusted together.
    """
    pw = study.power
    rows = []
    metrics = [*study.metrics, *(f"coverage_at_{t:g}" for t in study.coverage_times)]
    for part in study.parts:
        for n in part.teams:
            exp = study.experiment(part, n, pw.pilot)
            runs = _runs(out, part.name, n)
            ts = _timeseries(out, part.name, n)
            base = dict(exp.base)
            for ref_name, ref in [("base", base), *((_ref_name(r), r) for r in part.compare_to)]:
                for metric in metrics:
                    family = []
                    for level, group in runs.groupby("level", sort=False):
                        want = {f: ref[f] if f in ref else group[f].iloc[0] for f in exp.factors}
                        label = ", ".join(f"{f}={expmod_label(v)}" for f, v in want.items())
                        ref_rows = runs[runs["level"] == label]
                        if ref_rows.empty or ref_rows["level"].iloc[0] == level:
                            continue
                        ref_values = _values(ref_rows, metric, ts)
                        c = compare(_values(group, metric, ts), ref_values, metric)
                        ref_mean = float(ref_values["value"].mean())
                        mde = pw.mde(c["sd"], c["n"], c["design"] == "paired")
                        family.append(
                            {
                                "part": part.name,
                                "team": n,
                                "metric": metric,
                                "against": ref_name,
                                "level": level,
                                "reference": ref_rows["level"].iloc[0],
                                "ref_mean": ref_mean,
                                **c,
                                "mde": mde,
                                "mde_share": mde / abs(ref_mean) if ref_mean else math.nan,
                            }
                        )
                    if family:
                        adj = st.holm([r["p"] for r in family], alpha=pw.alpha)
                        for r, a, rej in zip(family, adj["adjusted"], adj["reject"], strict=True):
                            r["p_holm"] = a
                            r["significant"] = bool(rej)
                        rows.extend(family)
    return pd.DataFrame(rows)


def _ref_name(ref: dict[str, Any]) -> str:
    return ", ".join(f"{k}={v}" for k, v in ref.items())


def _save(fig: Figure, path: Path) -> None:
    FigureCanvasAgg(fig)
    atomic_write(path, lambda f: fig.savefig(f, format="png"), binary=True)


def heatmap(study: Study, out: Path, part: str, metric: str, x: str, y: str) -> Path | None:
    """Restricted mean of ``metric`` over factors x and y, one panel per team size."""
    parts = [p for p in study.parts if p.name == part]
    if not parts:
        return None
    teams = parts[0].teams
    fig = Figure(figsize=(4.2 * len(teams), 3.8), dpi=110, layout="constrained")
    axes = fig.subplots(1, len(teams), squeeze=False)[0]
    for ax, n in zip(axes, teams, strict=True):
        runs = _runs(out, part, n)
        runs["_v"], _ = censored(runs, metric)
        grid = runs.pivot_table(index=y, columns=x, values="_v", aggfunc="mean")
        im = ax.imshow(grid.to_numpy(), origin="lower", cmap="viridis", aspect="auto")
        ax.set_xticks(range(len(grid.columns)), [f"{v:g}" for v in grid.columns])
        ax.set_yticks(range(len(grid.index)), [f"{v:g}" for v in grid.index])
        for (r, c), v in np.ndenumerate(grid.to_numpy()):
            ax.text(c, r, f"{v:.0f}", ha="center", va="center", color="w", fontsize=8)
        ax.set_xlabel(x)
        ax.set_ylabel(y)
        ax.set_title(f"{n} agents")
        fig.colorbar(im, ax=ax, label=f"{metric} (s, restricted mean)")
    path = out / f"heatmap_{metric}.png"
    _save(fig, path)
    return path


def coverage_curves(study: Study, out: Path, part: str) -> Path | None:
    """Mean coverage over time for each level of ``part``, one panel per team size."""
    parts = [p for p in study.parts if p.name == part]
    if not parts:
        return None
    teams = parts[0].teams
    fig = Figure(figsize=(4.2 * len(teams), 3.4), dpi=110, layout="constrained")
    axes = fig.subplots(1, len(teams), squeeze=False, sharey=True)[0]
    for ax, n in zip(axes, teams, strict=True):
        runs = _runs(out, part, n)
        ts = _timeseries(out, part, n)
        t_end = float(runs["t_max"].max())
        grid = np.linspace(0.0, t_end, 200)
        for level, group in runs.groupby("level", sort=False):
            curves = []
            for rid in group["run_id"]:
                s = ts[rid]
                idx = np.searchsorted(s["t"].to_numpy(), grid, side="right") - 1
                cov = s["coverage"].to_numpy()[np.clip(idx, 0, len(s) - 1)]
                curves.append(cov)
            m = np.mean(curves, axis=0)
            ax.plot(grid, m, label=str(level).split("=", 1)[-1], lw=1.4)
        ax.set_title(f"{n} agents")
        ax.set_xlabel("t (s)")
        ax.set_ylim(0, 1)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("coverage (fraction of cells)")
    axes[-1].legend(fontsize=7, loc="lower right")
    path = out / f"coverage_{part}.png"
    _save(fig, path)
    return path


def _fmt(x: Any, unit: str = "") -> str:
    if isinstance(x, float):
        if math.isnan(x):
            return "–"
        if math.isinf(x):
            return "> t_max"
        return f"{x:.1f}{unit}"
    return str(x)


def _md_table(frame: pd.DataFrame, columns: list[str]) -> list[str]:
    """A Markdown table; p-values (``p``, ``p_*``) to 3 significant digits, other numbers to 0.1."""

    def cell(r: pd.Series, c: str) -> str:
        x = r[c]
        if (c == "p" or c.startswith("p_")) and isinstance(x, float) and math.isfinite(x):
            return f"{x:.3g}"
        return _fmt(x)

    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for _, r in frame.iterrows():
        lines.append("| " + " | ".join(cell(r, c) for c in columns) + " |")
    return lines


def write(study: Study, out: str | Path) -> list[Path]:
    """Write ``levels.csv``, ``comparisons.csv``, the figures and ``summary.md``."""
    out = Path(out)
    levels = level_table(study, out)
    comp = comparison_table(study, out)
    written = [out / "levels.csv", out / "comparisons.csv"]
    atomic_write(written[0], lambda f: levels.to_csv(f, index=False))
    atomic_write(written[1], lambda f: comp.to_csv(f, index=False))
    names = {p.name for p in study.parts}
    if "range_loss" in names:
        written.append(
            heatmap(study, out, "range_loss", "time_to_coverage_99", "radio.loss", "radio.range")
        )
    written += [coverage_curves(study, out, p) for p in ("profiles", "claims") if p in names]
    lines = [f"# Study: {study.name}", ""]
    power = out / "power.csv"
    if power.is_file():
        plan = pd.read_csv(power).drop_duplicates(["part", "team"])
        lines += ["## Replications chosen", ""]
        lines += _md_table(plan, ["part", "team", "replications", "wall_per_run"])
        lines.append("")
    for part in study.parts:
        lines += [f"## {part.name}", ""]
        if part.question:
            lines += [part.question, ""]
        sub = levels[levels["part"] == part.name]
        lines += _md_table(
            sub,
            [
                "team",
                "level",
                "metric",
                "runs",
                "reached",
                "km_median",
                "restricted_mean",
                "ci_low",
                "ci_high",
            ],
        )
        lines.append("")
        c = comp[comp["part"] == part.name] if not comp.empty else comp
        if not c.empty:
            lines += ["Differences against the reference (Holm-adjusted per family):", ""]
            lines += _md_table(
                c,
                [
                    "team",
                    "metric",
                    "level",
                    "reference",
                    "design",
                    "diff",
                    "ci_low",
                    "ci_high",
                    "p_holm",
                    "mde",
                ],
            )
            lines.append("")
    held = out / "tuning" / "holdout.csv"
    if held.is_file():
        lines += ["## tuning", ""]
        lines += [
            "Q3: the best recalculation settings of each search against the paper's defaults "
            "on held-out seeds (paired; Holm over the profiles; `tuning/summary.md`):",
            "",
        ]
        lines += _md_table(
            pd.read_csv(held),
            [
                "profile",
                "best",
                "n",
                "defaults_mean",
                "best_mean",
                "difference",
                "holm_ci_low",
                "holm_ci_high",
                "p_holm",
            ],
        )
        lines.append("")
    atomic_write(out / "summary.md", lambda f: f.write("\n".join(lines) + "\n"))
    written.append(out / "summary.md")
    return written
