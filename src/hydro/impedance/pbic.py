"""The impedance half of a position-based impedance control tick (thesis Fig. 4.1), as free functions.

    X_r (base frame), f_ref, f of sample k ─► impedance filter (4.1) ─► X_d, Ẋ_d, Ẍ_d (at k+1)
                                          ─► IK + Jacobian          ─► Θ_d, Θ̇_d, Θ̈_d → joint positioners

The force error f_ref − f acts along the force axis (docs/conventions.md: x = −z, f ≥ 0 in compression).
The in-process outer loop (``hydro.loops.outer.ImpedanceController``), the fused loop
(``hydro.loops.force``) and the graph's impedance-filter node make the same calls on the same inputs, so
they compute the same floats; the modifier half of the tick is ``hydro.modifiers.tick``.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from hydro.impedance.filter import ImpedanceFilter, impedance_step_into
from hydro.impedance.force_axis import AXIS, SIGN, tool_state
from hydro.impedance.joint_setpoint import (
    JOINT_LIMIT,
    N_SETPOINT_WORK,
    UNREACHABLE,
    JointSetpoint,
    JointSetpoints,
    joint_setpoint_into,
)

Vector = NDArray[np.float64]

#: Rows of the scratch array of :func:`outer_loop_into`: joint set-points, desired motion, force error,
#: the set-point converter's scratch.
N_OUTER_WORK = 7 + N_SETPOINT_WORK


@njit(cache=True)
def outer_loop_kernel(
    filter_state: Vector,
    coefficients: Vector,
    form: int,
    x_r: Vector,
    f_ref: float,
    f: float,
    a2: float,
    theta1: float,
    joint_limits: Vector,
) -> tuple[Vector, int, Vector]:
    """Run one outer-loop step: the impedance filter, then the joint set-points.

    The filter steps on base-frame reference ``x_r`` and force error f_ref − f along the force axis, then
    the joint set-points follow: returns ([θ_d, θ̇_d, θ̈_d] rows, status, [X_d, Ẋ_d, Ẍ_d] rows).
    """
    scratch = np.empty((N_OUTER_WORK, 3))
    status = outer_loop_into(
        filter_state, coefficients, form, x_r, f_ref, f, a2, theta1, joint_limits, scratch
    )
    return scratch[0:3], status, scratch[3:6]


@njit(cache=True, inline="always")
def outer_loop_into(
    filter_state: Vector,
    coefficients: Vector,
    form: int,
    x_r: Vector,
    f_ref: float,
    f: float,
    a2: float,
    theta1: float,
    joint_limits: Vector,
    scratch: Vector,
) -> int:
    """Write :func:`outer_loop_kernel` into ``scratch`` without allocating; return the status.

    ``scratch`` is (``N_OUTER_WORK``, 3); nothing is allocated because the compiled loop calls it every
    period. Rows 0-2 hold the joint set-points, 3-5 X_d, Ẋ_d, Ẍ_d.
    """
    joints, desired, e_f = scratch[0:3], scratch[3:6], scratch[6]
    e_f[0], e_f[1], e_f[2] = 0.0, 0.0, 0.0
    e_f[AXIS] = SIGN * (f_ref - f)
    impedance_step_into(filter_state, coefficients, form, x_r, e_f, desired)
    return joint_setpoint_into(
        desired[0], desired[1], desired[2], a2, theta1, joint_limits, joints, scratch[7:]
    )


def reset_filter(
    impedance_filter: ImpedanceFilter,
    joint_setpoints: JointSetpoints,
    q: ArrayLike,
    qd: ArrayLike,
    x_r: ArrayLike | None = None,
) -> None:
    """Start the filter at the tool state of (q, q̇) (``x_r``: base-frame reference already in force)."""
    p, p_dot = tool_state(q, qd, joint_setpoints.a2)
    impedance_filter.reset(p, p_dot, x_r)
    joint_setpoints.theta1 = float(np.asarray(q, dtype=np.float64)[0])


def filter_step(
    impedance_filter: ImpedanceFilter, joint_setpoints: JointSetpoints, x_r: Vector, f_ref: float, f: float
) -> tuple[JointSetpoint, Vector]:
    """Filter half of a tick: base-frame X_r, f_ref and measured f → (joint set-points, X_d)."""
    joints, status, desired = outer_loop_kernel(
        impedance_filter.live_state,
        impedance_filter.coefficients,
        impedance_filter.form_code,
        x_r,
        f_ref,
        f,
        joint_setpoints.a2,
        joint_setpoints.theta1,
        joint_setpoints.joint_limits,
    )
    joint_setpoints.theta1 = joints[0, 0]
    if status & (UNREACHABLE | JOINT_LIMIT):
        joint_setpoints.clamp_count += 1
    return JointSetpoint(joints[0], joints[1], joints[2], status), desired[0]
