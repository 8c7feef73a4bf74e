"""Tests of des_swarm.model.recognition (paper Sec. 4.3, Appendix A).

Sensed sequences are generated as a moving agent produces them: the agent follows the level
set at a constant offset (6 m) around the obstacle with constant speed, sampled every 0.05 s,
and records the exact closest point of the obstacle at each tick.

Tolerances: polygon vertices are compared with 1e-6 relative to the obstacle size (noise-free
data); circle centre / radius errors must be below ``Circle.tol`` (the sampling bound the
paper's extrema rule admits, <= half a sampling chord); grid fills are checked against the
exact inside test of the true shape.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from des_swarm.model.recognition import (
    Circle,
    ObstacleRecognizer,
    Polygon,
    RecognitionParams,
    circle_cells,
    circle_from_extrema,
    difference_vector,
    normalise_side_direction,
    polygon_cells,
    polygon_vertex_cells,
    quadrant,
)

DT = 0.05
OFFSET = 6.0


def _fine(**kw) -> RecognitionParams:
    """Recogniser thresholds for these fine-grained unit cases: min_step 1 mm.

    The simulator's default (recognition.min_step = 0.05 m, its one home in config.py)
    skips the sub-centimetre steps these synthetic chains are sampled at.
    """
    return RecognitionParams(min_step=kw.pop("min_step", 1e-3), **kw)


Closest = Callable[[np.ndarray], np.ndarray]


# --------------------------------------------------------------------------- shapes


def _unit(v: np.ndarray) -> np.ndarray:
    return v / math.hypot(v[0], v[1])


def closest_circle(center: tuple[float, float], radius: float) -> Closest:
    c = np.asarray(center, dtype=float)
    return lambda p: c + radius * _unit(p - c)


def closest_polygon(vertices, rounding: float = 0.0) -> Closest:
    """Closest boundary point of a convex polygon (or segment), optionally rounded by ``rounding``.

    Also valid for non-convex polygons as long as the query point is outside.
    """
    a = np.asarray(vertices, dtype=float)
    e = np.roll(a, -1, axis=0) - a
    l2 = np.maximum((e * e).sum(axis=1), 1e-300)

    def closest(p: np.ndarray) -> np.ndarray:
        t = np.clip(((p - a) * e).sum(axis=1) / l2, 0.0, 1.0)
        q = a + t[:, None] * e
        d = (p[0] - q[:, 0]) ** 2 + (p[1] - q[:, 1]) ** 2
        best = q[int(np.argmin(d))]
        return best + rounding * _unit(p - best) if rounding else best

    return closest


def regular_polygon(n: int, radius: float, center=(0.0, 0.0), phase: float = 0.0):
    ang = phase + 2.0 * math.pi * np.arange(n) / n
    return [(center[0] + radius * math.cos(t), center[1] + radius * math.sin(t)) for t in ang]


def rectangle(w: float, h: float, angle: float, center=(0.0, 0.0)):
    c, s = math.cos(angle), math.sin(angle)
    out = []
    for x, y in [(-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2), (-w / 2, h / 2)]:
        out.append((center[0] + c * x - s * y, center[1] + s * x + c * y))
    return out


def trace(
    closest: Closest,
    start,
    centre,
    segments: list[tuple[int, float]],
    speed: float = 5.0,
    offset: float = OFFSET,
) -> Iterator[np.ndarray]:
    """Closest points sensed by an agent following the obstacle at ``offset``.

    ``segments`` is a list of (direction, laps): +1 counter-clockwise, -1 clockwise; a
    segment ends once the agent has swept ``laps`` full turns around ``centre``.
    """
    centre = np.asarray(centre, dtype=float)
    start = np.asarray(start, dtype=float)
    c = closest(start)
    p = c + offset * _unit(start - c)
    for direction, laps in segments:
        swept, ang = 0.0, math.atan2(p[1] - centre[1], p[0] - centre[0])
        while abs(swept) < 2.0 * math.pi * laps:
            n = _unit(p - c)
            q = p + speed * DT * direction * np.array([-n[1], n[0]])
            c = closest(q)
            p = c + offset * _unit(q - c)
            new = math.atan2(p[1] - centre[1], p[0] - centre[0])
            swept += (new - ang + math.pi) % (2.0 * math.pi) - math.pi
            ang = new
            yield c.copy()


def feed(rec: ObstacleRecognizer, points) -> Circle | Polygon | None:
    """Feed points until a shape is returned; check add() returns it exactly once."""
    found = None
    for p in points:
        out = rec.add(p)
        if out is not None:
            assert found is None, "add() must return the shape only once"
            found = out
            break
    return found


def start_at(centre, angle: float, dist: float = 40.0):
    return (centre[0] + dist * math.cos(angle), centre[1] + dist * math.sin(angle))


# --------------------------------------------------------------------------- grid helpers


def make_grid(lo, hi, h: float, shift: float = 0.0):
    xc = np.arange(lo[0] + shift, hi[0], h) + h / 2
    yc = np.arange(lo[1] + shift * 0.7, hi[1], h) + h / 2
    return xc, yc


def occupied_from_points(points: np.ndarray, xc: np.ndarray, yc: np.ndarray) -> np.ndarray:
    """Cells containing a sensed point (what the agent marks while sensing)."""
    h = xc[1] - xc[0]
    occ = np.zeros((len(yc), len(xc)), dtype=bool)
    j = np.floor((points[:, 0] - (xc[0] - h / 2)) / h).astype(int)
    i = np.floor((points[:, 1] - (yc[0] - h / 2)) / h).astype(int)
    ok = (i >= 0) & (i < len(yc)) & (j >= 0) & (j < len(xc))
    occ[i[ok], j[ok]] = True
    return occ


def inside_convex(xc, yc, vertices) -> np.ndarray:
    """Exact inside test of cell centres for a CCW or CW convex polygon."""
    v = np.asarray(vertices, dtype=float)
    area = 0.5 * np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1])
    if area < 0:
        v = v[::-1]
    x, y = np.meshgrid(xc, yc)
    mask = np.ones(x.shape, dtype=bool)
    for k in range(len(v)):
        a, b = v[k - 1], v[k]
        mask &= (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0]) > 0
    return mask


def square_touches_convex(xc, yc, h: float, vertices) -> np.ndarray:
    """Cells (squares of side h) that intersect the closed convex polygon (separating axes)."""
    v = np.asarray(vertices, dtype=float)
    x, y = np.meshgrid(xc, yc)
    touch = (x + h / 2 >= v[:, 0].min()) & (x - h / 2 <= v[:, 0].max())
    touch &= (y + h / 2 >= v[:, 1].min()) & (y - h / 2 <= v[:, 1].max())
    for k in range(len(v)):
        e = v[k] - v[k - 1]
        nrm = np.array([-e[1], e[0]])
        proj = v @ nrm
        c = x * nrm[0] + y * nrm[1]
        ext = h / 2 * (abs(nrm[0]) + abs(nrm[1]))
        touch &= (c + ext >= proj.min()) & (c - ext <= proj.max())
    return touch


def inside_circle(xc, yc, center, radius) -> np.ndarray:
    x, y = np.meshgrid(xc, yc)
    return (x - center[0]) ** 2 + (y - center[1]) ** 2 < radius**2


def distance_to_convex_boundary(points: np.ndarray, vertices) -> np.ndarray:
    v = np.asarray(vertices, dtype=float)
    out = np.full(len(points), np.inf)
    for k in range(len(v)):
        a, b = v[k - 1], v[k]
        e = b - a
        t = np.clip(((points - a) @ e) / (e @ e), 0.0, 1.0)
        out = np.minimum(out, np.hypot(*(points - (a + t[:, None] * e)).T))
    return out


def same_cycle(found, true, tol: float) -> bool:
    """True if ``found`` equals the CCW-ordered ``true`` up to a cyclic shift."""
    f = np.asarray(found, dtype=float)
    t = np.asarray(true, dtype=float)
    area = 0.5 * np.sum(t[:, 0] * np.roll(t[:, 1], -1) - np.roll(t[:, 0], -1) * t[:, 1])
    if area < 0:
        t = t[::-1]
    if f.shape != t.shape:
        return False
    return any(np.abs(np.roll(t, -k, axis=0) - f).max() <= tol for k in range(len(t)))


def is_ccw_convex(vertices) -> bool:
    v = np.asarray(vertices, dtype=float)
    e = np.roll(v, -1, axis=0) - v
    cr = e[:, 0] * np.roll(e[:, 1], -1) - e[:, 1] * np.roll(e[:, 0], -1)
    return bool(np.all(cr > 0))


# --------------------------------------------------------------------------- primitives


def test_difference_vector_eq17_skips_short_steps():
    assert difference_vector((0.0, 0.0), (3.0, 4.0), 1e-3) == pytest.approx((0.6, 0.8))
    assert difference_vector((1.0, 1.0), (1.0 + 5e-4, 1.0), 1e-3) is None
    assert difference_vector((1.0, 1.0), (1.0, 1.0), 1e-3) is None


def test_eq18_normalisation_merges_both_traversal_directions():
    for n in [(0.6, 0.8), (-0.6, -0.8), (0.0, 1.0), (0.0, -1.0), (1.0, 0.0), (-1.0, 0.0)]:
        s = normalise_side_direction(n)
        t = normalise_side_direction((-n[0], -n[1]))
        assert s == pytest.approx(t)
        assert s[0] >= 0.0


def test_dwell_points_are_skipped():
    rec = ObstacleRecognizer(RecognitionParams(min_step=1e-3))
    assert rec.kind == "unknown"
    for p in [(0.0, 0.0), (0.0, 0.0), (2e-4, 0.0), (0.5, 0.0), (0.5, 0.0), (1.0, 0.0), (1.5, 0.0)]:
        assert rec.add(np.array(p)) is None
    np.testing.assert_allclose(rec.points, [(0, 0), (0.5, 0), (1.0, 0), (1.5, 0)])
    assert rec.kind == "polygon"  # three identical difference vectors: a side
    assert rec.sides == [((1.0, 0.0), (0.5, 0.0))]


def test_quadrants_follow_table_a1():
    # tangent of the CCW parametrisation theta(s) = r (cos s, sin s): tau = (-sin s, cos s)
    for s, q in [(0.5, 0), (2.0, 1), (3.8, 2), (5.5, 3)]:
        assert quadrant((-math.sin(s), math.cos(s))) == q
    assert quadrant((1.0, 0.0)) is None
    assert quadrant((0.0, -1.0)) is None


def test_circle_from_extrema_case_rule():
    ang = np.linspace(0.0, 2.0 * math.pi, 400, endpoint=False) + 0.01
    pts = np.c_[3.0 + 5.0 * np.cos(ang), -2.0 + 5.0 * np.sin(ang)]
    for rule in ("paper", "axes"):
        c = circle_from_extrema(pts, rule)
        assert c.radius == pytest.approx(5.0, abs=c.tol)
        assert math.dist(c.center, (3.0, -2.0)) <= c.tol
        assert c.tol < 5.0 * (2.0 * math.pi / 400)


# --------------------------------------------------------------------------- circles

CIRCLE_CASES = [
    # radius, centre, start angle, speed
    (3.0, (0.0, 0.0), 0.3, 3.0),
    (3.0, (12.3, -7.1), 2.0, 8.0),
    (3.0, (-40.0, 25.0), 4.4, 5.0),
    (8.0, (0.0, 0.0), 2.0, 5.0),
    (8.0, (12.3, -7.1), 4.4, 3.0),
    (8.0, (-40.0, 25.0), 0.3, 8.0),
    (15.0, (0.0, 0.0), 4.4, 8.0),
    (15.0, (12.3, -7.1), 0.3, 5.0),
    (15.0, (-40.0, 25.0), 2.0, 3.0),
]


def _circle_run(radius, centre, start_angle, speed, direction, params=None, laps=1.3):
    rec = ObstacleRecognizer(params or _fine())
    pts = trace(
        closest_circle(centre, radius),
        start_at(centre, start_angle),
        centre,
        [(direction, laps)],
        speed=speed,
    )
    return rec, feed(rec, pts)


@pytest.mark.parametrize("direction", [1, -1])
@pytest.mark.parametrize(("radius", "centre", "start_angle", "speed"), CIRCLE_CASES)
def test_circle_recognised_with_cells(radius, centre, start_angle, speed, direction):
    rec, shape = _circle_run(radius, centre, start_angle, speed, direction)
    assert isinstance(shape, Circle)
    assert rec.kind == "circle"
    assert rec.shape is shape
    # sampling bound: the closest point advances a chord of r * v dt / (r + offset) per tick
    chord = radius * speed * DT / (radius + OFFSET)
    assert shape.tol <= 0.5 * chord * 1.05 + 1e-9
    assert math.dist(shape.center, centre) <= shape.tol
    assert abs(shape.radius - radius) <= shape.tol
    assert shape.radius <= radius + 1e-9
    # after recognition add() keeps returning None
    assert rec.add(np.array(centre) + [radius, 0.0]) is None

    for h in (0.5, 1.0):
        xc, yc = make_grid(np.subtract(centre, 20), np.add(centre, 20), h, shift=0.13)
        truth = inside_circle(xc, yc, centre, radius)
        safe = circle_cells(xc, yc, shape, margin=shape.tol)
        assert not np.any(safe & ~truth), "margin=tol fill must be inside the true circle"
        assert safe[truth].mean() > 0.9
        plain = circle_cells(xc, yc, shape)
        x, y = np.meshgrid(xc, yc)
        dist = np.hypot(x - centre[0], y - centre[1])
        assert np.all(dist[plain & ~truth] < radius + 2 * shape.tol), "paper fill: tol band"
        assert plain[truth].mean() > 0.95


@pytest.mark.parametrize("direction", [1, -1])
def test_circle_axes_centre_rule_is_second_order(direction):
    prm = _fine(circle_center="axes")
    rec, shape = _circle_run(8.0, (12.3, -7.1), 1.1, 8.0, direction, params=prm)
    assert isinstance(shape, Circle)
    assert math.dist(shape.center, (12.3, -7.1)) <= 2 * shape.tol**2 / 8.0 + 1e-9
    assert abs(shape.radius - 8.0) <= 2 * shape.tol**2 / 8.0 + 1e-9


@pytest.mark.parametrize("direction", [1, -1])
def test_circle_paper_three_transitions_before_full_lap(direction):
    """circle_min_rotation_deg=0 is the paper's rule: 3 transitions suffice (< 1 lap)."""
    prm = _fine(circle_min_rotation_deg=0.0)
    rec, shape = _circle_run(8.0, (1.0, 2.0), 0.8, 5.0, direction, params=prm, laps=0.95)
    assert isinstance(shape, Circle)
    assert rec.transitions >= 3
    assert math.dist(shape.center, (1.0, 2.0)) <= shape.tol
    assert abs(shape.radius - 8.0) <= shape.tol


