"""des_swarm.model.world: grid, ground truth, closest obstacle points, walls, agent placement."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from des_swarm.config import Config, ConfigError, ObstacleSpec, WorldConfig
from des_swarm.model.world import WALL, Grid, World

CIRCLE = ObstacleSpec(kind="circle", center=(3.3, -2.7), radius=3.1)
QUAD_CCW = ObstacleSpec(
    kind="polygon", vertices=((-8.2, -7.1), (-3.9, -8.3), (-2.6, -3.4), (-7.5, -2.2))
)
TRIANGLE_CW = ObstacleSpec(kind="polygon", vertices=((1.2, 3.1), (4.7, 8.6), (8.9, 2.3)))
SMALL = WorldConfig(
    x_range=(-10.0, 10.0), y_range=(-10.0, 10.0), cell_size=1.0,
    obstacles=(QUAD_CCW, CIRCLE, TRIANGLE_CW),
)  # fmt: skip


@pytest.fixture(scope="module")
def small() -> World:
    return World(SMALL)


# ----------------------------------------------------------------------------- brute force


def _shoelace(verts) -> float:
    v = np.asarray(verts, float)
    return 0.5 * float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]))


def _in_convex(verts, x: float, y: float) -> bool:
    """Strictly inside a convex polygon given in either orientation."""
    v = list(verts)
    s = []
    for (ax, ay), (bx, by) in zip(v, v[1:] + v[:1], strict=True):
        s.append((bx - ax) * (y - ay) - (by - ay) * (x - ax))
    return all(c > 0 for c in s) or all(c < 0 for c in s)


def _in_obstacle(ob: ObstacleSpec, x: float, y: float) -> bool:
    if ob.kind == "circle":
        return (x - ob.center[0]) ** 2 + (y - ob.center[1]) ** 2 < ob.radius**2
    return _in_convex(ob.vertices, x, y)


def _boundary_samples(ob: ObstacleSpec, spacing: float = 1e-3) -> np.ndarray:
    if ob.kind == "circle":
        n = math.ceil(2 * math.pi * ob.radius / spacing)
        t = np.linspace(0, 2 * math.pi, n, endpoint=False)
        return np.column_stack(
            [ob.center[0] + ob.radius * np.cos(t), ob.center[1] + ob.radius * np.sin(t)]
        )
    v = np.asarray(ob.vertices, float)
    out = []
    for a, b in zip(v, np.roll(v, -1, axis=0), strict=True):
        n = math.ceil(np.linalg.norm(b - a) / spacing) + 1
        t = np.linspace(0, 1, n)[:, None]
        out.append(a + t * (b - a))
    return np.concatenate(out)


def _dist_to_boundary(ob: ObstacleSpec, q: np.ndarray) -> float:
    """Exact distance of a point to the boundary (circle or polygon edges)."""
    if ob.kind == "circle":
        return abs(math.hypot(q[0] - ob.center[0], q[1] - ob.center[1]) - ob.radius)
    v = np.asarray(ob.vertices, float)
    best = math.inf
    for a, b in zip(v, np.roll(v, -1, axis=0), strict=True):
        d = b - a
        t = min(1.0, max(0.0, float((q - a) @ d / (d @ d))))
        best = min(best, float(np.linalg.norm(q - (a + t * d))))
    return best


def _random_agents(n: int, seed: int, lo=-10.0, hi=10.0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(lo, hi, size=(n, 2))


# ----------------------------------------------------------------------------- grid


def test_grid_shape_and_centres(small):
    g = small.grid
    assert g.shape == (20, 20)
    assert g.xc[0] == -9.5 and g.xc[-1] == 9.5
    c = g.centres()
    assert c.shape == (400, 2)
    r, k = 3, 7
    np.testing.assert_array_equal(c[r * g.nx + k], [g.xc[k], g.yc[r]])  # row-major, row = y


def test_grid_cell_of_and_clipping(small):
    g = small.grid
    rows, cols = g.cell_of(np.array([[-9.9, -9.9], [0.5, -0.5], [9.99, 3.2], [30.0, -30.0]]))
    assert rows.tolist() == [0, 9, 13, 0]
    assert cols.tolist() == [0, 10, 19, 19]


def test_cell_size_must_tile_the_area():
    with pytest.raises(ConfigError, match=r"world\.cell_size"):
        World(WorldConfig(x_range=(0.0, 10.0), y_range=(0.0, 10.0), cell_size=3.0, obstacles=()))


@st.composite
def grid_point_radius(draw):
    cell = draw(st.sampled_from([0.25, 0.5, 1.0, 2.0, 0.3, 0.7]))
    g = Grid(
        x0=draw(st.floats(-60, 60)), y0=draw(st.floats(-60, 60)), cell=cell,
        nx=draw(st.integers(1, 40)), ny=draw(st.integers(1, 40)),
    )  # fmt: skip
    w, h = g.nx * cell, g.ny * cell
    px = g.x0 + draw(st.one_of(st.floats(-5, w + 5), st.sampled_from([0.0, w])))
    py = g.y0 + draw(st.one_of(st.floats(-5, h + 5), st.sampled_from([0.0, h])))
    return g, np.array([px, py]), draw(st.floats(0.01, 15.0))


@settings(max_examples=100, deadline=None)
@given(gpr=grid_point_radius())
def test_grid_window_matches_brute_force(gpr):
    g, p, r = gpr
    rows, cols, mask = g.window(p, r)
    assert mask.shape == (len(range(g.ny)[rows]), len(range(g.nx)[cols]))
    full = np.zeros(g.shape, bool)
    full[rows, cols] = mask
    c = g.centres()
    brute = ((c[:, 0] - p[0]) ** 2 + (c[:, 1] - p[1]) ** 2 <= r * r).reshape(g.shape)
    np.testing.assert_array_equal(full, brute)


@settings(max_examples=40, deadline=None)
@given(gpr=grid_point_radius())
def test_grid_square_matches_brute_force(gpr):
    g, p, half = gpr
    rows, cols = g.square(p, half)
    got = np.zeros(g.shape, bool)
    got[rows, cols] = True
    brute = (np.abs(g.yc - p[1]) <= half)[:, None] & (np.abs(g.xc - p[0]) <= half)[None, :]
    np.testing.assert_array_equal(got, brute)


def test_grid_window_includes_centres_exactly_on_the_circle():
    g = Grid(x0=0.0, y0=0.0, cell=0.1, nx=10, ny=10)
    p = np.array([g.xc[0], g.yc[3]])  # an agent on a cell centre, r_s two cells
    rows, cols, mask = g.window(p, 0.2)
    full = np.zeros(g.shape, bool)
    full[rows, cols] = mask
    c = g.centres()
    brute = ((c[:, 0] - p[0]) ** 2 + (c[:, 1] - p[1]) ** 2 <= 0.2 * 0.2).reshape(g.shape)
    assert brute[1, 0] and brute[5, 0]  # centres 0.2 below and 0.2 above p
    assert full[5, 0] == full[1, 0]  # symmetric about p
    np.testing.assert_array_equal(full, brute)


# ----------------------------------------------------------------------------- ground truth


def test_small_world_has_one_polygon_in_each_orientation():
    assert _shoelace(QUAD_CCW.vertices) > 0 > _shoelace(TRIANGLE_CW.vertices)


def test_truth_marks_exactly_the_cells_whose_centre_is_inside(small):
    g = small.grid
    expected = np.ones(g.shape, np.int8)
    which = np.full(g.shape, -1)
    for r, y in enumerate(g.yc):
        for c, x in enumerate(g.xc):
            for k, ob in enumerate(SMALL.obstacles):
                if _in_obstacle(ob, x, y):
                    expected[r, c] = -1
                    which[r, c] = k
    assert small.truth.dtype == np.int8
    np.testing.assert_array_equal(small.truth, expected)
    np.testing.assert_array_equal(small.obstacle_cells(), which)
    assert 0 < np.count_nonzero(expected == -1) < expected.size
    for k in range(3):
        assert (which == k).any()


@st.composite
def random_worlds(draw):
    obstacles = []
    for _ in range(draw(st.integers(1, 3))):
        cx, cy = draw(st.floats(-6, 6)), draw(st.floats(-6, 6))
        rad = draw(st.floats(0.3, 3.5))
        if draw(st.booleans()):
            obstacles.append(ObstacleSpec(kind="circle", center=(cx, cy), radius=rad))
        else:
            n = draw(st.integers(3, 7))
            rot = draw(st.floats(0, 2 * math.pi))
            ks = range(n) if draw(st.booleans()) else range(n - 1, -1, -1)
            verts = tuple(
                (cx + rad * math.cos(rot + 2 * math.pi * k / n),
                 cy + rad * math.sin(rot + 2 * math.pi * k / n))
                for k in ks
            )  # fmt: skip
            obstacles.append(ObstacleSpec(kind="polygon", vertices=verts))
    cell = draw(st.sampled_from([0.5, 1.0, 0.4]))
    return WorldConfig(
        x_range=(-10.0, 10.0), y_range=(-10.0, 10.0), cell_size=cell, obstacles=tuple(obstacles)
    )


def _in_obstacle_v(ob: ObstacleSpec, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Vectorised _in_obstacle."""
    if ob.kind == "circle":
        return (x - ob.center[0]) ** 2 + (y - ob.center[1]) ** 2 < ob.radius**2
    v = list(ob.vertices)
    s = np.array(
        [
            (bx - ax) * (y - ay) - (by - ay) * (x - ax)
            for (ax, ay), (bx, by) in zip(v, v[1:] + v[:1], strict=True)
        ]
    )
    return (s > 0).all(axis=0) | (s < 0).all(axis=0)


