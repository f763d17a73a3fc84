"""The closed force loop of Fig. 4.1 with the per-tick numerics fused into two compiled calls.

Per control period k (sample t_k, COMMON.md), exactly what :class:`hydro.impedance.pbic.ImpedanceController`
plus :class:`hydro.control.controller.JointControllers` inside :func:`hydro.scenario.runner.run` compute
(a test checks the two paths bit for bit), but with the Python glue between the blocks removed:

1. ``m = plant.measure()``;
2. x, ẋ on the force axis from (q, q̇) — :func:`hydro.impedance.pbic.force_axis_state` (compiled);
3. ``x_r, f_ref = modifier.step(f_r, f, x, ẋ)`` (Python, a few float operations);
4. :func:`outer_and_joint_tick` (compiled): impedance filter (4.1) → IK/Jacobian set-points → joint
   positioners → u, logging the period;
5. ``plant.advance(u, T)``.

This is what makes the closed loop run ≥ 50× real time in process.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

from hydro.control.controller import LOG_FIELDS, controller_tick_logged
from hydro.impedance.force_axis import AXIS, SIGN
from hydro.impedance.joint_setpoint import JOINT_LIMIT, UNREACHABLE
from hydro.impedance.pbic import force_axis_state, outer_loop_kernel


@njit(cache=True)
def outer_and_joint_tick(
    filter_state: np.ndarray,
    coefficients: np.ndarray,
    form: int,
    x_r: np.ndarray,
    f_ref: float,
    f: float,
    a2: float,
    aux: np.ndarray,
    joint_limits: np.ndarray,
    laws: np.ndarray,
    config: np.ndarray,
    joint_state: np.ndarray,
    t: float,
    dt: float,
    q: np.ndarray,
    out: np.ndarray,
    log_row: np.ndarray,
) -> int:
    """Filter + joint set-points (``outer_loop_kernel``) then the positioners (``controller_tick_logged``).

    ``aux`` = [θ1 of the set-point converter, force-axis x_d (out), clamp count]; returns the status bits.
    """
    joints, status, desired = outer_loop_kernel(
        filter_state, coefficients, form, x_r, f_ref, f, a2, aux[0], joint_limits
    )
    aux[0] = joints[0, 0]
    aux[1] = SIGN * desired[0, AXIS]
    if status & (UNREACHABLE | JOINT_LIMIT):
        aux[2] += 1.0
    controller_tick_logged(laws, config, joint_state, t, dt, q, joints[0], joints[1], joints[2], out, log_row)
    return int(status)


@dataclass
class LoopRecord:
    """What :func:`run_force_loop` records, one row per control period."""

    t: np.ndarray
    f: np.ndarray
    f_ref: np.ndarray
    x_r: np.ndarray
    x_d: np.ndarray
    q_true: np.ndarray
    log: np.ndarray  #: (n, len(LOG_FIELDS)·3), blocks of ``LOG_FIELDS``
    x_e_hat: np.ndarray
    k_e_hat: np.ndarray
    status: np.ndarray

    def block(self, name: str) -> np.ndarray:
        i = LOG_FIELDS.index(name)
        view: np.ndarray = self.log[:, 3 * i : 3 * i + 3]
        return view


def run_force_loop(
    plant: Any,
    controllers: Any,
    impedance: Any,
    f_r: np.ndarray,
    reference: np.ndarray,
    moving: bool,
    events: list[Any],
    dt: float,
    record_estimates: bool,
) -> LoopRecord:
    """Close the loop for ``len(f_r)`` periods from the plant's current state.

    ``impedance`` is an :class:`~hydro.impedance.pbic.ImpedanceController` (its filter, set-point
    converter and modifier are used and left in their final state); ``reference`` (n, 3) the base-frame
    reference of the free axes (row 0 only unless ``moving``); ``events`` plate changes ``(k, changes)``
    sorted by k, applied before the plant advances in period k.
    """
    n = int(f_r.size)
    rec = LoopRecord(
        t=np.empty(n), f=np.empty(n), f_ref=np.empty(n), x_r=np.empty(n), x_d=np.empty(n),
        q_true=np.empty((n, 3)), log=np.empty((n, len(LOG_FIELDS) * 3)),
        x_e_hat=np.full(n, np.nan), k_e_hat=np.full(n, np.nan), status=np.zeros(n, dtype=np.int64),
    )  # fmt: skip
    modifier = impedance.modifier
    filt = impedance.filter
    converter = impedance.joint_setpoints
    a2 = float(impedance.a2)
    laws, config, joint_state, out = (
        controllers._law_ids, controllers._config, controllers.state, controllers._out
    )  # fmt: skip
    aux = np.zeros(3)
    pending = list(events)
    x_r_row = np.array(reference[0], dtype=np.float64)
    measurement = plant.measure()
    impedance.reset(measurement.q, measurement.qd, float(measurement.force), float(f_r[0]), x_r_row)
    aux[0] = converter.theta1
    state_filter, coefficients, form, limits = (
        filt.live_state,
        filt.coefficients,
        filt.form_code,
        (converter.joint_limits),
    )
    for k in range(n):
        if k > 0:
            measurement = plant.measure()
        q = measurement.q
        f = float(measurement.force)
        if moving:
            x_r_row[:] = reference[k]
        f_set = float(f_r[k])
        if modifier is not None:
            x, xdot = force_axis_state(q, measurement.qd, a2)
            x_r, f_ref = modifier.step(f_set, f, x, xdot)
            x_r_row[AXIS] = SIGN * x_r
            if record_estimates:
                estimates = modifier.estimates()
                rec.x_e_hat[k] = estimates.get("x_e_hat", np.nan)
                rec.k_e_hat[k] = estimates.get("k_e_hat", np.nan)
        else:
            x_r, f_ref = SIGN * x_r_row[AXIS], f_set
        t_k = k * dt  # t_k = k·T, as the runner and the graph nodes form it
        rec.status[k] = outer_and_joint_tick(
            state_filter, coefficients, form, x_r_row, f_ref, f, a2, aux, limits,
            laws, config, joint_state, t_k, dt, q, out, rec.log[k],
        )  # fmt: skip
        rec.t[k], rec.f[k], rec.f_ref[k], rec.x_r[k], rec.x_d[k] = t_k, f, f_ref, x_r, aux[1]
        rec.q_true[k] = plant.true_state[:3]
        while pending and pending[0][0] <= k:
            plant.set_environment(**pending.pop(0)[1])
        plant.advance(out[0], dt)
    converter.theta1 = float(aux[0])
    converter.clamp_count += int(aux[2])
    return rec
