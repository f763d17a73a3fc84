"""Each modifier's update equations against steps computed by hand from the thesis's equations."""

from __future__ import annotations

import numpy as np
import pytest

from hydro.base.clock import CONTROL_PERIOD
from hydro.estimation import seraji_colbaugh_update
from hydro.modifiers import make_modifier
from hydro.modifiers.registry import default_parameters

T = CONTROL_PERIOD


def test_indirect_adaptive_first_step_is_equation_5_35() -> None:
    """k̂ = 35 000, x̂ = 0.11, touching (x = 0.13, f = 0): f̂ = 700 N,
    k̂ ← 35 000 − 2·0.13·700·T = 34 999.636, x̂ ← 0.11 + (700/35 000)·(2·0.13·0.11 + 1)·T = 0.110041144."""
    modifier = make_modifier("indirect_adaptive")
    modifier.reset(0.13, 0.0, 0.0, 1000.0)
    x_r, f_ref = modifier.step(1000.0, 0.0, 0.13, 0.0)
    assert modifier.estimates()["k_e_hat"] == pytest.approx(34_999.636, abs=1e-9)
    assert modifier.estimates()["x_e_hat"] == pytest.approx(0.110041144, abs=1e-15)
    assert x_r == pytest.approx(0.110041144 + 1000.0 / 34_999.636, abs=1e-15)  # (5.23)
    assert f_ref == 1000.0


def test_estimates_stay_inside_bounds() -> None:
    rng = np.random.default_rng(5)
    k_bounds, x_bounds = (20_000.0, 90_000.0), (0.10, 0.16)
    k_hat, x_hat = 50_000.0, 0.12
    for _ in range(20_000):
        x = 0.13 + 0.05 * rng.standard_normal()
        f = max(0.0, 70_000.0 * (x - 0.13)) + 50.0 * rng.standard_normal()
        k_hat, x_hat = seraji_colbaugh_update(k_hat, x_hat, x, f, 200.0, 100.0, T, k_bounds, x_bounds)
        assert k_bounds[0] <= k_hat <= k_bounds[1]
        assert x_bounds[0] <= x_hat <= x_bounds[1]


def test_projection_clamps_a_step_that_leaves_the_bounds() -> None:
    # f̂ − f = 35 000·0.02 − 0 = 700 N drives k̂ down by 0.364 N/m: clamped at the lower bound.
    k_hat, x_hat = seraji_colbaugh_update(
        35_000.0, 0.11, 0.13, 0.0, 2.0, 1.0, T, (34_999.9, 1e6), (0.0, 0.11)
    )
    assert (k_hat, x_hat) == (34_999.9, 0.11)


def test_direct_adaptive_first_step_is_equation_5_61() -> None:
    """Thesis gains, from rest at x = 0.13 with ẋ = 0.1 m/s, f = 200 N, f_r = 1000 N (e = 800 N); the
    velocity acts as the force-rate signal v = k_ė·ẋ with k_ė = 70 000 N/m (the benchmark's, 5.60)."""
    modifier = make_modifier("direct_adaptive")
    modifier.reset(0.13, 0.1, 200.0, 1000.0)
    x_r, f_ref = modifier.step(1000.0, 200.0, 0.13, 0.1)
    e, v = 800.0, 70_000.0 * 0.1
    q = 5e-5 * e - 1e-7 * v
    g = 0.13 + 2.0 * q * T + 1e-3 * q
    k_p = 0.0 + 1e-5 * q * e * T + 1e-5 * q * e
    k_v = 5.5e-5 - 2e-6 * q * v * T - 1.2e-8 * q * v
    assert x_r == pytest.approx(g + k_p * e - k_v * v, rel=1e-14)
    assert f_ref == 1000.0
    # Second step: the integrals accumulate, the proportional adaptation terms are re-evaluated.
    x_r, _ = modifier.step(1000.0, 300.0, 0.131, 0.0)
    e2 = 700.0
    q2 = 5e-5 * e2
    g = 0.13 + 2.0 * (q + q2) * T + 1e-3 * q2
    k_p = 1e-5 * (q * e + q2 * e2) * T + 1e-5 * q2 * e2
    assert x_r == pytest.approx(g + k_p * e2, rel=1e-14)


@pytest.mark.parametrize("gain", ["omega_v", "k_v_0", "lambda_1", "lambda_2"])
def test_every_direct_adaptive_velocity_gain_reaches_the_law(gain: str) -> None:
    """The thesis's ω_v, k_v(0), λ1, λ2 ×10 each move the first reference by more than a millimetre at
    ẋ = 0.1 m/s (read with ẋ in m/s they moved it by less than 20 µm: they changed nothing)."""

    def first_x_r(overrides: dict[str, float]) -> float:
        modifier = make_modifier("direct_adaptive", overrides)
        modifier.reset(0.13, 0.1, 200.0, 1000.0)
        return modifier.step(1000.0, 200.0, 0.13, 0.1)[0]

    nominal = default_parameters("direct_adaptive")[gain]
    assert abs(first_x_r({gain: 10.0 * nominal}) - first_x_r({})) > 1e-3


