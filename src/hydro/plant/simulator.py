"""The fixed-step integrator of the whole plant: one numba call advances every joint (thesis §3.6).

State, parameters and inputs are packed into float64 arrays (indices below) so the step loop
:func:`advance_steps` is a single ``njit`` function of (state, inputs, parameters).

Integrator (per step dt, default 0.2 ms): the chamber pressures are advanced first — the piston's
volume change of the last position step on the exact adiabat of the trapped oil, then the valve and
leakage flows with a linearly implicit (Rosenbrock–Euler) step in the chamber's own orifice
conductance, stable however stiff the laminar orifice region or small the chamber volume; the joint
accelerations then use the new pressures (with the stick-slip friction solve) and the velocities and
positions follow by semi-implicit (symplectic) Euler. With closed valves this is symplectic Euler
on a conservative system, so the hydraulic spring–inertia modes (17–60 Hz) neither damp numerically
nor gain energy (ω·dt <= 0.08 here; stable for ω·dt < 2). Hydraulic natural frequency and the
justification of dt: see ``unimate.yaml`` (integrator.dt) and ``hydro bench plant``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from hydro.plant._jit import drop_stale_cache, inline_kernel, kernel, step_kernel
from hydro.plant.dynamics import rigid_body_terms_sc_into
from hydro.plant.friction import joint_accelerations_with_friction
from hydro.plant.hydraulics import chamber_volumes, port_area, pressure_step, valve_flows
from hydro.plant.kinematics import forward_kinematics_and_jacobian_into
from hydro.plant.params import PlantParams

#: Every file the step loop compiles in (numba notices changes of this one only): see drop_stale_cache.
_KERNEL_SOURCES = ("simulator.py", "friction.py", "hydraulics.py", "kinematics.py", "dynamics.py", "_jit.py")
drop_stale_cache(Path(__file__), [Path(__file__).parent / name for name in _KERNEL_SOURCES])

# --- state vector layout -------------------------------------------------------------------------
S_Q, S_QD, S_PA, S_PB, S_XSP, S_STUCK, S_DIR, S_VF = 0, 3, 6, 9, 12, 15, 18, 21
S_W, S_WD, S_STEP, S_UA = 24, 25, 26, 27  # plate deflection, its rate, step count, applied volts (3)
S_DQ = 30  # joint displacement of the last step (3): the piston volume change the pressures still owe
N_STATE = 33
N_WORK = 16  # rows of the scratch array of advance_steps

# --- global parameter vector ---------------------------------------------------------------------
(
    G_DT,
    G_G,
    G_A2,
    G_D2,
    G_PS,
    G_PR,
    G_RIPA,
    G_RIPF,
    G_RHO,
    G_BETA,
    G_LAM,
    G_R1,
    G_R2,
    G_KSP,
    G_OV,
    G_UMAX,
    G_TAU,
    G_CD,
    G_KS,
    G_CS,
    G_VTAU,
    G_XE,
    G_KE,
    G_CE,
    G_ME,
    G_NX,
    G_NY,
    G_NZ,
) = range(28)
N_GLOBAL = 28

# --- per-joint parameter matrix columns ----------------------------------------------------------
(J_ARM, J_AA, J_AB, J_QMIN, J_QMAX, J_VA, J_VB, J_FS, J_FC, J_B, J_VS, J_LEAK, J_ENC, J_IA) = range(14)
N_JOINT = 14


def pack_globals(p: PlantParams) -> np.ndarray:
    """Pack the plant parameters into the global parameter vector (``G_*`` slots, ``N_GLOBAL`` long)."""
    g = np.zeros(N_GLOBAL)
    g[G_DT], g[G_G], g[G_A2], g[G_D2] = p.dt, p.g, p.a2, p.d2
    g[G_PS], g[G_PR], g[G_RIPA], g[G_RIPF] = p.p_s, p.p_r, p.ripple_amplitude, p.ripple_frequency
    g[G_RHO], g[G_BETA], g[G_LAM] = p.rho, p.beta, p.laminar_dp
    g[G_R1], g[G_R2], g[G_KSP], g[G_OV], g[G_UMAX], g[G_TAU], g[G_CD] = (
        p.r1,
        p.r2,
        p.k_sp,
        p.overlap,
        p.u_max,
        p.valve_tau,
        p.C_d,
    )
    g[G_KS], g[G_CS], g[G_VTAU] = p.k_s, p.c_s, p.velocity_filter_tau
    g[G_XE], g[G_KE], g[G_CE], g[G_ME] = p.x_e, p.k_e, p.c_e, p.m_e
    g[G_NX : G_NZ + 1] = p.plate_normal
    return g


def pack_joints(p: PlantParams) -> np.ndarray:
    """Pack the per-joint plant parameters into a (3, ``N_JOINT``) matrix (``J_*`` columns)."""
    j = np.zeros((3, N_JOINT))
    j[:, J_ARM], j[:, J_AA], j[:, J_AB] = p.moment_arm, p.area_a, p.area_b
    j[:, J_QMIN], j[:, J_QMAX] = p.q_min, p.q_max
    j[:, J_VA], j[:, J_VB] = p.dead_volume_a, p.dead_volume_b
    j[:, J_FS], j[:, J_FC], j[:, J_B], j[:, J_VS] = (
        p.static_friction,
        p.coulomb_friction,
        p.viscous_friction,
        p.stribeck_velocity,
    )
    j[:, J_LEAK], j[:, J_ENC], j[:, J_IA] = p.leakage, p.encoder_resolution, p.actuator_inertia
    return j


@kernel
def quantise(value: float, resolution: float) -> float:
    """Incremental-encoder reading: the nearest whole count (counts referenced to q = 0)."""
    return math.floor(value / resolution + 0.5) * resolution


@inline_kernel
def contact(
    state: np.ndarray, g: np.ndarray, position: np.ndarray, velocity: np.ndarray
) -> tuple[float, float, float]:
    """(force on the arm along the plate normal, sensor reading, penetration) for the current state.

    Penetration x - x_e with x = -n·p (x = -z for the default normal): contact only when > 0 (5.1).
    Rigid sensor (k_s = 0): f = k_e·pen + c_e·ṗen, never pulling. Compliant sensor: the plate is
    deflected by ``state[S_W]`` and the sensor reads its spring k_s·(pen - w) (3.16).
    """
    n0, n1, n2 = g[G_NX], g[G_NY], g[G_NZ]
    pen = -(n0 * position[0] + n1 * position[1] + n2 * position[2]) - g[G_XE]
    pen_rate = -(n0 * velocity[0] + n1 * velocity[1] + n2 * velocity[2])
    if g[G_KS] == 0.0:
        if pen <= 0.0:
            return 0.0, 0.0, pen
        force = max(g[G_KE] * pen + g[G_CE] * pen_rate, 0.0)
        return force, force, pen
    squeeze = pen - state[S_W]
    if squeeze <= 0.0:
        return 0.0, 0.0, pen
    force = max(g[G_KS] * squeeze + g[G_CS] * (pen_rate - state[S_WD]), 0.0)
    return force, g[G_KS] * squeeze, pen


@inline_kernel
def _plate_step(state: np.ndarray, g: np.ndarray, pen: float, pen_rate: float, force: float) -> None:
    """Advance the plate deflection w (3.14b) when the sensor is compliant."""
    dt = g[G_DT]
    if g[G_KS] == 0.0:
        return
    w, wd = state[S_W], state[S_WD]
    if g[G_ME] > 0.0:
        wd += dt * (force - g[G_KE] * w - g[G_CE] * wd) / g[G_ME]
        state[S_WD] = wd
        state[S_W] = w + dt * wd
        return
    # massless plate: implicit Euler of k_s(pen - w) + c_s(ṗen - ẇ) = k_e w + c_e ẇ
    damping = (g[G_CS] + g[G_CE]) / dt
    w_new = (g[G_KS] * pen + g[G_CS] * pen_rate + damping * w) / (g[G_KS] + g[G_KE] + damping)
    if w_new >= pen:  # separated: the plate relaxes on its own support
        w_new = (g[G_CE] / dt) * w / (g[G_KE] + g[G_CE] / dt)
    state[S_WD] = (w_new - w) / dt
    state[S_W] = w_new


@step_kernel
def advance_steps(
    state: np.ndarray,
    u: np.ndarray,
    n_steps: int,
    g: np.ndarray,
    jp: np.ndarray,
    links: np.ndarray,
    work: np.ndarray,
) -> bool:
    """Advance ``state`` in place by ``n_steps`` integrator steps holding valve voltages ``u``.

    ``work`` is a (N_WORK, 3) scratch array, so the call allocates nothing.

    Returns False (and leaves ``state`` untouched) when ``u`` is not finite.
    """
    for i in range(3):
        if not math.isfinite(u[i]):
            return False
    dt = g[G_DT]
    u_sat, tau, accel, friction, scratch = work[6], work[7], work[8], work[9], work[10]
    velocity, position, h, grav, areas = work[11], work[12], work[13], work[14], work[15]
    M, jac = work[0:3], work[3:6]
    for i in range(3):
        u_sat[i] = min(max(u[i], -g[G_UMAX]), g[G_UMAX])
        state[S_UA + i] = u_sat[i]
    lag = 1.0 - math.exp(-dt / g[G_TAU]) if g[G_TAU] > 0.0 else 1.0
    filt = 1.0 - math.exp(-dt / g[G_VTAU]) if g[G_VTAU] > 0.0 else 1.0
    q = state[S_Q : S_Q + 3]
    qd = state[S_QD : S_QD + 3]
    stuck = state[S_STUCK : S_STUCK + 3]
    direction = state[S_DIR : S_DIR + 3]
    ia = jp[:, J_IA]
    f_static = jp[:, J_FS]
    f_coulomb = jp[:, J_FC]
    viscous = jp[:, J_B]
    v_stribeck = jp[:, J_VS]
    two_pi_f = 2.0 * math.pi * g[G_RIPF]
    have_area = False
    for _ in range(n_steps):
        t = state[S_STEP] * dt
        # without ripple (the default) p_s + 0·sin(…) is p_s itself: the sine is skipped, not the float
        p_s = g[G_PS] + g[G_RIPA] * math.sin(two_pi_f * t) if g[G_RIPA] != 0.0 else g[G_PS]
        p_relief = g[G_PS] + g[G_RIPA]  # port relief valves: at the highest supply pressure
        s2, c2 = forward_kinematics_and_jacobian_into(q, g[G_A2], position, jac)
        for i in range(3):
            velocity[i] = jac[i, 0] * qd[0] + jac[i, 1] * qd[1] + jac[i, 2] * qd[2]
        f_n, _, pen = contact(state, g, position, velocity)
        pen_rate = -(g[G_NX] * velocity[0] + g[G_NY] * velocity[1] + g[G_NZ] * velocity[2])
        for i in range(3):
            x_sp = state[S_XSP + i]
            state[S_XSP + i] = x_sp + lag * (g[G_KSP] * u_sat[i] - x_sp)
            arm = jp[i, J_ARM]
            stroke = arm * (jp[i, J_QMAX] - jp[i, J_QMIN])
            x_now = arm * (q[i] - jp[i, J_QMIN])
            v_a, v_b = chamber_volumes(x_now, stroke, jp[i, J_AA], jp[i, J_AB], jp[i, J_VA], jp[i, J_VB])
            p_a, p_b = state[S_PA + i], state[S_PB + i]
            if state[S_DQ + i] != 0.0:
                # piston term of (3.21) on the exact adiabat of the trapped oil over the last position
                # step: p + β·ln V is invariant, so the compression energy is a function of x alone and
                # the oil columns store and return energy without drift (a β/V·A·ẋ Euler term gains energy)
                v_a0, v_b0 = chamber_volumes(
                    x_now - arm * state[S_DQ + i], stroke, jp[i, J_AA], jp[i, J_AB], jp[i, J_VA], jp[i, J_VB]
                )
                p_a += g[G_BETA] * math.log(v_a0 / v_a)
                p_b += g[G_BETA] * math.log(v_b0 / v_b)
            if lag != 1.0 or not have_area:  # without the valve lag x_sp, hence the area, is constant
                areas[i] = port_area(state[S_XSP + i], g[G_OV], g[G_R1], g[G_R2])
            q_a, q_b, s_a, s_b = valve_flows(areas[i], p_a, p_b, p_s, g[G_PR], g[G_CD], g[G_RHO], g[G_LAM])
            leak = jp[i, J_LEAK] * (p_a - p_b)
            p_a = pressure_step(p_a, dt, g[G_BETA] / v_a, q_a - leak, s_a - jp[i, J_LEAK], g[G_PR], p_relief)
            p_b = pressure_step(p_b, dt, g[G_BETA] / v_b, q_b + leak, s_b - jp[i, J_LEAK], g[G_PR], p_relief)
            state[S_PA + i], state[S_PB + i] = p_a, p_b
            tau[i] = arm * (p_a * jp[i, J_AA] - p_b * jp[i, J_AB])
        rigid_body_terms_sc_into(s2, c2, q, qd, g[G_A2], g[G_D2], links, ia, g[G_G], M, h, grav)
        for i in range(3):
            # M q̈ = τ - h - D - Jᵀ F with F = -f·n the force the tool exerts on the plate (3.11)
            tau[i] += (
                -h[i] - grav[i] + f_n * (jac[0, i] * g[G_NX] + jac[1, i] * g[G_NY] + jac[2, i] * g[G_NZ])
            )
        joint_accelerations_with_friction(
            M, tau, qd, stuck, direction, f_static, f_coulomb, viscous, v_stribeck, accel, friction, scratch
        )
        for i in range(3):
            before = q[i]
            if stuck[i] != 0.0:
                qd[i] = 0.0
            else:
                old = qd[i]
                new = old + dt * accel[i]
                reference = old if old != 0.0 else direction[i]
                hold = -tau[i]  # friction that would keep this joint still, the others accelerating
                for j in range(3):
                    if j != i:
                        hold += M[i, j] * accel[j]
                if reference * new <= 0.0 and abs(hold) <= f_static[i]:
                    # the velocity reaches zero within the step and static friction can hold the
                    # joint there: stick (Karnopp). Otherwise the joint reverses without sticking.
                    stuck[i] = 1.0
                    qd[i] = 0.0
                else:
                    qd[i] = new
                    q[i] += dt * new
                if q[i] < jp[i, J_QMIN] or q[i] > jp[i, J_QMAX]:  # inelastic end stop of the actuator
                    q[i] = min(max(q[i], jp[i, J_QMIN]), jp[i, J_QMAX])
                    qd[i] = 0.0
                    stuck[i] = 1.0
            state[S_DQ + i] = q[i] - before
        have_area = True
        _plate_step(state, g, pen, pen_rate, f_n)
        for i in range(3):
            state[S_VF + i] += filt * (quantise(q[i], jp[i, J_ENC]) - state[S_VF + i])
        state[S_STEP] += 1.0
    return True


#: Rows of :func:`outputs`: q (encoder), qd (published), effort, p_a, p_b, x_sp, u, and [t, force, p_s].
N_OUT_ROWS = 8


@kernel
def outputs(state: np.ndarray, g: np.ndarray, jp: np.ndarray) -> np.ndarray:
    """Everything the driver publishes at the current state, as (N_OUT_ROWS, 3) rows (noise-free)."""
    out = np.empty((N_OUT_ROWS, 3))
    outputs_into(state, g, jp, out)
    return out


@kernel
def sensor_force(reading: float, draw: float, noisy: bool, sensor_range: float) -> float:
    """Return the force sensor's output, clipped to [0, range].

    The output is the reading plus the sample's noise ``draw`` (when ``noisy``), clipped to [0, range].
    """
    force = reading + draw if noisy else reading
    return min(max(force, 0.0), sensor_range)


@step_kernel
def outputs_into(state: np.ndarray, g: np.ndarray, jp: np.ndarray, out: np.ndarray) -> None:
    """:func:`outputs` into ``out`` (N_OUT_ROWS, 3), allocating nothing."""
    q = state[S_Q : S_Q + 3]
    qd = state[S_QD : S_QD + 3]
    position = out[7]  # scratch until the last row is written
    jac = out[2:5]  # scratch until rows 2-4 are written (no allocation: this runs every control period)
    forward_kinematics_and_jacobian_into(q, g[G_A2], position, jac)
    velocity = out[6]  # scratch
    for i in range(3):
        velocity[i] = jac[i, 0] * qd[0] + jac[i, 1] * qd[1] + jac[i, 2] * qd[2]
    _, reading, _ = contact(state, g, position, velocity)
    for i in range(3):
        q_enc = quantise(q[i], jp[i, J_ENC])
        out[0, i] = q_enc
        out[1, i] = (q_enc - state[S_VF + i]) / g[G_VTAU] if g[G_VTAU] > 0.0 else qd[i]
        out[2, i] = jp[i, J_ARM] * (state[S_PA + i] * jp[i, J_AA] - state[S_PB + i] * jp[i, J_AB])
        out[3, i] = state[S_PA + i]
        out[4, i] = state[S_PB + i]
        out[5, i] = state[S_XSP + i]
        out[6, i] = state[S_UA + i]
    t = state[S_STEP] * g[G_DT]
    out[7, 0] = t
    out[7, 1] = reading
    out[7, 2] = g[G_PS] + g[G_RIPA] * math.sin(2.0 * math.pi * g[G_RIPF] * t) if g[G_RIPA] != 0.0 else g[G_PS]
