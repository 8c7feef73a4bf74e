"""Seeded scene generator: one family of scenes per kind of difficulty.

Usage: python experiments/scenes.py FAMILY SEED [--out scene.toml]

Families (``FAMILIES``), each a pure function ``seed -> scenario data`` (the
nested tables of a scenario TOML file, ``des_swarm.config.from_dict`` builds
the config):

* ``paper``: the paper's scene (3 agents, 100 m); the seed only moves the starts.
* ``convex``: 3-5 random convex obstacles (circles, rectangles, triangles,
  pentagons, hexagons) in 100 m, 3 agents, every gap (between obstacles and to
  the walls) at least 12 m.
* ``crowded``: a cluster of 2-4 obstacles whose gaps are narrower than 2 d_o,
  so no agent passes between them, in 100 m with 3 agents.
* ``near_walls``: 2-3 circles each 10.6-11.8 m from a wall, below 2 d_o, so
  no room for a lap at d_o = 6 (a narrower gap leaves free cells that no
  agent can sense), plus one free obstacle, 100 m, 3 agents.
* ``large_random``: 6-9 random convex obstacles in 200 m, 20 agents, gaps of
  at least 12 m.
* ``large``: ``experiments/large.toml`` (20 agents, 200 m, 7 obstacles); the
  seed moves the starts.

Every scene is checked so that it can be completed without guessing: every
free cell lies within r_s of a place an agent can reach (clearance d_o from
every obstacle and wall, connected to the rest). Scenes that fail the check
are redrawn from the same seeded stream, so a seed always gives one scene.
"""

from __future__ import annotations

import argparse
import math
import tomllib
from pathlib import Path

import numpy as np
import tomli_w
from scipy import ndimage

HERE = Path(__file__).parent
D_O = 6.0  # control.d_o
R_S = 10.0  # sensing.r_s


# -- shapes ----------------------------------------------------------------------------
def _circle(c: np.ndarray, r: float) -> dict:
    return {
        "kind": "circle",
        "center": [round(float(c[0]), 2), round(float(c[1]), 2)],
        "radius": round(float(r), 2),
    }


def _polygon(verts: np.ndarray) -> dict:
    return {
        "kind": "polygon",
        "vertices": [[round(float(x), 2), round(float(y), 2)] for x, y in verts],
    }


def _random_polygon(rng: np.random.Generator, c: np.ndarray, size: float) -> np.ndarray:
    """A rectangle, triangle, pentagon or hexagon of about ``size`` m radius, rotated."""
    kind = rng.choice(["rectangle", "triangle", "pentagon", "hexagon"])
    rot = rng.uniform(0, 2 * math.pi)
    if kind == "rectangle":
        w, h = rng.uniform(0.8, 1.6, size=2) * size
        pts = np.array([[-w, -h], [w, -h], [w, h], [-w, h]]) / 2 * 1.2
    else:
        n = {"triangle": 3, "pentagon": 5, "hexagon": 6}[str(kind)]
        ang = np.arange(n) * 2 * math.pi / n
        if n == 3:  # an irregular triangle, no angle below ~35 deg
            ang = ang + rng.uniform(-0.35, 0.35, size=3)
        pts = size * np.column_stack([np.cos(ang), np.sin(ang)])
    cs, sn = math.cos(rot), math.sin(rot)
    return c + pts @ np.array([[cs, sn], [-sn, cs]])


def _samples(ob: dict, step: float = 0.25) -> np.ndarray:
    """Points on the obstacle's boundary, ``step`` apart (for gap checks)."""
    if ob["kind"] == "circle":
        c, r = np.array(ob["center"]), ob["radius"]
        n = max(16, int(2 * math.pi * r / step))
        a = np.linspace(0, 2 * math.pi, n, endpoint=False)
        return c + r * np.column_stack([np.cos(a), np.sin(a)])
    v = np.array(ob["vertices"])
    out = []
    for a, b in zip(v, np.roll(v, -1, axis=0), strict=True):
        n = max(2, int(np.linalg.norm(b - a) / step))
        t = np.linspace(0, 1, n, endpoint=False)[:, None]
        out.append(a + t * (b - a))
    return np.vstack(out)


