"""experiments/failure_causes.py: the measurable boundary closes a corner, not a narrow notch."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from des_swarm.config import ObstacleSpec, WorldConfig
from des_swarm.model.reachability import unsensable_in
from des_swarm.model.world import World

HERE = Path(__file__).parents[1] / "experiments"
sys.path.insert(0, str(HERE))  # failure_causes imports nonconvex_scenes
_spec = importlib.util.spec_from_file_location("failure_causes", HERE / "failure_causes.py")
fc = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(fc)

D_O, R_S, GAP = 6.0, 10.0, 2.0


def world(vertices) -> World:
    ob = ObstacleSpec(kind="polygon", vertices=tuple(map(tuple, vertices)))
    return World(WorldConfig(x_range=(-50, 50), y_range=(-50, 50), cell_size=1.0, obstacles=(ob,)))


def closure(w: World) -> tuple[np.ndarray, np.ndarray, int, np.ndarray]:
    """(inside cells closed, inside cells no agent can sense, corner chords, measurable points)."""
    starts = np.array([[-40.0, -40.0]])
    positions = fc.reachable_positions(w, D_O, starts, lattice=2)
    points = fc.measurable_points(w, positions, R_S)[0]
    closed, chords = fc.measurable_closure(w, 0, positions, points, GAP, R_S)
    inside = w.obstacle_cells() == 0
    return closed & inside, inside & unsensable_in(w, D_O, R_S, starts), chords, points


# An L: 30 m arms, 16 m thick; one concave corner, which an agent at d_o sees within r_s.
L_SHAPE = [(-15, -15), (15, -15), (15, 1), (1, 1), (1, 15), (-15, 15)]
# A U whose 6 m notch (narrower than 2 d_o) runs 20 m deep into a 36 m block.
U_SHAPE = [(-18, -18), (18, -18), (18, 18), (3, 18), (3, -2), (-3, -2), (-3, 18), (-18, 18)]


def test_an_L_is_closed_by_its_corner_chord():
    w = world(L_SHAPE)
    closed, deep, chords, points = closure(w)
    assert chords == 1
    assert deep.any()  # there are inside cells no agent can sense
    assert (deep & ~closed).sum() == 0  # and the measurable boundary encloses every one
    # Without the chord the points alone leave the corner open: nothing is enclosed.
    g = w.grid
    bare = fc.window_fill(np.zeros(g.shape, dtype=np.int8), fc.proximity_cells(points, g, GAP),
                          slice(0, g.ny), slice(0, g.nx))  # fmt: skip
    assert not (bare & deep).any()


@pytest.mark.parametrize("turn", [False, True])
def test_a_narrow_notch_leaves_its_walls_open(turn):
    v = np.array(U_SHAPE, dtype=float)
    if turn:  # either orientation, any rotation
        c, s = np.cos(0.4), np.sin(0.4)
        v = v[::-1] @ np.array([[c, -s], [s, c]]).T
    closed, deep, _, _ = closure(world(v))
    assert (deep & ~closed).sum() > 50  # the block round the notch: the notch leaks it