def _dist_to_boundary_v(ob: ObstacleSpec, q: np.ndarray) -> np.ndarray:
    """Exact distance of points (k, 2) to the boundary, vectorised over points."""
    if ob.kind == "circle":
        return np.abs(np.linalg.norm(q - np.array(ob.center), axis=1) - ob.radius)
    v = np.asarray(ob.vertices, float)
    best = np.full(len(q), np.inf)
    for a, b in zip(v, np.roll(v, -1, axis=0), strict=True):
        d = b - a
        t = np.clip((q - a) @ d / (d @ d), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(q - (a + t[:, None] * d), axis=1))
    return best


@settings(max_examples=30, deadline=None)
@given(cfg=random_worlds())
def test_truth_matches_brute_force_on_random_worlds(cfg):
    w = World(cfg)
    q = w.grid.centres()
    inside = np.zeros(len(q), bool)
    on_boundary = np.zeros(len(q), bool)
    for ob in cfg.obstacles:
        inside |= _in_obstacle_v(ob, q[:, 0], q[:, 1])
        on_boundary |= _dist_to_boundary_v(ob, q) < 1e-9  # either answer is right there
    got = w.truth.ravel()
    np.testing.assert_array_equal(got[~on_boundary], np.where(inside, -1, 1)[~on_boundary])