@pytest.mark.parametrize("laps", [0.5, 0.9])
@pytest.mark.parametrize("direction", [1, -1])
def test_circle_partial_lap_returns_none(laps, direction):
    rec, shape = _circle_run(8.0, (3.0, 4.0), 2.5, 5.0, direction, laps=laps)
    assert shape is None
    assert rec.kind == "circle"
    # the paper's rule alone needs 3 quadrant transitions: half a lap is never enough
    prm = _fine(circle_min_rotation_deg=0.0)
    rec, shape = _circle_run(8.0, (3.0, 4.0), 2.5, 5.0, direction, params=prm, laps=0.5)
    assert shape is None


# --------------------------------------------------------------------------- polygons

POLYGONS = {
    "triangle": [(0.0, 0.0), (12.0, 0.0), (4.0, 9.0)],
    "triangle_big": [(-20.0, 5.0), (10.0, -15.0), (15.0, 25.0)],
    "square": [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0)],
    "square_rot": rectangle(7.0, 7.0, 0.6, center=(30.0, -12.0)),
    "rect_rot": rectangle(14.0, 5.0, 0.3),
    "rect_rot2": rectangle(4.0, 20.0, -1.1, center=(-8.0, 3.0)),
    "rect_axis_cw_vertices": [(0.0, 0.0), (0.0, 6.0), (18.0, 6.0), (18.0, 0.0)],
    "pentagon": regular_polygon(5, 5.0, phase=0.2),
    "pentagon_big": regular_polygon(5, 14.0, center=(5.0, 5.0), phase=1.3),
    "pentagon_irregular": [(0.0, 0.0), (9.0, -2.0), (13.0, 5.0), (6.0, 11.0), (-2.0, 7.0)],
    "hexagon": regular_polygon(6, 6.0, phase=0.1),
}


