"""Geometry of simple polygons, convex or not: the kernels the world uses for them.

The world keeps convex polygons on their half-plane fast paths (every edge's
cross product positive means inside; Cyrus-Beck clipping for line of sight);
a non-convex simple polygon needs the general forms below. All take padded
edge arrays as :func:`des_swarm.model.world._padded_edges` builds them
(starts ``a`` and edge vectors ``d`` of shape (P, E, 2), a polygon with fewer
than E edges padded by repeating its first edge) plus ``valid`` (P, E), which
marks the real edges: the padding repeats an edge, which leaves a closest
point unchanged but would count a crossing twice.

Boundary convention, as for convex polygons: a point on the boundary is
*outside* (``inside`` is the open polygon), and touching the boundary does not
block a line of sight.

Validation of a polygon's vertices (simple, not degenerate) is in
:func:`des_swarm.config.polygon_defects`: configuration is the layer below
this one, and it refuses such polygons before a world is built.
"""

from __future__ import annotations

import numpy as np


def signed_area(vertices: np.ndarray) -> float:
    """Shoelace area of a closed polygon (vertices (n, 2)): positive if counter-clockwise."""
    x, y = vertices[:, 0], vertices[:, 1]
    return float(0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def is_convex(vertices: np.ndarray) -> bool:
    """Whether a simple counter-clockwise polygon is convex (straight vertices allowed)."""
    d = np.roll(vertices, -1, axis=0) - vertices
    turn = d[:, 0] * np.roll(d[:, 1], -1) - d[:, 1] * np.roll(d[:, 0], -1)
    scale = float(np.abs(d).max()) ** 2
    return bool((turn >= -1e-12 * scale).all())


def valid_edges(counts: np.ndarray, e: int) -> np.ndarray:
    """Mask (P, E) of the real edges of polygons with ``counts`` edges, padded to ``e``."""
    return np.arange(e)[None, :] < np.asarray(counts)[:, None]


def crossing_odd(
    px: np.ndarray, py: np.ndarray, a: np.ndarray, d: np.ndarray, valid: np.ndarray
) -> np.ndarray:
    """Crossing-number parity of points against padded polygons (even-odd rule).

    A horizontal ray from each point towards +x crosses an edge when the edge's
    ends lie on either side of the ray's line (half-open in y, so a vertex on
    the line counts once) and the crossing lies right of the point.

    Args:
        px: Point x coordinates, any shape S.
        py: Point y coordinates, shape S (or broadcast with ``px``).
        a: Edge starts, shape (P, E, 2).
        d: Edge vectors, shape (P, E, 2).
        valid: Real edges, shape (P, E).

    Returns:
        Bool array of shape S + (P,): odd number of crossings.
    """
    px = np.asarray(px, dtype=float)[..., None, None]
    py = np.asarray(py, dtype=float)[..., None, None]
    return _odd(px, py, a, d, valid)


def _odd(px: np.ndarray, py: np.ndarray, a: np.ndarray, d: np.ndarray, valid: np.ndarray):
    """Crossing parity; ``px``, ``py`` broadcast against ``a[..., 0]``; reduces the last axis."""
    ay, dy = a[..., 1], d[..., 1]
    straddle = ((ay > py) != (ay + dy > py)) & valid
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = a[..., 0] + (py - ay) * d[..., 0] / dy
    return (np.count_nonzero(straddle & (px < x_cross), axis=-1) & 1).astype(bool)


def vertex_turns(a: np.ndarray, d: np.ndarray, valid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Kind of the vertex at the start and at the end of each edge of CCW padded polygons.

    Returns two int8 arrays (P, E): 1 convex, 0 straight, -1 reflex (a concave
    corner seen from outside). Padded edges get 1; they never hold a closest point.
    """
    n = valid.sum(axis=1)
    e = np.arange(a.shape[1])
    last = np.maximum(n[:, None] - 1, 0)
    prev = np.where(e[None, :] == 0, last, e[None, :] - 1)  # (P, E)
    nxt = np.where(e[None, :] >= last, 0, e[None, :] + 1)
    rows = np.arange(len(a))[:, None]

    def kind(u: np.ndarray, w: np.ndarray) -> np.ndarray:
        turn = u[..., 0] * w[..., 1] - u[..., 1] * w[..., 0]
        tol = 1e-12 * (u * u).sum(axis=-1) ** 0.5 * (w * w).sum(axis=-1) ** 0.5
        k = np.where(turn > tol, 1, np.where(turn < -tol, -1, 0)).astype(np.int8)
        return np.where(valid, k, 1).astype(np.int8)

    return kind(d[rows, prev], d), kind(d, d[rows, nxt])


def inside_by_feature(
    t: np.ndarray, cross: np.ndarray, start: np.ndarray, end: np.ndarray
) -> np.ndarray:
    """Inside a CCW simple polygon, from its closest boundary feature to the point.

    With the closest point on an edge's interior (0 < t < 1), the point is on
    the inside exactly when it lies left of that edge (``cross > 0``); at a
    vertex, exactly when the vertex is reflex (its normal cone points inward),
    or for a straight vertex, left of the edge. O(1) per point once the closest
    edge is known: as cheap as the convex test. All arrays share one shape:
    the closest edge's parameter ``t``, cross product, and start/end vertex
    kinds from :func:`vertex_turns`.
    """
    kind = np.where(t <= 0.0, start, np.where(t >= 1.0, end, 0))
    return np.where(kind == 0, cross > 0, kind < 0)


def on_boundary(
    px: np.ndarray,
    py: np.ndarray,
    a: np.ndarray,
    d: np.ndarray,
    valid: np.ndarray,
    tol: float = 1e-9,
) -> np.ndarray:
    """Whether each point lies on a polygon's boundary, within ``tol`` (m); shape S + (P,)."""
    rx = np.asarray(px, dtype=float)[..., None, None] - a[..., 0]
    ry = np.asarray(py, dtype=float)[..., None, None] - a[..., 1]
    dd = (d * d).sum(axis=-1)
    t = np.clip((rx * d[..., 0] + ry * d[..., 1]) / dd, 0.0, 1.0)
    gx, gy = rx - t * d[..., 0], ry - t * d[..., 1]
    return ((gx * gx + gy * gy <= tol * tol) & valid).any(axis=-1)


def contains(
    px: np.ndarray, py: np.ndarray, a: np.ndarray, d: np.ndarray, valid: np.ndarray
) -> np.ndarray:
    """Strictly inside each padded polygon (odd crossing number, not on the boundary).

    Shapes as :func:`crossing_odd`; returns S + (P,).
    """
    odd = crossing_odd(px, py, a, d, valid)
    if not odd.any():
        return odd
    return odd & ~on_boundary(px, py, a, d, valid)


def segments_through(
    p0: np.ndarray,
    p1: np.ndarray,
    a: np.ndarray,
    d: np.ndarray,
    valid: np.ndarray,
    centre: np.ndarray | None = None,
    radius: np.ndarray | None = None,
) -> np.ndarray:
    """Whether each segment ``p0[k] -> p1[k]`` (shapes (m, 2)) passes through each polygon's inside.

    Exact for simple polygons. A segment that crosses an edge properly (each
    strictly on either side of the other) enters the inside. A segment that
    neither crosses nor touches the boundary is all inside or all outside: its
    start decides. Otherwise the segment meets the boundary only at vertices,
    along collinear pieces of edges, or at its own ends; between two such
    meetings it lies all inside or all outside, so the midpoints of those
    pieces decide. That case, rare for agents in free space (a segment through
    a vertex), is resolved per segment; the common cases are array code.
    Bounding circles (``centre`` (P, 2), ``radius`` (P,)), if given, skip the
    pairs that cannot meet.

    Returns:
        Bool array (m, P).
    """
    m, npoly = len(p0), len(a)
    out = np.zeros((m, npoly), dtype=bool)
    if m == 0 or npoly == 0:
        return out
    if centre is None or radius is None:
        k, j = (x.ravel() for x in np.indices((m, npoly)))
    else:
        k, j = np.nonzero(_segment_point_distance(p0, p1, centre) < radius + 1e-9)
    if len(k) == 0:
        return out
    q0 = p0[k]
    s = (p1[k] - q0)[:, None, :]  # (c, 1, 2)
    aa, dd, vv = a[j], d[j], valid[j]  # (c, E, ...)
    r0 = aa - q0[:, None, :]  # edge start relative to the segment start
    r1 = r0 + dd
    eps = 1e-12 * np.abs(s).max(axis=2).clip(min=1.0) * np.abs(dd).max(axis=2).clip(min=1.0)
    # Orientation of the edge's ends about the segment, and of the segment's ends about the
    # edge (both of the latter negated alike, which keeps their product's sign).
    sa = _sign(s[..., 0] * r0[..., 1] - s[..., 1] * r0[..., 0], eps)
    sb = _sign(s[..., 0] * r1[..., 1] - s[..., 1] * r1[..., 0], eps)
    sp = _sign(dd[..., 0] * r0[..., 1] - dd[..., 1] * r0[..., 0], eps)
    sq = _sign(dd[..., 0] * (r0[..., 1] - s[..., 1]) - dd[..., 1] * (r0[..., 0] - s[..., 0]), eps)
    proper = ((sa * sb < 0) & (sp * sq < 0) & vv).any(axis=1)
    touch = (((sa == 0) | (sb == 0)) & (sp * sq <= 0)) | (((sp == 0) | (sq == 0)) & (sa * sb <= 0))
    touch = (touch & vv).any(axis=1) & ~proper
    hit = proper.copy()
    clear = ~proper & ~touch
    if clear.any():
        c = np.flatnonzero(clear)
        hit[c] = _odd(q0[c, 0, None], q0[c, 1, None], aa[c], dd[c], vv[c])
    for c in np.flatnonzero(touch):
        hit[c] = _pieces_inside(q0[c], p1[k[c]], aa[c], dd[c], vv[c])
    out[k, j] = hit
    return out


def _segment_point_distance(p0: np.ndarray, p1: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Distance (m, P) from each segment p0[k] -> p1[k] to each point c[j]."""
    s = (p1 - p0)[:, None, :]
    rel = c[None, :, :] - p0[:, None, :]
    ss = np.maximum((s * s).sum(axis=2), 1e-300)
    t = np.clip((rel * s).sum(axis=2) / ss, 0.0, 1.0)
    g = rel - t[..., None] * s
    return np.sqrt((g * g).sum(axis=2))


def _sign(x: np.ndarray, eps: np.ndarray) -> np.ndarray:
    """-1, 0 or 1, with |x| <= eps counted as 0 (collinear)."""
    return np.where(x > eps, 1, np.where(x < -eps, -1, 0))


def _pieces_inside(
    p0: np.ndarray, p1: np.ndarray, a: np.ndarray, d: np.ndarray, valid: np.ndarray
) -> bool:
    """Whether a segment with no proper crossing has a piece inside one polygon (edges (E, 2))."""
    s = p1 - p0
    ss = float(s @ s)
    if ss == 0.0:
        return False
    verts = a[valid]
    rel = verts - p0
    t = rel @ s / ss
    gap = rel - t[:, None] * s
    near = (gap * gap).sum(axis=1) <= 1e-18 * max(ss, 1.0)
    cuts = np.unique(np.concatenate([[0.0, 1.0], np.clip(t[near], 0.0, 1.0)]))
    mid = p0 + 0.5 * (cuts[:-1] + cuts[1:])[:, None] * s
    inside = contains(mid[:, 0], mid[:, 1], a[None], d[None], valid[None])
    return bool(inside.any())
