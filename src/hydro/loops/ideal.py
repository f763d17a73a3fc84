"""Position-based impedance control with a perfect positioner on a spring plate (thesis Fig. 4.53).

With the inner position loop taken as unity (x follows x_d exactly), PBIC reduces to the impedance filter
acting on the spring environment (5.1); this is the loop behind (4.14)/(4.15), (5.6) and the ch. 5
derivations. It closes the loop the way a sampled controller does: the force and position of sample k
produce the set-point that the (perfect) positioner reaches at sample k+1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hydro.impedance.filter import ImpedanceFilter
from hydro.impedance.force_axis import base_force_error, base_reference, force_coordinate
from hydro.modifiers.base import Modifier


@dataclass(frozen=True)
class IdealLoopTrace:
    """Trace of an ideal loop, samples k = 0 … n−1.

    Time ``t`` [s], position ``x`` [m] and velocity ``xdot`` [m/s] along the force axis, contact force
    ``f`` [N], reference ``x_r`` [m] and filter set-point ``f_ref`` [N].
    """

    t: NDArray[np.float64]
    x: NDArray[np.float64]
    xdot: NDArray[np.float64]
    f: NDArray[np.float64]
    x_r: NDArray[np.float64]
    f_ref: NDArray[np.float64]


def spring_force(x: float, x_e: float, k_e: float) -> float:
    """(5.1): f = k_e·(x − x_e) in contact, else 0 [N]."""
    return k_e * (x - x_e) if x > x_e else 0.0


def simulate_perfect_positioner(
    impedance: ImpedanceFilter,
    modifier: Modifier,
    f_r: ArrayLike,
    *,
    x_0: float,
    x_e: float,
    k_e: float,
    free_axes: ArrayLike = (0.9, 0.0, 0.0),
) -> IdealLoopTrace:
    """Run the loop for ``len(f_r)`` ticks from rest at ``x_0`` on the force axis.

    ``free_axes``: base-frame position of the two axes without force control (the force-axis entry is
    ignored); they stay put because their force error is zero.
    """
    set_points = np.asarray(f_r, dtype=np.float64)
    steps = set_points.size
    start = base_reference(x_0, free_axes)
    impedance.reset(start)
    x, xdot = float(x_0), 0.0
    modifier.reset(x, xdot, spring_force(x, x_e, k_e), float(set_points[0]))
    trace = np.empty((6, steps))
    for k in range(steps):
        f = spring_force(x, x_e, k_e)
        x_r, f_ref = modifier.step(float(set_points[k]), f, x, xdot)
        trace[:, k] = (k * impedance.period, x, xdot, f, x_r, f_ref)
        x_d, xd_dot, _ = impedance.step(base_reference(x_r, start), base_force_error(f_ref, f))
        x, xdot = force_coordinate(x_d), force_coordinate(xd_dot)
    return IdealLoopTrace(*trace)
