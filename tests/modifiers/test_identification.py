"""Off-line identification algebra (5.19)–(5.22) and the automated two-step procedure (thesis 5.3)."""

from __future__ import annotations

import numpy as np
import pytest

from hydro.estimation import identify_environment
from hydro.modifiers import make_modifier

K = 10_000.0  # target stiffness implied by the thesis's benchmark numbers (docs/assumptions.md)
X_E, K_E = 0.13, 70_000.0
X_EI = X_E + 0.02  # "2 cm into the environment"; thesis coordinate 0.11 m (positive upward)


def test_thesis_benchmark_forces_give_thesis_estimates() -> None:
    """Thesis 5.3.2: f_2 = 173 N, f_1 + f_2 = 1047 N at f_r = 1000 N → k̂_e = 69 365 N/m, x̂_e 0.2 mm off.

    The thesis's x̂_e = 0.1298 m is in its upward coordinate; here (positive into the plate) the same
    algebra gives the mirror image about the plate, 0.13 + 0.0002 m. Both are within 1 mm of x_e.
    """
    estimate = identify_environment(173.0, 1047.0, 1000.0, X_EI, K)
    assert estimate.f_1 == pytest.approx(874.0)
    assert round(estimate.k_e_hat) == 69_365
    compliance = 1.0 / estimate.k_e_hat + 1.0 / K
    assert estimate.x_e_hat == pytest.approx(X_EI - compliance * 173.0, rel=1e-15)
    assert round(2 * X_E - estimate.x_e_hat, 4) == 0.1298  # the thesis's number, mirrored back
    assert abs(estimate.x_e_hat - X_E) < 1e-3
    assert abs(estimate.k_e_hat - K_E) / K_E < 0.03


def test_forces_from_the_model_give_back_the_true_environment() -> None:
    """(5.19)/(5.20) forward, (5.21)/(5.22) back: exact to round-off."""
    f_r = 1000.0
    f_1 = K_E / (K + K_E) * f_r
    f_2 = K * K_E / (K + K_E) * (X_EI - X_E)
    estimate = identify_environment(f_2, f_1 + f_2, f_r, X_EI, K)
    assert estimate.k_e_hat == pytest.approx(K_E, rel=1e-12)
    assert estimate.x_e_hat == pytest.approx(X_E, abs=1e-15)


@pytest.mark.parametrize(
    ("f_2", "f_total", "reason"),
    [(0.0, 875.0, "f_2 must be > 0"), (175.0, 175.0, "f_1"), (175.0, 1200.0, "f_1")],
)
def test_forces_no_spring_could_give_are_refused(f_2: float, f_total: float, reason: str) -> None:
    with pytest.raises(ValueError, match=reason):
        identify_environment(f_2, f_total, 1000.0, X_EI, K)


def test_procedure_probes_loads_then_regulates_with_estimates() -> None:
    """Steps (i)–(iii) on synthetic steady forces: probe at x̂_ei with f_r = 0, load, identify, (5.7)."""
    modifier = make_modifier(
        "offline_identification", {"phase_duration": 1.0, "average_window": 0.5}, target_stiffness=K
    )
    modifier.reset(X_E, 0.0, 0.0, 1000.0)
    ticks = 500  # 1 s at T = 0.002 s
    for _ in range(ticks):
        x_r, f_ref = modifier.step(1000.0, 173.0, X_E, 0.0)
        assert (x_r, f_ref) == (X_EI, 0.0)
    for _ in range(ticks):
        x_r, f_ref = modifier.step(1000.0, 1047.0, X_E, 0.0)
        assert (x_r, f_ref) == (X_EI, 1000.0)
    assert modifier.phase == "regulate"
    expected = identify_environment(173.0, 1047.0, 1000.0, X_EI, K)
    assert modifier.estimates() == {"x_e_hat": expected.x_e_hat, "k_e_hat": expected.k_e_hat}
    x_r, f_ref = modifier.step(800.0, 900.0, X_E, 0.0)
    assert x_r == pytest.approx(expected.x_e_hat + 800.0 / expected.k_e_hat)
    assert f_ref == 800.0


def test_procedure_averages_only_the_trailing_window() -> None:
    modifier = make_modifier(
        "offline_identification", {"phase_duration": 1.0, "average_window": 0.5}, target_stiffness=K
    )
    modifier.reset(X_E, 0.0, 0.0, 1000.0)
    for k in range(1000):
        settling = k % 500 < 250  # first half of each step: a transient the average must ignore
        force = 5000.0 if settling else (173.0 if k < 500 else 1047.0)
        modifier.step(1000.0, force, X_E, 0.0)
    assert modifier.estimates()["k_e_hat"] == pytest.approx(K * 874.0 / 126.0)


def test_probe_without_contact_reports_failure_and_holds_the_probe() -> None:
    modifier = make_modifier(
        "offline_identification", {"phase_duration": 0.2, "average_window": 0.1}, target_stiffness=K
    )
    modifier.reset(0.06, 0.0, 0.0, 1000.0)  # 7 cm above the plate: the 2 cm probe never touches
    for _ in range(200):
        modifier.step(1000.0, 0.0, 0.06, 0.0)
    assert modifier.phase == "failed"
    assert "f_2 must be > 0" in modifier.failure
    assert modifier.step(1000.0, 0.0, 0.06, 0.0) == (pytest.approx(0.08), 1000.0)
    assert modifier.estimates() == {}


def test_window_average_makes_identification_robust_to_sensor_noise() -> None:
    """±10 N uniform sensor noise (docs/assumptions.md): σ = 10/√3 N per sample, σ/√n on a 1 s window
    of n = 500.

    Propagated through (5.21)/(5.22) to first order, the estimates stay within 4σ of the truth.
    """
    rng = np.random.default_rng(11)
    f_1 = K_E / (K + K_E) * 1000.0
    f_2 = K * K_E / (K + K_E) * (X_EI - X_E)
    modifier = make_modifier("offline_identification", target_stiffness=K)  # thesis 10 s steps, 1 s window
    modifier.reset(X_E, 0.0, 0.0, 1000.0)
    for k in range(10_000):
        steady = f_2 if k < 5_000 else f_1 + f_2
        modifier.step(1000.0, steady + rng.uniform(-10.0, 10.0), X_E, 0.0)
    sigma_mean = 10.0 / np.sqrt(3.0) / np.sqrt(500)
    sigma_f1 = np.sqrt(2.0) * sigma_mean  # f_1 = (f_1 + f_2) − f_2, independent windows
    sigma_k = K * 1000.0 / (1000.0 - f_1) ** 2 * sigma_f1  # ∂k̂/∂f_1 of (5.21)
    sigma_x = (1.0 / K_E + 1.0 / K) * sigma_mean + f_2 / K_E**2 * sigma_k  # (5.22) through f_2 and k̂
    estimates = modifier.estimates()
    assert abs(estimates["k_e_hat"] - K_E) < 4.0 * sigma_k
    assert abs(estimates["x_e_hat"] - X_E) < 4.0 * sigma_x
