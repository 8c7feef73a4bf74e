"""Speed of the discrete-event simulator: the cases of issue 10, and a scaling sweep.

Usage::

    python experiments/benchmark.py [--before DIR] [--quick] [--json OUT.json] [--plot OUT.png]
                                    [--sweep] [--repeat K]

Every measurement runs in a fresh subprocess (``--worker``), so each reports its
own peak memory (``ru_maxrss``) and none inherits another's caches. A worker
first imports the package and runs one short simulation (process start-up:
imports and, for this code, loading the compiled kernels from numba's cache);
that start-up is reported on its own line and is not part of the rates.

Rates are agent-steps per second (agents x physics steps / s) of wall-clock
and of CPU time, and simulated seconds per wall second ("x real time"). On a
machine shared with other jobs, read the ratios, which are measured in this
one run, and the CPU-time rates. ``--repeat K`` runs every measurement K
times, the codes alternated, and reports the median run (with the range of
its CPU rates): this machine's speed drifts by +-15 % between runs.

The reference is the **time-stepped loop**: the same physics and decisions
(Sec. 4.1-4.2: control law, sensing, anti-flocking targets and their
recalculation, map exchange; no circumnavigation, no recognition) written as
one tight numpy loop with no events and no radio: every dt the sensor snapshot
(the (n, n) distance matrix and ``World.contacts``) and the array control law
``control.control_input`` of eq. (6) for all agents; every sensing period each
agent's disc sensing, recalculation criteria and target selection; every map
period an instantaneous map join between agents within r_c. It calls the
library's array functions, not the compiled kernels, so it stands for "the
physics as a numpy program". The paired cases switch circumnavigation and
recognition off in both; the full-scheme cases are timed for the simulator
alone and compared with the loop of the same scenario.

``--before DIR`` also times the simulator cases with the package found in DIR
(e.g. a ``git worktree`` of an older commit), for before/after ratios.
``--sweep`` also times two whole processes: ``des-swarm sweep
experiments/comm_degradation.toml`` (60 runs, 2 workers), and ``des-swarm run``
of the paper scenario (outputs and figures included) against the simulation's
own wall time (``wall_time`` of its ``summary.json``), with ``--before`` for
both codes.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).parent
ROOT = HERE.parent

CORE = {"circumnavigation.enabled": False, "recognition.enabled": False}
DENSITY = 1e-3  # agents per m^2 of the scaling sweep (1,000 agents on 1 km x 1 km)
SCALING = (3, 10, 30, 100, 300, 1000)


def square(n: int, density: float = DENSITY, cell: float = 2.0) -> dict:
    """n agents on an empty square area of the given density (side a multiple of the cell)."""
    side = cell * max(round(math.sqrt(n / density) / cell), 10)
    h = side / 2
    return {
        "world.x_range": [-h, h],
        "world.y_range": [-h, h],
        "world.cell_size": cell,
        "world.obstacles": [],
        "agents.count": n,
    }


# -- the time-stepped loop ------------------------------------------------------------------
def stepped(cfg) -> tuple[int, float, float]:
    """The time-stepped loop. Returns (agent-steps, simulated s, final coverage)."""
    import numpy as np

    try:
        from des_swarm.model import targeting
        from des_swarm.model.control import Gains, control_input
        from des_swarm.model.infomap import InformationMap, join_all
        from des_swarm.model.world import WALL, World
    except ImportError:  # the flat layout of older commits (--before)
        from des_swarm.control import Gains, control_input
        from des_swarm.infomap import InformationMap, join_all
        from des_swarm.world import WALL, World

        from des_swarm import targeting

    world = World(cfg.world)
    rng = np.random.default_rng(np.random.SeedSequence(cfg.sim.seed).spawn(2)[0])
    p = world.place_agents(
        cfg.agents.count, rng, cfg.agents.start_clearance, cfg.agents.start_separation
    )
    v = np.zeros_like(p)
    n = len(p)
    g = Gains.from_config(cfg.control)
    dt, r_s = cfg.sim.dt, cfg.sensing.r_s

    def measure():
        d = p[None, :, :] - p[:, None, :]
        dist2 = (d * d).sum(axis=2)
        np.fill_diagonal(dist2, np.inf)
        return dist2, world.contacts(p, cutoff=r_s)

    dist2, contact = measure()
    maps = [InformationMap(world.grid) for _ in range(n)]
    targets = p.copy()
    chosen = np.zeros(n)
    sense_every = round(cfg.sensing.period / dt)
    merge_every = round(cfg.comm.map_period / dt)
    steps = round(cfg.sim.t_max / dt)
    r_c2 = cfg.radio.range**2
    for k in range(steps + 1):
        t = k * dt
        if k % sense_every == 0:
            for i in range(n):
                seen = (contact.distance[i] < r_s) & (contact.ident != WALL)
                maps[i].sense_disc(p[i].copy(), r_s)
                maps[i].occupy(contact.point[i, seen])
            for i in range(n):
                nb = {
                    j: targeting.Report(t, p[j].copy(), targets[j].copy())
                    for j in np.flatnonzero(dist2[i] < r_c2).tolist()
                }
                d = (
                    targeting.check(
                        p[i],
                        targets[i],
                        maps[i].value_at(targets[i]),
                        t - chosen[i],
                        nb,
                        r_s,
                        cfg.recalc,
                    )
                    if k
                    else targeting.Decision(targeting.START)
                )
                if d.reason is None:
                    continue
                if d.swap_with is not None:
                    targets[i] = targets[d.swap_with]
                else:
                    new = targeting.select(
                        maps[i].m,
                        world.grid,
                        p[i],
                        targets[i],
                        np.array([r.p for r in nb.values()]).reshape(-1, 2),
                        r_s,
                        cfg.targeting,
                        np.array(d.exclude).reshape(-1, 2),
                        cfg.recalc.too_close_factor * r_s,
                    )
                    targets[i] = p[i] if new is None else new
                chosen[i] = t
        if k % merge_every == 0:
            for i, j in zip(*np.nonzero(np.triu(dist2 < r_c2, 1)), strict=True):
                both = join_all([maps[i].m, maps[j].m])
                maps[i].m[:] = both
                maps[j].m[:] = both
        v += control_input(p, v, targets, dist2, contact, cfg.sensing.neighbour_range, r_s, g) * dt
        p += v * dt
        dist2, contact = measure()
    team = join_all([m.m for m in maps])
    return (steps + 1) * n, steps * dt, float((team != 0).mean())


# -- one measurement in a subprocess --------------------------------------------------------
def worker(spec: dict) -> dict:
    """Run one case in this process (``--worker``): start-up, then the timed run."""
    t0 = time.perf_counter()
    import des_swarm as ds

    ds.run(ds.load(overrides={"sim.t_max": 0.5}))  # start-up: imports, compiled kernels
    startup = time.perf_counter() - t0
    scenario = spec.get("scenario")
    cfg = ds.load(HERE / scenario if scenario else None, spec["overrides"])
    w0, c0 = time.perf_counter(), time.process_time()
    if spec["kind"] == "loop":
        agent_steps, sim_t, cov = stepped(cfg)
    else:
        s = ds.run(cfg).summary
        agent_steps, sim_t, cov = s["agent_steps"], s["sim_time"], s["coverage"]
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # Linux: KiB
    return {
        "agent_steps": agent_steps,
        "sim_time": sim_t,
        "coverage": cov,
        "wall": wall,
        "cpu": cpu,
        "startup": startup,
        "peak_bytes": peak,
    }


def measure(kind: str, overrides: dict, scenario: str | None = None, path: str | None = None):
    """Run one case in a fresh subprocess with ``path`` (default: this checkout) first."""
    spec = {"kind": kind, "overrides": overrides, "scenario": scenario}
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        [str(path or ROOT)] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else [])
    )
    out = subprocess.run(
        [sys.executable, __file__, "--worker", json.dumps(spec)],
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    if out.returncode != 0:
        raise RuntimeError(f"benchmark worker failed ({kind}, {overrides}):\n{out.stderr}")
    r = json.loads(out.stdout.strip().splitlines()[-1])
    r["rate_wall"] = r["agent_steps"] / r["wall"]
    r["rate_cpu"] = r["agent_steps"] / r["cpu"]
    r["realtime"] = r["sim_time"] / r["wall"]
    return r


def measure_all(specs: list[tuple], repeat: int) -> list[dict]:
    """:func:`measure` of each ``(kind, overrides, scenario, path)``, ``repeat`` times round-robin.

    Each result is the run of median CPU rate (the lower middle for an even
    count), with every run's CPU rate in ``rates_cpu``: on a machine whose speed
    drifts, alternating the codes puts the drift on both sides of a ratio.
    """
    runs: list[list[dict]] = [[] for _ in specs]
    for _ in range(repeat):
        for k, spec in enumerate(specs):
            runs[k].append(measure(*spec))
    out = []
    for rs in runs:
        rs = sorted(rs, key=lambda r: r["rate_cpu"])
        median = dict(rs[(len(rs) - 1) // 2])
        median["rates_cpu"] = [r["rate_cpu"] for r in rs]
        out.append(median)
    return out


def line(name: str, label: str, r: dict) -> None:
    spread = ""
    if len(r.get("rates_cpu", ())) > 1:
        spread = f"  [cpu {min(r['rates_cpu']):,.0f}-{max(r['rates_cpu']):,.0f}]"
    print(
        f"  {name:<44} {label:<15} {r['rate_wall']:>9,.0f} /s wall {r['rate_cpu']:>9,.0f} /s cpu "
        f"{r['realtime']:>7.2f}x real  {r['peak_bytes'] / 2**30:5.2f} GiB  "
        f"cov {100 * r['coverage']:5.1f} %  ({r['wall']:.1f} s){spread}",
        flush=True,
    )


def ratio(a: dict, b: dict) -> str:
    """a / b by CPU-time rate (wall-time rate in brackets)."""
    return f"{a['rate_cpu'] / b['rate_cpu']:.2f}x ({a['rate_wall'] / b['rate_wall']:.2f}x wall)"


def main() -> None:
    """Run the cases, print them with their ratios, optionally write JSON and the plot."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    ap.add_argument("--before", help="package directory of the code to compare with")
    ap.add_argument("--quick", action="store_true", help="shorter runs (a smoke test)")
    ap.add_argument("--sweep", action="store_true", help="also time the comm_degradation sweep")
    ap.add_argument("--json", type=Path, help="write every measurement here")
    ap.add_argument("--plot", type=Path, help="write the scaling plot (PNG) here")
    ap.add_argument(
        "--before-scaling-max", type=int, default=300, help="largest team timed with --before"
    )
    ap.add_argument(
        "--repeat", type=int, default=1,
        help="runs of each measurement, the codes alternated; the median is reported",
    )  # fmt: skip
    ap.add_argument("--t-paper", type=float, default=120.0)
    ap.add_argument("--t-large", type=float, default=60.0)
    ap.add_argument("--t-hundred", type=float, default=10.0)
    ap.add_argument("--t-thousand", type=float, default=5.0)
    ap.add_argument("--t-scaling", type=float, default=5.0)
    args = ap.parse_args()
    if args.worker:
        print(json.dumps(worker(json.loads(args.worker))))
        return
    if args.quick:
        args.t_paper, args.t_large, args.t_hundred = 10.0, 5.0, 1.0
        args.t_thousand, args.t_scaling = 0.5, 0.5
    before = args.before
    results: dict = {"cases": {}, "scaling": []}
    no_stop = {"sim.stop_at_full": False}
    cases = [
        # (name, scenario, overrides, with the loop?)
        ("paper scenario, recognition off", None, {"sim.t_max": args.t_paper, **CORE}, True),
        ("paper scenario, full scheme", None, {"sim.t_max": args.t_paper}, False),
        ("20 agents, 200 x 200 m (large.toml)", "large.toml",
         {"sim.t_max": args.t_large, **CORE}, True),
        ("100 agents, 200 x 200 m (large.toml)", "large.toml",
         {"sim.t_max": args.t_hundred, "agents.count": 100}, False),
        ("100 agents, 500 x 500 m, no obstacles", None,
         {"sim.t_max": args.t_hundred, **square(100, 4e-4, 1.0)}, True),
        ("1000 agents, 1 x 1 km, 2 m cells", None,
         {"sim.t_max": args.t_thousand, **square(1000)}, False),
    ]  # fmt: skip
    startup = {}
    print("Cases (agent-steps per second, wall and CPU; x real time; peak memory):")
    loop_ref = loop_before = None
    for name, scenario, over, with_loop in cases:
        over = {**no_stop, **over}
        runs = [("after", "des", None)] + ([("before", "des", before)] if before else [])
        if with_loop:
            runs += [("loop", "loop", None)] + ([("loop_before", "loop", before)] if before else [])
        got = measure_all([(kind, over, scenario, path) for _, kind, path in runs], args.repeat)
        entry: dict = {key: r for (key, _, _), r in zip(runs, got, strict=True)}
        labels = {"loop": "time-stepped", "loop_before": "stepped, before",
                  "after": "discrete-event", "before": "before"}  # fmt: skip
        for key in ("loop", "loop_before", "after", "before"):
            if key in entry:
                line(name, labels[key], entry[key])
        if with_loop:
            loop_ref, loop_before = entry["loop"], entry.get("loop_before")
        startup["after"] = entry["after"]["startup"]
        if before:
            startup["before"] = entry["before"]["startup"]
        paper = name.startswith("paper")
        ref = entry.get("loop") or (loop_ref if paper else None)
        if ref is not None:
            print(f"  {'':<44} DES / time-stepped loop = {ratio(entry['after'], ref)}")
            if before:
                ref0 = entry.get("loop_before") or loop_before
                print(f"  {'':<44} DES / loop before       = {ratio(entry['after'], ref0)}")
                print(f"  {'':<44} before / loop before    = {ratio(entry['before'], ref0)}")
        if before:
            print(f"  {'':<44} after / before          = {ratio(entry['after'], entry['before'])}")
        results["cases"][name] = entry
    for label, s in startup.items():
        print(
            f"  process start-up ({label}): {s:.2f} s (imports, compiled kernels; not in the rates)"
        )

    print(f"\nScaling at constant density ({DENSITY * 1e6:g} agents per km^2, 2 m cells, "
          f"no obstacles, full scheme and radio, {args.t_scaling:g} s):")  # fmt: skip
    head = f"  {'n':>5} {'side m':>7} {'agent-steps/s':>14} {'cpu us/agent-step':>18} "
    print(head + f"{'x real':>7} {'peak GiB':>9}" + ("   before us/agent-step" if before else ""))
    for n in SCALING:
        over = {**no_stop, "sim.t_max": args.t_scaling, **square(n)}
        paths = [None] + ([before] if before and n <= args.before_scaling_max else [])
        got = measure_all([("des", over, None, path) for path in paths], args.repeat)
        r = got[0]
        row = {"n": n, "side": over["world.x_range"][1] * 2, **r}
        if len(got) > 1:
            row["before"] = got[1]
        results["scaling"].append(row)
        extra = f"   {1e6 / row['before']['rate_cpu']:>10.1f}" if "before" in row else ""
        print(
            f"  {n:>5} {row['side']:>7.0f} {r['rate_wall']:>14,.0f} {1e6 / r['rate_cpu']:>18.1f} "
            f"{r['realtime']:>7.2f} {r['peak_bytes'] / 2**30:>9.2f}{extra}",
            flush=True,
        )
    cost = {row["n"]: 1e6 / row["rate_cpu"] for row in results["scaling"]}
    if 10 in cost and 1000 in cost:
        print(f"  cost per agent-step, 1000 / 10 agents: {cost[1000] / cost[10]:.2f}x")

    if args.sweep:
        with tempfile.TemporaryDirectory() as out:
            env = dict(os.environ, PYTHONPATH=str(ROOT))
            t0 = time.perf_counter()
            subprocess.run(
                [sys.executable, "-m", "des_swarm.cli", "sweep",
                 str(HERE / "comm_degradation.toml"), "--out", out, "--workers", "2", "--quiet"],
                env=env, check=True,
            )  # fmt: skip
            results["sweep_wall"] = time.perf_counter() - t0
        print(f"\ndes-swarm sweep experiments/comm_degradation.toml (60 runs, 2 workers): "
              f"{results['sweep_wall']:.1f} s")  # fmt: skip
        results["run_process"] = {}
        for label, path in (("after", str(ROOT)), ("before", before)):
            if path is None:
                continue
            r = run_process(path)
            results["run_process"][label] = r
            ratio_run = r["process"] / r["simulation"]
            print(f"des-swarm run (paper scenario), {label}: {r['process']:.2f} s as a process, "
                  f"simulation {r['simulation']:.2f} s: {ratio_run:.2f}x")  # fmt: skip

    if args.json:
        args.json.write_text(json.dumps(results, indent=1))
    if args.plot:
        plot(results, args.plot)