def _centroid(vertices):
    return tuple(np.mean(np.asarray(vertices, dtype=float), axis=0))


def _polygon_run(vertices, start_angle, speed, segments, params=None):
    """Run a whole circumnavigation; also return all sensed points (they mark cells)."""
    rec = ObstacleRecognizer(params or _fine())
    c = _centroid(vertices)
    pts = trace(closest_polygon(vertices), start_at(c, start_angle), c, segments, speed=speed)
    pts = np.array(list(pts))
    return rec, feed(rec, pts), pts


def _size(vertices) -> float:
    v = np.asarray(vertices, dtype=float)
    return float(np.ptp(v, axis=0).max())


def _check_polygon_cells(sensed, shape, vertices, min_recall=0.95):
    h = 1.0
    v = np.asarray(vertices, dtype=float)
    xc, yc = make_grid(v.min(axis=0) - 8, v.max(axis=0) + 8, h, shift=0.37)
    truth = inside_convex(xc, yc, vertices)
    # alternative fill: exact inside test of the centres (precision 1, recall ~1)
    alt = polygon_vertex_cells(xc, yc, shape, margin=1e-9)
    assert not np.any(alt & ~truth)
    assert alt[truth].mean() > 0.99
    # paper steps 5-6 from the cells containing the sensed points
    occ = occupied_from_points(sensed, xc, yc)
    fill = polygon_cells(occ, xc, yc, shape)
    touch = square_touches_convex(xc, yc, h, vertices)
    assert not np.any(fill & ~touch), "a filled cell does not even touch the obstacle"
    assert np.all(fill[occ & touch])
    new = fill & ~occ
    assert not np.any(new & ~truth), "a surrounded cell has its centre outside the obstacle"
    assert fill[truth].mean() >= min_recall


