"""What the current agents do on non-convex scenes, and what the enclosure fill would add.

Usage:
    python experiments/nonconvex_probe.py [--families L U T plus star blob mixed]
        [--seeds 0] [--t-max 400] [--max-gap 2 inf] [--set KEY=VALUE ...]
    [--out DIR | --from-runs DIR]

Runs the unchanged simulation (recognition and circumnavigation on, the
defaults) on scenes of experiments/nonconvex_scenes.py and prints, per run:
coverage of the free cells an agent can sense (the reachable free cells),
unreachable free cells (des_swarm.model.reachability), false cells filled by
recognition, recall of the non-convex obstacles' insides, how often agents
started circumnavigating, and the share of samples an agent spent within
d_tan of a non-convex obstacle. Then, offline on the final team map, what
des_swarm.model.enclosure would fill: from the occupied cells alone, and with
the agents' closest-point traces (reconstructed from the recorded tracks,
one point per metrics sample) joined where steps are at most --max-gap (one
column group per value; ``inf`` joins every step of a visit). With --out,
each run's directory (map.png etc.) is written there; --from-runs DIR
analyses such directories again without simulating.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
from pathlib import Path

import numpy as np

import des_swarm as ds
from des_swarm.model.enclosure import enclosure_fill, trace_cells
from des_swarm.model.reachability import unreachable_free_in
from des_swarm.model.world import WALL, World

_spec = importlib.util.spec_from_file_location(
    "nonconvex_scenes", Path(__file__).with_name("nonconvex_scenes.py")
)
scenes = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(scenes)


def traces(world: World, track: np.ndarray, r_s: float, max_gap: float) -> np.ndarray:
    """Cells of each agent's closest-point traces of the obstacles, short steps joined."""
    barrier = np.zeros(world.grid.shape, dtype=bool)
    for i in range(track.shape[1]):
        c = world.contacts(track[:, i], cutoff=r_s)
        for k in np.flatnonzero(c.ident != WALL):
            seen = c.distance[:, k] < r_s
            # Each visit is its own trace: do not join the last point of one to the next.
            runs = np.split(
                np.flatnonzero(seen), np.flatnonzero(np.diff(np.flatnonzero(seen)) > 1) + 1
            )
            for run in runs:
                if len(run):
                    barrier |= trace_cells(c.point[run, k], world.grid, max_gap)
    return barrier


def probe(family: str, seed: int, overrides: dict, gaps: list[float], out: Path | None) -> dict:
    """Run one scene with the current code (and any overrides) and analyse it."""
    cfg = scenes.config(family, seed).replace(overrides)
    r = ds.run(cfg, seed=seed)
    if out is not None:
        ds.write_run(r, out / f"{family}_{seed}")
    starts = [e.obstacle for e in r.events if e.kind == "circumnavigation_start"]
    row = analyse(cfg, r.maps["team"], r.track_p, starts, r.summary, gaps)
    return {"family": family, "seed": seed} | row


def reread(run: Path, gaps: list[float]) -> dict:
    """Analyse a run directory written by ``--out`` (config.toml, maps.npz, tracks.csv, ...)."""
    cfg = ds.load(run / "config.toml")
    team = np.load(run / "maps.npz")["team"]
    tracks = np.genfromtxt(run / "tracks.csv", delimiter=",", names=True)
    n = int(tracks["agent"].max()) + 1
    track = np.column_stack([tracks["x"], tracks["y"]]).reshape(-1, n, 2)
    events = np.genfromtxt(run / "events.csv", delimiter=",", names=True, dtype=None, encoding=None)
    starts = [int(e["obstacle"]) for e in events if e["kind"] == "circumnavigation_start"]
    summary = json.loads((run / "summary.json").read_text())
    family, _, seed = run.name.rpartition("_")
    return {"family": family, "seed": int(seed)} | analyse(cfg, team, track, starts, summary, gaps)


def analyse(
    cfg: ds.Config,
    team: np.ndarray,
    track: np.ndarray,
    starts: list[int],
    summary: dict,
    gaps: list[float],
) -> dict:
    """The probe's columns for one run (track: (samples, agents, 2))."""
    world = World(cfg.world)
    truth = world.truth
    which = world.obstacle_cells()
    unreach = unreachable_free_in(world, cfg.control.d_o, cfg.sensing.r_s, track[0])
    reach_free = (truth == 1) & ~unreach
    nonconvex = [k for k in range(min(2, world.n_obstacles))]  # the scene's first two
    inside_nc = np.isin(which, nonconvex)
    fill0 = enclosure_fill(team)
    # Share of samples an agent spent within d_tan of a non-convex obstacle.
    d_tan = cfg.circumnavigation.d_tan
    near = 0
    for i in range(track.shape[1]):
        dist = world.contacts(track[:, i]).distance[:, nonconvex]
        near += int((dist.min(axis=1) < d_tan).sum())
    row = {
        "reach_cov": float((team[reach_free] != 0).mean()),
        "left": int((team[reach_free] == 0).sum()),
        "unreach": int(unreach.sum()),
        "false": int(summary["fill_false_cells"]),
        "nc_recall": float((team[inside_nc] == -1).mean()),
        "recog": sum(summary[f"obstacle_{k}_recognised_at"] is not None for k in nonconvex),
        "starts": sum(k in nonconvex for k in starts),
        "near": near / track.shape[0] / track.shape[1],
        "fill_occ": int(fill0.sum()),
        "false_occ": int((fill0 & (truth == 1)).sum()),
    }
    for gap in gaps:
        fill = enclosure_fill(team, traces(world, track, cfg.sensing.r_s, gap))
        row[f"fill_g{gap:g}"] = int(fill.sum())
        row[f"false_g{gap:g}"] = int((fill & (truth == 1)).sum())
        row[f"recall_g{gap:g}"] = float(((team == -1) | fill)[inside_nc].mean())
    return row


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--families", nargs="+", default=list(scenes.FAMILIES))
    ap.add_argument("--seeds", nargs="+", type=int, default=[0])
    ap.add_argument("--t-max", type=float, default=400.0)
    ap.add_argument(
        "--max-gap", type=float, nargs="+", default=[2.0], help="longest trace steps joined (m)"
    )
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--out", type=Path, help="write each run's directory here")
    ap.add_argument("--from-runs", type=Path, help="analyse the run directories written by --out")
    args = ap.parse_args(argv)
    overrides = {"sim.t_max": args.t_max} | ds.config.parse_overrides(args.set)
    if args.from_runs is not None:
        rows = (reread(d, args.max_gap) for d in sorted(args.from_runs.iterdir()) if d.is_dir())
    else:
        rows = (
            probe(f, s, overrides, args.max_gap, args.out)
            for f in args.families
            for s in args.seeds
        )
    for k, row in enumerate(rows):
        if k == 0:
            print(" ".join(f"{c:>11}" for c in row))
        print(
            " ".join(f"{v:>11.3f}" if isinstance(v, float) else f"{v:>11}" for v in row.values()),
            flush=True,
        )


if __name__ == "__main__":
    main()