# ----------------------------------------------------------------------------- contacts


def test_contact_columns_circles_then_polygons_then_walls(small):
    c = small.contacts(np.array([[0.0, 9.0]]))
    assert c.ident.tolist() == [1, 0, 2, WALL, WALL, WALL, WALL]
    assert c.point.shape == (1, 7, 2) and c.normal.shape == (1, 7, 2)
    assert c.distance.shape == (1, 7) and c.mu.shape == (1, 7)
    no_walls = World(WorldConfig(**{**SMALL.__dict__, "walls": False}))
    assert no_walls.contacts(np.array([[0.0, 9.0]])).ident.tolist() == [1, 0, 2]


@pytest.fixture(scope="module")
def agents_and_contacts(small):
    p = _random_agents(80, seed=1)
    # a few hand-picked positions: near vertices, on the medial axis, deep inside
    extra = np.array([[-8.3, -7.2], [-5.4, -5.3], [3.3, -1.0], [9.0, 2.2], [4.8, 8.7]])
    p = np.concatenate([p, extra])
    return p, small.contacts(p)


def test_contacts_match_dense_boundary_sampling(small, agents_and_contacts):
    p, con = agents_and_contacts
    for col, k in enumerate(con.ident[:3]):
        ob = SMALL.obstacles[k]
        samples = _boundary_samples(ob)
        for a in range(len(p)):
            d = np.linalg.norm(samples - p[a], axis=1)
            j = int(np.argmin(d))
            q, dist = con.point[a, col], con.distance[a, col]
            inside = _in_obstacle(ob, *p[a])
            assert (dist < 0) == inside
            assert abs(abs(dist) - d[j]) < 1e-3
            assert abs(dist) <= d[j] + 1e-12  # exact closest point is never farther
            assert _dist_to_boundary(ob, q) < 1e-9  # on the boundary
            assert np.linalg.norm(p[a] - q) == pytest.approx(abs(dist), abs=1e-9)
            if not inside:  # outside a convex shape the closest point is unique
                assert np.linalg.norm(q - samples[j]) < 1e-3


