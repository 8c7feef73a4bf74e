"""experiments/nonconvex_scenes.py: every family loads, validates and keeps its gaps."""

from __future__ import annotations

import importlib.util
import itertools
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

import des_swarm as ds
from des_swarm.config import ObstacleSpec, WorldConfig
from des_swarm.model.enclosure import POCKET_REACH, corner_chord
from des_swarm.model.polygons import signed_area
from des_swarm.model.recognition import jump_shows_concave
from des_swarm.model.world import WALL, World

PATH = Path(__file__).parents[1] / "experiments" / "nonconvex_scenes.py"
_spec = importlib.util.spec_from_file_location("nonconvex_scenes", PATH)
scenes = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(scenes)

SEEDS = (0, 1, 2)
PINNED = {"circumnavigation.leave_other": False, "circumnavigation.free_side": False}
"""Tests that document one mechanism on one scene's trajectories, measured before
``circumnavigation.leave_other`` and ``circumnavigation.free_side`` were on by default:
they pin both off to keep them."""


def alone(ob: ObstacleSpec, extent: float) -> World:
    h = extent / 2
    return World(WorldConfig(x_range=(-h, h), y_range=(-h, h), cell_size=1.0, obstacles=(ob,)))


def boundary_samples(ob: ObstacleSpec, step: float = 0.05) -> np.ndarray:
    """Points on an obstacle's boundary, every ``step`` metres."""
    if ob.kind == "circle":
        a = np.linspace(0, 2 * np.pi, int(2 * np.pi * ob.radius / step), endpoint=False)
        return np.column_stack([np.cos(a), np.sin(a)]) * ob.radius + ob.center
    v = np.array(ob.vertices)
    out = []
    for a, b in zip(v, np.roll(v, -1, axis=0), strict=True):
        k = max(int(np.linalg.norm(b - a) / step), 1)
        out.append(a + np.linspace(0, 1, k, endpoint=False)[:, None] * (b - a))
    return np.concatenate(out)


@pytest.mark.parametrize("family, seed", list(itertools.product(scenes.FAMILIES, SEEDS)))
def test_scene_loads_and_keeps_its_gaps(family, seed, tmp_path):
    out = tmp_path / "scene.toml"
    scenes.main([family, "--seed", str(seed), "--out", str(out)])
    cfg = ds.load(out)
    obs = cfg.world.obstacles
    assert len(obs) == 4
    assert sum(o.kind == "circle" for o in obs) == 1
    world = World(cfg.world)
    nonconvex = [k for k, o in enumerate(obs) if o.kind == "polygon"][:2]
    poly_index = {k: j for j, k in enumerate(k for k, o in enumerate(obs) if o.kind == "polygon")}
    if family not in ("blob", "mixed"):
        assert not world.convex[[poly_index[k] for k in nonconvex]].any()
    assert world.convex[poly_index[3]]  # the convex polygon
    # Gaps, with the world's own geometry: each obstacle's boundary against every other one.
    worlds = [alone(o, 100.0) for o in obs]
    for i, j in itertools.permutations(range(4), 2):
        d = worlds[j].clearance(boundary_samples(obs[i]))
        assert d.min() >= 12.0 - 1e-6, (i, j, d.min())
    (x0, y0), (x1, y1) = world.bounds
    for o in obs:
        s = boundary_samples(o)
        assert (
            np.minimum.reduce([s[:, 0] - x0, x1 - s[:, 0], s[:, 1] - y0, y1 - s[:, 1]]).min() >= 12
        )
    assert world.truth.min() == -1 and (world.truth == 1).mean() > 0.5


def test_same_seed_same_scene_and_seeds_differ():
    assert scenes.scene("mixed", 4) == scenes.scene("mixed", 4)
    assert scenes.scene("mixed", 4) != scenes.scene("mixed", 5)
    assert scenes.scene("L", 4) != scenes.scene("U", 4)


def test_no_candidate_has_a_degenerate_side():
    """Mixed seed 29 once drew a convex polygon whose two vertices rounded onto one."""
    seen = []
    original = scenes._candidate

    def spy(kind, rng, lo, hi):
        ob = original(kind, rng, lo, hi)
        if ob is not None and ob.kind == "polygon":
            v = np.array(ob.vertices)
            seen.append(np.hypot(*(np.roll(v, -1, axis=0) - v).T).min())
        return ob

    scenes._candidate = spy
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)  # the 0/0 of a zero-length side
            assert scenes.scene("mixed", 29) == scenes.scene("mixed", 29)
    finally:
        scenes._candidate = original
    assert seen and min(seen) >= 1e-3


