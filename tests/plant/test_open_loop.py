"""Open-loop valve-voltage inputs on joint 2 (the thesis's Fig. 3.7): type-1, integrating behaviour (3.34).

A type-1 plant integrates the valve command: a held voltage gives a constant speed (not a constant
position), the position stays where it is when the voltage returns to zero, and a sine of voltage
gives a position lagging it by a quarter period. Pressures stay between return and supply throughout.
"""

from __future__ import annotations

import math

import numpy as np

from hydro.base.clock import CONTROL_PERIOD
from hydro.plant import simulator as sim
from hydro.plant.calibrate import CALIBRATION_POSE
from hydro.plant.params import load_params
from hydro.plant.unimate import Plant

P = load_params()
T = CONTROL_PERIOD


def run(voltage: object, seconds: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(times, joint-2 angle, pressures p_a/p_b of all joints) under u_2(t) = voltage(t)."""
    plant = Plant(P)
    plant.set_environment(x_e=100.0)
    plant.reset(CALIBRATION_POSE)
    assert callable(voltage)
    times, angles, pressures = [], [], []
    for k in range(round(seconds / T)):
        plant.advance(np.array([0.0, voltage(k * T), 0.0]), T)
        state = plant.true_state
        times.append(plant.time)
        angles.append(state[sim.S_Q + 1])
        pressures.append(state[sim.S_PA : sim.S_PB + 3])
    return np.array(times), np.array(angles), np.array(pressures)


def assert_pressures_physical(pressures: np.ndarray) -> None:
    assert pressures.min() >= P.p_r
    assert pressures.max() <= P.p_s


def test_voltage_step_gives_a_position_ramp_and_the_position_holds_after() -> None:
    t, angle, pressures = run(lambda time: 2.0 if time < 2.0 else 0.0, 3.0)
    speed_early = (angle[(t > 0.6) & (t <= 1.2)][-1] - angle[(t > 0.6) & (t <= 1.2)][0]) / 0.6
    speed_late = (angle[(t > 1.4) & (t <= 2.0)][-1] - angle[(t > 1.4) & (t <= 2.0)][0]) / 0.6
    assert speed_early > 0.0
    assert abs(speed_late - speed_early) <= 0.05 * speed_early  # constant speed: an integrator
    after = angle[t > 2.3]
    assert np.ptp(after) <= P.encoder_resolution[1]  # no return: it stays where the step left it
    assert after[0] - CALIBRATION_POSE[1] > 0.5 * speed_early * 2.0
    assert_pressures_physical(pressures)


def test_voltage_ramp_gives_a_growing_speed() -> None:
    t, angle, pressures = run(lambda time: 1.5 * time, 2.0)  # 0 → 3 V in 2 s
    speed = np.gradient(angle, t)
    window = [speed[(t > a) & (t <= a + 0.2)].mean() for a in (1.0, 1.4, 1.8)]
    assert 0.0 < window[0] < window[1] < window[2]  # speed follows the voltage
    assert np.all(angle[t < 0.5] == CALIBRATION_POSE[1])  # inside deadband + stiction: nothing yet
    assert_pressures_physical(pressures)


def test_voltage_sine_gives_a_position_a_quarter_period_behind() -> None:
    frequency = 0.5
    t, angle, pressures = run(lambda time: 2.5 * math.sin(2 * math.pi * frequency * time), 4.0)
    # the integral of sin is -cos: position peaks where the voltage crosses zero going negative
    late = t >= 2.0
    phase = 2 * np.pi * frequency * t[late]
    centred = angle[late] - angle[late].mean()
    in_phase = float(np.mean(centred * np.sin(phase)))
    quadrature = float(np.mean(centred * -np.cos(phase)))
    assert quadrature > 0.0
    assert abs(in_phase) < 0.2 * quadrature  # lag within ≈ ±11° of the integrator's 90°
    assert_pressures_physical(pressures)
