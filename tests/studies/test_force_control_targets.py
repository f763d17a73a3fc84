"""Issue-5 targets on the real closed loop (plant + NPI + impedance filter + modifier), shortened runs.

Tolerances are the issue's: free-space overshoot and period within 10 % of the target impedance's;
identification within 1 mm and 3 %; indirect adaptive regulation within ±2 % of 1000 N.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from hydro.base.paths import SCENARIOS
from hydro.loops.build import build, run_scenario
from hydro.loops.force import run_force_loop
from hydro.scenario.metrics import final_window
from hydro.scenario.spec import ModifierSpec, load_scenario
from hydro.studies.impedance import free_space_analysis


def test_free_space_step_shows_the_target_overshoot_and_period() -> None:
    # peak at ≈ 1.6 s and trough at ≈ 3.3 s after the step at 0.5 s
    scenario = load_scenario(SCENARIOS / "free_space_step.yaml").with_(duration=5.0)
    analysis = free_space_analysis(run_scenario(scenario))
    assert abs(analysis["apparent_overshoot"] / analysis["target_overshoot"] - 1.0) <= 0.10
    assert abs(analysis["apparent_period_s"] / analysis["target_period_s"] - 1.0) <= 0.10


def test_offline_identification_finds_the_benchmark_plate() -> None:
    base = load_scenario(SCENARIOS / "benchmark.yaml")
    # each step 4 s instead of the thesis's 10 s: the (2.4c) target with ζ = 1 settles within 1 s, and a
    # 2.5 s window still spans a few periods of the ≈ 1 Hz stick-slip hunting
    parameters = {"probe_depth": 0.02, "phase_duration": 4.0, "average_window": 2.5}
    scenario = dataclasses.replace(base, modifier=ModifierSpec("offline_identification", parameters))
    scenario = scenario.with_(duration=8.2)
    plant, controllers, source = build(scenario)
    run_force_loop(plant, controllers, source, scenario.control_period)
    estimate = source.controller.modifier.estimate
    assert estimate is not None
    assert abs(estimate.x_e_hat - 0.13) < 1e-3
    assert abs(estimate.k_e_hat / 70_000.0 - 1.0) < 0.03


def test_indirect_adaptive_benchmark_regulates_1000_n_with_estimates_away_from_the_truth() -> None:
    result = run_scenario(load_scenario(SCENARIOS / "benchmark.yaml").with_(duration=8.0))
    window = final_window(result.t)
    assert abs(float(np.mean(result.f[window])) - 1000.0) <= 20.0
    # thesis 5.4.3: the estimates settle far from (0.13 m, 70 000 N/m) — near k̂_e(0) = 35 000 N/m
    assert abs(result.k_e_hat[-1] / 70_000.0 - 1.0) > 0.3
    assert abs(result.x_e_hat[-1] - 0.13) > 5e-3
    # yet they explain the measured force: k̂_e (x − x̂_e) ≈ f at the end (the only identifiable combination)
    predicted = result.k_e_hat[window] * (result.x[window] - result.x_e_hat[window])
    assert math.isclose(float(np.mean(predicted)), float(np.mean(result.f[window])), rel_tol=0.02)
