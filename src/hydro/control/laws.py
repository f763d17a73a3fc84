"""Per-tick mathematics of every joint position-control law of thesis ch. 4.2 (numba kernels).

All laws share the form u = k_p·e_θ + k_i·I with e_θ = θ_d − θ; they differ in how the error integral I is
updated. One kernel, :func:`law_step`, serves every law (selected by the integer id = index in
:data:`hydro.control.gains.LAWS`) so that the closed loop makes one compiled call per control period.

Laws (thesis equations):

* ``p`` — u = k_p·e_θ (4.2.1).
* ``pi`` — linear PI, I ← I + e_θ·Δt, integral gain ``k_i_pi`` (4.2.2); winds up under saturation.
* ``pi_antiwindup`` — tracking anti-wind-up (4.5): the integral term (kept in volts) is driven back by
  k_t·e_s, e_s = v − sat(v). The correction is limited to k_t·Δt ≤ 1 (a full reset per period): with the
  thesis's k_t = 650 /s at Δt = 2 ms, k_t·Δt = 1.3 would over-correct and pull the output inside the limit.
* ``rate_varying`` — Morse (4.6)/(4.7): I ← (I + e_θΔt)·α/(α + θ̇²).
* ``modified_rate_varying`` — (4.8): the factor uses the velocity error ė_θ = θ̇_d − θ̇, fixed α.
* ``modified_rate_varying_alpha`` — (4.8) with α = α_max(γ + |θ̇_d|/θ̇_max) (4.9).
* ``deadband_comp`` — (4.8)+(4.9) plus the augmentation of Fig. 4.30: u_aug = U_0·sign(u) where
  |u| ≥ U_min, 0 inside (the "off" position).
* ``deadband_hysteresis`` — (4.8)+(4.9) plus the augmentation with hysteresis of Fig. 4.32: ±U_0, switched
  only when u has definitely changed sign (passed ∓U_min); 0 only before the first switch.
* ``npi`` — the nonlinear PI: (4.9), the stiction-induced velocity-error estimate (4.10), the
  velocity-error-triggered integral augmentation (4.11) — at most once per detection episode — and the
  braking-acceleration term (4.12)/(4.13).

Velocities inside the factors are SI (rad/s); ``gains.yaml`` holds α in (deg/s)² and is converted on load.
"""

from __future__ import annotations

import numpy as np
from numba import njit

# indices into the gains vector (order of hydro.control.gains.GAIN_NAMES; a test checks it)
G_K_P = 0
G_K_I = 1
G_K_I_PI = 2
G_K_T = 3
G_ALPHA_MORSE = 4
G_ALPHA = 5
G_ALPHA_MAX = 6
G_THETA_DOT_MAX = 7
G_GAMMA = 8
G_BETA = 9
G_E_DOT_MIN = 10
G_U_LOWER = 11
G_U_UPPER = 12
G_K_A = 13
G_U_MIN = 14
G_U_0 = 15
G_U_SAT = 16
N_GAINS = 17

# law ids (index in hydro.control.gains.LAWS)
LAW_P = 0
LAW_PI = 1
LAW_PI_ANTIWINDUP = 2
LAW_RATE_VARYING = 3
LAW_MODIFIED_RATE_VARYING = 4
LAW_MODIFIED_RATE_VARYING_ALPHA = 5
LAW_DEADBAND_COMP = 6
LAW_DEADBAND_HYSTERESIS = 7
LAW_NPI = 8

# law state, per joint
S_INTEGRAL = 0  #: error integral I (rad·s); for pi_antiwindup the integral term itself (V)
S_AUGMENT = 1  #: deadband augmentation currently added (V)
S_DETECTION = 2  #: sign of the current stiction detection episode (-1, 0, +1)
S_FIRED = 3  #: 1 once the augmentation fired in the current episode
S_N_FIRED = 4  #: augmentations so far (diagnostic)
S_E_STICTION = 5  #: last ė_stiction of (4.10), rad/s (diagnostic)
S_FACTOR = 6  #: last rate-varying factor (diagnostic)
S_V = 7  #: last unsaturated output (V) (diagnostic)
N_LAW_STATE = 8


