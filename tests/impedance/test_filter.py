"""The discrete impedance filter against the continuous target impedance (2.4a/b/c), (4.2)–(4.4)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hydro.base.clock import CONTROL_PERIOD
from hydro.impedance.filter import ImpedanceFilter
from hydro.impedance.target import TargetImpedance, discretise, expm

T = CONTROL_PERIOD
# Thesis 4.3.1 free-space test: M = 125 kg, ζ = 0.3, K = 500 N/m.
M, ZETA, K = 125.0, 0.3, 500.0
ROUND_OFF = 1e-9  # relative: a few thousand exact-transition steps accumulate ~1e-13 per step


def second_order_step(t: np.ndarray, zeta: float, omega: float) -> tuple[np.ndarray, np.ndarray]:
    """Unit step response s(t) of ω²/(s² + 2ζωs + ω²) and its derivative, underdamped."""
    omega_d = omega * math.sqrt(1.0 - zeta**2)
    decay = np.exp(-zeta * omega * t)
    s = 1.0 - decay * (np.cos(omega_d * t) + zeta / math.sqrt(1.0 - zeta**2) * np.sin(omega_d * t))
    ds = decay * omega / math.sqrt(1.0 - zeta**2) * np.sin(omega_d * t)
    return s, ds


def run(filter_: ImpedanceFilter, steps: int, x_r: np.ndarray, e_f: np.ndarray) -> np.ndarray:
    return np.array([filter_.step(x_r, e_f)[0] for _ in range(steps)])


def free_space_filter(form: str) -> ImpedanceFilter:
    """At rest at the origin with x_r = 0 already in force, so a reference step at k = 0 is a jump."""
    filter_ = ImpedanceFilter(TargetImpedance.from_zeta(form, M, ZETA, K), T)
    filter_.reset(np.zeros(3), x_r=np.zeros(3))
    return filter_


def test_expm_matches_closed_form_rotation() -> None:
    angle = 2.7
    generator = np.array([[0.0, -angle], [angle, 0.0]])
    expected = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    np.testing.assert_allclose(expm(generator), expected, atol=1e-14)


@pytest.mark.parametrize("form", ["a", "b", "c"])
def test_force_step_samples_equal_continuous_target(form: str) -> None:
    """Step invariance: with f = 0 and a force step, the samples are the continuous M_F response exactly."""
    filter_ = free_space_filter(form)
    f_r = 100.0
    steps = 3000
    x_d = run(filter_, steps, np.zeros(3), np.array([0.0, 0.0, f_r]))[:, 2]
    t = T * np.arange(1, steps + 1)
    s, _ = second_order_step(t, ZETA, math.sqrt(K / M))
    np.testing.assert_allclose(x_d, f_r / K * s, rtol=0, atol=ROUND_OFF * f_r / K)


def test_free_space_step_overshoot_and_period_match_target() -> None:
    """Thesis 4.3.1: the apparent overshoot and period of the sampled response are the target's.

    Sampling misses the true peak by at most ½·|ẍ|·(T/2)² and a crossing time interpolated linearly is off
    by O(T²·ω): both tolerances below follow from T, not from the measured result.
    """
    filter_ = free_space_filter("b")
    f_r = 100.0
    x_d = run(filter_, 5000, np.zeros(3), np.array([0.0, 0.0, f_r]))[:, 2]
    final = f_r / K
    omega = math.sqrt(K / M)
    expected_overshoot = math.exp(-math.pi * ZETA / math.sqrt(1.0 - ZETA**2))
    peak_miss = 0.5 * omega**2 * final * (1.0 + expected_overshoot) * (T / 2.0) ** 2
    assert abs((x_d.max() - final) / final - expected_overshoot) <= peak_miss / final

    t = T * np.arange(1, x_d.size + 1)
    residual = x_d - final
    ups = np.flatnonzero((residual[:-1] < 0.0) & (residual[1:] >= 0.0))
    crossings = t[ups] - residual[ups] * T / (residual[ups + 1] - residual[ups])
    expected_period = 2.0 * math.pi / (omega * math.sqrt(1.0 - ZETA**2))
    assert crossings.size >= 2
    assert abs((crossings[1] - crossings[0]) - expected_period) <= 10.0 * omega * T**2


def test_position_reference_step_follows_each_form() -> None:
    """x_r step: (4.2) gives the plain second-order step, (4.3) adds (C/K)·ṡ, (4.4) is M_X = 1."""
    steps = 2000
    t = T * np.arange(1, steps + 1)
    omega = math.sqrt(K / M)
    s, ds = second_order_step(t, ZETA, omega)
    damping = 2.0 * ZETA * math.sqrt(M * K)
    step = np.array([0.0, 0.0, 0.05])
    expected = {"a": 0.05 * s, "b": 0.05 * (s + damping / K * ds), "c": np.full(steps, 0.05)}
    for form, response in expected.items():
        x_d = run(free_space_filter(form), steps, step, np.zeros(3))[:, 2]
        np.testing.assert_allclose(x_d, response, rtol=0, atol=ROUND_OFF * 0.05, err_msg=form)


def test_velocity_and_acceleration_are_the_target_derivatives() -> None:
    filter_ = free_space_filter("a")
    f_r = 100.0
    omega = math.sqrt(K / M)
    for k in range(1, 400):
        x_d, xd_dot, xd_ddot = filter_.step(np.zeros(3), np.array([0.0, 0.0, f_r]))
        _, ds = second_order_step(np.array([k * T]), ZETA, omega)
        assert xd_dot[2] == pytest.approx(f_r / K * ds[0], abs=ROUND_OFF * f_r / K * omega)
        assert M * xd_ddot[2] + 2 * ZETA * math.sqrt(M * K) * xd_dot[2] + K * x_d[2] == pytest.approx(f_r)


@pytest.mark.parametrize("form", ["a", "b", "c"])
def test_switching_on_at_rest_with_the_reference_at_the_arm_does_not_move_the_setpoint(form: str) -> None:
    """Reset at the arm's position: its equilibrium with x_r there; other axes held exactly."""
    filter_ = ImpedanceFilter(TargetImpedance.from_zeta(form, 500.0, 1.2, 50_000.0), T)
    position = np.array([0.9, 0.2, -0.13])
    filter_.reset(position)
    x_r = position + np.array([0.0, 0.0, -0.01])
    for _ in range(100):
        x_d, _, _ = filter_.step(x_r, np.zeros(3))
        np.testing.assert_array_equal(x_d[:2], position[:2])
    filter_ = ImpedanceFilter(TargetImpedance.from_zeta(form, 500.0, 1.2, 50_000.0), T)
    filter_.reset(position)
    x_d, xd_dot, _ = filter_.step(position, np.zeros(3))
    np.testing.assert_array_equal(x_d, position)
    np.testing.assert_array_equal(xd_dot, np.zeros(3))