@pytest.mark.parametrize("speed", [3.0, 8.0])
@pytest.mark.parametrize("direction", [1, -1])
@pytest.mark.parametrize("name", sorted(POLYGONS))
def test_polygon_recognised(name, direction, speed):
    vertices = POLYGONS[name]
    start = 0.4 + 1.7 * (speed == 8.0) + 0.9 * (direction == -1)
    rec, shape, sensed = _polygon_run(vertices, start, speed, [(direction, 1.3)])
    assert isinstance(shape, Polygon), rec.kind
    assert rec.kind == "polygon"
    assert len(rec.sides) == len(vertices)
    assert is_ccw_convex(shape.vertices)
    assert same_cycle(shape.vertices, vertices, 1e-6 * _size(vertices))
    assert rec.add(np.array(vertices[0])) is None
    _check_polygon_cells(sensed, shape, vertices)


@pytest.mark.parametrize("direction", [1, -1])
@pytest.mark.parametrize("name", ["triangle", "square_rot", "pentagon"])
def test_polygon_partial_lap_returns_none(name, direction):
    rec, shape, _ = _polygon_run(POLYGONS[name], 0.5, 5.0, [(direction, 0.6)])
    assert shape is None
    assert rec.kind == "polygon"


@pytest.mark.parametrize("name", ["square_rot", "pentagon_irregular", "rect_rot"])
def test_remark1_direction_reversal_no_duplicate_sides(name):
    vertices = POLYGONS[name]
    rec, shape, _ = _polygon_run(vertices, 1.0, 5.0, [(1, 0.45), (-1, 1.3)])
    assert isinstance(shape, Polygon)
    assert len(rec.sides) == len(vertices)
    assert same_cycle(shape.vertices, vertices, 1e-6 * _size(vertices))


