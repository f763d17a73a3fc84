"""Kinematics of the Unimate MK-II 2000: (3.8) forward, (3.9) inverse, (3.10) Jacobian."""

from __future__ import annotations

import numpy as np
import pytest

from hydro.plant.kinematics import (
    AXIS_TOLERANCE,
    forward_kinematics,
    forward_kinematics_and_jacobian_into,
    inverse_kinematics,
    jacobian,
)

EPS = np.finfo(float).eps
A2_VALUES = (0.0, 0.15, 0.35)  # m: no offset, and offsets bracketing a plausible shoulder offset


def workspace_grid(a2: float) -> np.ndarray:
    """Cartesian grid (m) of the shell the arm reaches with 0.2 m ≤ d3 ≤ 1.8 m, all round the waist."""
    axis = np.linspace(-1.9, 1.9, 22)  # an even count keeps the grid off the waist axis
    x, y, z = (v.ravel() for v in np.meshgrid(axis, axis, axis, indexing="ij"))
    points = np.column_stack([x, y, z])
    d3 = np.sqrt(np.maximum(np.sum(points**2, axis=1) - a2**2, 0.0))
    return points[(d3 >= 0.2) & (d3 <= 1.8)]


def round_trip_bound(p: np.ndarray, a2: float) -> float:
    """Rounding bound (m) on |FK(IK(p)) − p|.

    d3 = √((r − a2)(r + a2)) inherits r's two hypot roundings (≤ 2ε r) amplified by r/d3 (the d3 = 0
    singularity of J, det J = −ρ d3): ≤ 2ε r²/d3 + ε d3. θ1 = atan2 is good to ε|θ1| ≤ πε, moving the tool
    by πε ρ; θ2's atan2 arguments and FK's products and sums each add a few ε (a2 + d3). Twice the sum
    covers the roundings this count lumps together.
    """
    rho = np.hypot(p[0], p[1])
    r = np.linalg.norm(p)
    d3 = np.sqrt(r**2 - a2**2)
    return 2.0 * EPS * (2.0 * r**2 / d3 + d3 + np.pi * rho + 6.0 * (a2 + d3))


@pytest.mark.parametrize("a2", A2_VALUES)
def test_forward_kinematics_of_inverse_kinematics_returns_the_point(a2: float) -> None:
    points = workspace_grid(a2)
    assert len(points) > 1000
    for p in points:
        q, reachable = inverse_kinematics(p, a2)
        assert reachable
        assert q[2] >= 0.0
        error = np.linalg.norm(forward_kinematics(q, a2) - p)
        assert error <= round_trip_bound(p, a2), (p, q, error)


@pytest.mark.parametrize("a2", A2_VALUES)
def test_inverse_kinematics_recovers_joints_in_front_of_the_waist_axis(a2: float) -> None:
    # The branch of (3.9): ρ = a2 sin θ2 + d3 cos θ2 > 0, d3 > 0, θ1 in (−π, π).
    grid = np.meshgrid(np.linspace(-3.0, 3.0, 13), np.linspace(-1.3, 1.3, 13), np.linspace(0.2, 1.8, 9))
    for q in np.column_stack([g.ravel() for g in grid]):
        if a2 * np.sin(q[1]) + q[2] * np.cos(q[1]) < 0.05:
            continue
        p = forward_kinematics(q, a2)
        q_back, reachable = inverse_kinematics(p, a2)
        assert reachable
        # A position error δp (FK's own ≤ 4ε(a2 + d3) plus IK's bound) maps to ≤ ‖J⁻¹‖ δp in joint space.
        bound = np.linalg.norm(np.linalg.inv(jacobian(q, a2)), 2) * (
            round_trip_bound(p, a2) + 4.0 * EPS * (a2 + q[2])
        )
        assert np.linalg.norm(q_back - q) <= bound, (q, q_back)


