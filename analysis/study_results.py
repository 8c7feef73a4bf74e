"""docs/results.md from a study folder: tables, figures and the answers, with their numbers.

Usage::

    des-swarm study --out runs/study                       # the full study (about an hour)
    python analysis/study_results.py runs/study --out docs/results.md

The figures are copied next to the page, into a folder of its name
(``docs/results/``). Every sentence of the answers is computed from
``levels.csv``, ``comparisons.csv`` and ``power.csv``, whose conventions are
those of :mod:`des_swarm.study.study_report`; nothing is typed in by hand.
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import tomllib
from pathlib import Path

import pandas as pd

PROFILE_ORDER = ["ideal", "good", "fair", "poor", "bad"]


def _f(x: float, unit: str = " s") -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "–"
    if isinstance(x, float) and math.isinf(x):
        return "> t_max"
    return f"{x:.3f}" if unit == "" else f"{x:.1f}{unit}"


def _ci(row: pd.Series, unit: str = " s") -> str:
    if row.get("all_censored", False):
        return f"≥ {_f(row['restricted_mean'], unit)} (all censored, no CI)"
    lo, hi = row["ci_low"], row["ci_high"]
    bound = [_f(v, unit).removesuffix(unit) if unit else _f(v, "") for v in (lo, hi)]
    return f"{_f(row['restricted_mean'], unit)} [{bound[0]}, {bound[1]}]"


def _diff(row: pd.Series) -> str:
    return (
        f"{row['diff']:+.1f} s [{row['ci_low']:+.1f}, {row['ci_high']:+.1f}] "
        f"({row['design']}, Holm p = {row['p_holm']:.3g}, n = {int(row['n'])})"
    )


def level_tables(levels: pd.DataFrame) -> list[str]:
    """One Markdown table per part: each team, level and metric."""
    lines = []
    for part, sub in levels.groupby("part", sort=False):
        lines += [f"### {part}", ""]
        lines += [
            "| team | level | metric | runs | reached | KM median | mean restricted to t_max "
            "[95 % CI] |",
            "|---|---|---|---|---|---|---|",
        ]
        for _, r in sub.iterrows():
            is_cov = r["metric"].startswith("coverage_at_")
            unit = "" if is_cov else " s"
            reached = "–" if is_cov else f"{100 * r['reached']:.0f} %"
            lines.append(
                f"| {r['team']} | {r['level']} | {r['metric']} | {r['runs']} | {reached} | "
                f"{'–' if is_cov else _f(r['km_median'])} | {_ci(r, unit)} |"
            )
        lines.append("")
    return lines


def answer_cooperation(comp: pd.DataFrame, metric: str) -> list[str]:
    """Q2: per team, the first radio profile that does no better than no radio."""
    vs = comp[(comp["part"] == "profiles") & (comp["against"] == "radio=none")]
    vs = vs[vs["metric"] == metric]
    lines = []
    for team, sub in vs.groupby("team"):
        by = {r["level"].split("=", 1)[1]: r for _, r in sub.iterrows()}
        stop = None
        for name in PROFILE_ORDER:
            r = by.get(name)
            if r is None:
                continue
            pays = r["significant"] and r["diff"] < 0
            if not pays:
                stop = (name, r)
                break
        if stop is None:
            worst = by.get(PROFILE_ORDER[-1])
            lines.append(
                f"- **{team} agents**: every profile, down to `bad`, beats no radio on {metric}"
                + (f" (`bad` − none: {_diff(worst)})." if worst is not None else ".")
            )
        elif stop[0] == PROFILE_ORDER[0]:
            name, r = stop
            lines.append(
                f"- **{team} agents**: not even `{name}` beats no radio detectably: "
                f"{name} − none = "
                f"{_diff(r)}; minimum detectable effect {r['mde']:.1f} s "
                f"({100 * r['mde_share']:.0f} % of the no-radio mean). More replications needed."
            )
        else:
            name, r = stop
            lines.append(
                f"- **{team} agents**: cooperation stops paying at `{name}`: {name} − none = "
                f"{_diff(r)}; minimum detectable effect {r['mde']:.1f} s "
                f"({100 * r['mde_share']:.0f} % of the no-radio mean)."
            )
    return lines


def answer_radio(comp: pd.DataFrame, part: str, metric: str) -> list[str]:
    """Q1: per team, the largest effect of a radio parameter against the base level."""
    sub = comp[(comp["part"] == part) & (comp["against"] == "base") & (comp["metric"] == metric)]
    lines = []
    for team, s in sub.groupby("team"):
        worst = s.loc[s["diff"].idxmax()]
        sig = s[s["significant"]]
        lines.append(
            f"- **{team} agents**: worst level `{worst['level']}`: {_diff(worst)}; "
            f"{len(sig)} of {len(s)} levels differ significantly from `{worst['reference']}`"
            + ("" if len(sig) else f" (minimum detectable effect about {s['mde'].median():.1f} s)")
            + "."
        )
    return lines


def answer_recalc(comp: pd.DataFrame, metric: str) -> list[str]:
    """Q3: per team and radio, which criteria matter (Holm-adjusted against all criteria on).

    A level whose runs are identical to the reference's, seed for seed (difference
    and its sd both 0), changed no decision: that criterion never acts alone there.
    """
    sub = comp[(comp["part"] == "recalc") & (comp["against"] == "recalc=all")]
    sub = sub[sub["metric"] == metric]
    lines = []
    for (team, radio), s in sub.groupby(
        [sub["team"], sub["level"].str.extract(r"radio=(\w+)")[0]], sort=False
    ):
        same = s[(s["diff"] == 0) & (s["sd"] == 0)]
        rest = s.drop(same.index)
        sig = rest[rest["significant"]]
        names = ", ".join(f"`{r['level'].split(',')[0].split('=')[1]}`" for _, r in same.iterrows())
        tail = f"; identical runs, seed for seed, with {names}" if len(same) else ""
        if sig.empty:
            lines.append(
                f"- **{team} agents, radio `{radio}`**: no criterion matters detectably "
                f"(largest |difference| {rest['diff'].abs().max():.1f} s; minimum detectable "
                f"effect about {rest['mde'].median():.1f} s){tail}."
            )
        else:
            parts = [f"`{r['level'].split(',')[0]}` {_diff(r)}" for _, r in sig.iterrows()]
            lines.append(f"- **{team} agents, radio `{radio}`**: " + "; ".join(parts) + f"{tail}.")
    return lines


def answer_tuning(out: Path) -> list[str]:
    """Q3, second half: the tuned settings against the defaults on held-out seeds."""
    path = out / "tuning" / "holdout.csv"
    if not path.is_file():
        return ["- (the study ran no tuning)"]
    held = pd.read_csv(path)
    spec = tomllib.loads((out / "tuning" / "tuning.toml").read_text())
    unit = " s" if spec["objective"].startswith("time_to") else ""
    lines = [f"Objective `{spec['objective']}`, {spec['replications']} search seeds per trial:", ""]
    for _, r in held.iterrows():
        if r["best"] == "defaults":
            lines.append(
                f"- radio `{r['profile']}`: the search found nothing better than the defaults."
            )
            continue
        verdict = (
            "better than the defaults"
            if r["holm_significant"] and r["difference"] < 0
            else "worse than the defaults"
            if r["holm_significant"]
            else "no detectable difference from the defaults"
        )
        lines.append(
            f"- radio `{r['profile']}`: best of the search `{r['best']}`; on {int(r['n'])} "
            f"held-out seeds {r['best_mean']:.1f}{unit} against {r['defaults_mean']:.1f}{unit}, "
            f"difference {r['difference']:+.1f}{unit}, Holm interval "
            f"[{r['holm_ci_low']:+.1f}, {r['holm_ci_high']:+.1f}] at level "
            f"{r['holm_level']:.3f} (Holm p = {r['p_holm']:.3g}): {verdict}."
        )
    return lines


def common_random_numbers(plan: pd.DataFrame, comp: pd.DataFrame) -> list[str]:
    """Whether shared seeds reduced variance: the pilot's sd ratio and the designs used."""
    ratio = (plan["sd_paired"] / plan["sd_unpaired"]).replace([math.inf, -math.inf], math.nan)
    ratio = ratio.dropna()
    used = comp["design"].value_counts()
    paired, total = int(used.get("paired", 0)), int(used.sum())
    if ratio.empty or total == 0:
        return ["- (no comparison to judge by)"]
    gain = 1 - (ratio.median() / math.sqrt(2)) ** 2  # share of the variance saved by pairing
    verdict = (
        "Shared seeds reduce no variance here"
        if gain < 0.2
        else f"Shared seeds cut the variance of a difference by about {100 * gain:.0f} %"
    )
    return [
        f"- {verdict} (median ratio sd of paired differences / pooled sd of the arms "
        f"{ratio.median():.2f} over {len(ratio)} pilot comparisons; independent runs give "
        f"sqrt(2) = 1.41, and pairing pays only below that).",
        f"- Each comparison reports the narrower of the paired and Welch intervals: paired "
        f"in {paired} of {total} comparisons, Welch in the other {total - paired}.",
    ]


