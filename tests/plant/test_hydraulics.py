"""Valve and chamber hydraulics: the Moog port-area law (3.19) and the orifice flows (3.17)/(3.18)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hydro.plant.calibrate import CALIBRATION_POSE, hydraulic_natural_frequency
from hydro.plant.dynamics import mass_matrix
from hydro.plant.hydraulics import chamber_volumes, orifice_flow, port_area, port_area_opening
from hydro.plant.params import load_params

P = load_params()
R1, R2, OVERLAP = P.r1, P.r2, P.overlap


def area_3_19(x: float) -> float:
    """Eq. (3.19) transcribed branch by branch (x measured from the port edge, no deadband)."""
    r1, r2 = R1, R2
    if 0.0 <= x <= r1 - r2:
        return 2 * (r1**2 * math.acos((r1 - x) / r1) - (r1 - x) * math.sqrt(2 * r1 * x - x**2))
    if x > r1 - r2:
        y = x - (r1 - r2)
        return 2 * (r1**2 * math.acos((r1 - x) / r1) - (r1 - x) * math.sqrt(2 * r1 * x - x**2)) + 4 * (
            r2**2 * math.acos((r2 - y) / r2) - (r2 - y) * math.sqrt(2 * r2 * y - y**2)
        )
    if r2 - r1 <= x < 0.0:
        return -2 * (r1**2 * math.acos((r1 + x) / r1) - (r1 + x) * math.sqrt(-2 * r1 * x - x**2))
    y = x + (r1 - r2)
    return -2 * (r1**2 * math.acos((r1 + x) / r1) - (r1 + x) * math.sqrt(-2 * r1 * x - x**2)) - 4 * (
        r2**2 * math.acos((r2 + y) / r2) - (r2 + y) * math.sqrt(-2 * r2 * y - y**2)
    )


@pytest.mark.parametrize("opening", [1e-7, 1e-6, 5e-5, 2e-4, 3.8e-4, 3.82e-4, 5e-4, 1e-3, 2.5e-3, 5.5e-3])
def test_port_area_matches_3_19_at_sample_points(opening: float) -> None:
    for sign in (1.0, -1.0):
        expected = area_3_19(sign * opening)
        got = port_area(sign * (opening + OVERLAP), OVERLAP, R1, R2)
        # abs: the literal (3.19) cancels for small openings (error ≈ 3e-19 m², i.e. 1e-16 m³/s of flow)
        assert got == pytest.approx(expected, rel=1e-12, abs=1e-18)


def test_port_area_is_continuous_at_r1_minus_r2() -> None:
    edge = R1 - R2
    eps = 1e-12
    jump = port_area_opening(edge + eps, R1, R2) - port_area_opening(edge - eps, R1, R2)
    # the slope there is the two large holes' chord 2·2·sqrt(2 r1 h - h²): a jump beyond it is a discontinuity
    chord = 4.0 * math.sqrt(2 * R1 * edge - edge**2)
    assert 0.0 < jump <= 2 * eps * chord * (1 + 1e-3)


def test_port_area_is_monotone_over_the_stroke() -> None:
    x = np.linspace(-P.max_stroke, P.max_stroke, 20001)
    area = np.array([port_area(v, OVERLAP, R1, R2) for v in x])
    assert np.all(np.diff(area) >= 0.0)
    opening = np.abs(x) - OVERLAP
    moving = (opening > 0) & (opening < 2 * R1)  # until every hole is fully uncovered
    assert np.all(np.diff(area)[moving[1:] & moving[:-1]] > 0.0)


def test_port_area_is_zero_inside_the_overlap_deadband() -> None:
    inside = np.linspace(-OVERLAP, OVERLAP, 101)
    assert all(port_area(v, OVERLAP, R1, R2) == 0.0 for v in inside)
    assert port_area(OVERLAP * 1.001, OVERLAP, R1, R2) > 0.0
    assert port_area(-OVERLAP * 1.001, OVERLAP, R1, R2) < 0.0


def test_deadband_is_six_percent_of_the_spool_stroke() -> None:
    # thesis §3.1: deadband ≈ 6 % of the maximum spool stroke
    assert OVERLAP / P.max_stroke == pytest.approx(0.06, rel=0.01)


def test_orifice_flow_is_smooth_at_the_laminar_transition_and_finite_at_zero() -> None:
    area, lam = 1e-6, P.laminar_dp
    below, slope_below = orifice_flow(area, lam * (1 - 1e-9), P.C_d, P.rho, lam)
    above, slope_above = orifice_flow(area, lam * (1 + 1e-9), P.C_d, P.rho, lam)
    turbulent = P.C_d * area * math.sqrt(2 * lam / P.rho)
    assert below == pytest.approx(turbulent, rel=1e-8)
    assert above == pytest.approx(turbulent, rel=1e-8)
    assert slope_below == pytest.approx(slope_above, rel=1e-6)
    zero, slope_zero = orifice_flow(area, 0.0, P.C_d, P.rho, lam)
    assert zero == 0.0
    assert math.isfinite(slope_zero) and slope_zero > 0.0
    dp = np.linspace(-2 * lam, 2 * lam, 4001)
    flows = np.array([orifice_flow(area, v, P.C_d, P.rho, lam)[0] for v in dp])
    assert np.all(np.diff(flows) > 0.0)  # monotone: more pressure drop, more flow
    assert np.allclose(flows, -flows[::-1], rtol=0, atol=1e-20)  # reverse drop, reverse flow


def test_orifice_flow_is_the_turbulent_law_above_the_transition() -> None:
    area, dp = 2e-6, 3.5e6
    flow, _ = orifice_flow(area, dp, P.C_d, P.rho, P.laminar_dp)
    assert flow == pytest.approx(P.C_d * area * math.sqrt(2 * dp / P.rho), rel=1e-14)


def test_hydraulic_natural_frequencies_match_the_linearised_oil_springs() -> None:
    """The free oscillation ``hydro calibrate`` measures (valves closed, no friction) is a mode of the
    oil-column stiffness k_j = β r²(A_a²/V_a + A_b²/V_b) (3.21)/(3.22) on the arm's inertia (3.11)."""
    stiffness = []
    for j in range(3):
        arm = P.moment_arm[j]
        v_a, v_b = chamber_volumes(
            arm * (CALIBRATION_POSE[j] - P.q_min[j]),
            arm * (P.q_max[j] - P.q_min[j]),
            P.area_a[j],
            P.area_b[j],
            P.dead_volume_a[j],
            P.dead_volume_b[j],
        )
        stiffness.append(P.beta * arm**2 * (P.area_a[j] ** 2 / v_a + P.area_b[j] ** 2 / v_b))
    M = mass_matrix(CALIBRATION_POSE, P.a2, P.d2, P.links, P.actuator_inertia)
    modes = np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(M, np.diag(stiffness))).real)) / (2 * np.pi)
    measured = np.sort([hydraulic_natural_frequency(P, j) for j in range(3)])
    # 1 %: zero crossings are resolved to one step over ~8–25 half periods, and the start excites the
    # neighbouring modes a little
    assert measured == pytest.approx(modes, rel=0.01)