def _gap(a: dict, b: dict) -> float:
    """Smallest distance between two (disjoint) obstacles' boundaries."""
    pa, pb = _samples(a), _samples(b)
    d2 = ((pa[:, None, :] - pb[None, :, :]) ** 2).sum(axis=2)
    return float(np.sqrt(d2.min()))


def _wall_gap(ob: dict, half: float) -> float:
    """Smallest distance from the obstacle to the square area's walls."""
    p = _samples(ob)
    return float((half - np.abs(p)).min())


def _scene(half: float, obstacles: list[dict], agents: int) -> dict:
    return {
        "world": {"x_range": [-half, half], "y_range": [-half, half], "obstacles": obstacles},
        "agents": {"count": agents},
    }


# -- the completability check -------------------------------------------------------------
def sensable(data: dict, step: float = 0.5) -> bool:
    """Whether every free cell lies within r_s of a reachable point (clearance >= d_o).

    Reachable: the largest connected set of points on a ``step`` lattice whose
    clearance from every obstacle and wall is at least d_o. Without this no
    run can reach 100 % without guessing.
    """
    from des_swarm.config import from_dict
    from des_swarm.model.world import World

    world = World(from_dict(data).world)
    (x0, y0), (x1, y1) = world.bounds
    xs = np.arange(x0 + step / 2, x1, step)
    ys = np.arange(y0 + step / 2, y1, step)
    xx, yy = np.meshgrid(xs, ys)
    pts = np.column_stack([xx.ravel(), yy.ravel()])
    wall = np.minimum.reduce([pts[:, 0] - x0, x1 - pts[:, 0], pts[:, 1] - y0, y1 - pts[:, 1]])
    clear = (world.clearance(pts) >= D_O) & (wall >= D_O)
    labels, n = ndimage.label(clear.reshape(xx.shape))
    if n == 0:
        return False
    sizes = np.bincount(labels.ravel())[1:]
    reach = labels == 1 + int(np.argmax(sizes))
    # Free cells farther than r_s from every reachable lattice point cannot be sensed.
    far = ndimage.distance_transform_edt(~reach) * step
    grid = world.grid
    gx = np.clip(((grid.xc - x0) / step).astype(int), 0, len(xs) - 1)
    gy = np.clip(((grid.yc - y0) / step).astype(int), 0, len(ys) - 1)
    cell_far = far[np.ix_(gy, gx)]
    return bool((cell_far[world.truth == 1] <= R_S - step).all())


# -- families ------------------------------------------------------------------------------
def paper(seed: int) -> dict:
    """The paper's scene (the built-in scenario); the seed moves only the starts."""
    return tomllib.loads((HERE / "paper.toml").read_text())


def large(seed: int) -> dict:
    """``experiments/large.toml``; the seed moves only the starts."""
    data = tomllib.loads((HERE / "large.toml").read_text())
    data.pop("sim", None)
    return data


def _scatter(
    rng: np.random.Generator, half: float, count: int, size: tuple[float, float], gap: float
) -> list[dict]:
    """``count`` random convex obstacles with every gap (and wall gap) at least ``gap``."""
    out: list[dict] = []
    for _ in range(500):
        if len(out) == count:
            break
        s = rng.uniform(*size)
        c = rng.uniform(-half + s, half - s, size=2)
        ob = _circle(c, s) if rng.random() < 0.4 else _polygon(_random_polygon(rng, c, s))
        if _wall_gap(ob, half) < gap or any(_gap(ob, o) < gap for o in out):
            continue
        out.append(ob)
    return out


def _scattered(
    rng: np.random.Generator, half: float, counts: tuple[int, int], size: tuple, agents: int
) -> dict:
    """A scene of ``_scatter``'s obstacles (gaps >= 12 m), ``counts`` = [low, high), redrawn
    until it holds at least ``low`` of them and is sensable."""
    while True:
        obs = _scatter(rng, half, int(rng.integers(*counts)), size, 12.0)
        data = _scene(half, obs, agents)
        if len(obs) >= counts[0] and sensable(data):
            return data


def convex(seed: int) -> dict:
    """3-5 random convex obstacles in 100 m, gaps >= 12 m, 3 agents."""
    return _scattered(np.random.default_rng([11, 1, seed]), 50.0, (3, 6), (5.0, 13.0), 3)


