"""The modifiers without adaptation: plain PBIC (``none``) and ``known_environment`` (5.7)."""

from __future__ import annotations

from collections.abc import Mapping

from hydro.base import checks
from hydro.modifiers.base import Modifier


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

    def __init__(
        self,
        *,
        pre_amplify: bool,
        k_e_hat: float,
        target_stiffness: float,
        x_ref: float | None,
        period: float,
    ) -> None:
        super().__init__(period)
        if not isinstance(pre_amplify, bool):
            raise ValueError(f"pre_amplify must be true or false, got {pre_amplify!r}")
        self.pre_amplify = pre_amplify
        self.k_e_hat = checks.positive("k_e_hat", k_e_hat)
        self.target_stiffness = checks.positive("target_stiffness", target_stiffness)
        self.x_ref = None if x_ref is None else checks.finite("x_ref", x_ref)
        self.gain = (self.target_stiffness + self.k_e_hat) / self.k_e_hat if pre_amplify else 1.0
        self._x_r = float("nan")

    def reset(self, x: float, xdot: float, f: float, f_r: float, x_r: float | None = None) -> None:
        if self.x_ref is not None:
            self._x_r = self.x_ref
        else:
            self._x_r = float(x if x_r is None else x_r)

    def step(self, f_r: float, f: float, x: float, xdot: float) -> tuple[float, float]:
        return self._x_r, self.gain * f_r

    @property
    def state(self) -> Mapping[str, float]:
        return {"x_r": self._x_r}


class KnownEnvironment(Modifier):
    """x_r = x_e + f_r/k_e (5.7) with given plate location ``x_e`` [m] and stiffness ``k_e`` [N/m].

    Stateless, so it cannot take over bumplessly: its first output is (5.7) itself.
    """

    name = "known_environment"

    def __init__(self, *, x_e: float, k_e: float, period: float) -> None:
        super().__init__(period)
        self.x_e = checks.finite("x_e", x_e)
        self.k_e = checks.positive("k_e", k_e)

    def reset(self, x: float, xdot: float, f: float, f_r: float, x_r: float | None = None) -> None:
        return None

    def step(self, f_r: float, f: float, x: float, xdot: float) -> tuple[float, float]:
        return self.x_e + f_r / self.k_e, f_r

    @property
    def state(self) -> Mapping[str, float]:
        return {}

    def estimates(self) -> Mapping[str, float]:
        return {"x_e_hat": self.x_e, "k_e_hat": self.k_e}
