"""The closed force loop of Fig. 4.1, every period of a run in one compiled call.

Per control period k (sample t_k, docs/graph.md), exactly what :class:`hydro.loops.outer.ImpedanceController`
plus :class:`hydro.control.controller.JointControllers` inside :func:`hydro.loops.runner.run` compute with
an :class:`~hydro.loops.outer.ImpedanceSetpointSource` (tests check the two paths bit for bit, for every
modifier), with no Python between the blocks:

1. the sample: the plant's sensors (:func:`hydro.plant.simulator.outputs_into`, the force with the
   sample's noise draw, drawn before the run as the plant would draw it: ``Plant.noise_draws``);
2. x, ẋ on the force axis from (q, q̇) — :func:`hydro.impedance.force_axis.force_axis_state`;
3. ``x_r, f_ref`` from the modifier's compiled tick (:func:`hydro.modifiers.kernels.modifier_kernel_step`,
   the function its ``step`` calls);
4. :func:`outer_and_joint_tick`: impedance filter (4.1) → IK/Jacobian set-points → joint positioners → u,
   logging the period into preallocated arrays;
5. the plate events due (the plant's packed plate parameters after each event, validated before the run:
   ``Plant.globals_after``), then the plant's integrator (:func:`hydro.plant.simulator.advance_steps`).

:func:`force_loop_kernel` returns to Python only when the run ends, when a modifier's tick asks for
Python (off-line identification's (5.21)/(5.22), once a run: ``Modifier.service``) or when u is not
finite. Measured per period, before → after (``hydro bench force``): docs/measurements.md.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numba import njit

from hydro.base.clock import sample_time
from hydro.control.controller import LOG_FIELDS, JointControllers, controller_tick_logged
from hydro.impedance.force_axis import AXIS, SIGN, force_axis_state
from hydro.impedance.joint_setpoint import JOINT_LIMIT, UNREACHABLE
from hydro.impedance.pbic import N_OUTER_WORK, outer_loop_into
from hydro.loops.outer import ImpedanceSetpointSource
from hydro.loops.runner import RunResult
from hydro.modifiers.base import K_E_HAT, REQUEST, X_E_HAT, reports_estimates
from hydro.modifiers.kernels import modifier_kernel_step
from hydro.plant._jit import drop_stale_cache, loop_kernel
from hydro.plant.simulator import N_OUT_ROWS, advance_steps, outputs_into, sensor_force
from hydro.plant.unimate import Plant


def _kernel_sources() -> list[Path]:
    """Every file compiled into :func:`force_loop_kernel` (numba notices changes of this one only)."""
    package = Path(__file__).parent.parent
    files = {
        "loops": ["force.py"],
        "base": ["clock.py"],
        "control": ["controller.py", "laws.py", "velocity.py"],
        "estimation": ["online_estimation.py"],
        "impedance": ["filter.py", "force_axis.py", "joint_setpoint.py", "pbic.py"],
        "modifiers": ["base.py", "kernels.py", "direct_adaptive.py", "indirect_adaptive.py", "integral.py",
                      "offline_identification.py", "static.py"],
        "plant": ["simulator.py", "friction.py", "hydraulics.py", "kinematics.py", "dynamics.py", "_jit.py"],
    }  # fmt: skip
    return [package / folder / name for folder, names in files.items() for name in names]


drop_stale_cache(Path(__file__), _kernel_sources())

#: Why :func:`force_loop_kernel` returned.
DONE, SERVICE, BAD_COMMAND = 0, 1, 2
#: t_k = k·T of :mod:`hydro.base.clock`, compiled from the same function for the compiled loop.
compiled_sample_time = njit(cache=True, inline="always")(sample_time)


@njit(cache=True, inline="always")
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
    scratch: np.ndarray,
) -> int:
    """Run one tick of the outer loop, then the joint positioners; return the status bits.

    Filter + joint set-points (``outer_loop_into``, the body of ``outer_loop_kernel``) then the
    positioners (``controller_tick_logged``).

    ``aux`` = [θ1 of the set-point converter, force-axis x_d (out), clamp count]; ``scratch``
    (``N_OUTER_WORK``, 3); returns the status bits.
    """
    status = outer_loop_into(
        filter_state, coefficients, form, x_r, f_ref, f, a2, aux[0], joint_limits, scratch
    )
    joints, desired = scratch[0:3], scratch[3:6]
    aux[0] = joints[0, 0]
    aux[1] = SIGN * desired[0, AXIS]
    if status & (UNREACHABLE | JOINT_LIMIT):
        aux[2] += 1.0
    controller_tick_logged(laws, config, joint_state, t, dt, q, joints[0], joints[1], joints[2], out, log_row)
    return int(status)


@loop_kernel
def force_loop_kernel(
    k_start: int,
    dt: float,
    # plant: live state, plate tables (row e + 1 from event e's sample on), joints, links, scratch
    state: np.ndarray,
    plates: np.ndarray,
    event_samples: np.ndarray,
    joints: np.ndarray,
    links: np.ndarray,
    work: np.ndarray,
    n_substeps: int,
    rows: np.ndarray,
    force_0: float,
    noise: np.ndarray,
    noisy: bool,
    sensor_range: float,
    # task and modifier
    f_r: np.ndarray,
    references: np.ndarray,
    moving: bool,
    x_r_row: np.ndarray,
    code: int,
    modifier_parameters: np.ndarray,
    modifier_state: np.ndarray,
    estimates: bool,
    # impedance filter, set-point converter, positioners
    filter_state: np.ndarray,
    coefficients: np.ndarray,
    form: int,
    a2: float,
    aux: np.ndarray,
    joint_limits: np.ndarray,
    laws: np.ndarray,
    config: np.ndarray,
    joint_state: np.ndarray,
    out: np.ndarray,
    # records, one row per period
    t: np.ndarray,
    q_true: np.ndarray,
    log: np.ndarray,
    rec_f: np.ndarray,
    rec_f_ref: np.ndarray,
    rec_x_r: np.ndarray,
    rec_x_d: np.ndarray,
    rec_x_e_hat: np.ndarray,
    rec_k_e_hat: np.ndarray,
    rec_status: np.ndarray,
    scratch: np.ndarray,
) -> tuple[int, int]:
    """Periods ``k_start`` … n − 1 of the closed loop (n = ``f_r.size``) → (next period, why it returned).

    ``rows`` holds the plant's outputs of sample ``k_start`` and ``force_0`` its force when
    ``k_start`` = 0 (the sample the controller was reset on); later samples are taken here, sample k with
    noise draw ``noise[k − 1]``. ``code`` < 0: no modifier (x_r from ``x_r_row``, f_ref = f_r).
    """
    n = f_r.size
    plate = 0
    while plate < event_samples.size and event_samples[plate] < k_start:
        plate += 1
    g = plates[plate]
    for k in range(k_start, n):
        if k > 0:
            outputs_into(state, g, joints, rows)
            f = sensor_force(rows[7, 1], noise[k - 1], noisy, sensor_range)
        else:
            f = force_0
        q = rows[0]
        if moving:
            for i in range(3):  # element by element: a slice copy may allocate a temporary
                x_r_row[i] = references[k, i]
        f_set = f_r[k]
        if code >= 0:
            x, xdot = force_axis_state(q, rows[1], a2)
            x_r, f_ref = modifier_kernel_step(code, modifier_parameters, modifier_state, f_set, f, x, xdot)
            x_r_row[AXIS] = SIGN * x_r
            if estimates:
                rec_x_e_hat[k] = modifier_state[X_E_HAT]
                rec_k_e_hat[k] = modifier_state[K_E_HAT]
        else:
            x_r, f_ref = SIGN * x_r_row[AXIS], f_set
        t_k = compiled_sample_time(k, dt)  # as the runner and the graph nodes form it
        rec_status[k] = outer_and_joint_tick(
            filter_state, coefficients, form, x_r_row, f_ref, f, a2, aux, joint_limits,
            laws, config, joint_state, t_k, dt, q, out, log[k], scratch,
        )  # fmt: skip
        t[k], rec_f[k], rec_f_ref[k], rec_x_r[k], rec_x_d[k] = t_k, f, f_ref, x_r, aux[1]
        for i in range(3):
            q_true[k, i] = state[i]
        while plate < event_samples.size and event_samples[plate] <= k:
            plate += 1
            g = plates[plate]
        if not advance_steps(state, out[0], n_substeps, g, joints, links, work):
            return k, BAD_COMMAND
        if code >= 0 and modifier_state[REQUEST] != 0.0:
            return k + 1, SERVICE
    return n, DONE


def run_force_loop(
    plant: Plant, controllers: JointControllers, source: ImpedanceSetpointSource, dt: float
) -> RunResult:
    """Close the loop for ``len(source)`` periods from the plant's current state.

    Returns the joint signals (the runner's :class:`~hydro.loops.runner.RunResult`) and fills
    ``source.record``.

    The source's controller (filter, set-point converter and modifier) is used and left in its final
    state, and so is the plant (its plate the last event's); its references (row 0 only unless
    ``source.moving``) and plate events are applied as the runner applies them.
    """
    n = len(source)
    t, q_true, log = np.empty(n), np.empty((n, 3)), np.empty((n, len(LOG_FIELDS) * 3))
    rec = source.record
    impedance = source.controller
    modifier = impedance.modifier
    filt = impedance.filter
    converter = impedance.joint_setpoints
    a2 = float(impedance.a2)
    pending = list(source.events)
    plates = np.array([plant.kernel_arrays[1], *plant.globals_after([e.changes for e in pending])])
    event_samples = np.array([e.sample for e in pending], dtype=np.int64)
    references = source.references
    measurement = plant.measure()
    noise = plant.noise_draws(n - 1)
    f_r = source.f_r
    x_r_row = (
        impedance.tool_state(measurement.q, measurement.qd)[0]
        if references is None
        else np.array(references[0], dtype=np.float64)
    )
    impedance.reset(measurement.q, measurement.qd, float(measurement.force), float(f_r[0]), x_r_row)
    aux = np.array([converter.theta1, 0.0, 0.0])
    rows = np.empty((N_OUT_ROWS, 3))
    rows[:2] = measurement.q, measurement.qd
    state, _, joints, links, work = plant.kernel_arrays
    if modifier is None:
        code, parameters, modifier_state = -1, np.zeros(0), np.zeros(4)
    else:
        code, parameters, modifier_state = modifier.code, modifier.kernel_parameters, modifier.kernel_state
    moving = source.moving and references is not None
    rows_of_references = references if moving and references is not None else np.zeros((1, 3))
    scratch = np.empty((N_OUTER_WORK, 3))  # the outer tick's work rows (the kernel cannot allocate)
    k, why = 0, SERVICE
    while why == SERVICE:
        k, why = force_loop_kernel(
            k, dt, state, plates, event_samples, joints, links, work, plant.params.steps_in(dt),
            rows, float(measurement.force), noise, plant.params.sensor_noise > 0.0, plant.params.sensor_range,
            f_r, rows_of_references, moving, x_r_row,
            code, parameters, modifier_state, modifier is not None and reports_estimates(modifier),
            filt.live_state, filt.coefficients, filt.form_code, a2, aux, converter.joint_limits,
            *controllers.kernel_arrays,
            t, q_true, log, rec.f, rec.f_ref, rec.x_r, rec.x_d, rec.x_e_hat, rec.k_e_hat, rec.status,
            scratch,
        )  # fmt: skip
        if why == SERVICE and modifier is not None:
            modifier.service()
            if reports_estimates(modifier):  # the estimates of the tick that asked are the service's
                rec.estimates(k - 1, modifier.estimates())
    last = k if why == BAD_COMMAND else k - 1  # the last period whose plate events were applied
    plant.set_globals(plates[int(np.searchsorted(event_samples, last, side="right"))])
    converter.theta1 = float(aux[0])
    converter.clamp_count += int(aux[2])
    if why == BAD_COMMAND:
        raise ValueError(f"u must be 3 finite numbers, got {controllers.kernel_arrays.out[0]!r}")
    blocks = {name: log[:, 3 * i : 3 * i + 3].copy() for i, name in enumerate(LOG_FIELDS)}
    return RunResult(t=t, q_true=q_true, **blocks)