def test_remark1_agent_leaves_and_returns_elsewhere():
    vertices = POLYGONS["pentagon_big"]
    c = _centroid(vertices)
    rec = ObstacleRecognizer(_fine())
    first = trace(closest_polygon(vertices), start_at(c, 0.2), c, [(1, 0.4)])
    assert feed(rec, first) is None
    rec.interrupt()  # contact lost; agent comes back at another place
    second = trace(closest_polygon(vertices), start_at(c, 1.5), c, [(1, 1.3)])
    shape = feed(rec, second)
    assert isinstance(shape, Polygon)
    assert len(rec.sides) == 5
    assert same_cycle(shape.vertices, vertices, 1e-6 * _size(vertices))


def test_reset_forgets_everything():
    rec, shape, _ = _polygon_run(POLYGONS["square"], 0.3, 5.0, [(1, 1.3)])
    assert shape is not None
    rec.reset()
    assert rec.kind == "unknown"
    assert rec.shape is None
    assert len(rec.points) == 0
    assert rec.sides == []


# --------------------------------------------------------------------------- never wrong

L_SHAPE = [(0.0, 0.0), (20.0, 0.0), (20.0, 10.0), (10.0, 10.0), (10.0, 20.0), (0.0, 20.0)]
L_WIDE = [(0.0, 0.0), (30.0, 0.0), (30.0, 8.0), (8.0, 8.0), (8.0, 30.0), (0.0, 30.0)]


