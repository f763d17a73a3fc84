"""Cartesian desired motion X_d, Ẋ_d, Ẍ_d → joint set-points Θ_d, Θ̇_d, Θ̈_d (thesis Fig. 4.1).

    θ_d = IK(x_d) (3.9),      θ̇_d = J⁻¹ ẋ_d,      θ̈_d = J⁻¹ (ẍ_d − J̇ θ̇_d)      (J from 3.10)

J̇θ̇ is the directional derivative of the contract's Jacobian along θ̇, by a central difference over a
time step ε = 10⁻⁴ s: J̇θ̇ ≈ [J(θ + εθ̇) − J(θ − εθ̇)] θ̇ / 2ε, truncation O(ε²|θ̇|³) ≈ 10⁻¹⁰ m/s² at the arm's
speeds, round-off ≈ 10⁻¹² m/s² — far below anything the positioner acts on.

Workspace: an unreachable X_d (inside the sphere r < a2, or on the waist axis) is replaced by the nearest
reachable point (the IK contract's answer); with ``joint_limits`` the set-point is also clamped into the
joint ranges. A clamped or singular (det J = −d3·ρ ≈ 0) set-point has zero velocity and acceleration on
the affected joints, and the returned status says what happened.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from hydro.plant.kinematics import inverse_kinematics_scalars, jacobian_into

Vector = NDArray[np.float64]

#: Status bits of :func:`joint_setpoint_kernel`.
UNREACHABLE = 1
JOINT_LIMIT = 2
SINGULAR = 4

#: Time step of the J̇θ̇ central difference [s].
JDOT_STEP = 1e-4
#: |det J| [m²] below which the Jacobian is treated as singular (d3·ρ: 0.1 mm × 0.1 mm).
SINGULAR_DETERMINANT = 1e-8


@njit(cache=True, inline="always")
def _adjugate3_into(a: Vector, adj: Vector) -> None:
    """Adjugate of a 3×3 matrix into ``adj`` (numba's linalg needs SciPy, absent here)."""
    for i in range(3):
        for j in range(3):
            r0, r1 = (j + 1) % 3, (j + 2) % 3
            c0, c1 = (i + 1) % 3, (i + 2) % 3
            adj[i, j] = a[r0, c0] * a[r1, c1] - a[r0, c1] * a[r1, c0]


@njit(cache=True, inline="always")
def _matvec3_into(a: Vector, v: Vector, out: Vector) -> None:
    """Set out = a @ v without BLAS (numba's ``@`` on arrays needs SciPy), summed from 0 in column order."""
    for i in range(3):
        out[i] = 0.0
        for j in range(3):
            out[i] += a[i, j] * v[j]


#: Rows of the scratch array of :func:`joint_setpoint_into`.
N_SETPOINT_WORK = 19


@njit(cache=True)
def joint_setpoint_kernel(
    x_d: Vector,
    xd_dot: Vector,
    xd_ddot: Vector,
    a2: float,
    theta1_axis: float,
    joint_limits: Vector,
) -> tuple[Vector, int]:
    """Return ([θ_d, θ̇_d, θ̈_d] as rows of a 3×3 array, status bits); ``joint_limits``: (3, 2).

    θ̇_d = J⁻¹ Ẋ_d, θ̈_d = J⁻¹ (Ẍ_d − J̇ θ̇_d) with J⁻¹ = adj J / det J and J̇ θ̇_d by a central difference
    of J over ±``JDOT_STEP`` along θ̇_d (:func:`joint_setpoint_into` with fresh arrays).
    """
    out = np.empty((3, 3))
    status = joint_setpoint_into(
        x_d, xd_dot, xd_ddot, a2, theta1_axis, joint_limits, out, np.empty((N_SETPOINT_WORK, 3))
    )
    return out, status


@njit(cache=True, inline="always")
def joint_setpoint_into(
    x_d: Vector,
    xd_dot: Vector,
    xd_ddot: Vector,
    a2: float,
    theta1_axis: float,
    joint_limits: Vector,
    out: Vector,
    work: Vector,
) -> int:
    """Write :func:`joint_setpoint_kernel` into ``out`` without allocating; return the status bits.

    ``out`` is (3, 3), the scratch ``work`` (``N_SETPOINT_WORK``, 3); it allocates nothing because it runs
    every control period.
    """
    for i in range(3):
        for j in range(3):
            out[i, j] = 0.0
    q, free = work[17], work[18]
    theta1, theta2, d3, reachable = inverse_kinematics_scalars(x_d, a2, theta1_axis)
    q[0], q[1], q[2] = theta1, theta2, d3
    status = 0 if reachable else UNREACHABLE
    clamped = False
    for i in range(3):
        free[i] = 1.0
        if q[i] < joint_limits[i, 0]:
            q[i] = joint_limits[i, 0]
            free[i] = 0.0
            clamped = True
        elif q[i] > joint_limits[i, 1]:
            q[i] = joint_limits[i, 1]
            free[i] = 0.0
            clamped = True
    if clamped:
        status |= JOINT_LIMIT
    for i in range(3):  # element by element: a slice copy may allocate (the compiled loop cannot)
        out[0, i] = q[i]
    if status & UNREACHABLE:
        return status
    J, adjugate, j_plus, j_minus = work[0:3], work[3:6], work[6:9], work[9:12]
    qd, shifted, jdot_qd, rhs, qdd = work[12], work[13], work[14], work[15], work[16]
    jacobian_into(q, a2, J)
    _adjugate3_into(J, adjugate)
    determinant = J[0, 0] * adjugate[0, 0] + J[0, 1] * adjugate[1, 0] + J[0, 2] * adjugate[2, 0]
    if abs(determinant) < SINGULAR_DETERMINANT:
        return status | SINGULAR
    _matvec3_into(adjugate, xd_dot, qd)
    for i in range(3):
        qd[i] = qd[i] / determinant
    for i in range(3):
        shifted[i] = q[i] + JDOT_STEP * qd[i]
    jacobian_into(shifted, a2, j_plus)
    for i in range(3):
        shifted[i] = q[i] - JDOT_STEP * qd[i]
    jacobian_into(shifted, a2, j_minus)
    for i in range(3):
        for j in range(3):
            j_plus[i, j] = j_plus[i, j] - j_minus[i, j]
    _matvec3_into(j_plus, qd, jdot_qd)
    for i in range(3):
        jdot_qd[i] = jdot_qd[i] / (2.0 * JDOT_STEP)
        rhs[i] = xd_ddot[i] - jdot_qd[i]
    _matvec3_into(adjugate, rhs, qdd)
    for i in range(3):
        if free[i] != 0.0:
            out[1, i] = qd[i]
            out[2, i] = qdd[i] / determinant
    return status


def _float_array(value: ArrayLike) -> Vector:
    if type(value) is np.ndarray and value.dtype == np.float64:
        return value  # the filter's outputs: skip the conversion on the per-tick path
    return np.asarray(value, dtype=np.float64)


class JointSetpoint(NamedTuple):
    """Joint set-points ``theta`` [rad, rad, m], ``theta_dot``, ``theta_ddot`` and what was done to them."""

    theta: Vector
    theta_dot: Vector
    theta_ddot: Vector
    status: int

    @property
    def clamped(self) -> bool:
        """Whether the set-point was moved: outside the workspace or clamped to the joint limits."""
        return bool(self.status & (UNREACHABLE | JOINT_LIMIT))

    def describe(self) -> str:
        """Human-readable status, "" when the set-point is exactly the requested one."""
        reasons = []
        if self.status & UNREACHABLE:
            reasons.append("Cartesian set-point outside the workspace: nearest reachable point used")
        if self.status & JOINT_LIMIT:
            reasons.append("joint set-point clamped to the joint limits")
        if self.status & SINGULAR:
            reasons.append("Jacobian singular: joint velocity and acceleration set to zero")
        return "; ".join(reasons)


class JointSetpoints:
    """The inverse-kinematics stage between the impedance filter and the joint positioners.

    Parameters
    ----------
    a2:
        Shoulder offset [m] (the plant's ``a2``).
    joint_limits:
        Optional (3, 2) [lower, upper] per joint [rad, rad, m]; None: unlimited.

    :attr:`clamp_count` counts the ticks whose set-point was clamped (for the report / diagnostics).
    """

    def __init__(self, a2: float, joint_limits: ArrayLike | None = None) -> None:
        if not (np.isfinite(a2) and a2 >= 0.0):
            raise ValueError(f"a2 must be >= 0 m, got {a2}")
        self.a2 = float(a2)
        if joint_limits is None:
            self.joint_limits = np.array([[-np.inf, np.inf]] * 3)
        else:
            limits = np.asarray(joint_limits, dtype=np.float64)
            if limits.shape != (3, 2):
                raise ValueError(
                    f"joint_limits must be (3, 2) [lower, upper] per joint, got shape {limits.shape}"
                )
            if not np.all(limits[:, 0] < limits[:, 1]):
                raise ValueError(
                    f"joint_limits must have lower < upper on every joint, got {limits.tolist()}"
                )
            self.joint_limits = limits
        self.theta1 = 0.0
        self.clamp_count = 0

    def convert(self, x_d: ArrayLike, xd_dot: ArrayLike, xd_ddot: ArrayLike) -> JointSetpoint:
        """One tick: the filter's (X_d, Ẋ_d, Ẍ_d) [m, m/s, m/s²] → the joint set-points."""
        out, status = joint_setpoint_kernel(
            _float_array(x_d),
            _float_array(xd_dot),
            _float_array(xd_ddot),
            self.a2,
            self.theta1,
            self.joint_limits,
        )
        self.theta1 = out[0, 0]  # kept for the waist axis, where θ1 is undefined
        if status & (UNREACHABLE | JOINT_LIMIT):
            self.clamp_count += 1
        return JointSetpoint(out[0], out[1], out[2], status)