def large_random(seed: int) -> dict:
    """6-9 random convex obstacles in 200 m, gaps >= 12 m, 20 agents."""
    return _scattered(np.random.default_rng([11, 5, seed]), 100.0, (6, 10), (6.0, 22.0), 20)


def crowded(seed: int) -> dict:
    """A cluster of 2-4 obstacles with gaps of 2-10 m (< 2 d_o) in 100 m, 3 agents.

    Each new obstacle is placed next to one already in the cluster, at a gap
    below 2 d_o from it and no closer than 2 m to any.
    """
    rng = np.random.default_rng([11, 3, seed])
    while True:
        count = int(rng.integers(2, 5))
        s = rng.uniform(6.0, 12.0)
        first = rng.uniform(-8, 8, size=2)
        obs = [
            _circle(first, s) if rng.random() < 0.5 else _polygon(_random_polygon(rng, first, s))
        ]
        for _ in range(200):
            if len(obs) == count:
                break
            s = rng.uniform(5.0, 11.0)
            base = obs[int(rng.integers(len(obs)))]
            bc = np.mean(_samples(base), axis=0)
            a = rng.uniform(0, 2 * math.pi)
            c = bc + rng.uniform(14.0, 28.0) * np.array([math.cos(a), math.sin(a)])
            ob = _circle(c, s) if rng.random() < 0.5 else _polygon(_random_polygon(rng, c, s))
            gaps = [_gap(ob, o) for o in obs]
            if min(gaps) < 2.0 or min(gaps) >= 2 * D_O or _wall_gap(ob, 50.0) < 15.0:
                continue
            if _overlaps(ob, obs):
                continue
            obs.append(ob)
        data = _scene(50.0, obs, 3)
        if len(obs) == count and sensable(data):
            return data


def _overlaps(ob: dict, others: list[dict]) -> bool:
    """Whether ``ob`` intersects one of ``others`` (a sample point of one inside the other)."""
    from des_swarm.config import from_dict
    from des_swarm.model.world import World

    for o in others:
        w = World(from_dict(_scene(50.0, [o], 1)).world)
        p = _samples(ob)
        if (w.clearance(p) <= 0).any():
            return True
        w2 = World(from_dict(_scene(50.0, [ob], 1)).world)
        if (w2.clearance(_samples(o)) <= 0).any():
            return True
    return False


def near_walls(seed: int) -> dict:
    """2-3 circles 10.6-11.8 m from a wall (no room for a lap at d_o), one more obstacle."""
    rng = np.random.default_rng([11, 4, seed])
    half = 50.0
    while True:
        obs: list[dict] = []
        walls = rng.permutation(4)[: int(rng.integers(2, 4))]
        for w in walls:
            r = rng.uniform(5.0, 10.0)
            g = rng.uniform(10.6, 11.8)
            along = rng.uniform(-half + r + 15, half - r - 15)
            off = half - g - r
            c = {0: (along, off), 1: (along, -off), 2: (off, along), 3: (-off, along)}[int(w)]
            obs.append(_circle(np.array(c), r))
        c = rng.uniform(-15, 15, size=2)
        s = rng.uniform(6.0, 11.0)
        obs.append(_circle(c, s) if rng.random() < 0.5 else _polygon(_random_polygon(rng, c, s)))
        if any(_gap(a, b) < 12.0 for i, a in enumerate(obs) for b in obs[i + 1 :]):
            continue
        data = _scene(half, obs, 3)
        if sensable(data):
            return data


FAMILIES = {
    "paper": paper,
    "convex": convex,
    "crowded": crowded,
    "near_walls": near_walls,
    "large_random": large_random,
    "large": large,
}


def scene(family: str, seed: int) -> dict:
    """Scenario data of ``family`` for ``seed``."""
    if family not in FAMILIES:
        raise ValueError(f"unknown family {family!r}; allowed: {', '.join(FAMILIES)}")
    return FAMILIES[family](seed)


def main() -> None:
    """Write one scene as TOML (stdout or ``--out``)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("family", choices=sorted(FAMILIES))
    ap.add_argument("seed", type=int)
    ap.add_argument("--out")
    args = ap.parse_args()
    text = tomli_w.dumps(scene(args.family, args.seed))
    if args.out:
        Path(args.out).write_text(text)
    else:
        print(text)


if __name__ == "__main__":
    main()
