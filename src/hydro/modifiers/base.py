"""What every force-reference modifier is: a block producing the position reference x_r (thesis ch. 5).

A modifier lives on the 1-D force axis of (5.1) (docs/conventions.md: x = −z, positive into the plate,
f ≥ 0 in compression). Each control tick k it reads the force set-point f_r, the measured force f and the
end-effector position x and velocity ẋ of sample k, and returns

- ``x_r``: the position reference for the impedance filter [m], and
- ``f_ref``: the force set-point the filter is to compare with f [N] (f_r itself, except for the
  pre-amplified plain PBIC and the identification phases of the off-line procedure).

State is explicit (:attr:`Modifier.state` returns it as a flat mapping of floats); the per-tick update
is plain float arithmetic, a few microseconds.

Bumpless swap: :meth:`Modifier.reset` starts the modifier from the current end-effector state and force;
passing ``x_r`` (the reference in force when taking over) makes the first output equal it wherever the
law has a free initial condition.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping

from hydro.base import checks


class Modifier(ABC):
    """Base of the force-reference modifiers; see the module docstring for the tick contract."""

    #: Registry name (``hydro.modifiers.registry.MODIFIERS``).
    name: str = ""

    def __init__(self, period: float) -> None:
        self.period = checks.positive("period", period)

    @abstractmethod
    def reset(self, x: float, xdot: float, f: float, f_r: float, x_r: float | None = None) -> None:
        """Start from end-effector position ``x`` [m], velocity ``xdot`` [m/s], force ``f``, ``f_r``."""

    @abstractmethod
    def step(self, f_r: float, f: float, x: float, xdot: float) -> tuple[float, float]:
        """One control tick → ``(x_r, f_ref)``."""

    @property
    @abstractmethod
    def state(self) -> Mapping[str, float]:
        """The block's state (a copy)."""

    def estimates(self) -> Mapping[str, float]:
        """Environment estimates ``x_e_hat`` [m], ``k_e_hat`` [N/m] where the scheme has them, else empty."""
        return {}


def reports_estimates(modifier: Modifier) -> bool:
    """Whether ``modifier``'s scheme has environment estimates (it overrides :meth:`Modifier.estimates`)."""
    return type(modifier).estimates is not Modifier.estimates
