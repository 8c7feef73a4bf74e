"""Completion rates with intervals, and paired comparisons, from identification runs.

Usage::

    python analysis/identification_tables.py rates A.csv [B.csv ...] [--goal 0.95]
    python analysis/identification_tables.py paired BASE.csv NEW.csv

The CSVs are the per-run rows of ``experiments/identification.py --families
... --csv FILE``. ``rates`` pools the files' runs by family: completed runs,
the share with its Wilson 95 % interval (:func:`des_swarm.study.stats.wilson`),
for strict and determinable completion, and where the goal stands against the
interval (``below``: the whole interval is under it). ``paired`` matches the
runs of two files by family and scene seed (the same scenes, run with two
settings): per family and in all, the completions of each, the runs gained
and lost, the exact McNemar p-value (:func:`des_swarm.study.stats.mcnemar_p`),
the free cells left, false cells and the safety minima, and over the pairs that
identify every determinable cell under both settings the median time to do so
under each, the median of the paired differences (new - base) and the
Wilcoxon signed-rank p-value (:func:`des_swarm.study.stats.wilcoxon_p`).
Written against the library's public API only.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from des_swarm.study import stats

MEASURES = {"completed": "strict", "completed_determinable": "determinable"}
OPTIONAL = {"completed_closable": "closable"}
"""Measures of newer CSVs (from 2026-12-21 on): pooled when every file has the column."""


def measures(df: pd.DataFrame) -> dict[str, str]:
    """The measures every run of ``df`` has: the two required, and the optional ones present."""
    extra = {c: n for c, n in OPTIONAL.items() if c in df and df[c].notna().all()}
    return {**MEASURES, **extra}


def read(paths: list[Path]) -> pd.DataFrame:
    """The runs of every file, with the file they came from."""
    frames = []
    for path in paths:
        try:
            df = pd.read_csv(path)
        except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError) as e:
            raise SystemExit(f"{path}: cannot be read as a CSV ({type(e).__name__}: {e})") from None
        missing = {"family", "seed", *MEASURES} - set(df.columns)
        if missing:
            raise SystemExit(f"{path}: not an identification CSV (no column {sorted(missing)})")
        frames.append(df.assign(file=path.name))
    return pd.concat(frames, ignore_index=True)


def rates(df: pd.DataFrame, goal: float) -> pd.DataFrame:
    """One row per family (and 'all'): runs, completions, shares and Wilson intervals."""
    rows = []
    groups = [*df.groupby("family", sort=False), ("all", df)]
    for family, g in groups:
        row = {"family": family, "runs": len(g)}
        for col, name in measures(df).items():
            k = int(g[col].sum())
            share, lo, hi = stats.wilson(k, len(g))
            row[f"{name}"] = f"{k}/{len(g)}"
            row[f"{name}_share"] = share
            row[f"{name}_ci95"] = f"{100 * lo:.0f}-{100 * hi:.0f} %"
            row[f"{name}_vs_goal"] = "below" if hi < goal else ("above" if lo > goal else "open")
        rows.append(row)
    return pd.DataFrame(rows)


def paired(base: pd.DataFrame, new: pd.DataFrame) -> pd.DataFrame:
    """One row per family (and 'all'): the two settings on the same scenes and seeds."""
    keys = ["family", "seed"]
    for name, df in (("base", base), ("new", new)):
        dup = df.duplicated(keys)
        if dup.any():
            raise SystemExit(f"{name}: family and seed repeat ({df[dup][keys].values.tolist()})")
    m = base.merge(new, on=keys, suffixes=("_base", "_new"), validate="one_to_one")
    if m.empty:
        raise SystemExit("the two files share no (family, seed): nothing to pair")
    shared = {c: n for c, n in measures(base).items() if c in measures(new)}
    rows = []
    for family, g in [*m.groupby("family", sort=False), ("all", m)]:
        row = {"family": family, "pairs": len(g)}
        for col, name in shared.items():
            a, b = g[f"{col}_base"].astype(bool), g[f"{col}_new"].astype(bool)
            up, down = g[~a & b], g[a & ~b]
            row[f"{name}_base"] = int(a.sum())
            row[f"{name}_new"] = int(b.sum())
            row[f"{name}_up"] = _runs(up, family)
            row[f"{name}_down"] = _runs(down, family)
            row[f"{name}_p"] = stats.mcnemar_p(len(up), len(down))
        if "time_to_determinable_base" in g:
            done = g["completed_determinable_base"].astype(bool)
            both = g[done & g["completed_determinable_new"].astype(bool)]
            t0, t1 = both["time_to_determinable_base"], both["time_to_determinable_new"]
            row["time_pairs"] = len(both)
            row["time_base_median_s"] = float(t0.median())
            row["time_new_median_s"] = float(t1.median())
            row["time_diff_median_s"] = float((t1 - t0).median())
            row["time_p"] = stats.wilcoxon_p(t1 - t0)
        for col in ("unknown_free", "false_cells"):
            if f"{col}_base" in g:
                row[f"{col}_base"] = int(g[f"{col}_base"].sum())
                row[f"{col}_new"] = int(g[f"{col}_new"].sum())
        for col in ("min_obstacle_distance", "min_agent_distance"):
            if f"{col}_base" in g:
                row[f"{col}_base"] = float(g[f"{col}_base"].min())
                row[f"{col}_new"] = float(g[f"{col}_new"].min())
        rows.append(row)
    return pd.DataFrame(rows)


def _runs(g: pd.DataFrame, family: str) -> str:
    """The runs of ``g`` as 'seed, ...' (within a family) or 'family seed, ...' (all)."""
    if family != "all":
        return ", ".join(str(s) for s in g["seed"]) or "-"
    return ", ".join(f"{f} {s}" for f, s in zip(g["family"], g["seed"], strict=True)) or "-"


def main() -> int:
    """Print the table asked for."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    r = sub.add_parser("rates", help="completion by family with Wilson intervals")
    r.add_argument("csv", nargs="+", type=Path)
    r.add_argument("--goal", type=float, default=0.95, help="the completion goal (share)")
    p = sub.add_parser("paired", help="two settings on the same scenes and seeds")
    p.add_argument("base", type=Path)
    p.add_argument("new", type=Path)
    args = parser.parse_args()
    with pd.option_context("display.width", 250, "display.max_columns", 40):
        if args.command == "rates":
            if not 0.0 < args.goal < 1.0:
                parser.error(f"--goal = {args.goal}: a share strictly between 0 and 1")
            print(rates(read(args.csv), args.goal).round(3).to_string(index=False))
        else:
            table = paired(read([args.base]), read([args.new]))
            print(table.round(3).to_string(index=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
