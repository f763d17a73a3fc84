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

from hydro.plant._jit import inline_kernel, kernel


@kernel
def slip_friction(
    velocity: float, f_static: float, f_coulomb: float, viscous: float, v_stribeck: float
) -> float:
    """Friction force/torque on a slipping joint (opposes ``velocity``)."""
    ratio = velocity / v_stribeck
    level = f_coulomb
    if ratio * ratio < 40.0:  # beyond, exp(-ratio²) < 5e-18: below the rounding of the level
        level += (f_static - f_coulomb) * math.exp(-ratio * ratio)
    return -math.copysign(level, velocity) - viscous * velocity


@inline_kernel
def _solve_free(M: np.ndarray, rhs: np.ndarray, stuck: np.ndarray, accel: np.ndarray) -> None:
    """accel[free] = M[free, free]⁻¹ rhs[free], accel[stuck] = 0.

    The stuck joints' rows and columns are replaced by the identity (right-hand side 0), and the
    3×3 system is solved by Cramer's rule on scalars (no allocation, no loops).
    """
    f0, f1, f2 = stuck[0] == 0.0, stuck[1] == 0.0, stuck[2] == 0.0
    m00 = M[0, 0] if f0 else 1.0
    m11 = M[1, 1] if f1 else 1.0
    m22 = M[2, 2] if f2 else 1.0
    m01 = M[0, 1] if (f0 and f1) else 0.0
    m02 = M[0, 2] if (f0 and f2) else 0.0
    m12 = M[1, 2] if (f1 and f2) else 0.0
    b0 = rhs[0] if f0 else 0.0
    b1 = rhs[1] if f1 else 0.0
    b2 = rhs[2] if f2 else 0.0
    c00 = m11 * m22 - m12 * m12
    c01 = m02 * m12 - m01 * m22
    c02 = m01 * m12 - m02 * m11
    det = m00 * c00 + m01 * c01 + m02 * c02
    accel[0] = (c00 * b0 + c01 * b1 + c02 * b2) / det
    accel[1] = (c01 * b0 + (m00 * m22 - m02 * m02) * b1 + (m01 * m02 - m00 * m12) * b2) / det
    accel[2] = (c02 * b0 + (m01 * m02 - m00 * m12) * b1 + (m00 * m11 - m01 * m01) * b2) / det


@inline_kernel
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
    On return ``friction`` holds the friction force/torque of every joint. ``scratch`` is a
    length-3 work array (no allocation per step).
    """
    rhs = scratch
    for i in range(3):
        if stuck[i] != 0.0:
            friction[i] = 0.0
        elif qd[i] != 0.0:
            friction[i] = slip_friction(qd[i], f_static[i], f_coulomb[i], viscous[i], v_stribeck[i])
        else:
            friction[i] = -direction[i] * f_static[i]
        rhs[i] = tau[i] + friction[i]
    for _ in range(3):
        _solve_free(M, rhs, stuck, accel)
        worst = -1
        worst_excess = 0.0
        for i in range(3):
            if stuck[i] != 0.0:
                hold = M[i, 0] * accel[0] + M[i, 1] * accel[1] + M[i, 2] * accel[2] - tau[i]
                friction[i] = hold
                excess = abs(hold) - f_static[i]
                if excess > worst_excess:
                    worst_excess = excess
                    worst = i
        if worst < 0:
            return
        stuck[worst] = 0.0
        direction[worst] = -1.0 if friction[worst] > 0.0 else 1.0
        friction[worst] = -direction[worst] * f_static[worst]
        rhs[worst] = tau[worst] + friction[worst]
    _solve_free(M, rhs, stuck, accel)
