"""Direct adaptive force control (Seraji & Colbaugh 1997; thesis 5.5, final law 5.61).

    x_r = g + k_p·e − k_v·ẋ
    g   = g(0)   + α1 ∫q dt  + α2·q
    k_p = k_p(0) + β1 ∫q·e dt + β2·q·e
    k_v = k_v(0) − λ1 ∫q·ẋ dt − λ2·q·ẋ
    q   = ω_p·e − ω_v·ẋ,          e = f_r − f

The thesis derives (5.58) with the force-error rate ė and then, to avoid differentiating a noisy force
signal, substitutes ė = −k_e·ẋ (5.60, valid for a constant f_r on a spring). Units of the gains: read with
ẋ in m/s, the thesis's ω_v = 1e-7, k_v(0) = 5.5e-5, λ1 = 2e-6 and λ2 = 1.2e-8 cannot reach the law — k_v·ẋ
is 16 µm at the saturated 0.3 m/s and ω_v·ẋ is 2e-6 of ω_p·e, so changing any of them changes nothing
(measured: the same 139.1 N overshoot for every value of each), against the thesis's Figs 5.36/5.37 and
5.42/5.43 ("affects the damping ratio"). They have the size of (5.58)'s ω_d, k_d(0), γ1, γ2 acting on the
force rate ė [N/s]: the law here uses the velocity signal of (5.60) in force units,

    v = k_ė·ẋ  (= −ė for a constant f_r on a plate of stiffness k_ė),

in every place (5.61) has ẋ, with k_ė = ``rate_stiffness``: the stiffness the thesis's gains were tuned on
(the 70 000 N/m benchmark, 5.5.2). It is a constant of the controller, not an estimate: the thesis keeps
the same gains on the 7 000 and 140 000 N/m plates, so the k_e absorbed into them (λ = γ·k_e, ω_v = ω_d·k_e)
stays the benchmark's. Only the measured force and the measured velocity along the force axis are used.

Discretisation: the integrals are rectangular sums that include the current sample, I_k = I_{k−1} + q_k·T
(as the thesis's own discrete form 5.69 does for the integral scheme).

Before contact: (5.40)–(5.42), from which the law is derived, and (5.60) hold only on the plate. With
``contact_only`` the law reads e and v as zero while f ≤ ``contact_force`` (off the plate, or back off
it after a bounce): nothing adapts and x_r = g, where the adaptation left it; the impedance filter's own
f_r term carries the tool to the plate. Without it, (5.61) runs on e = f_r from the first tick (the other
readings and their measured figures: docs/assumptions.md, "Direct adaptive (5.61)").

g(0): the thesis lists g(0) = 0 but its sensitivity figures call the nominal start 0.13 m (= the
touching position) and vary it as 0.13 ± 0.07. Read here as an offset from the end-effector position at
reset: g(0) = x(0) + ``g_0``, so x_r(0) = x(0) when starting at rest with k_p(0)·e(0) = 0.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numba import njit

from hydro.base import checks
from hydro.modifiers.base import DIRECT_ADAPTIVE, OWN, Modifier

#: Kernel layout: parameters [ω_p, ω_v, α1, α2, k_p(0), β1, β2, k_v(0), λ1, λ2, T, k_ė, contact_only (1/0),
#: contact force];
#: state [.., g(0), ∫q, ∫q·v, ∫q·v, g, k_p, k_v] with v = k_ė·ẋ (the module docstring).
P_OMEGA_P, P_OMEGA_V, P_ALPHA_1, P_ALPHA_2, P_K_P_0, P_BETA_1, P_BETA_2 = range(7)
P_K_V_0, P_LAMBDA_1, P_LAMBDA_2, P_PERIOD, P_RATE_STIFFNESS, P_CONTACT_ONLY, P_CONTACT_FORCE = range(7, 14)
S_G_START, S_INT_Q, S_INT_QE, S_INT_QX, S_G, S_K_P, S_K_V = range(OWN, OWN + 7)


@njit(cache=True, inline="always")
def direct_adaptive_step(
    p: np.ndarray, s: np.ndarray, f_r: float, f: float, xdot: float
) -> tuple[float, float]:
    """(5.61) with rectangular sums that include the current sample (the module docstring)."""
    period = p[P_PERIOD]
    if p[P_CONTACT_ONLY] != 0.0 and f <= p[P_CONTACT_FORCE]:
        e = 0.0  # off the plate: the contact model the law is derived on does not hold (module docstring)
        v = 0.0
    else:
        e = f_r - f
        v = p[P_RATE_STIFFNESS] * xdot  # −ė of (5.60) on the plate the gains were tuned on [N/s]
    q = p[P_OMEGA_P] * e - p[P_OMEGA_V] * v
    s[S_INT_Q] += q * period
    s[S_INT_QE] += q * e * period
    s[S_INT_QX] += q * v * period
    s[S_G] = s[S_G_START] + p[P_ALPHA_1] * s[S_INT_Q] + p[P_ALPHA_2] * q
    s[S_K_P] = p[P_K_P_0] + p[P_BETA_1] * s[S_INT_QE] + p[P_BETA_2] * q * e
    s[S_K_V] = p[P_K_V_0] - p[P_LAMBDA_1] * s[S_INT_QX] - p[P_LAMBDA_2] * q * v
    return s[S_G] + s[S_K_P] * e - s[S_K_V] * v, f_r


class DirectAdaptive(Modifier):
    """Direct adaptive force-reference modifier (5.61).

    Gains and their units (q taken dimensionless):

    ``omega_p`` [1/N] > 0, ``omega_v`` [s/N] ≥ 0, ``alpha_1`` [m/s] > 0, ``alpha_2`` [m] ≥ 0,
    ``beta_1`` [m/(N²·s)] > 0, ``beta_2`` [m/N²] ≥ 0, ``lambda_1`` [m/N²] > 0, ``lambda_2`` [m·s/N²] ≥ 0,
    initial values ``g_0`` [m] (offset from the reset position), ``k_p_0`` [m/N], ``k_v_0`` [m·s/N];
    ``rate_stiffness`` k_ė [N/m] > 0 turns ẋ into the force-rate signal v = k_ė·ẋ; ``contact_only``: the
    law adapts only while f > ``contact_force`` [N] (module docstring). q is dimensionless.
    """

    name = "direct_adaptive"
    code = DIRECT_ADAPTIVE

    def __init__(
        self,
        *,
        omega_p: float,
        omega_v: float,
        g_0: float,
        alpha_1: float,
        alpha_2: float,
        k_p_0: float,
        beta_1: float,
        beta_2: float,
        k_v_0: float,
        lambda_1: float,
        lambda_2: float,
        rate_stiffness: float,
        contact_only: bool,
        contact_force: float,
        period: float,
    ) -> None:
        super().__init__(period, n_parameters=14, n_state=7)
        self.omega_p = checks.positive("omega_p", omega_p)
        self.omega_v = checks.nonnegative("omega_v", omega_v)
        self.g_0 = checks.finite("g_0", g_0)
        self.alpha_1 = checks.positive("alpha_1", alpha_1)
        self.alpha_2 = checks.nonnegative("alpha_2", alpha_2)
        self.k_p_0 = checks.finite("k_p_0", k_p_0)
        self.beta_1 = checks.positive("beta_1", beta_1)
        self.beta_2 = checks.nonnegative("beta_2", beta_2)
        self.k_v_0 = checks.finite("k_v_0", k_v_0)
        self.lambda_1 = checks.positive("lambda_1", lambda_1)
        self.lambda_2 = checks.nonnegative("lambda_2", lambda_2)
        self.rate_stiffness = checks.positive("rate_stiffness", rate_stiffness)
        if not isinstance(contact_only, bool):
            raise ValueError(f"contact_only must be true or false, got {contact_only!r}")
        self.contact_only = contact_only
        self.contact_force = checks.nonnegative("contact_force", contact_force)
        self.kernel_parameters[:] = (
            self.omega_p, self.omega_v, self.alpha_1, self.alpha_2, self.k_p_0, self.beta_1, self.beta_2,
            self.k_v_0, self.lambda_1, self.lambda_2, self.period, self.rate_stiffness,
            1.0 if contact_only else 0.0, self.contact_force,
        )  # fmt: skip
        self.kernel_state[S_G_START] = float("nan")
        self.kernel_state[S_G : S_K_V + 1] = float("nan")

    @property
    def g(self) -> float:
        """The adaptive offset g [m] of (5.61)."""
        return float(self.kernel_state[S_G])

    @property
    def k_p(self) -> float:
        """The adaptive proportional gain k_p [m/N]."""
        return float(self.kernel_state[S_K_P])

    @property
    def k_v(self) -> float:
        """The adaptive velocity gain k_v [m·s/N]."""
        return float(self.kernel_state[S_K_V])

    def reset(self, x: float, xdot: float, f: float, f_r: float, x_r: float | None = None) -> None:
        """g(0) = x + g_0; with ``x_r`` given, g(0) is chosen so that the first output equals x_r."""
        self.kernel_state[S_INT_Q : S_INT_QX + 1] = 0.0
        if x_r is None:
            self.kernel_state[S_G_START] = float(x) + self.g_0
        else:
            off = self.contact_only and f <= self.contact_force
            e = 0.0 if off else f_r - f
            v = 0.0 if off else self.rate_stiffness * xdot
            q = self.omega_p * e - self.omega_v * v
            k_p = self.k_p_0 + self.beta_1 * q * e * self.period + self.beta_2 * q * e
            k_v = self.k_v_0 - self.lambda_1 * q * v * self.period - self.lambda_2 * q * v
            self.kernel_state[S_G_START] = (
                float(x_r) - (self.alpha_1 * q * self.period + self.alpha_2 * q) - k_p * e + k_v * v
            )

    def step(self, f_r: float, f: float, x: float, xdot: float) -> tuple[float, float]:
        """Run one control tick of (5.61) → ``(x_r, f_ref)``."""
        return direct_adaptive_step(self.kernel_parameters, self.kernel_state, f_r, f, xdot)

    @property
    def state(self) -> Mapping[str, float]:
        """The block's state: g(0) and the three integrals (a copy)."""
        s = self.kernel_state
        return {
            "g_start": float(s[S_G_START]),
            "int_q": float(s[S_INT_Q]),
            "int_qe": float(s[S_INT_QE]),
            "int_qx": float(s[S_INT_QX]),
        }
