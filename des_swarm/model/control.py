"""Potential-field control laws, paper eqs. (3)-(5) and (9)-(13).

Each law is a pure function of the agents' states and what each of them
measured (neighbours, closest obstacle points), vectorised over agents and
measurements: row i uses only agent i's own measurements.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..config import ControlConfig


def sigma_norm(z: np.ndarray, eps: float) -> np.ndarray:
    """Sigma-norm of vectors ``z`` (shape (..., 2)), eq. (3)."""
    return (np.sqrt(1.0 + eps * (z * z).sum(axis=-1)) - 1.0) / eps


def sigma_norm_scalar(z: float, eps: float) -> float:
    """Sigma-norm of a distance, eq. (3): used for d_alpha, d_beta and r_alpha."""
    return (math.sqrt(1.0 + eps * z * z) - 1.0) / eps


def sigma_1(z: np.ndarray) -> np.ndarray:
    """``sigma_1(z) = z / sqrt(1 + z^2)`` (Olfati-Saber 2006)."""
    return z / np.sqrt(1.0 + z * z)


def bump(z: np.ndarray, h: float) -> np.ndarray:
    """Bump function rho_h, eq. (4)."""
    # Clipping the cosine's argument to [0, pi] gives 1 below h and 0 from 1 on
    # (minimum/maximum: np.clip costs more per call on the small arrays here).
    s = np.minimum(np.maximum((np.asarray(z) - h) / (1.0 - h), 0.0), 1.0)
    return 0.5 * (1.0 + np.cos(np.pi * s))


def phi(z: np.ndarray, d: float, h: float) -> np.ndarray:
    """Repulsive action, eqs. (11)-(12): ``rho_h(z/d) (sigma_1(z - d) - 1)``, zero for z >= d."""
    return bump(z / d, h) * (sigma_1(z - d) - 1.0)


@dataclass(frozen=True)
class Gains:
    """Constants of eqs. (9)-(13), with the distances already in sigma-norm units."""

    eps: float
    h_alpha: float
    h_beta: float
    d_alpha: float  # ||d_a||_sigma
    d_beta: float  # ||d_o||_sigma
    r_alpha: float  # ||r||_sigma, r = adjacency_range
    c1_alpha: float
    c2_alpha: float
    c1_beta: float
    c2_beta: float
    c1_gamma: float
    c2_gamma: float
    u_max: float

    @classmethod
    def from_config(cls, c: ControlConfig) -> Gains:
        """Table 1 values; ``c_2 = 2 sqrt(c_1)`` where the config leaves c_2 unset."""
        return cls(
            eps=c.epsilon,
            h_alpha=c.h_alpha,
            h_beta=c.h_beta,
            d_alpha=sigma_norm_scalar(c.d_a, c.epsilon),
            d_beta=sigma_norm_scalar(c.d_o, c.epsilon),
            r_alpha=sigma_norm_scalar(c.adjacency_range, c.epsilon),
            c1_alpha=c.c1_alpha,
            c2_alpha=c.c2_alpha if c.c2_alpha is not None else 2 * math.sqrt(c.c1_alpha),
            c1_beta=c.c1_beta,
            c2_beta=c.c2_beta if c.c2_beta is not None else 2 * math.sqrt(c.c1_beta),
            c1_gamma=c.c1_gamma,
            c2_gamma=c.c2_gamma if c.c2_gamma is not None else 2 * math.sqrt(c.c1_gamma),
            u_max=c.u_max,
        )


def _per_agent(n: int, i: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Sum the terms ``f`` (shape (m, 2)) of each agent ``i`` (shape (m,)) into an (n, 2) array."""
    return np.column_stack(
        [np.bincount(i, f[:, 0], minlength=n), np.bincount(i, f[:, 1], minlength=n)]
    )


def u_alpha(p: np.ndarray, v: np.ndarray, i: np.ndarray, j: np.ndarray, g: Gains) -> np.ndarray:
    """Inter-agent collision avoidance, eq. (9) with phi_alpha of eq. (11), for every agent.

    The velocity term is weighted by ``a_ij`` of eq. (5). The paper leaves the
    radius ``r`` of eq. (5) open; we use ``control.adjacency_range`` (default
    d_a), so agents damp their relative velocity only where they repel and
    anti-flocking is not turned into flocking.

    Args:
        p: Positions of all agents, shape (n, 2).
        v: Their velocities, shape (n, 2).
        i: First members of the pairs of the sets N_i^alpha, shape (m,).
        j: Second members: agent ``i[m]`` measures agent ``j[m]``.
        g: Gains.

    Returns:
        ``u_i^alpha`` for every agent, shape (n, 2).
    """
    if len(i) == 0:
        return np.zeros_like(p)
    z = p[j] - p[i]
    zs = sigma_norm(z, g.eps)
    n_ij = z / (1.0 + g.eps * zs)[:, None]  # sigma_eps(p_j - p_i) = z / sqrt(1 + eps ||z||^2)
    f = (g.c1_alpha * phi(zs, g.d_alpha, g.h_alpha))[:, None] * n_ij + (
        g.c2_alpha * bump(zs / g.r_alpha, g.h_alpha)
    )[:, None] * (v[j] - v[i])
    return _per_agent(len(p), i, f)