def test_config_is_validated_and_runs():
    cfg = scenes.config("U", 1).replace({"sim.t_max": 0.5})
    r = ds.run(cfg, seed=0)
    assert r.summary["sim_time"] == 0.5


def test_larger_area_and_more_obstacles():
    tables = scenes.scene("star", 2, extent=200.0, nonconvex=5, convex=4)
    cfg = ds.config.from_dict(
        {"world": {"x_range": [-100.0, 100.0], "y_range": [-100.0, 100.0], "obstacles": tables}}
    )
    assert len(cfg.world.obstacles) == 9


def test_unknown_family_and_no_room_are_refused():
    with pytest.raises(ValueError, match="family 'Z'.*allowed: L, U"):
        scenes.scene("Z", 0)
    with pytest.raises(RuntimeError, match="no room"):
        scenes.scene("U", 0, extent=60.0, nonconvex=4, attempts=2, tries=20)


def test_probe_runs_and_rereads_its_runs_alike(tmp_path, capsys):
    spec = importlib.util.spec_from_file_location(
        "nonconvex_probe", PATH.with_name("nonconvex_probe.py")
    )
    probe = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(probe)
    probe.main(["--families", "U", "--t-max", "3", "--max-gap", "2", "inf", "--out", str(tmp_path)])
    live = capsys.readouterr().out.splitlines()
    probe.main(["--from-runs", str(tmp_path), "--max-gap", "2", "inf"])
    again = capsys.readouterr().out.splitlines()
    assert live == again and len(live) == 2
    assert live[0].split()[:3] == ["family", "seed", "reach_cov"]


@pytest.mark.parametrize(
    ("family", "seed", "loss"),
    [
        ("U", 9, 0.5),  # the recogniser closed its polygon across the notch: 29 false cells
        ("U", 0, 0.0),  # the paper's recogniser filled this U's notch (46 false cells)
        ("star", 7, 0.0),
    ],
)
def test_non_convex_obstacles_are_never_filled_wrongly(family, seed, loss):
    cfg = scenes.config(family, seed).replace({"sim.t_max": 400.0, "radio.loss": loss})
    s = ds.run(cfg, seed=seed).summary
    assert s["fill_false_cells"] == 0


@pytest.mark.parametrize("margin", [1.0, 0.0])
def test_a_blob_corner_chord_fills_no_free_cell_past_its_lines_corner(margin):
    """Mixed seed 164 (found on seeds nobody tuned on): agent 0's chord of the blob.

    At 64 s the chord's pocket is known and the loop closes; the blob's sides
    bend away from the free space beyond the lines' corner, and with no
    ``recognition.pocket_margin`` four free cells there, just outside the
    triangle, are filled.
    """
    cfg = scenes.config("mixed", 164).replace(
        {"recognition.boundary_policy": "catch_up", "recognition.pocket_margin": margin}
    )
    sim = ds.Simulation(cfg, seed=164)
    sim.run_until(66.0)
    assert any(e.kind == "enclosure_fill" and e.obstacle == 0 for e in sim.agents[0].events)
    free = sim.world.obstacle_cells() < 0
    false = sum(int((a.filled & free).sum()) for a in sim.agents)
    assert (false == 0) == (margin > 0)


def test_the_cells_a_widened_pocket_leaves_are_sensed_from_the_corner_view():
    """Plus seed 161: a corner chord's sides are not measured straight (one foot each).

    The widened pocket keeps the fill off three inside cells at the corner;
    tracked to the corner's view they are sensed, and the run completes. Without
    the views they were left at 400 s.
    """
    cfg = scenes.config("plus", 161).replace(
        {"recognition.boundary_policy": "catch_up", "sim.t_max": 400.0}
    )
    s = ds.run(cfg, seed=161).summary
    assert s["fill_false_cells"] == 0 and s["determinable_coverage"] == 1.0


