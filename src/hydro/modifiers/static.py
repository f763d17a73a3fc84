"""The modifiers without adaptation: plain PBIC (``none``) and ``known_environment`` (5.7)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numba import njit

from hydro.base import checks
from hydro.modifiers.base import K_E_HAT, KNOWN_ENVIRONMENT, OWN, PLAIN, X_E_HAT, Modifier

#: Kernel layout of plain PBIC: parameters [gain], state [.., x_r held].
P_GAIN = 0
S_X_R = OWN
#: Kernel layout of the known environment: parameters [x_e, k_e] (state: the estimates are them).
P_X_E, P_K_E = 0, 1


@njit(cache=True, inline="always")
def plain_step(p: np.ndarray, s: np.ndarray, f_r: float) -> tuple[float, float]:
    """x_r held; f_ref = gain·f_r (the pre-amplification, or 1)."""
    return s[S_X_R], p[P_GAIN] * f_r


@njit(cache=True, inline="always")
def known_environment_step(p: np.ndarray, f_r: float) -> tuple[float, float]:
    """(5.7): x_r = x_e + f_r/k_e."""
    return p[P_X_E] + f_r / p[P_K_E], f_r


class PlainPbic(Modifier):
    """Plain position-based impedance control: x_r held, f_r optionally pre-amplified (thesis 4.3.2).

    With a perfect positioner the steady force is k_e/(K + k_e)·f_r (4.15) for x_r at the plate; feeding
    the filter f_ref = (K + k̂_e)/k̂_e·f_r removes that error when k̂_e = k_e.

    Parameters
    ----------
    pre_amplify:
        Multiply f_r by (K + k̂_e)/k̂_e.
    k_e_hat:
        Assumed environment stiffness for the pre-amplification [N/m].
    target_stiffness:
        K of the target impedance along the force axis [N/m].
    x_ref:
        Fixed reference [m]; None holds the reference taken over at :meth:`reset` (or the position there).
    """

    name = "none"
    code = PLAIN

    def __init__(
        self,
        *,
        pre_amplify: bool,
        k_e_hat: float,
        target_stiffness: float,
        x_ref: float | None,
        period: float,
    ) -> None:
        super().__init__(period, n_parameters=1, n_state=1)
        if not isinstance(pre_amplify, bool):
            raise ValueError(f"pre_amplify must be true or false, got {pre_amplify!r}")
        self.pre_amplify = pre_amplify
        self.k_e_hat = checks.positive("k_e_hat", k_e_hat)
        self.target_stiffness = checks.positive("target_stiffness", target_stiffness)
        self.x_ref = None if x_ref is None else checks.finite("x_ref", x_ref)
        self.gain = (self.target_stiffness + self.k_e_hat) / self.k_e_hat if pre_amplify else 1.0
        self.kernel_parameters[P_GAIN] = self.gain
        self.kernel_state[S_X_R] = float("nan")

    def reset(self, x: float, xdot: float, f: float, f_r: float, x_r: float | None = None) -> None:
        """Hold ``x_ref`` when set, else ``x_r`` when given, else the position ``x``."""
        if self.x_ref is not None:
            self.kernel_state[S_X_R] = self.x_ref
        else:
            self.kernel_state[S_X_R] = float(x if x_r is None else x_r)

    def step(self, f_r: float, f: float, x: float, xdot: float) -> tuple[float, float]:
        """Run one control tick → ``(x_r, f_ref)``: x_r held, f_ref = gain·f_r."""
        return plain_step(self.kernel_parameters, self.kernel_state, f_r)

    @property
    def state(self) -> Mapping[str, float]:
        """The block's state: the held x_r (a copy)."""
        return {"x_r": float(self.kernel_state[S_X_R])}


class KnownEnvironment(Modifier):
    """x_r = x_e + f_r/k_e (5.7) with given plate location ``x_e`` [m] and stiffness ``k_e`` [N/m].

    Stateless, so it cannot take over bumplessly: its first output is (5.7) itself.
    """

    name = "known_environment"
    code = KNOWN_ENVIRONMENT

    def __init__(self, *, x_e: float, k_e: float, period: float) -> None:
        super().__init__(period, n_parameters=2, n_state=0)
        self.x_e = checks.finite("x_e", x_e)
        self.k_e = checks.positive("k_e", k_e)
        self.kernel_parameters[P_X_E] = self.kernel_state[X_E_HAT] = self.x_e
        self.kernel_parameters[P_K_E] = self.kernel_state[K_E_HAT] = self.k_e

    def reset(self, x: float, xdot: float, f: float, f_r: float, x_r: float | None = None) -> None:
        """Do nothing: the law is stateless."""
        return None

    def step(self, f_r: float, f: float, x: float, xdot: float) -> tuple[float, float]:
        """Run one control tick of (5.7) → ``(x_r, f_ref)``."""
        return known_environment_step(self.kernel_parameters, f_r)

    @property
    def state(self) -> Mapping[str, float]:
        """The block's state: none, the law is stateless."""
        return {}

    def estimates(self) -> Mapping[str, float]:
        """Return the given ``x_e`` [m] and ``k_e`` [N/m] as the estimates."""
        return {"x_e_hat": self.x_e, "k_e_hat": self.k_e}