def answer_claims(out: Path) -> list[str]:
    """The paper's Figs. 6-7, from the claims part's runs."""
    path = out / "claims" / "n3" / "runs.csv"
    if not path.is_file():
        return ["- (the study ran no `claims` part)"]
    runs = pd.read_csv(path)
    lines = []
    for level, g in runs.groupby("level", sort=False):
        done = g["completed"].astype(str).str.lower().eq("true").mean()
        cov = g["coverage"].mean()
        rec = [c for c in g.columns if c.startswith("obstacle_") and c.endswith("_recognised_at")]
        times = ", ".join(
            f"{c.split('_')[1]}: "
            + (f"{g[c].median():.1f} s" if g[c].notna().any() else "never recognised")
            for c in rec
        )
        lines.append(
            f"- `{level}`: {done:.2f} of the runs identify every cell; final coverage "
            f"{cov:.3f} on average; median first recognition per obstacle: {times or '–'}."
        )
    return lines


def main() -> int:
    """Write the results page."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir", type=Path, help="a study folder (des-swarm study --out DIR)")
    ap.add_argument("--out", type=Path, default=Path("docs/results.md"))
    ap.add_argument("--metric", default="time_to_coverage_99", help="the metric of the answers")
    args = ap.parse_args()
    levels = pd.read_csv(args.dir / "levels.csv")
    comp = pd.read_csv(args.dir / "comparisons.csv")
    plan = pd.read_csv(args.dir / "power.csv")
    timing = json.loads((args.dir / "timing.json").read_text())
    figdir = args.out.with_suffix("")  # docs/results.md -> docs/results/
    figdir.mkdir(parents=True, exist_ok=True)
    figs = []
    for png in sorted(args.dir.glob("*.png")):
        shutil.copy(png, figdir / png.name)
        figs.append(png.name)
    chosen = plan.drop_duplicates(["part", "team"])
    runs = pd.concat(
        [
            pd.read_csv(p, usecols=["git_commit", "git_dirty"])
            for p in args.dir.glob("*/n*/runs.csv")
        ]
    )
    commits = ", ".join(f"`{str(c)[:10]}`" for c in sorted(runs["git_commit"].dropna().unique()))
    dirty = " (with uncommitted changes)" if runs["git_dirty"].astype(str).eq("True").any() else ""
    parts_min = timing.get("parts_s", timing["wall_s"]) / 60
    lines = [
        "# Results: how communication shapes cooperative exploration",
        "",
        f"Generated by `python analysis/study_results.py {args.dir}` from `des-swarm study` "
        f"({'quick' if timing.get('quick') else 'full'} study, wall time "
        f"{timing['wall_s'] / 60:.1f} min on {timing['workers']} workers: "
        f"{parts_min:.1f} min for the parts, the rest for the tuning), "
        f"code at commit {commits or 'unknown'}{dirty}.",
        "",
        "## Replications and power",
        "",
        "| part | team | replications | run wall time (s) | largest n needed for a 5 % effect |",
        "|---|---|---|---|---|",
    ]
    for _, r in chosen.iterrows():
        need = plan[(plan["part"] == r["part"]) & (plan["team"] == r["team"])]["n_needed"].max()
        lines.append(
            f"| {r['part']} | {r['team']} | {r['replications']} | {r['wall_per_run']:.1f} | "
            f"{need:.0f} |"
        )
    lines += ["", "**Common random numbers.**", "", *common_random_numbers(plan, comp)]
    lines += ["", "## Answers", "", "**Q1. Range, bit rate, latency and loss.**", ""]
    for part in ("profiles", "range_loss", "bitrate_latency"):
        found = answer_radio(comp, part, args.metric) or ["- (not run in this study)"]
        lines += [f"*{part}*:", "", *found, ""]
    lines += [
        "**Q2. Where cooperation stops paying.**",
        "",
        *answer_cooperation(comp, args.metric),
        "",
    ]
    lines += [
        "**Q3. Which recalculation criteria matter.**",
        "",
        *(answer_recalc(comp, args.metric) or ["- (not run in this study)"]),
        "",
        "*tuning* (the search re-run, best settings on held-out seeds):",
        "",
        *answer_tuning(args.dir),
        "",
    ]
    lines += ["**The paper's claims (Figs. 6-7).**", "", *answer_claims(args.dir), ""]
    lines += ["## Figures", ""] + [f"![{f}]({figdir.name}/{f})" for f in figs] + [""]
    lines += ["## Tables", "", *level_tables(levels)]
    args.out.write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
