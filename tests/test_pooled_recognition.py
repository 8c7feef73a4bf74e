"""Pooled boundary points, hull fill and arc fit (not in the paper; docs/design.md).

The shapes are drawn at random (Hypothesis); the points are exact boundary
points as the closest-point sensor gives them. Invariants: a hull fill never
marks a cell whose centre is outside the obstacle; an arc fit accepts a
sensed circular arc and refuses any polygon's points, even its vertices alone.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from des_swarm.comm.messages import decode_boundary, encode_boundary
from des_swarm.model.circumnavigation import TRACK, Circumnavigator, Params
from des_swarm.model.recognition import BoundaryStore, arc_circle, hull_cells

XC = np.arange(-50, 50) + 0.5
YC = np.arange(-50, 50) + 0.5


def _polygon(n: int, radius: float, rot: float, c: tuple[float, float]) -> np.ndarray:
    a = rot + np.arange(n) * 2 * math.pi / n
    return np.array(c) + radius * np.column_stack([np.cos(a), np.sin(a)])


def _on_polygon(verts: np.ndarray, step: float, rng: np.random.Generator) -> np.ndarray:
    """Points along the polygon's sides, ``step`` apart, vertices included, shuffled."""
    out = []
    for a, b in zip(verts, np.roll(verts, -1, axis=0), strict=True):
        t = np.linspace(0, 1, max(2, int(np.linalg.norm(b - a) / step)), endpoint=False)
        out.append(a + t[:, None] * (b - a))
    pts = np.vstack(out)
    return pts[rng.permutation(len(pts))]


def _inside_polygon(verts: np.ndarray) -> np.ndarray:
    x, y = XC[None, :], YC[:, None]
    mask = np.ones((len(YC), len(XC)), dtype=bool)
    for a, b in zip(verts, np.roll(verts, -1, axis=0), strict=True):
        mask &= (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0]) > 0
    return mask


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(3, 8),
    radius=st.floats(3.0, 25.0),
    rot=st.floats(0, 2 * math.pi),
    keep=st.floats(0.05, 1.0),
    seed=st.integers(0, 2**16),
)
def test_hull_fill_never_leaves_a_convex_polygon(n, radius, rot, keep, seed):
    rng = np.random.default_rng(seed)
    verts = _polygon(n, radius, rot, (3.3, -2.1))
    pts = _on_polygon(verts, 0.3, rng)
    pts = pts[: max(1, int(keep * len(pts)))]  # any part of the contour
    fill = hull_cells(XC, YC, pts)
    assert not (fill & ~_inside_polygon(verts)).any()


def test_hull_of_a_whole_contour_fills_the_inside_but_a_rim():
    verts = _polygon(4, 20.0, 0.3, (0.0, 0.0))
    fill = hull_cells(XC, YC, _on_polygon(verts, 0.25, np.random.default_rng(0)))
    inside = _inside_polygon(verts)
    assert fill.sum() >= inside.sum() - 4 * 40  # at most a one-cell rim along the sides
    assert not (fill & ~inside).any()


@pytest.mark.parametrize("arc_deg", [100, 200, 360])
def test_arc_fit_recovers_a_circle_from_an_arc(arc_deg):
    c, r = np.array([12.0, -7.0]), 9.0
    a = 0.4 + np.linspace(0, math.radians(arc_deg), 300)
    pts = c + r * np.column_stack([np.cos(a), np.sin(a)])
    circle = arc_circle(pts, 90.0, 0.01, 1.5, 140.0)
    assert circle is not None
    assert np.hypot(*(np.array(circle.center) - c)) < 1e-6
    assert abs(circle.radius - r) < 1e-6


