"""Seeded generator of non-convex scenes: L, U, T, plus, star and blob obstacles among convex ones.

Usage:
    python experiments/nonconvex_scenes.py FAMILY [--seed 0] [--out scene.toml]
        [--extent 100] [--nonconvex 2] [--convex 2] [--gap 12]

FAMILY is one of L, U, T, plus, star, blob (every non-convex obstacle of
that shape) or mixed (each drawn from all six). Each scene has ``nonconvex``
obstacles of the family and ``convex`` convex ones (circles and convex
polygons, half each), with a random size and rotation, placed at random at
least ``gap`` metres from each other and from the walls of a square area of
side ``extent`` centred on the origin (the paper's 100 m by default). Bays
and notches are drawn both wider and narrower than 2 d_o = 12 m, so a scene
holds bays an agent can follow into and notches it must skip.

Importable: :func:`scene` returns the obstacle tables and :func:`config` a
validated :class:`des_swarm.Config`; the same (family, seed, options) gives
the same scene, bit for bit. Without ``--out`` the TOML goes to stdout.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable
from typing import Any

import numpy as np

import des_swarm as ds
from des_swarm.config import ObstacleSpec, WorldConfig
from des_swarm.model.world import World

Vertices = list[tuple[float, float]]


def l_shape(rng: np.random.Generator) -> Vertices:
    """An L: legs 18-30 m, arms 9-13 m thick (the inside deeper than r_s - d_o = 4 m)."""
    a, b, t = rng.uniform(18, 30), rng.uniform(18, 30), rng.uniform(9, 13)
    return [(0, 0), (a, 0), (a, t), (t, t), (t, b), (0, b)]


def u_shape(rng: np.random.Generator) -> Vertices:
    """A U: 9-12 m arms round a bay 4-20 m wide (a notch below 2 d_o, a bay above), 20-30 m high."""
    t, gap, h = rng.uniform(9, 12), rng.uniform(4, 20), rng.uniform(20, 30)
    w = 2 * t + gap
    return [(0, 0), (w, 0), (w, h), (w - t, h), (w - t, t), (t, t), (t, h), (0, h)]


def t_shape(rng: np.random.Generator) -> Vertices:
    """A T: a bar 26-36 m long on a stem 12-22 m long, both 9-13 m thick."""
    a, b = rng.uniform(26, 36), rng.uniform(12, 22)
    t, s = rng.uniform(9, 13), rng.uniform(9, 13)
    return [
        (-s / 2, 0), (s / 2, 0), (s / 2, b), (a / 2, b), (a / 2, b + t), (-a / 2, b + t),
        (-a / 2, b), (-s / 2, b),
    ]  # fmt: skip


def plus_shape(rng: np.random.Generator) -> Vertices:
    """A plus: arms reaching 13-18 m from the centre, 9-13 m thick."""
    r, h = rng.uniform(13, 18), rng.uniform(9, 13) / 2
    quarter = [(h, -h), (r, -h), (r, h)]
    out: Vertices = []
    for k in range(4):
        c, s = math.cos(k * math.pi / 2), math.sin(k * math.pi / 2)
        out += [(c * x - s * y, s * x + c * y) for x, y in quarter]
    return out


def star_shape(rng: np.random.Generator) -> Vertices:
    """A star: 4-7 points, tips 13-18 m out, the valleys at 45-65 % of that."""
    n, r = int(rng.integers(4, 8)), rng.uniform(13, 18)
    r_in = r * rng.uniform(0.45, 0.65)
    k = np.arange(2 * n)
    rad = np.where(k % 2 == 0, r, r_in)
    a = math.pi * k / n
    return list(zip(rad * np.cos(a), rad * np.sin(a), strict=True))


def blob_shape(rng: np.random.Generator, vertices: int = 48) -> Vertices:
    """A blob: a smooth random outline of many vertices, r(a) = R (1 + sum of low harmonics).

    The harmonics 2-5 have random phases and amplitudes summing to at most 0.45,
    so r stays positive and the polygon is simple (star-shaped about its centre),
    with shallow bays between lobes.
    """
    big_r = rng.uniform(11, 16)
    k = np.arange(2, 6)
    amp = rng.dirichlet(np.ones(len(k))) * rng.uniform(0.25, 0.45)
    phase = rng.uniform(0, 2 * math.pi, len(k))
    a = 2 * math.pi * np.arange(vertices) / vertices
    r = big_r * (1 + (amp[:, None] * np.cos(k[:, None] * a + phase[:, None])).sum(axis=0))
    return list(zip(r * np.cos(a), r * np.sin(a), strict=True))


def convex_polygon(rng: np.random.Generator) -> Vertices:
    """A convex polygon: 3-7 vertices at random angles on a circle of radius 7-11 m."""
    n = int(rng.integers(3, 8))
    while True:
        a = np.sort(rng.uniform(0, 2 * math.pi, n))
        if np.diff(np.concatenate([a, [a[0] + 2 * math.pi]])).max() < math.pi * 0.9:
            break  # no side sweeps half the circle: a fat polygon
    r = rng.uniform(7, 11)
    return list(zip(r * np.cos(a), r * np.sin(a), strict=True))


SHAPES: dict[str, Callable[[np.random.Generator], Vertices]] = {
    "L": l_shape,
    "U": u_shape,
    "T": t_shape,
    "plus": plus_shape,
    "star": star_shape,
    "blob": blob_shape,
}
FAMILIES = (*SHAPES, "mixed")


def _placed(verts: Vertices, rng: np.random.Generator, lo: float, hi: float) -> Vertices | None:
    """The shape centred, rotated at random and moved to a random spot inside [lo, hi]^2."""
    v = np.asarray(verts, float)
    v = v - (v.min(axis=0) + v.max(axis=0)) / 2
    a = rng.uniform(0, 2 * math.pi)
    rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    v = v @ rot.T
    half = np.abs(v).max(axis=0)
    if (2 * half > hi - lo).any():
        return None
    c = rng.uniform(lo + half, hi - half)
    return [(round(float(x), 3), round(float(y), 3)) for x, y in v + c]


def gap_between(a: ObstacleSpec, b: ObstacleSpec, extent: float) -> float:
    """Distance between two obstacles' boundaries (negative or 0 if they overlap).

    Uses the world's own geometry: a polygon's closest points (``World.clearance``)
    to the other's vertices or centre, and line of sight (``segments_blocked``) of
    its edges for a crossing.
    """
    if a.kind == "circle" and b.kind == "circle":
        return float(np.hypot(*np.subtract(a.center, b.center)) - a.radius - b.radius)
    if a.kind == "circle":
        a, b = b, a
    wa = _world(a, extent)
    if b.kind == "circle":
        return float(wa.clearance(np.array([b.center]))[0] - b.radius)
    wb = _world(b, extent)
    va, vb = np.array(a.vertices), np.array(b.vertices)
    ea, eb = np.roll(va, -1, axis=0), np.roll(vb, -1, axis=0)
    if wb.segments_blocked(va, ea).any() or wa.segments_blocked(vb, eb).any():
        return -1.0
    return float(min(wb.clearance(va).min(), wa.clearance(vb).min()))


def _bound_gap(a: ObstacleSpec, b: ObstacleSpec) -> float:
    """A lower bound of the gap: the distance between the obstacles' bounding circles."""
    (ca, ra), (cb, rb) = _bound(a), _bound(b)
    return float(np.hypot(*(ca - cb)) - ra - rb)


