"""Rigid-body dynamics of the Unimate MK-II 2000, (3.11)–(3.13) and the thesis's Appendix.

(3.11), with the end-point force already folded into ``tau`` by the caller (``tau = τ − Jᵀ F``)::

    Σ_j (D_ij + I_ai δ_ij) q̈_j + Σ_jk D_ijk q̇_j q̇_k + D_i = tau_i

Inputs: ``q = [θ1, θ2, d3]``, ``a2`` (shoulder offset, m), ``d2`` (the Appendix's link-2 offset along the
DH z_1 axis, i.e. sideways from the arm's vertical plane, m; DH table 3.1 says 0), ``links`` of shape
(3, 10) with rows ``[m, x̄, ȳ, z̄, Ixx, Iyy, Izz, Ixy, Ixz, Iyz]`` (:data:`LINK_FIELDS`; centre of gravity in
the link's own DH frame, inertias about the link-frame ORIGIN, Paul's products Ixy = ∫xy dm, as (3.13) uses
them), ``actuator_inertia`` [kg·m², kg·m², kg] and the scalar gravitational acceleration ``g`` (gravity
along −z0).

The closed form below is the Appendix's, rewritten around the moments of links 2 and 3 about the
shoulder centre (where the waist and shoulder axes meet) and corrected where its transcription disagrees
with a numerical evaluation of (3.12) (:mod:`hydro.plant.pseudo_inertia`, tested to rounding):

1. (3.12) in the Appendix: ``D_ijk = Σ Tr(∂³T_p/∂θ_j∂θ_k …)`` → ``∂²T_p/∂θ_j∂θ_k`` (as in ch. 3.2).
2. (3.12): ``ᵖr̄_p = [x̄_p ȳ_p z̄_p 0]ᵀ`` → ``[x̄_p ȳ_p z̄_p 1]ᵀ``; with 0 the derivative of the link's
   translation (the a2 and d3 terms of D_2 the Appendix itself lists) would vanish.
3. D_11, D_22, D_33 contain ``I_a1``, ``I_a2``, ``I_a3``, which (3.11) adds again as ``I_ai θ̈_i``:
   here D_ij is rigid-body only and :func:`mass_matrix` returns ``D + diag(I_a)``, counting them once.
4. D_11, coefficient of ``sin(2θ2)``: ``−[I_xx2 + I_xx3 − z̄2 a2 m2 − z̄3 a2 m3 + x̄3 d3 m3 − a2 d3 m3]``
   → ``−[I_xz2 + I_xz3 − …]`` (a product of inertia; the moment of inertia there is a garbled subscript).
5. D_112 = D_121 and D_211, the ``cos(2θ2)`` bracket: ``I_x̄x̄2 + I_x̄x̄1`` → ``I_xz2 + I_xz3``.
6. D_112 = D_121 and D_211, the ``sin(2θ2)/2`` bracket: ``I_x̄x̄2 + I_x̄x̄1`` → ``I_xx2 + I_xx3`` (link 3, not
   link 1). The bars on the Appendix's I's in the D_ijk denote the same origin-frame inertias as in D_ij:
   with them D_112 = ½ ∂D_11/∂θ2 and D_211 = −½ ∂D_11/∂θ2 hold exactly, as they must.
7. D_3 is missing at the end of the transcription: ``D_3 = −g m3 sin θ2``.
8. The sentence before the D_ijk list, "Terms D_ij represent the centripetal forces at joint i due to
   velocity at joint j", means D_ijj (wording only).

Everything else agrees term by term, including all the d2 terms (d2 enters only as ȳ_p + d2). The velocity
terms are the Christoffel symbols of the first kind of the mass matrix, ``D_ijk = ½(∂D_ij/∂q_k + ∂D_ik/∂q_j
− ∂D_jk/∂q_i)`` (Paul's D_ijk are symmetric in j, k, so the two coincide), computed here from the
analytic partial derivatives of D_ij; the nonzero ones are D_112, D_113, D_122, D_123, D_211, D_223,
D_311, D_322, all equal to the Appendix's after corrections 5 and 6.

Per-step functions are numba-compiled; :func:`joint_accelerations_into` allocates nothing and solves the
3×3 system by an LDLᵀ factorisation written out by hand. The numpy references of (3.12)/(3.13)
(``*_reference``, :func:`kinetic_energy`, :func:`potential_energy`) and the parameter check
:func:`check_link_parameters` are re-exported from
:mod:`hydro.plant.pseudo_inertia`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from hydro.plant.kinematics import njit_cached
from hydro.plant.pseudo_inertia import (
    LINK_FIELDS,
    check_link_parameters,
    gravity_terms_reference,
    kinetic_energy,
    mass_matrix_reference,
    potential_energy,
    pseudo_inertia_matrix,
    velocity_terms_reference,
)

__all__ = [
    "LINK_FIELDS",
    "check_link_parameters",
    "gravity_terms",
    "gravity_terms_into",
    "gravity_terms_reference",
    "joint_accelerations",
    "joint_accelerations_into",
    "kinetic_energy",
    "mass_matrix",
    "mass_matrix_into",
    "mass_matrix_reference",
    "potential_energy",
    "pseudo_inertia_matrix",
    "rigid_body_terms_into",
    "rigid_body_terms_sc_into",
    "velocity_terms",
    "velocity_terms_into",
    "velocity_terms_reference",
]

FloatArray = NDArray[np.float64]

Terms = tuple[float, float, float, float, float, float, float, float, float, float, float, float]


@njit_cached
def _rigid_body_terms(
    q: FloatArray, qd: FloatArray, a2: float, d2: float, links: FloatArray, g: float
) -> Terms:
    """All of (3.11)'s rigid-body terms in one pass, as scalars (no allocation).

    Returns ``(D11, D12, D13, D22, D23, D33, h1, h2, h3, D1, D2, D3)`` with ``h_i = Σ_jk D_ijk q̇_j q̇_k``.
    """
    return _rigid_body_terms_sc(np.sin(q[1]), np.cos(q[1]), q, qd, a2, d2, links, g)


@njit_cached
def _rigid_body_terms_sc(
    s2: float, c2: float, q: FloatArray, qd: FloatArray, a2: float, d2: float, links: FloatArray, g: float
) -> Terms:
    """:func:`_rigid_body_terms` given ``s2, c2 = sin θ2, cos θ2`` (an integrator that has them already)."""
    d3 = q[2]
    # Second moments S = ∫u uᵀ dm and first moments H = ∫u dm of links 2 and 3 about the shoulder centre,
    # in the frame-2 axes: a point at r in link p's frame is at u = r + (−a2, d2, δ_p), δ_2 = 0, δ_3 = d3.
    sxx = syy = szz = sxy = sxz = syz = 0.0
    hx = hz = 0.0
    hx3 = hy3 = hz3 = 0.0
    for row in range(1, 3):
        m, xb, yb, zb = links[row, 0], links[row, 1], links[row, 2], links[row, 3]
        ixx, iyy, izz = links[row, 4], links[row, 5], links[row, 6]
        delta = d3 if row == 2 else 0.0
        mx, my, mz = m * xb, m * yb, m * zb
        ux, uy, uz = mx - a2 * m, my + d2 * m, mz + delta * m
        sxx += 0.5 * (-ixx + iyy + izz) - 2.0 * a2 * mx + a2 * a2 * m
        syy += 0.5 * (ixx - iyy + izz) + 2.0 * d2 * my + d2 * d2 * m
        szz += 0.5 * (ixx + iyy - izz) + 2.0 * delta * mz + delta * delta * m
        sxy += links[row, 7] + d2 * mx - a2 * uy
        sxz += links[row, 8] + delta * mx - a2 * uz
        syz += links[row, 9] + delta * my + d2 * uz
        hx += ux
        hz += uz
        if row == 2:
            hx3, hy3, hz3 = ux, uy, uz
    s2c2 = s2 * c2
    cos2 = c2 * c2 - s2 * s2
    # D_ij (Appendix, corrections 3 and 4): waist about z0 = frame-2 direction (−cos θ2, 0, −sin θ2).
    d11 = links[0, 5] + syy + s2 * s2 * sxx + c2 * c2 * szz - 2.0 * s2c2 * sxz
    d12 = c2 * sxy + s2 * syz
    d13 = -c2 * hy3
    d22 = sxx + szz
    d23 = -hx3
    d33 = links[2, 0]
    # Nonzero partial derivatives of D_ij (D depends on θ2 and d3 only).
    d11_2 = 2.0 * s2c2 * (sxx - szz) - 2.0 * cos2 * sxz
    d11_3 = 2.0 * c2 * (c2 * hz3 - s2 * hx3)
    d12_2 = c2 * syz - s2 * sxy
    d12_3 = s2 * hy3  # = ∂D13/∂θ2
    d22_3 = 2.0 * hz3
    # Christoffel symbols (Appendix D_ijk, corrections 5 and 6); j ≠ k terms appear twice in the sum.
    qd1, qd2, qd3 = qd[0], qd[1], qd[2]
    h1 = d11_2 * qd1 * qd2 + d11_3 * qd1 * qd3 + d12_2 * qd2 * qd2 + 2.0 * d12_3 * qd2 * qd3
    h2 = -0.5 * d11_2 * qd1 * qd1 + d22_3 * qd2 * qd3
    h3 = -0.5 * d11_3 * qd1 * qd1 - 0.5 * d22_3 * qd2 * qd2
    # D_i = ∂V/∂q_i with V = g Σ m_p z_p = −g (cos θ2 Σ H_x + sin θ2 Σ H_z) + const (correction 7).
    grav2 = g * (s2 * hx - c2 * hz)
    grav3 = -g * links[2, 0] * s2
    return d11, d12, d13, d22, d23, d33, h1, h2, h3, 0.0, grav2, grav3


@njit_cached
def mass_matrix_into(
    q: FloatArray, a2: float, d2: float, links: FloatArray, actuator_inertia: FloatArray, out: FloatArray
) -> None:
    """:func:`mass_matrix` written into ``out`` (shape (3, 3))."""
    d11, d12, d13, d22, d23, d33 = _rigid_body_terms(q, q, a2, d2, links, 0.0)[:6]
    out[0, 0] = d11 + actuator_inertia[0]
    out[1, 1] = d22 + actuator_inertia[1]
    out[2, 2] = d33 + actuator_inertia[2]
    out[0, 1] = out[1, 0] = d12
    out[0, 2] = out[2, 0] = d13
    out[1, 2] = out[2, 1] = d23


@njit_cached
def mass_matrix(
    q: FloatArray, a2: float, d2: float, links: FloatArray, actuator_inertia: FloatArray
) -> FloatArray:
    """Joint-space inertia matrix ``D_ij + diag(I_a)`` of (3.11), D_ij from the (corrected) Appendix.

    Args:
        q (ndarray, shape (3,)): Joint positions ``[θ1, θ2, d3]``.
        a2 (float): Shoulder offset (m).
        d2 (float): Link-2 offset (m).
        links (ndarray, shape (3, 10)): Link inertial parameters, rows as :data:`LINK_FIELDS`.
        actuator_inertia (ndarray, shape (3,)): I_a of (3.11): kg·m² for joints 1 and 2, kg for joint 3.

    Returns:
        ndarray, shape (3, 3): Symmetric, positive definite for physical link inertias (pseudo-inertias
        J_p positive definite).
    """
    out = np.empty((3, 3))
    mass_matrix_into(q, a2, d2, links, actuator_inertia, out)
    return out


@njit_cached
def velocity_terms_into(
    q: FloatArray, qd: FloatArray, a2: float, d2: float, links: FloatArray, out: FloatArray
) -> None:
    """:func:`velocity_terms` written into ``out`` (shape (3,))."""
    terms = _rigid_body_terms(q, qd, a2, d2, links, 0.0)
    out[0], out[1], out[2] = terms[6], terms[7], terms[8]


@njit_cached
def velocity_terms(q: FloatArray, qd: FloatArray, a2: float, d2: float, links: FloatArray) -> FloatArray:
    """Centripetal and Coriolis terms ``Σ_jk D_ijk q̇_j q̇_k`` of (3.11) (N·m, N·m, N).

    Args:
        q (ndarray, shape (3,)): Joint positions (rad, rad, m).
        qd (ndarray, shape (3,)): Joint velocities (rad/s, rad/s, m/s).
        a2 (float): Shoulder offset (m).
        d2 (float): Link-2 offset (m).
        links (ndarray, shape (3, 10)): Link inertial parameters, rows as :data:`LINK_FIELDS`.

    Returns:
        ndarray, shape (3,): Equal to ``C(q, q̇) q̇`` with the Christoffel symbols of the mass matrix, so
        that ``q̇ᵀ(Ḋ − 2C)q̇ = 0`` and the free, gravity-less arm conserves kinetic energy.
    """
    out = np.empty(3)
    velocity_terms_into(q, qd, a2, d2, links, out)
    return out


@njit_cached
def gravity_terms_into(
    q: FloatArray, a2: float, d2: float, links: FloatArray, g: float, out: FloatArray
) -> None:
    """:func:`gravity_terms` written into ``out`` (shape (3,))."""
    terms = _rigid_body_terms(q, q, a2, d2, links, g)
    out[0], out[1], out[2] = terms[9], terms[10], terms[11]


@njit_cached
def gravity_terms(q: FloatArray, a2: float, d2: float, links: FloatArray, g: float) -> FloatArray:
    """Gravity loading D_i of (3.11)/(3.12) (N·m, N·m, N): the gradient of the potential energy.

    Args:
        q (ndarray, shape (3,)): Joint positions.
        a2 (float): Shoulder offset (m).
        d2 (float): Link-2 offset (m).
        links (ndarray, shape (3, 10)): Link inertial parameters, rows as :data:`LINK_FIELDS`.
        g (float): Gravitational acceleration (m/s², e.g. 9.81), acting along −z0.

    Returns:
        ndarray, shape (3,): ``[0, −g Σ_p m_p (…), −g m3 sin θ2]``: the joint effort that holds the arm
        still against gravity.
    """
    out = np.empty(3)
    gravity_terms_into(q, a2, d2, links, g, out)
    return out


@njit_cached
def rigid_body_terms_into(
    q: FloatArray,
    qd: FloatArray,
    a2: float,
    d2: float,
    links: FloatArray,
    actuator_inertia: FloatArray,
    g: float,
    mass_out: FloatArray,
    velocity_out: FloatArray,
    gravity_out: FloatArray,
) -> None:
    """:func:`mass_matrix`, :func:`velocity_terms` and :func:`gravity_terms` in one pass, into arrays.

    For an integrator that solves (3.11) itself (e.g. together with stick-slip friction): one evaluation
    of the shared sines and link moments instead of three.
    """
    s2, c2 = np.sin(q[1]), np.cos(q[1])
    rigid_body_terms_sc_into(
        s2,
        c2,
        q,
        qd,
        a2,
        d2,
        links,
        actuator_inertia,
        g,
        mass_out,
        velocity_out,
        gravity_out,
    )


@njit_cached
def rigid_body_terms_sc_into(
    s2: float,
    c2: float,
    q: FloatArray,
    qd: FloatArray,
    a2: float,
    d2: float,
    links: FloatArray,
    actuator_inertia: FloatArray,
    g: float,
    mass_out: FloatArray,
    velocity_out: FloatArray,
    gravity_out: FloatArray,
) -> None:
    """Compute :func:`rigid_body_terms_into` given ``s2, c2 = sin θ2, cos θ2``.

    The sine and cosine are computed once per step by the integrator for the kinematics too: the same
    floats, one sine and cosine fewer.
    """
    terms = _rigid_body_terms_sc(s2, c2, q, qd, a2, d2, links, g)
    d11, d12, d13, d22, d23, d33, h1, h2, h3, g1, g2, g3 = terms
    mass_out[0, 0] = d11 + actuator_inertia[0]
    mass_out[1, 1] = d22 + actuator_inertia[1]
    mass_out[2, 2] = d33 + actuator_inertia[2]
    mass_out[0, 1] = mass_out[1, 0] = d12
    mass_out[0, 2] = mass_out[2, 0] = d13
    mass_out[1, 2] = mass_out[2, 1] = d23
    velocity_out[0], velocity_out[1], velocity_out[2] = h1, h2, h3
    gravity_out[0], gravity_out[1], gravity_out[2] = g1, g2, g3


@njit_cached
def joint_accelerations_into(
    q: FloatArray,
    qd: FloatArray,
    tau: FloatArray,
    a2: float,
    d2: float,
    links: FloatArray,
    actuator_inertia: FloatArray,
    g: float,
    out: FloatArray,
) -> None:
    """:func:`joint_accelerations` written into ``out`` (shape (3,)); allocation-free, for integrators."""
    d11, d12, d13, d22, d23, d33, h1, h2, h3, g1, g2, g3 = _rigid_body_terms(q, qd, a2, d2, links, g)
    d11 += actuator_inertia[0]
    d22 += actuator_inertia[1]
    d33 += actuator_inertia[2]
    b1 = tau[0] - h1 - g1
    b2 = tau[1] - h2 - g2
    b3 = tau[2] - h3 - g3
    # LDLᵀ of the symmetric positive definite D: no square roots, three divisions.
    l21 = d12 / d11
    l31 = d13 / d11
    p2 = d22 - l21 * d12
    l32 = (d23 - l31 * d12) / p2
    p3 = d33 - l31 * d13 - l32 * (d23 - l31 * d12)
    y2 = b2 - l21 * b1
    y3 = b3 - l31 * b1 - l32 * y2
    x3 = y3 / p3
    x2 = y2 / p2 - l32 * x3
    x1 = b1 / d11 - l21 * x2 - l31 * x3
    out[0], out[1], out[2] = x1, x2, x3


@njit_cached
def joint_accelerations(
    q: FloatArray,
    qd: FloatArray,
    tau: FloatArray,
    a2: float,
    d2: float,
    links: FloatArray,
    actuator_inertia: FloatArray,
    g: float,
) -> FloatArray:
    """Joint accelerations q̈ solving (3.11) for given joint efforts.

    Args:
        q (ndarray, shape (3,)): Joint positions.
        qd (ndarray, shape (3,)): Joint velocities.
        tau (ndarray, shape (3,)): Net joint efforts (N·m, N·m, N) with the end-point force already folded
            in: ``τ − Jᵀ F``.
        a2 (float): Shoulder offset (m).
        d2 (float): Link-2 offset (m).
        links (ndarray, shape (3, 10)): Link inertial parameters, rows as :data:`LINK_FIELDS`.
        actuator_inertia (ndarray, shape (3,)): I_a of (3.11).
        g (float): Gravitational acceleration (m/s²) along −z0.

    Returns:
        ndarray, shape (3,): ``(D + diag(I_a))⁻¹ (tau − Σ D_ijk q̇_j q̇_k − D_i)`` (rad/s², rad/s², m/s²).
    """
    out = np.empty(3)
    joint_accelerations_into(q, qd, tau, a2, d2, links, actuator_inertia, g, out)
    return out
