"""Speed of the world's geometry for convex against non-convex polygons, in one run.

Usage: python experiments/geometry_benchmark.py [--vertices 12 48] [--obstacles 6] [--agents 10]

For each vertex count, two worlds with the same number of polygons of that
many vertices, placed alike: regular (convex) polygons, and star polygons
(non-convex, alternate vertices pulled in). It times the three questions the
simulation asks of the world: ``contacts`` (the range sensors, every physics
step; with the sensing cutoff r_s as the simulation calls it, and with none,
where every agent gets every polygon exactly), ``segments_blocked`` (line of
sight between all pairs of agents), and building the world (its ground truth
by point-in-polygon over all cells). Prints the rates and the ratio
non-convex / convex, all measured in this one run (best of five interleaved
rounds of 0.2 s each, since the machine may be shared).
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from des_swarm.config import ObstacleSpec, WorldConfig
from des_swarm.model.world import World


def shape(n: int, radius: float, centre: np.ndarray, phase: float, star: bool) -> tuple:
    """Regular n-gon, or a star with n vertices (n even) whose inner ones are at radius / 2."""
    k = np.arange(n)
    r = np.where((k % 2 == 1) & star, radius / 2, radius)
    a = phase + 2 * math.pi * k / n
    return tuple(zip(centre[0] + r * np.cos(a), centre[1] + r * np.sin(a), strict=True))


def worlds(n_vertices: int, n_obstacles: int) -> tuple[World, World]:
    """(convex, non-convex) worlds of 100 m x 100 m with the same polygon placement."""
    rng = np.random.default_rng(0)
    side = math.ceil(math.sqrt(n_obstacles))
    centres = [
        np.array([-50 + 100 * (i + 0.5) / side, -50 + 100 * (j + 0.5) / side])
        for i in range(side)
        for j in range(side)
    ][:n_obstacles]
    phases = rng.uniform(0, 2 * math.pi, n_obstacles)
    radius = 100 / side / 3
    out = []
    for star in (False, True):
        obs = tuple(
            ObstacleSpec(kind="polygon", vertices=shape(n_vertices, radius, c, ph, star))
            for c, ph in zip(centres, phases, strict=True)
        )
        out.append(World(WorldConfig(obstacles=obs)))
    return out[0], out[1]


def rate(fn, count: int, min_time: float = 0.2) -> float:
    """Calls of ``fn`` per second times ``count`` (items per call), over at least min_time."""
    fn()
    calls, t0 = 0, time.perf_counter()
    while (elapsed := time.perf_counter() - t0) < min_time:
        fn()
        calls += 1
    return calls * count / elapsed


def rates(fa, fb, count: int, rounds: int = 5) -> tuple[float, float]:
    """Best rate of each of two functions over ``rounds`` interleaved rounds (a shared machine)."""
    ra = rb = 0.0
    for _ in range(rounds):
        ra, rb = max(ra, rate(fa, count)), max(rb, rate(fb, count))
    return ra, rb


def free_points(world: World, n: int, rng: np.random.Generator) -> np.ndarray:
    """n random positions at least 1 m from every obstacle."""
    pts = rng.uniform(-48, 48, (20 * n, 2))
    return pts[world.clearance(pts) > 1.0][:n]


def questions(p: np.ndarray, r_s: float) -> list[tuple[str, int, object]]:
    """(name, items per call, world -> timed function) for the questions to time."""
    i, j = np.triu_indices(len(p), k=1)
    return [
        ("contacts (cutoff r_s)", len(p), lambda w: lambda: w.contacts(p, cutoff=r_s)),
        ("contacts (no cutoff)", len(p), lambda w: lambda: w.contacts(p)),
        ("segments_blocked", len(i), lambda w: lambda: w.segments_blocked(p[i], p[j])),
    ]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vertices", type=int, nargs="+", default=[12, 48])
    ap.add_argument("--obstacles", type=int, default=6)
    ap.add_argument("--agents", type=int, default=10)
    ap.add_argument("--r-s", type=float, default=10.0)
    args = ap.parse_args(argv)
    print(f"{args.obstacles} polygons in 100 m x 100 m, {args.agents} agents")
    print(f"{'vertices':>8} {'question':<22} {'convex /s':>12} {'non-convex /s':>14} {'ratio':>6}")
    for nv in args.vertices:
        if nv % 2:
            raise SystemExit(f"--vertices {nv}: the star needs an even vertex count")
        convex, star = worlds(nv, args.obstacles)
        if not convex.convex.all() or star.convex.any():
            raise SystemExit("worlds are not what they should be")
        p = free_points(star, args.agents, np.random.default_rng(1))
        for name, count, make in questions(p, args.r_s):
            rc, rs = rates(make(convex), make(star), count)
            print(f"{nv:>8} {name:<22} {rc:>12.4g} {rs:>14.4g} {rs / rc:>6.2f}")
        cfg_c, cfg_s = convex.cfg, star.cfg
        bc, bs = rates(lambda c=cfg_c: World(c), lambda c=cfg_s: World(c), 1)
        print(f"{nv:>8} {'World() (truth)':<22} {bc:>12.4g} {bs:>14.4g} {bs / bc:>6.2f}")


if __name__ == "__main__":
    main()