def test_the_enclosure_fill_identifies_an_L_and_off_leaves_it_unidentified():
    """Pooled boundary points and concave-corner chords close the L's loop: the team fills it."""
    cfg = scenes.config("L", 1).replace({"sim.t_max": 200.0})
    sim = ds.Simulation(cfg, seed=1)
    on = sim.run().summary
    assert on["fill_false_cells"] == 0
    assert on["reachable_coverage"] >= 1.0  # both L's filled: 100 % by 200 s
    # Chords travel: some agent holds a chord it did not find itself.
    found = [sum(e.kind == "corner_chord" for e in a.events) for a in sim.agents]
    held = [sum(len(a.chords.chords(k)) for k in (0, 1)) for a in sim.agents]
    assert any(h > f for h, f in zip(held, found, strict=True))
    off = ds.run(cfg.replace({"recognition.enclosure_fill": False}), seed=1).summary
    assert off["obstacle_0_known"] < 1.0 and off["obstacle_1_known"] < 1.0  # insides left


def test_a_corner_whose_jumps_fall_beyond_r_s_is_closed_by_the_known_pocket():
    """Plus seed 23: every jump at one concave corner of obstacle 0 came from over r_s away.

    With ``recognition.chord_pocket_known`` a chord there counts once its pocket
    is identified on the finder's map, the loop closes and the plus is filled;
    without it the inside stays unknown to the end. No fill marks a free cell.
    The scene's trajectories as measured: with the hull closure at 6 m, as it
    was (the convex obstacles' hull fills steer the agents, and the runs are
    chaotic).
    """
    cfg = scenes.config("plus", 23).replace(
        {"sim.t_max": 400.0, "recognition.hull_max_gap": 6.0, **PINNED}
    )
    world = World(cfg.world)
    inside = world.obstacle_cells() == 0
    on = ds.run(cfg, seed=23)
    off = ds.run(cfg.replace({"recognition.chord_pocket_known": False}), seed=23)
    assert on.summary["fill_false_cells"] == 0 == off.summary["fill_false_cells"]
    assert int((off.maps["team"][inside] == 0).sum()) > 100
    assert int((on.maps["team"][inside] == 0).sum()) == 0


def test_a_narrow_notch_is_never_filled():
    """U seed 2: both notches (4.8 and 4.4 m) are narrower than 2 d_o; their cells stay unfilled."""
    cfg = scenes.config("U", 2).replace({"sim.t_max": 250.0})
    r = ds.run(cfg, seed=2)
    team, truth = r.maps["team"], r.maps["truth"]
    world = World(cfg.world)
    for ob in cfg.world.obstacles:
        if ob.kind != "polygon" or len(ob.vertices) != 8:
            continue
        v = np.array(ob.vertices)
        hull = alone(ObstacleSpec(kind="polygon", vertices=tuple(map(tuple, v[[0, 1, 2, 7]]))), 100)
        notch = (hull.truth == -1) & (world.truth == 1)
        # Cells a boundary point can fall in are occupied by sensing (Sec. 4.2), not by a fill.
        xy = np.stack(np.meshgrid(world.grid.xc, world.grid.yc), axis=-1)[notch]
        notch[notch] = world.clearance(xy) > 0.75
        assert notch.sum() > 20
        assert not (team[notch] == -1).any()
    assert r.summary["fill_false_cells"] == 0
    assert (team[truth == -1] == -1).mean() > 0  # something was filled


