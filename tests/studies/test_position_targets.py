"""The ch. 4 targets of the NPI on the simulated Unimate (joint 2), on runs short enough for CI.

Targets (thesis 4.2.8, issue 4): steady-state error after the steps ≤ 0.05° (two encoder counts); tracking
error ≤ 0.2° on the ramps and on the sine while its peak-to-peak amplitude exceeds 0.2°; every claim of
``claims_ch4.yaml`` on the positioner (the ranking of ch. 4.2 among them), a claim that does not hold being
a strict expected failure with its measured reason from the YAML.

They presuppose the plant property docs/assumptions.md demands: the position loop with the thesis's
k_p = 950 V/rad is stable. The probe below measures it (peak-to-peak error of a P loop on a 2 °/s ramp).
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pytest
import yaml

from hydro.base.clock import CONTROL_PERIOD
from hydro.control.gains import LAWS, load_gains
from hydro.control.setpoints import benchmark, shortened
from hydro.plant.params import DEFAULT_PATH, load_params
from hydro.studies import claims as thesis
from hydro.studies.position import (
    BREAKAWAY_LAW,
    JOINT,
    Metrics,
    PlantSetup,
    claim_measurements,
    cosine_bench,
    default_plant_setup,
    extra_claim_metrics,
    joint_metrics,
    p_loop_oscillation_deg,
    ranking_claims,
    run_one,
    setpoint_rms_deg,
)

DT = CONTROL_PERIOD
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


CLAIMS = thesis.load_claims("4", "position")


def _param(claim: thesis.Claim) -> object:
    marks = [pytest.mark.xfail(strict=True, reason=claim.measured_miss)] if claim.measured_miss else []
    return pytest.param(claim, id=claim.id, marks=marks)


@pytest.fixture(scope="module")
def measured(setup: PlantSetup) -> thesis.Measurements:
    """Every law on every input (cut as UNTIL says), the NPI without k_a on the sines and Fig. 4.35's
    breakaway run: what ``claims_ch4.yaml``'s position claims read, with the ranking checks."""
    metrics: dict[str, dict[str, Metrics]] = {law: {} for law in LAWS}
    sine_rms = {}
    benches = {}
    for name, until in UNTIL.items():
        bench = shortened(benchmark(name, DT), until)
        benches[name] = bench
        if name.endswith("sine"):
            sine_rms[name] = setpoint_rms_deg(bench)
        for law in LAWS:
            metrics[law][name] = joint_metrics(
                run_one(setup, law, bench, load_gains("simulation"), DT), bench
            )
    assert all(math.isfinite(v) for v in sine_rms.values())
    ranking = ranking_claims(metrics, sine_rms)
    assert len(ranking) == 14  # every ranking check was made (the deviations included)
    return claim_measurements({**metrics, **extra_claim_metrics(setup, benches, DT)}, ranking)


@pytest.mark.parametrize("claim", [_param(c) for c in CLAIMS])
def test_chapter_4_positioner_claim(claim: thesis.Claim, measured: thesis.Measurements) -> None:
    holds, value = thesis.decide(measured, claim.check)
    assert holds, f"{claim.source}: «{claim.thesis}» — {claim.metric}; measured: {value}"


def test_every_ranking_check_is_a_listed_claim(measured: thesis.Measurements) -> None:
    listed = [str(c.check["text"]) for c in CLAIMS if c.check["kind"] == "ranking"]
    for text in measured.ranking:
        assert sum(text.startswith(prefix) for prefix in listed) == 1, text


def test_fig_4_35_window_is_out_of_reach_of_the_plant_friction(tmp_path: Path) -> None:
    """Why c4.fig4_35.breakaway misses (docs/assumptions.md): with joint 2 held by a stiction far above its
    ≈ 6 kN·m stall torque, the breakaway law's command on θ_d = 0.1 − 0.1 cos t reaches the 3 V rail before
    the claim's window opens (0.84 − 0.1 s), so on any friction that lets the arm move at all the valve is
    wide open, and the arm away, before it. Fails (and the miss's reason is to be revisited) if the law or
    its gains ever build the command more slowly."""
    base = Path(os.environ.get("HYDRO_PLANT_PARAMS") or DEFAULT_PATH)  # as the setup fixture
    tree = yaml.safe_load(base.read_text())
    tree["joints"]["joint_2"]["static_friction"]["value"] = 1.0e6
    held = tmp_path / "held.yaml"
    held.write_text(yaml.safe_dump(tree, allow_unicode=True))
    bench = cosine_bench(DT)
    setup = default_plant_setup(params_path=held)
    result = run_one(setup, BREAKAWAY_LAW, bench, load_gains("simulation"), DT)
    assert np.all(result.q_true[:, JOINT] == result.q_true[0, JOINT])  # held throughout
    at_rail = result.u[:, JOINT] >= load_params(held).u_max - 1e-9
    assert at_rail.any()
    assert bench.t[np.argmax(at_rail)] < 0.84 - 0.1
