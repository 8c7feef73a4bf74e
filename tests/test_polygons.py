"""Non-convex simple polygons in the world: inside, ground truth, contacts, line of sight.

The oracles are independent of the code under test: the winding number by
summed angles (not the crossing number), dense sampling of the boundary for
closest points, and dense sampling of segments for line of sight.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from des_swarm.config import ObstacleSpec, WorldConfig
from des_swarm.model import polygons as poly
from des_swarm.model.world import World, _padded_edges

L_SHAPE = ((0.0, 0.0), (20.0, 0.0), (20.0, 8.0), (8.0, 8.0), (8.0, 20.0), (0.0, 20.0))
U_SHAPE = (
    (-20.0, -20.0), (0.0, -20.0), (0.0, 0.0), (-6.0, 0.0), (-6.0, -12.0), (-14.0, -12.0),
    (-14.0, 0.0), (-20.0, 0.0),
)  # fmt: skip


def star(n: int, r_in: float, r_out: float, centre=(0.0, 0.0), phase=0.0):
    """A simple star polygon with n points (2n vertices), counter-clockwise."""
    k = np.arange(2 * n)
    r = np.where(k % 2 == 0, r_out, r_in)
    a = phase + math.pi * k / n
    return tuple(zip(centre[0] + r * np.cos(a), centre[1] + r * np.sin(a), strict=True))


def random_star_shaped(rng: np.random.Generator, n: int, centre, r_min: float, r_max: float):
    """Random simple polygon: sorted random angles, random radii (star-shaped about centre)."""
    a = np.sort(rng.uniform(0, 2 * math.pi, n))
    a = a[np.diff(np.concatenate([a, [a[0] + 2 * math.pi]])) > 1e-3]
    r = rng.uniform(r_min, r_max, len(a))
    pts = np.column_stack([centre[0] + r * np.cos(a), centre[1] + r * np.sin(a)])
    return tuple(map(tuple, pts))


def winding(verts, x, y) -> np.ndarray:
    """Winding number of the closed polygon about points (summed signed angles)."""
    v = np.asarray(verts, float)
    px, py = np.asarray(x, float)[..., None], np.asarray(y, float)[..., None]
    ax, ay = v[:, 0] - px, v[:, 1] - py
    bx, by = np.roll(v[:, 0], -1) - px, np.roll(v[:, 1], -1) - py
    ang = np.arctan2(ax * by - ay * bx, ax * bx + ay * by)
    return np.rint(ang.sum(axis=-1) / (2 * math.pi)).astype(int)


def boundary_distance(verts, p: np.ndarray) -> np.ndarray:
    """Distance of points p (m, 2) to the polygon boundary by dense sampling (1 mm)."""
    v = np.asarray(verts, float)
    samples = []
    for a, b in zip(v, np.roll(v, -1, axis=0), strict=True):
        k = max(int(np.linalg.norm(b - a) / 1e-3), 1)
        t = np.linspace(0, 1, k + 1)[:, None]
        samples.append(a + t * (b - a))
    s = np.concatenate(samples)
    return np.array([np.sqrt(((s - q) ** 2).sum(axis=1)).min() for q in p])


def world_of(*vertex_lists, cell=1.0, extent=50.0) -> World:
    obs = tuple(ObstacleSpec(kind="polygon", vertices=tuple(map(tuple, v))) for v in vertex_lists)
    return World(
        WorldConfig(x_range=(-extent, extent), y_range=(-extent, extent), cell_size=cell,
                    obstacles=obs)
    )  # fmt: skip


SHAPES = {
    "L": L_SHAPE,
    "L_cw": L_SHAPE[::-1],
    "U": U_SHAPE,
    "star": star(5, 4.0, 12.0, centre=(5.0, -3.0), phase=0.3),
    "star_cw": star(7, 6.0, 15.0, phase=0.1)[::-1],
}


# ----------------------------------------------------------------------------- inside, truth


@pytest.mark.parametrize("name", SHAPES)
def test_inside_matches_winding_number(name):
    verts = SHAPES[name]
    w = world_of(verts)
    assert not w.convex[0]
    rng = np.random.default_rng(1)
    x, y = rng.uniform(-30, 30, 20000), rng.uniform(-30, 30, 20000)
    expect = winding(verts, x, y) != 0
    np.testing.assert_array_equal(w.inside(x, y) == 0, expect)


def test_truth_of_an_l_counts_its_area_in_cells():
    w = world_of(L_SHAPE)
    assert (w.truth == -1).sum() == 20 * 8 + 8 * 12  # integer vertices, 1 m cells
    xx, yy = np.meshgrid(w.grid.xc, w.grid.yc)
    np.testing.assert_array_equal(w.truth == -1, winding(L_SHAPE, xx, yy) != 0)


def test_boundary_points_are_outside_as_for_convex_polygons():
    w = world_of(L_SHAPE)
    x = np.array([0.0, 10.0, 8.0, 8.0, 14.0, 20.0, 4.0])
    y = np.array([5.0, 0.0, 8.0, 14.0, 8.0, 4.0, 20.0])
    assert (w.inside(x, y) == -1).all()


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(3, 40))
def test_random_simple_polygons_truth_matches_winding(seed, n):
    rng = np.random.default_rng(seed)
    verts = random_star_shaped(rng, n, rng.uniform(-10, 10, 2), 2.0, 25.0)
    w = world_of(verts)
    xx, yy = np.meshgrid(w.grid.xc, w.grid.yc)
    np.testing.assert_array_equal(w.truth == -1, winding(verts, xx, yy) != 0)


def test_general_kernels_agree_with_the_convex_fast_path():
    rng = np.random.default_rng(3)
    for _ in range(20):
        n = int(rng.integers(3, 12))
        a = np.sort(rng.uniform(0, 2 * math.pi, n))
        verts = np.column_stack([15 * np.cos(a), 15 * np.sin(a)])
        w = world_of(verts)
        assert w.convex[0]
        x, y = rng.uniform(-20, 20, 5000), rng.uniform(-20, 20, 5000)
        starts, edges = _padded_edges(w.polygons)
        valid = poly.valid_edges([len(verts)], starts.shape[1])
        np.testing.assert_array_equal(
            poly.contains(x, y, starts, edges, valid)[:, 0], w.inside(x, y) == 0
        )
        p0, p1 = rng.uniform(-25, 25, (500, 2)), rng.uniform(-25, 25, (500, 2))
        np.testing.assert_array_equal(
            poly.segments_through(p0, p1, starts, edges, valid)[:, 0], w.segments_blocked(p0, p1)
        )


def test_padding_does_not_change_the_crossing_parity():
    w = world_of(L_SHAPE, star(6, 3.0, 9.0, centre=(-25.0, 25.0)))  # 6 and 12 edges
    x, y = np.meshgrid(np.linspace(-1.13, 21.3, 45), np.linspace(-1.07, 21.2, 45))
    np.testing.assert_array_equal(w.inside(x, y) == 0, winding(L_SHAPE, x, y) != 0)


# ----------------------------------------------------------------------------- contacts


@pytest.mark.parametrize("name", SHAPES)
def test_contacts_exact_for_nonconvex(name):
    verts = SHAPES[name]
    w = world_of(verts)
    rng = np.random.default_rng(2)
    p = rng.uniform(-30, 30, (300, 2))
    c = w.contacts(p)
    dist, point, normal = c.distance[:, 0], c.point[:, 0], c.normal[:, 0]
    inside = winding(verts, p[:, 0], p[:, 1]) != 0
    np.testing.assert_array_equal(dist < 0, inside)
    np.testing.assert_allclose(np.abs(dist), boundary_distance(verts, p), atol=1e-3)
    np.testing.assert_allclose(np.linalg.norm(p - point, axis=1), np.abs(dist), atol=1e-9)
    # The point lies on the boundary, and the normal points from it to the agent outside.
    np.testing.assert_allclose(boundary_distance(verts, point), 0.0, atol=1e-3)
    np.testing.assert_allclose(np.linalg.norm(normal, axis=1), 1.0, atol=1e-9)
    out = ~inside
    np.testing.assert_allclose(point[out] + normal[out] * dist[out, None], p[out], atol=1e-9)
    np.testing.assert_allclose(w.clearance(p), dist)


def test_contacts_in_a_bay_see_the_nearest_arm():
    w = world_of(U_SHAPE)
    c = w.contacts(np.array([[-9.0, -4.0], [-12.0, -2.0], [-10.0, -10.0], [-11.0, 3.0]]))
    np.testing.assert_allclose(c.distance[:, 0], [3.0, 2.0, 2.0, math.sqrt(18.0)])
    np.testing.assert_allclose(
        c.point[:, 0], [[-6.0, -4.0], [-14.0, -2.0], [-10.0, -12.0], [-14.0, 0.0]]
    )


def test_contacts_convex_and_nonconvex_together():
    square = ((30.0, 30.0), (40.0, 30.0), (40.0, 40.0), (30.0, 40.0))
    w = world_of(square, L_SHAPE, SHAPES["U"])
    assert w.convex.tolist() == [True, False, False]
    p = np.random.default_rng(4).uniform(-45, 45, (200, 2))
    c = w.contacts(p)
    for k, verts in enumerate((square, L_SHAPE, U_SHAPE)):
        inside = winding(verts, p[:, 0], p[:, 1]) != 0
        np.testing.assert_array_equal(c.distance[:, k] < 0, inside)
        np.testing.assert_allclose(np.abs(c.distance[:, k]), boundary_distance(verts, p), atol=1e-3)


# ----------------------------------------------------------------------------- line of sight


def sampled_blocked(verts, a: np.ndarray, b: np.ndarray, k: int = 4001) -> np.ndarray:
    t = np.linspace(0, 1, k)[None, :, None]
    pts = a[:, None] + t * (b - a)[:, None]
    return (winding(verts, pts[..., 0], pts[..., 1]) != 0).any(axis=1)


@pytest.mark.parametrize("name", SHAPES)
def test_segments_blocked_matches_sampling(name):
    verts = SHAPES[name]
    w = world_of(verts)
    rng = np.random.default_rng(5)
    a, b = rng.uniform(-30, 30, (400, 2)), rng.uniform(-30, 30, (400, 2))
    got = w.segments_blocked(a, b)
    expect = sampled_blocked(verts, a, b)
    # Sampling misses only pieces shorter than the step: those must be blocked by the exact test.
    assert (got | ~expect).all()
    assert (got == expect).mean() > 0.99
    np.testing.assert_array_equal(w.segments_blocked(b, a), got)


def test_segments_through_vertices_and_along_edges():
    w = world_of(L_SHAPE)
    a = np.array([[8, 8], [20, 0], [0, 20], [8, 20], [-1, -1], [20, 8], [8, 8], [30, 8], [4, 4]])
    b = np.array(
        [[20, 8], [0, 20], [20, 0], [8, 30], [21, 21], [8, 20], [14, 14], [-5, 8], [30, 30]]
    )
    expect = [
        False,  # along an edge of the bay
        True,  # corner to corner through the inside, via a reflex vertex
        True,  # the same, backwards
        False,  # leaving a vertex outwards
        True,  # the diagonal through the inside
        False,  # across the bay, from vertex to vertex
        False,  # from the reflex vertex into the bay
        True,  # along the bay's floor, then into the arm
        True,  # starts inside
    ]
    np.testing.assert_array_equal(w.segments_blocked(a.astype(float), b.astype(float)), expect)


def test_vertex_turns_mark_the_reflex_corner_of_an_l():
    w = world_of(L_SHAPE)
    start, end = w._turns
    # CCW vertices (0,0) (20,0) (20,8) (8,8) (8,20) (0,20): the corner (8, 8) is reflex.
    k = [tuple(v) for v in w.polygons[0]].index((8.0, 8.0))
    expect = np.ones(6, dtype=np.int8)
    expect[k] = -1
    np.testing.assert_array_equal(start[0], expect)
    np.testing.assert_array_equal(end[0], np.roll(expect, -1))


def test_straight_vertices_keep_the_sign_exact():
    square = ((0.0, 0.0), (5.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0))  # (5, 0) straight
    notched = ((0.0, 0.0), (5.0, 0.0), (10.0, 0.0), (10.0, 10.0), (6.0, 10.0), (5.0, 4.0),
               (4.0, 10.0), (0.0, 10.0))  # fmt: skip
    for verts in (square, notched):
        w = world_of(verts)
        p = np.array([[5.0, 1.0], [5.0, -1.0], [5.0, 3.0], [5.0, 6.0]])
        np.testing.assert_array_equal(
            w.contacts(p).distance[:, 0] < 0, winding(verts, p[:, 0], p[:, 1]) != 0
        )
