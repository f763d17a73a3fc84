"""The Plant wrapper: determinism, validated inputs, the measurement a driver publishes."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hydro.base.clock import CONTROL_PERIOD
from hydro.cli import main
from hydro.plant import simulator as sim
from hydro.plant.calibrate import CALIBRATION_POSE
from hydro.plant.kinematics import forward_kinematics
from hydro.plant.params import load_params
from hydro.plant.unimate import Plant

P = load_params()
T = CONTROL_PERIOD


def run_noisy(seed: int) -> tuple[np.ndarray, list[float]]:
    plant = Plant(P.replace(sensor_noise=10.0), seed=seed)
    x_e = -float(forward_kinematics(CALIBRATION_POSE, P.a2)[2]) - 0.003
    plant.set_environment(x_e=x_e)
    plant.reset(CALIBRATION_POSE)
    forces = []
    for k in range(500):
        plant.advance(np.array([np.sin(k / 40.0) * 2.0, 1.2 * np.cos(k / 30.0), 1.5]), T)
        forces.append(plant.measure().force)
    return plant.true_state, forces


def test_same_inputs_and_seed_give_bit_identical_runs() -> None:
    state_a, forces_a = run_noisy(7)
    state_b, forces_b = run_noisy(7)
    assert np.array_equal(state_a, state_b)
    assert forces_a == forces_b
    _, forces_c = run_noisy(8)
    assert forces_c != forces_a  # the seed drives the sensor noise


def test_valve_voltage_is_saturated_at_3_v() -> None:
    plant = Plant(P)
    plant.set_environment(x_e=100.0)
    plant.reset(CALIBRATION_POSE)
    plant.advance(np.array([10.0, -7.0, 3.5]), T)
    m = plant.measure()
    assert m.u_applied.tolist() == [3.0, -3.0, 3.0]
    assert m.x_sp.tolist() == pytest.approx([3.0 * P.k_sp, -3.0 * P.k_sp, 3.0 * P.k_sp])


def test_valve_lag_follows_3_23() -> None:
    tau = 0.005
    plant = Plant(P.replace(valve_tau=tau))
    plant.set_environment(x_e=100.0)
    plant.reset(CALIBRATION_POSE)
    plant.advance(np.array([0.0, 2.0, 0.0]), tau)
    assert plant.measure().x_sp[1] == pytest.approx(2.0 * P.k_sp * (1 - np.exp(-1.0)), rel=1e-9)


def test_measurement_is_encoder_quantised() -> None:
    plant = Plant(P)
    plant.set_environment(x_e=100.0)
    plant.reset(CALIBRATION_POSE)
    plant.advance(np.array([2.0, 2.0, 2.0]), 0.3)
    m, true = plant.measure(), plant.true_state[sim.S_Q : sim.S_Q + 3]
    counts = m.q / P.encoder_resolution
    assert np.allclose(counts, np.round(counts), rtol=0, atol=1e-6)
    assert np.all(np.abs(m.q - true) <= 0.5 * P.encoder_resolution + 1e-15)
    assert m.t == pytest.approx(0.3)


def test_published_velocity_is_the_filtered_encoder_derivative() -> None:
    plant = Plant(P)
    plant.set_environment(x_e=100.0)
    plant.reset(CALIBRATION_POSE)
    plant.advance(np.array([3.0, 3.0, 3.0]), 0.6)  # steady saturated speed after ≈ 0.1 s
    published, true = plant.measure().qd, plant.true_state[sim.S_QD : sim.S_QD + 3]
    # a first-order filter of the counts lags a ramp by τ (no speed error) and carries at most one
    # count of quantisation per τ
    assert np.all(np.abs(published - true) <= P.encoder_resolution / P.velocity_filter_tau)
    plant.advance(np.zeros(3), 0.5)  # stopped (stuck) for 50 τ
    assert np.all(np.abs(plant.measure().qd) < 1e-12)


def test_advance_refuses_bad_durations_and_voltages() -> None:
    plant = Plant(P)
    with pytest.raises(ValueError, match="whole number of integrator steps"):
        plant.advance(np.zeros(3), 0.5 * P.dt)
    with pytest.raises(ValueError, match="whole number of integrator steps"):
        plant.advance(np.zeros(3), 0.0)
    with pytest.raises(ValueError, match="u must be 3 finite numbers"):
        plant.advance(np.array([0.0, np.nan, 0.0]), T)
    with pytest.raises(ValueError, match="u must be 3 finite numbers"):
        plant.advance(np.zeros(2), T)
    with pytest.raises(ValueError, match=r"q0\[1\] must be within"):
        plant.reset(np.array([0.0, 2.0, 1.28]))


def test_reset_at_rest_holds_gravity_so_nothing_jumps() -> None:
    plant = Plant(P)
    plant.set_environment(x_e=100.0)
    plant.reset(CALIBRATION_POSE)
    start = plant.true_state
    plant.advance(np.zeros(3), 1.0)
    assert np.array_equal(plant.true_state[sim.S_Q : sim.S_QD + 3], start[sim.S_Q : sim.S_QD + 3])


def test_calibrate_json_has_the_issue_shape_and_the_thesis_figures(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["calibrate", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    keys = {
        "saturated_speed_pos",
        "saturated_speed_neg",
        "speed_unit",
        "breakaway_v",
        "natural_frequency_hz",
        "deadband_v",
    }
    assert set(report) == {"joint_1", "joint_2", "joint_3"}
    assert all(set(entry) == keys for entry in report.values())
    joint_2 = report["joint_2"]
    assert joint_2["speed_unit"] == "deg/s" and report["joint_3"]["speed_unit"] == "m/s"
    # calibration facts (docs/assumptions.md): tuning speed 10–14 °/s at 3 V, breakaway 0.9–1.1 V
    assert 10.0 <= joint_2["saturated_speed_pos"] <= 14.0
    assert -14.0 <= joint_2["saturated_speed_neg"] <= -10.0
    assert 0.9 <= joint_2["breakaway_v"] <= 1.1
    assert joint_2["deadband_v"] == pytest.approx(P.deadband_v, abs=2e-4)


def test_bench_reports_the_step_and_an_error_below_one_encoder_count(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["bench", "plant", "--json", "--repeats", "1"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["step_s"] == P.dt
    assert report["real_time_factor"] > 0.0  # speed itself is the command's output, not a test
    # the 0.2 ms step keeps the trajectory within one encoder count of a run at 20 µs
    assert report["accuracy"]["max_error_encoder_counts"] < 1.0