def test_contact_normals_are_unit_and_outward(small, agents_and_contacts):
    p, con = agents_and_contacts
    for col, k in enumerate(con.ident[:3]):
        ob = SMALL.obstacles[k]
        n = con.normal[:, col]
        np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-12)
        for a in range(len(p)):
            q, dist = con.point[a, col], con.distance[a, col]
            towards_agent = (p[a] - q) / np.linalg.norm(p[a] - q)
            # outside: from the obstacle towards the agent; inside: still the outward normal
            np.testing.assert_allclose(n[a], math.copysign(1.0, dist) * towards_agent, atol=1e-9)
            assert not _in_obstacle(ob, *(q + 1e-6 * n[a]))


def test_contact_mu_is_radius_over_centre_distance_for_circles(small, agents_and_contacts):
    p, con = agents_and_contacts
    col = int(np.flatnonzero(con.ident == 1)[0])
    np.testing.assert_allclose(
        con.mu[:, col], CIRCLE.radius / np.linalg.norm(p - np.array(CIRCLE.center), axis=1)
    )
    poly_cols = np.flatnonzero((con.ident == 0) | (con.ident == 2))
    np.testing.assert_array_equal(con.mu[:, poly_cols], 1.0)


def test_walls_are_the_four_edges(small):
    p = _random_agents(30, seed=2, lo=-9.9, hi=9.9)
    con = small.contacts(p)
    w = np.flatnonzero(con.ident == WALL)
    assert len(w) == 4
    x, y = p[:, 0], p[:, 1]
    np.testing.assert_allclose(
        con.distance[:, w], np.column_stack([x + 10, 10 - x, y + 10, 10 - y])
    )
    np.testing.assert_allclose(con.point[:, w[0]], np.column_stack([np.full(30, -10.0), y]))
    np.testing.assert_allclose(con.point[:, w[1]], np.column_stack([np.full(30, 10.0), y]))
    np.testing.assert_allclose(con.point[:, w[2]], np.column_stack([x, np.full(30, -10.0)]))
    np.testing.assert_allclose(con.point[:, w[3]], np.column_stack([x, np.full(30, 10.0)]))
    for k in range(4):  # unit normals into the area, towards the agent
        towards = (p - con.point[:, w[k]]) / con.distance[:, w[k], None]
        np.testing.assert_allclose(con.normal[:, w[k]], towards, atol=1e-12)
    np.testing.assert_array_equal(con.mu[:, w], 1.0)
    # the closest wall is the nearest edge
    assert (con.distance[:, w].min(axis=1) == np.minimum(10 - np.abs(x), 10 - np.abs(y))).all()


@pytest.mark.parametrize("cutoff", [0.5, 2.0, 4.0, 10.0])
def test_cutoff_keeps_near_polygons_exact_and_far_ones_a_lower_bound(small, cutoff):
    p = _random_agents(200, seed=3)
    exact, cut = small.contacts(p), small.contacts(p, cutoff=cutoff)
    poly = np.flatnonzero((cut.ident == 0) | (cut.ident == 2))
    other = np.setdiff1d(np.arange(len(cut.ident)), poly)
    for arr in ("point", "normal", "distance", "mu"):
        np.testing.assert_array_equal(getattr(cut, arr)[:, other], getattr(exact, arr)[:, other])
    de, dc = exact.distance[:, poly], cut.distance[:, poly]
    near = de < cutoff
    np.testing.assert_array_equal(dc[near], de[near])
    np.testing.assert_array_equal(cut.point[:, poly][near], exact.point[:, poly][near])
    far = ~near
    assert (dc[far] >= cutoff).all()
    assert (dc[far] <= de[far] + 1e-12).all()
    pts = cut.point[:, poly][far]
    unresolved = np.isnan(pts).any(axis=1)
    assert (np.isnan(pts[unresolved]).all(axis=1)).all()
    np.testing.assert_array_equal(pts[~unresolved], exact.point[:, poly][far][~unresolved])
    if cutoff <= 2.0:
        assert unresolved.any()


def test_cutoff_far_polygon_is_nan_with_a_lower_bound_distance():
    w = World(
        WorldConfig(
            x_range=(-20.0, 20.0), y_range=(-20.0, 20.0), obstacles=(QUAD_CCW,), walls=False
        )
    )
    p = np.array([[15.0, 15.0], [-5.0, -1.0]])
    exact = w.contacts(p)
    cut = w.contacts(p, cutoff=3.0)
    assert np.isnan(cut.point[0, 0]).all() and np.isnan(cut.normal[0, 0]).all()
    assert 3.0 <= cut.distance[0, 0] <= exact.distance[0, 0]
    # the other agent is within the cutoff: exact
    np.testing.assert_array_equal(cut.point[1, 0], exact.point[1, 0])
    assert cut.distance[1, 0] == exact.distance[1, 0] < 3.0


