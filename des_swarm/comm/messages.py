"""What travels over the radio, and its byte encoding.

Three kinds of message, all encoded to real bytes so that their size (and so
their air time on a finite-bandwidth radio) is what an implementation on a
robot would send:

* ``beacon``: the sender's position and current target, used by the
  teammates' target selection (eq. 16) and recalculation criteria;
* ``map``: a rectangular window (rows and columns) of the sender's
  information map, holding only the cells the receiver is not known to have
  (a delta) or all known cells. Two bit-planes (identified, occupied),
  ``numpy.packbits`` and zlib, after an 8-byte header (first row, rows,
  first column, columns). The window is the bounding box of what it tells,
  so a delta costs what changed, not the grid's width.
  Over a radio with an MTU (``radio.mtu``) a map message that does not fit
  is split into row bands (:func:`encode_map_packets`), each a complete map
  message (cut to its own columns) that the receiver can apply on its own;
  the lattice join makes any subset of them safe to apply;
* ``shape`` (optional, ``recognition.share_shapes``): a recognised obstacle,
  a circle in 15 bytes, a polygon in 3 + 8 per vertex;
* ``boundary`` (``recognition.share_boundary``): closest points of one
  obstacle that the sender sensed or heard of since its last such message,
  4 + 8 bytes per point (float32 pairs), so that the agents near one
  obstacle pool what they sensed of it (:class:`des_swarm.model.recognition.BoundaryStore`).

Extension point: a new kind needs an ``encode_*``/``decode_*`` pair here and
a branch in :meth:`des_swarm.sim.agent.Agent.receive`.
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass

import numpy as np

from ..model.infomap import IDENTIFIED, OCCUPIED
from ..model.recognition import Circle, Polygon

BEACON = "beacon"
MAP = "map"
SHAPE = "shape"
BOUNDARY = "boundary"

_BEACON = struct.Struct("<dffff")  # time (s), p_x, p_y, target_x, target_y
_MAP_HEADER = struct.Struct("<HHHH")  # first row, number of rows, first column, number of columns
_SHAPE_HEADER = struct.Struct("<HB")  # obstacle id, number of vertices (0: a circle)
_BOUNDARY_HEADER = struct.Struct("<HH")  # obstacle id, number of points | not-convex bit
_NOT_CONVEX = 0x8000
_MAX_BOUNDARY_POINTS = 0x7FFF


@dataclass(frozen=True, slots=True)
class Message:
    """One transmission.

    Attributes:
        kind: ``BEACON``, ``MAP`` or ``SHAPE``.
        sender: Agent id of the sender.
        seq: Sender's running message number.
        payload: The encoded content.
        size: Bytes on the air: link header plus payload.
        t_sent: Tick at which the sender handed it to its radio.
        dest: Receiver's id, or ``None`` for a broadcast.
        part: Index of this packet among the ``parts`` a map message was split into.
        parts: Number of packets of that map message (1: not split).
    """

    kind: str
    sender: int
    seq: int
    payload: bytes
    size: int
    t_sent: int
    dest: int | None = None
    part: int = 0
    parts: int = 1


def encode_beacon(t: float, p: np.ndarray, target: np.ndarray) -> bytes:
    """Beacon payload: the time it was measured, position and target (24 bytes)."""
    return _BEACON.pack(t, p[0], p[1], target[0], target[1])


def decode_beacon(payload: bytes) -> tuple[float, np.ndarray, np.ndarray]:
    """Inverse of :func:`encode_beacon`."""
    t, px, py, tx, ty = _BEACON.unpack(payload)
    return t, np.array([px, py]), np.array([tx, ty])


def encode_map(region: np.ndarray, first_row: int, first_col: int = 0) -> bytes:
    """Map payload for ``region``, the window of an int8 map at (first_row, first_col).

    0 in ``region`` means "nothing to tell". The window is sent as given (callers
    cut it to what they tell, :func:`encode_map_packets` does for its bands).
    """
    rows, cols = region.shape
    r = region.reshape(-1)
    planes = np.packbits(np.concatenate((r == IDENTIFIED, r == OCCUPIED)))
    header = _MAP_HEADER.pack(first_row, rows, first_col, cols)
    return header + zlib.compress(planes.tobytes(), 6)


def decode_map(payload: bytes) -> tuple[slice, slice, np.ndarray]:
    """Inverse of :func:`encode_map`: (row slice, column slice, int8 region)."""
    r0, rows, c0, cols = _MAP_HEADER.unpack_from(payload)
    bits = np.frombuffer(zlib.decompress(payload[_MAP_HEADER.size :]), dtype=np.uint8)
    planes = np.unpackbits(bits, count=2 * rows * cols).view(bool).reshape(2, rows, cols)
    region = planes[0].view(np.int8).copy()  # identified: 1
    region[planes[1]] = OCCUPIED
    return slice(r0, r0 + rows), slice(c0, c0 + cols), region


def _encode_band(region: np.ndarray, first_row: int, first_col: int) -> bytes:
    """:func:`encode_map` of ``region`` cut to the columns it tells (all if it tells nothing)."""
    if region.shape[1] and region[:, 0].any() and region[:, -1].any():  # already cut
        return encode_map(region, first_row, first_col)
    cols = np.flatnonzero(region.any(axis=0))
    if len(cols) == 0 or (cols[0] == 0 and cols[-1] == region.shape[1] - 1):
        return encode_map(region, first_row, first_col)
    c0, c1 = int(cols[0]), int(cols[-1]) + 1
    return encode_map(region[:, c0:c1], first_row, first_col + c0)


def encode_map_packets(
    region: np.ndarray, first_row: int, max_payload: float, first_col: int = 0
) -> list[bytes]:
    """Map payloads for ``region`` (at first_row, first_col), bands of <= ``max_payload`` bytes.

    One payload, cut to the columns it tells, if the whole region fits. Otherwise
    bands are cut greedily from the top: rows with nothing to tell are skipped,
    and each band is the longest run of rows that fits (bisection on the band
    length, since compression makes the size unpredictable), trimmed of trailing
    empty rows and cut to its own columns. One row is the smallest band: a row
    that alone exceeds ``max_payload`` is sent as it is.
    """
    whole = _encode_band(region, first_row, first_col)
    if len(whole) <= max_payload:
        return [whole]
    telling = region.any(axis=1)
    n = len(region)
    out: list[bytes] = []
    r = 0
    while r < n:
        while r < n and not telling[r]:
            r += 1
        if r == n:
            break
        lo, hi = 1, n - r  # a band of lo rows is accepted; hi is the longest possible
        payload = _encode_band(region[r : r + 1], first_row + r, first_col)
        while lo < hi:
            mid = (lo + hi + 1) // 2
            trial = _encode_band(region[r : r + mid], first_row + r, first_col)
            if len(trial) <= max_payload:
                lo, payload = mid, trial
            else:
                hi = mid - 1
        end = r + lo
        while not telling[end - 1]:
            end -= 1
        if end < r + lo:
            payload = _encode_band(region[r:end], first_row + r, first_col)
        out.append(payload)
        r += lo
    return out


def encode_shape(obstacle: int, shape: Circle | Polygon) -> bytes:
    """A recognised obstacle: a circle is three float32 (centre, radius), a polygon its vertices."""
    if isinstance(shape, Circle):
        # The fill margin travels inside the radius, so the receiver's fill is as safe.
        c = (*shape.center, shape.radius - shape.tol)
        return _SHAPE_HEADER.pack(obstacle, 0) + struct.pack("<3f", *c)
    flat = [x for v in shape.vertices for x in v]
    return _SHAPE_HEADER.pack(obstacle, len(shape.vertices)) + struct.pack(f"<{len(flat)}f", *flat)


def decode_shape(payload: bytes) -> tuple[int, Circle | Polygon]:
    """Inverse of :func:`encode_shape`."""
    k, nv = _SHAPE_HEADER.unpack_from(payload)
    body = payload[_SHAPE_HEADER.size :]
    if nv == 0:
        x, y, r = struct.unpack("<3f", body)
        return k, Circle((x, y), r)
    flat = struct.unpack(f"<{2 * nv}f", body)
    return k, Polygon(tuple(zip(flat[::2], flat[1::2], strict=True)))


def encode_boundary(
    obstacle: int, points: np.ndarray, max_payload: float, not_convex: bool = False
) -> list[bytes]:
    """Boundary payloads: the points of one obstacle as float32 pairs, split to fit.

    Each payload is a complete message (any subset can be applied), at most
    ``max_payload`` bytes and at most 32767 points. ``not_convex`` (the
    sender knows the obstacle is not convex, ``recognition.jump_test``) is
    the top bit of the point count, in every payload; with it, a payload may
    hold no point.
    """
    pts = np.asarray(points, dtype="<f4").reshape(-1, 2)
    room = (max_payload - _BOUNDARY_HEADER.size) // 8
    per = int(min(_MAX_BOUNDARY_POINTS, room if room != float("inf") else _MAX_BOUNDARY_POINTS))
    if per < 1:
        raise ValueError(f"max_payload = {max_payload} holds no boundary point")
    flag = _NOT_CONVEX if not_convex else 0
    chunks = [pts[i : i + per] for i in range(0, len(pts), per)]
    if not chunks and not_convex:
        chunks = [pts]
    return [_BOUNDARY_HEADER.pack(obstacle, len(c) | flag) + c.tobytes() for c in chunks]


def decode_boundary(payload: bytes) -> tuple[int, np.ndarray, bool]:
    """Inverse of :func:`encode_boundary` for one payload: (obstacle id, points, not_convex)."""
    k, count = _BOUNDARY_HEADER.unpack_from(payload)
    n = count & _MAX_BOUNDARY_POINTS
    body = np.frombuffer(payload, dtype="<f4", count=2 * n, offset=_BOUNDARY_HEADER.size)
    return k, body.reshape(n, 2).astype(float), bool(count & _NOT_CONVEX)
