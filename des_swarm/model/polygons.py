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
    ay, dy = a[..., 1], d[..., 1]
    by = ay + dy
    straddle = ((ay > py) != (by > py)) & valid
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = a[..., 0] + (py - ay) * d[..., 0] / dy
    hits = straddle & (px < x_cross)
    return (np.count_nonzero(hits, axis=-1) & 1).astype(bool)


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
    p0: np.ndarray, p1: np.ndarray, a: np.ndarray, d: np.ndarray, valid: np.ndarray
) -> np.ndarray:
    """Whether each segment ``p0[k] -> p1[k]`` (shapes (m, 2)) passes through each polygon's inside.

    Exact for simple polygons. A segment that crosses an edge properly (each
    strictly on either side of the other) enters the inside. Otherwise the
    segment meets the boundary only at vertices, along collinear pieces of
    edges, or at its own ends; between two such meetings it lies all inside or
    all outside, so the midpoints of those pieces decide. That case, rare for
    agents in free space (a segment through a vertex), is resolved per
    segment; the common cases are array code.

    Returns:
        Bool array (m, P).
    """
    m, npoly = len(p0), len(a)
    out = np.zeros((m, npoly), dtype=bool)
    if m == 0 or npoly == 0:
        return out
    s = (p1 - p0)[:, None, None, :]  # (m, 1, 1, 2)
    r0 = a - p0[:, None, None, :]  # edge start relative to segment start (m, P, E, 2)
    r1 = r0 + d
    scale = np.maximum(np.abs(s).max(axis=3, keepdims=True)[..., 0], 1.0)
    eps = 1e-12 * scale * np.maximum(np.abs(d).max(axis=2), 1.0)[None]
    # Orientation of the edge's ends about the segment, and of the segment's ends about the edge.
    o_a = s[..., 0] * r0[..., 1] - s[..., 1] * r0[..., 0]
    o_b = s[..., 0] * r1[..., 1] - s[..., 1] * r1[..., 0]
    o_p = d[..., 0] * r0[..., 1] - d[..., 1] * r0[..., 0]  # about the edge: p0 - a = -r0
    o_q = d[..., 0] * (r0[..., 1] - s[..., 1]) - d[..., 1] * (r0[..., 0] - s[..., 0])
    sa, sb = _sign(o_a, eps), _sign(o_b, eps)
    sp, sq = _sign(o_p, eps), _sign(o_q, eps)
    proper = (sa * sb < 0) & (sp * sq < 0) & valid
    out |= proper.any(axis=2)
    # Touches: an edge end on the segment, or a segment end on an edge (the sign is 0).
    touch = (((sa == 0) | (sb == 0)) & (sp * sq <= 0)) | (((sp == 0) | (sq == 0)) & (sa * sb <= 0))
    touch &= valid
    ends_in = contains(p0[:, 0], p0[:, 1], a, d, valid) | contains(p1[:, 0], p1[:, 1], a, d, valid)
    out |= ends_in
    for k, j in zip(*np.nonzero(touch.any(axis=2) & ~out), strict=True):
        out[k, j] = _pieces_inside(p0[k], p1[k], a[j], d[j], valid[j])
    return out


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
