"""What every force-reference modifier is: a block producing the position reference x_r (thesis ch. 5).

A modifier lives on the 1-D force axis of (5.1) (docs/conventions.md: x = −z, positive into the plate,
f ≥ 0 in compression). Each control tick k it reads the force set-point f_r, the measured force f and the
end-effector position x and velocity ẋ of sample k, and returns

- ``x_r``: the position reference for the impedance filter [m], and
- ``f_ref``: the force set-point the filter is to compare with f [N] (f_r itself, except for the
  pre-amplified plain PBIC and the identification phases of the off-line procedure).

State is explicit (:attr:`Modifier.state` returns it as a flat mapping of floats). The per-tick update is
a compiled function of two float arrays, the block's parameters and its state (``kernel`` below): the
block's own :meth:`Modifier.step` calls it, and so does the compiled closed loop
(``hydro.loops.force``, through :func:`hydro.modifiers.kernels.modifier_kernel_step`), so both compute the
same floats by one piece of code.

Kernel layout, the same for every modifier: ``state[REQUEST]`` is set by a tick that needs Python for
what follows it (off-line identification's (5.21)/(5.22) with its failure reasons: :meth:`Modifier.service`
does that); ``state[X_E_HAT]``, ``state[K_E_HAT]`` are the environment estimates (NaN where the scheme has
none yet); the scheme's own state follows from ``state[OWN]`` on.

Bumpless swap: :meth:`Modifier.reset` starts the modifier from the current end-effector state and force;
passing ``x_r`` (the reference in force when taking over) makes the first output equal it wherever the
law has a free initial condition.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from hydro.base import checks

#: Kernel codes (``Modifier.code``): which law :func:`hydro.modifiers.kernels.modifier_kernel_step` runs.
PLAIN, KNOWN_ENVIRONMENT, OFFLINE_IDENTIFICATION, INDIRECT_ADAPTIVE, DIRECT_ADAPTIVE, INTEGRAL = range(6)
#: Kernel state slots shared by every modifier (the module docstring).
REQUEST, X_E_HAT, K_E_HAT, OWN = 0, 1, 2, 3


class Modifier(ABC):
    """Base of the force-reference modifiers; see the module docstring for the tick contract."""

    #: Registry name (``hydro.modifiers.registry.MODIFIERS``).
    name: str = ""
    #: Kernel code of the scheme's law.
    code: ClassVar[int] = -1

    def __init__(self, period: float, n_parameters: int, n_state: int) -> None:
        self.period = checks.positive("period", period)
        #: Kernel parameters and state (float64; the layout is the scheme's, after the shared slots).
        self.kernel_parameters: NDArray[np.float64] = np.zeros(n_parameters)
        self.kernel_state: NDArray[np.float64] = np.zeros(OWN + n_state)
        self.kernel_state[X_E_HAT] = self.kernel_state[K_E_HAT] = np.nan

    def service(self) -> None:
        """Do what a tick that set ``kernel_state[REQUEST]`` left to Python, and clear the request."""
        self.kernel_state[REQUEST] = 0.0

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

    @classmethod
    def regulation_start(cls, parameters: Mapping[str, object]) -> float:
        """Return when the scheme with ``parameters`` starts regulating f_r [s from its start]: at once."""
        return 0.0


def reports_estimates(modifier: Modifier) -> bool:
    """Whether ``modifier``'s scheme has environment estimates (it overrides :meth:`Modifier.estimates`)."""
    return type(modifier).estimates is not Modifier.estimates
