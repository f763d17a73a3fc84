"""The ch. 4 targets of the NPI on the simulated Unimate (joint 2), on runs short enough for CI.

Targets (thesis 4.2.8, issue 4): steady-state error after the steps ≤ 0.05° (two encoder counts); tracking
error ≤ 0.2° on the ramps and on the sine while its peak-to-peak amplitude exceeds 0.2°; the qualitative
ranking of ch. 4.

They presuppose the plant property docs/assumptions.md demands: the position loop with the thesis's
k_p = 950 V/rad is stable. The probe below measures it (peak-to-peak error of a P loop on a 2 °/s ramp).
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

from hydro.control.gains import LAWS, load_gains
from hydro.control.setpoints import benchmark, shortened
from hydro.studies.position import (
    Claim,
    Metrics,
    PlantSetup,
    default_plant_setup,
    joint_metrics,
    p_loop_oscillation_deg,
    ranking_claims,
    run_one,
    setpoint_rms_deg,
)

DT = 0.002
ENCODER_DEG = 0.028
REGULATION_DEG = 0.05  # thesis: two encoder resolutions
TRACKING_DEG = 0.2  # thesis: seven encoder resolutions
#: a stable P loop shows the encoder's quantisation (one or two counts) on a ramp; a limit cycle far more
STABLE_P2P_DEG = 3 * ENCODER_DEG
#: each input cut so that its tracking window and one regulation window (≥ 2 s) remain
UNTIL = {"large_step_ramp": 11.0, "small_step_ramp": 11.0, "large_sine": 13.0, "small_sine": 6.0}


@pytest.fixture(scope="module")
def setup() -> PlantSetup:
    # HYDRO_PLANT_PARAMS: run the targets against another plant parameter file (e.g. a candidate fix)
    return default_plant_setup(params_path=os.environ.get("HYDRO_PLANT_PARAMS"))


def npi_metrics(setup: PlantSetup, name: str) -> Metrics:
    bench = shortened(benchmark(name, DT), UNTIL[name])
    return joint_metrics(run_one(setup, "npi", bench, load_gains("simulation"), DT), bench)


def test_thesis_proportional_gain_gives_a_stable_loop(setup: PlantSetup) -> None:
    p2p = p_loop_oscillation_deg(setup, load_gains("simulation").k_p, DT)
    assert p2p <= STABLE_P2P_DEG, f"P loop at k_p = 950 V/rad: {p2p:.3f}° peak-to-peak on a 2 °/s ramp"


@pytest.mark.parametrize("name", ["large_step_ramp", "small_step_ramp"])
def test_npi_regulates_within_two_encoder_counts_after_the_steps(setup: PlantSetup, name: str) -> None:
    value = npi_metrics(setup, name)["steady_state_error_deg"]
    assert value is not None
    assert value <= REGULATION_DEG


@pytest.mark.parametrize("name", ["large_step_ramp", "small_step_ramp", "large_sine", "small_sine"])
def test_npi_tracks_within_0_2_deg(setup: PlantSetup, name: str) -> None:
    value = npi_metrics(setup, name)["max_tracking_error_deg"]
    assert value is not None
    assert value <= TRACKING_DEG


def test_closed_loop_runs_are_bit_identical(setup: PlantSetup) -> None:
    bench = shortened(benchmark("small_sine", DT), 2.0)
    a = run_one(setup, "npi", bench, load_gains("simulation"), DT)
    b = run_one(setup, "npi", bench, load_gains("simulation"), DT)
    for name in ("q", "q_true", "u", "qd_est", "integral"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


@pytest.fixture(scope="module")
def claims(setup: PlantSetup) -> dict[str, Claim]:
    metrics: dict[str, dict[str, Metrics]] = {law: {} for law in LAWS}
    sine_rms = {}
    for name, until in UNTIL.items():
        bench = shortened(benchmark(name, DT), until)
        if name.endswith("sine"):
            sine_rms[name] = setpoint_rms_deg(bench)
        for law in LAWS:
            metrics[law][name] = joint_metrics(
                run_one(setup, law, bench, load_gains("simulation"), DT), bench
            )
    assert all(math.isfinite(v) for v in sine_rms.values())
    return {c.text: c for c in ranking_claims(metrics, sine_rms)}


NPI_BEST = "NPI follows the small sine best (lowest RMS error)"
MODIFIED_NO_OVERSHOOT = "the modified law (4.8, fixed α) steps with almost no overshoot"
ALPHA_LESS_HUNTING = "α tied to the set-point velocity (4.9) reduces the fixed-α law's steady-state hunting"
#: thesis claims that do not hold on our plant: each has its own strict expected failure below
DEVIATIONS = (NPI_BEST, MODIFIED_NO_OVERSHOOT, ALPHA_LESS_HUNTING)


def claim(claims: dict[str, Claim], start: str) -> Claim:
    (found,) = (c for text, c in claims.items() if text.startswith(start))
    return found


def test_the_qualitative_ranking_of_chapter_4_holds(claims: dict[str, Claim]) -> None:
    failed = [
        f"{c.text}: {c.evidence}"
        for c in claims.values()
        if not c.holds and not c.text.startswith(DEVIATIONS)
    ]
    assert not failed, failed
    assert len(claims) == 14  # every claim was checked (the deviations included)


@pytest.mark.xfail(
    strict=True,
    reason="thesis claim does not hold on our plant (measured at 2765e910): the fixed-α modified law "
    "overshoots the large step by 2.44° (small step 0.62°): at the ~11 °/s saturated return speed "
    "α/(α + ė²) = 15000/15121 leaks the integral at only ~4 /s while the 10° error accumulates (wind-up); "
    "α(θ̇_d) of (4.9) removes it (0.028°)",
)
def test_modified_law_steps_with_almost_no_overshoot(claims: dict[str, Claim]) -> None:
    found = claim(claims, MODIFIED_NO_OVERSHOOT)
    assert found.holds, found.evidence


@pytest.mark.xfail(
    strict=True,
    reason="thesis claim does not hold on our plant (measured at 2765e910): the fixed-α law does not hunt "
    "after the small step (hunting amplitude 0.014°, a one-count flicker, the same as with α(θ̇_d)); "
    "no stick-slip hunting as in the thesis's Figs 4.22–4.23 appears on our plant",
)
def test_setpoint_velocity_alpha_reduces_hunting(claims: dict[str, Claim]) -> None:
    found = claim(claims, ALPHA_LESS_HUNTING)
    assert found.holds, found.evidence


@pytest.mark.xfail(
    strict=True,
    reason="thesis claim does not hold on our plant (measured at 2765e910, small sine cut at 6 s): RMS error "
    "deadband_comp 0.010°, deadband_hysteresis 0.010°, NPI 0.015° (uniform quantisation alone gives "
    "0.028°/√12 = 0.008°); it stays so with a 5 ms valve lag (3.23) (0.0095° vs 0.015°) and with a 1.1 V "
    "valve deadband against the 0.9 V compensation (0.010° vs 0.017°): the compensator's bang-bang "
    "switching (11.7 jumps/s vs NPI 0) costs no accuracy here",
)
def test_npi_follows_the_small_sine_best(claims: dict[str, Claim]) -> None:
    found = claim(claims, NPI_BEST)
    assert found.holds, found.evidence