@pytest.mark.parametrize("speed", [3.0, 8.0])
@pytest.mark.parametrize("direction", [1, -1])
@pytest.mark.parametrize("vertices", [L_SHAPE, L_WIDE], ids=["L", "L_wide"])
@pytest.mark.parametrize("start_angle", [0.1, 2.5, 4.5])
def test_l_shape_never_yields_shape(vertices, direction, speed, start_angle):
    rec, shape, _ = _polygon_run(vertices, start_angle, speed, [(direction, 1.5)])
    assert shape is None
    assert rec.kind in ("polygon", "irregular")


@pytest.mark.parametrize("direction", [1, -1])
@pytest.mark.parametrize(
    ("core", "rounding"),
    [
        ([(0.0, 0.0), (10.0, 0.0)], 3.0),  # stadium
        ([(0.0, 0.0), (12.0, 4.0)], 6.0),  # rotated stadium
        (rectangle(8.0, 8.0, 0.0), 2.0),  # rounded square
        (rectangle(10.0, 4.0, 0.7), 0.3),  # rotated rectangle, small rounding
    ],
    ids=["stadium", "stadium_rot", "rounded_square", "rounded_rect_rot"],
)
def test_hybrid_circle_and_polygon_is_irregular(core, rounding, direction):
    c = _centroid(core)
    for speed, ang in [(3.0, 0.3), (8.0, 2.9)]:
        rec = ObstacleRecognizer(_fine())
        pts = trace(
            closest_polygon(core, rounding), start_at(c, ang), c, [(direction, 1.5)], speed=speed
        )
        assert feed(rec, pts) is None
        assert rec.kind == "irregular"


