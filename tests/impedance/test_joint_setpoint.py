"""Cartesian desired motion to joint set-points through (3.9) and the Jacobian (3.10)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hydro.impedance.joint_setpoint import JOINT_LIMIT, SINGULAR, UNREACHABLE, JointSetpoints
from hydro.plant.kinematics import forward_kinematics, jacobian

A2 = 0.15  # plant's shoulder offset (unimate.yaml); any a2 > 0 exercises the same algebra


def jdot_qdot_closed_form(q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """J̇q̇ of (3.8) differentiated twice by hand with q̈ = 0 (ρ = a2 s2 + d3 c2, z = a2 c2 − d3 s2)."""
    s1, c1, s2, c2 = math.sin(q[0]), math.cos(q[0]), math.sin(q[1]), math.cos(q[1])
    rho, z = A2 * s2 + q[2] * c2, A2 * c2 - q[2] * s2
    rho_dot = z * qd[1] + c2 * qd[2]
    rho_ddot = -rho * qd[1] ** 2 - 2 * s2 * qd[1] * qd[2]
    z_ddot = -z * qd[1] ** 2 - 2 * c2 * qd[1] * qd[2]
    return np.array(
        [
            -c1 * qd[0] ** 2 * rho - 2 * s1 * qd[0] * rho_dot + c1 * rho_ddot,
            -s1 * qd[0] ** 2 * rho + 2 * c1 * qd[0] * rho_dot + s1 * rho_ddot,
            z_ddot,
        ]
    )


def test_setpoint_reproduces_cartesian_position_velocity_and_acceleration() -> None:
    """FK(θ_d) = x_d, J θ̇_d = ẋ_d and J θ̈_d + J̇θ̇_d = ẍ_d (the closed-form J̇θ̇ checks the difference)."""
    rng = np.random.default_rng(3)
    converter = JointSetpoints(A2)
    for _ in range(50):
        q = np.array([rng.uniform(-1, 1), rng.uniform(-0.3, 0.6), rng.uniform(0.8, 1.5)])
        x_d = forward_kinematics(q, A2)
        xd_dot = rng.normal(size=3) * 0.3
        xd_ddot = rng.normal(size=3) * 2.0
        setpoint = converter.convert(x_d, xd_dot, xd_ddot)
        assert setpoint.status == 0
        np.testing.assert_allclose(forward_kinematics(setpoint.theta, A2), x_d, atol=1e-12)
        J = jacobian(setpoint.theta, A2)
        np.testing.assert_allclose(J @ setpoint.theta_dot, xd_dot, atol=1e-12)
        # Central-difference J̇θ̇: truncation ε²|θ̇|³·O(1) with ε = 1e-4 s, |θ̇| ≲ 2: below 1e-7 m/s².
        reconstructed = J @ setpoint.theta_ddot + jdot_qdot_closed_form(setpoint.theta, setpoint.theta_dot)
        np.testing.assert_allclose(reconstructed, xd_ddot, atol=1e-7)


def test_unreachable_setpoint_is_clamped_finite_and_reported() -> None:
    converter = JointSetpoints(A2)
    setpoint = converter.convert(np.array([0.05, 0.02, -0.03]), np.ones(3), np.ones(3))  # inside r < a2
    assert setpoint.status & UNREACHABLE
    assert setpoint.clamped and "outside the workspace" in setpoint.describe()
    assert np.all(np.isfinite(setpoint.theta))
    np.testing.assert_array_equal(setpoint.theta_dot, 0.0)
    np.testing.assert_array_equal(setpoint.theta_ddot, 0.0)
    assert converter.clamp_count == 1


def test_joint_limits_clamp_the_setpoint_and_stop_that_joint() -> None:
    limits = np.array([[-3.0, 3.0], [-0.5, 0.5], [0.5, 1.2]])
    converter = JointSetpoints(A2, limits)
    q = np.array([0.2, 0.1, 1.4])  # extension beyond 1.2 m
    setpoint = converter.convert(forward_kinematics(q, A2), np.array([0.1, 0.0, -0.1]), np.zeros(3))
    assert setpoint.status == JOINT_LIMIT
    assert setpoint.theta[2] == 1.2
    assert setpoint.theta_dot[2] == 0.0 and setpoint.theta_dot[1] != 0.0


def test_tool_on_the_waist_axis_keeps_previous_waist_angle() -> None:
    converter = JointSetpoints(A2)
    converter.convert(forward_kinematics(np.array([0.7, 0.2, 1.2]), A2), np.zeros(3), np.zeros(3))
    setpoint = converter.convert(np.array([0.0, 0.0, -1.0]), np.zeros(3), np.zeros(3))
    assert setpoint.status & UNREACHABLE
    assert setpoint.theta[0] == pytest.approx(0.7)


def test_singular_jacobian_gives_zero_rates() -> None:
    converter = JointSetpoints(A2)
    setpoint = converter.convert(forward_kinematics(np.array([0.0, 0.3, 0.0]), A2), np.ones(3), np.ones(3))
    assert setpoint.status & SINGULAR
    np.testing.assert_array_equal(setpoint.theta_dot, 0.0)


@pytest.mark.parametrize(
    ("limits", "reason"), [(np.zeros((2, 2)), "shape"), (np.array([[1.0, 0.0]] * 3), "lower < upper")]
)
def test_bad_joint_limits_are_refused(limits: np.ndarray, reason: str) -> None:
    with pytest.raises(ValueError, match=reason):
        JointSetpoints(A2, limits)