def test_cells_closed_off_by_narrow_mouths_stop_being_targets():
    """U seed 5: the U's insides, open at notches no agent can enter, are settled, not chased.

    Without settling the agents keep choosing never-identified cells inside the
    U's (and hand them to each other by crossed swaps) while free area is left;
    with it, no target is chosen in a settled cell, nothing settled is filled,
    and the free cells an agent can sense are identified but for a few dozen
    (48 at 400 s, scattered along walls, against 640 without settling). The
    scene's trajectories as measured, with the hull closure at 6 m as it was
    (with 2 m the run without settling happens to explore its free cells too).
    """
    cfg = scenes.config("U", 5).replace(
        {"sim.t_max": 400.0, "recognition.hull_max_gap": 6.0, **PINNED}
    )
    sim = ds.Simulation(cfg, seed=5)
    chosen_settled = []
    for a in sim.agents:  # every target as it is set, against the cells settled then
        set_target = a._set_target

        def spy(target, reason, a=a, set_target=set_target):
            if reason != "done" and a._settled_at(target):
                chosen_settled.append((a.i, reason, target))
            set_target(target, reason)

        a._set_target = spy
    r = sim.run()
    assert not chosen_settled
    truth = r.maps["truth"]
    assert r.summary["fill_false_cells"] == 0
    settled = [np.concatenate(list(a._settled.values())) for a in sim.agents if a._settled]
    assert settled  # some agent closed a loop with a narrow mouth
    for a, idx in zip((a for a in sim.agents if a._settled), settled, strict=True):
        assert (truth.reshape(-1)[idx] == 1).sum() > 0  # a notch's free cells among them
        assert not np.isin(idx, np.flatnonzero(a.filled)).any()  # never filled
    free_known = r.summary["unreachable_free_cells"] + int(
        ((r.maps["team"] != 0) & (truth == 1)).sum()
    )
    off = ds.run(cfg.replace({"recognition.enclosure_settle": False}), seed=5)
    free_known_off = off.summary["unreachable_free_cells"] + int(
        ((off.maps["team"] != 0) & (truth == 1)).sum()
    )
    total_free = int((truth == 1).sum())
    assert total_free - free_known < 100 < total_free - free_known_off  # 640 free cells left off


def test_the_cells_a_narrow_mouth_closes_off_that_can_be_sensed_are_sensed():
    """U seed 0: both U's have notches narrower than 2 d_o (6.5 and 10.8 m wide).

    A free cell of the 6.5 m notch, (21.5, -16.5), lies 9.8 m from the mouth's
    view (d_o from both corners) and farther than r_s from wherever
    circumnavigation at d_tan takes an agent; inside cells 3-4 m deep in the
    U's walls are as far. Before they were kept as targets and tracked via
    their views, they were settled with the cells no agent can sense, and the
    run ended one to five cells short of everything that is determinable.
    """
    cfg = scenes.config("U", 0).replace({"sim.t_max": 400.0})
    sim = ds.Simulation(cfg, seed=0)
    r = sim.run()
    s = r.summary
    assert s["fill_false_cells"] == 0
    assert s["unreachable_free_cells"] > 0 and s["undeterminable_inside_cells"] > 0
    assert s["determinable_coverage"] == 1.0
    row, col = sim.world.grid.cell_index(21.5, -16.5)
    assert r.maps["truth"][row, col] == 1 and r.maps["team"][row, col] != 0
    views = [m[2] for a in sim.agents for k in range(4) for m in a.mouths.chords(k)]
    assert min(math.dist(v, (21.5, -16.5)) for v in views) <= cfg.sensing.r_s


def test_narrow_mouths_are_shared_so_no_teammate_chases_what_they_close_off():
    """U seed 27: one agent sees the 4.8 m mouth of U 0; before mouths were sent, the
    other two kept choosing targets inside that U (swapping them back to the first
    by the crossed criterion) from 200 s on, and 226 free cells stayed unvisited."""
    cfg = scenes.config("U", 27).replace({"sim.t_max": 400.0, **PINNED})
    sim = ds.Simulation(cfg, seed=27)
    r = sim.run()
    assert sum(len(a.mouths.chords(0)) > 0 for a in sim.agents) >= 2  # sent once: best effort
    assert r.summary["fill_false_cells"] == 0
    assert r.summary["determinable_coverage"] == 1.0


def test_a_corner_chord_waits_for_its_pocket_and_its_unknown_cells_are_tracked_to_the_view():
    """A corner passed beyond r_s: its chord counts once the pocket is sensed, not only at the
    jump, and the pocket's unknown cells are reached from the corner's view."""
    from des_swarm.model.enclosure import corner_view, pocket_cells
    from des_swarm.model.infomap import IDENTIFIED

    sim = ds.Simulation(scenes.config("L", 0), seed=0)
    agent = sim.agents[0]
    tri = np.array([[10.0, 0.0], [0.0, 10.0], [0.0, 0.0]])  # a, b and the corner
    agent._pending_chord(1, tri)
    agent._pending_chord(1, tri + [[0.01, 0.0], [0.0, 0.01], [0.0, 0.0]])  # the same corner
    assert len(agent._pending[1]) == 1
    agent._settle_pending()
    assert len(agent.chords.chords(1)) == 0 and len(agent._pending[1]) == 1
    pocket = pocket_cells(sim.world.grid, tri.reshape(1, 3, 2))
    cells, views = agent._corner_views[1]
    assert len(cells) == pocket.sum()  # all unknown yet
    np.testing.assert_allclose(views, np.repeat([corner_view(tri, 6.0)], len(cells), axis=0))
    np.testing.assert_allclose(agent._view_for(np.array([0.5, 0.5])), (6.0, 6.0))
    agent.map.m[pocket] = IDENTIFIED
    agent._settle_pending()
    np.testing.assert_allclose(agent.chords.chords(1), [tri])
    assert agent._pending[1] == [] and 1 not in agent._corner_views
    assert [e.kind for e in agent.events] == ["corner_chord"]


