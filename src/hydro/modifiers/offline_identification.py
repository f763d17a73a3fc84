"""The automated two-step off-line identification, then regulation with (5.7) (thesis 5.3, eqs 5.16–5.22).

Phases, each a whole number of control periods:

1. ``probe`` (``phase_duration``): x_r = x̂_ei (5.16), filter set-point 0; f_2 is the mean measured force
   over the last ``average_window`` seconds of the phase (5.20).
2. ``load`` (``phase_duration``): same x_r, filter set-point ``identification_force`` (default: the f_r of
   the first tick of the phase); the mean force over the last window is f_1 + f_2 (5.18).
3. ``regulate``: x̂_e, k̂_e from (5.21)/(5.22); x_r = x̂_e + f_r/k̂_e (5.7) with the running f_r.

If the forces cannot come from a spring in contact (e.g. the probe never touched), the modifier enters
``failed``: it keeps the probe reference with the running f_r (plain PBIC) and :attr:`failure` says why.

The thesis waited 10 s per step (Fig. 5.2) and measured "the steady-state force"; averaging over a
trailing window (assumed 5 s) is what makes that measurement robust to the ±10 N sensor noise and to the
≈ 1 Hz stick-slip hunting of the real loop on a stiff plate (a 1 s window catches a phase of it).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from numba import njit

from hydro.base import checks
from hydro.estimation.offline_identification import EnvironmentEstimate, identify_environment
from hydro.modifiers.base import K_E_HAT, OFFLINE_IDENTIFICATION, OWN, REQUEST, X_E_HAT, Modifier

PHASES: tuple[str, ...] = ("probe", "load", "regulate", "failed")
#: Kernel layout: parameters [ticks per phase, window ticks, identification force (NaN: the running f_r)];
#: state [.., stage, tick, x̂_ei, window sum, f_2, f_1 + f_2, f_r of step (ii)]. Stage: identifying,
#: regulating with the estimates (in the shared slots), failed (holding x̂_ei).
P_PHASE_TICKS, P_WINDOW_TICKS, P_ID_FORCE = 0, 1, 2
S_STAGE, S_TICK, S_X_EI, S_SUM, S_F_2, S_F_TOTAL, S_F_ID = range(OWN, OWN + 7)
IDENTIFYING, REGULATING, FAILED = 0.0, 1.0, 2.0


@njit(cache=True, inline="always")
def offline_identification_step(p: np.ndarray, s: np.ndarray, f_r: float, f: float) -> tuple[float, float]:
    """Run one tick of steps (i)-(iii) of 5.3.1 (the module docstring) → ``(x_r, f_ref)``.

    The tick that ends step (ii) sets the request: (5.21)/(5.22) and their failure reasons are
    :meth:`OfflineIdentification.service`'s.
    """
    if s[S_STAGE] == REGULATING:
        return s[X_E_HAT] + f_r / s[K_E_HAT], f_r
    if s[S_STAGE] == FAILED:
        return s[S_X_EI], f_r
    phase_ticks = p[P_PHASE_TICKS]
    tick = s[S_TICK]
    in_probe = tick < phase_ticks
    ticks_into_phase = tick if in_probe else tick - phase_ticks
    if ticks_into_phase == 0:
        s[S_SUM] = 0.0
        if not in_probe:
            s[S_F_ID] = f_r if math.isnan(p[P_ID_FORCE]) else p[P_ID_FORCE]
    if ticks_into_phase >= phase_ticks - p[P_WINDOW_TICKS]:
        s[S_SUM] += f
    s[S_TICK] = tick + 1.0
    f_ref = 0.0 if in_probe else s[S_F_ID]
    if ticks_into_phase == phase_ticks - 1:
        mean = s[S_SUM] / p[P_WINDOW_TICKS]
        if in_probe:
            s[S_F_2] = mean
        else:
            s[S_F_TOTAL] = mean
            s[REQUEST] = 1.0
    return s[S_X_EI], f_ref


class OfflineIdentification(Modifier):
    """Lu & Goldenberg's two-step identification, automated (thesis 5.3.1 steps i–iii).

    Parameters
    ----------
    target_stiffness:
        K of the target impedance along the force axis [N/m] (the filter's; (5.21) needs it).
    probe_depth:
        x̂_ei − x at reset [m]: how far past the start position the probe reference goes (thesis: 0.02 m from
        touching). Ignored when ``x_ei`` is given.
    x_ei:
        Absolute initial guess of the plate location [m], or None.
    phase_duration:
        Length of each of steps (i) and (ii) [s].
    average_window:
        Trailing averaging window of each step [s], ≤ ``phase_duration``.
    identification_force:
        f_r of step (ii) [N]; None takes the running f_r when step (ii) starts.
    """

    name = "offline_identification"
    code = OFFLINE_IDENTIFICATION

    @classmethod
    def regulation_start(cls, parameters: Mapping[str, object]) -> float:
        """Return 2 × ``phase_duration``: it regulates only after its two steps (thesis 5.3.2)."""
        return 2.0 * float(parameters["phase_duration"])  # type: ignore[arg-type]

    def __init__(
        self,
        *,
        target_stiffness: float,
        probe_depth: float,
        x_ei: float | None,
        phase_duration: float,
        average_window: float,
        identification_force: float | None,
        period: float,
    ) -> None:
        super().__init__(period, n_parameters=3, n_state=7)
        self.target_stiffness = checks.positive("target_stiffness", target_stiffness)
        self.probe_depth = checks.finite("probe_depth", probe_depth)
        self.x_ei_fixed = None if x_ei is None else checks.finite("x_ei", x_ei)
        duration = checks.positive("phase_duration", phase_duration)
        window = checks.positive("average_window", average_window)
        if window > duration:
            raise ValueError(f"average_window must be <= phase_duration ({duration} s), got {window}")
        self.identification_force = None
        if identification_force is not None:
            self.identification_force = checks.positive("identification_force", identification_force)
        self.phase_ticks = round(duration / self.period)
        self.window_ticks = max(1, round(window / self.period))
        self.kernel_parameters[:] = (
            self.phase_ticks,
            self.window_ticks,
            math.nan if self.identification_force is None else self.identification_force,
        )
        self.failure = ""
        self.estimate: EnvironmentEstimate | None = None
        self.kernel_state[S_X_EI] = float("nan")
        self.kernel_state[S_F_2 : S_F_ID + 1] = float("nan")

    @property
    def phase(self) -> str:
        """The current stage: ``probe``, ``load``, ``regulate`` or ``failed``."""
        if self.failure:
            return "failed"
        if self.estimate is not None:
            return "regulate"
        return "probe" if self.kernel_state[S_TICK] < self.phase_ticks else "load"

    def reset(self, x: float, xdot: float, f: float, f_r: float, x_r: float | None = None) -> None:
        """Start step (i) afresh at x̂_ei (``x_ei_fixed``, else ``x`` + ``probe_depth``), estimates cleared."""
        s = self.kernel_state
        s[REQUEST] = s[S_STAGE] = s[S_TICK] = s[S_SUM] = 0.0
        s[S_X_EI] = self.x_ei_fixed if self.x_ei_fixed is not None else float(x) + self.probe_depth
        s[S_F_2] = s[S_F_TOTAL] = s[S_F_ID] = s[X_E_HAT] = s[K_E_HAT] = float("nan")
        self.failure = ""
        self.estimate = None

    def step(self, f_r: float, f: float, x: float, xdot: float) -> tuple[float, float]:
        """Run one control tick → ``(x_r, f_ref)``, serving a request it sets at once."""
        out = offline_identification_step(self.kernel_parameters, self.kernel_state, f_r, f)
        if self.kernel_state[REQUEST]:
            self.service()
        return out

    def service(self) -> None:
        """(5.21)/(5.22) at the end of step (ii): regulate with the estimates, or fail with the reason."""
        s = self.kernel_state
        s[REQUEST] = 0.0
        try:
            forces = float(s[S_F_2]), float(s[S_F_TOTAL]), float(s[S_F_ID])
            self.estimate = identify_environment(*forces, float(s[S_X_EI]), self.target_stiffness)
        except ValueError as error:
            self.failure = str(error)
            s[S_STAGE] = FAILED
        else:
            s[X_E_HAT], s[K_E_HAT] = self.estimate.x_e_hat, self.estimate.k_e_hat
            s[S_STAGE] = REGULATING

    @property
    def state(self) -> Mapping[str, float]:
        """The block's state: tick, x̂_ei, window sum, f_2, f_1 + f_2 and the f_r of step (ii) (a copy)."""
        s = self.kernel_state
        return {
            "tick": float(s[S_TICK]),
            "x_ei": float(s[S_X_EI]),
            "force_sum": float(s[S_SUM]),
            "f_2": float(s[S_F_2]),
            "f_total": float(s[S_F_TOTAL]),
            "f_id": float(s[S_F_ID]),
        }

    def estimates(self) -> Mapping[str, float]:
        """Return the identified ``x_e_hat`` [m] and ``k_e_hat`` [N/m], empty until identified."""
        if self.estimate is None:
            return {}
        return {"x_e_hat": self.estimate.x_e_hat, "k_e_hat": self.estimate.k_e_hat}
