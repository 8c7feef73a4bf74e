"""Recognition on the shipped scenarios: what is recognised, how long it takes, any failure.

Usage: python experiments/identification.py [SCENARIO.toml ...] [--seeds 5] [--t-max 200]
       [--set KEY=VALUE ...] [--workers 2]
       python experiments/identification.py --families paper,convex,crowded,near_walls
       [--seeds 10] [--first-seed 0] [--t-max 400] [--set KEY=VALUE ...] [--workers 2]
       [--csv rows.csv] [--extent 100] [--nonconvex 2] [--convex 2]
       python experiments/identification.py --runs U:36,U:133,mixed:11 [--t-max 400] ...

With ``--families`` (names from ``experiments/scenes.py``, or the non-convex
``L, U, T, plus, star, blob, mixed`` of ``experiments/nonconvex_scenes.py``),
every seed draws a fresh scene of that family and runs it once with the same
seed (``--runs FAMILY:SEED,...`` runs chosen scenes only, e.g. the failures
of an earlier table); the table has one row per family: completion (100 % identification of
the reachable cells within t_max: every cell but the free ones no agent can
sense), median and max time to it over the completed runs, false cells (filled
cells whose centre is free, summed), recall (share of obstacle cells marked
occupied: mean and minimum; and the smallest of any one obstacle), and the
unreachable free cells; known_nonconvex is the share of the non-convex insides known
(occupied, or identified by sensing within r_s, Sec. 4.2). Completion_determinable
also sets aside the undeterminable inside cells (obstacle cells no agent can sense
that share an unsensed region with unreachable free ones: the walls of a deep notch
narrower than 2 d_o, which nothing sensed locates; des_swarm.model.reachability),
with its own median and max time. Completion_closable sets aside, on top, the
unclosable inside cells (obstacle cells no agent can sense that the measurable
boundary, every closest point from a reachable position joined by the method's
rules, does not enclose: des_swarm.model.measurable, a bound rather than a proof),
with its median time. The failed runs are listed with what was left unknown.

Default scenarios: experiments/paper.toml and experiments/scenarios/*.toml. Prints one
row per scenario and obstacle: kind, how many seeds recognised it, median time of the
first recognition, recall of its inside (share marked occupied), and per scenario the
runs that reached 100 % coverage, their median time, and the precision of every fill
against the ground truth.

Completion carries its Wilson 95 % interval. The per-run rows (``--csv``,
written atomically) record the settings of each run (``overrides``);
``analysis/identification_tables.py`` pools them into rates by family, or pairs
two files run on the same scenes with two settings.
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

import des_swarm as ds
from des_swarm.config import from_dict, parse_overrides
from des_swarm.model.polygons import is_convex, signed_area
from des_swarm.results.output import atomic_write
from des_swarm.study.stats import wilson

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))
import nonconvex_scenes  # noqa: E402
import scenes  # noqa: E402

FAMILY_NAMES = (*scenes.FAMILIES, *nonconvex_scenes.FAMILIES)


def scene_data(family: str, seed: int, **size) -> dict:
    """Scenario data of a family of ``experiments/scenes.py`` or ``nonconvex_scenes.py``.

    ``size`` (``extent``, ``nonconvex``, ``convex``) goes to
    :func:`nonconvex_scenes.scenario`; the convex families have one size.
    """
    if family in nonconvex_scenes.FAMILIES:
        return nonconvex_scenes.scenario(family, seed, **size)
    return scenes.scene(family, seed)


def _convex(vertices) -> bool:
    v = np.array(vertices, dtype=float)
    return is_convex(v if signed_area(v) > 0 else v[::-1])


def family_run(job: tuple[str, int, dict, int, dict]) -> dict:
    """Run a fresh scene of one family with one seed; one row.

    Completion counts the reachable cells: every cell but the free ones no
    agent can sense (``des_swarm.model.reachability``; none in the convex
    families, whose generators reject such scenes).
    """
    family, seed, overrides, offset, size = job
    cfg = from_dict(scene_data(family, seed, **size)).replace(overrides)
    r = ds.run(cfg, seed=seed + offset)
    s = r.summary
    team, truth = r.maps["team"], r.maps["truth"]
    inside = truth == -1
    unknown = team == 0
    unreachable = s["unreachable_free_cells"]
    undeterminable = s["undeterminable_inside_cells"]
    done = s["reachable_coverage"] >= 1.0
    done_det = s["determinable_coverage"] >= 1.0
    ts = pd.DataFrame(r.timeseries)
    hit = ts.loc[ts["coverage"] >= 1.0 - unreachable / team.size - 1e-9, "t"]
    # The first time the team knew as many cells as there are determinable ones. An
    # undeterminable cell known too (sensed from closer than d_o) counts as well, so
    # this can come before every determinable cell is known: a lower bound.
    hit_det = ts.loc[ts["coverage"] >= 1.0 - (unreachable + undeterminable) / team.size - 1e-9, "t"]
    # The same for the closable cells (also without the unclosable inside; a lower bound).
    unclosable = s["unclosable_inside_cells"]
    done_cl = s["closable_coverage"] >= 1.0
    excused = unreachable + undeterminable + unclosable  # disjoint counts
    hit_cl = ts.loc[ts["coverage"] >= 1.0 - excused / team.size - 1e-9, "t"]
    which = r.config.world.obstacles
    shape_convex = [ob.kind == "circle" or _convex(ob.vertices) for ob in which]
    recalls = [s[f"obstacle_{k}_recall"] for k in range(len(which))]
    concave = [x for x, c in zip(recalls, shape_convex, strict=True) if not c and x is not None]
    knowns = [s[f"obstacle_{k}_known"] for k in range(len(which))]
    known_concave = [
        x for x, c in zip(knowns, shape_convex, strict=True) if not c and x is not None
    ]
    convex = [x for x, c in zip(recalls, shape_convex, strict=True) if c and x is not None]
    left = sorted(
        {
            k
            for k in range(len(which))
            if s[f"obstacle_{k}_known"] is not None and s[f"obstacle_{k}_known"] < 1.0
        }
    )
    return {
        "family": family,
        "seed": seed,
        "run_seed": seed + offset,
        "completed": done,
        "completed_all": s["completed"],
        "time_to_100": float(hit.iloc[0]) if done and len(hit) else None,
        "completed_determinable": done_det,
        "time_to_determinable": float(hit_det.iloc[0]) if done_det and len(hit_det) else None,
        "completed_closable": done_cl,
        "time_to_closable": float(hit_cl.iloc[0]) if done_cl and len(hit_cl) else None,
        "unreachable_free": unreachable,
        "undeterminable_inside": undeterminable,
        "unclosable_inside": unclosable,
        # Unknown cells that are neither unreachable free nor undeterminable.
        "left_determinable": round(
            (1.0 - s["determinable_coverage"]) * (team.size - unreachable - undeterminable)
        ),
        "recall_obstacle_min": min(
            (s[f"obstacle_{k}_recall"] for k in range(len(which))), default=1.0
        ),
        "recall_nonconvex": float(np.mean(concave)) if concave else None,
        "recall_convex": float(np.mean(convex)) if convex else None,
        "known_nonconvex": float(np.mean(known_concave)) if known_concave else None,
        "coverage": s["coverage"],
        "false_cells": s["fill_false_cells"],
        "recall": float((team[inside] == -1).mean()) if inside.any() else 1.0,
        "unknown_free": int((unknown & ~inside).sum()),
        "unknown_inside": int((unknown & inside).sum()),
        "obstacles_left": " ".join(str(k) for k in left),
        # The safety minima over the run (eqs. 9-10): agent to agent, agent to obstacle.
        "min_agent_distance": s["min_agent_distance"],
        "min_obstacle_distance": s["min_obstacle_distance"],
        "wall_time": s["wall_time"],
        # What the run was: the settings on top of the scene (sim.t_max among them).
        "overrides": json.dumps(overrides, sort_keys=True),
    }


def _ci95(done: pd.Series) -> str:
    """The Wilson 95 % interval of a share of runs, in per cent."""
    _, lo, hi = wilson(int(done.sum()), len(done))
    return f"{100 * lo:.0f}-{100 * hi:.0f} %"


def families_table(df: pd.DataFrame) -> pd.DataFrame:
    """One row per family: completion, time to 100 %, false cells, recall."""
    g = df.groupby("family", sort=False)
    return pd.DataFrame(
        {
            "completion": g["completed"].apply(lambda x: f"{x.sum()}/{len(x)}"),
            "completion_ci95": g["completed"].apply(_ci95),
            "median_time_to_100_s": g["time_to_100"].median(),
            "max_time_to_100_s": g["time_to_100"].max(),
            "false_cells": g["false_cells"].sum(),
            "recall_mean": g["recall"].mean(),
            "recall_min": g["recall"].min(),
            "obstacle_recall_min": g["recall_obstacle_min"].min(),
            "recall_convex": g["recall_convex"].mean(),
            "recall_nonconvex": g["recall_nonconvex"].mean(),
            "known_nonconvex": g["known_nonconvex"].mean(),
            "unreachable_free_mean": g["unreachable_free"].mean(),
            "completion_determinable": g["completed_determinable"].apply(
                lambda x: f"{x.sum()}/{len(x)}"
            ),
            "completion_determinable_ci95": g["completed_determinable"].apply(_ci95),
            "median_time_determinable_s": g["time_to_determinable"].median(),
            "max_time_determinable_s": g["time_to_determinable"].max(),
            "undeterminable_inside_mean": g["undeterminable_inside"].mean(),
            "completion_closable": g["completed_closable"].apply(lambda x: f"{x.sum()}/{len(x)}"),
            "completion_closable_ci95": g["completed_closable"].apply(_ci95),
            "median_time_closable_s": g["time_to_closable"].median(),
            "unclosable_inside_mean": g["unclosable_inside"].mean(),
            "wall_s_mean": g["wall_time"].mean(),
        }
    )


def one(job: tuple[str, int, dict]) -> list[dict]:
    """Run one scenario with one seed; one row per obstacle."""
    path, seed, overrides = job
    r = ds.run(ds.load(path, overrides), seed=seed)
    s = r.summary
    rows = []
    for k, ob in enumerate(r.config.world.obstacles):
        rows.append(
            {
                "scenario": Path(path).stem,
                "seed": seed,
                "obstacle": k,
                "kind": ob.kind if ob.kind == "circle" else f"{len(ob.vertices)}-gon",
                "recognised_at": s[f"obstacle_{k}_recognised_at"],
                "recall": s[f"obstacle_{k}_recall"],
                "completed": s["completed"],
                "time_to_100": s["time_to_coverage_100"],
                "coverage": s["coverage"],
                "fill_precision": s["fill_precision"],
                "fill_false_cells": s["fill_false_cells"],
                "min_agent_distance": s["min_agent_distance"],
                "min_obstacle_distance": s["min_obstacle_distance"],
            }
        )
    return rows


def main() -> None:
    """Run the grid and print the tables."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="*")
    ap.add_argument("--seeds", type=int, default=5, help="how many seeds (scenes)")
    ap.add_argument(
        "--first-seed", type=int, default=0, help="the first seed: fresh scenes from seed N on"
    )
    ap.add_argument("--t-max", type=float, default=200.0)
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--csv", help="also write the per-run rows here")
    ap.add_argument("--families", help="comma-separated scene families (experiments/scenes.py)")
    ap.add_argument("--runs", help="chosen scenes instead of --families: FAMILY:SEED,...")
    ap.add_argument(
        "--start-offset",
        type=int,
        default=0,
        help="with --families: run seed = scene seed + this (other starts, same scenes)",
    )
    ap.add_argument("--extent", type=float, help="non-convex families: side of the area (m)")
    ap.add_argument("--nonconvex", type=int, help="non-convex families: non-convex obstacles")
    ap.add_argument("--convex", type=int, help="non-convex families: convex obstacles")
    args = ap.parse_args()
    if args.runs:
        try:
            pairs = nonconvex_scenes.parse_runs(args.runs, FAMILY_NAMES)
        except ValueError as e:
            ap.error(str(e))
        args.families = ",".join(dict.fromkeys(f for f, _ in pairs))
    else:
        pairs = None
    if args.families:
        fams = args.families.split(",")
        overrides = {"sim.t_max": args.t_max, **parse_overrides(args.overrides)}
        seeds = range(args.first_seed, args.first_seed + args.seeds)
        size = {
            k: v
            for k, v in (
                ("extent", args.extent),
                ("nonconvex", args.nonconvex),
                ("convex", args.convex),
            )
            if v is not None
        }
        if size and not set(fams) <= set(nonconvex_scenes.FAMILIES):
            ap.error(f"--extent, --nonconvex and --convex apply to {nonconvex_scenes.FAMILIES}")
        pairs = pairs or [(f, seed) for f in fams for seed in seeds]
        jobs = [(f, seed, overrides, args.start_offset, size) for f, seed in pairs]
        with ProcessPoolExecutor(args.workers) as pool:
            df = pd.DataFrame(list(pool.map(family_run, jobs)))
        if args.csv:
            atomic_write(Path(args.csv), lambda f: df.to_csv(f, index=False))
        with pd.option_context("display.width", 250, "display.max_columns", 30):
            print(families_table(df).round(3).to_string())
            failed = df[~df.completed]
            if len(failed):
                print("\nnot completed:")
                cols = ["family", "seed", "coverage", "unknown_free", "unknown_inside"]
                cols += ["unreachable_free", "undeterminable_inside", "left_determinable"]
                cols += ["unclosable_inside", "completed_closable"]
                print(failed[cols + ["obstacles_left"]].to_string(index=False))
        return
    paths = args.scenarios or [str(HERE / "paper.toml")] + sorted(
        str(p) for p in (HERE / "scenarios").glob("*.toml")
    )
    overrides = {"sim.t_max": args.t_max, **parse_overrides(args.overrides)}
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    jobs = [(p, seed, overrides) for p in paths for seed in seeds]
    with ProcessPoolExecutor(args.workers) as pool:
        df = pd.DataFrame([row for rows in pool.map(one, jobs) for row in rows])
    if args.csv:
        atomic_write(Path(args.csv), lambda f: df.to_csv(f, index=False))
    per_obstacle = df.groupby(["scenario", "obstacle", "kind"]).agg(
        recognised=("recognised_at", lambda x: f"{x.notna().sum()}/{len(x)}"),
        median_first_recognition_s=("recognised_at", "median"),
        recall_mean=("recall", "mean"),
        recall_min=("recall", "min"),
    )
    runs = df.drop_duplicates(["scenario", "seed"])
    per_scenario = runs.groupby("scenario").agg(
        complete=("completed", lambda x: f"{x.sum()}/{len(x)}"),
        median_time_to_100_s=("time_to_100", "median"),
        max_time_to_100_s=("time_to_100", "max"),
        min_coverage=("coverage", "min"),
        fill_precision_min=("fill_precision", "min"),
        false_fill_cells=("fill_false_cells", "sum"),
        min_agent_distance=("min_agent_distance", "min"),
        min_obstacle_distance=("min_obstacle_distance", "min"),
    )
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(per_obstacle.round(3).to_string())
        print()
        print(per_scenario.round(3).to_string())


if __name__ == "__main__":
    main()
