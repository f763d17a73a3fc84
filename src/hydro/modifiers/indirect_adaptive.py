"""Indirect adaptive force control: on-line estimates in (5.23) (Seraji & Colbaugh 1997; thesis 5.4, 5.36).

Each tick the estimates are updated from the sample's (x, f) by :func:`seraji_colbaugh_update` (5.35,
projected onto the bounds), then x_r = x̂_e + f_r/k̂_e (5.23) with the updated estimates.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numba import njit

from hydro.base import checks
from hydro.estimation.online_estimation import seraji_colbaugh_update
from hydro.modifiers.base import INDIRECT_ADAPTIVE, K_E_HAT, X_E_HAT, Modifier
from hydro.safety.limits import check_adaptation_rate

#: Kernel layout: parameters [γ1, γ2, T, k̂⁻, k̂⁺, x̂⁻, x̂⁺]; state: the estimates in the shared slots.
P_GAMMA_1, P_GAMMA_2, P_PERIOD, P_K_LOW, P_K_HIGH, P_X_LOW, P_X_HIGH = range(7)


@njit(cache=True, inline="always")
def indirect_adaptive_step(
    p: np.ndarray, s: np.ndarray, f_r: float, f: float, x: float
) -> tuple[float, float]:
    """(5.35) with projection, then (5.23): x_r = x̂_e + f_r/k̂_e with the updated estimates."""
    s[K_E_HAT], s[X_E_HAT] = seraji_colbaugh_update(
        s[K_E_HAT],
        s[X_E_HAT],
        x,
        f,
        p[P_GAMMA_1],
        p[P_GAMMA_2],
        p[P_PERIOD],
        (p[P_K_LOW], p[P_K_HIGH]),
        (p[P_X_LOW], p[P_X_HIGH]),
    )
    return s[X_E_HAT] + f_r / s[K_E_HAT], f_r


class IndirectAdaptive(Modifier):
    """(5.36) with projection.

    Parameters
    ----------
    gamma_1:
        Adaptation gain γ1 [1/(m²·s)], > 0.
    gamma_2:
        Adaptation gain γ2 [1/s], ≥ 0 (the thesis runs γ2 = 0, Fig. 5.22).
    k_e_hat_0, x_e_hat_0:
        Initial estimates k̂_e(0) [N/m] and x̂_e(0) [m]; must lie inside the bounds.
    k_e_bounds, x_e_bounds:
        [lower, upper] of the projection [N/m], [m]; k̂⁻ > 0 keeps (5.28) away from k̂_e = −K.
    """

    name = "indirect_adaptive"
    code = INDIRECT_ADAPTIVE

    def __init__(
        self,
        *,
        gamma_1: float,
        gamma_2: float,
        k_e_hat_0: float,
        x_e_hat_0: float,
        k_e_bounds: tuple[float, float] | list[float],
        x_e_bounds: tuple[float, float] | list[float],
        period: float,
    ) -> None:
        super().__init__(period, n_parameters=7, n_state=0)
        self.gamma_1 = checks.positive("gamma_1", gamma_1)
        self.gamma_2 = checks.nonnegative("gamma_2", gamma_2)
        # (5.35)'s steps per period: γ2·T for x̂_e; γ1·x·(x − x_e)·T for k̂_e, at most γ1·T at the force
        # axis's lever of at most 1 m on this arm (the plate at 0.13 m)
        check_adaptation_rate("gamma_1", self.gamma_1, self.period, "1/(m^2 s)", " at a 1 m lever")
        check_adaptation_rate("gamma_2", self.gamma_2, self.period, "1/s")
        self.k_e_bounds = checks.bounds("k_e_bounds", k_e_bounds, positive=True)
        self.x_e_bounds = checks.bounds("x_e_bounds", x_e_bounds)
        self.k_e_hat_0 = checks.positive("k_e_hat_0", k_e_hat_0)
        self.x_e_hat_0 = checks.finite("x_e_hat_0", x_e_hat_0)
        if not self.k_e_bounds[0] <= self.k_e_hat_0 <= self.k_e_bounds[1]:
            raise ValueError(f"k_e_hat_0 must lie in k_e_bounds {list(self.k_e_bounds)}, got {k_e_hat_0}")
        if not self.x_e_bounds[0] <= self.x_e_hat_0 <= self.x_e_bounds[1]:
            raise ValueError(f"x_e_hat_0 must lie in x_e_bounds {list(self.x_e_bounds)}, got {x_e_hat_0}")
        self.kernel_parameters[:] = (
            self.gamma_1, self.gamma_2, self.period, *self.k_e_bounds, *self.x_e_bounds
        )  # fmt: skip
        self.k_e_hat = self.k_e_hat_0
        self.x_e_hat = self.x_e_hat_0

    @property
    def k_e_hat(self) -> float:
        """The plate stiffness estimate k̂_e [N/m]."""
        return float(self.kernel_state[K_E_HAT])

    @k_e_hat.setter
    def k_e_hat(self, value: float) -> None:
        self.kernel_state[K_E_HAT] = value

    @property
    def x_e_hat(self) -> float:
        """The plate location estimate x̂_e [m]."""
        return float(self.kernel_state[X_E_HAT])

    @x_e_hat.setter
    def x_e_hat(self, value: float) -> None:
        self.kernel_state[X_E_HAT] = value

    def reset(self, x: float, xdot: float, f: float, f_r: float, x_r: float | None = None) -> None:
        """Fresh start from the initial estimates; with ``x_r``, x̂_e(0) is chosen so that (5.23) gives x_r.

        (The taken-over x̂_e is projected onto its bounds, so a reference outside them still jumps.)
        """
        self.k_e_hat = self.k_e_hat_0
        if x_r is None:
            self.x_e_hat = self.x_e_hat_0
        else:
            lower, upper = self.x_e_bounds
            self.x_e_hat = min(max(float(x_r) - f_r / self.k_e_hat, lower), upper)

    def step(self, f_r: float, f: float, x: float, xdot: float) -> tuple[float, float]:
        """Run one control tick of (5.35) and (5.23) → ``(x_r, f_ref)``."""
        return indirect_adaptive_step(self.kernel_parameters, self.kernel_state, f_r, f, x)

    @property
    def state(self) -> Mapping[str, float]:
        """The block's state: the estimates k̂_e and x̂_e (a copy)."""
        return {"k_e_hat": self.k_e_hat, "x_e_hat": self.x_e_hat}

    def estimates(self) -> Mapping[str, float]:
        """Return the current estimates ``x_e_hat`` [m] and ``k_e_hat`` [N/m]."""
        return {"x_e_hat": self.x_e_hat, "k_e_hat": self.k_e_hat}
