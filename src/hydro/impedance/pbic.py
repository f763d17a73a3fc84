"""The outer loop of position-based impedance control (thesis Fig. 4.1) as one block per control tick.

    (q, q̇, f, f_r) of sample k ─► force-reference modifier ─► x_r, f_ref (force axis, ch. 5)
                                ─► impedance filter (4.1)  ─► X_d, Ẋ_d, Ẍ_d (base frame, at k+1)
                                ─► IK + Jacobian           ─► Θ_d, Θ̇_d, Θ̈_d  → joint positioners

It owns the sign conventions (COMMON.md): the tool position p = FK(q) (3.8), the force coordinate
x = −p_z, f ≥ 0 in compression, so the three blocks can be used without re-deriving them. The two axes
without force control follow ``reference`` (base frame; by default the tool position at reset). With no
modifier, all three axes follow ``reference`` and the force error still acts along z (the interrupted
trajectory test, thesis 4.3.3).

Per tick, in the runner (T = 0.002 s)::

    controller = ImpedanceController(study_target("force_regulation", regulation_form(name)),
                                     make_modifier(name, target_stiffness=10_000.0), a2=params.a2)
    controller.reset(m.q, m.qd, m.force, f_r)              # once, at switch-on (bumpless)
    sp = controller.step(m.q, m.qd, m.force, f_r)          # every tick, sample k
    u = positioners.step(t, m.q, sp.theta, sp.theta_dot, sp.theta_ddot)

or hand :class:`ImpedanceSetpointSource` to the runner as its set-point source.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from hydro.impedance.filter import ImpedanceFilter, impedance_step
from hydro.impedance.force_axis import AXIS, SIGN
from hydro.impedance.joint_setpoint import (
    JOINT_LIMIT,
    UNREACHABLE,
    JointSetpoint,
    JointSetpoints,
    joint_setpoint_kernel,
)
from hydro.impedance.target import TargetImpedance
from hydro.modifiers.base import Modifier
from hydro.plant.kinematics import forward_kinematics, jacobian

Vector = NDArray[np.float64]


@njit(cache=True)
def force_axis_state(q: Vector, qd: Vector, a2: float) -> tuple[float, float]:
    """Tool position x = −p_z [m] and velocity ẋ = −ṗ_z [m/s] along the force axis, p = FK(q), ṗ = J q̇."""
    p = forward_kinematics(q, a2)
    J = jacobian(q, a2)
    p_dot = J[AXIS, 0] * qd[0] + J[AXIS, 1] * qd[1] + J[AXIS, 2] * qd[2]
    return SIGN * p[AXIS], SIGN * p_dot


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
    """Filter step on base-frame reference ``x_r`` and force error f_ref − f along the force axis, then the
    joint set-points: returns ([θ_d, θ̇_d, θ̈_d] rows, status, [X_d, Ẋ_d, Ẍ_d] rows)."""
    e_f = np.zeros(3)
    e_f[AXIS] = SIGN * (f_ref - f)
    desired = impedance_step(filter_state, coefficients, form, x_r, e_f)
    joints, status = joint_setpoint_kernel(desired[0], desired[1], desired[2], a2, theta1, joint_limits)
    return joints, status, desired


def _float_array(value: ArrayLike) -> Vector:
    if type(value) is np.ndarray and value.dtype == np.float64:
        return value
    return np.asarray(value, dtype=np.float64)


# The two halves of one tick, as free functions so that the in-process controller and the graph's modifier
# and impedance-filter nodes make the same block calls on the same inputs (bit-identical floats).


def tool_state(q: ArrayLike, qd: ArrayLike, a2: float) -> tuple[Vector, Vector]:
    """Tool position p = FK(q) [m] and velocity ṗ = J q̇ [m/s] in the base frame."""
    joints = np.asarray(q, dtype=np.float64)
    return forward_kinematics(joints, a2), jacobian(joints, a2) @ np.asarray(qd, dtype=np.float64)


def reset_modifier(
    modifier: Modifier, q: ArrayLike, qd: ArrayLike, f: float, f_r: float, a2: float, x_r: float | None = None
) -> None:
    """Start ``modifier`` from the tool state of (q, q̇) along the force axis, force f, set-point f_r
    (``x_r``: the force-axis reference in force when taking over)."""
    p, p_dot = tool_state(q, qd, a2)
    modifier.reset(SIGN * p[AXIS], SIGN * p_dot[AXIS], f, f_r, x_r=x_r)


def modifier_step(
    modifier: Modifier | None, reference: Vector, q: ArrayLike, qd: ArrayLike, f: float, f_r: float, a2: float
) -> tuple[Vector, float, float]:
    """Modifier half of a tick → (base-frame X_r, force-axis x_r [m], f_ref [N]).

    X_r is ``reference`` (base frame) with the force axis replaced by the modifier's x_r; without a
    modifier it is ``reference`` itself and f_ref = f_r.
    """
    x_r = reference.copy()
    if modifier is None:
        return x_r, SIGN * x_r[AXIS], f_r
    x, xdot = force_axis_state(_float_array(q), _float_array(qd), a2)
    x_r_axis, f_ref = modifier.step(f_r, f, x, xdot)
    x_r[AXIS] = SIGN * x_r_axis
    return x_r, x_r_axis, f_ref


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


class ImpedanceController:
    """Modifier + impedance filter + joint set-points at control period ``period`` [s].

    Parameters
    ----------
    target:
        Target impedance (per-axis M, C, K and form).
    modifier:
        Force-reference modifier for the force axis, or None (position reference on all axes).
    a2:
        Shoulder offset of the arm [m] (plant parameter).
    joint_limits:
        Optional (3, 2) joint ranges for clamping the set-points.
    """

    def __init__(
        self,
        target: TargetImpedance,
        modifier: Modifier | None,
        a2: float,
        period: float = 0.002,
        joint_limits: ArrayLike | None = None,
    ) -> None:
        if modifier is not None and abs(modifier.period - period) > 1e-15:
            raise ValueError(
                f"modifier period {modifier.period} s differs from the control period {period} s"
            )
        self.filter = ImpedanceFilter(target, period)
        self.modifier = modifier
        self.a2 = float(a2)
        self.joint_setpoints = JointSetpoints(a2, joint_limits)
        self.reference: Vector = np.zeros(3)
        self.x_r = float("nan")
        self.f_ref = float("nan")
        self.x_d: Vector = np.full(3, np.nan)

    def tool_state(self, q: ArrayLike, qd: ArrayLike) -> tuple[Vector, Vector]:
        """Tool position p = FK(q) [m] and velocity ṗ = J q̇ [m/s] in the base frame."""
        return tool_state(q, qd, self.a2)

    def reset(
        self, q: ArrayLike, qd: ArrayLike, f: float, f_r: float, reference: ArrayLike | None = None
    ) -> None:
        """Switch on at joint state (q, q̇) with force f and set-point f_r; bumpless (nothing jumps)."""
        p, _ = self.tool_state(q, qd)
        self.reference = p.copy() if reference is None else np.array(reference, dtype=np.float64)
        x_r = None
        if self.modifier is not None:
            reset_modifier(self.modifier, q, qd, f, f_r, self.a2)
        else:
            x_r = self.reference
        reset_filter(self.filter, self.joint_setpoints, q, qd, x_r)

    def swap_modifier(self, modifier: Modifier, q: ArrayLike, qd: ArrayLike, f: float, f_r: float) -> None:
        """Replace the modifier mid-run, handing it the reference in force (bumpless swap)."""
        in_force = None if np.isnan(self.x_r) else self.x_r
        reset_modifier(modifier, q, qd, f, f_r, self.a2, x_r=in_force)
        self.modifier = modifier

    def step(
        self, q: ArrayLike, qd: ArrayLike, f: float, f_r: float, reference: ArrayLike | None = None
    ) -> JointSetpoint:
        """One tick on sample k → the joint set-points for sample k+1.

        ``reference``: base-frame position reference of the free axes (all axes without a modifier) for
        this tick; None keeps the previous one.
        """
        if reference is not None:
            self.reference = np.array(reference, dtype=np.float64)
        x_r, self.x_r, self.f_ref = modifier_step(self.modifier, self.reference, q, qd, f, f_r, self.a2)
        setpoint, self.x_d = filter_step(self.filter, self.joint_setpoints, x_r, self.f_ref, f)
        return setpoint


class ImpedanceSetpointSource:
    """:class:`ImpedanceController` as the in-process runner's set-point source.

    ``source(k, t_k, measurement) -> (θ_d, θ̇_d, θ̈_d)`` reads ``measurement.q``, ``.qd`` and ``.force`` (the
    plant contract's ``Measurement``), with the force set-point ``f_r[k]`` [N]. The controller is reset
    on the first call (k = 0), so switching on is bumpless. Per tick it records x_r [m], f_ref [N], the
    force-axis x_d [m], the estimates (NaN where the scheme has none) and the set-point status, in arrays
    of length ``len(f_r)``.
    """

    def __init__(self, controller: ImpedanceController, f_r: ArrayLike, reference: ArrayLike | None = None):
        self.controller = controller
        self.f_r = np.asarray(f_r, dtype=np.float64)
        self.initial_reference = None if reference is None else np.asarray(reference, dtype=np.float64)
        steps = self.f_r.size
        self.x_r = np.full(steps, np.nan)
        self.f_ref = np.full(steps, np.nan)
        self.x_d = np.full(steps, np.nan)
        self.x_e_hat = np.full(steps, np.nan)
        self.k_e_hat = np.full(steps, np.nan)
        self.status = np.zeros(steps, dtype=np.int64)

    def __len__(self) -> int:
        return int(self.f_r.size)

    def __call__(self, k: int, t: float, measurement: Any) -> tuple[Vector, Vector, Vector]:
        f = float(measurement.force)
        if k == 0:
            self.controller.reset(
                measurement.q, measurement.qd, f, float(self.f_r[0]), self.initial_reference
            )
        setpoint = self.controller.step(measurement.q, measurement.qd, f, float(self.f_r[k]))
        self.x_r[k] = self.controller.x_r
        self.f_ref[k] = self.controller.f_ref
        self.x_d[k] = SIGN * self.controller.x_d[AXIS]
        modifier = self.controller.modifier
        if modifier is not None:
            estimates = modifier.estimates()
            self.x_e_hat[k] = estimates.get("x_e_hat", np.nan)
            self.k_e_hat[k] = estimates.get("k_e_hat", np.nan)
        self.status[k] = setpoint.status
        return setpoint.theta, setpoint.theta_dot, setpoint.theta_ddot
