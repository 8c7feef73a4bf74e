"""Behaviour equivalence of two versions of the simulator over seeds of the paper scenario.

Usage::

    python experiments/equivalence.py --before DIR [--seeds 30] [--t-max 200]
                                      [--old OLD.jsonl] [--new NEW.jsonl]
                                      [--new-set KEY=VALUE ...] [--new-extensions-off]

Runs the paper scenario (``sim.t_max`` = 200, stopping at full coverage) for
seeds 0 .. seeds-1 with the package in DIR ("old") and with this checkout
("new"), each in its own process, and prints, for ``time_to_coverage_100``
time_to_coverage_99 and the coverage at 60 s, the paired difference new - old with its 95 %
t-interval, and whether that interval holds 0 and lies within +-5 % of the
old mean. A run that completed before 60 s has coverage 1 at 60 s.
``--old`` / ``--new`` reuse (or keep) the per-seed summaries as JSON lines.
``--new-set`` overrides keys of the new code only, and ``--new-extensions-off``
applies ``des_swarm.config.EXTENSIONS_OFF`` to it: to compare against old code
that predates mechanisms added since, with those mechanisms switched off.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).parent.parent
METRICS = ("time_to_coverage_100", "time_to_coverage_99", "coverage_at_60")

WORKER = """
import json, sys
import des_swarm as ds
print("importing", ds.__file__, file=sys.stderr)
out, n, t_max = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
extra = json.loads(sys.argv[4]) if len(sys.argv) > 4 else {}
with open(out, "w") as f:
    for s in range(n):
        r = ds.run(ds.load(overrides={"sim.t_max": t_max, **extra}), seed=s)
        summ = dict(r.summary)
        summ.pop("wall_time", None)
        cov = [row["coverage"] for row in r.timeseries if abs(row["t"] - 60.0) < 1e-9]
        summ["coverage_at_60"] = cov[0] if cov else None
        f.write(json.dumps(summ, sort_keys=True) + "\\n")
"""


def summaries(
    path: Path, package: Path, seeds: int, t_max: float, overrides: dict | None = None
) -> list[dict]:
    """Per-seed summaries, read from ``path`` or computed with ``package`` into it."""
    if not path.exists():
        env = dict(os.environ, PYTHONPATH=str(package))
        cmd = [sys.executable, "-c", WORKER, str(path.resolve()), str(seeds), str(t_max)]
        if overrides:
            cmd.append(json.dumps(overrides))
        # In the package's folder: ``python -c`` puts the working directory first on
        # sys.path, so run from anywhere else it would import whatever des_swarm is there.
        subprocess.run(cmd, env=env, check=True, cwd=package)
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def value(summary: dict, key: str, t_max: float) -> float:
    """The metric of one run: coverage 1 at 60 s for a run that had completed by then;
    a time never reached counts at t_max (censored: the mean is then restricted to t_max)."""
    x = summary.get(key)
    if x is None:
        return 1.0 if key == "coverage_at_60" else t_max
    return float(x)


def main() -> None:
    """Compute or read both sets of summaries and print the table."""
    from scipy import stats

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", type=Path, required=True, help="package directory of the old code")
    ap.add_argument("--seeds", type=int, default=30)
    ap.add_argument("--t-max", type=float, default=200.0)
    ap.add_argument("--old", type=Path, default=Path("equivalence_old.jsonl"))
    ap.add_argument("--new", type=Path, default=Path("equivalence_new.jsonl"))
    ap.add_argument(
        "--new-set", action="append", default=[], metavar="KEY=VALUE", help="new code only"
    )
    ap.add_argument(
        "--new-extensions-off", action="store_true", help="new code with EXTENSIONS_OFF"
    )
    args = ap.parse_args()
    sys.path.insert(0, str(ROOT))
    from des_swarm.config import EXTENSIONS_OFF, parse_overrides

    extra = {**(EXTENSIONS_OFF if args.new_extensions_off else {})}
    extra.update(parse_overrides(args.new_set))
    old = summaries(args.old, args.before, args.seeds, args.t_max)
    new = summaries(args.new, ROOT, args.seeds, args.t_max, extra)
    if [o["seed"] for o in old] != [n["seed"] for n in new]:
        raise SystemExit("the two files do not hold the same seeds")
    k = len(old)
    print(f"Paired over {k} seeds (new - old):\n")
    print("| metric | old mean | new mean | mean difference | 95 % CI | holds 0 | within +-5 % |")
    print("|---|---|---|---|---|---|---|")
    for key in METRICS:
        a = [value(o, key, args.t_max) for o in old]
        b = [value(n, key, args.t_max) for n in new]
        cens = sum(o.get(key) is None for o in old), sum(n.get(key) is None for n in new)
        d = [y - x for x, y in zip(a, b, strict=True)]
        mean = sum(d) / k
        sd = math.sqrt(sum((x - mean) ** 2 for x in d) / (k - 1)) if k > 1 else 0.0
        half = stats.t.ppf(0.975, k - 1) * sd / math.sqrt(k) if k > 1 else math.inf
        lo, hi = mean - half, mean + half
        bound = 0.05 * abs(sum(a) / k)
        print(
            f"| {key} | {sum(a) / k:.4f} | {sum(b) / k:.4f} | {mean:+.4g} | "
            f"[{lo:+.4g}, {hi:+.4g}] | {'yes' if lo <= 0 <= hi else 'no'} | "
            f"{'yes' if -bound <= lo and hi <= bound else 'no'} (+-{bound:.4g}) |"
            + (f" censored at t_max: {cens[0]} old, {cens[1]} new" if any(cens) else "")
        )
    same = sum(
        value(o, m, args.t_max) == value(n, m, args.t_max)
        for o, n in zip(old, new, strict=True)
        for m in METRICS
    )
    print(f"\nidentical values: {same} of {len(METRICS) * k}")
    gaps = [(n["min_agent_distance"], n["min_obstacle_distance"]) for n in new]
    print(
        f"new code, over all seeds: smallest agent distance {min(g[0] for g in gaps):.3f} m, "
        f"smallest obstacle distance {min(g[1] for g in gaps):.3f} m"
    )


if __name__ == "__main__":
    main()
