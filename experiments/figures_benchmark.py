"""How long the run figures take to draw, and how large they are, for a large team.

Usage::

    python experiments/figures_benchmark.py --agents 100 --t-max 5   # simulate, then draw
    python experiments/figures_benchmark.py --run runs/big            # draw an existing run

Simulates the ``large`` scenario (200 m x 200 m, seven obstacles) with the
given team (``agents.start_separation`` 4 m so 100 agents fit), writes it
without figures (timed: the CSVs, the maps and the summary), then draws
``map.png``, ``coverage.png`` and ``comm_timeline.png`` from the directory
and prints the seconds and the pixel size of each. A benchmark, not a test:
compare numbers from one machine, one run.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from PIL import Image

import des_swarm as ds
from des_swarm.viz import plotting

FIGURES = (
    ("map.png", plotting.plot_map),
    ("coverage.png", plotting.plot_coverage),
    ("comm_timeline.png", plotting.plot_comm_timeline),
)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", type=Path, help="an existing run directory (skip the simulation)")
    ap.add_argument("--agents", type=int, default=100)
    ap.add_argument("--t-max", type=float, default=5.0)
    ap.add_argument("--out", type=Path, help="where to write the figures (default: a temp dir)")
    args = ap.parse_args()
    run_dir = args.run
    if run_dir is None:
        run_dir = Path(tempfile.mkdtemp(prefix="figbench-"))
        cfg = ds.load(
            "large",
            {
                "agents.count": args.agents,
                "agents.start_separation": 4.0,
                "sim.t_max": args.t_max,
            },
        )
        t0 = time.perf_counter()
        result = ds.run(cfg, seed=0)
        wall = time.perf_counter() - t0
        print(f"simulated {args.agents} agents for {args.t_max:g} s in {wall:.1f} s")
        t0 = time.perf_counter()
        ds.write_run(result, run_dir, figures=False)
        wall = time.perf_counter() - t0
        print(f"write_run without figures: {wall:.2f} s ({len(result.messages)} message records)")
    out = args.out or run_dir
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    run = plotting.load_run(run_dir)
    wall = time.perf_counter() - t0
    print(f"load_run: {wall:.2f} s ({run.n} agents, {len(run.messages)} message rows)")
    for name, draw in FIGURES:
        t0 = time.perf_counter()
        draw(run, out / name)
        seconds = time.perf_counter() - t0
        width, height = Image.open(out / name).size
        print(f"{name:18s} {seconds:6.2f} s  {width} x {height} px")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
