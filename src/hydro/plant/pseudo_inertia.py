"""Reference rigid-body dynamics straight from Paul's pseudo-inertia formulation, (3.12)/(3.13).

Plain numpy, not fast: these functions build the DH transforms of table 3.1 (with the Appendix's link-2
offset d2 as the DH ``d`` of link 2), differentiate them with Paul's (1981) derivative operators
(``∂A_i/∂q_i = Q_i A_i``) and take the traces of (3.12) literally. They exist to verify the closed form
of :mod:`hydro.plant.dynamics` and to give the energies used by the tests.

Link inertial parameters, ``links`` of shape (3, 10), row p−1 for link p::

    [m, x̄, ȳ, z̄, Ixx, Iyy, Izz, Ixy, Ixz, Iyz]

in kg, m and kg·m², all in link p's own DH frame: (x̄, ȳ, z̄) is the centre of gravity; Ixx = ∫(y² + z²) dm
etc. are moments of inertia about the axes through the link-frame ORIGIN, and Ixy = ∫x y dm etc. are
Paul's products of inertia (no minus sign; the inertia tensor about the origin is
``[[Ixx, −Ixy, −Ixz], [−Ixy, Iyy, −Iyz], [−Ixz, −Iyz, Izz]]``). Joint 3's actuator "inertia" is a mass (kg).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "LINK_FIELDS",
    "check_link_parameters",
    "gravity_terms_reference",
    "kinetic_energy",
    "link_transforms",
    "mass_matrix_reference",
    "potential_energy",
    "pseudo_inertia_matrix",
    "velocity_terms_reference",
]

FloatArray = NDArray[np.float64]

#: Column names of a row of ``links`` (see the module docstring for frames and sign conventions).
LINK_FIELDS: tuple[str, ...] = ("m", "x_bar", "y_bar", "z_bar", "Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz")

_Q_REVOLUTE = np.zeros((4, 4))
_Q_REVOLUTE[0, 1], _Q_REVOLUTE[1, 0] = -1.0, 1.0
_Q_PRISMATIC = np.zeros((4, 4))
_Q_PRISMATIC[2, 3] = 1.0
#: Paul's derivative operators of joints 1 (revolute), 2 (revolute), 3 (prismatic).
_Q = (_Q_REVOLUTE, _Q_REVOLUTE, _Q_PRISMATIC)


def _dh(theta: float, d: float, a: float, alpha: float) -> FloatArray:
    """Paul's A matrix Rot_z(θ) Trans_z(d) Trans_x(a) Rot_x(α)."""
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def link_transforms(q: FloatArray, a2: float, d2: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The A_i of (3.1) from DH table 3.1 (θ_n, d_n, a_n, α_n), with d_2 = ``d2`` instead of 0."""
    return (
        _dh(q[0], 0.0, 0.0, -np.pi / 2),
        _dh(q[1] + np.pi / 2, d2, -a2, np.pi / 2),
        _dh(0.0, q[2], 0.0, 0.0),
    )


def _transform_derivative(a_matrices: tuple[FloatArray, ...], p: int, joints: tuple[int, ...]) -> FloatArray:
    """∂^n T_p / ∂q_j… for the 0-based joint indices ``joints``: the product of Q_i^{n_i} A_i, i = 1…p."""
    result = np.eye(4)
    for i in range(p):
        for _ in range(joints.count(i)):
            result = result @ _Q[i]
        result = result @ a_matrices[i]
    return result if all(j < p for j in joints) else np.zeros((4, 4))


def pseudo_inertia_matrix(link: FloatArray) -> FloatArray:
    """Pseudo-inertia matrix J_p of one link, (3.13), from a row of ``links``."""
    m, xb, yb, zb, ixx, iyy, izz, ixy, ixz, iyz = (float(v) for v in link)
    return np.array(
        [
            [(-ixx + iyy + izz) / 2, ixy, ixz, m * xb],
            [ixy, (ixx - iyy + izz) / 2, iyz, m * yb],
            [ixz, iyz, (ixx + iyy - izz) / 2, m * zb],
            [m * xb, m * yb, m * zb, m],
        ]
    )


def check_link_parameters(links: FloatArray) -> None:
    """Refuse link parameters no rigid body can have; for validating a parameter file.

    A body's inertial parameters are physically consistent exactly when its pseudo-inertia matrix (3.13),
    ``∫[r; 1][r; 1]ᵀ dm``, is positive semidefinite (Wensing, Kim & Slotine, 2017); this asks for positive
    definite (a body with volume), which also makes the mass matrix positive definite.

    Raises:
        ValueError: Naming the link and the rule: shape (3, 10), finite values, ``m > 0``, J_p positive
            definite.
    """
    links = np.asarray(links, dtype=float)
    if links.shape != (3, len(LINK_FIELDS)):
        raise ValueError(
            f"links must have shape (3, {len(LINK_FIELDS)}) (rows {LINK_FIELDS}), got {links.shape}"
        )
    for p in range(1, 4):
        row = links[p - 1]
        if not np.all(np.isfinite(row)):
            raise ValueError(f"link {p}: inertial parameters must be finite, got {row.tolist()}")
        if row[0] <= 0.0:
            raise ValueError(f"link {p}: m must be > 0, got {row[0]}")
        smallest = float(np.linalg.eigvalsh(pseudo_inertia_matrix(row))[0])
        if smallest <= 0.0:
            raise ValueError(
                f"link {p}: the pseudo-inertia matrix (3.13) must be positive definite (inertias about the "
                f"link-frame origin consistent with m and the centre of gravity), smallest eigenvalue "
                f"{smallest:.3g}"
            )


def mass_matrix_reference(
    q: FloatArray, a2: float, d2: float, links: FloatArray, actuator_inertia: FloatArray
) -> FloatArray:
    """D_ij of (3.12), ``Σ_{p ≥ max(i,j)} Tr(∂T_p/∂q_j J_p ∂T_pᵀ/∂q_i)``, plus ``diag(I_a)`` of (3.11)."""
    a_matrices = link_transforms(q, a2, d2)
    mass = np.diag(np.asarray(actuator_inertia, dtype=float)).copy()
    for p in range(1, 4):
        pseudo = pseudo_inertia_matrix(links[p - 1])
        u = [_transform_derivative(a_matrices, p, (j,)) for j in range(3)]
        for i in range(3):
            for j in range(3):
                mass[i, j] += np.trace(u[j] @ pseudo @ u[i].T)
    return mass


def velocity_terms_reference(
    q: FloatArray, qd: FloatArray, a2: float, d2: float, links: FloatArray
) -> FloatArray:
    """``Σ_jk D_ijk q̇_j q̇_k``, (3.12): ``D_ijk = Σ_{p ≥ max(i,j,k)} Tr(∂²T_p/∂q_j∂q_k J_p ∂T_pᵀ/∂q_i)``."""
    a_matrices = link_transforms(q, a2, d2)
    terms = np.zeros(3)
    for p in range(1, 4):
        pseudo = pseudo_inertia_matrix(links[p - 1])
        for i in range(3):
            u_i = _transform_derivative(a_matrices, p, (i,))
            for j in range(3):
                for k in range(3):
                    u_jk = _transform_derivative(a_matrices, p, (j, k))
                    terms[i] += np.trace(u_jk @ pseudo @ u_i.T) * qd[j] * qd[k]
    return terms


def gravity_terms_reference(q: FloatArray, a2: float, d2: float, links: FloatArray, g: float) -> FloatArray:
    """D_i of (3.12), ``−Σ_{p ≥ i} m_p gᵀ ∂T_p/∂q_i r̄_p`` with g = [0, 0, −g, 0] and r̄_p = [x̄, ȳ, z̄, 1]."""
    a_matrices = link_transforms(q, a2, d2)
    gravity = np.array([0.0, 0.0, -g, 0.0])
    terms = np.zeros(3)
    for p in range(1, 4):
        m, xb, yb, zb = links[p - 1, :4]
        centre = np.array([xb, yb, zb, 1.0])
        for i in range(3):
            terms[i] -= m * gravity @ _transform_derivative(a_matrices, p, (i,)) @ centre
    return terms


def kinetic_energy(
    q: FloatArray, qd: FloatArray, a2: float, d2: float, links: FloatArray, actuator_inertia: FloatArray
) -> float:
    """Kinetic energy (J): ``½ Σ_p Tr(Ṫ_p J_p Ṫ_pᵀ) + ½ Σ_i I_ai q̇_i²`` (the Lagrangian of (3.11))."""
    a_matrices = link_transforms(q, a2, d2)
    energy = 0.5 * float(np.sum(np.asarray(actuator_inertia) * np.asarray(qd) ** 2))
    for p in range(1, 4):
        t_dot = sum(_transform_derivative(a_matrices, p, (j,)) * qd[j] for j in range(3))
        energy += 0.5 * float(np.trace(t_dot @ pseudo_inertia_matrix(links[p - 1]) @ np.transpose(t_dot)))
    return energy


def potential_energy(q: FloatArray, a2: float, d2: float, links: FloatArray, g: float) -> float:
    """Gravitational potential energy (J), ``−Σ_p m_p gᵀ T_p r̄_p``, zero at the base-frame origin's height."""
    a_matrices = link_transforms(q, a2, d2)
    gravity = np.array([0.0, 0.0, -g, 0.0])
    energy = 0.0
    transform = np.eye(4)
    for p in range(1, 4):
        transform = transform @ a_matrices[p - 1]
        m, xb, yb, zb = links[p - 1, :4]
        energy -= float(m * gravity @ transform @ np.array([xb, yb, zb, 1.0]))
    return energy