def _bound(ob: ObstacleSpec) -> tuple[np.ndarray, float]:
    if ob.kind == "circle":
        return np.array(ob.center), float(ob.radius)
    v = np.array(ob.vertices)
    c = v.mean(axis=0)
    return c, float(np.hypot(*(v - c).T).max())


def wall_gap(ob: ObstacleSpec, extent: float) -> float:
    """Distance from an obstacle to the nearest wall of the square area."""
    if ob.kind == "circle":
        return extent / 2 - float(np.abs(ob.center).max()) - ob.radius
    return extent / 2 - float(np.abs(np.array(ob.vertices)).max())


def _world(ob: ObstacleSpec, extent: float) -> World:
    h = extent / 2
    return World(WorldConfig(x_range=(-h, h), y_range=(-h, h), cell_size=extent, obstacles=(ob,)))


def scene(
    family: str,
    seed: int,
    extent: float = 100.0,
    nonconvex: int = 2,
    convex: int = 2,
    gap: float = 12.0,
    tries: int = 200,
    attempts: int = 50,
) -> list[dict[str, Any]]:
    """The obstacle tables of one scene (``[[world.obstacles]]`` as dicts), non-convex first."""
    if family not in FAMILIES:
        raise ValueError(f"family {family!r} is not known; allowed: {', '.join(FAMILIES)}")
    rng = np.random.default_rng(np.random.SeedSequence([seed, FAMILIES.index(family)]))
    names = list(SHAPES)
    kinds = [
        family if family != "mixed" else names[int(rng.integers(len(names)))]
        for _ in range(nonconvex)
    ] + ["circle" if k % 2 == 0 else "convex" for k in range(convex)]
    lo, hi = -extent / 2 + gap, extent / 2 - gap
    for _ in range(attempts):  # a fresh layout when one paints itself into a corner
        placed = _layout(kinds, rng, lo, hi, extent, gap, tries)
        if placed is not None:
            return [_table(ob) for ob in placed]
    raise RuntimeError(
        f"no room for {kinds} in {attempts} layouts (family {family}, seed {seed}); "
        "use a larger extent or fewer obstacles"
    )