def u_beta(
    p: np.ndarray, v: np.ndarray, i: np.ndarray, phat: np.ndarray, vhat: np.ndarray, g: Gains
) -> np.ndarray:
    """Obstacle avoidance, eq. (10) with phi_beta of eq. (12) and weights b_{i,k}, for every agent.

    Args:
        p: Positions, shape (n, 2).
        v: Velocities, shape (n, 2).
        i: Agent of each detected obstacle point (the sets N_i^beta, eq. 8), shape (m,).
        phat: The detected closest points, shape (m, 2).
        vhat: The velocity projected onto the obstacle's tangent there, shape (m, 2).
        g: Gains.

    Returns:
        ``u_i^beta`` for every agent, shape (n, 2).
    """
    if len(i) == 0:
        return np.zeros_like(p)
    z = phat - p[i]
    zs = sigma_norm(z, g.eps)
    n_ik = z / (1.0 + g.eps * zs)[:, None]
    f = (g.c1_beta * phi(zs, g.d_beta, g.h_beta))[:, None] * n_ik + (
        g.c2_beta * bump(zs / g.d_beta, g.h_beta)
    )[:, None] * (vhat - v[i])
    return _per_agent(len(p), i, f)


def bounded(u: np.ndarray, u_max: float) -> np.ndarray:
    """Scale each row of ``u`` (shape (n, 2)) down to norm ``u_max`` if it is longer (Sec. 5)."""
    norm = np.hypot(u[:, 0], u[:, 1])
    return u * np.minimum(1.0, u_max / np.maximum(norm, 1e-300))[:, None]


def u_gamma(p: np.ndarray, v: np.ndarray, target: np.ndarray, g: Gains) -> np.ndarray:
    """Target tracking, eq. (13), bounded by ``|u_max|``; all arrays of shape (n, 2)."""
    return bounded(-g.c1_gamma * (p - target) - g.c2_gamma * v, g.u_max)


def u_gamma_tangential(
    p: np.ndarray, v: np.ndarray, p_tt: np.ndarray, c_n: float, g: Gains
) -> np.ndarray:
    """Navigation towards temporary targets, eq. (21): a pull of constant strength c_n.

    ``-c_1 c_n (p - p_tt) / ||p - p_tt|| - c_2 v``, bounded by ``|u_max|`` as eq. (13).
    """
    d = p - p_tt
    norm = np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-12)[:, None]
    return bounded(-g.c1_gamma * c_n * d / norm - g.c2_gamma * v, g.u_max)


def tangential_velocity(v: np.ndarray, normal: np.ndarray, mu: np.ndarray) -> np.ndarray:
    """``v_hat = mu (I - a a^T) v``: velocities projected on obstacle tangents (docs/design.md).

    Args:
        v: Velocity of the agent of each obstacle point, shape (m, 2).
        normal: Unit normal ``a`` at each point, shape (m, 2).
        mu: Scale (``R / ||p - y||`` for circles, else 1), shape (m,).
    """
    along = normal[:, 0] * v[:, 0] + normal[:, 1] * v[:, 1]
    return mu[:, None] * (v - along[:, None] * normal)


def control_input(
    p: np.ndarray,
    v: np.ndarray,
    ref: np.ndarray,
    dist2: np.ndarray,
    contact,
    neighbour_range: float,
    r_s: float,
    g: Gains,
    tangential: np.ndarray | None = None,
    c_n: float = 0.0,
) -> np.ndarray:
    """``u_i = u_alpha + u_beta + u_gamma`` of eq. (6) for every agent, in one array pass.

    Agent i's row uses only what agent i measures: neighbours within
    ``neighbour_range`` (``dist2``: squared distances, inf on the diagonal) and
    the obstacle and wall points of ``contact`` (a :class:`des_swarm.model.world.Contact`)
    within r_s. Rows flagged in ``tangential`` track ``ref`` by eq. (21), the
    others by eq. (13).
    """
    i, j = np.nonzero(dist2 < neighbour_range**2)
    a, k = np.nonzero(contact.distance < r_s)
    vhat = tangential_velocity(v[a], contact.normal[a, k], contact.mu[a, k])
    nav = u_gamma(p, v, ref, g)
    if tangential is not None and tangential.any():
        t = tangential
        nav[t] = u_gamma_tangential(p[t], v[t], ref[t], c_n, g)
    return u_alpha(p, v, i, j, g) + u_beta(p, v, a, contact.point[a, k], vhat, g) + nav
