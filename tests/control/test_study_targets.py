"""The ch. 4 targets of the NPI on the simulated Unimate (joint 2), on runs short enough for CI.

Targets (thesis 4.2.8, issue 4): steady-state error after the steps ≤ 0.05° (two encoder counts); tracking
error ≤ 0.2° on the ramps and on the sine while its peak-to-peak amplitude exceeds 0.2°.
"""

from __future__ import annotations

import numpy as np
import pytest

from hydro.control.gains import load_gains
from hydro.control.setpoints import benchmark, shortened
from hydro.control.study import (
    Metrics,
    PlantSetup,
    default_plant_setup,
    joint_metrics,
    ranking_claims,
    run_one,
    setpoint_rms_deg,
)

DT = 0.002
REGULATION_DEG = 0.05  # thesis: two encoder resolutions
TRACKING_DEG = 0.2  # thesis: seven encoder resolutions
#: each input cut so that its tracking window and one regulation window (≥ 2 s) remain
UNTIL = {"large_step_ramp": 11.0, "small_step_ramp": 11.0, "large_sine": 13.0, "small_sine": 6.0}


@pytest.fixture(scope="module")
def setup() -> PlantSetup:
    return default_plant_setup()


def npi_metrics(setup: PlantSetup, name: str) -> Metrics:
    bench = shortened(benchmark(name, DT), UNTIL[name])
    return joint_metrics(run_one(setup, "npi", bench, load_gains("simulation"), DT), bench)


@pytest.mark.parametrize("name", ["large_step_ramp", "small_step_ramp"])
def test_npi_regulates_within_two_encoder_counts_after_the_steps(setup: PlantSetup, name: str) -> None:
    m = npi_metrics(setup, name)
    assert m["steady_state_error_deg"] is not None
    assert m["steady_state_error_deg"] <= REGULATION_DEG


@pytest.mark.parametrize("name", ["large_step_ramp", "small_step_ramp", "large_sine", "small_sine"])
def test_npi_tracks_within_0_2_deg(setup: PlantSetup, name: str) -> None:
    m = npi_metrics(setup, name)
    assert m["max_tracking_error_deg"] is not None
    assert m["max_tracking_error_deg"] <= TRACKING_DEG


def test_closed_loop_runs_are_bit_identical(setup: PlantSetup) -> None:
    bench = shortened(benchmark("small_sine", DT), 2.0)
    a = run_one(setup, "npi", bench, load_gains("simulation"), DT)
    b = run_one(setup, "npi", bench, load_gains("simulation"), DT)
    for name in ("q", "q_true", "u", "qd_est", "integral"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


@pytest.mark.slow
def test_the_qualitative_ranking_of_chapter_4_holds(setup: PlantSetup) -> None:
    laws = ["p", "pi", "pi_antiwindup", "rate_varying", "modified_rate_varying", "npi"]
    metrics: dict[str, dict[str, dict[str, float | None]]] = {law: {} for law in laws}
    sine_rms = {}
    for name, until in UNTIL.items():
        bench = shortened(benchmark(name, DT), until)
        if name.endswith("sine"):
            sine_rms[name] = setpoint_rms_deg(bench)
        for law in laws:
            metrics[law][name] = joint_metrics(
                run_one(setup, law, bench, load_gains("simulation"), DT), bench
            )
    failed = [f"{c.text}: {c.evidence}" for c in ranking_claims(metrics, sine_rms) if not c.holds]
    assert not failed
