"""des_swarm.model.control: eqs. (3)-(5) and (9)-(13) of the paper."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from des_swarm.config import ControlConfig
from des_swarm.model.control import (
    Gains,
    bounded,
    bump,
    phi,
    sigma_1,
    sigma_norm,
    sigma_norm_scalar,
    tangential_velocity,
    u_alpha,
    u_beta,
    u_gamma,
)

G = Gains.from_config(ControlConfig())
hs = st.floats(0.05, 0.95)


def _bump_eq4(z: float, h: float) -> float:
    if 0 <= z < h:
        return 1.0
    if h <= z < 1:
        return 0.5 * (1 + math.cos(math.pi * (z - h) / (1 - h)))
    return 0.0


# ----------------------------------------------------------------------------- eq. 4


@settings(max_examples=40, deadline=None)
@given(h=hs, z=st.floats(0.0, 3.0))
def test_bump_matches_eq_4(h, z):
    assert float(bump(z, h)) == pytest.approx(_bump_eq4(z, h), abs=1e-12)


@settings(max_examples=40, deadline=None)
@given(h=hs)
def test_bump_one_below_h_zero_from_one(h):
    z = np.linspace(0.0, h, 50, endpoint=False)
    np.testing.assert_array_equal(bump(z, h), 1.0)
    np.testing.assert_array_equal(bump(np.array([1.0, 1.0 + 1e-9, 2.0, 1e6]), h), 0.0)


@settings(max_examples=40, deadline=None)
@given(h=hs)
def test_bump_continuous_at_h_and_one(h):
    eps = 1e-7
    assert float(bump(h - eps, h)) == 1.0
    assert float(bump(h + eps, h)) == pytest.approx(1.0, abs=1e-6)
    assert float(bump(1 - eps, h)) == pytest.approx(0.0, abs=1e-6)
    assert float(bump(1.0, h)) == 0.0


@settings(max_examples=40, deadline=None)
@given(h=hs)
def test_bump_monotone_non_increasing_on_unit_interval(h):
    z = np.linspace(0.0, 1.0, 2001)
    b = bump(z, h)
    assert (np.diff(b) <= 1e-15).all()
    assert ((b >= 0) & (b <= 1)).all()


# ----------------------------------------------------------------------------- eqs. 11-12


@settings(max_examples=40, deadline=None)
@given(d=st.floats(0.5, 20.0), h=hs, k=st.floats(1.0, 10.0))
def test_phi_zero_at_and_beyond_d(d, h, k):
    assert float(phi(d * k, d, h)) == 0.0


@settings(max_examples=40, deadline=None)
@given(d=st.floats(0.5, 20.0), h=hs, frac=st.floats(0.0, 0.999))
def test_phi_negative_below_d_and_matches_eq_11(d, h, frac):
    z = frac * d
    got = float(phi(z, d, h))
    assert got < 0
    s1 = (z - d) / math.sqrt(1 + (z - d) ** 2)
    assert got == pytest.approx(_bump_eq4(z / d, h) * (s1 - 1), rel=1e-12, abs=1e-15)


def test_phi_vectorised():
    z = np.array([0.0, 3.0, 6.0, 9.0])
    got = phi(z, 6.0, 0.9)
    assert got.shape == (4,)
    assert got[0] < 0 and got[1] < 0 and got[2] == 0 and got[3] == 0


# ----------------------------------------------------------------------------- eq. 3

vec = st.tuples(st.floats(-100, 100), st.floats(-100, 100))


@settings(max_examples=40, deadline=None)
@given(z=vec, eps=st.floats(0.01, 0.99))
def test_sigma_norm_matches_eq_3(z, eps):
    zz = np.array(z)
    expected = (math.sqrt(1 + eps * (z[0] ** 2 + z[1] ** 2)) - 1) / eps
    assert float(sigma_norm(zz, eps)) == pytest.approx(expected, rel=1e-12, abs=1e-12)
    assert float(sigma_norm(zz, eps)) == pytest.approx(
        sigma_norm_scalar(math.hypot(*z), eps), rel=1e-12, abs=1e-12
    )


def test_sigma_norm_over_rows():
    z = np.array([[3.0, 4.0], [0.0, 0.0], [-6.0, 8.0]])
    got = sigma_norm(z, 0.08)
    assert got.shape == (3,)
    assert got[1] == 0.0
    assert got[0] == pytest.approx(sigma_norm_scalar(5.0, 0.08))
    assert got[2] == pytest.approx(sigma_norm_scalar(10.0, 0.08))
    assert 0 < got[0] < got[2]  # increasing in ||z||
    assert got[2] == pytest.approx(25.0)  # (sqrt(1 + 0.08 * 100) - 1) / 0.08


def test_sigma_1():
    np.testing.assert_allclose(
        sigma_1(np.array([0.0, 1.0, -3.0])), [0, 1 / math.sqrt(2), -3 / math.sqrt(10)]
    )


# ----------------------------------------------------------------------------- gains


def test_gains_default_c2_is_two_sqrt_c1():
    g = Gains.from_config(ControlConfig())
    assert g.c2_alpha == pytest.approx(2 * math.sqrt(60.0))
    assert g.c2_beta == pytest.approx(2 * math.sqrt(60.0))
    assert g.c2_gamma == pytest.approx(2 * math.sqrt(30.0))
    assert (g.c1_alpha, g.c1_beta, g.c1_gamma, g.u_max) == (60.0, 60.0, 30.0, 8.0)
    assert (g.eps, g.h_alpha, g.h_beta) == (0.08, 0.2, 0.9)
    assert g.d_alpha == pytest.approx(sigma_norm_scalar(12.0, 0.08))
    assert g.d_beta == pytest.approx(sigma_norm_scalar(6.0, 0.08))
    assert g.r_alpha == pytest.approx(sigma_norm_scalar(12.0, 0.08))


def test_gains_honour_explicit_c2_and_follow_c1():
    g = Gains.from_config(ControlConfig(c1_alpha=25.0, c2_alpha=1.5, c2_gamma=0.5))
    assert g.c2_alpha == 1.5
    assert g.c2_beta == pytest.approx(2 * math.sqrt(60.0))
    assert g.c2_gamma == 0.5
    g = Gains.from_config(ControlConfig(c1_beta=16.0, adjacency_range=20.0))
    assert g.c2_beta == pytest.approx(8.0)
    assert g.r_alpha == pytest.approx(sigma_norm_scalar(20.0, 0.08))


# ----------------------------------------------------------------------------- eq. 9

ALL_PAIRS_2 = (np.array([0, 1]), np.array([1, 0]))


def _two(dist: float, angle: float, v0=(0.0, 0.0), v1=(0.0, 0.0), origin=(3.0, -2.0)):
    o = np.array(origin)
    e = np.array([math.cos(angle), math.sin(angle)])
    p = np.array([o, o + dist * e])
    v = np.array([v0, v1], dtype=float)
    return p, v, e


angles = st.floats(-math.pi, math.pi)
vels = st.tuples(st.floats(-10, 10), st.floats(-10, 10))


@settings(max_examples=40, deadline=None)
@given(dist=st.floats(0.1, 11.9), angle=angles, v=vels)
def test_u_alpha_repels_along_the_line_equal_and_opposite(dist, angle, v):
    p, vv, e = _two(dist, angle, v, v)
    u = u_alpha(p, vv, *ALL_PAIRS_2, G)
    assert u.shape == (2, 2)
    np.testing.assert_allclose(u[0], -u[1], atol=1e-9)
    # along the line joining them, agent 0 pushed away from agent 1
    assert abs(u[0, 0] * e[1] - u[0, 1] * e[0]) <= 1e-9 * max(1.0, np.abs(u).max())
    assert u[0] @ e < 0 and u[1] @ e > 0
    # magnitude: c1 |phi| |n_ij| of eq. 9
    zs = sigma_norm_scalar(dist, G.eps)
    n = dist / math.sqrt(1 + G.eps * dist**2)
    assert np.linalg.norm(u[0]) == pytest.approx(
        -G.c1_alpha * float(phi(zs, G.d_alpha, G.h_alpha)) * n
    )


@settings(max_examples=40, deadline=None)
@given(dist=st.floats(0.1, 30.0), angle=angles, v0=vels, v1=vels)
def test_u_alpha_pair_forces_sum_to_zero_for_any_velocities(dist, angle, v0, v1):
    p, v, _ = _two(dist, angle, v0, v1)
    u = u_alpha(p, v, *ALL_PAIRS_2, G)
    np.testing.assert_allclose(u[0] + u[1], 0.0, atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(dist=st.floats(12.0 + 1e-6, 100.0), angle=angles, v=vels)
def test_u_alpha_zero_beyond_d_a_with_equal_velocities(dist, angle, v):
    p, vv, _ = _two(dist, angle, v, v)
    np.testing.assert_array_equal(u_alpha(p, vv, *ALL_PAIRS_2, G), 0.0)


@settings(max_examples=40, deadline=None)
@given(dist=st.floats(12.0 + 1e-6, 100.0), angle=angles, v0=vels, v1=vels)
def test_u_alpha_zero_beyond_adjacency_range_for_any_velocities(dist, angle, v0, v1):
    p, v, _ = _two(dist, angle, v0, v1)
    np.testing.assert_array_equal(u_alpha(p, v, *ALL_PAIRS_2, G), 0.0)


def test_u_alpha_velocity_consensus_inside_range():
    p, v, _ = _two(3.0, 0.3, (1.0, 0.0), (-1.0, 0.0))
    u_same = u_alpha(p, np.zeros_like(v), *ALL_PAIRS_2, G)
    u = u_alpha(p, v, *ALL_PAIRS_2, G)
    a = float(bump(sigma_norm_scalar(3.0, G.eps) / G.r_alpha, G.h_alpha))
    np.testing.assert_allclose(u - u_same, G.c2_alpha * a * np.array([[-2.0, 0.0], [2.0, 0.0]]))


def test_u_alpha_uses_only_the_given_pairs():
    p = np.array([[0.0, 0.0], [5.0, 0.0], [0.0, 4.0], [1.0, 1.0]])
    v = np.array([[0.0, 0.0], [1.0, 2.0], [0.0, -1.0], [3.0, 3.0]])
    # agent 0 measures agent 1 only; nobody else measures anybody
    u = u_alpha(p, v, np.array([0]), np.array([1]), G)
    np.testing.assert_array_equal(u[1:], 0.0)
    alone = u_alpha(p[:2], v[:2], *ALL_PAIRS_2, G)
    np.testing.assert_allclose(u[0], alone[0])
    # sums over the pairs of each agent
    both = u_alpha(p, v, np.array([0, 0]), np.array([1, 2]), G)
    only2 = u_alpha(p, v, np.array([0]), np.array([2]), G)
    np.testing.assert_allclose(both[0], u[0] + only2[0])
    np.testing.assert_array_equal(both[1:], 0.0)


def test_u_alpha_no_pairs_is_zero():
    p = np.array([[0.0, 0.0], [1.0, 0.0]])
    empty = np.array([], dtype=np.intp)
    np.testing.assert_array_equal(u_alpha(p, np.ones_like(p), empty, empty, G), 0.0)


# ----------------------------------------------------------------------------- eq. 10


@settings(max_examples=40, deadline=None)
@given(dist=st.floats(0.05, 5.99), angle=angles, v=vels)
def test_u_beta_pushes_away_from_a_close_obstacle_point(dist, angle, v):
    p = np.array([[1.0, 2.0]])
    e = np.array([math.cos(angle), math.sin(angle)])
    phat = p + dist * e
    vv = np.array([v])
    u = u_beta(p, vv, np.array([0]), phat, vv.copy(), G)
    assert u[0] @ e < 0
    assert abs(u[0, 0] * e[1] - u[0, 1] * e[0]) <= 1e-9 * max(1.0, np.abs(u).max())
    zs = sigma_norm_scalar(dist, G.eps)
    n = dist / math.sqrt(1 + G.eps * dist**2)
    assert np.linalg.norm(u[0]) == pytest.approx(
        -G.c1_beta * float(phi(zs, G.d_beta, G.h_beta)) * n
    )


@settings(max_examples=40, deadline=None)
@given(dist=st.floats(6.0 + 1e-6, 50.0), angle=angles, v=vels)
def test_u_beta_zero_beyond_d_o_when_vhat_equals_v(dist, angle, v):
    p = np.array([[1.0, 2.0]])
    phat = p + dist * np.array([math.cos(angle), math.sin(angle)])
    vv = np.array([v])
    np.testing.assert_array_equal(u_beta(p, vv, np.array([0]), phat, vv.copy(), G), 0.0)


def test_u_beta_sums_points_per_agent_and_leaves_others_zero():
    p = np.array([[0.0, 0.0], [20.0, 0.0], [40.0, 0.0]])
    v = np.zeros_like(p)
    i = np.array([0, 0])
    phat = np.array([[2.0, 0.0], [-2.0, 0.0]])  # symmetric points: forces cancel
    u = u_beta(p, v, i, phat, np.zeros((2, 2)), G)
    np.testing.assert_allclose(u, 0.0, atol=1e-12)
    u = u_beta(p, v, np.array([1]), np.array([[22.0, 0.0]]), np.zeros((1, 2)), G)
    assert u[1, 0] < 0 and u[1, 1] == 0
    np.testing.assert_array_equal(u[[0, 2]], 0.0)


def test_u_beta_damps_velocity_difference_near_an_obstacle():
    p = np.array([[0.0, 0.0]])
    phat = np.array([[0.0, -3.0]])
    v = np.array([[1.0, -2.0]])
    vhat = np.array([[1.0, 0.0]])  # tangent part only
    u_still = u_beta(p, v, np.array([0]), phat, v.copy(), G)
    u = u_beta(p, v, np.array([0]), phat, vhat, G)
    b = float(bump(sigma_norm_scalar(3.0, G.eps) / G.d_beta, G.h_beta))
    assert b > 0
    np.testing.assert_allclose(u - u_still, G.c2_beta * b * (vhat - v))


# ----------------------------------------------------------------------------- v_hat


@settings(max_examples=40, deadline=None)
@given(v=vels, angle=angles, mu=st.floats(0.0, 2.0))
def test_tangential_velocity_removes_the_normal_component(v, angle, mu):
    a = np.array([[math.cos(angle), math.sin(angle)]])
    vv = np.array([v])
    got = tangential_velocity(vv, a, np.array([mu]))
    assert abs(float(got[0] @ a[0])) <= 1e-9
    t = np.array([-a[0, 1], a[0, 0]])  # tangent
    np.testing.assert_allclose(got[0], mu * (vv[0] @ t) * t, atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(s=st.floats(-10, 10), angle=angles)
def test_tangential_velocity_keeps_tangent_part_for_mu_1(s, angle):
    a = np.array([[math.cos(angle), math.sin(angle)]])
    t = np.array([[-a[0, 1], a[0, 0]]])
    np.testing.assert_allclose(tangential_velocity(s * t, a, np.ones(1)), s * t, atol=1e-12)
    np.testing.assert_allclose(tangential_velocity(s * a, a, np.ones(1)), 0.0, atol=1e-12)


def test_tangential_velocity_rows_are_independent():
    v = np.array([[1.0, 1.0], [2.0, -3.0]])
    a = np.array([[1.0, 0.0], [0.0, 1.0]])
    np.testing.assert_allclose(tangential_velocity(v, a, np.array([1.0, 0.5])), [[0, 1], [1, 0]])


# ----------------------------------------------------------------------------- eq. 13


@settings(max_examples=40, deadline=None)
@given(
    p=st.lists(vec, min_size=1, max_size=5),
    data=st.data(),
)
def test_u_gamma_bounded_and_exact_below_the_bound(p, data):
    n = len(p)
    pp = np.array(p)
    v = np.array(data.draw(st.lists(vec, min_size=n, max_size=n)))
    t = np.array(data.draw(st.lists(vec, min_size=n, max_size=n)))
    u = u_gamma(pp, v, t, G)
    raw = -G.c1_gamma * (pp - t) - G.c2_gamma * v
    norm = np.linalg.norm(u, axis=1)
    raw_norm = np.linalg.norm(raw, axis=1)
    assert (norm <= G.u_max * (1 + 1e-12)).all()
    for k in range(n):
        if raw_norm[k] <= G.u_max:
            np.testing.assert_array_equal(u[k], raw[k])
        else:
            assert norm[k] == pytest.approx(G.u_max)
            np.testing.assert_allclose(u[k], raw[k] * (G.u_max / raw_norm[k]))


@settings(max_examples=40, deadline=None)
@given(p=vec, t=vec)
def test_u_gamma_points_toward_the_target_from_rest(p, t):
    pp, tt = np.array([p]), np.array([t])
    u = u_gamma(pp, np.zeros_like(pp), tt, G)
    d = tt[0] - pp[0]
    if np.linalg.norm(d) > 1e-9:
        assert u[0] @ d > 0
        assert abs(u[0, 0] * d[1] - u[0, 1] * d[0]) <= 1e-9 * np.linalg.norm(d) * G.u_max
    else:
        assert np.linalg.norm(u[0]) <= G.c1_gamma * 1e-9 + 1e-300


def test_u_gamma_small_error_is_eq_13():
    p = np.array([[0.0, 0.0]])
    t = np.array([[0.1, -0.05]])
    v = np.array([[0.02, 0.01]])
    expected = -30.0 * (p - t) - 2 * math.sqrt(30.0) * v
    np.testing.assert_allclose(u_gamma(p, v, t, G), expected, rtol=1e-15)


def test_bounded_leaves_zero_and_short_rows():
    u = np.array([[0.0, 0.0], [3.0, 4.0], [30.0, 40.0]])
    got = bounded(u, 8.0)
    np.testing.assert_array_equal(got[:2], u[:2])
    np.testing.assert_allclose(got[2], [4.8, 6.4])
