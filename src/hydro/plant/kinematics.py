"""Kinematics of the Unimate MK-II 2000's first three joints (thesis ch. 3.2, eqs. 3.1–3.10).

Joint vector ``q = [θ1, θ2, d3]``: waist angle (rad), shoulder angle (rad), extension (m). The base frame
{X0 Y0 Z0} is that of the DH table 3.1: z0 points up along the waist axis and the shoulder centre (the
origin of frame 1) is the base origin. ``a2`` (m) is the shoulder offset of the DH table (a_2 = −a2); the
DH table's d_2 = 0 is assumed here (the link-2 offset ``d2`` of the Appendix only enters the dynamics,
see :mod:`hydro.plant.dynamics`).

All per-step functions are numba-compiled (``cache=True``) and take float64 arrays; the ``*_into``
variants write into a preallocated array so that a jitted integrator does not allocate.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba
import numpy as np
from numpy.typing import NDArray

__all__ = [
    "AXIS_TOLERANCE",
    "forward_kinematics",
    "forward_kinematics_and_jacobian_into",
    "forward_kinematics_into",
    "inverse_kinematics",
    "inverse_kinematics_nb",
    "inverse_kinematics_scalars",
    "jacobian",
    "jacobian_into",
]

FloatArray = NDArray[np.float64]
_F = TypeVar("_F", bound=Callable[..., Any])

#: Distance (m) from the waist axis below which θ1 is taken as undefined by :func:`inverse_kinematics`.
#: It is 10⁻⁵ of joint 3's encoder resolution (0.105 mm), so treating such a point as on the axis moves
#: it by an amount no measurement of this robot can see.
AXIS_TOLERANCE = 1e-9


def njit_cached(function: _F) -> _F:
    """Compile ``function`` with ``numba.njit(cache=True)``, keeping its signature for the type checker.

    ``error_model="numpy"`` lets a float division by zero give inf/NaN instead of raising (numba's
    default checks every division, which costs more than the 3×3 solve itself); ``inline="always"``
    inlines the body into jitted callers, which removes the call's array reference counting — together
    they make one dynamics evaluation about 2–3× cheaper from a jitted integrator.
    """
    return cast(_F, numba.njit(cache=True, error_model="numpy", inline="always")(function))


@njit_cached
def forward_kinematics_into(q: FloatArray, a2: float, out: FloatArray) -> None:
    """Tool position (3.8) written into ``out`` (shape (3,)); see :func:`forward_kinematics`."""
    s1, c1 = np.sin(q[0]), np.cos(q[0])
    s2, c2 = np.sin(q[1]), np.cos(q[1])
    rho = a2 * s2 + q[2] * c2  # horizontal distance of the tool from the waist axis
    out[0] = c1 * rho
    out[1] = s1 * rho
    out[2] = a2 * c2 - q[2] * s2


@njit_cached
def forward_kinematics(q: FloatArray, a2: float) -> FloatArray:
    """Tool position in the base frame, (3.8).

    Args:
        q (ndarray, shape (3,)): Joint positions ``[θ1 (rad), θ2 (rad), d3 (m)]``.
        a2 (float): Shoulder offset a2 (m), DH table 3.1.

    Returns:
        ndarray, shape (3,): ``[x, y, z]`` (m): ``x = cos θ1 (a2 sin θ2 + d3 cos θ2)``, ``y = sin θ1 (…)``,
        ``z = a2 cos θ2 − d3 sin θ2``.
    """
    out = np.empty(3)
    forward_kinematics_into(q, a2, out)
    return out


@njit_cached
def forward_kinematics_rows(q: FloatArray, a2: float) -> FloatArray:
    """:func:`forward_kinematics` of every row of ``q`` (n, 3) → (n, 3), in one compiled call."""
    out = np.empty((q.shape[0], 3))
    for k in range(q.shape[0]):
        forward_kinematics_into(q[k], a2, out[k])
    return out


@njit_cached
def jacobian_into(q: FloatArray, a2: float, out: FloatArray) -> None:
    """Jacobian (3.10) written into ``out`` (shape (3, 3)); see :func:`jacobian`."""
    s1, c1 = np.sin(q[0]), np.cos(q[0])
    s2, c2 = np.sin(q[1]), np.cos(q[1])
    rho = a2 * s2 + q[2] * c2
    z = a2 * c2 - q[2] * s2
    out[0, 0] = -s1 * rho
    out[1, 0] = c1 * rho
    out[2, 0] = 0.0
    out[0, 1] = c1 * z
    out[1, 1] = s1 * z
    out[2, 1] = -rho
    out[0, 2] = c1 * c2
    out[1, 2] = s1 * c2
    out[2, 2] = -s2


@njit_cached
def jacobian(q: FloatArray, a2: float) -> FloatArray:
    """Geometric Jacobian of the tool position, (3.10): ``ṗ = J q̇`` and ``τ = Jᵀ F``.

    Args:
        q (ndarray, shape (3,)): Joint positions ``[θ1, θ2, d3]``.
        a2 (float): Shoulder offset a2 (m).

    Returns:
        ndarray, shape (3, 3): Columns ``k0 × r_0e``, ``k1 × r_1e`` and ``k2`` of (3.10).
        ``det J = −d3 (a2 sin θ2 + d3 cos θ2)``: singular at d3 = 0 and with the tool on the waist axis.
    """
    out = np.empty((3, 3))
    jacobian_into(q, a2, out)
    return out


@njit_cached
def forward_kinematics_and_jacobian_into(
    q: FloatArray, a2: float, p_out: FloatArray, j_out: FloatArray
) -> tuple[float, float]:
    """Write the tool position and the Jacobian in one pass; return ``(sin θ2, cos θ2)``.

    Tool position (3.8) into ``p_out`` and Jacobian (3.10) into ``j_out``, sharing one set of sines;
    the returned ``(sin θ2, cos θ2)`` are for the dynamics of the same step.

    For an integrator that needs both at every step (contact penetration and ``Jᵀ F``).
    """
    s1, c1 = np.sin(q[0]), np.cos(q[0])
    s2, c2 = np.sin(q[1]), np.cos(q[1])
    rho = a2 * s2 + q[2] * c2
    z = a2 * c2 - q[2] * s2
    p_out[0] = c1 * rho
    p_out[1] = s1 * rho
    p_out[2] = z
    j_out[0, 0] = -s1 * rho
    j_out[1, 0] = c1 * rho
    j_out[2, 0] = 0.0
    j_out[0, 1] = c1 * z
    j_out[1, 1] = s1 * z
    j_out[2, 1] = -rho
    j_out[0, 2] = c1 * c2
    j_out[1, 2] = s1 * c2
    j_out[2, 2] = -s2
    return s2, c2


@njit_cached
def inverse_kinematics(p: FloatArray, a2: float, theta1_axis: float = 0.0) -> tuple[FloatArray, bool]:
    """Joint positions that put the tool at ``p``, (3.9), with the workspace boundary reported.

    The solution is the one of (3.9): θ1 = atan2(y, x) (tool in front of the waist axis, ρ ≥ 0) and the
    positive root d3 = √(x² + y² + z² − a2²); θ2 = atan2(a2 ρ − d3 z, d3 ρ + a2 z) with ρ = √(x² + y²).
    Joint limits are not applied here (they are plant parameters).

    Args:
        p (ndarray, shape (3,)): Tool position ``[x, y, z]`` (m) in the base frame.
        a2 (float): Shoulder offset a2 (m), ≥ 0.
        theta1_axis (float, optional): Waist angle (rad) returned when p is on the waist axis, where θ1 is
            undefined (e.g. the previous value); the neutral 0 by default.

    Returns:
        tuple[ndarray, bool]: ``(q, reachable)``.

        ``q`` (ndarray, shape (3,)): ``[θ1, θ2, d3]``, always finite. When p is unreachable
        (``x² + y² + z² < a2²``) it is the joint vector of the nearest reachable point, ``a2·p/|p|`` at
        d3 = 0 (``[0, 0, 0]`` for p = 0).

        ``reachable`` (bool): False when p is inside the sphere of radius a2 or within
        :data:`AXIS_TOLERANCE` of the waist axis (θ1 undefined, ``theta1_axis`` used); True otherwise.
    """
    theta1, theta2, d3, reachable = inverse_kinematics_scalars(p, a2, theta1_axis)
    q = np.empty(3)
    q[0] = theta1
    q[1] = theta2
    q[2] = d3
    return q, reachable


@njit_cached
def inverse_kinematics_scalars(
    p: FloatArray, a2: float, theta1_axis: float = 0.0
) -> tuple[float, float, float, bool]:
    """:func:`inverse_kinematics` as scalars ``(θ1, θ2, d3, reachable)``, allocating nothing."""
    x, y, z = p[0], p[1], p[2]
    rho = np.hypot(x, y)
    r = np.hypot(rho, z)
    reachable = True
    if rho <= AXIS_TOLERANCE:
        theta1 = theta1_axis
        rho = 0.0
        reachable = False
    else:
        theta1 = np.arctan2(y, x)
    # (r − a2)(r + a2) rather than r² − a2²: one rounding less where the tool is near the sphere r = a2.
    d3_squared = (r - a2) * (r + a2)
    if d3_squared < 0.0:
        d3 = 0.0
        reachable = False
    else:
        d3 = np.sqrt(d3_squared)
    theta2 = np.arctan2(a2 * rho - d3 * z, d3 * rho + a2 * z)  # atan2(0, 0) = 0: the neutral pose at p = 0
    return theta1, theta2, d3, reachable


#: The jitted inverse kinematics under the contract's second name (:func:`inverse_kinematics` is jitted).
inverse_kinematics_nb = inverse_kinematics
