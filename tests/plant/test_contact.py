"""The plate (5.1): contact only when penetrating, and at rest the force is k_e × penetration."""

from __future__ import annotations

import numpy as np
import pytest

from hydro.base.clock import CONTROL_PERIOD
from hydro.plant import simulator as sim
from hydro.plant.dynamics import gravity_terms
from hydro.plant.kinematics import forward_kinematics, jacobian
from hydro.plant.params import load_params
from hydro.plant.unimate import Plant

P = load_params()
T = CONTROL_PERIOD
POSE = np.array([0.0, 0.2, 1.28])
SURFACE = -float(forward_kinematics(POSE, P.a2)[2])  # x = -z of the tool at POSE


def press(plant: Plant, depth: float, seconds: float = 3.0) -> None:
    """P-control joint 2 (k_p = 950 V/rad) towards a pose ``depth`` below the plate (others at 0 V),
    then close the valves and let it settle."""
    target = POSE.copy()
    target[1] += depth / np.hypot(P.a2, POSE[2])  # small rotation ≈ depth / lever arm
    for _ in range(round(seconds / T)):
        m = plant.measure()
        u = np.array([0.0, np.clip(950.0 * (target[1] - m.q[1]), -3.0, 3.0), 0.0])
        plant.advance(u, T)
    plant.advance(np.zeros(3), 0.5)  # valves closed: the arm comes to rest against the plate


def penetration(plant: Plant, x_e: float) -> float:
    return -float(plant.tool_position()[2]) - x_e


@pytest.mark.parametrize("k_e", [7000.0, 70000.0, 140000.0])
def test_at_equilibrium_contact_force_is_k_e_times_penetration(k_e: float) -> None:
    plant = Plant(P)
    x_e = SURFACE + 0.002  # surface 2 mm below the tool at rest
    plant.set_environment(x_e=x_e, k_e=k_e, c_e=2000.0)  # damping acts only while the tool moves
    plant.reset(POSE)
    press(plant, 0.008)
    force = plant.measure().force
    assert np.all(plant.true_state[sim.S_QD : sim.S_QD + 3] == 0.0)  # at rest: equilibrium
    assert penetration(plant, x_e) > 0.001  # really pressing
    assert force == pytest.approx(k_e * penetration(plant, x_e), rel=1e-9)


def test_no_force_without_penetration() -> None:
    plant = Plant(P)
    plant.set_environment(x_e=SURFACE + 0.05)
    plant.reset(POSE)
    press(plant, 0.01, seconds=1.0)
    assert penetration(plant, SURFACE + 0.05) < 0.0
    assert plant.measure().force == 0.0


@pytest.mark.parametrize("normal", [(0.0, 0.0, 1.0), (0.28, 0.0, 0.96)])
def test_reset_in_contact_holds_the_contact_force_without_a_jump(normal: tuple[float, float, float]) -> None:
    plant = Plant(P)
    n = np.array(normal)
    x_e = -float(n @ forward_kinematics(POSE, P.a2)) - 0.005  # the tool starts 5 mm into the plate
    plant.set_environment(x_e=x_e, normal=n)
    plant.reset(POSE)
    first = plant.measure().force
    # the actuators alone (no friction needed) balance gravity and the contact force: τ = D - Jᵀ(f n)
    holding = gravity_terms(POSE, P.a2, P.d2, P.links, P.g) - first * (jacobian(POSE, P.a2).T @ n)
    assert plant.measure().effort == pytest.approx(holding, rel=1e-9, abs=1e-6)
    plant.advance(np.zeros(3), 0.5)
    assert first == pytest.approx(P.k_e * 0.005, rel=1e-9)
    assert plant.measure().force == pytest.approx(first, rel=1e-6)


def test_compliant_sensor_reads_the_series_spring_force() -> None:
    # (3.14)/(3.16) at rest: the sensor spring k_s and the plate k_e carry the same force
    k_s = 2.0e6
    params = P.replace(k_s=k_s)
    plant = Plant(params)
    x_e = SURFACE + 0.002
    plant.set_environment(x_e=x_e, k_e=70000.0)
    plant.reset(POSE)
    press(plant, 0.008)
    series = k_s * 70000.0 / (k_s + 70000.0)
    assert plant.measure().force == pytest.approx(series * penetration(plant, x_e), rel=1e-6)


def test_plate_with_mass_settles_to_the_series_spring_force() -> None:
    # (3.14b) with m_e > 0: the plate mass rings on k_s and k_e and settles where both carry the force
    k_s = 2.0e6
    plant = Plant(P.replace(k_s=k_s, c_s=200.0))
    x_e = SURFACE + 0.002
    plant.set_environment(x_e=x_e, k_e=70000.0, m_e=5.0, c_e=100.0)
    plant.reset(POSE)
    press(plant, 0.008)
    plant.advance(np.zeros(3), 1.0)
    series = k_s * 70000.0 / (k_s + 70000.0)
    assert plant.measure().force == pytest.approx(series * penetration(plant, x_e), rel=1e-6)


def test_plate_can_be_moved_and_stiffened_between_steps() -> None:
    plant = Plant(P)
    x_e = SURFACE - 0.004
    plant.set_environment(x_e=x_e, k_e=10000.0)
    plant.reset(POSE)
    plant.advance(np.zeros(3), 0.1)
    soft, soft_depth = plant.measure().force, penetration(plant, x_e)
    plant.set_environment(k_e=42000.0)
    plant.advance(np.zeros(3), T)
    stiff, stiff_depth = plant.measure().force, penetration(plant, x_e)
    plant.set_environment(x_e=SURFACE + 0.1)
    plant.advance(np.zeros(3), T)
    assert soft == pytest.approx(10000.0 * soft_depth, rel=1e-9)
    assert stiff == pytest.approx(42000.0 * stiff_depth, rel=1e-9)
    assert plant.measure().force == 0.0


def test_bad_environment_values_are_refused() -> None:
    plant = Plant(P)
    with pytest.raises(ValueError, match="k_e must be >= 0"):
        plant.set_environment(k_e=-1.0)
    with pytest.raises(ValueError, match="m_e > 0 needs a compliant sensor"):
        plant.set_environment(m_e=5.0)
    with pytest.raises(ValueError, match="m_e is too small for the step"):
        Plant(P.replace(k_s=2.0e6)).set_environment(m_e=0.01)
    with pytest.raises(ValueError, match="normal must be a unit vector"):
        plant.set_environment(normal=np.array([0.0, 0.0, 2.0]))
