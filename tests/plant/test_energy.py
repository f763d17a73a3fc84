"""With the valves closed and gravity off the plant is passive: stored energy never grows."""

from __future__ import annotations

import numpy as np

from hydro.plant import simulator as sim
from hydro.plant.calibrate import CALIBRATION_POSE, hydraulic_natural_frequency
from hydro.plant.dynamics import mass_matrix
from hydro.plant.hydraulics import chamber_volumes, fluid_energy
from hydro.plant.params import PlantParams, load_params
from hydro.plant.unimate import Plant


def stored_energy(params: PlantParams, state: np.ndarray) -> float:
    """Kinetic energy ½ q̇ᵀ M q̇ plus the compression energy of the six oil volumes."""
    q, qd = state[sim.S_Q : sim.S_Q + 3], state[sim.S_QD : sim.S_QD + 3]
    energy = 0.5 * qd @ mass_matrix(q, params.a2, params.d2, params.links, params.actuator_inertia) @ qd
    for i in range(3):
        arm = params.moment_arm[i]
        v_a, v_b = chamber_volumes(
            arm * (q[i] - params.q_min[i]),
            arm * (params.q_max[i] - params.q_min[i]),
            params.area_a[i],
            params.area_b[i],
            params.dead_volume_a[i],
            params.dead_volume_b[i],
        )
        energy += fluid_energy(state[sim.S_PA + i], v_a, params.beta)
        energy += fluid_energy(state[sim.S_PB + i], v_b, params.beta)
    return float(energy)


def energy_history(params: PlantParams, duration: float) -> tuple[np.ndarray, float, Plant]:
    """(stored energy every 1 ms of a ``duration`` run from a moving start, initial kinetic energy, plant)."""
    plant = Plant(params)
    plant.set_environment(x_e=100.0)  # no contact
    plant.reset(CALIBRATION_POSE, np.array([0.05, -0.05, 0.02]))
    energies = [stored_energy(params, plant.true_state)]
    state = plant.true_state
    q, qd = state[sim.S_Q : sim.S_Q + 3], state[sim.S_QD : sim.S_QD + 3]
    kinetic = 0.5 * qd @ mass_matrix(q, params.a2, params.d2, params.links, params.actuator_inertia) @ qd
    for _ in range(round(duration / 0.001)):
        plant.advance(np.zeros(3), 0.001)  # 0 V: every spool inside its overlap, ports closed
        energies.append(stored_energy(params, plant.true_state))
    return np.array(energies), float(kinetic), plant


def test_energy_does_not_grow_without_friction() -> None:
    params = load_params().replace(
        g=0.0, static_friction=np.zeros(3), coulomb_friction=np.zeros(3), viscous_friction=np.zeros(3)
    )
    energy, kinetic, _ = energy_history(params, 3.0)
    # Symplectic Euler conserves a nearby energy exactly; the true energy then oscillates by a fraction
    # of order ω·dt (fastest mode) of the energy that sloshes between motion and compression, but never
    # drifts upwards.
    omega_dt = 2 * np.pi * max(hydraulic_natural_frequency(params, j) for j in range(3)) * params.dt
    assert energy.max() - energy[0] <= omega_dt * kinetic


def test_friction_only_removes_energy() -> None:
    params = load_params().replace(g=0.0)
    energy, kinetic, plant = energy_history(params, 1.0)
    assert np.all(np.diff(energy) <= 1e-12 * energy[0])  # rounding of the sum only
    assert np.all(plant.true_state[sim.S_QD : sim.S_QD + 3] == 0.0)  # everything has stuck
    assert energy[0] - energy[-1] > 0.5 * kinetic