def test_a_plus_corner_passed_beyond_r_s_is_closed_from_its_view():
    """plus seed 23: obstacle 1's corner was passed 12-13 m away; its chord waited for a
    pocket no agent sensed, and 178 inside cells stayed unknown at 400 s. Tracked to the
    corner's view, the pocket is sensed and the run completes."""
    cfg = scenes.config("plus", 23).replace({"sim.t_max": 400.0, **PINNED})
    r = ds.run(cfg, seed=23)
    assert r.summary["fill_false_cells"] == 0
    assert r.summary["reachable_coverage"] == 1.0
    off = ds.run(cfg.replace({"recognition.corner_views": False}), seed=23)
    assert off.summary["reachable_coverage"] < 1.0


def test_too_close_memory_ends_a_flip_between_two_conflicts():
    """U seed 23: two conflicts sent agent 0 back and forth between two targets at every tick.

    With the paper's rule (memory 0) each too_close re-choice excludes only the
    conflict of the moment; the discs excluded in the last second now stay
    excluded, so the agent settles on a third target.
    """
    cfg = scenes.config("U", 23).replace({"sim.t_max": 300.0, **PINNED})

    def worst_second(memory: float) -> int:
        r = ds.run(cfg.replace({"recalc.too_close_memory": memory}), seed=23)
        t = np.array([x.t for x in r.targets if x.reason == "too_close"])
        return int(np.bincount(t.astype(int)).max()) if len(t) else 0

    assert worst_second(0.0) >= 15  # a re-choice at most ticks of some second
    assert worst_second(1.0) <= 3


def test_a_hull_fill_leaves_a_narrow_notch_of_a_large_scene_alone():
    """U seed 100 on 200 m (6 non-convex, 4 convex obstacles), 10 agents: by 60 s a hull
    fill had closed a U across its 4.8 m notch from points traced on both sides of it."""
    cfg = scenes.config("U", 100, 200.0, nonconvex=6, convex=4).replace(
        {"sim.t_max": 60.0, "agents.count": 10, **PINNED}
    )
    assert ds.run(cfg, seed=100).summary["fill_false_cells"] == 0
    old = cfg.replace({"recognition.hull_max_gap": 6.0})
    assert ds.run(old, seed=100).summary["fill_false_cells"] > 50


def test_a_hull_side_whose_middle_alone_faces_a_neighbour_is_not_closed():
    """L seed 66: at 2 s a hull fill spanned the V-shaped L's two arm tips. That 26 m side had
    no sensed point, and only its middle lies within 2 d_o of the other L; 33 free cells
    were filled when the cluster exception tested the midpoint alone."""
    cfg = scenes.config("L", 66).replace({"sim.t_max": 20.0})
    assert ds.run(cfg, seed=66).summary["fill_false_cells"] == 0


def _follow(
    world: World, k: int, p: np.ndarray, d: float, sense: int, n: int, weave: float = 0.0
) -> tuple:
    """Positions of a walk round obstacle column k, 0.1 m a step, and the closest points:
    each step goes along the tangent, then back to distance d + weave sin(step / 20)."""
    ps, qs = [], []
    for step in range(n):
        at = d + weave * math.sin(step / 20)
        c = world.contacts(p[None])
        q = c.point[0, k]
        r = p - q
        r /= np.hypot(*r)
        ps.append(p.copy())
        qs.append(q.copy())
        p = q + at * r + 0.1 * sense * np.array([-r[1], r[0]])
        q2 = world.contacts(p[None]).point[0, k]
        r2 = (p - q2) / np.hypot(*(p - q2))
        p = q2 + at * r2
    return np.array(ps), np.array(qs)


