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

from collections.abc import Mapping

from hydro.base import checks
from hydro.estimation.offline_identification import EnvironmentEstimate, identify_environment
from hydro.modifiers.base import Modifier

PHASES: tuple[str, ...] = ("probe", "load", "regulate", "failed")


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
        super().__init__(period)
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
        self.failure = ""
        self.estimate: EnvironmentEstimate | None = None
        self._tick = 0
        self._x_ei = float("nan")
        self._sum = 0.0
        self._f_2 = float("nan")
        self._f_total = float("nan")
        self._f_id = float("nan")

    @property
    def phase(self) -> str:
        if self.failure:
            return "failed"
        if self.estimate is not None:
            return "regulate"
        return "probe" if self._tick < self.phase_ticks else "load"

    def reset(self, x: float, xdot: float, f: float, f_r: float, x_r: float | None = None) -> None:
        self._x_ei = self.x_ei_fixed if self.x_ei_fixed is not None else float(x) + self.probe_depth
        self._tick = 0
        self._sum = 0.0
        self._f_2 = self._f_total = self._f_id = float("nan")
        self.failure = ""
        self.estimate = None

    def step(self, f_r: float, f: float, x: float, xdot: float) -> tuple[float, float]:
        if self.estimate is not None:
            return self.estimate.x_e_hat + f_r / self.estimate.k_e_hat, f_r
        if self.failure:
            return self._x_ei, f_r
        tick = self._tick
        in_probe = tick < self.phase_ticks
        ticks_into_phase = tick if in_probe else tick - self.phase_ticks
        if ticks_into_phase == 0:
            self._sum = 0.0
            if not in_probe:
                self._f_id = self.identification_force if self.identification_force is not None else f_r
        if ticks_into_phase >= self.phase_ticks - self.window_ticks:
            self._sum += f
        self._tick += 1
        f_ref = 0.0 if in_probe else self._f_id
        if ticks_into_phase == self.phase_ticks - 1:
            mean = self._sum / self.window_ticks
            if in_probe:
                self._f_2 = mean
            else:
                self._f_total = mean
                self._identify()
        return self._x_ei, f_ref

    def _identify(self) -> None:
        try:
            self.estimate = identify_environment(
                self._f_2, self._f_total, self._f_id, self._x_ei, self.target_stiffness
            )
        except ValueError as error:
            self.failure = str(error)

    @property
    def state(self) -> Mapping[str, float]:
        return {
            "tick": float(self._tick),
            "x_ei": self._x_ei,
            "force_sum": self._sum,
            "f_2": self._f_2,
            "f_total": self._f_total,
            "f_id": self._f_id,
        }

    def estimates(self) -> Mapping[str, float]:
        if self.estimate is None:
            return {}
        return {"x_e_hat": self.estimate.x_e_hat, "k_e_hat": self.estimate.k_e_hat}
