"""Stick-slip: nothing moves below breakaway, motion starts above it, and integral control hunts."""

from __future__ import annotations

import numpy as np
import pytest

from hydro.base.clock import CONTROL_PERIOD
from hydro.plant import simulator as sim
from hydro.plant.calibrate import CALIBRATION_POSE, breakaway_voltages, moves_from_rest
from hydro.plant.params import load_params
from hydro.plant.unimate import Plant

P = load_params()
T = CONTROL_PERIOD  # control period (docs/assumptions.md)


def rest_plant() -> Plant:
    plant = Plant(P)
    plant.set_environment(x_e=100.0)
    plant.reset(CALIBRATION_POSE)
    return plant


@pytest.mark.parametrize("joint", [0, 1, 2])
def test_nothing_moves_inside_the_deadband(joint: int) -> None:
    plant = rest_plant()
    start = plant.true_state
    u = np.zeros(3)
    u[joint] = 0.99 * P.deadband_v
    plant.advance(u, 2.0)
    end = plant.true_state
    assert np.array_equal(end[sim.S_Q : sim.S_Q + 3], start[sim.S_Q : sim.S_Q + 3])
    assert np.array_equal(end[sim.S_PA : sim.S_PB + 3], start[sim.S_PA : sim.S_PB + 3])  # no oil moved


def test_joint_2_breakaway_is_the_thesis_threshold() -> None:
    # docs/assumptions.md / thesis §4.2.6: motion starts once the control signal passes ≈ 0.9–1.1 V
    positive, negative = breakaway_voltages(P, 1)
    assert 0.9 <= positive <= 1.1
    assert 0.9 <= negative <= 1.1


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_below_breakaway_nothing_moves_above_it_motion_starts(sign: float) -> None:
    positive, negative = breakaway_voltages(P, 1)
    threshold = positive if sign > 0 else negative
    # 2 % either side: well outside the 5 mV bisection tolerance
    assert not moves_from_rest(P, 1, sign * 0.98 * threshold)
    assert moves_from_rest(P, 1, sign * 1.02 * threshold)


def test_static_friction_holds_a_joint_the_pressure_cannot_break_free() -> None:
    # a stuck joint stays exactly still while the chamber pressures build up below breakaway
    plant = rest_plant()
    u = np.array([0.0, P.deadband_v * 1.02, 0.0])
    before = plant.true_state
    plant.advance(u, 0.01)
    after = plant.true_state
    assert after[sim.S_Q + 1] == before[sim.S_Q + 1]
    assert after[sim.S_PA + 1] > before[sim.S_PA + 1]  # the cap side is filling
    assert after[sim.S_STUCK + 1] == 1.0


def test_integral_control_hunts_about_the_set_point() -> None:
    """Thesis §4.2.3: PI with a high integral gain (k_p = 950 V/rad, k_i = 38000 V/(rad·s), tracking
    anti-wind-up k_t = 650 1/s) builds up until the joint breaks free, overshoots, sticks on the other
    side of the set-point, and again: a stick-slip limit cycle instead of a settled error."""
    plant = rest_plant()
    target = CALIBRATION_POSE[1] + np.radians(0.5)
    integral = 0.0
    readings, stuck = [], []
    for _ in range(round(8.0 / T)):
        error = target - plant.measure().q[1]
        wanted = 950.0 * error + integral
        applied = float(np.clip(wanted, -P.u_max, P.u_max))
        integral += (38000.0 * error - 650.0 * (wanted - applied)) * T
        plant.advance(np.array([0.0, applied, 0.0]), T)
        readings.append(plant.measure().q[1] - target)
        stuck.append(plant.true_state[sim.S_STUCK + 1])
    late = slice(len(stuck) // 2, None)
    breakaways = np.count_nonzero(np.diff(np.array(stuck[late])) < 0)
    seen = np.array(readings[late])
    assert breakaways >= 4  # keeps breaking free in the second half of the run
    assert seen.min() < 0.0 < seen.max()  # the encoder sees it on both sides of the set-point
    assert np.ptp(seen) <= 2.5 * P.encoder_resolution[1]  # slight: about one count, as in the thesis