@settings(max_examples=30, deadline=None)
@given(
    family=st.sampled_from(["L", "U", "T", "plus", "star"]),
    shape_seed=st.integers(0, 10_000),
    d=st.floats(5.0, 9.5),
    sense=st.sampled_from([-1, 1]),
    weave=st.floats(0.0, 2.0),
)
@example(family="U", shape_seed=2048, d=9.0, sense=-1, weave=1.0)  # a U's parallel arms
def test_every_corner_chord_of_a_walk_has_a_true_concave_corner(
    family, shape_seed, d, sense, weave
):
    """A walk round a generated polygon at a distance d (0.1 m a sample), as an agent
    follows one: every chord ``enclosure.corner_chord`` gives, within the reach the agents
    allow a corner beyond r_s (``POCKET_REACH`` r_s, r_s = 10 m) and one foot a side, has
    its corner C at a reflex vertex of the polygon and its ends on that vertex's two sides.
    With no range limit, the two near-parallel arms of a U (shape seed 2048, d = 9 m) gave
    a "corner" 300 km away.

    The mouths of U's and the tips of short arms must give none (a wrong chord would close
    a notch); ``corner_chord`` only ever sees exact closest points, as the agents do. When
    written, 19 of 30 examples gave chords (55 in all), and ``corner_chord`` with its
    corner taken on the wrong side's line failed 4 of 30 such walks.
    """
    ob = scenes._candidate(family, np.random.default_rng(shape_seed), -40.0, 40.0)
    assume(ob is not None)
    v = np.array(ob.vertices, float)
    if signed_area(v) < 0:
        v = v[::-1]
    prev, nxt = np.roll(v, 1, axis=0), np.roll(v, -1, axis=0)
    e1, e2 = v - prev, nxt - v
    reflex = np.flatnonzero(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] < 0)
    world = alone(ob, 120.0)
    k = int(np.flatnonzero(world.ident != WALL)[0])
    start = v[np.argmax(v[:, 1])] + np.array([0.0, d])  # above the highest vertex
    p, q = _follow(world, k, start, d, sense, 1500, weave)
    for i in range(len(p) - 3):
        if not jump_shows_concave(p[i + 1], q[i + 1], p[i + 2], q[i + 2]):
            continue
        chord = corner_chord(p[i : i + 4], q[i : i + 4], POCKET_REACH * 10.0)
        if chord is None:
            continue
        a_end, b_end, corner = chord
        dist = np.hypot(*(v[reflex] - corner).T)
        assert dist.min() < 1e-6, f"corner {corner} is no reflex vertex"
        j = reflex[int(np.argmin(dist))]
        sides = [(prev[j], v[j]), (v[j], nxt[j])]
        for end in (a_end, b_end):
            off = min(
                abs((y - x)[0] * (end - x)[1] - (y - x)[1] * (end - x)[0]) / np.hypot(*(y - x))
                for x, y in sides
            )
            assert off < 1e-6, f"chord end {end} is off the corner's sides"


def test_an_agent_follows_into_a_bay_between_2_d_o_and_2_d_tan_wide():
    """U seed 22 (a 12.9 m bay; d_o = 6, d_tan = 7 m): with ``circumnavigation.enter_bays``
    an agent rounding a mouth corner finds the mouth and follows into the bay at the lower
    distance, and the run identifies every determinable cell (0.981 without)."""
    cfg = scenes.config("U", 22).replace(
        {"sim.t_max": 400.0, "circumnavigation.enter_bays": True, **PINNED}
    )
    r = ds.run(cfg, seed=0)
    events = ds.events_frame(r)
    assert (events.kind == "circumnavigation_bay").any()
    assert r.summary["fill_false_cells"] == 0
    assert r.summary["determinable_coverage"] == 1.0