def test_direct_adaptive_g0_is_an_offset_from_the_start() -> None:
    modifier = make_modifier("direct_adaptive", {"g_0": -0.07})
    modifier.reset(0.13, 0.0, 1000.0, 1000.0)  # e = 0: x_r = g(0)
    x_r, _ = modifier.step(1000.0, 1000.0, 0.13, 0.0)
    assert x_r == pytest.approx(0.06, abs=1e-15)


def test_integral_accumulates_gamma_e_t() -> None:
    """(5.69): Δx_r ← Δx_r + Γ·(f_r − f)·T, x_r(0) = the start position."""
    modifier = make_modifier("integral")
    modifier.reset(0.13, 0.0, 0.0, 1000.0)
    for n in range(1, 101):
        x_r, _ = modifier.step(1000.0, 400.0, 0.13, 0.0)
        assert x_r == pytest.approx(0.13 + n * 7e-5 * 600.0 * T, rel=1e-13)


def test_direct_adaptive_in_contact_only_holds_off_the_plate() -> None:
    """``contact_only``: at f ≤ contact_force e and v read 0, nothing adapts and x_r = g; on the plate the
    law is (5.61) again, from the integrals where they were."""
    modifier = make_modifier("direct_adaptive", {"contact_only": True, "contact_force": 10.0})
    modifier.reset(0.06, 0.3, 0.0, 1000.0)
    for _ in range(50):  # approaching at 0.3 m/s, no force: the reference stays at g(0) = x(0)
        x_r, _ = modifier.step(1000.0, 0.0, 0.07, 0.3)
        assert x_r == 0.06
    x_r, _ = modifier.step(1000.0, 200.0, 0.13, 0.0)  # in contact: e = 800 N, v = 0
    q = 5e-5 * 800.0
    k_p = 1e-5 * q * 800.0 * T + 1e-5 * q * 800.0
    assert x_r == pytest.approx(0.06 + 2.0 * q * T + 1e-3 * q + k_p * 800.0, rel=1e-14)
    free = make_modifier("direct_adaptive", {"contact_only": False})
    free.reset(0.06, 0.0, 0.0, 1000.0)
    assert free.step(1000.0, 0.0, 0.06, 0.0)[0] - 0.06 > 0.5  # as printed: β2·ω_p·e³ = 0.5 m ahead


def test_rate_varying_integral_as_a_varying_gain_scales_the_increment() -> None:
    """``varying_gain``: Δx_r ← Δx_r + α/(α + (s·ẋ)²)·Γ·e·T, the sum kept; s = 1000 reads ẋ in mm/s."""
    modifier = make_modifier("rate_varying_integral", {"varying_gain": True, "velocity_scale": 1.0})
    modifier.reset(0.13, 0.0, 0.0, 1000.0)
    increment = 7e-4 * 1000.0 * T
    for n in range(1, 6):
        x_r, _ = modifier.step(1000.0, 0.0, 0.13, 0.2)
        assert x_r - 0.13 == pytest.approx(n * 2.0 / 3.0 * increment, rel=1e-12)
    x_r, _ = modifier.step(1000.0, 0.0, 0.13, 0.0)  # at rest the full gain Γ
    assert x_r - 0.13 == pytest.approx((5 * 2.0 / 3.0 + 1.0) * increment, rel=1e-12)
    mm = make_modifier("rate_varying_integral", {"varying_gain": True, "velocity_scale": 1000.0})
    mm.reset(0.13, 0.0, 0.0, 1000.0)
    x_r, _ = mm.step(1000.0, 0.0, 0.13, 0.001)  # 1 mm/s: factor 0.08/1.08
    assert x_r - 0.13 == pytest.approx(0.08 / 1.08 * increment, rel=1e-12)


def test_rate_varying_integral_scales_the_whole_sum() -> None:
    """(5.70) as printed with α = 0.08, ẋ = 0.2 m/s: factor 0.08/0.12 = 2/3 on the sum every tick."""
    modifier = make_modifier("rate_varying_integral", {"varying_gain": False, "velocity_scale": 1.0})
    modifier.reset(0.13, 0.0, 0.0, 1000.0)
    increment = 7e-4 * 1000.0 * T
    delta = 0.0
    for _ in range(5):
        delta = 2.0 / 3.0 * (delta + increment)
        x_r, _ = modifier.step(1000.0, 0.0, 0.13, 0.2)
        assert x_r - 0.13 == pytest.approx(delta, rel=1e-12)
    # At rest the factor is 1: a plain integral with Γ = 7e-4.
    x_r, _ = modifier.step(1000.0, 0.0, 0.13, 0.0)
    assert x_r - 0.13 == pytest.approx(delta + increment, rel=1e-12)


def test_plain_pbic_holds_reference_and_pre_amplifies() -> None:
    modifier = make_modifier("none", {"pre_amplify": True, "k_e_hat": 7_200.0}, target_stiffness=50_000.0)
    modifier.reset(0.2, 0.0, 0.0, 150.0)
    assert modifier.step(150.0, 10.0, 0.21, 0.3) == (0.2, pytest.approx(150.0 * 57_200.0 / 7_200.0))


def test_known_environment_is_equation_5_7() -> None:
    modifier = make_modifier("known_environment", {"x_e": 0.13, "k_e": 70_000.0})
    modifier.reset(0.0, 0.0, 0.0, 0.0)
    assert modifier.step(1000.0, 3.0, 0.1, 0.0) == (pytest.approx(0.13 + 1000.0 / 70_000.0), 1000.0)
