"""PBIC with a perfect positioner on a spring (thesis Fig. 4.53): (4.14), (4.15) and (5.6)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hydro.base.clock import CONTROL_PERIOD
from hydro.estimation import steady_state_force
from hydro.impedance import ImpedanceFilter, TargetImpedance, study_target
from hydro.loops.ideal import simulate_perfect_positioner
from hydro.modifiers import make_modifier

T = CONTROL_PERIOD
X_E = 0.13
K_E = 7_200.0  # thesis 4.3.2
# Steady state reached to round-off: the slowest closed-loop pole of (4.14) decays as exp(−σt), σ ≥ 1/s here.
SETTLED = 1e-6


def tracking_filter() -> ImpedanceFilter:
    return ImpedanceFilter(study_target("force_tracking"), T)


def test_plain_pbic_settles_at_fraction_of_setpoint() -> None:
    """(4.15): f_ss = k_e/(K + k_e)·f_r, x_r at the plate; 150 N step, M = 500 kg, ζ = 1.2, K = 50 kN/m."""
    target = study_target("force_tracking")
    modifier = make_modifier("none", {"x_ref": X_E}, target_stiffness=float(target.K[2]))
    trace = simulate_perfect_positioner(
        tracking_filter(), modifier, np.full(10_000, 150.0), x_0=X_E, x_e=X_E, k_e=K_E
    )
    expected = K_E / (float(target.K[2]) + K_E) * 150.0
    assert trace.f[-1] == pytest.approx(expected, abs=SETTLED * 150.0)


def test_pre_amplification_removes_the_steady_state_error() -> None:
    """Pre-amplifying f_r by (K + k_e)/k_e (thesis 4.3.2) with the true k_e gives f_ss = f_r."""
    target = study_target("force_tracking")
    modifier = make_modifier(
        "none", {"x_ref": X_E, "pre_amplify": True, "k_e_hat": K_E}, target_stiffness=float(target.K[2])
    )
    trace = simulate_perfect_positioner(
        tracking_filter(), modifier, np.full(10_000, 150.0), x_0=X_E, x_e=X_E, k_e=K_E
    )
    assert trace.f[-1] == pytest.approx(150.0, abs=SETTLED * 150.0)
    np.testing.assert_allclose(trace.f_ref, 150.0 * (50_000.0 + K_E) / K_E)


def test_force_step_response_follows_closed_loop_transfer_function() -> None:
    """(4.14) with m_e = c_e = 0: F/F_r = k_e/(Ms² + Cs + K + k_e). The sampled loop adds one period of
    delay in the force path; compared one sample shifted, what is left is that delay's feedback effect,
    first order in ω_cl·T: |Δf| ≤ f_ss·ω_cl·T."""
    target = study_target("force_tracking")
    m, c, k = float(target.M[2]), float(target.C[2]), float(target.K[2])
    modifier = make_modifier("none", {"x_ref": X_E}, target_stiffness=k)
    trace = simulate_perfect_positioner(
        tracking_filter(), modifier, np.full(3_000, 150.0), x_0=X_E, x_e=X_E, k_e=K_E
    )
    omega = math.sqrt((k + K_E) / m)
    zeta = c / (2.0 * math.sqrt(m * (k + K_E)))
    final = K_E / (k + K_E) * 150.0
    roots = np.roots([1.0, 2.0 * zeta * omega, omega**2])  # overdamped: two real poles
    p1, p2 = sorted(roots.real)
    t = trace.t
    expected = final * (1.0 + (p2 * np.exp(p1 * t) - p1 * np.exp(p2 * t)) / (p1 - p2))
    shifted = np.interp(t, t + T, trace.f)
    assert np.max(np.abs(shifted - expected)) <= final * omega * T


@pytest.mark.parametrize(
    ("x_r", "f_r"), [(X_E, 1000.0), (X_E + 0.02, 0.0), (X_E + 0.01, 500.0), (X_E - 0.005, 800.0)]
)
@pytest.mark.parametrize("form", ["a", "b", "c"])
def test_steady_state_force_is_equation_5_6(x_r: float, f_r: float, form: str) -> None:
    """(5.6): f_ss = k_eq·(f_r/K + x_r − x_e) for any reference and set-point, every form."""
    target = study_target("force_regulation", form)
    k = float(target.K[2])
    k_e = 70_000.0
    modifier = make_modifier("none", {"x_ref": x_r}, target_stiffness=k)
    trace = simulate_perfect_positioner(
        ImpedanceFilter(target, T), modifier, np.full(15_000, f_r), x_0=X_E, x_e=X_E, k_e=k_e
    )
    expected = steady_state_force(f_r, x_r, X_E, k_e, k)
    assert expected > 0.0
    assert trace.f[-1] == pytest.approx(expected, abs=SETTLED * max(expected, 1.0))


def test_same_inputs_give_bit_identical_loop() -> None:
    runs = []
    for _ in range(2):
        modifier = make_modifier("indirect_adaptive", target_stiffness=10_000.0)
        target = study_target("force_regulation")
        runs.append(
            simulate_perfect_positioner(
                ImpedanceFilter(target, T), modifier, np.full(2_000, 1000.0), x_0=X_E, x_e=X_E, k_e=70_000.0
            ).f
        )
    np.testing.assert_array_equal(runs[0], runs[1])


def test_free_axes_do_not_move() -> None:
    filter_ = ImpedanceFilter(TargetImpedance.from_zeta("b", 125.0, 0.3, 500.0), T)
    modifier = make_modifier("integral")
    simulate_perfect_positioner(
        filter_, modifier, np.full(500, 100.0), x_0=0.0, x_e=0.1, k_e=1e4, free_axes=(0.8, -0.3, 0.0)
    )
    np.testing.assert_array_equal(filter_.state[0, :2], [0.8, -0.3])


@pytest.mark.parametrize("pre_amplify", [False, True])
def test_sine_tracking_gain_and_phase_follow_equation_4_14(pre_amplify: bool) -> None:
    """Thesis 4.3.2 tracking: 100 N, 0.1 Hz sine on k_e = 7 200 N/m. At steady state the force is the sine
    through (4.14) (times (K + k_e)/k_e when pre-amplified); the sampled loop's one-period delay changes
    gain and phase by O(ω_cl·T), the bound used (relative gain, and radians)."""
    target = study_target("force_tracking")
    m, c, k = float(target.M[2]), float(target.C[2]), float(target.K[2])
    overrides = {"x_ref": X_E, "pre_amplify": pre_amplify, "k_e_hat": K_E}
    modifier = make_modifier("none", overrides, target_stiffness=k)
    omega = 2.0 * math.pi * 0.1
    t = T * np.arange(round(40.0 / T))
    f_r = 200.0 + 100.0 * np.sin(omega * t)  # offset keeps the contact closed
    trace = simulate_perfect_positioner(tracking_filter(), modifier, f_r, x_0=X_E, x_e=X_E, k_e=K_E)
    last = t >= 20.0  # two periods of transient (slowest pole ≈ 1/s) long gone
    basis = np.column_stack((np.sin(omega * t[last]), np.cos(omega * t[last]), np.ones(last.sum())))
    (a, b, _), *_ = np.linalg.lstsq(basis, trace.f[last], rcond=None)
    response = K_E / complex(k + K_E - m * omega**2, c * omega)
    if pre_amplify:
        response *= (k + K_E) / K_E
    omega_cl = math.sqrt((k + K_E) / m)
    assert math.hypot(a, b) / 100.0 == pytest.approx(abs(response), rel=omega_cl * T)
    assert math.atan2(b, a) == pytest.approx(np.angle(response), abs=omega_cl * T)
