"""Stick-slip joint friction with an explicit stick state (Karnopp-style, exact in a fixed step).

A joint is either *stuck* (velocity exactly zero, friction whatever holds it, up to the static
level F_s) or *slipping* (Stribeck friction F_c + (F_s - F_c)·exp(-(v/v_s)²) plus viscous b·v,
opposing the motion). Each step the accelerations of the slipping joints are solved from the
coupled equations M·q̈ = τ + τ_f with q̈ = 0 for the stuck joints; a stuck joint whose holding torque
would exceed F_s breaks away. A slipping joint sticks when its velocity crosses zero within a step.

Why this and not a smooth or bristle model: a continuous friction law (tanh, LuGre) either creeps
under any load or needs a bristle stiffness whose time constant is far below the integrator step;
the stick state holds the joint exactly still below breakaway at any step size, and the drop from
static to Coulomb friction after breakaway gives the stick-slip and hunting of thesis §4.2.3.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)  # type: ignore[misc]
def slip_friction(
    velocity: float, f_static: float, f_coulomb: float, viscous: float, v_stribeck: float
) -> float:
    """Friction force/torque on a slipping joint (opposes ``velocity``)."""
    ratio = velocity / v_stribeck
    level = f_coulomb + (f_static - f_coulomb) * math.exp(-ratio * ratio)
    return -math.copysign(level, velocity) - viscous * velocity


@njit(cache=True)  # type: ignore[misc]
def _solve_free(M: np.ndarray, rhs: np.ndarray, stuck: np.ndarray, accel: np.ndarray, a: np.ndarray) -> None:
    """accel[free] = M[free, free]⁻¹ rhs[free], accel[stuck] = 0 (Gaussian elimination, n <= 3).

    ``a`` is 4×4 scratch (the reduced matrix and, in column 3, the right-hand side).
    """
    idx0, idx1, idx2 = 0, 0, 0
    n = 0
    for i in range(3):
        accel[i] = 0.0
        if stuck[i] == 0.0:
            if n == 0:
                idx0 = i
            elif n == 1:
                idx1 = i
            else:
                idx2 = i
            n += 1
    if n == 0:
        return
    idx = (idx0, idx1, idx2)
    b = a[3]
    for r in range(n):
        b[r] = rhs[idx[r]]
        for c in range(n):
            a[r, c] = M[idx[r], idx[c]]
    for k in range(n):  # M is symmetric positive definite: no pivoting needed
        for r in range(k + 1, n):
            factor = a[r, k] / a[k, k]
            for c in range(k, n):
                a[r, c] -= factor * a[k, c]
            b[r] -= factor * b[k]
    for r in range(n - 1, -1, -1):
        s = b[r]
        for c in range(r + 1, n):
            s -= a[r, c] * b[c]
        b[r] = s / a[r, r]
    for r in range(n):
        accel[idx[r]] = b[r]


@njit(cache=True)  # type: ignore[misc]
def joint_accelerations_with_friction(
    M: np.ndarray,
    tau: np.ndarray,
    qd: np.ndarray,
    stuck: np.ndarray,
    direction: np.ndarray,
    f_static: np.ndarray,
    f_coulomb: np.ndarray,
    viscous: np.ndarray,
    v_stribeck: np.ndarray,
    accel: np.ndarray,
    friction: np.ndarray,
    scratch: np.ndarray,
) -> None:
    """Accelerations of M·q̈ = tau + friction with the stick states (updated in place on breakaway).

    ``tau`` holds every other generalised force (actuator, gravity, velocity terms, contact).
    ``direction`` is the sign of motion a joint broke away in (used while its velocity is still 0).
    On return ``friction`` holds the friction force/torque of every joint. ``scratch`` is a 5×4
    work array (no allocation per step).
    """
    rhs = scratch[4, 0:3]
    for _ in range(4):
        for i in range(3):
            if stuck[i] != 0.0:
                friction[i] = 0.0
            elif qd[i] != 0.0:
                friction[i] = slip_friction(qd[i], f_static[i], f_coulomb[i], viscous[i], v_stribeck[i])
            else:
                friction[i] = -direction[i] * f_static[i]
            rhs[i] = tau[i] + friction[i]
        _solve_free(M, rhs, stuck, accel, scratch)
        worst = -1
        worst_ratio = 1.0
        for i in range(3):
            if stuck[i] != 0.0:
                hold = -tau[i]
                for j in range(3):
                    hold += M[i, j] * accel[j]
                friction[i] = hold
                ratio = abs(hold) / f_static[i] if f_static[i] > 0.0 else math.inf
                if hold != 0.0 and ratio > worst_ratio:
                    worst_ratio = ratio
                    worst = i
        if worst < 0:
            return
        stuck[worst] = 0.0
        direction[worst] = -math.copysign(1.0, friction[worst])
