"""The 1-D force-control coordinate of thesis ch. 5 inside the base frame (docs/conventions.md).

The plate is horizontal and the arm pushes down on it, so the constrained coordinate of (5.1) is
x = −z [m], positive downward into the plate, and the contact force f ≥ 0 [N] is positive in compression.
A push of f newtons on the plate is the vector [0, 0, −f] in the base frame; a force error e = f_r − f
along x is the base-frame error [0, 0, −e], which makes the target impedance (2.4) along z the mirror
image of (5.2) along x.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from hydro.plant.kinematics import forward_kinematics, jacobian

Vector = NDArray[np.float64]

#: Index of the base-frame axis the force coordinate lies on, and its sign (x = SIGN·p[AXIS]).
AXIS = 2
SIGN = -1.0


@njit(cache=True, inline="always")
def force_axis_state(q: Vector, qd: Vector, a2: float) -> tuple[float, float]:
    """Tool position x = −p_z [m] and velocity ẋ = −ṗ_z [m/s] along the force axis, p = FK(q), ṗ = J q̇.

    Row z (= :data:`AXIS`) of :func:`~hydro.plant.kinematics.forward_kinematics` and
    :func:`~hydro.plant.kinematics.jacobian` written out, term for term as they compute it: the same
    floats without allocating the two arrays (this runs every control period).
    """
    s2, c2 = np.sin(q[1]), np.cos(q[1])
    rho = a2 * s2 + q[2] * c2
    p_z = a2 * c2 - q[2] * s2
    j_z0, j_z1, j_z2 = 0.0, -rho, -s2
    p_dot = j_z0 * qd[0] + j_z1 * qd[1] + j_z2 * qd[2]
    return SIGN * p_z, SIGN * p_dot


def tool_state(q: ArrayLike, qd: ArrayLike, a2: float) -> tuple[Vector, Vector]:
    """Tool position p = FK(q) [m] and velocity ṗ = J q̇ [m/s] in the base frame."""
    joints = np.asarray(q, dtype=np.float64)
    return forward_kinematics(joints, a2), jacobian(joints, a2) @ np.asarray(qd, dtype=np.float64)


def force_coordinate(position: ArrayLike) -> float:
    """Return the force coordinate x = −z of a base-frame position or velocity [m or m/s]."""
    return SIGN * float(np.asarray(position, dtype=np.float64)[AXIS])


def base_reference(x_r: float, free_axes: ArrayLike) -> NDArray[np.float64]:
    """Base-frame reference X_r from the force-axis reference x_r and the references of the two free axes."""
    reference = np.array(free_axes, dtype=np.float64, copy=True)
    reference[AXIS] = SIGN * x_r
    return reference


def base_force_error(f_r: float, f: float) -> NDArray[np.float64]:
    """Base-frame force error E_f = F_r − F for a set-point f_r and measured compression f [N] along x."""
    error = np.zeros(3)
    error[AXIS] = SIGN * (f_r - f)
    return error