@pytest.mark.parametrize("a2", A2_VALUES)
def test_jacobian_matches_central_differences_of_forward_kinematics(a2: float) -> None:
    h = 1e-5  # rad or m
    rng = np.random.default_rng(3)
    for q in rng.uniform([-np.pi, -1.5, 0.0], [np.pi, 1.5, 2.0], size=(200, 3)):
        radius = np.hypot(a2, q[2])  # |p| = √(a2² + d3²) bounds every θ-derivative of p
        numeric = np.empty((3, 3))
        for j in range(3):
            step = np.zeros(3)
            step[j] = h
            numeric[:, j] = (forward_kinematics(q + step, a2) - forward_kinematics(q - step, a2)) / (2 * h)
        # Truncation h²/6 |∂³p/∂q_j³| with |∂³p/∂θ³| ≤ |p| (p is linear in d3), plus the rounding of two FK
        # evaluations (≤ 4ε|p| each) divided by 2h.
        bound = h**2 / 6 * radius + 4.0 * EPS * (radius + h) / h
        assert np.max(np.abs(jacobian(q, a2) - numeric)) <= bound


def test_fused_kinematics_equals_the_separate_functions() -> None:
    rng = np.random.default_rng(6)
    p, jac = np.empty(3), np.empty((3, 3))
    for q in rng.uniform([-np.pi, -1.5, 0.0], [np.pi, 1.5, 2.0], size=(50, 3)):
        forward_kinematics_and_jacobian_into(q, 0.15, p, jac)
        np.testing.assert_array_equal(p, forward_kinematics(q, 0.15))  # same operations, same bits
        np.testing.assert_array_equal(jac, jacobian(q, 0.15))


def test_jacobian_determinant_vanishes_only_at_the_singularities() -> None:
    a2 = 0.15
    rng = np.random.default_rng(4)
    for q in rng.uniform([-np.pi, -1.5, 0.0], [np.pi, 1.5, 2.0], size=(100, 3)):
        rho = a2 * np.sin(q[1]) + q[2] * np.cos(q[1])
        assert np.linalg.det(jacobian(q, a2)) == pytest.approx(-rho * q[2], abs=1e-14)


def test_inverse_kinematics_reports_points_inside_the_shoulder_sphere() -> None:
    a2 = 0.35
    rng = np.random.default_rng(5)
    directions = rng.normal(size=(300, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    for p in directions * rng.uniform(0.0, a2 * (1.0 - 1e-9), size=(300, 1)):
        q, reachable = inverse_kinematics(p, a2)
        assert not reachable
        assert np.all(np.isfinite(q))
        assert q[2] == 0.0
        nearest = a2 * p / np.linalg.norm(p)  # nearest point of the reachable set {|p| ≥ a2}
        assert np.linalg.norm(forward_kinematics(q, a2) - nearest) <= 16 * EPS * a2


def test_inverse_kinematics_of_the_origin_is_the_neutral_pose() -> None:
    q, reachable = inverse_kinematics(np.zeros(3), 0.35)
    assert not reachable
    np.testing.assert_array_equal(q, [0.0, 0.0, 0.0])


@pytest.mark.parametrize("theta1_axis", [0.0, 1.2])
def test_inverse_kinematics_on_the_waist_axis_keeps_the_given_waist_angle(theta1_axis: float) -> None:
    a2 = 0.15
    for p in ([0.0, 0.0, 1.0], [0.0, 0.0, -1.3], [0.3 * AXIS_TOLERANCE, -0.3 * AXIS_TOLERANCE, 0.8]):
        p_arr = np.array(p)
        q, reachable = inverse_kinematics(p_arr, a2, theta1_axis)
        assert not reachable
        assert q[0] == theta1_axis
        assert np.all(np.isfinite(q))
        assert np.linalg.norm(forward_kinematics(q, a2) - p_arr) <= AXIS_TOLERANCE + 16 * EPS * 1.3
