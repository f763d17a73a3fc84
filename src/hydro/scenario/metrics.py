"""Force metrics of a scenario run (thesis ch. 5 study; issue 5). One definition per metric, here.

With f the measured force, f_r the task's final set-point, n samples over the run:

- ``steady_state_error_n``: f_r − mean(f) over the final window (last 10 % of the run, at least 0.5 s),
  signed (positive = pressing less than asked);
- ``overshoot_n``: the largest excursion of f past f_r on the far side from where f started, after f first
  crosses f_r (0 if it never crosses; from above for the penetrated start, i.e. an undershoot);
- ``peak_force_n``: max f;
- ``settling_time_s``: time from the set-point change (``settle_from``: step/sine start, else 0) after
  which f stays within ±2 % of f_r to the end; None if f still leaves the band in the final window
  (not settled, e.g. a limit cycle);
- ``hunting_amplitude_n``: half the peak-to-peak of f over the final window (limit cycle; with sensor
  noise it includes the noise amplitude);
- ``time_to_contact_s``: first time f exceeds the contact threshold (1 N plus the noise amplitude),
  0 when in contact at the start, None if never;
- ``xe_hat_m``, ``ke_hat_n_per_m``: the last estimates (None for schemes without any);
- ``final_force_n``: mean(f) over the final window.

For a sine set-point the tracking metrics ``tracking_rms_error_n`` and ``tracking_max_error_n`` are added
(f_r − f over the second half of the run).
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

SETTLING_BAND = 0.02  #: ±2 % of f_r
FINAL_FRACTION = 0.1
FINAL_MIN_S = 0.5
CONTACT_THRESHOLD_N = 1.0

Metrics = dict[str, float | None]


class ForceSeries(Protocol):
    """A run's sample times, forces and force set-points.

    For example a ``hydro.scenario.result.ScenarioResult`` or a ``hydro.loops.stops.StopRun``.
    """

    @property
    def t(self) -> np.ndarray:
        """The sample times [s]."""
        ...
    @property
    def f(self) -> np.ndarray:
        """The measured forces [N]."""
        ...
    @property
    def f_r(self) -> np.ndarray:
        """The task's force set-points [N]."""
        ...


class ForceRun(ForceSeries, Protocol):
    """What the metrics read of a run (``hydro.scenario.result.ScenarioResult``)."""

    @property
    def x_e_hat(self) -> np.ndarray:
        """The plate location estimates [m] (NaN without one)."""
        ...
    @property
    def k_e_hat(self) -> np.ndarray:
        """The plate stiffness estimates [N/m] (NaN without one)."""
        ...
    @property
    def sensor_noise(self) -> float:
        """The sensor noise amplitude [N]."""
        ...
    @property
    def settle_from(self) -> float:
        """The time the last set-point change starts (step/sine start) [s]."""
        ...


def final_window(t: np.ndarray) -> np.ndarray:
    """Boolean mask of the final window (last 10 % of the run, at least 0.5 s)."""
    span = float(t[-1] - t[0])
    width = max(FINAL_FRACTION * span, min(FINAL_MIN_S, span))
    mask: np.ndarray = t >= t[-1] - width
    return mask


def _finite_or_none(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def force_metrics(result: ForceRun) -> Metrics:
    """The metrics above for a run (:class:`hydro.scenario.result.ScenarioResult`)."""
    t, f = np.asarray(result.t), np.asarray(result.f)
    f_r = float(result.f_r[-1])
    window = final_window(t)
    final = float(np.mean(f[window]))
    threshold = CONTACT_THRESHOLD_N + float(result.sensor_noise)
    contact = np.nonzero(f > threshold)[0]
    metrics: Metrics = {
        "steady_state_error_n": f_r - final,
        "overshoot_n": overshoot(f, f_r),
        "peak_force_n": float(np.max(f)),
        "settling_time_s": settling_time(t, f, f_r, float(result.settle_from), window),
        "hunting_amplitude_n": 0.5 * float(np.ptp(f[window])),
        "time_to_contact_s": float(t[contact[0]] - t[0]) if contact.size else None,
        "final_force_n": final,
        "xe_hat_m": _finite_or_none(float(result.x_e_hat[-1])),
        "ke_hat_n_per_m": _finite_or_none(float(result.k_e_hat[-1])),
    }
    if np.ptp(result.f_r) > 0 and not _is_step(np.asarray(result.f_r)):
        half = t >= t[0] + 0.5 * (t[-1] - t[0])
        error = np.asarray(result.f_r)[half] - f[half]
        metrics["tracking_rms_error_n"] = float(np.sqrt(np.mean(error**2)))
        metrics["tracking_max_error_n"] = float(np.max(np.abs(error)))
    return metrics


def _is_step(f_r: np.ndarray) -> bool:
    return int(np.count_nonzero(np.diff(f_r))) <= 1


def overshoot(f: np.ndarray, f_r: float) -> float:
    """Return ``overshoot_n`` (module docstring): the largest excursion of f past ``f_r`` once crossed."""
    above = f[0] > f_r
    crossed = np.nonzero(f <= f_r)[0] if above else np.nonzero(f >= f_r)[0]
    if crossed.size == 0:
        return 0.0
    after = f[crossed[0] :]
    return float(max(0.0, (f_r - np.min(after)) if above else (np.max(after) - f_r)))


def settling_time(t: np.ndarray, f: np.ndarray, f_r: float, start: float, window: np.ndarray) -> float | None:
    """Return ``settling_time_s`` (module docstring) from ``start``; None if f leaves the band in window."""
    band = SETTLING_BAND * abs(f_r)
    outside = np.nonzero(np.abs(f - f_r) > band)[0]
    if outside.size == 0:
        return 0.0
    last = int(outside[-1])
    if window[last]:
        return None
    return max(0.0, float(t[last + 1] - t[0]) - start)
