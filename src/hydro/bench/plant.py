"""Speed and step-size accuracy of the plant (``hydro bench plant``)."""

from __future__ import annotations

import math
import os
import platform
import statistics
import time

import numpy as np

from hydro.base.clock import CONTROL_PERIOD
from hydro.plant import simulator as sim
from hydro.plant.calibrate import CALIBRATION_POSE
from hydro.plant.params import PlantParams
from hydro.plant.unimate import Plant


def _drive(t: float) -> np.ndarray:
    """Valve voltages exercising all three joints: saturation, deadband, reversals, stick-slip."""
    return np.array(
        [
            2.5 * math.sin(2.0 * math.pi * 0.5 * t),
            3.5 * math.sin(2.0 * math.pi * 0.7 * t + 1.0),
            1.8 * math.sin(2.0 * math.pi * 0.3 * t + 2.0),
        ]
    )


def drive_sequence(duration: float, period: float = CONTROL_PERIOD) -> np.ndarray:
    """The valve voltages of :func:`_drive` for every control period of a ``duration``-second run."""
    return np.array([_drive(k * period) for k in range(round(duration / period))])


def run(
    params: PlantParams, volts: np.ndarray, period: float = CONTROL_PERIOD, record: bool = True
) -> np.ndarray:
    """True joint positions after every control period of a run through the voltages ``volts``.

    Each period is one ``advance`` and one ``measure``, as a driver or the in-process runner does;
    with ``record=False`` nothing else happens (the timed runs).
    """
    plant = Plant(params)
    plant.set_environment(x_e=100.0)
    plant.reset(CALIBRATION_POSE)
    out = np.empty((len(volts), 3))
    for k in range(len(volts)):
        plant.advance(volts[k], period)
        plant.measure()
        if record:
            out[k] = plant.true_state[sim.S_Q : sim.S_Q + 3]
    return out


def real_time_factor(
    params: PlantParams, duration: float = 5.0, repeats: int = 5
) -> tuple[float, float, float]:
    """Median over ``repeats`` runs of (simulated s per wall s, wall s, simulated s per CPU s).

    The CPU-time figure is the one to compare across runs on a shared machine (it excludes the time
    other processes hold the cores); the wall-clock figure is what a user sees.
    """
    run(params, drive_sequence(0.02))  # compile / load the numba cache outside the timing
    volts = drive_sequence(duration)
    walls, cpus = [], []
    for _ in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        run(params, volts, record=False)
        walls.append(time.perf_counter() - start)
        cpus.append(time.process_time() - start_cpu)
    wall = statistics.median(walls)
    return duration / wall, wall, duration / statistics.median(cpus)


def step_accuracy(params: PlantParams, duration: float = 4.0) -> dict[str, float]:
    """Largest joint-position difference against the same run at a 10× smaller integrator step."""
    volts = drive_sequence(duration)
    coarse = run(params, volts)
    fine = run(params.replace(dt=params.dt / 10.0), volts)
    error = np.max(np.abs(coarse - fine), axis=0)
    counts = error / params.encoder_resolution
    return {
        "reference_step_s": params.dt / 10.0,
        "duration_s": duration,
        "max_error_joint_1_deg": float(np.degrees(error[0])),
        "max_error_joint_2_deg": float(np.degrees(error[1])),
        "max_error_joint_3_m": float(error[2]),
        "max_error_encoder_counts": float(np.max(counts)),
    }


def bench(params: PlantParams, repeats: int = 5) -> dict[str, object]:
    """The ``hydro bench plant --json`` report."""
    factor, wall, factor_cpu = real_time_factor(params, repeats=repeats)
    return {
        "real_time_factor": round(factor, 1),
        "real_time_factor_cpu": round(factor_cpu, 1),
        "step_s": params.dt,
        "control_period_s": CONTROL_PERIOD,
        "simulated_s_per_run": 5.0,
        "runs": repeats,
        "median_wall_s": round(wall, 4),
        "joints": 3,
        "accuracy": step_accuracy(params),
        "machine": f"{platform.machine()} {platform.system()}, {os.cpu_count()} cores, "
        f"load average {os.getloadavg()[0]:.2f}, Python {platform.python_version()}",
    }
