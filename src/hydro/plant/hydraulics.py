"""Valve and cylinder hydraulics of one joint (thesis §3.3, eqs. 3.15–3.24).

Closed-centre four-way spool valve with the Moog port-area law (3.19) behind a spool overlap
(the deadband), turbulent orifice flow (3.17)/(3.18) that turns laminar below a small pressure drop,
and chamber continuity (3.21) with position-dependent volumes (3.22). All functions are numba
``njit`` scalar kernels used inside the plant's step loop.
"""

from __future__ import annotations

import math

from hydro.plant._jit import kernel


@kernel
def circle_segment_area(radius: float, depth: float) -> float:
    """Area of a hole of ``radius`` uncovered to ``depth`` (clamped to [0, 2·radius]).

    r²·acos((r-h)/r) - (r-h)·√(2rh - h²) of (3.19), evaluated as r²·(θ - sin θ·cos θ) with the half
    angle θ = 2·asin(√(h/2r)) and a series for small θ: the literal form cancels catastrophically for
    small h (it even turns negative), which would break the monotonicity of the port area.
    """
    h = min(max(depth, 0.0), 2.0 * radius)
    theta = 2.0 * math.asin(math.sqrt(h / (2.0 * radius)))
    if theta < 1e-2:  # θ - sin θ cos θ = (2/3)θ³ - (2/15)θ⁵ + (4/315)θ⁷ - …
        t2 = theta * theta
        return radius * radius * theta * t2 * (2.0 / 3.0 - t2 * (2.0 / 15.0 - t2 * (4.0 / 315.0)))
    return radius * radius * (theta - math.sin(theta) * math.cos(theta))


@kernel
def port_area_opening(opening: float, r1: float, r2: float) -> float:
    """Moog port-area law (3.19) for a spool uncovering the ports by ``opening`` >= 0.

    Two holes of radius r1 open first; the four holes of radius r2 start opening once the opening
    passes r1 - r2, so the law is continuous there. Beyond full opening the area stays at its maximum.
    """
    area = 2.0 * circle_segment_area(r1, opening)
    if opening > r1 - r2:
        area += 4.0 * circle_segment_area(r2, opening - (r1 - r2))
    return area


@kernel
def port_area(x_sp: float, overlap: float, r1: float, r2: float) -> float:
    """Signed port area for spool position ``x_sp``: (3.19) behind the overlap deadband.

    Zero for |x_sp| <= overlap; positive (extending, supply to the cap side) for x_sp > overlap,
    negative (retracting) for x_sp < -overlap, as the lower branches of (3.19).
    """
    if x_sp > overlap:
        return port_area_opening(x_sp - overlap, r1, r2)
    if x_sp < -overlap:
        return -port_area_opening(-x_sp - overlap, r1, r2)
    return 0.0


@kernel
def orifice_flow(area: float, dp: float, C_d: float, rho: float, laminar_dp: float) -> tuple[float, float]:
    """Orifice flow Q = C_d·A·√(2Δp/ρ) (3.17)/(3.18) and its slope dQ/dΔp.

    Below ``laminar_dp`` the √ law is replaced by the odd cubic (5x - x³)/4 in x = Δp/laminar_dp,
    which matches the turbulent law's value and slope at the transition, is monotone, and has a
    finite slope at Δp = 0 (no √ singularity). Negative Δp gives reverse flow.
    """
    k = C_d * area * math.sqrt(2.0 / rho)
    a = abs(dp)
    if a >= laminar_dp:
        root = math.sqrt(a)
        flow = k * root
        slope = 0.5 * k / root
    else:
        x = a / laminar_dp
        root = math.sqrt(laminar_dp)
        flow = k * root * (5.0 * x - x * x * x) / 4.0
        slope = k * root * (5.0 - 3.0 * x * x) / (4.0 * laminar_dp)
    if dp < 0.0:
        flow = -flow
    return flow, slope


@kernel
def valve_flows(
    area: float, p_a: float, p_b: float, p_s: float, p_r: float, C_d: float, rho: float, laminar_dp: float
) -> tuple[float, float, float, float]:
    """Flows INTO the cap chamber (a) and rod chamber (b) and their slopes dQ_a/dp_a, dQ_b/dp_b.

    ``area`` is the signed port area: > 0 connects a to supply and b to return (3.17/3.18
    extending), < 0 connects a to return and b to supply (retracting).
    """
    if area >= 0.0:
        q_a, s_a = orifice_flow(area, p_s - p_a, C_d, rho, laminar_dp)
        q_bo, s_b = orifice_flow(area, p_b - p_r, C_d, rho, laminar_dp)
        return q_a, -q_bo, -s_a, -s_b
    q_ao, s_a = orifice_flow(-area, p_a - p_r, C_d, rho, laminar_dp)
    q_b, s_b = orifice_flow(-area, p_s - p_b, C_d, rho, laminar_dp)
    return -q_ao, q_b, -s_a, -s_b


@kernel
def chamber_volumes(
    x: float, stroke: float, area_a: float, area_b: float, dead_a: float, dead_b: float
) -> tuple[float, float]:
    """Chamber volumes (3.22): V_a = V̄_a + A_a·x, V_b = V̄_b + A_b·(stroke - x), x clamped to the stroke."""
    xc = min(max(x, 0.0), stroke)
    return dead_a + area_a * xc, dead_b + area_b * (stroke - xc)


@kernel
def pressure_step(
    p: float, dt: float, stiffness: float, flow: float, slope: float, p_lo: float, p_hi: float
) -> float:
    """One linearly implicit (Rosenbrock–Euler) step of ṗ = (β/V)·(Q(p) + …), kept in [p_lo, p_hi].

    ``stiffness`` is β/V, ``flow`` the net flow into the chamber (orifice and leakage) and
    ``slope`` its derivative with respect to this chamber's pressure (<= 0). Treating the orifice
    conductance implicitly makes the step stable however small the chamber volume; the bounds model
    the anti-cavitation check (return pressure) and port relief (supply pressure) valves.
    """
    new = p + dt * stiffness * flow / (1.0 - dt * stiffness * slope)
    return min(max(new, p_lo), p_hi)


@kernel
def fluid_energy(p: float, volume: float, beta: float) -> float:
    """Energy stored by compressing the fluid in ``volume`` from 0 to gauge pressure ``p``.

    For dp = -β·dV/V at fixed fluid mass, the work -∫p dV from p = 0 is β·V·(e^{p/β} - 1) - p·V
    (≈ V·p²/(2β) for p << β).
    """
    return beta * volume * math.expm1(p / beta) - p * volume
