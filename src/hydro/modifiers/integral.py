"""Integral-based position reference modification (thesis 5.6): plain (5.62–5.67) and rate-varying (5.70).

Plain, Whitney's accommodation with a force reference, in the thesis's discrete form (5.69):

    Δx_r(k) = Δx_r(k−1) + Γ·(f_r − f(k))·T,        x_r = x_r(0) + Δx_r

Rate-varying (5.70), Morse's factor (4.6) applied to the whole accumulated correction each tick:

    Δx_r(k) = α/(α + ẋ²)·(Δx_r(k−1) + Γ·(f_r − f(k))·T)

with ẋ the end-effector velocity along the force axis. Because the factor multiplies the sum every
sample, its strength depends on the control period: per second the correction decays by about
(ẋ²/α)/T, so α tuned at one T does not carry over to another (thesis silent on its sample time).

x_r(0) is the end-effector position at reset (thesis 5.6.2), or the taken-over reference.
"""

from __future__ import annotations

from collections.abc import Mapping

from hydro.base import checks
from hydro.modifiers.base import Modifier


class Integral(Modifier):
    """(5.67)/(5.69). ``gamma``: Γ [m/(N·s)] ≥ 0."""

    name = "integral"

    def __init__(self, *, gamma: float, period: float) -> None:
        super().__init__(period)
        self.gamma = checks.nonnegative("gamma", gamma)
        self.x_r_0 = float("nan")
        self.delta_x_r = 0.0

    def reset(self, x: float, xdot: float, f: float, f_r: float, x_r: float | None = None) -> None:
        self.x_r_0 = float(x if x_r is None else x_r)
        self.delta_x_r = 0.0

    def _factor(self, xdot: float) -> float:
        return 1.0

    def step(self, f_r: float, f: float, x: float, xdot: float) -> tuple[float, float]:
        self.delta_x_r = self._factor(xdot) * (self.delta_x_r + self.gamma * (f_r - f) * self.period)
        return self.x_r_0 + self.delta_x_r, f_r

    @property
    def state(self) -> Mapping[str, float]:
        return {"x_r_0": self.x_r_0, "delta_x_r": self.delta_x_r}


class RateVaryingIntegral(Integral):
    """(5.70). ``alpha``: α [m²/s²] > 0; ``gamma``: Γ [m/(N·s)] ≥ 0."""

    name = "rate_varying_integral"

    def __init__(self, *, alpha: float, gamma: float, period: float) -> None:
        super().__init__(gamma=gamma, period=period)
        self.alpha = checks.positive("alpha", alpha)

    def _factor(self, xdot: float) -> float:
        return self.alpha / (self.alpha + xdot * xdot)
