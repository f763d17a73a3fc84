"""The closed force loop of Fig. 4.1 with the per-tick numerics fused into two compiled calls.

Per control period k (sample t_k, docs/graph.md), exactly what :class:`hydro.loops.outer.ImpedanceController`
plus :class:`hydro.control.controller.JointControllers` inside :func:`hydro.loops.runner.run` compute with
an :class:`~hydro.loops.outer.ImpedanceSetpointSource` (a test checks the two paths bit for bit), but with
the Python glue between the blocks removed:

1. ``m = plant.measure()``;
2. x, ẋ on the force axis from (q, q̇) — :func:`hydro.impedance.force_axis.force_axis_state` (compiled);
3. ``x_r, f_ref = modifier.step(f_r, f, x, ẋ)`` (Python, a few float operations);
4. :func:`outer_and_joint_tick` (compiled): impedance filter (4.1) → IK/Jacobian set-points → joint
   positioners → u, logging the period;
5. the plate events due, then ``plant.advance(u, T)``.

This is what makes the closed loop run ≥ 50× real time in process.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from hydro.base.clock import sample_time
from hydro.control.controller import LOG_FIELDS, JointControllers, controller_tick_logged
from hydro.impedance.force_axis import AXIS, SIGN, force_axis_state
from hydro.impedance.joint_setpoint import JOINT_LIMIT, UNREACHABLE
from hydro.impedance.pbic import outer_loop_kernel
from hydro.loops.outer import ImpedanceSetpointSource
from hydro.loops.runner import RunResult
from hydro.modifiers.base import reports_estimates
from hydro.plant.unimate import Plant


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


def run_force_loop(
    plant: Plant, controllers: JointControllers, source: ImpedanceSetpointSource, dt: float
) -> RunResult:
    """Close the loop for ``len(source)`` periods from the plant's current state; returns the joint signals
    (the runner's :class:`~hydro.loops.runner.RunResult`) and fills ``source.record``.

    The source's controller (filter, set-point converter and modifier) is used and left in its final
    state; its references (row 0 only unless ``source.moving``) and plate events are applied as the
    runner applies them.
    """
    n = len(source)
    t, q_true, log = np.empty(n), np.empty((n, 3)), np.empty((n, len(LOG_FIELDS) * 3))
    rec = source.record
    impedance = source.controller
    modifier = impedance.modifier
    estimates = modifier is not None and reports_estimates(modifier)
    filt = impedance.filter
    converter = impedance.joint_setpoints
    a2 = float(impedance.a2)
    laws, config, joint_state, out = (
        controllers._law_ids, controllers._config, controllers.state, controllers._out
    )  # fmt: skip
    aux = np.zeros(3)
    pending = list(source.events)
    references = source.references
    measurement = plant.measure()
    f_r = source.f_r
    x_r_row = (
        impedance.tool_state(measurement.q, measurement.qd)[0]
        if references is None
        else np.array(references[0], dtype=np.float64)
    )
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
        if source.moving and references is not None:
            x_r_row[:] = references[k]
        f_set = float(f_r[k])
        if modifier is not None:
            x, xdot = force_axis_state(q, measurement.qd, a2)
            x_r, f_ref = modifier.step(f_set, f, x, xdot)
            x_r_row[AXIS] = SIGN * x_r
            if estimates:
                rec.estimates(k, modifier.estimates())
        else:
            x_r, f_ref = SIGN * x_r_row[AXIS], f_set
        t_k = sample_time(k, dt)  # as the runner and the graph nodes form it
        rec.status[k] = outer_and_joint_tick(
            state_filter, coefficients, form, x_r_row, f_ref, f, a2, aux, limits,
            laws, config, joint_state, t_k, dt, q, out, log[k],
        )  # fmt: skip
        t[k], rec.f[k], rec.f_ref[k], rec.x_r[k], rec.x_d[k] = t_k, f, f_ref, x_r, aux[1]
        q_true[k] = plant.true_state[:3]
        while pending and pending[0].sample <= k:
            event = pending.pop(0)
            plant.set_environment(x_e=event.x_e, k_e=event.k_e, c_e=event.c_e)
        plant.advance(out[0], dt)
    converter.theta1 = float(aux[0])
    converter.clamp_count += int(aux[2])
    blocks = {name: log[:, 3 * i : 3 * i + 3].copy() for i, name in enumerate(LOG_FIELDS)}
    return RunResult(t=t, q_true=q_true, **blocks)
