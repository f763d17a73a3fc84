"""Off-line identification of the environment, after Lu & Goldenberg (1995) (thesis 5.3.1, eqs 5.16–5.22).

With the reference held at an initial guess x̂_ei, the steady-state force of position-based impedance control
splits into a part driven by the force set-point alone and a part driven by the guess alone (5.18)–(5.20):

    f_1 = k_e / (K + k_e) · f_r,        f_2 = K·k_e / (K + k_e) · (x̂_ei − x_e).

Step (i) measures f_2 with f_r = 0; step (ii) measures f_1 + f_2 with f_r ≠ 0; (5.21) and (5.22) invert.
Coordinates: x along the force axis, positive into the plate (docs/conventions.md), so a guess "2 cm into the
plate" is x̂_ei = x_e + 0.02 and f_2 > 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class EnvironmentEstimate:
    """Identified plate location ``x_e_hat`` [m] and stiffness ``k_e_hat`` [N/m], and their forces [N]."""

    x_e_hat: float
    k_e_hat: float
    f_1: float
    f_2: float


def identify_environment(
    f_2: float, f_total: float, f_r: float, x_ei: float, target_stiffness: float
) -> EnvironmentEstimate:
    """(5.21) and (5.22) from the two steady-state forces.

    Args:
        f_2: Steady-state force of step (i), f_r = 0, reference at ``x_ei`` [N].
        f_total: Steady-state force f_1 + f_2 of step (ii), set-point ``f_r`` [N].
        f_r: Force set-point of step (ii) [N], > 0.
        x_ei: The reference of both steps, the initial guess of the plate location [m].
        target_stiffness: K of the target impedance along the force axis [N/m].

    Raises:
        ValueError: When the forces cannot come from a spring in contact (no contact in step (i), f_1
            outside (0, f_r)).
    """
    for name, value in (("f_2", f_2), ("f_total", f_total), ("f_r", f_r), ("x_ei", x_ei)):
        if not math.isfinite(value):
            raise ValueError(f"{name} must be finite, got {value}")
    if not target_stiffness > 0.0:
        raise ValueError(f"target_stiffness must be > 0 N/m, got {target_stiffness}")
    if not f_r > 0.0:
        raise ValueError(f"f_r must be > 0 N for step (ii), got {f_r}")
    if not f_2 > 0.0:
        raise ValueError(f"f_2 must be > 0 N (x_ei must be inside the plate in step (i)), got {f_2}")
    f_1 = f_total - f_2
    if not 0.0 < f_1 < f_r:
        raise ValueError(f"f_1 = f_total - f_2 must lie in (0, f_r) = (0, {f_r}) N (5.19), got {f_1}")
    k_e_hat = target_stiffness * f_1 / (f_r - f_1)  # (5.21)
    x_e_hat = x_ei - (1.0 / k_e_hat + 1.0 / target_stiffness) * f_2  # (5.22), with the estimate k̂_e
    return EnvironmentEstimate(x_e_hat=x_e_hat, k_e_hat=k_e_hat, f_1=f_1, f_2=f_2)


def steady_state_force(f_r: float, x_r: float, x_e: float, k_e: float, target_stiffness: float) -> float:
    """(5.6): f_ss = k_eq·(f_r/K + x_r − x_e), k_eq = K·k_e/(K + k_e), clipped at 0 (no contact)."""
    k_eq = target_stiffness * k_e / (target_stiffness + k_e)
    return max(0.0, k_eq * (f_r / target_stiffness + x_r - x_e))