@njit(cache=True, inline="always")
def saturate(v: float, limit: float) -> float:
    """Clip ``v`` to ±``limit``."""
    if v > limit:
        return limit
    if v < -limit:
        return -limit
    return v


@njit(cache=True, inline="always")
def rate_factor(alpha: float, velocity: float) -> float:
    """The rate-varying factor α/(α + v²) of (4.7)/(4.8): 1 at v = 0, falling continuously towards 0."""
    return alpha / (alpha + velocity * velocity)


@njit(cache=True, inline="always")
def alpha_of_setpoint_velocity(
    alpha_max: float, gamma: float, theta_dot_max: float, theta_dot_d: float
) -> float:
    """α = α_max(γ + |θ̇_d|/θ̇_max) (4.9)."""
    return alpha_max * (gamma + abs(theta_dot_d) / theta_dot_max)


@njit(cache=True, inline="always")
def stiction_velocity_error(theta_dot_d: float, theta_dot: float, beta: float) -> float:
    """ė_stiction = (θ̇_d − θ̇)/(1 + β(θ̇/θ̇_d)²) (4.10), written as (θ̇_d − θ̇)θ̇_d²/(θ̇_d² + βθ̇²).

    The second form is the same function without the division by θ̇_d: it is 0 when the set-point is at rest.
    """
    denominator = theta_dot_d * theta_dot_d + beta * theta_dot * theta_dot
    if denominator == 0.0:
        return 0.0
    return float((theta_dot_d - theta_dot) * theta_dot_d * theta_dot_d / denominator)


@njit(cache=True, inline="always")
def braking_acceleration(theta_dot_d: float, theta_ddot_d: float) -> float:
    """θ̈_braking = θ̈_d when θ̈_d·θ̇_d < 0 (the set-point is slowing down), else 0 (4.13)."""
    if theta_ddot_d * theta_dot_d < 0.0:
        return theta_ddot_d
    return 0.0


@njit(cache=True, inline="always")
def _modified_alpha_u(
    g: np.ndarray, s: np.ndarray, e: float, theta_dot: float, theta_dot_d: float, dt: float
) -> float:
    """Return u of (4.8)+(4.9) (integral updated in ``s``), before any augmentation and saturation."""
    alpha = alpha_of_setpoint_velocity(g[G_ALPHA_MAX], g[G_GAMMA], g[G_THETA_DOT_MAX], theta_dot_d)
    f = rate_factor(alpha, theta_dot_d - theta_dot)
    s[S_FACTOR] = f
    s[S_INTEGRAL] = (s[S_INTEGRAL] + e * dt) * f
    return float(g[G_K_P] * e + g[G_K_I] * s[S_INTEGRAL])


@njit(cache=True, inline="always")
def _npi_u(
    g: np.ndarray,
    s: np.ndarray,
    e: float,
    theta_dot: float,
    theta_dot_d: float,
    theta_ddot_d: float,
    dt: float,
) -> float:
    """Return u of the NPI controller, (4.9)-(4.13), before saturation."""
    k_p = g[G_K_P]
    k_i = g[G_K_I]
    alpha = alpha_of_setpoint_velocity(g[G_ALPHA_MAX], g[G_GAMMA], g[G_THETA_DOT_MAX], theta_dot_d)
    f = rate_factor(alpha, theta_dot_d - theta_dot)
    s[S_FACTOR] = f
    braking = braking_acceleration(theta_dot_d, theta_ddot_d)
    integral = (s[S_INTEGRAL] + e * dt + g[G_K_A] * braking * dt) * f  # (4.12)
    u = k_p * e + k_i * integral
    e_stiction = stiction_velocity_error(theta_dot_d, theta_dot, g[G_BETA])
    s[S_E_STICTION] = e_stiction
    detection = 0.0
    if e_stiction > g[G_E_DOT_MIN]:
        detection = 1.0
    elif e_stiction < -g[G_E_DOT_MIN]:
        detection = -1.0
    if detection != s[S_DETECTION]:  # a new episode starts (or the last one ended)
        s[S_DETECTION] = detection
        s[S_FIRED] = 0.0
    if detection != 0.0 and s[S_FIRED] == 0.0 and k_i > 0.0:  # (4.11), once per episode
        if detection > 0.0 and 0.0 < u < g[G_U_UPPER]:
            integral = (g[G_U_UPPER] - k_p * e) / k_i
            u = g[G_U_UPPER]
            s[S_FIRED] = 1.0
            s[S_N_FIRED] += 1.0
        elif detection < 0.0 and -g[G_U_LOWER] < u < 0.0:
            integral = (-g[G_U_LOWER] - k_p * e) / k_i
            u = -g[G_U_LOWER]
            s[S_FIRED] = 1.0
            s[S_N_FIRED] += 1.0
    s[S_INTEGRAL] = integral
    return float(u)


