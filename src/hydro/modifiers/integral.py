"""Integral-based position reference modification (thesis 5.6): plain (5.62–5.67) and rate-varying (5.70).

Plain, Whitney's accommodation with a force reference, in the thesis's discrete form (5.69):

    Δx_r(k) = Δx_r(k−1) + Γ·(f_r − f(k))·T,        x_r = x_r(0) + Δx_r

Rate-varying (5.70), Morse's factor (4.6) with ẋ the end-effector velocity along the force axis, in one of
the two readings the thesis's text allows (docs/assumptions.md, "Rate-varying integral (5.70)"):

- ``varying_gain: true``: the factor scales the increment, a gain that varies with the rate (the thesis's
  "the integral gain increases during the steady-state", 5.6.4):

      Δx_r(k) = Δx_r(k−1) + α/(α + (s·ẋ)²)·Γ·(f_r − f(k))·T

- ``varying_gain: false``: (5.70) as printed, the factor on the whole accumulated sum every tick:

      Δx_r(k) = α/(α + (s·ẋ)²)·(Δx_r(k−1) + Γ·(f_r − f(k))·T)

  which leaks the sum while the tool moves, by about (ẋ²/α)/T per second, so its strength depends on the
  control period (thesis silent on its sample time).

s = ``velocity_scale`` is the unit ẋ is read in for α (1: m/s; 1000: mm/s).

x_r(0) is the end-effector position at reset (thesis 5.6.2), or the taken-over reference.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numba import njit

from hydro.base import checks
from hydro.modifiers.base import INTEGRAL, OWN, Modifier
from hydro.safety.limits import check_reference_rate_gain

#: Kernel layout: parameters [Γ, T, α (rate-varying) or 0 (plain), varying gain (1) or factor on the sum (0),
#: velocity scale s], state [.., x_r(0), Δx_r].
P_GAMMA, P_PERIOD, P_ALPHA, P_VARYING_GAIN, P_VELOCITY_SCALE = 0, 1, 2, 3, 4
S_X_R_0, S_DELTA = OWN, OWN + 1


@njit(cache=True, inline="always")
def integral_step(p: np.ndarray, s: np.ndarray, f_r: float, f: float, xdot: float) -> tuple[float, float]:
    """(5.69), or (5.70) when α > 0 in the reading of ``p[P_VARYING_GAIN]``; x_r = x_r(0) + Δx_r."""
    alpha = p[P_ALPHA]
    increment = p[P_GAMMA] * (f_r - f) * p[P_PERIOD]
    if alpha > 0.0:
        rate = p[P_VELOCITY_SCALE] * xdot
        factor = alpha / (alpha + rate * rate)
        if p[P_VARYING_GAIN] != 0.0:
            s[S_DELTA] += factor * increment
        else:
            s[S_DELTA] = factor * (s[S_DELTA] + increment)
    else:
        s[S_DELTA] += increment
    return s[S_X_R_0] + s[S_DELTA], f_r


class Integral(Modifier):
    """(5.67)/(5.69). ``gamma``: Γ [m/(N·s)] ≥ 0."""

    name = "integral"
    code = INTEGRAL

    def __init__(self, *, gamma: float, period: float) -> None:
        super().__init__(period, n_parameters=5, n_state=2)
        self.gamma = checks.nonnegative("gamma", gamma)
        check_reference_rate_gain("gamma", self.gamma, self.period)
        self.kernel_parameters[P_GAMMA] = self.gamma
        self.kernel_parameters[P_PERIOD] = self.period
        self.kernel_state[S_X_R_0] = float("nan")

    @property
    def x_r_0(self) -> float:
        """The reference x_r(0) [m] taken at reset."""
        return float(self.kernel_state[S_X_R_0])

    @property
    def delta_x_r(self) -> float:
        """The accumulated correction Δx_r [m]."""
        return float(self.kernel_state[S_DELTA])

    def reset(self, x: float, xdot: float, f: float, f_r: float, x_r: float | None = None) -> None:
        """Take x_r(0) from ``x_r`` when given, else the position ``x``; zero Δx_r."""
        self.kernel_state[S_X_R_0] = float(x if x_r is None else x_r)
        self.kernel_state[S_DELTA] = 0.0

    def step(self, f_r: float, f: float, x: float, xdot: float) -> tuple[float, float]:
        """Run one control tick of (5.69), or (5.70) when α > 0 → ``(x_r, f_ref)``."""
        return integral_step(self.kernel_parameters, self.kernel_state, f_r, f, xdot)

    @property
    def state(self) -> Mapping[str, float]:
        """The block's state: x_r(0) and Δx_r (a copy)."""
        return {"x_r_0": self.x_r_0, "delta_x_r": self.delta_x_r}


class RateVaryingIntegral(Integral):
    """(5.70) in the reading ``varying_gain`` (module docstring).

    ``alpha``: α [(velocity unit)²] > 0; ``gamma``: Γ [m/(N·s)] ≥ 0; ``varying_gain``: the factor scales
    the increment (True) or the whole sum (False); ``velocity_scale``: s > 0, ẋ [m/s] is read as s·ẋ.
    """

    name = "rate_varying_integral"

    def __init__(
        self, *, alpha: float, gamma: float, varying_gain: bool, velocity_scale: float, period: float
    ) -> None:
        super().__init__(gamma=gamma, period=period)
        self.alpha = checks.positive("alpha", alpha)
        if not isinstance(varying_gain, bool):
            raise ValueError(f"varying_gain must be true or false, got {varying_gain!r}")
        self.varying_gain = varying_gain
        self.velocity_scale = checks.positive("velocity_scale", velocity_scale)
        self.kernel_parameters[P_ALPHA] = self.alpha
        self.kernel_parameters[P_VARYING_GAIN] = 1.0 if varying_gain else 0.0
        self.kernel_parameters[P_VELOCITY_SCALE] = self.velocity_scale
