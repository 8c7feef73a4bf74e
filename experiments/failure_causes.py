"""Why a non-convex scene's run left obstacle cells unknown: a diagnosis from the ground truth.

Usage::

    python experiments/failure_causes.py --runs L:8,plus:9,blob:0 [--t-max 400] [--set K=V ...]
    python experiments/failure_causes.py --families plus,blob --seeds 10 [--first-seed 0]

Runs each scene of ``experiments/nonconvex_scenes.py`` (run seed = scene seed,
as ``identification.py`` does) and, for every obstacle with inside cells still
unknown at the end, splits those cells by what an *ideal* team could have
measured (this reads the ground truth, so it is a diagnosis, never part of
the method):

- ``sensable``: within r_s of a reachable point; a teammate could still have
  sensed them (exploration left them).
- ``closable``: enclosed by the **measurable boundary**
  (:mod:`des_swarm.model.measurable`): every closest point of the obstacle,
  within r_s, from a reachable position (a lattice of ``--lattice`` points
  per cell side whose clearance is at least d_o), joined as the agents join
  theirs (``recognition.enclosure_max_gap``), plus the chord of every
  concave corner of the polygon whose two sides both hold a measured foot,
  joined between the feet nearest the corner, when one reachable position
  has both and the corner within r_s (the kite of
  ``des_swarm.model.enclosure.corner_chord``). Such cells a team could fill
  with the method's own joins; leaving them is a miss of the trajectories
  (no agent took the samples a corner's chord needs).
- ``open``: neither: the ``unclosable inside`` of
  :func:`des_swarm.model.measurable.unclosable_inside`. The measurable
  boundary has a gap there that this adjacent-sides rule does not close. It
  is *not* a proof that no method could: the agents' chords also join sides
  that are not adjacent (the lines of two sides of a curved bay), and they
  close blobs that this rule leaves open (seen: blob seed 1, 313 cells).

One line per obstacle left; a benchmark-style diagnosis, not a test.
"""

from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import des_swarm as ds
from des_swarm.config import from_dict, parse_overrides
from des_swarm.model.measurable import measurable_closure, measurable_points, reachable_positions
from des_swarm.model.reachability import unsensable_in
from des_swarm.model.world import World

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))
import nonconvex_scenes  # noqa: E402


def diagnose(job: tuple[str, int, dict, int]) -> list[dict]:
    """One run; one row per obstacle with unknown inside cells."""
    family, seed, overrides, lattice = job
    cfg = from_dict(nonconvex_scenes.scenario(family, seed)).replace(overrides)
    r = ds.run(cfg, seed=seed)
    world = World(cfg.world)
    d_o, r_s = cfg.control.d_o, cfg.sensing.r_s
    starts = r.track_p[0]
    unsensed = unsensable_in(world, d_o, r_s, starts)
    positions = reachable_positions(world, d_o, starts, lattice)
    measured = measurable_points(world, positions, r_s)
    owner = world.obstacle_cells()
    team = r.maps["team"]
    rows = []
    for k, ob in enumerate(cfg.world.obstacles):
        unknown = (team == 0) & (owner == k)
        if not unknown.any():
            continue
        closed, n_chords = measurable_closure(
            world, k, positions, measured[k], cfg.recognition.enclosure_max_gap, r_s
        )
        rows.append(
            {
                "family": family,
                "seed": seed,
                "obstacle": k,
                "vertices": len(ob.vertices) if ob.kind == "polygon" else 0,
                "unknown": int(unknown.sum()),
                "sensable": int((unknown & ~unsensed).sum()),
                "closable": int((unknown & unsensed & closed).sum()),
                "open": int((unknown & unsensed & ~closed).sum()),
                "corner_chords": n_chords,
                "free_left": int(((team == 0) & (world.truth == 1) & ~unsensed).sum()),
            }
        )
    return rows


def main() -> None:
    """Diagnose the chosen runs and print one row per obstacle left."""
    import pandas as pd

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", help="FAMILY:SEED,... (e.g. L:8,plus:9)")
    ap.add_argument("--families", help="comma-separated families: every seed of each")
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--t-max", type=float, default=400.0)
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    ap.add_argument("--lattice", type=int, default=2, help="reachable points per cell side")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    overrides = {"sim.t_max": args.t_max, **parse_overrides(args.overrides)}
    if args.runs:
        try:
            pairs = nonconvex_scenes.parse_runs(args.runs)
        except ValueError as e:
            ap.error(str(e))
    elif args.families:
        seeds = range(args.first_seed, args.first_seed + args.seeds)
        pairs = [(f, s) for f in args.families.split(",") for s in seeds]
    else:
        ap.error("give --runs or --families")
    jobs = [(f, s, overrides, args.lattice) for f, s in pairs]
    with ProcessPoolExecutor(args.workers) as pool:
        rows = [row for rs in pool.map(diagnose, jobs) for row in rs]
    if not rows:
        print("no obstacle cell left unknown in these runs")
        return
    print(pd.DataFrame(rows).to_string(index=False))


if __name__ == "__main__":
    main()
