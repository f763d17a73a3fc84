"""One compiled entry point for every modifier's tick, for the compiled closed loop (``hydro.loops.force``).

:func:`modifier_kernel_step` runs the law of kernel code ``code`` (``hydro.modifiers.base``) on a modifier's
``kernel_parameters`` and ``kernel_state``: the same compiled function its :meth:`Modifier.step` calls, so
a loop that calls this computes what the block computes.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from hydro.modifiers.base import (
    DIRECT_ADAPTIVE,
    INDIRECT_ADAPTIVE,
    INTEGRAL,
    KNOWN_ENVIRONMENT,
    OFFLINE_IDENTIFICATION,
    PLAIN,
)
from hydro.modifiers.direct_adaptive import direct_adaptive_step
from hydro.modifiers.indirect_adaptive import indirect_adaptive_step
from hydro.modifiers.integral import integral_step
from hydro.modifiers.offline_identification import offline_identification_step
from hydro.modifiers.static import known_environment_step, plain_step


@njit(cache=True, inline="always")
def modifier_kernel_step(
    code: int, p: np.ndarray, s: np.ndarray, f_r: float, f: float, x: float, xdot: float
) -> tuple[float, float]:
    """One tick of the modifier with kernel ``code`` → (x_r [m], f_ref [N]); ``s`` is advanced in place."""
    if code == PLAIN:
        return plain_step(p, s, f_r)
    if code == KNOWN_ENVIRONMENT:
        return known_environment_step(p, f_r)
    if code == OFFLINE_IDENTIFICATION:
        return offline_identification_step(p, s, f_r, f)
    if code == INDIRECT_ADAPTIVE:
        return indirect_adaptive_step(p, s, f_r, f, x)
    if code == DIRECT_ADAPTIVE:
        return direct_adaptive_step(p, s, f_r, f, xdot)
    if code == INTEGRAL:
        return integral_step(p, s, f_r, f, xdot)
    return np.nan, np.nan
