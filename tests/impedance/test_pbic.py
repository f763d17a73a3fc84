"""The assembled outer loop (Fig. 4.1) against the 1-D perfect-positioner loop of Fig. 4.53."""

from __future__ import annotations

import numpy as np
import pytest

from hydro.base.clock import CONTROL_PERIOD
from hydro.impedance import ImpedanceFilter, regulation_form, study_target
from hydro.loops.ideal import simulate_perfect_positioner, spring_force
from hydro.loops.outer import ImpedanceController
from hydro.modifiers import make_modifier
from hydro.plant.kinematics import forward_kinematics, inverse_kinematics

T = CONTROL_PERIOD
A2 = 0.15
X_E, K_E = 0.13, 70_000.0


def touching_pose() -> np.ndarray:
    q, reachable = inverse_kinematics(np.array([1.25, 0.3, -X_E]), A2, 0.0)
    assert reachable
    return q


@pytest.mark.parametrize("name", ["indirect_adaptive", "direct_adaptive", "rate_varying_integral"])
def test_arm_with_perfect_joint_positioners_reproduces_the_1d_loop(name: str) -> None:
    """Through FK, the force-axis mapping, IK and the Jacobian, the force equals the 1-D loop's.

    The only difference is the IK/FK round trip, a few ulps of the 1.3 m reach (≈ 1e-15 m) per tick:
    times k_e and a few thousand ticks of the loop's memory, far below 1e-6 N.
    """
    target = study_target("force_regulation", regulation_form(name))
    steps = 3000
    reference = simulate_perfect_positioner(
        ImpedanceFilter(target, T), make_modifier(name), np.full(steps, 1000.0), x_0=X_E, x_e=X_E, k_e=K_E
    )
    controller = ImpedanceController(target, make_modifier(name), A2, T)
    q, qd = touching_pose(), np.zeros(3)
    controller.reset(q, qd, 0.0, 1000.0)
    forces = np.empty(steps)
    for k in range(steps):
        f = spring_force(-forward_kinematics(q, A2)[2], X_E, K_E)
        forces[k] = f
        setpoint = controller.step(q, qd, f, 1000.0)
        assert setpoint.status == 0
        q, qd = setpoint.theta, setpoint.theta_dot
    np.testing.assert_allclose(forces, reference.f, rtol=0, atol=1e-6)
    # The free axes stayed where they were.
    np.testing.assert_allclose(forward_kinematics(q, A2)[:2], [1.25, 0.3], atol=1e-12)


def test_switching_on_at_rest_holds_the_joint_setpoint() -> None:
    target = study_target("force_regulation", "c")
    controller = ImpedanceController(target, make_modifier("integral"), A2, T)
    q = touching_pose()
    controller.reset(q, np.zeros(3), 1000.0, 1000.0)  # already pressing with f = f_r
    setpoint = controller.step(q, np.zeros(3), 1000.0, 1000.0)
    np.testing.assert_allclose(setpoint.theta, q, atol=1e-12)
    np.testing.assert_array_equal(setpoint.theta_dot, 0.0)


def test_swapping_modifiers_through_the_controller_keeps_the_reference() -> None:
    target = study_target("force_regulation", "a")
    controller = ImpedanceController(target, make_modifier("integral"), A2, T)
    q, qd = touching_pose(), np.zeros(3)
    controller.reset(q, qd, 0.0, 1000.0)
    for _ in range(50):
        f = spring_force(-forward_kinematics(q, A2)[2], X_E, K_E)
        setpoint = controller.step(q, qd, f, 1000.0)
        q, qd = setpoint.theta, setpoint.theta_dot
    before = controller.x_r
    f = spring_force(-forward_kinematics(q, A2)[2], X_E, K_E)
    controller.swap_modifier(make_modifier("direct_adaptive"), q, qd, f, 1000.0)
    controller.step(q, qd, f, 1000.0)
    assert controller.x_r == pytest.approx(before, abs=1e-12)


def test_without_modifier_all_axes_follow_the_reference() -> None:
    target = study_target("interrupted_circle")
    controller = ImpedanceController(target, None, A2, T)
    q = touching_pose()
    start = forward_kinematics(q, A2)
    controller.reset(q, np.zeros(3), 0.0, 0.0)
    goal = start + np.array([0.05, 0.0, 0.05])  # free space: no contact force
    for _ in range(5000):
        setpoint = controller.step(q, np.zeros(3), 0.0, 0.0, reference=goal)
        q = setpoint.theta
    np.testing.assert_allclose(forward_kinematics(q, A2), goal, atol=1e-9)


def test_mismatched_periods_are_refused() -> None:
    with pytest.raises(ValueError, match="period"):
        ImpedanceController(study_target("force_regulation"), make_modifier("integral", period=0.001), A2, T)


def test_setpoint_source_drives_the_runner_loop_and_records_estimates() -> None:
    """The runner's call signature (k, t_k, measurement) with a perfect joint positioner standing in."""
    from types import SimpleNamespace

    from hydro.loops.outer import ImpedanceSetpointSource

    target = study_target("force_regulation", "c")
    steps = 2000
    source = ImpedanceSetpointSource(
        ImpedanceController(target, make_modifier("indirect_adaptive"), A2, T), np.full(steps, 1000.0)
    )
    reference = simulate_perfect_positioner(
        ImpedanceFilter(target, T),
        make_modifier("indirect_adaptive"),
        np.full(steps, 1000.0),
        x_0=X_E,
        x_e=X_E,
        k_e=K_E,
    )
    q, qd = touching_pose(), np.zeros(3)
    for k in range(len(source)):
        force = spring_force(-forward_kinematics(q, A2)[2], X_E, K_E)
        q, qd, _ = source(k, k * T, SimpleNamespace(q=q, qd=qd, force=force))
    record = source.record
    np.testing.assert_allclose(record.x_r, reference.x_r, rtol=0, atol=1e-12)
    assert np.all(np.isfinite(record.k_e_hat)) and np.all(record.status == 0)
    assert record.k_e_hat[-1] < 35_000.0  # the estimate moved
