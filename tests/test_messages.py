"""des_swarm.comm.messages: byte encodings of beacons and map regions."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from des_swarm.comm.messages import (
    decode_beacon,
    decode_map,
    encode_beacon,
    encode_map,
    encode_map_packets,
)
from des_swarm.model.infomap import IDENTIFIED, OCCUPIED, UNIDENTIFIED
from des_swarm.model.world import Grid

coords = st.floats(-1e4, 1e4, allow_nan=False, allow_infinity=False)
times = st.floats(0.0, 1e7, allow_nan=False, allow_infinity=False)


@settings(max_examples=50, deadline=None)
@given(t=times, px=coords, py=coords, tx=coords, ty=coords)
def test_beacon_round_trip(t, px, py, tx, ty):
    payload = encode_beacon(t, np.array([px, py]), np.array([tx, ty]))
    assert isinstance(payload, bytes)
    assert len(payload) == 24
    t2, p2, target2 = decode_beacon(payload)
    assert t2 == t  # the time is a double
    np.testing.assert_array_equal(p2, np.array([px, py], dtype=np.float32).astype(float))
    np.testing.assert_array_equal(target2, np.array([tx, ty], dtype=np.float32).astype(float))
    np.testing.assert_allclose(p2, [px, py], rtol=2**-23, atol=1e-30)
    assert p2.shape == target2.shape == (2,)


def test_beacon_payload_is_24_bytes_for_any_input():
    assert len(encode_beacon(0.0, np.zeros(2), np.zeros(2))) == 24
    assert len(encode_beacon(1e9, np.array([-5e3, 7.25]), np.array([1e30, -1e-30]))) == 24


def test_beacon_float32_precision():
    _, p, _ = decode_beacon(encode_beacon(0.0, np.array([0.1, 12345.678]), np.zeros(2)))
    assert p[0] != 0.1 and abs(p[0] - 0.1) < 1e-8
    assert abs(p[1] - 12345.678) < 1e-3


region_shapes = st.tuples(st.integers(0, 24), st.integers(1, 40))
values = st.sampled_from([UNIDENTIFIED, IDENTIFIED, OCCUPIED])


@settings(max_examples=60, deadline=None)
@given(
    region=region_shapes.flatmap(lambda s: hnp.arrays(np.int8, s, elements=values)),
    first_row=st.integers(0, 60_000),
    first_col=st.integers(0, 60_000),
)
def test_map_round_trip(region, first_row, first_col):
    payload = encode_map(region, first_row, first_col)
    rows, cols, back = decode_map(payload)
    assert rows == slice(first_row, first_row + region.shape[0])
    assert cols == slice(first_col, first_col + region.shape[1])
    assert back.dtype == np.int8
    np.testing.assert_array_equal(back, region)


def test_map_round_trip_into_a_map_at_its_offset():
    m = np.zeros((10, 8), np.int8)
    m[4:7, 2:6] = np.array([[1, 0, -1, 1]] * 3, np.int8)
    rows, cols, region = decode_map(encode_map(m[4:7, 2:6], 4, 2))
    back = np.zeros_like(m)
    back[rows, cols] = region
    np.testing.assert_array_equal(back, m)


def test_map_header_holds_offset_and_shape():
    payload = encode_map(np.zeros((3, 5), np.int8), 42, 17)
    assert struct.unpack_from("<HHHH", payload) == (42, 3, 17, 5)


def test_a_window_costs_what_it_tells_not_the_grid_width():
    """A disc-sized delta: the same bytes whether the grid is 100 or 2,000 cells wide."""
    disc = np.zeros((20, 20), np.int8)
    yy, xx = np.mgrid[:20, :20]
    disc[(xx - 9.5) ** 2 + (yy - 9.5) ** 2 <= 100] = IDENTIFIED
    sizes = []
    for width in (100, 2000):
        rows = np.zeros((20, width), np.int8)
        rows[:, 40:60] = disc
        (payload,) = encode_map_packets(rows, 5, math.inf)  # cut to its columns
        r, c, back = decode_map(payload)
        assert (r, c) == (slice(5, 25), slice(40, 60))
        np.testing.assert_array_equal(back, disc)
        sizes.append(len(payload))
        assert len(payload) < len(encode_map(rows, 5))
    assert sizes[0] == sizes[1]


def test_sparse_delta_encodes_much_smaller_than_a_dense_random_map():
    g = Grid(x0=-50.0, y0=-50.0, cell=1.0, nx=100, ny=100)
    xx, yy = np.meshgrid(g.xc, g.yc)
    sparse = np.zeros(g.shape, np.int8)
    sparse[(xx - 3.0) ** 2 + (yy + 7.0) ** 2 <= 100.0] = IDENTIFIED  # one sensed disc
    sparse[50, 40:45] = OCCUPIED
    dense = np.random.default_rng(0).choice(np.array([-1, 0, 1], np.int8), size=g.shape)
    n_sparse, n_dense = len(encode_map(sparse, 0)), len(encode_map(dense, 0))
    raw_bits = 2 * sparse.size // 8  # two uncompressed bit planes
    assert n_dense > 0.8 * raw_bits  # random data barely compresses
    assert n_sparse < raw_bits / 10  # zlib does its job on a delta
    assert n_sparse * 10 < n_dense


def test_empty_delta_is_tiny():
    assert len(encode_map(np.zeros((100, 100), np.int8), 0)) < 50


@pytest.mark.parametrize("first_row", [0, 1, 65_535 - 3])
def test_map_offset_limits(first_row):
    rows, _, _ = decode_map(encode_map(np.ones((3, 2), np.int8), first_row))
    assert rows.start == first_row and rows.stop == first_row + 3