def test_a_first_reference_elsewhere_is_a_step_each_form_takes_as_its_m_x() -> None:
    """x_r(0⁻) = x(0): a reference step at switch-on passes through (2.4c, M_X = 1), kicks the velocity by
    C/M·Δ (2.4b) or is filtered (2.4a) — the forms' transients differ (thesis 5.3.2, Figs 5.3/5.4)."""
    step = np.array([0.0, 0.0, 0.05])
    first = {}
    for form in ("a", "b", "c"):
        target = TargetImpedance.from_zeta(form, M, 1.0, K)
        filter_ = ImpedanceFilter(target, T)
        filter_.reset(np.zeros(3))
        first[form] = filter_.step(step, np.zeros(3))
    assert first["c"][0][2] == pytest.approx(0.05, abs=1e-15)  # passed straight through
    # (2.4a): only the spring's pull over one period, |Δx| ≤ ½·(K/M)·0.05·T².
    assert abs(first["a"][0][2]) <= 0.5 * K / M * 0.05 * T**2 * (1 + 1e-9)
    c_over_m = 2.0 * math.sqrt(K / M)  # ζ = 1
    assert first["b"][1][2] == pytest.approx(
        c_over_m * 0.05, rel=0.05
    )  # the velocity kick C/M·Δ, decayed over T


