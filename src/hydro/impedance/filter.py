"""The impedance filter of position-based impedance control, X_d = M_X·X_r + M_F·(F_r − F) (thesis eq. 4.1).

One block per arm: three independent per-axis second-order filters (diagonal M, C, K in the base frame)
discretised exactly as described in :mod:`hydro.impedance.target`. Each tick takes the position reference
X_r and the force error E_f = F_r − F of sample t_k, held over [t_k, t_k+1), and returns the desired
position X_d(t_k+1) with its velocity and acceleration (the continuous target's state at the end of the
period, left-hand derivatives) — the set-point the positioner should reach by the next sample. With form
(2.4c) x_r reaches X_d directly, as a staircase; its mean rate Δx_r/T is added to the reported velocity
(not to the acceleration, where a second difference of x_r would only add noise).

Initial condition: :meth:`ImpedanceFilter.reset` puts the target at the arm's current position and velocity
in its equilibrium with the reference at that position (x_r(0⁻) = x(0), the state before switch-on of the
transfer functions (4.2)–(4.4)). A first reference elsewhere is a step of x_r at t = 0 and acts per form as
its M_X says: (2.4a) filters it, (2.4b) adds C/M·Δx_r to the velocity, (2.4c) passes it straight through
(M_X = 1) — so the forms give different transients on the same inputs (thesis 5.3.2, Figs 5.3/5.4). Switching
on with the reference at the arm's position and no force error does not move the set-point; taking over a
running loop passes the reference already in force (``x_r``), so nothing jumps then either.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from hydro.base.clock import CONTROL_PERIOD
from hydro.impedance.target import FORM_CODE, TargetImpedance, discretise

Vector = NDArray[np.float64]


@njit(cache=True)
def impedance_step(state: Vector, coefficients: Vector, form: int, x_r: Vector, e_f: Vector) -> Vector:
    """Advance the filter one period in place; return [[x_d], [ẋ_d], [ẍ_d]] (3×3, a column per axis).

    ``state`` is (3, 3): rows x_d, ẋ_d and the x_r held over the previous period (NaN: no jump is applied,
    for a state restored without one). ``coefficients`` is (3, 10), per axis
    [Φ00, Φ01, Φ10, Φ11, Γ0, Γ1, M, C, K, 1/T]
    (:func:`filter_coefficients`). ``form`` is 0, 1, 2 for (2.4a), (2.4b), (2.4c).
    """
    out = np.empty((3, 3))
    impedance_step_into(state, coefficients, form, x_r, e_f, out)
    return out


@njit(cache=True, inline="always")
def impedance_step_into(
    state: Vector, coefficients: Vector, form: int, x_r: Vector, e_f: Vector, out: Vector
) -> None:
    """:func:`impedance_step` into ``out`` (3, 3), allocating nothing (the compiled loop's form)."""
    for i in range(3):
        p00, p01, p10, p11, g0, g1, m, c, k, rate = coefficients[i]
        x = state[0, i]
        v = state[1, i]
        previous = state[2, i]
        delta = 0.0 if math.isnan(previous) else x_r[i] - previous
        if form == 1:
            v += c / m * delta
        elif form == 2:
            x += delta
        y = x - x_r[i]
        y_next = p00 * y + p01 * v + g0 * e_f[i]
        v_next = p10 * y + p11 * v + g1 * e_f[i]
        state[0, i] = x_r[i] + y_next
        state[1, i] = v_next
        state[2, i] = x_r[i]
        out[0, i] = state[0, i]
        # (2.4c) passes x_r straight through (M_X = 1): the held staircase moves x_d by Δ at each sample,
        # so the set-point velocity includes its mean rate Δ/T (the state's ẏ alone would omit it).
        out[1, i] = v_next + delta * rate if form == 2 else v_next
        out[2, i] = (e_f[i] - c * v_next - k * y_next) / m


def filter_coefficients(target: TargetImpedance, period: float) -> Vector:
    """The (3, 10) coefficients :func:`impedance_step` reads: exact ZOH transition, M, C, K, 1/period."""
    phi, gamma = discretise(target, period)
    return np.column_stack((phi.reshape(3, 4), gamma, target.M, target.C, target.K, np.full(3, 1.0 / period)))


def _vector(name: str, value: ArrayLike) -> Vector:
    array = np.asarray(value, dtype=np.float64)
    if array.shape != (3,):
        raise ValueError(f"{name} must have 3 components [x, y, z], got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite, got {array.tolist()}")
    return array


class ImpedanceFilter:
    """Per-axis target impedance filter (4.1)–(4.4).

    It steps at control period ``period`` [s] (default ``hydro.base.clock.CONTROL_PERIOD``).

    Call :meth:`reset` with the arm's current Cartesian position before the first :meth:`step`.
    """

    def __init__(self, target: TargetImpedance, period: float = CONTROL_PERIOD) -> None:
        self.target = target
        self.period = float(period)
        self.coefficients = filter_coefficients(target, self.period)
        self.form_code = FORM_CODE[target.form]
        self._state = np.full((3, 3), np.nan)

    def reset(
        self, position: ArrayLike, velocity: ArrayLike | None = None, x_r: ArrayLike | None = None
    ) -> None:
        """Start the target at ``position`` [m] (and ``velocity`` [m/s], default rest).

        ``x_r``: the reference already in force (e.g. when re-initialising mid-run); by default the reference
        in force is ``position`` itself (the filter at rest in its equilibrium), so a first reference
        elsewhere is a step of x_r that each form takes as its M_X prescribes (module docstring).
        """
        self._state[0] = _vector("position", position)
        self._state[1] = 0.0 if velocity is None else _vector("velocity", velocity)
        self._state[2] = self._state[0] if x_r is None else _vector("x_r", x_r)

    def step(self, x_r: ArrayLike, e_f: ArrayLike) -> tuple[Vector, Vector, Vector]:
        """One tick: reference X_r [m], force error E_f = F_r − F [N] of sample k → (X_d, Ẋ_d, Ẍ_d) at k+1."""
        if math.isnan(self._state[0, 0]):
            raise RuntimeError("ImpedanceFilter.step called before reset(position)")
        out = impedance_step(
            self._state,
            self.coefficients,
            self.form_code,
            x_r if type(x_r) is np.ndarray else np.asarray(x_r, dtype=np.float64),
            e_f if type(e_f) is np.ndarray else np.asarray(e_f, dtype=np.float64),
        )
        return out[0], out[1], out[2]

    @property
    def live_state(self) -> Vector:
        """The state array itself, for a jitted caller of :func:`impedance_step` (mutated in place)."""
        if math.isnan(self._state[0, 0]):
            raise RuntimeError("ImpedanceFilter used before reset(position)")
        return self._state

    @property
    def state(self) -> Vector:
        """Copy of the state: rows x_d, ẋ_d, previous x_r (3×3)."""
        return self._state.copy()
