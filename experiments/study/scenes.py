"""The study's scenes: the paper's scene tiled k x k, so team size grows at constant density.

The paper's scene (Sec. 5) has 3 agents, one polygon and one circle in a
100 m x 100 m area. Tiling it k x k gives 3 k^2 agents and 2 k^2 obstacles in
a (100 k) m square: the density of agents, of obstacles and of obstacle area
stay the paper's, and every tile is the paper's geometry. Team sizes 3, 12,
27, 48 and 108 are k = 1, 2, 3, 4 and 6 (the nearest to 3, 10, 30 and 100).

Usage::

    python experiments/study/scenes.py          # (re)writes experiments/study/team_*.toml
"""

from __future__ import annotations

from pathlib import Path

import tomli_w

HERE = Path(__file__).parent
TILES = (1, 2, 3, 4, 6)
POLYGON = [[-34.0, 6.0], [-10.0, 10.0], [-14.0, 32.0], [-36.0, 28.0]]
CIRCLE = ([18.0, -16.0], 11.0)


def tiled(k: int) -> dict:
    """The scenario of the paper's scene tiled ``k`` x ``k`` (3 k^2 agents, 100 k m square)."""
    half = 50.0 * k
    obstacles = []
    for i in range(k):
        for j in range(k):
            dx, dy = -half + 50.0 + 100.0 * i, -half + 50.0 + 100.0 * j
            obstacles.append(
                {"kind": "polygon", "vertices": [[x + dx, y + dy] for x, y in POLYGON]}
            )
            (cx, cy), r = CIRCLE
            obstacles.append({"kind": "circle", "center": [cx + dx, cy + dy], "radius": r})
    return {
        "world": {"x_range": [-half, half], "y_range": [-half, half], "obstacles": obstacles},
        "agents": {"count": 3 * k * k},
    }


def main() -> None:
    """Write one scenario file per team size."""
    for k in TILES:
        data = tiled(k)
        n = data["agents"]["count"]
        head = (
            f"# The paper's scene tiled {k} x {k}: {n} agents, {2 * k * k} obstacles, "
            f"{100 * k} m square (experiments/study/scenes.py).\n"
        )
        (HERE / f"team_{n}.toml").write_text(head + tomli_w.dumps(data))


if __name__ == "__main__":
    main()
