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
- ``closable``: enclosed by the **measurable boundary**: every closest point of
  the obstacle, within r_s, from a reachable position (a lattice of
  ``--lattice`` points per cell side whose clearance is at least d_o), joined
  as the agents join theirs (``recognition.enclosure_max_gap``), plus the
  chord of every concave corner of the polygon whose two sides both hold
  measurable points, joined between the measurable points nearest the
  corner, when one reachable position has both and the corner within r_s
  (the kite of ``des_swarm.model.enclosure.corner_chord``). Such cells a
  team could fill with the method's own joins; leaving them is a miss of
  the trajectories (no agent took the samples a corner's chord needs).
- ``open``: neither. The measurable boundary has a gap there that this
  adjacent-sides rule does not close. It is *not* a proof that no method
  could: the agents' chords also join sides that are not adjacent (the
  lines of two sides of a curved bay), and they close blobs that this rule
  leaves open (seen: blob seed 1, 313 cells).

One line per obstacle left; a benchmark-style diagnosis, not a test.
"""

from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

import des_swarm as ds
from des_swarm.config import from_dict, parse_overrides
from des_swarm.model.enclosure import proximity_cells, segment_cells, window_fill
from des_swarm.model.polygons import signed_area
from des_swarm.model.reachability import CHUNK, reachable_in, unsensable_in
from des_swarm.model.world import WALL, World

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))
import nonconvex_scenes  # noqa: E402


def reachable_positions(world: World, d_o: float, starts: np.ndarray, lattice: int) -> np.ndarray:
    """Points (k, 2) of a lattice ``lattice`` x ``lattice`` per cell, clearance >= d_o.

    Taken in and next to the reachable cells (``reachable_in`` from the
    agents' start positions), so the region is the agents' and the lattice is
    finer than the cells.
    """
    from scipy import ndimage

    g = world.grid
    near = ndimage.binary_dilation(reachable_in(world, d_o, starts))
    off = (np.arange(lattice) + 0.5) / lattice - 0.5
    ox, oy = np.meshgrid(off, off)
    q = g.centres()[near.ravel()][:, None, :] + g.cell * np.column_stack([ox.ravel(), oy.ravel()])
    q = q.reshape(-1, 2)
    cl = np.concatenate([world.clearance(c) for c in np.array_split(q, max(1, len(q) // CHUNK))])
    return q[cl >= d_o]


def measurable_points(world: World, positions: np.ndarray, r_s: float) -> dict[int, np.ndarray]:
    """Closest point of each obstacle from each position, where within ``r_s``."""
    out: dict[int, list[np.ndarray]] = {k: [] for k in range(world.n_obstacles)}
    for chunk in np.array_split(positions, max(1, len(positions) // 2048)):
        c = world.contacts(chunk, cutoff=r_s)
        for j, k in enumerate(world.ident):
            if k != WALL:
                out[int(k)].append(c.point[c.distance[:, j] < r_s, j])
    return {k: np.concatenate(v) if v else np.zeros((0, 2)) for k, v in out.items()}


def corner_chords(
    vertices: np.ndarray, pts: np.ndarray, positions: np.ndarray, r_s: float
) -> np.ndarray:
    """Chords (m, 2, 2) of the concave corners whose two sides hold measurable points."""
    v = np.asarray(vertices, dtype=float)
    if signed_area(v) < 0:
        v = v[::-1]  # counter-clockwise: a concave corner turns clockwise
    chords = []
    for i in range(len(v)):
        a0, c, b1 = v[i - 1], v[i], v[(i + 1) % len(v)]
        e1, e2 = c - a0, b1 - c
        if e1[0] * e2[1] - e1[1] * e2[0] >= 0:
            continue
        ends = []
        for p0, p1 in ((a0, c), (c, b1)):
            d = p1 - p0
            t = ((pts - p0) @ d) / (d @ d)
            perp = np.abs((pts - p0) @ np.array([-d[1], d[0]])) / np.hypot(*d)
            on = pts[(t >= -1e-9) & (t <= 1 + 1e-9) & (perp < 1e-6)]
            if len(on):
                ends.append(on[np.argmin(np.hypot(*(on - c).T))])
        if len(ends) < 2:
            continue
        a, b = ends
        kite = (np.hypot(*(positions - a).T) < r_s) & (np.hypot(*(positions - b).T) < r_s)
        if (kite & (np.hypot(*(positions - c).T) < r_s)).any():
            chords.append((a, b))
    return np.array(chords, dtype=float).reshape(-1, 2, 2)


def measurable_closure(
    world: World, k: int, positions: np.ndarray, points: np.ndarray, max_gap: float, r_s: float
) -> tuple[np.ndarray, int]:
    """Cells the measurable boundary of obstacle ``k`` encloses (grid mask), and its chords.

    The boundary is ``points`` (:func:`measurable_points`) joined up to
    ``max_gap`` as the agents join theirs, plus :func:`corner_chords` for a polygon.
    """
    g = world.grid
    if len(points) < 3:
        return np.zeros(g.shape, dtype=bool), 0
    barrier = proximity_cells(points, g, max_gap)
    ob = world.cfg.obstacles[k]
    n_chords = 0
    if ob.kind == "polygon":
        ch = corner_chords(ob.vertices, points, positions, r_s)
        n_chords = len(ch)
        barrier |= segment_cells(points[:0], ch[:, 0], ch[:, 1], g)
    rr, cc = g.cell_of(points)
    rows = slice(max(int(rr.min()) - 2, 0), min(int(rr.max()) + 3, g.ny))
    cols = slice(max(int(cc.min()) - 2, 0), min(int(cc.max()) + 3, g.nx))
    return window_fill(np.zeros(g.shape, dtype=np.int8), barrier, rows, cols), n_chords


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
