"""Rigid-body dynamics (3.11)–(3.13): the closed form against Paul's pseudo-inertia definition."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from hydro.plant.dynamics import (
    LINK_FIELDS,
    check_link_parameters,
    gravity_terms,
    gravity_terms_reference,
    joint_accelerations,
    kinetic_energy,
    mass_matrix,
    mass_matrix_reference,
    potential_energy,
    rigid_body_terms_into,
    velocity_terms,
    velocity_terms_reference,
)
from hydro.plant.pseudo_inertia import link_transforms, pseudo_inertia_matrix

EPS = np.finfo(float).eps
G = 9.81
NO_ACTUATORS = np.zeros(3)


def random_links(rng: np.random.Generator) -> np.ndarray:
    """Physical link parameters: any mass, CoG, and a positive-definite spread about the CoG."""
    links = np.empty((3, len(LINK_FIELDS)))
    for p in range(3):
        m = rng.uniform(2.0, 60.0)
        centre = rng.uniform(-0.4, 0.4, 3)
        rotation, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        spread = rotation @ np.diag(rng.uniform(0.03, 0.5, 3) ** 2) @ rotation.T  # ∫(r−c)(r−c)ᵀ dm / m
        second = m * (spread + np.outer(centre, centre))  # ∫ r rᵀ dm about the link-frame origin
        tr = np.trace(second)
        links[p] = [m, *centre, tr - second[0, 0], tr - second[1, 1], tr - second[2, 2],
                    second[0, 1], second[0, 2], second[1, 2]]  # fmt: skip
    return links


def random_case(rng: np.random.Generator) -> tuple[np.ndarray, float, float, np.ndarray]:
    """(q, a2, d2, links) over the workspace, with a nonzero d2 so every Appendix term is exercised."""
    q = rng.uniform([-np.pi, -1.5, 0.0], [np.pi, 1.5, 2.0])
    return q, rng.uniform(0.0, 0.4), rng.uniform(-0.2, 0.2), random_links(rng)


def magnitude_matrix(links: np.ndarray, p: int) -> np.ndarray:
    """|J_p| with each diagonal entry replaced by tr ∫rrᵀ dm, which bounds every Ixx, ∫x² dm, … term."""
    pseudo = np.abs(pseudo_inertia_matrix(links[p - 1]))
    pseudo[:3, :3] += np.eye(3) * (np.trace(pseudo[:3, :3]) - np.diag(pseudo[:3, :3]))
    return pseudo


def abs_derivative(q: np.ndarray, a2: float, d2: float, p: int, joints: tuple[int, ...]) -> np.ndarray:
    """Magnitude of the terms of ∂ⁿT_p/∂q_j… with every sin and cos taken as 1.

    Taking the trigonometric factors as 1 (not their values) also covers their absolute rounding error:
    cos(θ2 + 90°) is good to ε(|θ2| + π/2) absolutely, not relatively, near θ2 = 0.
    """
    q_ops = (np.abs(np.array([[0, -1, 0, 0], [1, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]], float)),) * 2 + (
        np.eye(4)[:, [2]] @ np.eye(4)[[3], :],  # Paul's Q of a prismatic joint
    )
    result = np.eye(4)
    for i, (a, d) in enumerate([(0.0, 0.0), (a2, d2), (0.0, q[2])][:p]):
        for _ in range(joints.count(i)):
            result = result @ q_ops[i]
        worst = np.ones((4, 4))
        worst[3, :3] = 0.0
        worst[:, 3] = [abs(a), abs(a), abs(d), 1.0]
        result = result @ worst
    return result if all(j < p for j in joints) else np.zeros((4, 4))


def rounding_bound_mass(q: np.ndarray, a2: float, d2: float, links: np.ndarray) -> np.ndarray:
    """Entry-wise bound on the rounding of either evaluation of D_ij.

    Each D_ij is a sum of at most ~64 products (4×4×4 traces) of the magnitudes Σ_p tr(|U_pj| |J_p| |U_pi|ᵀ);
    floating-point summation of n terms errs by ≤ nε times the sum of their magnitudes (γ_n).
    """
    scale = np.zeros((3, 3))
    for p in range(1, 4):
        u = [abs_derivative(q, a2, d2, p, (j,)) for j in range(3)]
        scale += np.array(
            [[np.trace(u[j] @ magnitude_matrix(links, p) @ u[i].T) for j in range(3)] for i in range(3)]
        )
    return 64 * EPS * scale


def rounding_bound_velocity(q: np.ndarray, a2: float, d2: float, links: np.ndarray) -> np.ndarray:
    """Bound on the rounding of D_ijk recovered by polarisation (three evaluations, each γ_64 as for D_ij)."""
    scale = np.zeros((3, 3, 3))
    for p in range(1, 4):
        for i in range(3):
            u_i = abs_derivative(q, a2, d2, p, (i,))
            for j in range(3):
                for k in range(3):
                    u_jk = abs_derivative(q, a2, d2, p, (j, k))
                    scale[i, j, k] += np.trace(u_jk @ magnitude_matrix(links, p) @ u_i.T)
    return 3 * 64 * EPS * scale


def rounding_bound_gravity(q: np.ndarray, a2: float, d2: float, links: np.ndarray) -> np.ndarray:
    """Bound on the rounding of D_i: γ_16 times the magnitudes Σ_p m_p g |∂T_p/∂q_i|_(3,:) |r̄_p|."""
    scale = np.zeros(3)
    for p in range(1, 4):
        centre = np.abs(np.append(links[p - 1, 1:4], 1.0))
        scale += [links[p - 1, 0] * G * (abs_derivative(q, a2, d2, p, (i,)) @ centre)[2] for i in range(3)]
    return 16 * EPS * scale


def christoffel_tensor(
    q: np.ndarray, a2: float, d2: float, links: np.ndarray, terms: Callable[..., np.ndarray]
) -> np.ndarray:
    """D_ijk recovered from a velocity-term function by polarisation of the quadratic form in q̇."""
    basis = np.eye(3)
    diag = [terms(q, basis[j], a2, d2, links) for j in range(3)]
    tensor = np.empty((3, 3, 3))
    for j in range(3):
        for k in range(3):
            if j == k:
                tensor[:, j, k] = diag[j]
            else:
                tensor[:, j, k] = 0.5 * (terms(q, basis[j] + basis[k], a2, d2, links) - diag[j] - diag[k])
    return tensor


def test_reference_transforms_are_the_thesis_t2_and_t3() -> None:
    # (3.4) and (3.6) with the DH table's d2 = 0.
    q, a2 = np.array([0.7, -0.4, 1.3]), 0.2
    (s1, c1), (s2, c2), d3 = (np.sin(q[0]), np.cos(q[0])), (np.sin(q[1]), np.cos(q[1])), q[2]
    rotation = [[-c1 * s2, -s1, c1 * c2], [-s1 * s2, c1, s1 * c2], [-c2, 0.0, -s2]]
    t2 = np.block(
        [[np.array(rotation), np.array([[a2 * c1 * s2], [a2 * s1 * s2], [a2 * c2]])], [np.eye(4)[3]]]
    )
    t3 = t2.copy()
    t3[:3, 3] += d3 * np.array([c1 * c2, s1 * c2, -s2])
    a_1, a_2, a_3 = link_transforms(q, a2, 0.0)
    np.testing.assert_allclose(a_1 @ a_2, t2, rtol=0, atol=8 * EPS * (1 + a2))
    np.testing.assert_allclose(a_1 @ a_2 @ a_3, t3, rtol=0, atol=8 * EPS * (1 + a2 + d3))


def test_random_links_are_physical() -> None:
    rng = np.random.default_rng(9)
    for _ in range(50):
        check_link_parameters(random_links(rng))


@pytest.mark.parametrize(
    ("field", "value", "rule"),
    [
        ("m", -1.0, "m must be > 0"),
        ("Ixx", 1e3, "positive definite"),  # Ixx > Iyy + Izz: the triangle inequality broken
        ("x_bar", 50.0, "positive definite"),  # a CoG 50 m out, inertia about the origin far too small
        ("Ixy", np.nan, "finite"),
    ],
)
def test_nonphysical_link_parameters_are_refused(field: str, value: float, rule: str) -> None:
    links = random_links(np.random.default_rng(8))
    links[2, LINK_FIELDS.index(field)] = value
    with pytest.raises(ValueError, match=f"link 3: .*{rule}"):
        check_link_parameters(links)
    with pytest.raises(ValueError, match="shape"):
        check_link_parameters(links[:2])


def test_mass_matrix_equals_the_pseudo_inertia_definition() -> None:
    rng = np.random.default_rng(10)
    for _ in range(150):
        q, a2, d2, links = random_case(rng)
        actuators = rng.uniform(0.0, 5.0, 3)
        difference = mass_matrix(q, a2, d2, links, actuators) - mass_matrix_reference(
            q, a2, d2, links, actuators
        )
        assert np.all(np.abs(difference) <= rounding_bound_mass(q, a2, d2, links) + 4 * EPS * actuators.max())


def test_mass_matrix_is_symmetric_positive_definite_over_the_workspace() -> None:
    rng = np.random.default_rng(11)
    grid = np.meshgrid(np.linspace(-np.pi, np.pi, 5), np.linspace(-1.5, 1.5, 25), np.linspace(0.0, 2.0, 21))
    configurations = np.column_stack([g.ravel() for g in grid])
    for _ in range(5):
        _, a2, d2, links = random_case(rng)
        for q in configurations:
            mass = mass_matrix(q, a2, d2, links, NO_ACTUATORS)  # rigid links alone, no actuator inertia
            assert np.array_equal(mass, mass.T)
            eigenvalues = np.linalg.eigvalsh(mass)
            # Positive beyond the eigenvalues' own rounding (≤ a few ε‖D‖).
            assert eigenvalues[0] > 16 * EPS * eigenvalues[-1]


def test_velocity_terms_equal_the_pseudo_inertia_definition() -> None:
    rng = np.random.default_rng(12)
    for _ in range(40):
        q, a2, d2, links = random_case(rng)
        reference = christoffel_tensor(q, a2, d2, links, velocity_terms_reference)
        closed_form = christoffel_tensor(q, a2, d2, links, velocity_terms)
        assert np.all(np.abs(closed_form - reference) <= rounding_bound_velocity(q, a2, d2, links))


def test_velocity_terms_are_the_christoffel_symbols_of_the_mass_matrix() -> None:
    rng = np.random.default_rng(13)
    h = 1e-4  # rad or m
    for _ in range(100):
        q, a2, d2, links = random_case(rng)
        partial = np.empty((3, 3, 3))  # partial[a, b, c] = ∂D_ab/∂q_c
        for c in range(3):
            step = np.zeros(3)
            step[c] = h
            partial[:, :, c] = (
                mass_matrix(q + step, a2, d2, links, NO_ACTUATORS)
                - mass_matrix(q - step, a2, d2, links, NO_ACTUATORS)
            ) / (2 * h)
        symbols = 0.5 * (partial.transpose(0, 2, 1) + partial - partial.transpose(2, 0, 1))  # [i,j,k]
        # D is a trigonometric polynomial of degree 2 in θ2 (|∂³/∂θ2³| ≤ 8 × its coefficients' magnitude,
        # bounded by the rounding scale/64ε), quadratic in d3 (central differences exact) and free of θ1.
        scale = rounding_bound_mass(q, a2, d2, links) / (64 * EPS)
        entry_bound = h**2 / 6 * 8 * scale + 2 * 64 * EPS * scale / (2 * h)
        bound = 1.5 * np.max(np.maximum(entry_bound[:, :, None], entry_bound[None, :, :]))
        assert np.max(np.abs(christoffel_tensor(q, a2, d2, links, velocity_terms) - symbols)) <= bound


def test_gravity_terms_equal_the_pseudo_inertia_definition() -> None:
    rng = np.random.default_rng(14)
    for _ in range(300):
        q, a2, d2, links = random_case(rng)
        difference = gravity_terms(q, a2, d2, links, G) - gravity_terms_reference(q, a2, d2, links, G)
        assert np.all(np.abs(difference) <= rounding_bound_gravity(q, a2, d2, links))


def test_gravity_terms_are_the_gradient_of_the_potential_energy() -> None:
    rng = np.random.default_rng(15)
    h = 1e-4
    for _ in range(200):
        q, a2, d2, links = random_case(rng)
        numeric = np.empty(3)
        for i in range(3):
            step = np.zeros(3)
            step[i] = h
            numeric[i] = (
                potential_energy(q + step, a2, d2, links, G) - potential_energy(q - step, a2, d2, links, G)
            ) / (2 * h)
        # V = g Σ m_p z_p is A cos(θ2 + φ) + const in θ2 with A ≤ g Σ m_p(|a2| + |x̄| + |z̄| + d3), linear in d3
        # and free of θ1: truncation ≤ h²A/6; rounding of two V's (≤ 16ε·A' each, A' adds |ȳ| and |d2|) / 2h.
        lever = np.abs(links[:, 1]) + np.abs(links[:, 3]) + a2 + q[2] + np.abs(links[:, 2]) + abs(d2)
        amplitude = G * np.sum(links[:, 0] * lever)
        bound = h**2 / 6 * amplitude + 2 * 16 * EPS * amplitude / (2 * h)
        assert np.max(np.abs(gravity_terms(q, a2, d2, links, G) - numeric)) <= bound


def test_joint_accelerations_solve_the_equations_of_motion() -> None:
    rng = np.random.default_rng(16)
    for _ in range(300):
        q, a2, d2, links = random_case(rng)
        qd, tau, actuators = rng.normal(size=3), rng.normal(scale=200.0, size=3), rng.uniform(0.0, 5.0, 3)
        qdd = joint_accelerations(q, qd, tau, a2, d2, links, actuators, G)
        mass = mass_matrix(q, a2, d2, links, actuators)
        rhs = tau - velocity_terms(q, qd, a2, d2, links) - gravity_terms(q, a2, d2, links, G)
        # LDLᵀ of an SPD matrix is backward stable: |D q̈ − b| ≤ c n ε (|D||q̈| + |b|), c n = 16 generously.
        residual = mass @ qdd - rhs
        assert np.all(np.abs(residual) <= 16 * EPS * (np.abs(mass) @ np.abs(qdd) + np.abs(rhs)))


def test_fused_terms_equal_the_separate_functions() -> None:
    rng = np.random.default_rng(20)
    mass, velocity, gravity = np.empty((3, 3)), np.empty(3), np.empty(3)
    for _ in range(50):
        q, a2, d2, links = random_case(rng)
        qd, actuators = rng.normal(size=3), rng.uniform(0.0, 5.0, 3)
        rigid_body_terms_into(q, qd, a2, d2, links, actuators, G, mass, velocity, gravity)
        np.testing.assert_array_equal(mass, mass_matrix(q, a2, d2, links, actuators))  # same bits
        np.testing.assert_array_equal(velocity, velocity_terms(q, qd, a2, d2, links))
        np.testing.assert_array_equal(gravity, gravity_terms(q, a2, d2, links, G))


def _rk4_run(
    q0: np.ndarray,
    qd0: np.ndarray,
    a2: float,
    d2: float,
    links: np.ndarray,
    actuators: np.ndarray,
    g: float,
    step: float,
    duration: float,
) -> tuple[np.ndarray, np.ndarray]:
    tau = np.zeros(3)

    def rate(state: np.ndarray) -> np.ndarray:
        return np.concatenate(
            [state[3:], joint_accelerations(state[:3], state[3:], tau, a2, d2, links, actuators, g)]
        )

    state = np.concatenate([q0, qd0])
    for _ in range(round(duration / step)):
        k1 = rate(state)
        k2 = rate(state + 0.5 * step * k1)
        k3 = rate(state + 0.5 * step * k2)
        k4 = rate(state + step * k3)
        state = state + step / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return state[:3], state[3:]


@pytest.mark.parametrize("g", [0.0, G])
def test_unactuated_arm_conserves_energy_and_waist_momentum(g: float) -> None:
    # τ = 0: E = K + V is conserved and, θ1 being cyclic, so is the waist's momentum (D q̇)_1. RK4 errs by
    # O(step⁴): halving the step must cut both drifts ~16×. A wrong velocity or gravity term gives a drift
    # that does not shrink with the step, so requiring ≥ 8× (order ≥ 3) separates the two cases.
    rng = np.random.default_rng(17)
    q0, a2, d2, links = np.array([0.2, 0.3, 1.0]), 0.15, 0.05, random_links(rng)
    qd0, actuators = np.array([1.0, -0.6, 0.2]), np.array([0.5, 0.8, 2.0])

    def invariants(q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        energy = kinetic_energy(q, qd, a2, d2, links, actuators) + potential_energy(q, a2, d2, links, g)
        return np.array([energy, (mass_matrix(q, a2, d2, links, actuators) @ qd)[0]])

    start = invariants(q0, qd0)
    drifts = []
    for step in (0.02, 0.01):
        q, qd = _rk4_run(q0, qd0, a2, d2, links, actuators, g, step, duration=1.0)
        drifts.append(np.abs(invariants(q, qd) - start))
    assert np.all(drifts[0] > 1e3 * EPS * np.abs(start))  # the coarse run's drift is above rounding …
    assert np.all(drifts[1] <= drifts[0] / 8)  # … and shrinks at the integrator's order


CORRECTIONS = ("actuator_once", "d11_sin_product", "d112_cos_product", "d112_sin_link3", "d3_gravity")


def appendix_terms(
    q: np.ndarray,
    a2: float,
    d2: float,
    links: np.ndarray,
    actuators: np.ndarray,
    g: float,
    corrections: tuple[str, ...] = CORRECTIONS,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The Appendix's D_ij, D_ijk and D_i transcribed as printed, with the listed corrections applied.

    Returns (the matrix that multiplies q̈ in (3.11), D_ijk as a (3, 3, 3) array, D_i).
    """
    ixx1, iyy1 = links[0, 4], links[0, 5]
    m2, x2, y2, z2, ixx2, iyy2, izz2, ixy2, ixz2, iyz2 = links[1]
    m3, x3, y3, z3, ixx3, iyy3, izz3, ixy3, ixz3, iyz3 = links[2]
    s, c, d3 = np.sin(q[1]), np.cos(q[1]), q[2]
    s2t, c2t = np.sin(2 * q[1]), np.cos(2 * q[1])
    ia1, ia2, ia3 = actuators
    d11_sin = (ixz2 + ixz3) if "d11_sin_product" in corrections else (ixx2 + ixx3)
    d11 = (
        ia1 + (ixx2 + ixx3) / 2 + iyy1 + (izz2 + izz3) / 2
        - x2 * a2 * m2 - x3 * a2 * m3 + a2**2 * (m2 + m3) / 2 + z3 * d3 * m3 + d3**2 * m3 / 2
        + d2**2 * (m2 + m3) + 2 * d2 * (y2 * m2 + y3 * m3)
        + (ixx2 + ixx3 - izz2 - izz3) * c2t / 2
        - (a2**2 * m2 + a2**2 * m3 - d3**2 * m3) * c2t / 2
        + (x2 * a2 * m2 + x3 * a2 * m3 + z3 * d3 * m3) * c2t
        - (d11_sin - z2 * a2 * m2 - z3 * a2 * m3 + x3 * d3 * m3 - a2 * d3 * m3) * s2t
    )  # fmt: skip
    d12 = (
        (ixy2 + ixy3 - y2 * a2 * m2 - y3 * a2 * m3) * c
        + (iyz2 + iyz3 + y3 * d3 * m3) * s
        + (x2 * d2 * m2 - a2 * d2 * m2 + x3 * d2 * m3 - a2 * d2 * m3) * c
        + (z2 * d2 * m2 + z3 * d2 * m3 + d2 * d3 * m3) * s
    )
    d13 = -(y3 + d2) * m3 * c
    d22 = ia2 + iyy2 + iyy3 + a2**2 * m2 + a2**2 * m3 + d3**2 * m3 - 2 * x2 * a2 * m2 - 2 * x3 * a2 * m3
    d22 += 2 * z3 * d3 * m3
    d23 = (a2 - x3) * m3
    d33 = ia3 + m3
    inertia = np.array([[d11, d12, d13], [d12, d22, d23], [d13, d23, d33]])
    if "actuator_once" not in corrections:  # (3.11) adds I_a θ̈_i to D_ii θ̈_i that already holds I_ai
        inertia += np.diag(actuators)
    cos_bracket = (ixz2 + ixz3) if "d112_cos_product" in corrections else (ixx2 + ixx1)
    sin_bracket = (ixx2 + ixx3) if "d112_sin_link3" in corrections else (ixx2 + ixx1)
    d112 = (
        -(cos_bracket - z2 * a2 * m2 - z3 * a2 * m3 + x3 * d3 * m3 - a2 * d3 * m3) * c2t
        - (sin_bracket - izz2 - izz3 - a2**2 * m2 - a2**2 * m3 + d3**2 * m3) * s2t / 2
        - (x2 * a2 * m2 + x3 * a2 * m3 + z3 * d3 * m3) * s2t
    )
    d113 = m3 * ((d3 + z3) * c + (a2 - x3) * s) * c
    d122 = (
        (iyz2 + iyz3 + y3 * d3 * m3) * c
        - (ixy2 + ixy3 - y2 * a2 * m2 - y3 * a2 * m3) * s
        + d2 * (z2 * m2 + z3 * m3 + d3 * m3) * c
        - d2 * (x2 * m2 - a2 * m2 + x3 * m3 - a2 * m3) * s
    )
    d123 = (y3 + d2) * m3 * s
    tensor = np.zeros((3, 3, 3))
    tensor[0, 0, 1] = tensor[0, 1, 0] = d112
    tensor[0, 0, 2] = tensor[0, 2, 0] = d113
    tensor[0, 1, 1] = d122
    tensor[0, 1, 2] = tensor[0, 2, 1] = d123
    tensor[1, 0, 0] = -d112  # D_211 is printed as D_112 with every sign flipped
    tensor[1, 1, 2] = tensor[1, 2, 1] = m3 * (d3 + z3)
    tensor[2, 0, 0] = -d113
    tensor[2, 1, 1] = -m3 * (d3 + z3)
    gravity = np.array(
        [
            0.0,
            -g * m2 * (z2 * c - x2 * s + a2 * s) - g * m3 * (z3 * c + d3 * c - x3 * s + a2 * s),
            -g * m3 * s if "d3_gravity" in corrections else 0.0,  # D_3 is not printed
        ]
    )
    return inertia, tensor, gravity


