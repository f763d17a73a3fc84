"""Cost of one rigid-body evaluation (D, D_ijk q̇q̇, D_i and the 3×3 solve) called from jitted code.

Run: ``PYTHONPATH=src python scripts/bench_rigid_body.py``. Prints ns per call of
``joint_accelerations_into`` (and of the allocating ``joint_accelerations``) inside a numba loop, the
best of several repetitions (the machine is shared; the minimum is the least disturbed run). The loop
varies q and accumulates q̈ so that nothing is hoisted or eliminated.
"""

from __future__ import annotations

import time

import numba
import numpy as np

from hydro.plant.dynamics import (
    gravity_terms_into,
    joint_accelerations,
    joint_accelerations_into,
    mass_matrix_into,
    rigid_body_terms_into,
    velocity_terms_into,
)
from hydro.plant.kinematics import forward_kinematics_and_jacobian_into


@numba.njit(cache=False)
def _loop_into(n, q, qd, tau, a2, d2, links, inertia, g):
    out = np.empty(3)
    total = 0.0
    for k in range(n):
        q[1] = 0.3 + 1e-7 * k
        joint_accelerations_into(q, qd, tau, a2, d2, links, inertia, g, out)
        total += out[0] + out[1] + out[2]
    return total


@numba.njit(cache=False)
def _loop_alloc(n, q, qd, tau, a2, d2, links, inertia, g):
    total = 0.0
    for k in range(n):
        q[1] = 0.3 + 1e-7 * k
        out = joint_accelerations(q, qd, tau, a2, d2, links, inertia, g)
        total += out[0] + out[1] + out[2]
    return total


@numba.njit(cache=False)
def _loop_fused_terms(n, q, qd, tau, a2, d2, links, inertia, g):
    mass, h, grav = np.empty((3, 3)), np.empty(3), np.empty(3)
    total = 0.0
    for k in range(n):
        q[1] = 0.3 + 1e-7 * k
        rigid_body_terms_into(q, qd, a2, d2, links, inertia, g, mass, h, grav)
        total += mass[0, 0] + mass[0, 1] + mass[0, 2] + mass[1, 1] + mass[1, 2] + mass[2, 2]
        total += h[0] + h[1] + h[2] + grav[1] + grav[2]
    return total


@numba.njit(cache=False)
def _loop_separate_terms(n, q, qd, tau, a2, d2, links, inertia, g):
    mass, h, grav = np.empty((3, 3)), np.empty(3), np.empty(3)
    total = 0.0
    for k in range(n):
        q[1] = 0.3 + 1e-7 * k
        mass_matrix_into(q, a2, d2, links, inertia, mass)
        velocity_terms_into(q, qd, a2, d2, links, h)
        gravity_terms_into(q, a2, d2, links, g, grav)
        total += mass[0, 0] + mass[0, 1] + mass[0, 2] + mass[1, 1] + mass[1, 2] + mass[2, 2]
        total += h[0] + h[1] + h[2] + grav[1] + grav[2]
    return total


@numba.njit(cache=False)
def _loop_kinematics(n, q, a2):
    p = np.empty(3)
    jac = np.empty((3, 3))
    total = 0.0
    for k in range(n):
        q[1] = 0.3 + 1e-7 * k
        forward_kinematics_and_jacobian_into(q, a2, p, jac)
        total += p[2] + jac[2, 1]
    return total


def _ns_per_call(loop, *args, n: int = 1_000_000, repeats: int = 7) -> float:
    loop(10, *args)  # compile
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        loop(n, *args)
        times.append(time.perf_counter() - start)
    return float(np.min(times)) / n * 1e9


def main() -> None:
    rng = np.random.default_rng(0)
    links = np.abs(rng.normal(size=(3, 10))) + 1.0
    args = (np.array([0.1, 0.3, 1.2]), np.array([0.2, -0.1, 0.05]), np.array([10.0, 50.0, 5.0]), 0.15, 0.0)
    dyn = (*args, links, np.array([0.5, 0.5, 1.0]), 9.81)
    print(f"joint_accelerations_into: {_ns_per_call(_loop_into, *dyn):.1f} ns/call")
    print(f"joint_accelerations (allocating): {_ns_per_call(_loop_alloc, *dyn):.1f} ns/call")
    print(f"rigid_body_terms_into (D, h, D_i): {_ns_per_call(_loop_fused_terms, *dyn):.1f} ns/call")
    separate = _ns_per_call(_loop_separate_terms, *dyn)
    print(f"mass_matrix_into + velocity_terms_into + gravity_terms_into: {separate:.1f} ns/call")
    kinematics = _ns_per_call(_loop_kinematics, args[0], 0.15)
    print(f"forward_kinematics_and_jacobian_into: {kinematics:.1f} ns/call")


if __name__ == "__main__":
    main()
