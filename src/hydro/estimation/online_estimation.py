"""On-line estimation of the environment, after Seraji & Colbaugh (1997) (thesis 5.4.1, eqs 5.24–5.36).

The predicted force f̂ = k̂_e (x − x̂_e) (5.25) is driven towards the measured one by the Lyapunov-based
update laws (5.35),

    dk̂_e/dt = −γ1·x·(f̂ − f),        dx̂_e/dt = (f̂ − f)/k̂_e · (γ1·x·x̂_e + γ2),

integrated here with one explicit Euler step per control period T (the estimates of sample k−1 and the
measurement of sample k give the estimates of sample k), then projected onto the compact sets
k̂_e ∈ [k̂⁻, k̂⁺], x̂_e ∈ [x̂⁻, x̂⁺] (thesis 5.4.2, point 2). The laws are not translation invariant: x is
the absolute force-axis coordinate (docs/conventions.md: x = −z of the base frame, positive into the
plate). Compiled (numba), so the indirect adaptive modifier's tick runs inside the compiled closed loop
too; the bounds are (lower, upper) tuples.
"""

from __future__ import annotations

from numba import njit


@njit(cache=True, inline="always")
def predicted_force(k_e_hat: float, x_e_hat: float, x: float) -> float:
    """(5.25): f̂ = k̂_e·(x − x̂_e) — the linear spring model, not clipped at zero (the laws need the sign)."""
    return k_e_hat * (x - x_e_hat)


@njit(cache=True, inline="always")
def seraji_colbaugh_update(
    k_e_hat: float,
    x_e_hat: float,
    x: float,
    f: float,
    gamma_1: float,
    gamma_2: float,
    period: float,
    k_e_bounds: tuple[float, float],
    x_e_bounds: tuple[float, float],
) -> tuple[float, float]:
    """One Euler step of (5.35) from (k̂_e, x̂_e), measurement (x [m], f [N]); then projection on the bounds."""
    error = predicted_force(k_e_hat, x_e_hat, x) - f
    k_next = k_e_hat - gamma_1 * x * error * period
    x_next = x_e_hat + error / k_e_hat * (gamma_1 * x * x_e_hat + gamma_2) * period
    k_next = min(max(k_next, k_e_bounds[0]), k_e_bounds[1])
    x_next = min(max(x_next, x_e_bounds[0]), x_e_bounds[1])
    return k_next, x_next