@njit(cache=True, inline="always")
def law_step(
    law: int,
    g: np.ndarray,
    s: np.ndarray,
    e: float,
    theta_dot: float,
    theta_dot_d: float,
    theta_ddot_d: float,
    dt: float,
) -> float:
    """One control period of ``law`` for one joint; returns the saturated output u (V).

    Parameters
    ----------
    law : law id (index in ``LAWS``)
    g : gains vector (SI, order of ``GAIN_NAMES``)
    s : this joint's law state (updated in place)
    e : position error e_θ = θ_d − θ (rad)
    theta_dot : estimated joint velocity θ̇ (rad/s)
    theta_dot_d, theta_ddot_d : set-point velocity and acceleration (rad/s, rad/s²)
    dt : control period Δt (s)
    """
    k_p = g[G_K_P]
    u_sat = g[G_U_SAT]
    if law == LAW_P:
        v = k_p * e
    elif law == LAW_PI:
        s[S_INTEGRAL] += e * dt
        v = k_p * e + g[G_K_I_PI] * s[S_INTEGRAL]
    elif law == LAW_PI_ANTIWINDUP:  # (4.5), integral term in volts
        raised = s[S_INTEGRAL] + g[G_K_I] * e * dt
        v_free = k_p * e + raised
        e_s = v_free - saturate(v_free, u_sat)
        s[S_INTEGRAL] = raised - min(g[G_K_T] * dt, 1.0) * e_s
        v = k_p * e + s[S_INTEGRAL]
    elif law == LAW_RATE_VARYING:  # (4.6)
        f = rate_factor(g[G_ALPHA_MORSE], theta_dot)
        s[S_FACTOR] = f
        s[S_INTEGRAL] = (s[S_INTEGRAL] + e * dt) * f
        v = k_p * e + g[G_K_I] * s[S_INTEGRAL]
    elif law == LAW_MODIFIED_RATE_VARYING:  # (4.8), fixed α
        f = rate_factor(g[G_ALPHA], theta_dot_d - theta_dot)
        s[S_FACTOR] = f
        s[S_INTEGRAL] = (s[S_INTEGRAL] + e * dt) * f
        v = k_p * e + g[G_K_I] * s[S_INTEGRAL]
    elif law == LAW_MODIFIED_RATE_VARYING_ALPHA:
        v = _modified_alpha_u(g, s, e, theta_dot, theta_dot_d, dt)
    elif law == LAW_DEADBAND_COMP:  # Fig. 4.30
        v = _modified_alpha_u(g, s, e, theta_dot, theta_dot_d, dt)
        if v >= g[G_U_MIN]:
            s[S_AUGMENT] = g[G_U_0]
        elif v <= -g[G_U_MIN]:
            s[S_AUGMENT] = -g[G_U_0]
        else:
            s[S_AUGMENT] = 0.0
        v += s[S_AUGMENT]
    elif law == LAW_DEADBAND_HYSTERESIS:  # Fig. 4.32
        v = _modified_alpha_u(g, s, e, theta_dot, theta_dot_d, dt)
        if v >= g[G_U_MIN]:
            s[S_AUGMENT] = g[G_U_0]
        elif v <= -g[G_U_MIN]:
            s[S_AUGMENT] = -g[G_U_0]
        v += s[S_AUGMENT]
    else:  # LAW_NPI
        v = _npi_u(g, s, e, theta_dot, theta_dot_d, theta_ddot_d, dt)
    s[S_V] = v
    return saturate(v, u_sat)