def test_sticking_to_the_followed_obstacle_takes_agents_into_a_bay_beside_a_neighbour():
    """L seed 69: the L's bay opens towards another obstacle about 15 m away.

    Following the nearest obstacle (the paper), an agent rounding the bay's
    first corner turns to the neighbour, then back to the L's far corner: no
    agent comes within 10 m of the bay's concave corner in 150 s, no chord of
    it is found, and the L's inside stays unknown. With
    ``circumnavigation.stick`` the agents follow the L into the bay; its
    chord closes the L, and every determinable cell is known by 150 s.
    """
    cfg = scenes.config("L", 69).replace({"sim.t_max": 150.0, **PINNED})
    corner = np.asarray(cfg.world.obstacles[0].vertices)[3]  # the L's concave corner
    seen = {}
    for stick in (False, True):
        sim = ds.Simulation(cfg.replace({"circumnavigation.stick": stick}), seed=69)
        r = sim.run()
        p = r.track_p.reshape(-1, 2)
        closest = float(np.hypot(*(p - corner).T).min())
        chords = [a.chords.chords(0) for a in sim.agents]
        at_corner = any(len(c) and np.hypot(*(c[:, 2] - corner).T).min() < 0.5 for c in chords)
        seen[stick] = (closest, at_corner, r.summary)
    closest, at_corner, s = seen[False]
    assert closest > 10.0 and not at_corner and s["obstacle_0_known"] < 0.9
    closest, at_corner, s = seen[True]
    assert closest < 9.0 and at_corner and s["obstacle_0_known"] == 1.0
    assert s["determinable_coverage"] == 1.0 and s["fill_false_cells"] == 0
    assert s["min_obstacle_distance"] > 5.0 and s["min_agent_distance"] > 6.0


def test_an_agent_rounding_one_obstacle_leaves_when_only_another_blocks_its_target():
    """U seed 111: agent 2's targets lie inside a U, behind a triangle it rounds.

    With ``circumnavigation.leave_clear`` alone, the U's occupied cells on the
    line to the target keep the agent rounding the triangle (from 60 s to 200 s
    it never leaves it), and the team leaves most of the free area in two
    corners unvisited. With ``circumnavigation.leave_other`` only the
    triangle's own boundary on that line keeps it rounding: it leaves, and
    by 200 s the team knows all but a few of the determinable cells.
    """
    cfg = scenes.config("U", 111).replace({"sim.t_max": 200.0, "circumnavigation.free_side": False})
    out = {}
    for other in (False, True):
        sim = ds.Simulation(cfg.replace({"circumnavigation.leave_other": other}), seed=111)
        s = sim.run().summary
        leaves = sum(e.kind == "circumnavigation_leave" and e.t > 60 for e in sim.agents[2].events)
        out[other] = (s, leaves)
    (s, leaves) = out[False]
    assert leaves == 0 and s["determinable_coverage"] < 0.9
    (s, leaves) = out[True]
    assert leaves > 0 and s["determinable_coverage"] > 0.99 and s["fill_false_cells"] == 0
    assert s["min_obstacle_distance"] > 5.0 and s["min_agent_distance"] > 6.0


def test_a_target_beside_a_long_side_is_tracked_not_followed_round_the_obstacle():
    """U seed 60: the free corner of the area beside the rotated U's long outer side.

    Following every obstacle within d_tan (the paper), an agent whose target lies
    in that corner follows the side, which leads it past the target, and eq. 23
    lets it leave only where its heading points at the target: it goes on round
    the U, the lap release sets the target aside, and the corner's free cells stay
    unknown at 200 s. With ``circumnavigation.free_side`` an agent whose target
    lies on its side of the tangent at the closest point tracks it (eq. 13), and
    the team knows every cell of the scene by 200 s.
    """
    cfg = scenes.config("U", 60).replace({"sim.t_max": 200.0})
    world = World(cfg.world)
    g = world.grid
    corner = (g.xc[None, :] > 25.0) & (g.yc[:, None] < -25.0) & (world.truth == 1)
    out = {}
    for free_side in (False, True):
        r = ds.run(cfg.replace({"circumnavigation.free_side": free_side}), seed=60)
        out[free_side] = (int((r.maps["team"][corner] == 0).sum()), r.summary)
    left, s = out[False]
    assert left > 100 and s["coverage"] < 0.99
    left, s = out[True]
    assert left == 0 and s["coverage"] == 1.0 and s["fill_false_cells"] == 0
    assert s["min_obstacle_distance"] > 5.0 and s["min_agent_distance"] > 6.0