def _closest_d_shape(p: np.ndarray, r: float = 5.0, xcut: float = 3.0) -> np.ndarray:
    """Circle of radius r about the origin with the part x > xcut cut off (a 'D')."""
    h = math.sqrt(r * r - xcut * xcut)
    cands = [np.array([xcut, h]), np.array([xcut, -h]), np.array([xcut, min(max(p[1], -h), h)])]
    a = math.atan2(p[1], p[0])
    if abs(a) >= math.acos(xcut / r):
        cands.append(r * np.array([math.cos(a), math.sin(a)]))
    return min(cands, key=lambda q: math.dist(p, q))


@pytest.mark.parametrize(("direction", "angle"), [(1, 1.1), (-1, -1.1), (1, 3.0), (-1, 0.3)])
def test_d_shape_never_yields_circle(direction, angle):
    pts = list(trace(_closest_d_shape, start_at((0, 0), angle), (0, 0), [(direction, 1.5)]))
    rec = ObstacleRecognizer(_fine())
    assert feed(rec, pts) is None
    assert rec.kind == "irregular"


def test_d_shape_fools_the_papers_three_transition_rule():
    """Documents why circle_min_rotation_deg defaults to a full lap.

    Starting just after the flat cut, the arc alone gives 3 quadrant transitions and the
    paper's rule returns the full circle, which covers the cut-off free space.
    """
    prm = _fine(circle_min_rotation_deg=0.0)
    pts = trace(_closest_d_shape, start_at((0, 0), 1.1), (0, 0), [(1, 1.5)])
    shape = feed(ObstacleRecognizer(prm), pts)
    assert isinstance(shape, Circle)
    assert shape.radius == pytest.approx(5.0, abs=shape.tol)


def test_notch_detected_by_max_step():
    """A narrow notch is jumped over by the closest point; max_step catches the jump."""
    notched = [(0, 0), (10, 0), (10, 10), (6, 10), (6, 8), (4, 8), (4, 10), (0, 10)]
    notched = [(float(x), float(y)) for x, y in notched]
    speed = 5.0
    prm = _fine(max_step=speed * DT * 1.01)
    rec, shape, _ = _polygon_run(notched, 0.3, speed, [(1, 1.3)], params=prm)
    assert shape is None
    assert rec.kind == "irregular"


def test_nonconvex_with_many_directions_is_rejected():
    # arrow head: concave vertex at (6, 5), six distinct side lines
    arrow = [(0.0, 0.0), (16.0, 5.0), (0.0, 10.0), (6.0, 5.0)]
    for direction in (1, -1):
        _, shape, _ = _polygon_run(arrow, 0.2, 5.0, [(direction, 2.0)])
        assert shape is None


# --------------------------------------------------------------------------- grid fills


def test_polygon_cells_paper_steps_5_6_small_example():
    xc = np.arange(6) + 0.5
    yc = np.arange(5) + 0.5
    occ = np.zeros((5, 6), dtype=bool)
    occ[0, 1:5] = occ[4, 1:5] = True  # bottom and top rows
    occ[:, 1] = occ[:, 4] = True  # left and right columns
    occ[2, 5] = True  # another obstacle outside the section
    poly = Polygon(((1.2, 0.2), (4.8, 0.2), (4.8, 4.8), (1.2, 4.8)))
    out = polygon_cells(occ, xc, yc, poly)
    expected = np.zeros_like(occ)
    expected[0:5, 1:5] = True
    np.testing.assert_array_equal(out, expected)


