"""Speed of the discrete-event simulator against a plain time-stepped loop.

Usage: python experiments/benchmark.py [--t-max-paper 120] [--t-max-large 60]

The baseline is the same physics and the same decisions (Sec. 4.1-4.2:
control law, sensing, anti-flocking targets and their recalculation, map
exchange; circumnavigation and recognition are switched off in both for the
comparison, and the full scheme is timed for the simulator alone) written as one
tight time-stepped numpy loop with no events and no radio: every dt the
sensor snapshot and the control law of eq. (6) for all agents; every
sensing period each agent's disc sensing, recalculation criteria and target
selection; every map period an instantaneous map join between agents
within r_c (the paper's exchange). It calls the library's own functions, so
the two differ only in how time advances and how information moves.

Prints agent-steps per second, simulated seconds per wall second, and the
ratio DES / baseline, all measured in this one run.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import des_swarm as ds
from des_swarm.model import targeting
from des_swarm.model.control import Gains, control_input
from des_swarm.model.infomap import InformationMap, join_all
from des_swarm.model.sensing import Sensors
from des_swarm.model.world import World

HERE = Path(__file__).parent


def baseline(cfg: ds.Config) -> tuple[int, float, float]:
    """The time-stepped loop. Returns (agent-steps, simulated s, final coverage)."""
    world = World(cfg.world)
    rng = np.random.default_rng(np.random.SeedSequence(cfg.sim.seed).spawn(2)[0])
    p = world.place_agents(
        cfg.agents.count, rng, cfg.agents.start_clearance, cfg.agents.start_separation
    )
    v = np.zeros_like(p)
    n = len(p)
    g = Gains.from_config(cfg.control)
    sensors = Sensors(world, p, v, cfg.sensing.r_s)
    maps = [InformationMap(world.grid) for _ in range(n)]
    targets = p.copy()
    chosen = np.zeros(n)
    dt, r_s = cfg.sim.dt, cfg.sensing.r_s
    sense_every = round(cfg.sensing.period / dt)
    merge_every = round(cfg.comm.map_period / dt)
    steps = round(cfg.sim.t_max / dt)
    r_c2 = cfg.radio.range**2
    for k in range(steps + 1):
        t = k * dt
        if k % sense_every == 0:
            for i in range(n):
                maps[i].sense_disc(p[i].copy(), r_s)
                maps[i].occupy(sensors.obstacles(i, r_s, walls=False)[0])
            for i in range(n):
                nb = {
                    j: targeting.Report(t, p[j].copy(), targets[j].copy())
                    for j in range(n)
                    if j != i and sensors.dist2[i, j] < r_c2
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
            for i in range(n):
                for j in range(i + 1, n):
                    if sensors.dist2[i, j] < r_c2:
                        both = join_all([maps[i].m, maps[j].m])
                        maps[i].m[:] = both
                        maps[j].m[:] = both
        # eq. (6): the simulator's own control law
        v += (
            control_input(
                p, v, targets, sensors.dist2, sensors.contact, cfg.sensing.neighbour_range, r_s, g
            )
            * dt
        )
        p += v * dt
        sensors.refresh()
    team = join_all([m.m for m in maps])
    return (steps + 1) * n, steps * dt, float((team != 0).mean())


def des(cfg: ds.Config) -> tuple[int, float, float]:
    """The discrete-event simulator. Returns (agent-steps, simulated s, final coverage)."""
    r = ds.run(cfg)
    s = r.summary
    return s["agent_steps"], s["sim_time"], s["coverage"]


def measure(name: str, cfg: ds.Config) -> None:
    """Time both on one scenario and print one line each plus the ratio."""
    rates = {}
    for label, fn in (("time-stepped", baseline), ("discrete-event", des)):
        t0 = time.perf_counter()
        agent_steps, sim_t, cov = fn(cfg)
        wall = time.perf_counter() - t0
        rates[label] = agent_steps / wall
        print(
            f"{name:<34} {label:<15} {agent_steps / wall:>10,.0f} agent-steps/s "
            f"{sim_t / wall:>7.2f} sim-s/wall-s   coverage {100 * cov:5.1f} %   ({wall:.1f} s)"
        )
    print(
        f"{name:<34} ratio DES / time-stepped = "
        f"{rates['discrete-event'] / rates['time-stepped']:.2f}"
    )


def main() -> None:
    """Run the two benchmark cases."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-max-paper", type=float, default=120.0)
    ap.add_argument("--t-max-large", type=float, default=60.0)
    args = ap.parse_args()
    # stop_at_full off: both loops simulate the same span of time. The baseline has no
    # circumnavigation or recognition (Sec. 4.3-4.4), so the paired comparison switches
    # them off in both; the full paper scenario is then timed for the simulator alone.
    core = {
        "sim.stop_at_full": False,
        "circumnavigation.enabled": False,
        "recognition.enabled": False,
    }
    paper = ds.load(overrides={"sim.t_max": args.t_max_paper, **core})
    measure(f"paper scenario, {args.t_max_paper:g} s", paper)
    large = ds.load(HERE / "large.toml", {"sim.t_max": args.t_max_large, **core})
    measure(f"20 agents, 200 x 200 m, {args.t_max_large:g} s", large)
    full = ds.load(overrides={"sim.t_max": args.t_max_paper, "sim.stop_at_full": False})
    t0 = time.perf_counter()
    agent_steps, sim_t, cov = des(full)
    wall = time.perf_counter() - t0
    print(
        f"{'paper scenario, full scheme':<34} {'discrete-event':<15} "
        f"{agent_steps / wall:>10,.0f} agent-steps/s {sim_t / wall:>7.2f} sim-s/wall-s   "
        f"coverage {100 * cov:5.1f} %   ({wall:.1f} s)"
    )


if __name__ == "__main__":
    main()
