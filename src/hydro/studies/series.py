"""The metrics of one run's time series that the thesis's claims read (:mod:`hydro.studies.claims`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from hydro.scenario.metrics import final_window
from hydro.scenario.result import ScenarioResult

#: f ≤ this after the first contact counts as contact lost [N] (the plate model (5.1) gives exactly 0 off it)
CONTACT_N = 0.0
#: first contact: f above this [N] (plus the sensor-noise amplitude), as ``time_to_contact_s`` defines it
TOUCH_N = 1.0
#: valve command at its saturation: |u| within this of u_max [V]
SATURATION_EPS = 1e-6


def rise_time(result: ScenarioResult) -> float | None:
    """First time f reaches 90 % of f_r (from below; None = never)."""
    f_r = float(result.f_r[-1])
    reached = np.flatnonzero(result.f >= 0.9 * f_r)
    return float(result.t[reached[0]]) if reached.size else None


def loses_contact(result: ScenarioResult) -> bool | None:
    """Whether f returns to 0 after the first contact (None: never touched)."""
    touched = np.flatnonzero(result.f > TOUCH_N + result.sensor_noise)
    if not touched.size:
        return None
    return bool(np.any(result.f[touched[0] :] <= CONTACT_N))


def contact_losses(result: ScenarioResult) -> int:
    """How many times f fell to 0 after the first contact."""
    touched = np.flatnonzero(result.f > TOUCH_N + result.sensor_noise)
    if not touched.size:
        return 0
    off = result.f[touched[0] :] <= CONTACT_N
    return int(np.count_nonzero(off[1:] & ~off[:-1]))


def saturated_fraction(result: ScenarioResult, until: float = 1.0, joint: int = 1) -> float:
    """Fraction of the first ``until`` seconds with joint ``joint``'s valve command saturated."""
    window = result.t < until
    u = np.abs(result.u[window, joint])
    return float(np.mean(u >= np.max(np.abs(result.u[:, joint])) - SATURATION_EPS)) if u.size else 0.0


def oscillation_hz(result: ScenarioResult) -> float:
    """Return the force's oscillation frequency over the second half of the run [Hz].

    Frequency of the force's oscillation about its mean over the second half of the run (from its
    crossings of that mean; 0 without any).
    """
    half = result.t >= 0.5 * result.t[-1]
    f = result.f[half] - np.mean(result.f[half])
    crossings = np.count_nonzero(np.signbit(f[1:]) != np.signbit(f[:-1]))
    span = float(result.t[half][-1] - result.t[half][0])
    return 0.5 * crossings / span if span > 0 else 0.0


def oscillation_n(result: ScenarioResult, window: float = 2.0) -> float:
    """Return the largest force oscillation after the initial transient [N].

    Largest half peak-to-peak of f over ``window``-second windows of the second half of the run: an
    oscillation after the initial transient, wherever it appears (the final-window hunting misses bursts).
    """
    start, end = 0.5 * float(result.t[-1]), float(result.t[-1])
    worst = 0.0
    a = start
    while a + window <= end + 1e-9:
        inside = (result.t >= a) & (result.t < a + window)
        if inside.any():
            worst = max(worst, 0.5 * float(np.ptp(result.f[inside])))
        a += window
    return worst


def phase_mean(result: ScenarioResult, start: float, end: float) -> float:
    """Return the mean force over ``start`` ≤ t < ``end`` [N]."""
    window = (result.t >= start) & (result.t < end)
    return float(np.mean(result.f[window]))


def run_metrics(result: ScenarioResult) -> dict[str, Any]:
    """Everything a ch. 5 check can read of one run: the force metrics and the series-derived ones."""
    m: dict[str, Any] = dict(result.metrics())
    f_r = float(result.f_r[-1])
    dt = float(result.t[1] - result.t[0])
    m.update(
        f_r_n=f_r,
        abs_error_fraction=abs(float(m["steady_state_error_n"])) / f_r,
        rise_time_s=rise_time(result),
        iae_ns=float(np.sum(np.abs(result.f_r - result.f)) * dt),
        loses_contact=loses_contact(result),
        contact_losses=contact_losses(result),
        saturated_fraction_1s=saturated_fraction(result),
        initial_force_n=float(result.f[0]),
        max_lead_m=float(np.max(result.x_r - result.x)),
        final_x_r_m=float(np.mean(result.x_r[final_window(result.t)])),
        oscillation_hz=oscillation_hz(result),
        oscillation_n=oscillation_n(result),
        # the off-line identification's two steps (Fig. 5.2): the last 5 s of each 10 s step
        f2_n=phase_mean(result, 5.0, 10.0) if result.t[-1] > 20.0 else None,
        f12_n=phase_mean(result, 15.0, 20.0) if result.t[-1] > 20.0 else None,
    )
    return m