def test_polygon_cells_section_limits_the_fill():
    xc = np.arange(10) + 0.5
    yc = np.arange(10) + 0.5
    occ = np.zeros((10, 10), dtype=bool)
    occ[:, 0] = occ[:, 9] = occ[0, :] = occ[9, :] = True  # big frame
    poly = Polygon(((2.1, 2.1), (4.9, 2.1), (4.9, 4.9), (2.1, 4.9)))
    # nothing occupied inside the small section: nothing to fill
    assert not polygon_cells(occ, xc, yc, poly).any()


def test_polygon_vertex_cells_triangle():
    xc = np.arange(10) + 0.5
    yc = np.arange(10) + 0.5
    tri = Polygon(((0.0, 0.0), (10.0, 0.0), (0.0, 10.0)))
    out = polygon_vertex_cells(xc, yc, tri)
    x, y = np.meshgrid(xc, yc)
    np.testing.assert_array_equal(out, x + y < 10.0)


# --------------------------------------------------------------------------- properties

FAST = settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@FAST
@given(
    radius=st.floats(2.0, 20.0),
    cx=st.floats(-50.0, 50.0),
    cy=st.floats(-50.0, 50.0),
    start_angle=st.floats(0.0, 2.0 * math.pi),
    speed=st.floats(3.0, 8.0),
    direction=st.sampled_from([1, -1]),
)
def test_property_random_circle(radius, cx, cy, start_angle, speed, direction):
    rec, shape = _circle_run(radius, (cx, cy), start_angle, speed, direction)
    assert isinstance(shape, Circle)
    assert abs(shape.radius - radius) <= shape.tol
    assert math.dist(shape.center, (cx, cy)) <= shape.tol
    xc, yc = make_grid((cx - radius - 2, cy - radius - 2), (cx + radius + 2, cy + radius + 2), 1.0)
    safe = circle_cells(xc, yc, shape, margin=shape.tol)
    assert not np.any(safe & ~inside_circle(xc, yc, (cx, cy), radius))


@st.composite
def convex_polygons(draw):
    n = draw(st.integers(3, 7))
    # angles with gaps >= 25 deg and <= 150 deg -> exterior angles in a safe range
    gaps = draw(st.lists(st.floats(0.5, 2.5), min_size=n, max_size=n))
    gaps = np.array(gaps) / np.sum(gaps) * 2.0 * math.pi
    if gaps.min() < math.radians(25) or gaps.max() > math.radians(150):
        gaps = np.full(n, 2.0 * math.pi / n)
    ang = draw(st.floats(0.0, 2.0 * math.pi)) + np.cumsum(gaps)
    r = draw(st.floats(4.0, 15.0))
    stretch = draw(st.floats(0.6, 1.0))
    c = (draw(st.floats(-30.0, 30.0)), draw(st.floats(-30.0, 30.0)))
    return [(c[0] + r * math.cos(a), c[1] + stretch * r * math.sin(a)) for a in ang]


@FAST
@given(
    vertices=convex_polygons(),
    start_angle=st.floats(0.0, 2.0 * math.pi),
    speed=st.floats(3.0, 8.0),
    direction=st.sampled_from([1, -1]),
)
def test_property_random_convex_polygon_no_false_positive(vertices, start_angle, speed, direction):
    rec, shape, sensed = _polygon_run(vertices, start_angle, speed, [(direction, 1.3)])
    v = np.asarray(vertices, dtype=float)
    side = np.hypot(*(np.roll(v, -1, axis=0) - v).T)
    if side.min() > 4.0 * speed * DT:  # every side long enough for min_side_points vectors
        assert isinstance(shape, Polygon)
    if shape is None:
        return
    assert isinstance(shape, Polygon)
    assert same_cycle(shape.vertices, vertices, 1e-6 * _size(vertices))
    _check_polygon_cells(sensed, shape, vertices)