def reference_and_bounds(
    q: np.ndarray, a2: float, d2: float, links: np.ndarray, actuators: np.ndarray
) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
    """(3.12)'s D + diag(I_a), D_ijk and D_i, each with the rounding bound used in the tests above."""
    return (
        (
            mass_matrix_reference(q, a2, d2, links, actuators),
            rounding_bound_mass(q, a2, d2, links) + 4 * EPS * 5,
        ),
        (
            christoffel_tensor(q, a2, d2, links, velocity_terms_reference),
            rounding_bound_velocity(q, a2, d2, links),
        ),
        (gravity_terms_reference(q, a2, d2, links, G), rounding_bound_gravity(q, a2, d2, links)),
    )


def test_corrected_appendix_equals_the_pseudo_inertia_definition() -> None:
    rng = np.random.default_rng(18)
    for _ in range(30):
        q, a2, d2, links = random_case(rng)
        actuators = rng.uniform(0.0, 5.0, 3)  # ≤ 5, as reference_and_bounds assumes
        printed = appendix_terms(q, a2, d2, links, actuators, G)
        for value, (reference, bound) in zip(
            printed, reference_and_bounds(q, a2, d2, links, actuators), strict=True
        ):
            assert np.all(np.abs(value - reference) <= bound)


@pytest.mark.parametrize("omitted", CORRECTIONS)
def test_appendix_as_printed_disagrees_exactly_where_corrected(omitted: str) -> None:
    # Leaving out any one correction listed in hydro.plant.dynamics breaks the agreement with (3.12) —
    # in the term it concerns and nowhere else.
    affected = {
        "actuator_once": "inertia",
        "d11_sin_product": "inertia",
        "d112_cos_product": "tensor",
        "d112_sin_link3": "tensor",
        "d3_gravity": "gravity",
    }[omitted]
    corrections = tuple(name for name in CORRECTIONS if name != omitted)
    rng = np.random.default_rng(19)
    worst = dict.fromkeys(("inertia", "tensor", "gravity"), 0.0)
    for _ in range(10):
        q, a2, d2, links = random_case(rng)
        actuators = rng.uniform(0.5, 5.0, 3)  # ≤ 5, as reference_and_bounds assumes
        printed = appendix_terms(q, a2, d2, links, actuators, G, corrections)
        for name, value, (reference, bound) in zip(
            worst, printed, reference_and_bounds(q, a2, d2, links, actuators), strict=True
        ):
            worst[name] = max(
                worst[name], float(np.max(np.abs(value - reference) / (bound + np.finfo(float).tiny)))
            )
    assert worst[affected] > 1e6  # far outside rounding
    assert all(ratio <= 1.0 for name, ratio in worst.items() if name != affected)
