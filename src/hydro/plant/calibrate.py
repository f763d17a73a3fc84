"""The plant's characteristic figures, measured by running the model (``hydro calibrate``).

Every figure comes from a simulation of the plant as loaded, never from the parameter values:

- saturated speed: ±u_max held for 1 s from rest, mean speed over the last 0.5 s;
- breakaway: the smallest constant voltage (bisection to 5 mV) that, held for 1 s from rest with
  the pressures holding the load, moves the joint by at least one encoder count; the figure is the
  mean of the positive and negative magnitudes (both are returned by :func:`breakaway_voltages`);
- hydraulic natural frequency: friction removed, valves closed, the joint given a small initial
  velocity; the frequency of the free oscillation on the oil columns from velocity zero crossings;
- deadband: the largest |u| (bisection) that moves no oil: the chamber pressures of the stuck
  joint stay bit-identical for 50 ms.

The joint under test starts in the force-test geometry (θ2 = 0.2 rad, d3 = 1.28 m) with the plate
moved out of reach; the other joints hold 0 V.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from hydro.plant import simulator as sim
from hydro.plant.params import JOINTS, PlantParams
from hydro.plant.unimate import Plant

#: Rest configuration of the calibration runs: the thesis force-test arm (d3 ≈ 1.3 m).
CALIBRATION_POSE = np.array([0.0, 0.2, 1.28])
_FAR_AWAY = 100.0  # plate x_e (m) below the base: out of reach


def _plant(params: PlantParams) -> Plant:
    plant = Plant(params)
    plant.set_environment(x_e=_FAR_AWAY)
    plant.reset(CALIBRATION_POSE)
    return plant


def _volts(joint: int, value: float) -> np.ndarray:
    u = np.zeros(3)
    u[joint] = value
    return u


def saturated_speed(params: PlantParams, joint: int, sign: float) -> float:
    """Mean joint speed (rad/s or m/s) over 0.5–1.0 s of ±u_max from rest."""
    plant = _plant(params)
    u = _volts(joint, sign * params.u_max)
    plant.advance(u, 0.5)
    start = plant.true_state[sim.S_Q + joint]
    plant.advance(u, 0.5)
    return float((plant.true_state[sim.S_Q + joint] - start) / 0.5)


def moves_from_rest(params: PlantParams, joint: int, volts: float, hold: float = 1.0) -> bool:
    """Whether ``volts`` held for ``hold`` seconds from rest moves the joint by one encoder count."""
    plant = _plant(params)
    start = plant.true_state[sim.S_Q + joint]
    plant.advance(_volts(joint, volts), hold)
    moved = abs(plant.true_state[sim.S_Q + joint] - start)
    return bool(moved >= params.encoder_resolution[joint])


def _bisect(test: Callable[[float], bool], low: float, high: float, tol: float) -> float:
    """Smallest x in [low, high] where the monotone predicate ``test`` becomes true (to ``tol``)."""
    while high - low > tol:
        mid = 0.5 * (low + high)
        if test(mid):
            high = mid
        else:
            low = mid
    return high


def breakaway_voltages(params: PlantParams, joint: int) -> tuple[float, float]:
    """(positive, negative) breakaway voltage magnitudes of ``joint``."""
    positive = _bisect(lambda v: moves_from_rest(params, joint, v), 0.0, params.u_max, 0.005)
    negative = _bisect(lambda v: moves_from_rest(params, joint, -v), 0.0, params.u_max, 0.005)
    return positive, negative


def deadband_voltages(params: PlantParams, joint: int) -> tuple[float, float]:
    """(positive, negative) largest |u| that lets no oil into the stuck joint's chambers."""

    def flows(volts: float) -> bool:
        plant = _plant(params)
        before = plant.true_state
        plant.advance(_volts(joint, volts), 0.05)
        after = plant.true_state
        a, b = sim.S_PA + joint, sim.S_PB + joint
        return bool(after[a] != before[a] or after[b] != before[b])

    positive = _bisect(lambda v: flows(v), 0.0, params.u_max, 1e-4)
    negative = _bisect(lambda v: flows(-v), 0.0, params.u_max, 1e-4)
    return positive, negative


def hydraulic_natural_frequency(params: PlantParams, joint: int) -> float:
    """Frequency (Hz) of the joint's free oscillation on the trapped oil (valves closed, no friction)."""
    frictionless = params.replace(
        static_friction=np.zeros(3), coulomb_friction=np.zeros(3), viscous_friction=np.zeros(3)
    )
    plant = Plant(frictionless)
    plant.set_environment(x_e=_FAR_AWAY)
    qd0 = np.zeros(3)
    qd0[joint] = 1e-3
    plant.reset(CALIBRATION_POSE, qd0)
    velocities = []
    for _ in range(2000):
        plant.advance(np.zeros(3), params.dt)
        velocities.append(plant.true_state[sim.S_QD + joint])
    v = np.array(velocities)
    crossings = np.nonzero(np.signbit(v[1:]) != np.signbit(v[:-1]))[0]
    if len(crossings) < 3:
        return math.nan
    half_periods = np.diff(crossings) * params.dt
    return float(1.0 / (2.0 * np.mean(half_periods)))


def calibrate(params: PlantParams) -> dict[str, dict[str, float | str]]:
    """The ``hydro calibrate --json`` figures for every joint."""
    report: dict[str, dict[str, float | str]] = {}
    for joint, name in enumerate(JOINTS):
        revolute = joint < 2
        scale = math.degrees(1.0) if revolute else 1.0
        pos, neg = breakaway_voltages(params, joint)
        db_pos, db_neg = deadband_voltages(params, joint)
        report[name] = {
            "saturated_speed_pos": round(saturated_speed(params, joint, 1.0) * scale, 4),
            "saturated_speed_neg": round(saturated_speed(params, joint, -1.0) * scale, 4),
            "speed_unit": "deg/s" if revolute else "m/s",
            "breakaway_v": round(0.5 * (pos + neg), 3),
            "natural_frequency_hz": round(hydraulic_natural_frequency(params, joint), 2),
            "deadband_v": round(0.5 * (db_pos + db_neg), 4),
        }
    return report