def run_process(path: str) -> dict:
    """Wall time of ``des-swarm run`` of the paper scenario as a whole process, and its own."""
    with tempfile.TemporaryDirectory() as out:
        env = dict(os.environ, PYTHONPATH=str(path))
        t0 = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "des_swarm.cli", "run", "--out", out + "/run"],
            env=env, cwd=path, check=True, stdout=subprocess.DEVNULL,
        )  # fmt: skip
        wall = time.perf_counter() - t0
        summary = json.loads(Path(out, "run", "summary.json").read_text())
    return {"process": wall, "simulation": summary["wall_time"]}


def plot(results: dict, path: Path) -> None:
    """The scaling curve: CPU cost per agent-step and peak memory against team size."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = results["scaling"]
    n = [r["n"] for r in rows]
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    a.plot(n, [1e6 / r["rate_cpu"] for r in rows], "o-", color="#0072B2", label="after")
    old = [r for r in rows if "before" in r]
    if old:
        a.plot([r["n"] for r in old], [1e6 / r["before"]["rate_cpu"] for r in old], "s--",
               color="#D55E00", label="before")  # fmt: skip
    a.set(xscale="log", yscale="log", xlabel="agents (constant density)",
          ylabel="CPU time per agent-step (us)", title="Cost per agent-step")  # fmt: skip
    a.grid(True, which="both", alpha=0.3)
    a.legend()
    b.plot(n, [r["peak_bytes"] / 2**30 for r in rows], "o-", color="#0072B2", label="after")
    if old:
        b.plot([r["n"] for r in old], [r["before"]["peak_bytes"] / 2**30 for r in old], "s--",
               color="#D55E00", label="before")  # fmt: skip
    b.set(xscale="log", xlabel="agents (constant density)", ylabel="peak resident memory (GiB)",
          title="Peak memory (whole process)")  # fmt: skip
    b.grid(True, which="both", alpha=0.3)
    b.legend()
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    main()
