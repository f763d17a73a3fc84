"""The modifier half of a position-based impedance control tick (thesis Fig. 4.1: the outermost block).

    (q, q̇, f, f_r) of sample k ─► force-axis state x, ẋ ─► modifier ─► x_r, f_ref (force axis, ch. 5)
                                ─► X_r: the base-frame reference with its force axis replaced by x_r

The in-process outer loop (``hydro.loops.outer.ImpedanceController``) and the graph's modifier node make
these calls on the same inputs, so they compute the same floats; the filter half is
``hydro.impedance.pbic``. Axis and signs: docs/conventions.md.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hydro.impedance.force_axis import AXIS, SIGN, force_axis_state, tool_state
from hydro.modifiers.base import Modifier

Vector = NDArray[np.float64]


def _float_array(value: ArrayLike) -> Vector:
    if type(value) is np.ndarray and value.dtype == np.float64:
        return value
    return np.asarray(value, dtype=np.float64)


def reset_modifier(
    modifier: Modifier, q: ArrayLike, qd: ArrayLike, f: float, f_r: float, a2: float, x_r: float | None = None
) -> None:
    """Start ``modifier`` from the tool state of (q, q̇) along the force axis, force f, set-point f_r.

    ``x_r``: the force-axis reference in force when taking over.
    """
    p, p_dot = tool_state(q, qd, a2)
    modifier.reset(SIGN * p[AXIS], SIGN * p_dot[AXIS], f, f_r, x_r=x_r)


def modifier_step(
    modifier: Modifier | None, reference: Vector, q: ArrayLike, qd: ArrayLike, f: float, f_r: float, a2: float
) -> tuple[Vector, float, float]:
    """Modifier half of a tick → (base-frame X_r, force-axis x_r [m], f_ref [N]).

    X_r is ``reference`` (base frame) with the force axis replaced by the modifier's x_r; without a
    modifier it is ``reference`` itself and f_ref = f_r.
    """
    x_r = reference.copy()
    if modifier is None:
        return x_r, SIGN * x_r[AXIS], f_r
    x, xdot = force_axis_state(_float_array(q), _float_array(qd), a2)
    x_r_axis, f_ref = modifier.step(f_r, f, x, xdot)
    x_r[AXIS] = SIGN * x_r_axis
    return x_r, x_r_axis, f_ref
