"""Obstacle recognition from sensed closest points (paper Sec. 4.3, Appendix A).

An agent circumnavigating obstacle k senses, at every sensing tick, the closest point
``p_hat`` on the obstacle. :class:`ObstacleRecognizer` stores these points, forms the
difference vectors of eq. (17) and classifies the obstacle as a circle (circle steps 1-4,
Table A.1) or a convex polygon (polygon steps 1-4, eq. (18), Remark 1). Hybrid or irregular
obstacles (Remark 2) are reported as ``"irregular"`` and never yield a shape. The grid fills
are :func:`circle_cells` (circle step 5), :func:`polygon_cells` (polygon steps 5-6) and the
optional :func:`polygon_vertex_cells`.

Deviations from the paper, each chosen so that a wrong shape is never produced:

* Sides are identified by their *line* (direction per eq. (18) and offset), not by the
  direction alone: eq. (18) alone would merge the two parallel sides of a rectangle.
* Sides are ordered by the angle of their (interior-on-the-left) direction before the
  consecutive lines are intersected; for an uninterrupted circumnavigation this is the
  paper's list order (or its reverse), and it stays correct after Remark 1 revisits.
* A circle is accepted only after the tangent has rotated by ``circle_min_rotation_deg``
  (default one full lap) in addition to the paper's three quadrant transitions; set it to
  0 for the paper's rule alone.
* Every shape is verified against the stored points before it is returned.

Beyond the paper (each switchable in ``[recognition]``, see ``docs/design.md``):

* :class:`BoundaryStore` keeps every closest point an agent sensed or heard of,
  per obstacle, on a ``spacing`` lattice, so that several agents pool one
  obstacle's boundary (``recognition.share_boundary``).
* :func:`hull_cells` (``recognition.hull_fill``): the convex hull of sensed
  boundary points of one convex obstacle lies inside it, so every cell centre
  strictly inside the hull is occupied. No shape, no lap and no chain of
  difference vectors is needed; a wrong fill is impossible with exact points.
* :func:`arc_circle` (``recognition.arc_fit``): a circle fitted to a sensed arc
  (least squares), accepted only when the arc is long and densely sampled and
  every point lies on the fit within a tight tolerance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..config import CORNER_MIN_TURN_DEG
from ..config import RecognitionConfig as _RC
from .kernels import hull_chain, hull_depth, hull_gaps

__all__ = [
    "BoundaryStore",
    "Circle",
    "ObstacleRecognizer",
    "Polygon",
    "RecognitionParams",
    "arc_circle",
    "convex_evidence",
    "hull_cells",
    "circle_cells",
    "circle_from_extrema",
    "difference_vector",
    "normalise_side_direction",
    "polygon_cells",
    "polygon_from_sides",
    "polygon_vertex_cells",
    "quadrant",
]

_AXIS_EPS = 1e-9  # |component| below this counts as zero when determining the quadrant


@dataclass(frozen=True)
class RecognitionParams:
    """Tunable thresholds of the obstacle recogniser (Sec. 4.3)."""

    # Keys of [recognition] take their one default from des_swarm.config.RecognitionConfig.
    min_step: float = _RC.min_step  # m; shorter differences are skipped (eq. 17 undefined)
    straight_tol_deg: float = _RC.straight_tol_deg  # vectors closer are "identical" (one side)
    min_side_points: int = 3  # consecutive identical difference vectors needed to count as a side
    circle_transitions: int = 3  # quadrant transitions that complete a circle (paper: 3)
    curve_min_turn_deg: float = _RC.curve_min_turn_deg  # a turn above this is non-zero
    corner_min_turn_deg: float = CORNER_MIN_TURN_DEG  # turns from this on are corners (jumps)
    curve_min_steps: int = 4  # consecutive same-sign non-zero sub-jump turns = evidence of a curve
    circle_min_rotation_deg: float = _RC.circle_min_rotation_deg  # tangent rotation for a circle
    circle_center: str = "paper"  # "paper": step-4 case rule; "axes": x/y from x/y-extrema
    circle_fit_tol: float = 1e-3  # m; radial misfit allowed beyond Circle.tol before rejection
    side_offset_tol: float = 0.05  # m; a parallel side farther than this from a known line is new
    polygon_fit_tol: float = 1e-3  # m; max distance of a stored point from the polygon boundary
    vertex_tol: float = 1e-2  # m; max distance of a computed vertex outside the points' hull
    max_step: float = _RC.max_step  # m; a longer difference (jump) proves non-convexity

    def __post_init__(self) -> None:
        if self.circle_center not in ("paper", "axes"):
            raise ValueError(f"circle_center must be 'paper' or 'axes', got {self.circle_center!r}")
        if self.min_side_points < 1 or self.curve_min_steps < 1 or self.circle_transitions < 1:
            raise ValueError("counts in RecognitionParams must be >= 1")
        if not 0.0 < self.curve_min_turn_deg < self.corner_min_turn_deg:
            raise ValueError("need 0 < curve_min_turn_deg < corner_min_turn_deg")


@dataclass(frozen=True)
class Circle:
    """A recognised circle.

    Attributes:
        center: Estimated origin ``p_k^o`` (circle step 4).
        radius: ``d / 2`` (circle step 4).
        tol: Bound (m) on the centre offset plus radius error caused by the sampling; filling
            with ``circle_cells(..., margin=circle.tol)`` stays inside the true circle.
    """

    center: tuple[float, float]
    radius: float
    tol: float = 0.0


@dataclass(frozen=True)
class Polygon:
    """A recognised convex polygon; ``vertices`` are ordered counter-clockwise."""

    vertices: tuple[tuple[float, float], ...]


# --------------------------------------------------------------------------- primitives


def difference_vector(
    p0: tuple[float, float], p1: tuple[float, float], min_step: float
) -> tuple[float, float] | None:
    """Unit difference vector between consecutive sensed points (eq. 17).

    Args:
        p0: Earlier sensed point.
        p1: Later sensed point.
        min_step: Shorter differences are undefined in eq. (17) and skipped.

    Returns:
        ``(p1 - p0) / ||p1 - p0||`` or ``None`` if ``||p1 - p0|| < min_step``.
    """
    dx, dy = p1[0] - p0[0], p1[1] - p0[1]
    length = math.hypot(dx, dy)
    if length < min_step:
        return None
    return dx / length, dy / length


def normalise_side_direction(n: tuple[float, float]) -> tuple[float, float]:
    """Side direction ``s_n`` of a difference vector (eq. 18, Remark 1).

    Flips ``n`` if its x component is negative; for a vertical vector (x == 0 up to
    rounding) it is flipped if y < 0, so that both traversal directions give the same ``s_n``.
    """
    x, y = n
    if x < -_AXIS_EPS or (abs(x) <= _AXIS_EPS and y < 0.0):
        return -x, -y
    return x, y


def quadrant(n: tuple[float, float]) -> int | None:
    """Quadrant of a tangential (difference) vector per Table A.1 (circle step 1).

    Returns 0, 1, 2, 3 for quadrants I (x<0, y>0), II (x<0, y<0), III (x>0, y<0) and
    IV (x>0, y>0); ``None`` if a component is (numerically) zero. Counter-clockwise motion
    visits 0 -> 1 -> 2 -> 3 -> 0, clockwise the reverse.
    """
    x, y = n
    if abs(x) <= _AXIS_EPS or abs(y) <= _AXIS_EPS:
        return None
    if x < 0.0:
        return 0 if y > 0.0 else 1
    return 2 if y < 0.0 else 3


def _angle_deg(a: tuple[float, float], b: tuple[float, float]) -> float:
    """Signed angle (deg) that rotates unit vector ``a`` onto unit vector ``b``."""
    return math.degrees(math.atan2(a[0] * b[1] - a[1] * b[0], a[0] * b[0] + a[1] * b[1]))


def _line_angle_deg(a: tuple[float, float], b: tuple[float, float]) -> float:
    """Angle (deg, in [0, 90]) between the undirected lines spanned by unit ``a`` and ``b``."""
    return math.degrees(math.acos(min(1.0, abs(a[0] * b[0] + a[1] * b[1]))))


def circle_from_extrema(points: np.ndarray, center_rule: str = "paper") -> Circle:
    """Circle from the extrema of the stored points (circle step 4).

    ``d = max(d_x, d_y)``; the origin is the midpoint of the extremal pair with the larger
    spread (the paper's case rule; x pair if ``d_x == d_y``), or with ``center_rule="axes"``
    ``(mid x of the x-extrema, mid y of the y-extrema)``. ``Circle.tol`` bounds the sampling
    error by half the longest chord adjacent to an extreme point used.

    Args:
        points: Stored sensed points, shape (n, 2), in sensing order.
        center_rule: ``"paper"`` or ``"axes"``.

    Returns:
        The estimated circle with radius ``d / 2``.
    """
    pts = np.asarray(points, dtype=float)
    ix_min, ix_max = int(np.argmin(pts[:, 0])), int(np.argmax(pts[:, 0]))
    iy_min, iy_max = int(np.argmin(pts[:, 1])), int(np.argmax(pts[:, 1]))
    d_x = pts[ix_max, 0] - pts[ix_min, 0]
    d_y = pts[iy_max, 1] - pts[iy_min, 1]
    pair = (ix_min, ix_max) if d_x >= d_y else (iy_min, iy_max)
    if center_rule == "paper":
        center = 0.5 * (pts[pair[0]] + pts[pair[1]])
        used = pair
    else:
        center = np.array(
            [0.5 * (pts[ix_min, 0] + pts[ix_max, 0]), 0.5 * (pts[iy_min, 1] + pts[iy_max, 1])]
        )
        used = (ix_min, ix_max, iy_min, iy_max)
    radius = 0.5 * max(d_x, d_y)
    chords = np.hypot(*np.diff(pts, axis=0).T) if len(pts) > 1 else np.zeros(1)
    half = 0.0
    for i in used:
        if 0 < i < len(pts) - 1:
            half = max(half, 0.5 * max(chords[i - 1], chords[i]))
        else:  # extreme at the end of the sequence: fall back to the longest chord
            half = max(half, 0.5 * float(chords.max()))
    tol = half + (half * half / radius if radius > 0.0 else 0.0)
    return Circle(center=(float(center[0]), float(center[1])), radius=float(radius), tol=float(tol))


def _convex_hull(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull (monotone chain) of points, shape (h, 2)."""
    pts = np.unique(np.asarray(points, dtype=float), axis=0)
    if len(pts) < 3:
        return pts
    return pts[hull_chain(pts)]


def segment_distances(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances of ``points`` (n, 2) from the segment ``a``-``b``."""
    ab = b - a
    denom = float(ab @ ab)
    t = np.clip(((points - a) @ ab) / denom, 0.0, 1.0) if denom > 0.0 else np.zeros(len(points))
    return np.hypot(*(points - (a + t[:, None] * ab)).T)


def _distance_outside_convex(points: np.ndarray, hull: np.ndarray) -> np.ndarray:
    """Distance of each point outside a CCW convex polygon ``hull`` (0 inside)."""
    points = np.atleast_2d(points)
    if len(hull) < 3:
        return np.min([np.hypot(*(points - h).T) for h in hull], axis=0)
    nxt = np.roll(hull, -1, axis=0)
    e = nxt - hull
    cr = e[:, 0][None, :] * (points[:, 1][:, None] - hull[:, 1][None, :]) - e[:, 1][None, :] * (
        points[:, 0][:, None] - hull[:, 0][None, :]
    )
    inside = np.all(cr >= 0.0, axis=1)
    dist = np.min([segment_distances(points, hull[i], nxt[i]) for i in range(len(hull))], axis=0)
    return np.where(inside, 0.0, dist)


def polygon_from_sides(
    sides: list[tuple[tuple[float, float], tuple[float, float]]],
    points: np.ndarray,
    params: RecognitionParams,
) -> Polygon | str:
    """Vertices from the side tuples ``(s_n, p^n)`` (polygon steps 2 and 4) plus verification.

    Each line ``l^n: x = p^n + q s_n`` is oriented so that all stored points lie on its left;
    the lines are sorted by direction angle and consecutive (cyclic) lines are intersected.

    Args:
        sides: Tuples ``(s_n, p^n)`` of the identified sides.
        points: All stored sensed points, shape (n, 2).
        params: Tolerances.

    Returns:
        The counter-clockwise polygon, ``"nonconvex"`` if the points lie on both sides of a
        side line (definitely not a convex polygon), or ``"reject"`` if the sides do not
        (yet) describe a closed convex polygon that fits the points.
    """
    pts = np.asarray(points, dtype=float)
    tol = params.polygon_fit_tol
    oriented: list[tuple[float, np.ndarray, np.ndarray]] = []
    for s, p in sides:
        s_v, p_v = np.asarray(s, dtype=float), np.asarray(p, dtype=float)
        cr = s_v[0] * (pts[:, 1] - p_v[1]) - s_v[1] * (pts[:, 0] - p_v[0])
        if cr.min() >= -tol:
            pass
        elif cr.max() <= tol:
            s_v = -s_v
        else:
            return "nonconvex"
        oriented.append((math.atan2(s_v[1], s_v[0]), s_v, p_v))
    if len(oriented) < 3:
        return "reject"
    oriented.sort(key=lambda item: item[0])
    angles = np.array([a for a, _, _ in oriented])
    gaps = np.diff(np.append(angles, angles[0] + 2.0 * math.pi))
    min_gap = math.radians(params.straight_tol_deg)
    if gaps.min() < min_gap or gaps.max() > math.pi - min_gap:
        return "reject"  # parallel neighbours or an open (unbounded) chain of lines
    n_sides = len(oriented)
    vertices = np.empty((n_sides, 2))
    for i in range(n_sides):  # c_i = l^i intersected with l^{i+1} (cyclic)
        _, s1, p1 = oriented[i]
        _, s2, p2 = oriented[(i + 1) % n_sides]
        det = s1[0] * s2[1] - s1[1] * s2[0]
        q = ((p2[0] - p1[0]) * s2[1] - (p2[1] - p1[1]) * s2[0]) / det
        vertices[i] = p1 + q * s1
    for i in range(n_sides):  # edge i runs from c_{i-1} to c_i along s_i
        if float((vertices[i] - vertices[i - 1]) @ oriented[i][1]) <= tol:
            return "reject"  # redundant line (sides out of order or a spurious side)
    boundary = np.min(
        [segment_distances(pts, vertices[i - 1], vertices[i]) for i in range(n_sides)], axis=0
    )
    if boundary.max() > tol:
        return "reject"  # a stored point is not on the boundary (e.g. a missed side)
    hull = _convex_hull(pts)
    if _distance_outside_convex(vertices, hull).max() > params.vertex_tol:
        return "reject"  # a vertex far from every sensed point (sides not all seen)
    return Polygon(vertices=tuple((float(x), float(y)) for x, y in vertices))


# --------------------------------------------------------------------------- recogniser


class ObstacleRecognizer:
    """Memory of one agent about one obstacle: sensed points P_i and difference vectors (eq. 17).

    Classification rule (Sec. 4.3): a run of ``min_side_points`` consecutive difference
    vectors whose turns are all below ``curve_min_turn_deg`` (and within ``straight_tol_deg``
    of the run's first vector) is evidence of a side -> polygon-like; ``curve_min_steps``
    consecutive same-sign turns in ``[curve_min_turn_deg, corner_min_turn_deg)`` are evidence
    of a curve -> circle-like. Both kinds of evidence -> ``"irregular"`` (Remark 2), sticky
    until :meth:`reset`; so is a failed circle fit, a side line with points on both sides
    (non-convex) and a jump longer than ``max_step``.
    """

    def __init__(self, params: RecognitionParams | None = None) -> None:
        self.params = params if params is not None else RecognitionParams()
        self.reset()

    # ----------------------------------------------------------------- public interface

    def reset(self) -> None:
        """Forget all points, sides, evidence and any recognised shape."""
        self._points: list[tuple[float, float]] = []
        self._sides: list[tuple[tuple[float, float], tuple[float, float]]] = []
        self._current_side: int | None = None
        self._side_seen = False
        self._curve_seen = False
        self._irregular = False
        self._shape: Circle | Polygon | None = None
        self._rotation_deg = 0.0
        self._transitions = 0
        self._transition_dir = 0
        self.interrupt()

    def interrupt(self) -> None:
        """Break the point chain (agent lost the obstacle); memory is kept (Remark 1).

        The next point forms no difference vector with the previous one.
        """
        self._last: tuple[float, float] | None = None
        self._last_dir: tuple[float, float] | None = None
        self._run_ref: tuple[float, float] | None = None
        self._run_start: tuple[float, float] | None = None
        self._run_len = 0
        self._run_counted = False
        self._bend_streak = 0
        self._bend_sign = 0
        self._quadrant: int | None = None

    def add(self, point: np.ndarray) -> Circle | Polygon | None:
        """Store one sensed closest point; return the shape once it is recognised.

        The shape is returned exactly once (on the call that recognises it); afterwards
        ``add`` ignores further points and returns ``None`` (see :attr:`shape`). Points
        closer than ``min_step`` to the last stored point are dropped (no eq. 17 vector).

        Args:
            point: Sensed closest point ``p_hat``, shape (2,).

        Returns:
            The newly recognised :class:`Circle` or :class:`Polygon`, else ``None``.
        """
        if self._shape is not None or self._irregular:
            return None
        p = (float(point[0]), float(point[1]))
        if self._last is None:
            self._points.append(p)
            self._last = p
            return None
        n = difference_vector(self._last, p, self.params.min_step)
        if n is None:
            return None
        if math.dist(self._last, p) > self.params.max_step:
            self._irregular = True  # closest point jumped: the obstacle is not convex
            return None
        self._points.append(p)
        self._last = p
        self._update_quadrant(n)
        result = self._update_runs(n, p)
        self._last_dir = n
        if self._side_seen and self._curve_seen:
            self._irregular = True  # Remark 2: hybrid obstacle
            return None
        if result is None and self.kind == "circle":
            result = self._try_circle()
        if result is not None:
            self._shape = result
        return result

    @property
    def kind(self) -> str:
        """Current classification: "unknown", "circle", "polygon" or "irregular"."""
        if self._irregular:
            return "irregular"
        if isinstance(self._shape, Circle):
            return "circle"
        if isinstance(self._shape, Polygon):
            return "polygon"
        if self._side_seen:
            return "polygon"
        if self._curve_seen:
            return "circle"
        return "unknown"

    @property
    def shape(self) -> Circle | Polygon | None:
        """The recognised shape, or ``None``."""
        return self._shape

    @property
    def points(self) -> np.ndarray:
        """Stored sensed points P_i, shape (n, 2) (circle step 4)."""
        return np.array(self._points, dtype=float).reshape(-1, 2)

    @property
    def sides(self) -> list[tuple[tuple[float, float], tuple[float, float]]]:
        """Identified side tuples ``(s_n, p^n)`` (polygon step 1)."""
        return list(self._sides)

    @property
    def transitions(self) -> int:
        """Number of consecutive quadrant transitions counted (circle steps 2-3)."""
        return self._transitions

    # ----------------------------------------------------------------- internals

    def _update_quadrant(self, n: tuple[float, float]) -> None:
        """Count transitions between consecutive quadrants (circle steps 2-3, Table A.1).

        A change to the next quadrant in the current rotation sense counts one; a change in
        the opposite sense restarts the count in that sense (either direction is handled);
        a change of both signs at once (not a consecutive quadrant) restarts at zero.
        """
        q = quadrant(n)
        if q is None:
            return
        if self._quadrant is not None and q != self._quadrant:
            step = (q - self._quadrant) % 4
            if step == 2:
                self._transitions, self._transition_dir = 0, 0
            else:
                sense = 1 if step == 1 else -1
                if sense == self._transition_dir:
                    self._transitions += 1
                else:
                    self._transitions, self._transition_dir = 1, sense
        self._quadrant = q

    def _update_runs(
        self, n: tuple[float, float], end: tuple[float, float]
    ) -> Circle | Polygon | None:
        """Update curve evidence, side runs and side tuples with a new difference vector.

        ``p^n`` of a side is the end point of the run's first vector (the start point may
        precede the corner when the vertex sample was dropped by ``min_step``) and ``s_n`` is
        the run's ``min_side_points``-th vector.
        """
        prm = self.params
        turn = _angle_deg(self._last_dir, n) if self._last_dir is not None else None
        if turn is not None:
            self._rotation_deg += turn
            mag = abs(turn)
            if prm.curve_min_turn_deg <= mag < prm.corner_min_turn_deg:
                sign = 1 if turn > 0.0 else -1
                self._bend_streak = self._bend_streak + 1 if sign == self._bend_sign else 1
                self._bend_sign = sign
                if self._bend_streak >= prm.curve_min_steps:
                    self._curve_seen = True
            else:
                self._bend_streak, self._bend_sign = 0, 0
        same_run = (
            turn is not None
            and abs(turn) < prm.curve_min_turn_deg
            and self._run_ref is not None
            and abs(_angle_deg(self._run_ref, n)) < prm.straight_tol_deg
        )
        if same_run:
            self._run_len += 1
        else:
            self._run_ref, self._run_start = n, end
            self._run_len, self._run_counted = 1, False
        if self._run_len >= prm.min_side_points and not self._run_counted:
            self._run_counted = True
            self._side_seen = True
            return self._on_side(n, self._run_start)
        return None

    def _on_side(self, n: tuple[float, float], p: tuple[float, float]) -> Polygon | None:
        """Register a side tuple ``(s_n, p^n)`` (polygon steps 1-3, eq. 18, Remark 1).

        A side matching a known line (direction within ``straight_tol_deg`` and ``p^n``
        within ``side_offset_tol`` of it) is not added again (Remark 1); a match with
        ``s_1`` after at least three sides closes the polygon (step 3).
        """
        prm = self.params
        s = normalise_side_direction(n)
        match, best = None, math.inf
        for j, (s_j, p_j) in enumerate(self._sides):
            ang = _line_angle_deg(s, s_j)
            if ang >= prm.straight_tol_deg:
                continue
            offset = abs(s_j[0] * (p[1] - p_j[1]) - s_j[1] * (p[0] - p_j[0]))
            if offset <= prm.side_offset_tol and ang < best:
                match, best = j, ang
        if match is None:
            self._sides.append((s, p))
            self._current_side = len(self._sides) - 1
            return None
        if match == self._current_side:
            return None
        self._current_side = match
        if match != 0 or len(self._sides) < 3:
            return None
        result = polygon_from_sides(self._sides, self.points, prm)
        if result == "nonconvex":
            self._irregular = True
            return None
        return result if isinstance(result, Polygon) else None

    def _try_circle(self) -> Circle | None:
        """Circle steps 3-4 once enough quadrant transitions (and rotation) are seen.

        The circle is verified: every stored point must lie within ``Circle.tol +
        circle_fit_tol`` of the estimated radius, otherwise the obstacle is irregular.
        """
        prm = self.params
        if self._transitions < prm.circle_transitions:
            return None
        if abs(self._rotation_deg) < prm.circle_min_rotation_deg:
            return None
        pts = self.points
        circle = circle_from_extrema(pts, prm.circle_center)
        dev = np.abs(np.hypot(*(pts - np.asarray(circle.center)).T) - circle.radius)
        if circle.radius <= 0.0 or dev.max() > circle.tol + prm.circle_fit_tol:
            self._irregular = True
            return None
        return circle


# --------------------------------------------------------------------------- grid fills


def circle_cells(xc: np.ndarray, yc: np.ndarray, circle: Circle, margin: float = 0.0) -> np.ndarray:
    """Circle step 5: cells whose centre is closer to the origin than d/2.

    Args:
        xc: Cell-centre x coordinates (columns).
        yc: Cell-centre y coordinates (rows).
        circle: Recognised circle (origin and radius d/2).
        margin: Subtracted from the radius (e.g. ``circle.tol`` for a guaranteed inner fill).

    Returns:
        Bool mask of shape (len(yc), len(xc)), True for cells to mark occupied.
    """
    xc = np.asarray(xc, dtype=float)
    yc = np.asarray(yc, dtype=float)
    r = circle.radius - margin
    if r <= 0.0:
        return np.zeros((len(yc), len(xc)), dtype=bool)
    dx = (xc - circle.center[0])[None, :]
    dy = (yc - circle.center[1])[:, None]
    return dx * dx + dy * dy < r * r


def _section(centres: np.ndarray, lo: float, hi: float) -> tuple[int, int]:
    """Index range [i0, i1) of cells (given by sorted centres) that overlap [lo, hi]."""
    half = 0.5 * float(np.min(np.diff(centres))) if len(centres) > 1 else math.inf
    i0 = int(np.searchsorted(centres + half, lo, side="left"))
    i1 = int(np.searchsorted(centres - half, hi, side="right"))
    return i0, i1


def polygon_cells(
    occupied: np.ndarray, xc: np.ndarray, yc: np.ndarray, polygon: Polygon
) -> np.ndarray:
    """Polygon steps 5-6: fill the cells surrounded by occupied cells.

    Inside the section (step 5: bounding box of the vertices, in cells), a cell is occupied
    if it is surrounded by occupied cells in +x, -x, +y and -y directions within the section
    (step 6), computed with cumulative logical_or along both axes.

    Args:
        occupied: The agent's bool mask of occupied cells, shape (len(yc), len(xc)).
        xc: Cell-centre x coordinates (columns), increasing.
        yc: Cell-centre y coordinates (rows), increasing.
        polygon: Recognised polygon; only its vertex extrema (step 5) are used.

    Returns:
        Bool mask of cells to mark occupied (whole-grid shape); occupied cells inside the
        section are included.
    """
    occupied = np.asarray(occupied, dtype=bool)
    xc = np.asarray(xc, dtype=float)
    yc = np.asarray(yc, dtype=float)
    out = np.zeros(occupied.shape, dtype=bool)
    verts = np.asarray(polygon.vertices, dtype=float)
    c0, c1 = _section(xc, float(verts[:, 0].min()), float(verts[:, 0].max()))
    r0, r1 = _section(yc, float(verts[:, 1].min()), float(verts[:, 1].max()))
    if c1 <= c0 or r1 <= r0:
        return out
    sub = occupied[r0:r1, c0:c1]
    left = np.logical_or.accumulate(sub, axis=1)
    right = np.logical_or.accumulate(sub[:, ::-1], axis=1)[:, ::-1]
    down = np.logical_or.accumulate(sub, axis=0)
    up = np.logical_or.accumulate(sub[::-1, :], axis=0)[::-1, :]
    out[r0:r1, c0:c1] = left & right & down & up
    return out


def polygon_vertex_cells(
    xc: np.ndarray, yc: np.ndarray, polygon: Polygon, margin: float = 0.0
) -> np.ndarray:
    """Alternative fill (not the paper's): cells whose centre lies inside the vertex polygon.

    Vectorised half-plane test; offered as an option beside the paper's steps 5-6.

    Args:
        xc: Cell-centre x coordinates (columns).
        yc: Cell-centre y coordinates (rows).
        polygon: Convex polygon with counter-clockwise vertices.
        margin: A centre must be at least this far inside every side line.

    Returns:
        Bool mask of shape (len(yc), len(xc)).
    """
    xc = np.asarray(xc, dtype=float)[None, :]
    yc = np.asarray(yc, dtype=float)[:, None]
    return _inside_sides(xc, yc, np.asarray(polygon.vertices, dtype=float), margin)


def _inside_sides(x: np.ndarray, y: np.ndarray, verts: np.ndarray, margin: float) -> np.ndarray:
    """Centres (x a row, y a column) more than ``margin`` inside every side of a CCW polygon."""
    mask = np.ones((y.shape[0], x.shape[1]), dtype=bool)
    for i in range(len(verts)):
        a, b = verts[i - 1], verts[i]
        e = b - a
        length = math.hypot(e[0], e[1])
        if length == 0.0:
            continue
        mask &= (e[0] * (y - a[1]) - e[1] * (x - a[0])) / length > margin
    return mask


# --------------------------------------------------------------------------- pooled boundary


class Outbox:
    """What a store sends on, by obstacle, in the order it was learnt (append-only).

    Each receiver reads it from its own cursor (how many of each obstacle's
    items it was handed), so one outbox serves a broadcast (one cursor) and a
    delta to every peer (one cursor a peer), as map merges are sent.
    """

    def __init__(self) -> None:
        self.items: dict[int, list] = {}

    def put(self, k: int, item) -> None:
        """Append ``item`` of obstacle ``k``."""
        self.items.setdefault(k, []).append(item)

    def size(self, k: int) -> int:
        """How many items of obstacle ``k`` there are."""
        return len(self.items.get(k, ()))

    def since(self, cursor: dict[int, int], until: dict[int, int] | None = None) -> dict[int, list]:
        """The items past ``cursor`` (up to ``until``, another cursor), by obstacle.

        The cursor moves to the end (or to ``until``).
        """
        out = {}
        for k, v in self.items.items():
            n = cursor.get(k, 0)
            end = len(v) if until is None else until.get(k, 0)
            if n < end:
                out[k] = v[n:end]
                cursor[k] = end
        return out


class BoundaryStore:
    """Sensed boundary points of every obstacle, own and received, on a lattice.

    A point is kept only if its lattice cell (side ``spacing``) holds none yet,
    so a point heard twice, or sensed again on the next lap, is stored once and
    the store of one obstacle grows with its perimeter, not with time.
    ``outbox`` holds the points to be sent on (own ones, and received ones when
    relayed), read by :meth:`take_fresh` (a broadcast) or :meth:`take_since`
    (a peer's cursor).
    """

    def __init__(self, spacing: float):
        if not spacing > 0:
            raise ValueError(f"spacing must be > 0, got {spacing}")
        self.spacing = spacing
        self._keys: dict[int, set[tuple[int, int]]] = {}
        self._points: dict[int, list[tuple[float, float]]] = {}
        self.outbox = Outbox()
        self.fresh_cursor: dict[int, int] = {}  # the broadcast's cursor (take_fresh)
        self.version: dict[int, int] = {}  # grows whenever points of that obstacle are added
        self._arrays: dict[int, tuple[int, np.ndarray]] = {}  # points(k), by version

    def add(self, k: int, points: np.ndarray, relay: bool = True) -> int:
        """Store the points of obstacle ``k`` not yet on the lattice; returns how many.

        With ``relay`` false the new points are stored but not put in the outbox (not sent on).
        """
        keys = self._keys.setdefault(k, set())
        pts = self._points.setdefault(k, [])
        added = 0
        for x, y in np.asarray(points, dtype=float).reshape(-1, 2):
            key = (math.floor(x / self.spacing), math.floor(y / self.spacing))
            if key in keys:
                continue
            keys.add(key)
            pts.append((float(x), float(y)))
            if relay:
                self.outbox.put(k, (float(x), float(y)))
            added += 1
        if added:
            self.version[k] = self.version.get(k, 0) + 1
        return added

    def points(self, k: int) -> np.ndarray:
        """All stored points of obstacle ``k``, shape (n, 2) (read-only; built once a version)."""
        version = self.version.get(k, 0)
        cached = self._arrays.get(k)
        if cached is not None and cached[0] == version:
            return cached[1]
        pts = np.array(self._points.get(k, []), dtype=float).reshape(-1, 2)
        pts.flags.writeable = False
        self._arrays[k] = (version, pts)
        return pts

    def take_since(
        self, cursor: dict[int, int], until: dict[int, int] | None = None
    ) -> dict[int, np.ndarray]:
        """The outbox's points past ``cursor`` (up to ``until``), by obstacle; the cursor moves."""
        return {k: np.array(v, dtype=float) for k, v in self.outbox.since(cursor, until).items()}

    def take_fresh(self) -> dict[int, np.ndarray]:
        """The points put in the outbox since the last call, by obstacle (the broadcast)."""
        return self.take_since(self.fresh_cursor)

    @property
    def obstacles(self) -> list[int]:
        """Obstacles with at least one stored point."""
        return sorted(k for k, v in self._points.items() if v)


def _hull_sides(points: np.ndarray):
    """The convex hull's vertices, its sides and their lengths (zero-length sides dropped).

    Returns ``(hull, e, length)``, or None when the hull has no inside (fewer
    than 3 vertices). The signed distance of a point inside side j's line (CCW
    hull: inside is left) is ``(e_j x (point - hull_j)) / length_j``
    (:func:`des_swarm.model.kernels.hull_depth`, :func:`~des_swarm.model.kernels.hull_gaps`).
    """
    hull = _convex_hull(points)
    if len(hull) < 3:
        return None
    e = np.roll(hull, -1, axis=0) - hull
    length = np.hypot(e[:, 0], e[:, 1])
    keep = length > 0
    return hull[keep], e[keep], length[keep]


def shows_concave(points: np.ndarray, concave_tol: float) -> bool:
    """Whether a point lies more than ``concave_tol`` inside the convex hull of the points.

    Such a point is on a concave part of the boundary: the obstacle is not
    convex (not in the paper; ``docs/design.md``). Points on a line (one
    straight side traced) have no inside and show nothing.
    """
    sides = _hull_sides(points)
    return sides is not None and hull_depth(_f64(points), *sides) > concave_tol


def convex_evidence(
    points: np.ndarray,
    concave_tol: float,
    max_gap: float,
    blockers: np.ndarray | None = None,
    block_dist: float = 0.0,
    bounds: np.ndarray | None = None,
) -> bool:
    """Whether the points are consistent with the boundary of one convex obstacle, closed.

    Two tests, oracle-free (not in the paper; ``docs/design.md``): no point lies
    more than ``concave_tol`` inside the points' convex hull (a point there is
    on a concave part of the boundary), and every side of the hull is sampled
    with no stretch longer than ``max_gap`` free of points (a longer stretch
    is either boundary not yet seen, or a chord across a bay whose inside the
    hull would wrongly claim). A longer stretch is accepted when something
    that keeps agents away faces it along its whole length: every point of
    it lies within ``block_dist`` of a ``blockers`` point (the sensed
    boundary of another obstacle) or of the area's edge ``bounds`` ((2, 2):
    lower-left, upper-right), as in a cluster whose gaps no agent can enter
    (:func:`faced_along`).
    """
    sides = _hull_sides(points)
    if sides is None:
        return False
    pts = _f64(points)
    if hull_depth(pts, *sides) > concave_tol:
        return False
    if not np.isfinite(max_gap):
        return True
    for ends in hull_gaps(pts, *sides, float(concave_tol), float(max_gap)):
        if not faced_along(ends[:2], ends[2:], blockers, block_dist, bounds):
            return False
    return True


def _f64(points: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 2)


JUMP_TOL = 1e-3
"""m: slack of :func:`jump_shows_concave` for float rounding (closest points are exact)."""


def jump_shows_concave(
    p0: np.ndarray, q0: np.ndarray, p1: np.ndarray, q1: np.ndarray, tol: float = JUMP_TOL
) -> bool:
    """Whether two samples (agent p, closest obstacle point q) prove the obstacle not convex.

    The closest point of a closed convex set is a non-expansive function of
    the point it is taken from, ``|q1 - q0| <= |p1 - p0|`` for any two
    positions (the projection theorem; [OS]'s beta-agent sits at that closest
    point). A closest point that moved farther than
    the agent did jumped from one part of the boundary to another, across a
    bay, a notch or a concave corner: the obstacle is not convex. Not in the
    paper; exact and oracle-free, since the closest point is what the agent
    senses. Samples need not be consecutive.
    """
    dq = math.hypot(q1[0] - q0[0], q1[1] - q0[1])
    dp = math.hypot(p1[0] - p0[0], p1[1] - p0[1])
    return dq > dp + tol


def edges_observed(
    vertices: np.ndarray, points: np.ndarray, max_gap: float, tol: float = 0.5
) -> bool:
    """Whether every side of a recognised polygon has sensed points along it, no gap > max_gap.

    Not in the paper (``docs/design.md``). A side is sampled by the points
    within ``tol`` of it; the largest stretch of the side (ends included)
    without such a point must not exceed ``max_gap``. The paper's recogniser
    closes its polygon from the last corner back to the first: across the
    mouth of a notch that no agent passed, that closing side is a chord with
    no sensed point on it, and the fill would claim the notch.
    """
    v = np.asarray(vertices, dtype=float)
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if not np.isfinite(max_gap):
        return True
    if len(pts) == 0:
        return False
    a, b = v, np.roll(v, -1, axis=0)
    e = b - a
    length = np.hypot(e[:, 0], e[:, 1])
    for j in np.flatnonzero(length > 0):
        rel = pts - a[j]
        along = (rel @ e[j]) / length[j]
        off = np.abs(e[j, 0] * rel[:, 1] - e[j, 1] * rel[:, 0]) / length[j]
        on = (off <= tol) & (along >= -tol) & (along <= length[j] + tol)
        t = np.sort(np.concatenate([[0.0, length[j]], np.clip(along[on], 0.0, length[j])]))
        if float(np.diff(t).max()) > max_gap:
            return False
    return True


FACE_STEP = 0.25
"""m: spacing of the points at which :func:`faced_along` tests a stretch."""


def faced_along(
    a: np.ndarray, b: np.ndarray, blockers: np.ndarray | None, dist: float, bounds
) -> bool:
    """Whether every point of the segment a-b lies within ``dist`` of a blocker or the edge.

    Tested at points no more than :data:`FACE_STEP` apart, ends included.
    The blockers are sensed boundary points of other obstacles; ``bounds``
    ((2, 2): lower-left, upper-right) is the area's edge, or None. Testing
    the midpoint alone let a hull side span a V-shaped obstacle's open side
    whose middle, not its ends, faced a neighbour (``docs/design.md``).
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    n = int(math.ceil(math.hypot(*(b - a)) / FACE_STEP)) + 1
    at = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
    faced = np.zeros(n, dtype=bool)
    if bounds is not None:
        edge = np.minimum((at - bounds[0]).min(axis=1), (bounds[1] - at).min(axis=1))
        faced |= edge <= dist
    if blockers is not None and len(blockers) and not faced.all():
        lo, hi = at.min(axis=0) - dist, at.max(axis=0) + dist
        near = blockers[((blockers >= lo) & (blockers <= hi)).all(axis=1)]
        if len(near):
            d2 = ((at[~faced, None, :] - near[None, :, :]) ** 2).sum(axis=2).min(axis=1)
            faced[~faced] = d2 <= dist * dist
    return bool(faced.all())


def hull_cells(
    xc: np.ndarray, yc: np.ndarray, points: np.ndarray, margin: float = 1e-3
) -> np.ndarray:
    """Cells whose centre lies inside the convex hull of ``points`` by more than ``margin``.

    For exact boundary points of one convex obstacle the hull lies inside the
    obstacle, so every such cell is occupied (not in the paper; ``margin``
    absorbs the float32 rounding of points received over the radio).

    Args:
        xc: Cell-centre x coordinates (columns), increasing.
        yc: Cell-centre y coordinates (rows), increasing.
        points: Boundary points of one obstacle, shape (n, 2).
        margin: A centre must be at least this far inside every hull side.

    Returns:
        Bool mask of shape (len(yc), len(xc)).
    """
    xc = np.asarray(xc, dtype=float)
    yc = np.asarray(yc, dtype=float)
    out = np.zeros((len(yc), len(xc)), dtype=bool)
    hull = _convex_hull(points)
    if len(hull) < 3:
        return out
    c0, c1 = _section(xc, float(hull[:, 0].min()), float(hull[:, 0].max()))
    r0, r1 = _section(yc, float(hull[:, 1].min()), float(hull[:, 1].max()))
    if c1 <= c0 or r1 <= r0:
        return out
    out[r0:r1, c0:c1] = _inside_sides(xc[None, c0:c1], yc[r0:r1, None], hull, margin)
    return out


def arc_circle(
    points: np.ndarray,
    min_arc_deg: float,
    fit_tol: float,
    max_gap: float,
    max_radius: float,
) -> Circle | None:
    """A circle from a sensed arc (not in the paper): least squares, accepted only if tight.

    The algebraic (Kasa) fit ``x^2 + y^2 + D x + E y + F = 0`` is accepted when
    (i) every point lies within ``fit_tol`` of the fitted circle, (ii) the
    points cover an arc of at least ``min_arc_deg`` around its centre, (iii)
    no stretch of that arc longer than ``max_gap`` holds no point (so vertices
    of a polygon, which lie on a circle, never pass: the sides between them
    are sampled too and lie off it), and (iv) the radius is below
    ``max_radius`` (points on one straight side fit a huge circle).

    Returns:
        The circle, with ``tol`` = ``fit_tol`` (the fill margin), or ``None``.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(pts) < 8:
        return None
    mean = pts.mean(axis=0)
    q = pts - mean  # centred for a well-conditioned fit
    a = np.column_stack([q, np.ones(len(q))])
    b = -(q * q).sum(axis=1)
    sol, *_ = np.linalg.lstsq(a, b, rcond=None)
    cx, cy = -sol[0] / 2, -sol[1] / 2
    r2 = cx * cx + cy * cy - sol[2]
    if not r2 > 0:
        return None
    r = math.sqrt(r2)
    if r >= max_radius:
        return None
    dev = np.abs(np.hypot(q[:, 0] - cx, q[:, 1] - cy) - r)
    if dev.max() > fit_tol:
        return None
    ang = np.sort(np.arctan2(q[:, 1] - cy, q[:, 0] - cx))
    gaps = np.diff(np.concatenate([ang, ang[:1] + 2 * math.pi]))
    largest = int(np.argmax(gaps))
    if math.degrees(2 * math.pi - gaps[largest]) < min_arc_deg:
        return None
    inner = np.delete(gaps, largest)  # the arc's own gaps, without the unsensed rest
    if len(inner) and float(inner.max()) * r > max_gap:
        return None
    centre = (float(cx + mean[0]), float(cy + mean[1]))
    return Circle(center=centre, radius=r, tol=fit_tol + float(dev.max()))