def test_arc_fit_refuses_short_arcs_and_sparse_arcs():
    c, r = np.array([0.0, 0.0]), 9.0

    def on_circle(a):
        return c + r * np.column_stack([np.cos(a), np.sin(a)])

    assert arc_circle(on_circle(np.linspace(0, math.radians(60), 100)), 90, 0.01, 1.5, 140) is None
    sparse = np.linspace(0, 2 * math.pi, 12, endpoint=False)  # 4.7 m apart on the arc
    assert arc_circle(on_circle(sparse), 90, 0.01, 1.5, 140) is None
    assert arc_circle(on_circle(np.linspace(0, 2 * math.pi, 100)), 90, 0.01, 1.5, 140) is not None


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(3, 12),
    radius=st.floats(4.0, 25.0),
    rot=st.floats(0, 2 * math.pi),
    seed=st.integers(0, 2**16),
)
def test_arc_fit_refuses_every_polygon(n, radius, rot, seed):
    verts = _polygon(n, radius, rot, (-4.0, 5.0))
    rng = np.random.default_rng(seed)
    assert arc_circle(_on_polygon(verts, 0.25, rng), 90.0, 0.01, 1.5, 140.0) is None
    # Its vertices alone lie on a circle: refused, too far apart (or too few).
    assert arc_circle(np.repeat(verts, 3, axis=0), 90.0, 0.01, 1.5, 140.0) is None


def test_boundary_store_keeps_a_point_once_per_lattice_cell_and_marks_fresh():
    store = BoundaryStore(0.25)
    assert store.add(3, np.array([[0.01, 0.01], [0.02, 0.02], [1.0, 1.0]])) == 2
    assert store.add(3, np.array([[0.03, 0.03]])) == 0
    fresh = store.take_fresh()
    assert list(fresh) == [3] and len(fresh[3]) == 2
    assert store.take_fresh() == {}
    assert store.add(3, np.array([[2.0, 2.0]]), relay=False) == 1
    assert store.take_fresh() == {}
    assert len(store.points(3)) == 3 and store.obstacles == [3]


def test_boundary_messages_round_trip_and_split_to_fit():
    pts = np.random.default_rng(1).uniform(-100, 100, size=(50, 2))
    whole = encode_boundary(7, pts, math.inf)
    assert len(whole) == 1 and len(whole[0]) == 4 + 8 * 50
    k, back = decode_boundary(whole[0])
    assert k == 7 and np.abs(back - pts).max() < 1e-4
    parts = encode_boundary(7, pts, 4 + 8 * 16)
    assert [len(decode_boundary(p)[1]) for p in parts] == [16, 16, 16, 2]


def test_each_full_lap_round_one_obstacle_is_reported_once():
    nav = Circumnavigator(Params(lap_release=True, stall_time=0.0))
    events = []
    for k in range(420):  # an agent going round a point obstacle at 6.5 m, counter-clockwise
        a = 2 * math.pi * k / 200
        p = 6.5 * np.array([math.cos(a), math.sin(a)])
        v = np.array([-math.sin(a), math.cos(a)])
        events.append(nav.step(p, v, -3 * p, np.zeros(2), 6.5, 0, k * 0.05))
    assert events.count("lap") == 2
    assert nav.mode != TRACK or events[-1] == "lap"
    off = Circumnavigator(Params(lap_release=False, stall_time=0.0))
    for k in range(400):
        a = 2 * math.pi * k / 200
        p = 6.5 * np.array([math.cos(a), math.sin(a)])
        v = np.array([-math.sin(a), math.cos(a)])
        assert off.step(p, v, -3 * p, np.zeros(2), 6.5, 0, k * 0.05) != "lap"


def test_a_blocked_line_to_the_target_keeps_the_agent_rounding():
    def rounding(blocked: bool) -> str | None:
        nav = Circumnavigator(Params(stall_time=0.0))
        target = np.array([40.0, 0.0])
        nav.step(np.array([0.0, -6.5]), np.array([1.0, 0.0]), target, np.zeros(2), 6.5, 0)
        nav.step(np.array([2.0, -7.5]), np.array([1.0, 0.0]), target, np.zeros(2), 7.8, 0)
        nav.path_blocked = blocked
        p3 = np.array([8.0, -8.0])
        return nav.step(p3, target - p3, target, np.zeros(2), 11.0, 0)

    assert rounding(False) == "leave"  # eq. (23)
    assert rounding(True) is None  # the map shows the obstacle in the way: keep rounding