def test_clearance_is_signed_distance_to_nearest_obstacle(small, agents_and_contacts):
    p, con = agents_and_contacts
    expected = con.distance[:, con.ident != WALL].min(axis=1)
    np.testing.assert_allclose(small.clearance(p), expected)


@pytest.mark.parametrize("family", ["L", "U", "blob", "mixed"])
@pytest.mark.parametrize("cutoff", [0.5, 6.0, 20.0])
def test_clearance_with_a_cutoff_is_exact_below_it_and_at_least_it_above(
    family, cutoff, nonconvex_scenes
):
    """The broad phase of ``cutoff`` changes no answer to "is the clearance below cutoff?"."""
    w = World(nonconvex_scenes.config(family, 3, 200.0, nonconvex=3, convex=3).world)
    p = np.random.default_rng(3).uniform(-100, 100, size=(3000, 2))
    exact, cut = w.clearance(p), w.clearance(p, cutoff=cutoff)
    below = exact < cutoff
    assert below.any() and (~below).any()
    np.testing.assert_array_equal(cut[below], exact[below])
    assert (cut[~below] >= cutoff).all() and (cut <= exact + 1e-12).all()


# ----------------------------------------------------------------------------- placement


def _signed_clearance(cfg: WorldConfig, q: np.ndarray) -> float:
    best = math.inf
    for ob in cfg.obstacles:
        d = _dist_to_boundary(ob, q)
        best = min(best, -d if _in_obstacle(ob, *q) else d)
    return best


@pytest.mark.parametrize("seed", [0, 1, 7])
def test_place_agents_respects_clearance_and_separation(seed):
    cfg = Config().world
    w = World(cfg)
    p = w.place_agents(6, np.random.default_rng(seed), clearance=6.0, separation=12.0)
    assert p.shape == (6, 2)
    assert ((p >= -44.0) & (p <= 44.0)).all()  # clearance from the walls too
    for q in p:
        assert _signed_clearance(cfg, q) >= 6.0
    d = np.linalg.norm(p[:, None] - p[None], axis=2)
    assert d[np.triu_indices(6, 1)].min() >= 12.0


def test_place_agents_is_deterministic_for_a_seed():
    w = World(Config().world)
    a = w.place_agents(5, np.random.default_rng(42), 6.0, 12.0)
    b = w.place_agents(5, np.random.default_rng(42), 6.0, 12.0)
    c = w.place_agents(5, np.random.default_rng(43), 6.0, 12.0)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)


def test_place_agents_without_room_raises_config_error():
    w = World(WorldConfig(x_range=(-10.0, 10.0), y_range=(-10.0, 10.0), obstacles=()))
    with pytest.raises(ConfigError, match=r"agents\.count = 5") as ei:
        w.place_agents(5, np.random.default_rng(0), clearance=6.0, separation=12.0)
    assert "agents.start_separation" in str(ei.value)


def test_check_starts(small):
    small.check_starts(np.array([[0.0, 9.0], [-9.0, 9.0]]))  # free: no error
    with pytest.raises(ConfigError, match=r"agents\.start\[1\].*outside"):
        small.check_starts(np.array([[0.0, 9.0], [10.0, 0.0]]))
    with pytest.raises(ConfigError, match=r"agents\.start\[1\].*inside an obstacle"):
        small.check_starts(np.array([[0.0, 9.0], list(CIRCLE.center)]))


@pytest.mark.parametrize("k", [1, 3, 8, 9, 40])
def test_cell_of_few_and_many_points_agree_with_the_array_formula(k):
    g = World(WorldConfig()).grid
    p = np.random.default_rng(k).uniform(-70, 70, size=(k, 2))  # some outside: clipped
    rows, cols = g.cell_of(p)
    np.testing.assert_array_equal(cols, np.clip((p[:, 0] - g.x0) // g.cell, 0, g.nx - 1))
    np.testing.assert_array_equal(rows, np.clip((p[:, 1] - g.y0) // g.cell, 0, g.ny - 1))
    one = g.cell_of(p[0])
    assert (int(one[0][0]), int(one[1][0])) == (rows[0], cols[0])