def test_taking_over_with_the_reference_in_force_applies_no_jump() -> None:
    filter_ = ImpedanceFilter(TargetImpedance.from_zeta("c", M, 1.0, K), T)
    filter_.reset(np.zeros(3), x_r=np.array([0.0, 0.0, 0.05]))
    x_d, _, _ = filter_.step(np.array([0.0, 0.0, 0.05]), np.zeros(3))
    # The deviation x − x_r = −0.05 is held: only the spring's pull over one period.
    assert abs(x_d[2]) <= 0.5 * K / M * 0.05 * T**2 * (1 + 1e-9)


def test_steady_state_is_reference_plus_compliance() -> None:
    filter_ = ImpedanceFilter(TargetImpedance.from_zeta("a", [50.0, 50.0, 500.0], 1.0, [1e3, 1e3, 5e4]), T)
    filter_.reset(np.zeros(3))
    x_r = np.array([0.5, -0.2, 0.1])
    e_f = np.array([10.0, -20.0, 300.0])
    for _ in range(10_000):
        x_d, _, _ = filter_.step(x_r, e_f)
    np.testing.assert_allclose(x_d, x_r + e_f / np.array([1e3, 1e3, 5e4]), atol=1e-12)


def test_same_inputs_give_bit_identical_outputs() -> None:
    outputs = []
    for _ in range(2):
        filter_ = free_space_filter("b")
        rng = np.random.default_rng(7)
        trace = [filter_.step(rng.normal(size=3) * 0.01, rng.normal(size=3) * 10.0)[0] for _ in range(500)]
        outputs.append(np.array(trace))
    np.testing.assert_array_equal(outputs[0], outputs[1])


@pytest.mark.parametrize(
    ("kwargs", "reason"),
    [
        ({"form": "d", "M": 1.0, "zeta": 1.0, "K": 1.0}, "form"),
        ({"form": "a", "M": -1.0, "zeta": 1.0, "K": 1.0}, "M must be > 0"),
        ({"form": "a", "M": 1.0, "zeta": -0.1, "K": 1.0}, "zeta must be > 0"),
        ({"form": "a", "M": 1.0, "zeta": 1.0, "K": [1.0, 2.0]}, "K must be"),
        ({"form": "a", "M": 1.0, "C": 1.0, "zeta": 1.0, "K": 1.0}, "exactly one"),
    ],
)
def test_bad_target_parameters_are_refused_with_reason(kwargs: dict[str, object], reason: str) -> None:
    with pytest.raises(ValueError, match=reason):
        TargetImpedance.from_mapping(kwargs)


def test_bad_period_is_refused() -> None:
    with pytest.raises(ValueError, match="period"):
        discretise(TargetImpedance.from_zeta("a", M, ZETA, K), 0.0)


def test_form_c_velocity_includes_the_reference_rate() -> None:
    """(2.4c), M_X = 1: with a reference ramp and no force error the set-point moves with the ramp."""
    filter_ = ImpedanceFilter(TargetImpedance.from_zeta("c", M, 1.0, K), T)
    filter_.reset(np.zeros(3), x_r=np.zeros(3))
    rate = 0.07  # m/s, the integral scheme's 7e-5 m/(N·s) × 1000 N
    previous = np.zeros(3)
    for k in range(1, 200):
        x_d, xd_dot, _ = filter_.step(np.array([0.0, 0.0, rate * k * T]), np.zeros(3))
        np.testing.assert_array_equal(x_d, [0.0, 0.0, rate * k * T])
        assert xd_dot[2] == pytest.approx((x_d[2] - previous[2]) / T, rel=1e-9)
        previous = x_d
