"""TEMPORARY stand-in for branch ``rigid`` (kinematics.py / dynamics.py), same names and signatures.

Constant diagonal mass matrix, no velocity terms, gravity of point masses: enough to build and
test the hydraulics joint-wise until the real rigid-body module is merged. Deleted on merge.
"""

from __future__ import annotations

import numpy as np
from numba import njit

LINK_FIELDS = ("m", "x_bar", "y_bar", "z_bar", "Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz")


@njit(cache=True)  # type: ignore[misc]
def forward_kinematics(q: np.ndarray, a2: float) -> np.ndarray:
    r = a2 * np.sin(q[1]) + q[2] * np.cos(q[1])
    return np.array([np.cos(q[0]) * r, np.sin(q[0]) * r, a2 * np.cos(q[1]) - q[2] * np.sin(q[1])])


@njit(cache=True)  # type: ignore[misc]
def jacobian(q: np.ndarray, a2: float) -> np.ndarray:
    s1, c1, s2, c2 = np.sin(q[0]), np.cos(q[0]), np.sin(q[1]), np.cos(q[1])
    r = a2 * s2 + q[2] * c2
    h = a2 * c2 - q[2] * s2
    out = np.empty((3, 3))
    out[0, 0], out[0, 1], out[0, 2] = -s1 * r, c1 * h, c1 * c2
    out[1, 0], out[1, 1], out[1, 2] = c1 * r, s1 * h, s1 * c2
    out[2, 0], out[2, 1], out[2, 2] = 0.0, -r, -s2
    return out


@njit(cache=True)  # type: ignore[misc]
def mass_matrix(
    q: np.ndarray, a2: float, d2: float, links: np.ndarray, actuator_inertia: np.ndarray
) -> np.ndarray:
    out = np.zeros((3, 3))
    out[0, 0] = 40.0 + actuator_inertia[0]
    out[1, 1] = 37.0 + actuator_inertia[1]
    out[2, 2] = links[2, 0] + actuator_inertia[2]
    return out


@njit(cache=True)  # type: ignore[misc]
def velocity_terms(q: np.ndarray, qd: np.ndarray, a2: float, d2: float, links: np.ndarray) -> np.ndarray:
    return np.zeros(3)


@njit(cache=True)  # type: ignore[misc]
def gravity_terms(q: np.ndarray, a2: float, d2: float, links: np.ndarray, g: float) -> np.ndarray:
    s2, c2 = np.sin(q[1]), np.cos(q[1])
    m2, x2, z2 = links[1, 0], links[1, 1], links[1, 3]
    m3, z3 = links[2, 0], links[2, 3]
    out = np.zeros(3)
    out[1] = g * (m3 * (-a2 * s2 - (q[2] + z3) * c2) + m2 * (-(a2 - x2) * s2 - z2 * c2))
    out[2] = -g * m3 * s2
    return out