def _layout(
    kinds: list[str],
    rng: np.random.Generator,
    lo: float,
    hi: float,
    extent: float,
    gap: float,
    tries: int,
) -> list[ObstacleSpec] | None:
    """Place each kind in turn by rejection sampling; None if one finds no room."""
    placed: list[ObstacleSpec] = []
    for kind in kinds:
        for _ in range(tries):
            ob = _candidate(kind, rng, lo, hi)
            if ob is None or wall_gap(ob, extent) < gap:
                continue
            if all(
                _bound_gap(ob, other) >= gap or gap_between(ob, other, extent) >= gap
                for other in placed
            ):
                placed.append(ob)
                break
        else:
            return None
    return placed


def _candidate(kind: str, rng: np.random.Generator, lo: float, hi: float) -> ObstacleSpec | None:
    if kind == "circle":
        r = round(float(rng.uniform(5, 10)), 3)
        if hi - lo < 2 * r:
            return None
        c = rng.uniform(lo + r, hi - r, 2).round(3)
        return ObstacleSpec(kind="circle", center=(float(c[0]), float(c[1])), radius=r)
    shape = convex_polygon(rng) if kind == "convex" else SHAPES[kind](rng)
    verts = _placed(shape, rng, lo, hi)
    if verts is None:
        return None
    v = np.asarray(verts)
    if np.hypot(*(np.roll(v, -1, axis=0) - v).T).min() < 1e-3:
        return None  # two vertices rounded onto one (a degenerate side): draw again
    return ObstacleSpec(kind="polygon", vertices=tuple(verts))


def _table(ob: ObstacleSpec) -> dict[str, Any]:
    if ob.kind == "circle":
        return {"kind": "circle", "center": list(ob.center), "radius": ob.radius}
    return {"kind": "polygon", "vertices": [list(v) for v in ob.vertices]}


def scenario(family: str, seed: int, extent: float = 100.0, **kw: Any) -> dict[str, Any]:
    """The scenario as TOML tables: the ``[world]`` of :func:`scene`."""
    h = extent / 2
    return {
        "world": {
            "x_range": [-h, h],
            "y_range": [-h, h],
            "obstacles": scene(family, seed, extent, **kw),
        }
    }


def parse_runs(text: str, families: tuple[str, ...] = FAMILIES) -> list[tuple[str, int]]:
    """``"U:36,L:8"`` -> ``[("U", 36), ("L", 8)]``; ValueError naming the first bad item."""
    pairs = []
    for item in text.split(","):
        fam, _, seed = item.partition(":")
        if fam not in families or not seed.lstrip("-").isdigit():
            raise ValueError(f"--runs: {item!r} is not FAMILY:SEED with FAMILY one of {families}")
        pairs.append((fam, int(seed)))
    return pairs


def config(family: str, seed: int, extent: float = 100.0, **kw: Any) -> ds.Config:
    """The scene as a validated :class:`des_swarm.Config` (the rest at its defaults)."""
    return ds.config.from_dict(scenario(family, seed, extent, **kw))


def to_toml(data: dict[str, Any]) -> str:
    """The scenario as TOML, one obstacle table per block and its vertices on one line."""

    def value(v: Any) -> str:
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return repr(float(v))

    w = data["world"]
    lines = ["[world]", f"x_range = {value(w['x_range'])}", f"y_range = {value(w['y_range'])}"]
    for ob in w["obstacles"]:
        lines += ["", "[[world.obstacles]]", f'kind = "{ob["kind"]}"']
        lines += [f"{k} = {value(v)}" for k, v in ob.items() if k != "kind"]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("family", choices=FAMILIES)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", help="TOML file to write (default: stdout)")
    ap.add_argument("--extent", type=float, default=100.0, help="side of the square area (m)")
    ap.add_argument("--nonconvex", type=int, default=2, help="obstacles of the family")
    ap.add_argument("--convex", type=int, default=2, help="circles and convex polygons")
    ap.add_argument("--gap", type=float, default=12.0, help="least gap (m)")
    args = ap.parse_args(argv)
    data = scenario(
        args.family, args.seed, args.extent, nonconvex=args.nonconvex, convex=args.convex,
        gap=args.gap,
    )  # fmt: skip
    ds.config.from_dict(data)  # validate before writing
    head = (
        f"# Non-convex scene: family {args.family}, seed {args.seed}, {args.extent:g} m area,\n"
        f"# {args.nonconvex} non-convex and {args.convex} convex obstacles, "
        f"gaps >= {args.gap:g} m.\n"
        f"# Written by experiments/nonconvex_scenes.py; keys not listed keep their defaults.\n"
    )
    text = head + to_toml(data)
    if args.out:
        with open(args.out, "w") as f:
            f.write(text)
    else:
        sys.stdout.write(text)


if __name__ == "__main__":
    main()
